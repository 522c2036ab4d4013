//! PSS/E HYGOV2: hydro turbine and governor with a speed PI, a governor integrator, a gate
//! servo and a first-order turbine (docs/models.md, HYGOV2).
//!
//! States `xi` (speed PI integrator), `xa` (governor integrator), `xb` (lag of the gate
//! velocity lead–lag), `xr` (lag of the transient-droop washout), `g` (gate), `xt` (turbine
//! lag); algebraic `Pm`; input `Δω`.
//!
//! ```text
//! ε     = Pref − (KP·Δω + xi) − R·g − RTEMP·(g − xr)                  (eq. 1: PI on speed, droop feedbacks)
//! dxi/dt = KI·Δω                                                     (eq. 2: (KP + KI/s) on Δω)
//! dxa/dt = (KA/T3)·ε ;  u = xa + (KA·T1/T3)·ε                        (eq. 3: KA(1 + sT1)/(sT3))
//! T4 dxb/dt = u − xb ;  w = xb + (T2/T4)(u − xb)                     (eq. 4: (1 + sT2)/(1 + sT4), the gate velocity)
//! dg/dt = clamp(w, ±VELM), non-windup g ∈ [GMIN, GMAX]               (eq. 5: the gate integrator)
//! TR dxr/dt = g − xr                                                 (eq. 6: RTEMP·sTR/(1 + sTR) = RTEMP·(g − xr))
//! T6 dxt/dt = g − xt                                                 (eq. 7)
//! Pm    = PMAX·(xt + (T5/T6)(xt − g))                                (eq. 8: PMAX(1 − sT5)/(1 + sT6))
//! ```
//!
//! At rest `ε = 0` and `KI·Δω = 0`: with `KI > 0` the unit is isochronous (`Δω = 0`, the gate
//! wherever `xi` leaves it); with `KI = 0` the droop line is `KP·Δω = Pref − R·g`. The turbine
//! is the rigid column's linear form (`T5 = Tw`, `T6 = Tw/2`), no travelling wave. The rate and
//! position limits of the gate are hybrid modes as HYGOV's (models.md §0.3): rate-limited
//! `dg/dt = ±VELM` exactly, at a position limit `dg/dt = 0` with `g` on the bound. The
//! integrators before the gate (`xi`, `xa`) have no limit of their own, as in PSS/E's drawing.

use super::spec::{self, Build, GovernorStart, InitError, Kind, Limits, ModelSpec, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// HYGOV2 parameters, PSS/E DYR order, on the unit's rating.
    pub struct Hygov2Params {
        kp: "KP" | "Kp", PerUnit, NonNegative, "proportional gain of the speed PI";
        ki: "KI" | "Ki", InverseTime, NonNegative, "integral gain of the speed PI";
        ka: "KA" | "Ka", PerUnit, Positive, "governor gain";
        t1: "T1", Time, NonNegative, "governor lead time constant";
        t2: "T2", Time, NonNegative, "gate velocity lead time constant";
        t3: "T3", Time, Positive, "governor integrator time constant";
        t4: "T4", Time, Positive, "gate velocity lag time constant";
        t5: "T5", Time, NonNegative, "turbine (water inertia) lead time constant";
        t6: "T6", Time, Positive, "turbine lag time constant";
        tr: "TR" | "Tr", Time, Positive, "transient droop (washout) time constant";
        rtemp: "RTEMP" | "Rtemp" | "r", PerUnit, NonNegative, "temporary droop";
        r: "R", PerUnit, NonNegative, "permanent droop";
        velm: "VELM" | "VGMAX" | "Vgmax", Rate, Positive, "gate velocity limit";
        gmax: "GMAX" | "Gmax", PerUnit, Any, "maximum gate opening";
        gmin: "GMIN" | "Gmin", PerUnit, Any, "minimum gate opening";
        pmax: "PMAX" | "Pmax", PerUnit, Positive, "turbine power at full gate (the gate-to-power gain)";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "hygov2",
    dyr: &["HYGOV2"],
    dyr_icons: &[],
    kind: Kind::Governor,
    params: Hygov2Params::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "GMIN", hi: "GMAX", zero_hi_computed: false }],
    variables: &["xi", "xa", "xb", "xr", "g", "xt", "Pm"],
    channels: &[("gate", "g")],
    source_reactance: None,
    grid_following: false,
    reference: Some("Pref"),
    doc: "docs/models.md, HYGOV2",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, Hygov2Params::from_slice)?;
    let (gov, own) = Hygov2::init(p, at.pm0)?;
    Ok(Started::new(Device::Hygov2(gov), own))
}

