//! PSS/E PIDGOV: hydro turbine and governor with a PID controller (docs/models.md, PIDGOV).
//!
//! States `x1` (feedback lag), `xi` (PI integrator), `x3` (lag of the PI), `xd` (derivative
//! filter), `x5` (output lag), `g` (gate), `xw` (water column); algebraic `Pm`; inputs `Δω` and
//! the machine's `Pe`.
//!
//! ```text
//! fb    = Pe (FLAG 0: electrical power)  or  g (FLAG 1: gate position)        (eq. 1)
//! Treg dx1/dt = Rperm·(Pref − fb) − x1                                        (eq. 2)
//! u     = x1 − Δω                                                              (eq. 3)
//! dxi/dt = Ki·u ;  Ta dx3/dt = Kp·u + xi − x3                                  (eq. 4: (Kp + Ki/s)/(1 + sTa))
//! Ta dxd/dt = u − xd ;  yd = (Kd/Ta)(u − xd)                                   (eq. 5: sKd/(1 + sTa))
//! Ta dx5/dt = x3 + yd − x5                                                     (eq. 6: 1/(1 + sTa))
//! dg/dt = clamp((x5 − g)/Tb, Velmin, Velmax), non-windup g ∈ [Gmin, Gmax]      (eq. 7: gate servo)
//! p     = the polyline (G0, 0), (G1, P1), (G2, P2), (1, P3) at g                (eq. 8)
//! (Tz/2) dxw/dt = 3p − xw ,  Tz = Atw·Tw                                       (eq. 9: (1 − sTz)/(1 + sTz/2))
//! Pm    = xw − 2p − Dturb·Δω                                                   (eq. 10)
//! ```
//!
//! In a steady state `u = 0`: `Δω = Rperm·(Pref − fb)`, a droop on the electrical power or on
//! the gate. The rate and position limits of the gate are hybrid modes as HYGOV's
//! (models.md §0.3): rate-limited `dg/dt = Velmax` or `Velmin` exactly, at a position limit
//! `dg/dt = 0` with `g` on the bound. The polyline's corners at `G1` and `G2` are a band
//! (`blocks/breakpoints.rs`): the residual evaluates the segment the gate is on, and the solver locates the
//! corner. Below `G0` and above `G2` the end segments are extended (a gate below its
//! speed-no-load opening gives negative power).

use super::blocks::breakpoints::{self, Side};
use super::spec::{self, Build, GovernorStart, InitError, Kind, Limits, ModelSpec, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// PIDGOV parameters, PSS/E DYR order (the ICON first), on the unit's rating.
    pub struct PidgovParams {
        flag: "FLAG", Switch, ZeroOrOne, "feedback signal (0: electrical power, 1: gate position)";
        rperm: "Rperm", PerUnit, NonNegative, "permanent droop";
        treg: "Treg", Time, Positive, "feedback (speed detector) time constant";
        kp: "Kp", PerUnit, NonNegative, "proportional gain";
        ki: "Ki", InverseTime, NonNegative, "integral gain";
        kd: "Kd", Time, NonNegative, "derivative gain";
        ta: "Ta", Time, Positive, "controller time constant";
        tb: "Tb", Time, Positive, "gate servo time constant";
        dturb: "Dturb", PerUnit, NonNegative, "turbine damping";
        g0: "G0", PerUnit, Any, "gate opening at speed no load";
        g1: "G1", PerUnit, Any, "intermediate gate opening";
        p1: "P1", PerUnit, Any, "power at gate opening G1";
        g2: "G2", PerUnit, Any, "intermediate gate opening";
        p2: "P2", PerUnit, Any, "power at gate opening G2";
        p3: "P3", PerUnit, Any, "power at full gate";
        gmax: "Gmax", PerUnit, Any, "maximum gate opening";
        gmin: "Gmin", PerUnit, Any, "minimum gate opening";
        atw: "Atw", PerUnit, Positive, "factor multiplying Tw";
        tw: "Tw", Time, Positive, "water inertia time constant";
        velmax: "Velmax", Rate, Any, "maximum gate opening velocity";
        velmin: "Velmin", Rate, Any, "minimum gate opening velocity (negative: closing)";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "pidgov",
    dyr: &["PIDGOV"],
    // The feedback flag is read, so it is a parameter (a switch), not an ICON kept aside.
    dyr_icons: &[],
    kind: Kind::Governor,
    params: PidgovParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[
        Limits { lo: "Gmin", hi: "Gmax", zero_hi_computed: false },
        Limits { lo: "Velmin", hi: "Velmax", zero_hi_computed: false },
    ],
    variables: &["x1", "xi", "x3", "xd", "x5", "g", "xw", "Pm"],
    channels: &[("gate", "g")],
    source_reactance: None,
    grid_following: false,
    reference: Some("Pref"),
    doc: "docs/models.md, PIDGOV",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, PidgovParams::from_slice)?;
    let (gov, own) = Pidgov::init(p, at)?;
    Ok(Started::new(Device::Pidgov(gov), own))
}

