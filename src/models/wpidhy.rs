//! PSS/E WPIDHY: Woodward PID hydro governor (docs/models.md, WPIDHY).
//!
//! States `x1` (feedback lag), `xi` (PID integrator), `xd` (derivative filter), `x3` (second
//! `Ta` lag), `xb` (gate servo's derivative lag), `gi` (gate integrator), `xw` (water column);
//! algebraics `Pm` and the gate `g`; inputs `Δω` and the machine's `Pe`.
//!
//! ```text
//! Treg dx1/dt = REG·(Pe − Pref) − x1                                   (eq. 1: REG < 0 a droop)
//! u     = x1 − Δω                                                       (eq. 2)
//! ya    = (Kp + Ki/s + Kd·s)/(1 + sTa) · u                              (eq. 3, realised exactly:)
//!       = Kp′·u + xi + (Kd′/Ta)(u − xd),  dxi/dt = Ki·u,  Ta dxd/dt = u − xd,
//!         Kp′ = Kp − Ta·Ki,  Kd′ = Kd − Ta·Kp + Ta²·Ki
//! Ta dx3/dt = ya − x3                                                   (eq. 4: the second 1/(1 + sTa))
//! Tb dxb/dt = x3 − xb ;  w = (x3 − xb)/Tb                                (eq. 5: s/(1 + sTb), the gate rate)
//! dgi/dt = clamp(w, VELMN, VELMX) ;  g = clamp(gi, GATMN, GATMX)        (eq. 6: windup gate limit)
//! p     = the polyline (G0, 0), (G1, P1), (G2, P2), (1, P3) at g         (eq. 7)
//! (Tw/2) dxw/dt = 3p − xw                                               (eq. 8: (1 − sTw)/(1 + sTw/2))
//! Pm    = clamp(xw − 2p, PMIN, PMAX) − D·Δω                              (eq. 9)
//! ```
//!
//! Eq. 5–6 are a gate servo lag `1/(1 + sTb)` whose rate is limited: while the rate limit does
//! not act `gi − xb` stays constant (a mode at the origin of the linearisation), and every
//! second at the limit changes it, as in PSS/E's drawing (a derivative lag, the velocity
//! limit, an integrator). The clamps of eq. 6 and 9 and the polyline's corners are bands
//! (`blocks/breakpoints.rs`), switched where the solver locates their breakpoints.

use super::blocks::breakpoints::{self, Side};
use super::spec::{self, Build, GovernorStart, InitError, Kind, Limits, ModelSpec, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// WPIDHY parameters, PSS/E DYR order, on the unit's rating.
    pub struct WpidhyParams {
        treg: "TREG", Time, Positive, "feedback (input) time constant";
        reg: "REG", PerUnit, Any, "feedback gain (negative: the droop)";
        kp: "KP", PerUnit, NonNegative, "proportional gain";
        ki: "KI", InverseTime, NonNegative, "integral gain";
        kd: "KD", Time, NonNegative, "derivative gain";
        ta: "TA", Time, Positive, "controller high-frequency cutoff time constant";
        tb: "TB", Time, Positive, "gate servo time constant";
        velmx: "VELMX", Rate, Any, "maximum gate opening velocity";
        velmn: "VELMN", Rate, Any, "minimum gate opening velocity (negative: closing)";
        gatmx: "GATMX", PerUnit, Any, "maximum gate opening";
        gatmn: "GATMN", PerUnit, Any, "minimum gate opening";
        tw: "TW", Time, Positive, "water inertia time constant";
        pmax: "PMAX", PerUnit, Any, "maximum power";
        pmin: "PMIN", PerUnit, Any, "minimum power";
        d: "D", PerUnit, NonNegative, "turbine damping";
        g0: "G0", PerUnit, Any, "gate opening at speed no load";
        g1: "G1", PerUnit, Any, "intermediate gate opening";
        p1: "P1", PerUnit, Any, "power at gate opening G1";
        g2: "G2", PerUnit, Any, "intermediate gate opening";
        p2: "P2", PerUnit, Any, "power at gate opening G2";
        p3: "P3", PerUnit, Any, "power at full gate";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "wpidhy",
    dyr: &["WPIDHY"],
    dyr_icons: &[],
    kind: Kind::Governor,
    params: WpidhyParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[
        Limits { lo: "VELMN", hi: "VELMX", zero_hi_computed: false },
        Limits { lo: "GATMN", hi: "GATMX", zero_hi_computed: false },
        Limits { lo: "PMIN", hi: "PMAX", zero_hi_computed: false },
    ],
    variables: &["x1", "xi", "xd", "x3", "xb", "gi", "xw", "Pm", "g"],
    channels: &[("gate", "g")],
    source_reactance: None,
    grid_following: false,
    reference: Some("Pref"),
    doc: "docs/models.md, WPIDHY",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, WpidhyParams::from_slice)?;
    let (gov, own) = Wpidhy::init(p, at)?;
    Ok(Started::new(Device::Wpidhy(gov), own))
}

