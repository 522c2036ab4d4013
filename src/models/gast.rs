//! PSS/E GAST: gas turbine–governor (reference models.md §3.5).
//!
//! States `x1` (fuel valve), `x2` (fuel system), `x3` (load-limit / exhaust measurement);
//! algebraic `Pm`; input `Δω`.
//!
//! ```text
//! u         = min(P_ref − Δω/R, AT + KT·(AT − x3))     (eq. 1: low-value gate)
//! T1 dx1/dt = u − x1,  non-windup x1 ∈ [VMIN, VMAX]   (eq. 2: fuel valve)
//! T2 dx2/dt = x1 − x2                                 (eq. 3: fuel system)
//! T3 dx3/dt = x2 − x3                                 (eq. 4: load-limit measurement)
//! Pm        = x2 − Dturb·Δω                           (eq. 5)
//! ```
//!
//! The low-value gate is a static `min` inside the residual (the active branch gives the
//! Jacobian; models.md §11.2); the valve limit is non-windup, a hybrid mode with guards. At
//! steady state on the load limit `x3 = u = AT`, so `Pm` is capped at `AT − Dturb·Δω`. All time
//! constants are positive (the catalogue refuses 0). `P_ref = Pm0` (power units).

use super::spec::{self, Build, GovernorStart, InitError, Kind, Limits, ModelSpec, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// GAST parameters, PSS/E DYR order, on the unit's rating.
    pub struct GastParams {
        r: "R", PerUnit, Positive, "droop";
        t1: "T1", Time, Positive, "fuel valve time constant";
        t2: "T2", Time, Positive, "fuel system time constant";
        t3: "T3", Time, Positive, "load-limit time constant";
        at: "AT", PerUnit, Any, "ambient load limit";
        kt: "KT", PerUnit, NonNegative, "load-limit gain";
        vmax: "VMAX", PerUnit, Any, "maximum valve position";
        vmin: "VMIN", PerUnit, Any, "minimum valve position";
        dturb: "Dturb", PerUnit, NonNegative, "turbine damping";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "gast",
    dyr: &["GAST"],
    dyr_icons: &[],
    kind: Kind::Governor,
    params: GastParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "VMIN", hi: "VMAX", zero_hi_computed: false }],
    variables: &["x1", "x2", "x3", "Pm"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: Some("Pref"),
    doc: "docs/models.md, GAST",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, GastParams::from_slice)?;
    let (gov, own) = Gast::init(p, at.pm0)?;
    Ok(Started::new(Device::Gast(gov), own))
}

impl spec::LimitError for GastInitError {
    fn param(&self) -> &'static str {
        GastInitError::param(self)
    }
}

/// Where the valve `x1` is (non-windup limit, models.md §0.3).
pub use super::nonwindup::Limit as ValveMode;

/// Why a GAST cannot start at the requested power.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GastInitError {
    /// The valve the power needs, `x1 = Pm0`, lies outside `[VMIN, VMAX]`.
    #[error("GAST valve x1 = Pm0 = {value} outside [VMIN, VMAX] = [{lo}, {hi}]")]
    OutsideValveLimits {
        /// The valve position the power needs.
        value: f64,
        /// VMIN.
        lo: f64,
        /// VMAX.
        hi: f64,
    },
    /// `Pm0 > AT`: the load limit would be active at `t = 0`.
    #[error("GAST Pm0 = {value} above the ambient load limit AT = {at}")]
    AboveLoadLimit {
        /// Pm0.
        value: f64,
        /// AT.
        at: f64,
    },
}

impl GastInitError {
    /// Catalogue name of the parameter the initial point violates.
    pub fn param(&self) -> &'static str {
        match *self {
            GastInitError::OutsideValveLimits { value, hi, .. } => {
                if value > hi {
                    "VMAX"
                } else {
                    "VMIN"
                }
            }
            GastInitError::AboveLoadLimit { .. } => "AT",
        }
    }
}

/// Index of `P_ref` in [`Model::set`]: right after the parameters.
pub const PREF: usize = GastParams::COUNT;

/// A GAST instance.
#[derive(Debug, Clone)]
pub struct Gast {
    /// Parameters.
    pub p: GastParams,
    /// Load reference, set at initialisation (`P_ref = Pm0`), pu power.
    pub pref: f64,
    /// Valve limit mode.
    pub mode: ValveMode,
}