/// Index of the reference `Pref` in [`Model::set`]: right after the parameters.
pub const PREF: usize = PidgovParams::COUNT;
/// Index of `FLAG` (a form, fixed at initialisation).
const FLAG_AT: usize = 0;

pub use super::blocks::gate::GateMode;
use super::blocks::gate::GateLimits;

/// A PIDGOV instance.
#[derive(Debug, Clone)]
pub struct Pidgov {
    /// Parameters.
    pub p: PidgovParams,
    /// The power (FLAG 0) or gate (FLAG 1) reference, set at initialisation.
    pub pref: f64,
    /// Gate limit mode.
    pub mode: GateMode,
    /// The segment of the gate-to-power polyline the gate is on.
    pub segment: Side,
}

/// Local indices.
const X1: usize = 0;
const XI: usize = 1;
const X3: usize = 2;
const XD: usize = 3;
const X5: usize = 4;
const G: usize = 5;
const XW: usize = 6;
const PM: usize = 7;
const DW: usize = 8;
const PE: usize = 9;

impl Pidgov {
    /// Initialises at `Δω = 0` for `at.pm0`: the gate `g0` the polyline gives `Pm0` at (it must
    /// lie in `[Gmin, Gmax]`), `x1 = xd = 0`, `xi = x3 = x5 = g0`, `xw = 3·Pm0`, and `Pref`
    /// the feedback at rest (`Pe0` for FLAG 0, `g0` for FLAG 1). Returns the instance and its
    /// own values in local order.
    pub fn init(p: PidgovParams, at: GovernorStart) -> Result<(Pidgov, Vec<f64>), InitError> {
        if !(p.velmin <= 0.0 && p.velmax >= 0.0) {
            return Err(InitError::Parameters {
                param: if p.velmin > 0.0 { "Velmin" } else { "Velmax" },
                message: "the gate velocity limits must hold the gate at rest (Velmin ≤ 0 ≤ Velmax)",
                help: "write the closing limit Velmin as a negative rate, the opening limit Velmax as a positive one",
            });
        }
        let pts = points(&p);
        let Some((gate, _)) = breakpoints::polyline_inverse(at.pm0, &pts) else {
            return Err(InitError::Parameters {
                param: "G1",
                message: "the gate-to-power table must rise strictly: G0 < G1 < G2 < 1 and 0 < P1 < P2 < P3",
                help: "PIDGOV's table is (G0, 0), (G1, P1), (G2, P2), (1, P3), gate and power both increasing",
            });
        };
        let Some(g0) = spec::in_band(gate, p.gmin, p.gmax) else {
            return Err(InitError::OutsideLimits {
                param: if gate > p.gmax { "Gmax" } else { "Gmin" },
                reason: format!(
                    "PIDGOV gate g0 = {gate} for Pm0 = {} outside [Gmin, Gmax] = [{}, {}]",
                    at.pm0, p.gmin, p.gmax
                ),
            });
        };
        let pref = if p.flag == 1.0 { g0 } else { at.pe0 };
        if !pref.is_finite() {
            return Err(InitError::Internal(format!("PIDGOV: no initial electrical power ({pref})")));
        }
        let segment = Side::of(g0, p.g1, p.g2);
        let pm0 = segment.polyline(g0, &pts);
        let gov = Pidgov { p, pref, mode: GateMode::Free, segment };
        Ok((gov, vec![0.0, g0, g0, 0.0, g0, g0, 3.0 * pm0, pm0]))
    }

    /// The gate servo's free velocity `(x5 − g)/Tb`.
    #[inline]
    fn velocity<T: Scalar>(&self, v: &[T]) -> T {
        (v[X5] - v[G]) / self.p.tb
    }

    /// The gate's limits: Velmax, Velmin, Gmax, Gmin.
    fn limits(&self) -> GateLimits {
        GateLimits { up: self.p.velmax, down: self.p.velmin, gmax: self.p.gmax, gmin: self.p.gmin }
    }

    fn gate_power<T: Scalar>(&self, g: T) -> T {
        self.segment.polyline(g, &points(&self.p))
    }
}

/// The gate-to-power table as four points.
fn points(p: &PidgovParams) -> [(f64, f64); 4] {
    [(p.g0, 0.0), (p.g1, p.p1), (p.g2, p.p2), (1.0, p.p3)]
}