/// Index of the reference `Pref` in [`Model::set`]: right after the parameters.
pub const PREF: usize = Hygov2Params::COUNT;

pub use super::blocks::gate::GateMode;
use super::blocks::gate::GateLimits;

/// A HYGOV2 instance.
#[derive(Debug, Clone)]
pub struct Hygov2 {
    /// Parameters.
    pub p: Hygov2Params,
    /// The gate reference, set at initialisation (`Pref = R·g0`).
    pub pref: f64,
    /// Gate limit mode.
    pub mode: GateMode,
}

/// Local indices.
const XI: usize = 0;
const XA: usize = 1;
const XB: usize = 2;
const XR: usize = 3;
const G: usize = 4;
const XT: usize = 5;
const PM: usize = 6;
const DW: usize = 7;

impl Hygov2 {
    /// Initialises at `Δω = 0` for `pm0`: the gate `g0 = Pm0/PMAX` (it must lie in
    /// `[GMIN, GMAX]`, a round-off outside puts it on the bound), `xi = xa = xb = 0`,
    /// `xr = xt = g0`, `Pref = R·g0`. Returns the instance and its own values in local order.
    pub fn init(p: Hygov2Params, pm0: f64) -> Result<(Hygov2, Vec<f64>), InitError> {
        let gate = pm0 / p.pmax;
        let Some(g0) = spec::in_band(gate, p.gmin, p.gmax) else {
            return Err(InitError::OutsideLimits {
                param: if gate > p.gmax { "GMAX" } else { "GMIN" },
                reason: format!(
                    "HYGOV2 gate g0 = Pm0/PMAX = {gate} for Pm0 = {pm0} outside [GMIN, GMAX] = [{}, {}]",
                    p.gmin, p.gmax
                ),
            });
        };
        let gov = Hygov2 { pref: p.r * g0, p, mode: GateMode::Free };
        Ok((gov, vec![0.0, 0.0, 0.0, g0, g0, g0, p.pmax * g0]))
    }

    /// The governor's error `ε` (eq. 1).
    #[inline]
    fn error<T: Scalar>(&self, v: &[T]) -> T {
        let p = &self.p;
        c::<T>(self.pref) - (v[DW] * p.kp + v[XI]) - v[G] * p.r - (v[G] - v[XR]) * p.rtemp
    }

    /// The free gate velocity `w` (eq. 3–4).
    #[inline]
    fn velocity<T: Scalar>(&self, v: &[T]) -> T {
        let p = &self.p;
        let u = v[XA] + self.error(v) * (p.ka * p.t1 / p.t3);
        v[XB] + (u - v[XB]) * (p.t2 / p.t4)
    }

    /// The gate's limits: ±VELM, GMAX, GMIN.
    fn limits(&self) -> GateLimits {
        GateLimits { up: self.p.velm, down: -self.p.velm, gmax: self.p.gmax, gmin: self.p.gmin }
    }
}

