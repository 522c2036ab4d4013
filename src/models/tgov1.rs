//! PSS/E TGOV1: steam turbine–governor (reference models.md §3.3).
//!
//! States `x1` (valve), `x2` (reheater); algebraic `Pm`; input `Δω`.
//!
//! ```text
//! T1 dx1/dt = (P_ref − Δω)/R − x1                  (eq. 1: governor lag, non-windup x1 ∈ [VMIN, VMAX])
//! T3 dx2/dt = x1 − x2                              (eq. 2: reheater lag)
//! y         = x2 + (T2/T3)(x1 − x2)                (eq. 3: output of the lead–lag (1 + sT2)/(1 + sT3))
//! Pm        = y − Dt·Δω                            (eq. 4)
//! ```
//!
//! The valve limit is non-windup (models.md §0.3): a hybrid mode, not clipping. At a limit
//! `dx1/dt = 0` with `x1` on the bound; it leaves the bound as soon as the free derivative
//! points inwards. `T1` and `T3` are positive (the catalogue refuses 0); `T2 = 0` is a plain
//! lag. `P_ref` is in speed units (`(P_ref − Δω)/R` is the valve demand), `P_ref = R·Pm0`.

use super::spec::{self, Build, GovernorStart, InitError, Kind, Limits, ModelSpec, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// TGOV1 parameters, PSS/E DYR order, on the unit's rating.
    pub struct Tgov1Params {
        r: "R", PerUnit, Positive, "droop";
        t1: "T1", Time, Positive, "governor lag";
        vmax: "VMAX", PerUnit, Any, "maximum valve position";
        vmin: "VMIN", PerUnit, Any, "minimum valve position";
        t2: "T2", Time, NonNegative, "reheater lead";
        t3: "T3", Time, Positive, "reheater lag";
        dt: "Dt", PerUnit, NonNegative, "turbine damping";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "tgov1",
    dyr: &["TGOV1"],
    dyr_icons: &[],
    kind: Kind::Governor,
    params: Tgov1Params::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "VMIN", hi: "VMAX", zero_hi_computed: false }],
    variables: &["x1", "x2", "Pm"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: Some("Pref"),
    doc: "docs/models.md, TGOV1",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, Tgov1Params::from_slice)?;
    let (gov, own) = Tgov1::init(p, at.pm0)?;
    Ok(Started::new(Device::Tgov1(gov), own))
}

impl spec::LimitError for Tgov1InitError {
    fn param(&self) -> &'static str {
        Tgov1InitError::param(self)
    }
}

/// Where the valve `x1` is (non-windup limit, models.md §0.3).
pub use super::nonwindup::Limit as ValveMode;

/// Why a TGOV1 cannot start at the requested power.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Tgov1InitError {
    /// The valve the power needs, `x1 = Pm0`, lies outside `[VMIN, VMAX]`.
    #[error("TGOV1 valve x1 = Pm0 = {value} outside [VMIN, VMAX] = [{lo}, {hi}]")]
    OutsideValveLimits {
        /// The valve position the power needs.
        value: f64,
        /// VMIN.
        lo: f64,
        /// VMAX.
        hi: f64,
    },
}

impl Tgov1InitError {
    /// Catalogue name of the parameter the initial point violates.
    pub fn param(&self) -> &'static str {
        match *self {
            Tgov1InitError::OutsideValveLimits { value, hi, .. } => {
                if value > hi {
                    "VMAX"
                } else {
                    "VMIN"
                }
            }
        }
    }
}

/// Index of `P_ref` in [`Model::set`]: right after the parameters.
pub const PREF: usize = Tgov1Params::COUNT;

/// A TGOV1 instance.
#[derive(Debug, Clone)]
pub struct Tgov1 {
    /// Parameters.
    pub p: Tgov1Params,
    /// Reference, set at initialisation (`P_ref = R·Pm0`), pu speed.
    pub pref: f64,
    /// Valve limit mode.
    pub mode: ValveMode,
}

impl Tgov1 {
    /// Initialises for mechanical power `pm0` at `Δω = 0` (models.md §3.3, "Init"):
    /// `x1 = x2 = Pm0`, `P_ref = R·Pm0`; refuses `Pm0 ∉ [VMIN, VMAX]`. Returns the instance and
    /// `[x1, x2, Pm]`.
    pub fn init(p: Tgov1Params, pm0: f64) -> Result<(Tgov1, Vec<f64>), Tgov1InitError> {
        let Some(pm0) = spec::in_band(pm0, p.vmin, p.vmax) else {
            return Err(Tgov1InitError::OutsideValveLimits { value: pm0, lo: p.vmin, hi: p.vmax });
        };
        let gov = Tgov1 { p, pref: p.r * pm0, mode: ValveMode::Free };
        Ok((gov, vec![pm0, pm0, pm0]))
    }