/// Index of the power reference `Pref` in [`Model::set`]: right after the parameters.
pub const PREF: usize = WpidhyParams::COUNT;

/// The bands, in guard order: the gate rate, the gate, the polyline segment, the power.
const RATE: usize = 0;
const GATE: usize = 1;
const CURVE: usize = 2;
const POWER: usize = 3;
const BANDS: [&str; 4] = ["gate rate", "gate", "gate-to-power segment", "power"];

/// A WPIDHY instance.
#[derive(Debug, Clone)]
pub struct Wpidhy {
    /// Parameters.
    pub p: WpidhyParams,
    /// The power reference, set at initialisation (`Pref = Pe0`).
    pub pref: f64,
    /// The sides of the four bands ([`BANDS`] order).
    pub sides: [Side; 4],
}

/// Local indices.
const X1: usize = 0;
const XI: usize = 1;
const XD: usize = 2;
const X3: usize = 3;
const XB: usize = 4;
const GI: usize = 5;
const XW: usize = 6;
const PM: usize = 7;
const G: usize = 8;
const DW: usize = 9;
const PE: usize = 10;

impl Wpidhy {
    /// Initialises at `Δω = 0` for `at.pm0` (within `[PMIN, PMAX]`): the gate `g0` at which the
    /// polyline gives `Pm0` (within `[GATMN, GATMX]`), `gi = g0`, `x1 = xi = xd = x3 = xb = 0`,
    /// `xw = 3·Pm0`, `Pref = Pe0`. Returns the instance and its own values in local order.
    pub fn init(p: WpidhyParams, at: GovernorStart) -> Result<(Wpidhy, Vec<f64>), InitError> {
        if !(p.velmn <= 0.0 && p.velmx >= 0.0) {
            return Err(InitError::Parameters {
                param: if p.velmn > 0.0 { "VELMN" } else { "VELMX" },
                message: "the gate velocity limits must hold the gate at rest (VELMN ≤ 0 ≤ VELMX)",
                help: "write the closing limit VELMN as a negative rate, the opening limit VELMX as a positive one",
            });
        }
        let Some(pm0) = spec::in_band(at.pm0, p.pmin, p.pmax) else {
            return Err(InitError::OutsideLimits {
                param: if at.pm0 > p.pmax { "PMAX" } else { "PMIN" },
                reason: format!("WPIDHY Pm0 = {} outside [PMIN, PMAX] = [{}, {}]", at.pm0, p.pmin, p.pmax),
            });
        };
        let pts = points(&p);
        let Some((gate, _)) = breakpoints::polyline_inverse(pm0, &pts) else {
            return Err(InitError::Parameters {
                param: "G1",
                message: "the gate-to-power table must rise strictly: G0 < G1 < G2 < 1 and 0 < P1 < P2 < P3",
                help: "WPIDHY's table is (G0, 0), (G1, P1), (G2, P2), (1, P3), gate and power both increasing",
            });
        };
        let Some(g0) = spec::in_band(gate, p.gatmn, p.gatmx) else {
            return Err(InitError::OutsideLimits {
                param: if gate > p.gatmx { "GATMX" } else { "GATMN" },
                reason: format!("WPIDHY gate g0 = {gate} for Pm0 = {pm0} outside [GATMN, GATMX] = [{}, {}]", p.gatmn, p.gatmx),
            });
        };
        if !at.pe0.is_finite() {
            return Err(InitError::Internal(format!("WPIDHY: no initial electrical power ({})", at.pe0)));
        }
        let curve = Side::of(g0, p.g1, p.g2);
        let power = curve.polyline(g0, &pts);
        let sides = [Side::Inside, Side::Inside, curve, Side::of(power, p.pmin, p.pmax)];
        let gov = Wpidhy { p, pref: at.pe0, sides };
        Ok((gov, vec![0.0, 0.0, 0.0, 0.0, 0.0, g0, 3.0 * power, power, g0]))
    }

    /// The controller's first output, eq. 3, and its second lag's input.
    #[inline]
    fn pid<T: Scalar>(&self, u: T, xi: T, xd: T) -> T {
        let p = &self.p;
        let kp = p.kp - p.ta * p.ki;
        let kd = p.kd - p.ta * p.kp + p.ta * p.ta * p.ki;
        u * kp + xi + (u - xd) * (kd / p.ta)
    }