impl Model for Hygov2 {
    fn kind(&self) -> &'static str {
        SPEC.name
    }

    fn states(&self) -> &'static [&'static str] {
        &["xi", "xa", "xb", "xr", "g", "xt"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pm"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["dw"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "dxi/dt = KI·Δω (speed PI integrator, HYGOV2 eq. 2)",
            "dxa/dt = (KA/T3)·ε (governor integrator, eq. 1 and 3)",
            "T4 dxb/dt = xa + (KA·T1/T3)·ε − xb (gate velocity lead–lag, eq. 4)",
            "TR dxr/dt = g − xr (transient droop washout, eq. 6)",
            "dg/dt = clamp(w, ±VELM), g ∈ [GMIN, GMAX] (gate, eq. 5)",
            "T6 dxt/dt = g − xt (turbine lag, eq. 7)",
            "0 = Pm − PMAX·(xt + (T5/T6)(xt − g)) (turbine power, eq. 8)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let e = self.error(v);
        out[XI] = v[DW] * p.ki;
        out[XA] = e * (p.ka / p.t3);
        let u = v[XA] + e * (p.ka * p.t1 / p.t3);
        out[XB] = (u - v[XB]) / p.t4;
        out[XR] = (v[G] - v[XR]) / p.tr;
        out[G] = self.mode.rate(|| self.velocity(v), &self.limits());
        out[XT] = (v[G] - v[XT]) / p.t6;
        out[PM] = v[PM] - (v[XT] + (v[XT] - v[G]) * (p.t5 / p.t6)) * p.pmax;
    }

    fn n_guards(&self) -> usize {
        4
    }

    /// Guards (positive while the mode holds), with `w` the free velocity: Free: `VELM − w`,
    /// `w + VELM`, `GMAX − g`, `g − GMIN`; RateUp: `w − VELM`, `GMAX − g`; RateDown:
    /// `−VELM − w`, `g − GMIN`; AtMax: `w`; AtMin: `−w`.
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        out[..4].copy_from_slice(&self.mode.guards(self.velocity(v), v[G], &self.limits()));
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let from = self.mode;
        let to = from.cross(k, &mut v[G], &self.limits());
        self.mode = to;
        format!("gate {} → {}", mode_name(from), mode_name(to))
    }

    fn mode(&self) -> &'static str {
        mode_name(self.mode)
    }

    fn set(&mut self, param: usize, value: f64) -> bool {
        self.p.set_or_reference(param, value, &mut self.pref)
    }

    fn get(&self, param: usize) -> Option<f64> {
        self.p.get_or_reference(param, self.pref)
    }
}