impl Gast {
    /// Initialises for mechanical power `pm0` at `Δω = 0` (models.md §3.5, "Init"):
    /// `x1 = x2 = x3 = Pm0`, `P_ref = Pm0`; refuses `Pm0 > AT` and `Pm0 ∉ [VMIN, VMAX]`.
    /// `Pm0 = AT` is admitted (both branches of the gate start equal). Returns the instance and
    /// `[x1, x2, x3, Pm]`.
    pub fn init(p: GastParams, pm0: f64) -> Result<(Gast, Vec<f64>), GastInitError> {
        let Some(pm0) = spec::in_band(pm0, p.vmin, p.vmax) else {
            return Err(GastInitError::OutsideValveLimits { value: pm0, lo: p.vmin, hi: p.vmax });
        };
        if pm0 > p.at {
            return Err(GastInitError::AboveLoadLimit { value: pm0, at: p.at });
        }
        let gov = Gast { p, pref: pm0, mode: ValveMode::Free };
        Ok((gov, vec![pm0; 4]))
    }

    /// The low-value gate output `u` of eq. 1.
    #[inline]
    fn gate<T: Scalar>(&self, x3: T, dw: T) -> T {
        let p = &self.p;
        let speed = c::<T>(self.pref) - dw / p.r;
        let load = c::<T>(p.at) + (c::<T>(p.at) - x3) * p.kt;
        if speed.re() <= load.re() { speed } else { load }
    }

    /// True when the load-limit branch of the gate is the active one at `v`.
    pub fn load_limited(&self, v: &[f64]) -> bool {
        let p = &self.p;
        self.pref - v[4] / p.r > p.at + (p.at - v[2]) * p.kt
    }

    /// Free valve rate, eq. 2.
    #[inline]
    fn valve_rate<T: Scalar>(&self, v: &[T]) -> T {
        (self.gate(v[2], v[4]) - v[0]) / self.p.t1
    }
}