    /// Free valve rate, eq. 1, from `x1` and `Δω`.
    #[inline]
    fn valve_rate<T: Scalar>(&self, x1: T, dw: T) -> T {
        let p = &self.p;
        ((c::<T>(self.pref) - dw) / p.r - x1) / p.t1
    }
}

impl Model for Tgov1 {
    fn kind(&self) -> &'static str {
        "tgov1"
    }

    fn states(&self) -> &'static [&'static str] {
        &["x1", "x2"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pm"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["dw"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "T1 dx1/dt = (P_ref − Δω)/R − x1, non-windup x1 ∈ [VMIN, VMAX] (valve, models.md §3.3)",
            "T3 dx2/dt = x1 − x2 (reheater lag, §3.3)",
            "0 = Pm − (x2 + (T2/T3)(x1 − x2) − Dt·Δω) (lead–lag output and damping, §3.3)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let (x1, x2, pm, dw) = (v[0], v[1], v[2], v[3]);
        out[0] = self.mode.rate(self.valve_rate(x1, dw));
        out[1] = (x1 - x2) / p.t3;
        let y = x2 + (x1 - x2) * (p.t2 / p.t3);
        out[2] = pm - (y - dw * p.dt);
    }

    fn n_guards(&self) -> usize {
        2
    }

    /// Guards (positive while the mode holds), models.md §0.3 and §11.2, with `f` the free
    /// rate of eq. 1: Free: `VMAX − x1`, `x1 − VMIN`; AtMax: `f`; AtMin: `−f`.
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let p = &self.p;
        let (x1, rate) = (v[0], self.valve_rate(v[0], v[3]));
        out[..2].copy_from_slice(&self.mode.guards(x1, rate, p.vmin, p.vmax));
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let from = self.mode;
        let to = from.cross(k, &mut v[0], self.p.vmin, self.p.vmax);
        self.mode = to;
        format!("valve {} → {}", mode_name(from), mode_name(to))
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

    /// The typical data of models.md §3.3: R 0.05, T1 0.5, VMAX 1, VMIN 0, T2 3, T3 10, Dt 0.
    fn typical() -> Tgov1Params {
        Tgov1Params::from_slice(&[0.05, 0.5, 1.0, 0.0, 3.0, 10.0, 0.0]).expect("7 values")
    }

    #[test]
    fn a_power_outside_the_valve_limits_by_round_off_starts_at_the_limit() {
        // A unit dispatched at 0 MW (VMIN 0) computes −4.3e-22; one at VMIN 0.3 computes
        // 0.29999999999999993. Both start at the limit; 1e-6 outside is refused.
        let (_, x) = Tgov1::init(typical(), -4.3e-22).expect("round-off below VMIN = 0");
        assert_eq!(x[0], 0.0);
        let at_03 = Tgov1Params { vmin: 0.3, ..typical() };
        let (_, x) = Tgov1::init(at_03, 0.3f64.next_down()).expect("round-off below VMIN = 0.3");
        assert_eq!(x[0], 0.3);
        assert!(Tgov1::init(typical(), -1e-6).is_err());
        assert!(Tgov1::init(typical(), 1.0 + 1e-6).is_err());
    }

    /// The typical data with turbine damping, so that the `Dt` term is exercised.
    fn damped() -> Tgov1Params {
        Tgov1Params { dt: 0.2, ..typical() }
    }

    fn residual(gov: &Tgov1, v: &[f64]) -> [f64; 3] {
        let mut out = [f64::NAN; 3];
        gov.residual(v, &mut out);
        out
    }

    #[test]
    fn from_slice_takes_catalogue_order() {
        let p = typical();
        assert_eq!((p.r, p.t1, p.vmax, p.vmin, p.t2, p.t3, p.dt), (0.05, 0.5, 1.0, 0.0, 3.0, 10.0, 0.0));
        assert!(Tgov1Params::from_slice(&[0.0; 6]).is_none());
        assert_eq!(SPEC.params.len(), PREF);
    }

    #[test]
    fn initialisation_is_a_steady_state() {
        for pm0 in [0.0, 0.37, 0.7, 1.0] {
            let (gov, init) = Tgov1::init(damped(), pm0).expect("inside limits");
            assert_eq!(init, vec![pm0, pm0, pm0]);
            assert!((gov.pref - 0.05 * pm0).abs() < 1e-16);
            for (i, r) in residual(&gov, &[init[0], init[1], init[2], 0.0]).iter().enumerate() {
                assert!(r.abs() < 1e-14, "pm0 {pm0}, equation {i}: {r}");
            }
        }
    }

    #[test]
    fn initial_power_outside_valve_limits_is_refused() {
        let err = Tgov1::init(typical(), 1.05).expect_err("above VMAX");
        assert_eq!(err, Tgov1InitError::OutsideValveLimits { value: 1.05, lo: 0.0, hi: 1.0 });
        assert_eq!(err.param(), "VMAX");
        let err = Tgov1::init(typical(), -0.01).expect_err("below VMIN");
        assert_eq!(err.param(), "VMIN");
        assert!(err.to_string().contains("[VMIN, VMAX] = [0, 1]"), "{err}");
    }

    #[test]
    fn residual_is_the_lag_and_the_lead_lag() {
        // A hand-computed point: the lead T2/T3 acts on x1 − x2, the damping on Δω.
        let (gov, _) = Tgov1::init(damped(), 0.7).expect("inside limits");
        let (x1, x2, pm, dw) = (0.8, 0.75, 0.77, -0.01);
        let out = residual(&gov, &[x1, x2, pm, dw]);
        assert!((out[0] - ((0.035 + 0.01) / 0.05 - 0.8) / 0.5).abs() < 1e-12);
        assert!((out[1] - 0.005).abs() < 1e-15);
        let y = 0.75 + 0.3 * 0.05;
        assert!((out[2] - (pm - (y + 0.2 * 0.01))).abs() < 1e-15);
    }

    #[test]
    fn steady_state_droop_is_one_over_r_plus_dt() {
        // With Δω held, x1 = x2 = (P_ref − Δω)/R, so dPm = −Δω/R − Dt·Δω.
        let pm0 = 0.6;
        let (gov, _) = Tgov1::init(damped(), pm0).expect("inside limits");
        for dw in [-0.004, 0.003] {
            let x = pm0 - dw / 0.05;
            let pm = pm0 - dw / 0.05 - 0.2 * dw;
            for (i, r) in residual(&gov, &[x, x, pm, dw]).iter().enumerate() {
                assert!(r.abs() < 1e-12, "Δω {dw}, equation {i}: {r}");
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        let (gov, _) = Tgov1::init(damped(), 0.7).expect("inside limits");
        let v = [0.83, 0.76, 0.74, -0.012];
        for mode in [ValveMode::Free, ValveMode::AtMax, ValveMode::AtMin] {
            let err = model_jacobian_mismatch(&Tgov1 { mode, ..gov.clone() }, &v);
            assert!(err < 1e-7, "{mode:?}: {err}");
        }
    }

    #[test]
    fn guards_switch_to_the_right_modes_and_snap_the_valve() {
        let (mut gov, _) = Tgov1::init(typical(), 0.9).expect("inside limits");
        let mut g = [0.0; 2];
        // A speed drop drives x1 up through VMAX: guard 0 goes negative.
        let mut v = [1.0 + 1e-9, 0.95, 0.95, -0.01];
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0, "{g:?}");
        assert_eq!(gov.cross(0, &mut v), "valve free → at VMAX");
        assert_eq!((gov.mode, v[0]), (ValveMode::AtMax, 1.0));
        assert_eq!(gov.mode(), "at VMAX");
        // At VMAX, in AtMax the free rate still pushes up: the mode holds.
        gov.guards(&v, &mut g);
        assert!(g[0] > 0.0 && g[1] == f64::INFINITY, "{g:?}");
        // Speed recovers above the reference: the free rate points inwards, release.
        v[3] = 0.01;
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0);
        gov.cross(0, &mut v);
        assert_eq!(gov.mode, ValveMode::Free);
        // Down through VMIN.
        let mut v = [-1e-9, 0.1, 0.1, 0.1];
        gov.guards(&v, &mut g);
        assert!(g[1] < 0.0 && g[0] > 0.0, "{g:?}");
        assert_eq!(gov.cross(1, &mut v), "valve free → at VMIN");
        assert_eq!((gov.mode, v[0]), (ValveMode::AtMin, 0.0));
        gov.guards(&v, &mut g);
        assert!(g[0] > 0.0, "{g:?}");
        v[3] = -0.1;
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0);
        gov.cross(0, &mut v);
        assert_eq!(gov.mode, ValveMode::Free);
    }

    #[test]
    fn limited_valve_holds_still() {
        let (gov, _) = Tgov1::init(typical(), 0.9).expect("inside limits");
        let at_max = Tgov1 { mode: ValveMode::AtMax, ..gov };
        assert_eq!(residual(&at_max, &[1.0, 0.95, 0.95, -0.05])[0], 0.0);
    }

    #[test]
    fn set_and_get_by_catalogue_index_then_pref() {
        let (mut gov, _) = Tgov1::init(typical(), 0.7).expect("inside limits");
        for k in 0..=PREF {
            let value = 0.123 + k as f64;
            assert!(gov.set(k, value));
            assert_eq!(gov.get(k), Some(value));
        }
        assert_eq!(gov.p.dt, 6.123);
        assert_eq!(gov.pref, 7.123);
        assert!(!gov.set(PREF + 1, 0.0));
        assert_eq!(gov.get(PREF + 1), None);
    }
}