impl Model for Pidgov {
    fn kind(&self) -> &'static str {
        SPEC.name
    }

    fn states(&self) -> &'static [&'static str] {
        &["x1", "xi", "x3", "xd", "x5", "g", "xw"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pm"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["dw", "Pe"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "Treg dx1/dt = Rperm·(Pref − fb) − x1 (feedback, PIDGOV eq. 1–2)",
            "dxi/dt = Ki·(x1 − Δω) (PI integrator, eq. 4)",
            "Ta dx3/dt = Kp·u + xi − x3 (lag of the PI, eq. 4)",
            "Ta dxd/dt = u − xd (derivative filter, eq. 5)",
            "Ta dx5/dt = x3 + (Kd/Ta)(u − xd) − x5 (controller output lag, eq. 6)",
            "dg/dt = clamp((x5 − g)/Tb, Velmin, Velmax), g ∈ [Gmin, Gmax] (gate servo, eq. 7)",
            "(Tz/2) dxw/dt = 3p(g) − xw (water column, eq. 8–9)",
            "0 = Pm − (xw − 2p(g) − Dturb·Δω) (turbine power, eq. 10)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let fb = if p.flag == 1.0 { v[G] } else { v[PE] };
        out[X1] = ((c::<T>(self.pref) - fb) * p.rperm - v[X1]) / p.treg;
        let u = v[X1] - v[DW];
        out[XI] = u * p.ki;
        out[X3] = (u * p.kp + v[XI] - v[X3]) / p.ta;
        out[XD] = (u - v[XD]) / p.ta;
        let yd = (u - v[XD]) * (p.kd / p.ta);
        out[X5] = (v[X3] + yd - v[X5]) / p.ta;
        out[G] = self.mode.rate(|| self.velocity(v), &self.limits());
        let power = self.gate_power(v[G]);
        let tz = p.atw * p.tw;
        out[XW] = (power * 3.0 - v[XW]) / (0.5 * tz);
        out[PM] = v[PM] - (v[XW] - power * 2.0 - v[DW] * p.dturb);
    }

    fn n_guards(&self) -> usize {
        6
    }

    /// Guards 0–3 the gate's (positive while the mode holds), with `w` the free velocity:
    /// Free: `Velmax − w`, `w − Velmin`, `Gmax − g`, `g − Gmin`; RateUp: `w − Velmax`,
    /// `Gmax − g`; RateDown: `Velmin − w`, `g − Gmin`; AtMax: `w`; AtMin: `−w`. Guards 4–5 the
    /// polyline segment's (models/blocks/breakpoints.rs).
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let p = &self.p;
        let (w, g) = (self.velocity(v), v[G]);
        out[..4].copy_from_slice(&self.mode.guards(w, g, &self.limits()));
        out[4..6].copy_from_slice(&self.segment.guards(g, p.g1, p.g2));
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        if k >= 4 {
            let from = self.segment;
            self.segment = from.cross(k - 4);
            return format!("gate-to-power segment {} → {}", from.name(), self.segment.name());
        }
        let from = self.mode;
        let to = from.cross(k, &mut v[G], &self.limits());
        self.mode = to;
        format!("gate {} → {}", mode_name(from), mode_name(to))
    }

    fn mode(&self) -> &'static str {
        mode_name(self.mode)
    }

    /// Sets a catalogue parameter or `Pref` at [`PREF`]; refuses a new `FLAG` (it changes the
    /// equations' form, fixed at initialisation).
    fn set(&mut self, param: usize, value: f64) -> bool {
        if param == FLAG_AT {
            return value == self.p.flag;
        }
        self.p.set_or_reference(param, value, &mut self.pref)
    }

    fn get(&self, param: usize) -> Option<f64> {
        self.p.get_or_reference(param, self.pref)
    }
}