impl Model for Gast {
    fn kind(&self) -> &'static str {
        "gast"
    }

    fn states(&self) -> &'static [&'static str] {
        &["x1", "x2", "x3"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pm"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["dw"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "T1 dx1/dt = min(P_ref − Δω/R, AT + KT(AT − x3)) − x1, non-windup x1 ∈ [VMIN, VMAX] (fuel valve, models.md §3.5)",
            "T2 dx2/dt = x1 − x2 (fuel system, §3.5)",
            "T3 dx3/dt = x2 − x3 (load-limit measurement, §3.5)",
            "0 = Pm − (x2 − Dturb·Δω) (turbine power, §3.5)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let (x1, x2, x3, pm, dw) = (v[0], v[1], v[2], v[3], v[4]);
        out[0] = self.mode.rate(self.valve_rate(v));
        out[1] = (x1 - x2) / p.t2;
        out[2] = (x2 - x3) / p.t3;
        out[3] = pm - (x2 - dw * p.dturb);
    }

    fn n_guards(&self) -> usize {
        2
    }

    /// Guards (positive while the mode holds), models.md §0.3 and §11.2, with `f` the free
    /// rate of eq. 2 (through the gate): Free: `VMAX − x1`, `x1 − VMIN`; AtMax: `f`; AtMin: `−f`.
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let p = &self.p;
        let (x1, rate) = (v[0], self.valve_rate(v));
        out[..2].copy_from_slice(&self.mode.guards(x1, rate, p.vmin, p.vmax));
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let from = self.mode;
        let to = from.cross(k, &mut v[0], self.p.vmin, self.p.vmax);
        self.mode = to;
        format!("fuel valve {} → {}", mode_name(from), mode_name(to))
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

fn mode_name(m: ValveMode) -> &'static str {
    match m {
        ValveMode::Free => "free",
        ValveMode::AtMax => "at VMAX",
        ValveMode::AtMin => "at VMIN",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::model_jacobian_mismatch;

    const MODES: [ValveMode; 3] = [ValveMode::Free, ValveMode::AtMax, ValveMode::AtMin];

    /// The typical data of models.md §3.5: R 0.05, T1 0.4, T2 0.1, T3 3, AT 0.9, KT 2, VMAX 1,
    /// VMIN −0.05, Dturb 0.
    fn typical() -> GastParams {
        GastParams::from_slice(&[0.05, 0.4, 0.1, 3.0, 0.9, 2.0, 1.0, -0.05, 0.0]).expect("9 values")
    }

    /// The typical data with turbine damping, so that the `Dturb` term is exercised.
    fn damped() -> GastParams {
        GastParams { dturb: 0.3, ..typical() }
    }

    fn residual(gov: &Gast, v: &[f64]) -> [f64; 4] {
        let mut out = [f64::NAN; 4];
        gov.residual(v, &mut out);
        out
    }

    #[test]
    fn from_slice_takes_catalogue_order() {
        let p = typical();
        assert_eq!(
            (p.r, p.t1, p.t2, p.t3, p.at, p.kt, p.vmax, p.vmin, p.dturb),
            (0.05, 0.4, 0.1, 3.0, 0.9, 2.0, 1.0, -0.05, 0.0)
        );
        assert!(GastParams::from_slice(&[0.0; 10]).is_none());
        assert_eq!(SPEC.params.len(), PREF);
    }

    #[test]
    fn initialisation_is_a_steady_state() {
        // 0.9 = AT: the reference case of models.md §12 starts with both gate branches equal.
        for pm0 in [-0.05, 0.3, 0.7, 0.9] {
            let (gov, init) = Gast::init(damped(), pm0).expect("inside limits");
            assert_eq!((&init[..], gov.pref), (&[pm0; 4][..], pm0));
            let mut v = init;
            v.push(0.0);
            for (i, r) in residual(&gov, &v).iter().enumerate() {
                assert!(r.abs() < 1e-14, "pm0 {pm0}, equation {i}: {r}");
            }
        }
    }

    #[test]
    fn init_refuses_power_outside_the_limits() {
        let p = GastParams { at: 1.2, ..typical() };
        let err = Gast::init(p, 1.05).expect_err("above VMAX");
        assert_eq!(err, GastInitError::OutsideValveLimits { value: 1.05, lo: -0.05, hi: 1.0 });
        assert_eq!(err.param(), "VMAX");
        assert_eq!(Gast::init(typical(), -0.06).expect_err("below VMIN").param(), "VMIN");
        let err = Gast::init(typical(), 0.95).expect_err("above AT");
        assert_eq!(err, GastInitError::AboveLoadLimit { value: 0.95, at: 0.9 });
        assert_eq!(err.param(), "AT");
        assert!(err.to_string().contains("AT = 0.9"), "{err}");
    }

    #[test]
    fn residual_is_the_gate_and_the_lags() {
        let (gov, _) = Gast::init(damped(), 0.7).expect("inside limits");
        // Speed branch: 0.7 + 0.004/0.05 = 0.78 < load branch 0.9 + 2(0.9 − 0.75) = 1.2.
        let v = [0.76, 0.74, 0.75, 0.745, -0.004];
        let out = residual(&gov, &v);
        assert!(!gov.load_limited(&v));
        let want = [(0.78 - 0.76) / 0.4, (0.76 - 0.74) / 0.1, (0.74 - 0.75) / 3.0, 0.745 - (0.74 + 0.3 * 0.004)];
        for i in 0..4 {
            assert!((out[i] - want[i]).abs() < 1e-12, "{i}: {} vs {}", out[i], want[i]);
        }
        // Load branch: x3 = 0.95 gives 0.9 + 2(0.9 − 0.95) = 0.8 < 0.7 + 0.02/0.05 = 1.1.
        let v = [0.85, 0.9, 0.95, 0.9, -0.02];
        assert!(gov.load_limited(&v));
        assert!((residual(&gov, &v)[0] - (0.8 - 0.85) / 0.4).abs() < 1e-12);
    }

    #[test]
    fn steady_state_droop_is_one_over_r_plus_dturb() {
        // Below the load limit, with Δω held: x1 = x2 = x3 = P_ref − Δω/R, so
        // dPm = −Δω/R − Dturb·Δω.
        let pm0 = 0.6;
        let (gov, _) = Gast::init(damped(), pm0).expect("inside limits");
        for dw in [-0.004, 0.003] {
            let x = pm0 - dw / 0.05;
            let v = [x, x, x, x - 0.3 * dw, dw];
            assert!(!gov.load_limited(&v));
            for (i, r) in residual(&gov, &v).iter().enumerate() {
                assert!(r.abs() < 1e-12, "Δω {dw}, equation {i}: {r}");
            }
        }
    }

    #[test]
    fn load_limit_caps_the_steady_power_at_at() {
        // A speed drop asking for 0.6 + 0.02/0.05 = 1.0 > AT: on the load branch,
        // x3 = AT + KT(AT − x3) gives x3 = AT, so Pm = AT − Dturb·Δω.
        let (gov, _) = Gast::init(damped(), 0.6).expect("inside limits");
        let dw = -0.02;
        let v = [0.9, 0.9, 0.9, 0.9 - 0.3 * dw, dw];
        assert!(gov.load_limited(&v));
        for (i, r) in residual(&gov, &v).iter().enumerate() {
            assert!(r.abs() < 1e-12, "equation {i}: {r}");
        }
        // What the speed branch alone would settle at is not a steady state: the gate gives
        // 0.9 + 2(0.9 − 1.0) = 0.7.
        let v = [1.0, 1.0, 1.0, 1.0 - 0.3 * dw, dw];
        assert!((residual(&gov, &v)[0] - (0.7 - 1.0) / 0.4).abs() < 1e-12);
    }

    #[test]
    fn jacobian_matches_finite_differences_on_both_gate_branches_in_every_mode() {
        use num_dual::Dual64;
        let (gov, _) = Gast::init(damped(), 0.7).expect("inside limits");
        let speed = [0.76, 0.74, 0.75, 0.745, -0.004];
        let load = [0.85, 0.9, 0.95, 0.9, -0.02];
        assert!(!gov.load_limited(&speed) && gov.load_limited(&load));
        for v in [speed, load] {
            for mode in MODES {
                let err = model_jacobian_mismatch(&Gast { mode, ..gov.clone() }, &v);
                assert!(err < 1e-7, "{mode:?} at {v:?}: {err}");
            }
        }
        // On the load branch dx1/dt depends on x3 and not on Δω; on the speed branch, the reverse.
        let sens = |v: &[f64; 5], k: usize| {
            let vd: Vec<Dual64> = (0..5).map(|j| Dual64::new(v[j], if j == k { 1.0 } else { 0.0 })).collect();
            let mut out = vec![Dual64::from(0.0); 4];
            gov.residual(&vd, &mut out);
            out[0].eps
        };
        assert_eq!((sens(&load, 4), sens(&speed, 2)), (0.0, 0.0));
        assert!((sens(&load, 2) + 2.0 / 0.4).abs() < 1e-12 && (sens(&speed, 4) + 1.0 / (0.05 * 0.4)).abs() < 1e-9);
    }

    #[test]
    fn guards_switch_to_the_right_modes_and_snap_the_valve() {
        let p = GastParams { at: 1.2, ..typical() };
        let (mut gov, _) = Gast::init(p, 0.9).expect("inside limits");
        let mut g = [0.0; 2];
        // A speed drop drives x1 through VMAX.
        let mut v = [1.0 + 1e-9, 0.98, 0.98, 0.98, -0.01];
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0, "{g:?}");
        assert_eq!(gov.cross(0, &mut v), "fuel valve free → at VMAX");
        assert_eq!((gov.mode, v[0]), (ValveMode::AtMax, 1.0));
        gov.guards(&v, &mut g);
        assert!(g[0] > 0.0 && g[1] == f64::INFINITY, "{g:?}");
        // The load limit takes over (x3 = 1.4: 1.2 + 2(1.2 − 1.4) = 0.8 < 1.1): the gate output
        // drops below x1, release.
        v[2] = 1.4;
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0, "{g:?}");
        gov.cross(0, &mut v);
        assert_eq!(gov.mode, ValveMode::Free);
        // A speed rise drives x1 through VMIN.
        let mut v = [-0.05 - 1e-9, 0.0, 0.0, 0.0, 0.06];
        gov.guards(&v, &mut g);
        assert!(g[1] < 0.0 && g[0] > 0.0, "{g:?}");
        assert_eq!(gov.cross(1, &mut v), "fuel valve free → at VMIN");
        assert_eq!((gov.mode, v[0]), (ValveMode::AtMin, -0.05));
        gov.guards(&v, &mut g);
        assert!(g[0] > 0.0, "{g:?}");
        v[4] = 0.0;
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0, "{g:?}");
        gov.cross(0, &mut v);
        assert_eq!(gov.mode, ValveMode::Free);
    }

    #[test]
    fn set_and_get_by_catalogue_index_then_pref() {
        let (mut gov, _) = Gast::init(typical(), 0.7).expect("inside limits");
        for k in 0..=PREF {
            let value = 0.25 + k as f64;
            assert!(gov.set(k, value));
            assert_eq!(gov.get(k), Some(value));
        }
        assert_eq!((gov.p.at, gov.p.dturb, gov.pref), (4.25, 8.25, 9.25));
        assert!(!gov.set(PREF + 1, 0.0));
        assert_eq!(gov.get(PREF + 1), None);
    }
}