    /// The gate servo's free rate `(x3 − xb)/Tb` (eq. 5).
    #[inline]
    fn rate<T: Scalar>(&self, v: &[T]) -> T {
        (v[X3] - v[XB]) / self.p.tb
    }

    /// The turbine's power before its clamp, `xw − 2p` (eq. 7–8).
    #[inline]
    fn turbine<T: Scalar>(&self, v: &[T]) -> T {
        v[XW] - self.sides[CURVE].polyline(v[G], &points(&self.p)) * 2.0
    }
}

/// The gate-to-power table as four points.
fn points(p: &WpidhyParams) -> [(f64, f64); 4] {
    [(p.g0, 0.0), (p.g1, p.p1), (p.g2, p.p2), (1.0, p.p3)]
}

impl Model for Wpidhy {
    fn kind(&self) -> &'static str {
        SPEC.name
    }

    fn states(&self) -> &'static [&'static str] {
        &["x1", "xi", "xd", "x3", "xb", "gi", "xw"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pm", "g"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["dw", "Pe"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "TREG dx1/dt = REG·(Pe − Pref) − x1 (feedback, WPIDHY eq. 1)",
            "dxi/dt = KI·(x1 − Δω) (PID integrator, eq. 3)",
            "TA dxd/dt = u − xd (derivative filter, eq. 3)",
            "TA dx3/dt = ya − x3 (second controller lag, eq. 4)",
            "TB dxb/dt = x3 − xb (gate servo derivative lag, eq. 5)",
            "dgi/dt = clamp((x3 − xb)/TB, VELMN, VELMX) (gate integrator, eq. 6)",
            "(TW/2) dxw/dt = 3p(g) − xw (water column, eq. 7–8)",
            "0 = Pm − (clamp(xw − 2p(g), PMIN, PMAX) − D·Δω) (turbine power, eq. 9)",
            "0 = g − clamp(gi, GATMN, GATMX) (gate limit, eq. 6)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let s = &self.sides;
        out[X1] = ((v[PE] - c::<T>(self.pref)) * p.reg - v[X1]) / p.treg;
        let u = v[X1] - v[DW];
        out[XI] = u * p.ki;
        out[XD] = (u - v[XD]) / p.ta;
        out[X3] = (self.pid(u, v[XI], v[XD]) - v[X3]) / p.ta;
        let w = self.rate(v);
        out[XB] = w;
        out[GI] = s[RATE].clamp(w, c(p.velmn), c(p.velmx));
        let power = s[CURVE].polyline(v[G], &points(p));
        out[XW] = (power * 3.0 - v[XW]) / (0.5 * p.tw);
        out[PM] = v[PM] - (s[POWER].clamp(self.turbine(v), c(p.pmin), c(p.pmax)) - v[DW] * p.d);
        out[G] = v[G] - s[GATE].clamp(v[GI], c(p.gatmn), c(p.gatmx));
    }

    fn n_guards(&self) -> usize {
        8
    }

    /// Two guards per band ([`BANDS`] order, models/blocks/breakpoints.rs): the rate `w` against the velocity
    /// limits, `gi` against the gate limits, `g` against `G1`, `G2`, `xw − 2p` against the power
    /// limits.
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let p = &self.p;
        let probes =
            [(self.rate(v), p.velmn, p.velmx), (v[GI], p.gatmn, p.gatmx), (v[G], p.g1, p.g2), (self.turbine(v), p.pmin, p.pmax)];
        breakpoints::guards(&self.sides, &probes, out);
    }

    fn cross(&mut self, k: usize, _v: &mut [f64]) -> String {
        breakpoints::cross(&mut self.sides, k, &BANDS)
    }

    fn mode(&self) -> &'static str {
        match (self.sides[RATE], self.sides[GATE]) {
            (_, Side::Above) => "gate at GATMX",
            (_, Side::Below) => "gate at GATMN",
            (Side::Above, _) => "opening at VELMX",
            (Side::Below, _) => "closing at VELMN",
            _ => "free",
        }
    }

    fn set(&mut self, param: usize, value: f64) -> bool {
        self.p.set_or_reference(param, value, &mut self.pref)
    }

    fn get(&self, param: usize) -> Option<f64> {
        self.p.get_or_reference(param, self.pref)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::{model_jacobian_mismatch, own_residual};

    /// The benchmark's DYR values (PSS/E ThreeBus_WPIDHY.dyr).
    fn benchmark() -> WpidhyParams {
        WpidhyParams::from_slice(&[
            0.01, -0.05, 3.0, 0.5, 3.0, 0.02, 0.01, 0.025, -0.025, 1.0, 0.2, 3.25, 52001.0, 0.0, 0.0, 0.12, 0.545, 0.4,
            0.827, 0.83, 1.0,
        ])
        .expect("21 values")
    }

    fn start(pm0: f64) -> GovernorStart {
        GovernorStart { pm0, pe0: pm0 }
    }

    fn local(own: &[f64], dw: f64, pe: f64) -> Vec<f64> {
        own.iter().copied().chain([dw, pe]).collect()
    }

    #[test]
    fn parameters_are_in_dyr_order() {
        let p = benchmark();
        assert_eq!((p.treg, p.reg, p.tb, p.velmn, p.tw, p.pmax, p.d, p.p3), (0.01, -0.05, 0.01, -0.025, 3.25, 52001.0, 0.0, 1.0));
        assert_eq!(PREF, 21);
    }

    #[test]
    fn initialisation_is_a_steady_state_on_every_segment() {
        // The benchmark's Pm0 = 0.7 lies on the middle segment: g0 = 0.545 + 0.3/0.43·0.282.
        let (_, own) = Wpidhy::init(benchmark(), start(0.7)).expect("inside limits");
        assert!((own[G] - 0.741_744_186_046_511_5).abs() < 1e-15, "{}", own[G]);
        for pm0 in [0.2, 0.6, 0.9] {
            let (gov, own) = Wpidhy::init(benchmark(), start(pm0)).expect("inside limits");
            for (i, r) in own_residual(&gov, &local(&own, 0.0, pm0)).iter().enumerate() {
                assert!(r.abs() < 1e-14, "Pm0 {pm0}, equation {i}: {r}");
            }
        }
    }

    #[test]
    fn steady_state_is_the_droop_line() {
        // At a held Δω the governor rests where u = 0, x1 = Δω: the electrical power is
        // Pref + Δω/REG (REG < 0: less power above nominal speed), for any gate (the benchmark's D is 0).
        let (gov, own) = Wpidhy::init(benchmark(), start(0.6)).expect("inside limits");
        for dw in [-0.002, 0.001] {
            let mut v = local(&own, dw, 0.6 + dw / -0.05);
            v[X1] = dw;
            for (i, r) in own_residual(&gov, &v).iter().enumerate() {
                assert!(r.abs() < 1e-13, "Δω {dw}, equation {i}: {r}");
            }
        }
    }

    #[test]
    fn initial_point_outside_its_limits_or_a_falling_table_is_refused() {
        let mut p = benchmark();
        p.gatmx = 0.7;
        assert!(matches!(Wpidhy::init(p, start(0.7)), Err(InitError::OutsideLimits { param: "GATMX", .. })));
        let mut p = benchmark();
        p.pmax = 0.5;
        assert!(matches!(Wpidhy::init(p, start(0.7)), Err(InitError::OutsideLimits { param: "PMAX", .. })));
        let mut p = benchmark();
        p.g2 = 0.5;
        assert!(matches!(Wpidhy::init(p, start(0.7)), Err(InitError::Parameters { param: "G1", .. })));
    }

    #[test]
    fn jacobian_matches_finite_differences_on_every_side() {
        // PMAX 1.2 rather than the benchmark's 52001, whose size would swamp the differences.
        let (gov, _) = Wpidhy::init(WpidhyParams { pmax: 1.2, ..benchmark() }, start(0.7)).expect("inside limits");
        let v = [0.013, 0.02, 0.004, 0.03, 0.01, 0.8, 1.9, 0.66, 0.79, -0.012, 0.6];
        for side in [Side::Below, Side::Inside, Side::Above] {
            for k in 0..4 {
                let mut sides = gov.sides;
                sides[k] = side;
                let err = model_jacobian_mismatch(&Wpidhy { sides, ..gov.clone() }, &v);
                assert!(err < 1e-8, "{} {side:?}: {err}", BANDS[k]);
            }
        }
    }

    #[test]
    fn the_rate_limit_and_the_gate_limit_switch_on_their_guards() {
        let (mut gov, own) = Wpidhy::init(benchmark(), start(0.7)).expect("inside limits");
        let mut v = local(&own, 0.0, 0.7);
        v[X3] = 0.01; // rate 0.01/0.01 = 1 pu/s, above VELMX
        let mut g = [0.0; 8];
        gov.guards(&v, &mut g);
        assert!(g[1] < 0.0 && g.iter().enumerate().all(|(k, x)| k == 1 || *x > 0.0), "{g:?}");
        assert_eq!(gov.cross(1, &mut v), "gate rate between → above");
        assert_eq!(gov.mode(), "opening at VELMX");
        let mut out = [0.0; 9];
        gov.residual(&v, &mut out);
        assert_eq!(out[GI], 0.025);
        gov.cross(3, &mut v);
        assert_eq!(gov.mode(), "gate at GATMX");
    }
}