fn mode_name(m: GateMode) -> &'static str {
    match m {
        GateMode::Free => "free",
        GateMode::RateUp => "opening at Velmax",
        GateMode::RateDown => "closing at Velmin",
        GateMode::AtMax => "at Gmax",
        GateMode::AtMin => "at Gmin",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::{model_jacobian_mismatch, own_residual};

    /// The benchmark's DYR values (PSS/E ThreeBus_PIDGOV_*.dyr) with the flag `flag`.
    fn benchmark(flag: f64) -> PidgovParams {
        PidgovParams::from_slice(&[
            flag, 0.05, 0.01, 5.0, 1.0, 0.1, 0.5, 0.99, 0.001, 0.1, 0.7, 0.3, 0.9, 0.5, 0.9, 1.0, 0.05, 1.0, 0.6, 0.04,
            -0.04,
        ])
        .expect("21 values")
    }

    fn start(pm0: f64) -> GovernorStart {
        GovernorStart { pm0, pe0: pm0 }
    }

    #[test]
    fn parameters_are_in_dyr_order() {
        let p = benchmark(1.0);
        assert_eq!((p.flag, p.rperm, p.kd, p.g2, p.p3, p.gmin, p.velmin), (1.0, 0.05, 0.1, 0.9, 0.9, 0.05, -0.04));
        assert_eq!(PREF, 21);
    }

    #[test]
    fn initialisation_is_a_steady_state_on_every_segment() {
        // The benchmark's Pm0 = 0.7 lies on the last segment: g0 = 0.9 + 0.2/0.4·0.1 = 0.95.
        let (_, own) = Pidgov::init(benchmark(0.0), start(0.7)).expect("inside limits");
        assert!((own[G] - 0.95).abs() < 1e-15 && (own[XW] - 2.1).abs() < 1e-15);
        for flag in [0.0, 1.0] {
            for pm0 in [0.1, 0.3, 0.45, 0.7] {
                let (gov, own) = Pidgov::init(benchmark(flag), start(pm0)).expect("inside limits");
                let v: Vec<f64> = own.iter().copied().chain([0.0, pm0]).collect();
                for (i, r) in own_residual(&gov, &v).iter().enumerate() {
                    assert!(r.abs() < 1e-14, "FLAG {flag}, Pm0 {pm0}, equation {i}: {r}");
                }
            }
        }
    }

    #[test]
    fn steady_state_is_the_droop_line() {
        // At a held Δω the governor rests where u = 0, x1 = Δω: FLAG 1 at the gate
        // g = Pref − Δω/Rperm, FLAG 0 where the electrical power is Pref − Δω/Rperm.
        let pts = points(&benchmark(1.0));
        for flag in [0.0, 1.0] {
            let (mut gov, own) = Pidgov::init(benchmark(flag), start(0.45)).expect("inside limits");
            let g0 = own[G];
            for dw in [-0.002, -0.0005, 0.001] {
                let (g, pe) = if flag == 1.0 { (g0 - dw / 0.05, 0.0) } else { (g0, 0.45 - dw / 0.05) };
                gov.segment = Side::of(g, 0.7, 0.9);
                let power = gov.segment.polyline(g, &pts);
                let v = [dw, g, g, 0.0, g, g, 3.0 * power, power - 0.001 * dw, dw, pe];
                for (i, r) in own_residual(&gov, &v).iter().enumerate() {
                    assert!(r.abs() < 1e-13, "FLAG {flag}, Δω {dw}, equation {i}: {r}");
                }
            }
        }
    }

    #[test]
    fn initial_gate_outside_its_limits_or_a_falling_table_is_refused() {
        let err = Pidgov::init(benchmark(0.0), start(0.95)).expect_err("g0 = 1.0125 > Gmax");
        assert!(matches!(err, InitError::OutsideLimits { param: "Gmax", .. }), "{err:?}");
        let mut p = benchmark(0.0);
        p.p2 = 0.2;
        let err = Pidgov::init(p, start(0.5)).expect_err("P2 < P1");
        assert!(matches!(err, InitError::Parameters { param: "G1", .. }), "{err:?}");
        let mut p = benchmark(0.0);
        p.velmin = 0.01;
        assert!(matches!(Pidgov::init(p, start(0.5)), Err(InitError::Parameters { param: "Velmin", .. })));
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        let v = [0.013, 0.91, 0.87, 0.004, 0.9, 0.8, 1.4, 0.42, -0.012, 0.6];
        for flag in [0.0, 1.0] {
            let (gov, _) = Pidgov::init(benchmark(flag), start(0.7)).expect("inside limits");
            for mode in [GateMode::Free, GateMode::RateUp, GateMode::RateDown, GateMode::AtMax, GateMode::AtMin] {
                for segment in [Side::Below, Side::Inside, Side::Above] {
                    let err = model_jacobian_mismatch(&Pidgov { mode, segment, ..gov.clone() }, &v);
                    assert!(err < 1e-8, "FLAG {flag}, {mode:?}, {segment:?}: {err}");
                }
            }
        }
    }

    #[test]
    fn guards_switch_to_the_right_modes() {
        let (mut gov, own) = Pidgov::init(benchmark(1.0), start(0.7)).expect("inside limits");
        let mut v: Vec<f64> = own.iter().copied().chain([0.0, 0.7]).collect();
        let mut g = [0.0; 6];
        v[X5] = own[G] + 0.1; // a demand far above the gate: velocity 0.1/0.99 > Velmax
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0 && g[4] > 0.0 && g[5] > 0.0, "{g:?}");
        assert_eq!(gov.cross(0, &mut v), "gate free → opening at Velmax");
        gov.cross(1, &mut v);
        assert_eq!((gov.mode, v[G]), (GateMode::AtMax, 1.0));
        assert_eq!(gov.cross(4, &mut v), "gate-to-power segment above → between");
        assert_eq!(gov.segment, Side::Inside);
    }
}