fn mode_name(m: GateMode) -> &'static str {
    match m {
        GateMode::Free => "free",
        GateMode::RateUp => "opening at +VELM",
        GateMode::RateDown => "closing at −VELM",
        GateMode::AtMax => "at GMAX",
        GateMode::AtMin => "at GMIN",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::{model_jacobian_mismatch, own_residual, transfer_at};
    use num_complex::Complex64;
    use num_dual::Dual64;

    /// Typical data (the validation case's record, tests/import/hygov2/ThreeBus_HYGOV2.dyr):
    /// KP 1, KI 0.1 /s, KA 1, T1 0.1 s, T2 0.05 s, T3 1 s, T4 0.1 s, T5 1 s (Tw), T6 0.5 s
    /// (Tw/2), TR 5 s, RTEMP 0.3, R 0.05, VELM 0.2 pu/s, GMAX 1, GMIN 0, PMAX 1.
    fn typical() -> Hygov2Params {
        Hygov2Params::from_slice(&[1.0, 0.1, 1.0, 0.1, 0.05, 1.0, 0.1, 1.0, 0.5, 5.0, 0.3, 0.05, 0.2, 1.0, 0.0, 1.0])
            .expect("16 values")
    }

    fn with_ki(ki: f64) -> Hygov2Params {
        Hygov2Params { ki, ..typical() }
    }

    fn at_rest(gov: &Hygov2, own: &[f64], dw: f64) -> Vec<f64> {
        own_residual(gov, &own.iter().copied().chain([dw]).collect::<Vec<_>>())
    }

    #[test]
    fn parameters_are_in_dyr_order() {
        let p = typical();
        assert_eq!(
            SPEC.params.iter().map(|s| s.name).collect::<Vec<_>>(),
            ["KP", "KI", "KA", "T1", "T2", "T3", "T4", "T5", "T6", "TR", "RTEMP", "R", "VELM", "GMAX", "GMIN", "PMAX"]
        );
        assert_eq!((p.kp, p.ki, p.t3, p.t5, p.tr, p.rtemp, p.r, p.velm, p.gmin, p.pmax), (1.0, 0.1, 1.0, 1.0, 5.0, 0.3, 0.05, 0.2, 0.0, 1.0));
        assert!(Hygov2Params::from_slice(&[0.0; 15]).is_none());
        assert_eq!(PREF, 16);
    }

    #[test]
    fn initialisation_is_a_steady_state_from_zero_to_full_gate() {
        let mut p = typical();
        p.pmax = 1.25;
        for pm0 in [0.0, 0.3, 0.7, 1.25] {
            let (gov, own) = Hygov2::init(p, pm0).expect("inside limits");
            assert!((own[G] - pm0 / 1.25).abs() < 1e-15 && (own[PM] - pm0).abs() < 1e-15 && gov.pref == 0.05 * own[G]);
            for (i, r) in at_rest(&gov, &own, 0.0).iter().enumerate() {
                assert!(r.abs() < 1e-15, "Pm0 {pm0}, equation {i}: {r}");
            }
        }
        // A power flow's round-off past a limit starts the gate on it (spec::in_band).
        for (pm0, bound) in [(1.25 * (1.0 + 1e-12), 1.0), (-1e-13, 0.0)] {
            let (gov, own) = Hygov2::init(p, pm0).expect("a round-off outside");
            assert_eq!(own[G], bound);
            assert!(at_rest(&gov, &own, 0.0).iter().all(|r| r.abs() < 1e-15));
        }
    }

    #[test]
    fn initial_gate_outside_its_limits_is_refused() {
        let err = Hygov2::init(typical(), 1.01).expect_err("g0 = 1.01 > GMAX");
        assert!(matches!(err, InitError::OutsideLimits { param: "GMAX", .. }), "{err:?}");
        let p = Hygov2Params { gmin: 0.1, ..typical() };
        let err = Hygov2::init(p, 0.05).expect_err("g0 = 0.05 < GMIN");
        assert!(matches!(err, InitError::OutsideLimits { param: "GMIN", .. }), "{err:?}");
    }

    #[test]
    fn steady_state_is_isochronous_with_ki_and_the_droop_line_without() {
        // KI = 0: at a held Δω the governor rests where ε = 0, KP·Δω = Pref − R·g: the gate
        // g = g0 − (KP/R)·Δω, Pm = PMAX·g (xr = xt = g, xa = xb = 0). The droop in power is
        // R/KP per unit of PMAX.
        let p = with_ki(0.0);
        let (gov, own) = Hygov2::init(p, 0.6).expect("inside limits");
        for dw in [-0.004, -0.001, 0.002] {
            let g = own[G] - dw * p.kp / p.r;
            let v = [0.0, 0.0, 0.0, g, g, g, p.pmax * g, dw];
            for (i, r) in own_residual(&gov, &v).iter().enumerate() {
                assert!(r.abs() < 1e-15, "Δω {dw}, equation {i}: {r}");
            }
            let droop = -dw / ((p.pmax * g - 0.6) / p.pmax);
            assert!((droop - p.r / p.kp).abs() < 1e-12, "droop {droop}");
        }
        // KI > 0: a held Δω ≠ 0 is no steady state (xi keeps integrating), while at Δω = 0 any
        // gate is one once xi = Pref − R·g takes up the difference.
        let (gov, own) = Hygov2::init(typical(), 0.6).expect("inside limits");
        let mut v: Vec<f64> = own.iter().copied().chain([0.001]).collect();
        assert!((own_residual(&gov, &v)[XI] - 1e-4).abs() < 1e-18);
        let g = 0.45;
        v = vec![gov.pref - 0.05 * g, 0.0, 0.0, g, g, g, g, 0.0];
        assert!(own_residual(&gov, &v).iter().all(|r| r.abs() < 1e-15));
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        let (gov, _) = Hygov2::init(typical(), 0.6).expect("inside limits");
        let v = [0.013, -0.02, 0.031, 0.58, 0.61, 0.57, 0.6, -0.004];
        for mode in [GateMode::Free, GateMode::RateUp, GateMode::RateDown, GateMode::AtMax, GateMode::AtMin] {
            let err = model_jacobian_mismatch(&Hygov2 { mode, ..gov.clone() }, &v);
            assert!(err < 1e-8, "{mode:?}: {err}");
        }
    }

    /// `ΔPm/Δω(s)` from the block diagram with the gate free: with `A = KA(1 + sT1)(1 + sT2)/
    /// (T3·s²·(1 + sT4))` the path to the gate, `F = R + RTEMP·sTR/(1 + sTR)` its feedback,
    /// `G = −PMAX·(1 − sT5)/(1 + sT6) · (KP + KI/s)·A/(1 + A·F)`, as num/den polynomials.
    fn closed_form(p: &Hygov2Params, s: Complex64) -> (Complex64, Complex64) {
        let one = Complex64::new(1.0, 0.0);
        let n1 = (one + s * p.t1) * (one + s * p.t2);
        let servo = s * s * p.t3 * (one + s * p.t4) * (one + s * p.tr);
        let feedback = p.r * (one + s * p.tr) + s * (p.rtemp * p.tr);
        let den = s * (one + s * p.t6) * (servo + n1 * feedback * p.ka);
        let num = -(one - s * p.t5) * n1 * (s * p.kp + p.ki) * (one + s * p.tr) * (p.pmax * p.ka);
        (num, den)
    }

    #[test]
    fn linearisation_is_the_transfer_function_of_the_block_diagram() {
        for p in [typical(), with_ki(0.0), Hygov2Params { t1: 0.0, t2: 0.0, t5: 0.0, ..typical() }] {
            let (gov, own) = Hygov2::init(p, 0.6).expect("inside limits");
            let v: Vec<f64> = own.iter().copied().chain([0.0]).collect();
            for s in [0.01, 0.3, 1.0, 4.0, 25.0] {
                let got = transfer_at(&gov, &v, DW, PM, s);
                let (num, den) = closed_form(&p, Complex64::new(s, 0.0));
                let want = (num / den).re;
                assert!((got - want).abs() < 1e-10 * (1.0 + want.abs()), "s {s}: {got} against {want}");
            }
        }
    }

    /// The governor's state matrix (`Pm` eliminated) with a rotor `2H·dΔω/dt = Pm − Pm0 −
    /// D·Δω` appended as the seventh state.
    fn loop_matrix(gov: &Hygov2, v: &[f64], h: f64, d: f64) -> faer::Mat<f64> {
        let n = v.len();
        let jac: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                let vd: Vec<Dual64> = v.iter().enumerate().map(|(j, &x)| Dual64::new(x, f64::from(j == k))).collect();
                let mut out = [Dual64::from(0.0); 7];
                gov.residual(&vd, &mut out);
                out.iter().map(|o| o.eps).collect()
            })
            .collect(); // jac[k][i] = ∂out_i/∂v_k
        // Pm = −(∂g/∂x·x + ∂g/∂Δω·Δω)/(∂g/∂Pm): its row of the rotor, d(Pm)/d(var).
        let pm_of = |k: usize| -jac[k][PM] / jac[PM][PM];
        let mut a = vec![0.0; 49];
        for i in 0..6 {
            for (k, col) in [XI, XA, XB, XR, G, XT, DW].into_iter().enumerate() {
                a[i * 7 + k] = jac[col][i] + jac[PM][i] * pm_of(col);
            }
        }
        for (k, col) in [XI, XA, XB, XR, G, XT, DW].into_iter().enumerate() {
            a[42 + k] = pm_of(col) / (2.0 * h);
        }
        a[48] -= d / (2.0 * h);
        faer::Mat::from_fn(7, 7, |i, j| a[i * 7 + j])
    }

    #[test]
    fn the_governor_and_a_rotor_have_the_closed_form_characteristic_polynomial() {
        // Closed loop: (2H·s + D)·den(s) − num(s) = 0, degree 7 (six governor states and the
        // rotor): every eigenvalue of the linearised loop is a root of it.
        let (h, d) = (4.0, 1.0);
        for p in [typical(), with_ki(0.0), Hygov2Params { rtemp: 0.0, t1: 0.3, t2: 0.0, ..typical() }] {
            let (gov, own) = Hygov2::init(p, 0.6).expect("inside limits");
            let v: Vec<f64> = own.iter().copied().chain([0.0]).collect();
            // faer directly: the models layer does not reach up to `linear`.
            let ev: Vec<(f64, f64)> = loop_matrix(&gov, &v, h, d)
                .eigenvalues()
                .expect("eigenvalues")
                .iter()
                .map(|c| (c.re, c.im))
                .collect();
            assert_eq!(ev.len(), 7);
            let char = |s: Complex64| {
                let (num, den) = closed_form(&p, s);
                (s * (2.0 * h) + d) * den - num
            };
            for &(re, im) in &ev {
                // The Newton step |P/P'| is the distance to the nearest root of P.
                let s = Complex64::new(re, im);
                let step = 1e-6 * (1.0 + s.norm());
                let slope = (char(s + step) - char(s - step)) / (2.0 * step);
                let distance = (char(s) / slope).norm();
                assert!(distance < 1e-9 * (1.0 + s.norm()), "λ {s}: {distance:e} from a root");
            }
        }
    }

    #[test]
    fn the_gate_holds_its_rate_and_position_limits() {
        let (mut gov, own) = Hygov2::init(typical(), 0.6).expect("inside limits");
        let mut v: Vec<f64> = own.iter().copied().chain([-0.05]).collect();
        // A 5 % speed drop with the governor integrator at 0.5: u = 0.5 + 0.1·0.05, and the
        // lead–lag's first response w = (T2/T4)·u = 0.2525 exceeds VELM = 0.2.
        v[XA] = 0.5;
        let mut g = [0.0; 4];
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0 && g[2] > 0.0 && g[3] > 0.0, "{g:?}");
        assert_eq!(gov.cross(0, &mut v), "gate free → opening at +VELM");
        assert_eq!(own_residual(&gov, &v)[G], 0.2, "dg/dt = VELM exactly");
        gov.guards(&v, &mut g);
        assert!(g[0] > 0.0, "stays rate-limited while w > VELM: {g:?}");
        v[G] = 1.0;
        gov.guards(&v, &mut g);
        assert!(g[1] <= 0.0);
        gov.cross(1, &mut v);
        assert_eq!((gov.mode, v[G]), (GateMode::AtMax, 1.0));
        assert_eq!(own_residual(&gov, &v)[G], 0.0, "held on GMAX");
        // The governor integrator keeps integrating at the limit (no limit of its own), and the
        // gate leaves GMAX when the velocity demand turns negative.
        assert!(own_residual(&gov, &v)[XA] != 0.0);
        v[XA] = -0.5;
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0);
        assert_eq!(gov.cross(0, &mut v), "gate at GMAX → free");
        gov.guards(&v, &mut g);
        assert!(g[1] < 0.0, "closing faster than VELM: {g:?}");
        assert_eq!(gov.cross(1, &mut v), "gate free → closing at −VELM");
        assert_eq!(own_residual(&gov, &v)[G], -0.2);
        v[G] = -1e-12;
        gov.cross(1, &mut v);
        assert_eq!((gov.mode, v[G]), (GateMode::AtMin, 0.0));
    }

    #[test]
    fn set_and_get_by_dyr_index_then_pref() {
        let (mut gov, _) = Hygov2::init(typical(), 0.5).expect("inside limits");
        assert_eq!(gov.get(PREF), Some(0.025));
        assert!(gov.set(11, 0.04) && gov.p.r == 0.04 && gov.get(11) == Some(0.04));
        assert!(gov.set(PREF, 0.03) && gov.get(PREF) == Some(0.03));
        assert!(!gov.set(PREF + 1, 0.0) && gov.get(PREF + 1).is_none());
    }
}
