//! PSS/E IEESGO: IEEE standard steam turbine–governor (reference models.md §3.6).
//!
//! Own variables `x1` (controller lag), `x2` (lag of the lead–lag), `x3` (steam chest), `x4`
//! (reheater), `x5` (crossover), `Pm` and `g` (valve); input `Δω`.
//!
//! ```text
//! T1 dx1/dt = K1·Δω − x1                                   (eq. 1: controller lag)
//! T3 dx2/dt = x1 − x2,  y = x2 + (T2/T3)(x1 − x2)          (eq. 2: lead–lag (1 + sT2)/(1 + sT3))
//! g         = clamp(P0 − y, PMIN, PMAX)                    (eq. 3: static valve clamp)
//! T4 dx3/dt = g − x3                                       (eq. 4: steam chest)
//! T5 dx4/dt = K2·x3 − x4                                   (eq. 5: reheater)
//! T6 dx5/dt = K3·x4 − x5                                   (eq. 6: crossover)
//! Pm        = (1 − K2)·x3 + (1 − K3)·x4 + x5               (eq. 7)
//! ```
//!
//! The fractions form a cascade: at steady state `x4 = K2·x3`, `x5 = K2·K3·x3` and `Pm = x3`.
//! The clamp has no state behind it and no mode: a piecewise expression in the residual, whose
//! Jacobian with respect to `y` is zero while clamped. No rate limit, no damping term.
//!
//! **Zero time constants.** Every time constant may be 0 (PSS/E: bypass the block). `T1 = 0`
//! gives `x1 = K1·Δω`, `T3 = 0` bypasses the lead–lag (`y = x1`; `T2` must then be 0,
//! models.md §0.3), a zero `T4`, `T5` or `T6` bypasses that lag. A bypassed block has no state:
//! its variable becomes an algebraic one, `0 = x − input`, listed after `Pm` and `g` (no spurious
//! eigenvalue; the trace still shows the value). Own variables are therefore `[states in the order
//! x1 … x5, minus the bypassed ones; Pm; g; the bypassed ones, same order]`. The layout is fixed
//! at [`Ieesgo::init`]; [`Model::set`] refuses to turn a time constant from zero to non-zero or
//! back.

use super::bypass::{self, lag};
use super::spec::{self, Build, GovernorStart, InitError, Kind, Limits, ModelSpec, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// IEESGO parameters, PSS/E DYR order, on the unit's rating.
    pub struct IeesgoParams {
        t1: "T1", Time, NonNegative, "controller lag";
        t2: "T2", Time, NonNegative, "controller lead";
        t3: "T3", Time, NonNegative, "governor lag";
        t4: "T4", Time, NonNegative, "steam chest time constant";
        t5: "T5", Time, NonNegative, "reheater time constant";
        t6: "T6", Time, NonNegative, "crossover time constant";
        k1: "K1", PerUnit, NonNegative, "governor gain (1/droop)";
        k2: "K2", PerUnit, NonNegative, "fraction after the reheater";
        k3: "K3", PerUnit, NonNegative, "fraction after the crossover";
        pmax: "PMAX", PerUnit, Any, "maximum valve position";
        pmin: "PMIN", PerUnit, Any, "minimum valve position";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "ieesgo",
    dyr: &["IEESGO"],
    dyr_icons: &[],
    kind: Kind::Governor,
    params: IeesgoParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "PMIN", hi: "PMAX", zero_hi_computed: false }],
    variables: &["x1", "x2", "x3", "x4", "x5", "Pm", "g"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: Some("P0"),
    doc: "docs/models.md, IEESGO",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, IeesgoParams::from_slice)?;
    let (gov, own) = Ieesgo::init(p, at.pm0)?;
    Ok(Started::new(Device::Ieesgo(gov), own))
}

impl spec::LimitError for IeesgoInitError {
    fn param(&self) -> &'static str {
        IeesgoInitError::param(self)
    }
}

impl IeesgoParams {
    /// Time constant of each candidate state, in canonical order.
    fn time_constants(&self) -> [f64; N] {
        [self.t1, self.t3, self.t4, self.t5, self.t6]
    }
}

/// Why an IEESGO cannot start at the requested power.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IeesgoInitError {
    /// `Pm0` lies outside `[PMIN, PMAX]`: the clamp would hold the valve.
    #[error("IEESGO valve g = Pm0 = {value} outside [PMIN, PMAX] = [{lo}, {hi}]")]
    OutsideValveLimits {
        /// The valve position the power needs.
        value: f64,
        /// PMIN.
        lo: f64,
        /// PMAX.
        hi: f64,
    },
    /// `T3 = 0` with `T2 ≠ 0`: a lead without a lag (models.md §0.3 requires `T2 = 0`).
    #[error("IEESGO T3 = 0 bypasses the lead–lag, which needs T2 = 0 (T2 = {t2})")]
    LeadWithoutLag {
        /// T2.
        t2: f64,
    },
}

impl IeesgoInitError {
    /// Catalogue name of the parameter the initial point violates.
    pub fn param(&self) -> &'static str {
        match *self {
            IeesgoInitError::OutsideValveLimits { value, hi, .. } => {
                if value > hi {
                    "PMAX"
                } else {
                    "PMIN"
                }
            }
            IeesgoInitError::LeadWithoutLag { .. } => "T2",
        }
    }
}

/// Index of the reference `P0` in [`Model::set`]: right after the parameters.
pub const PREF: usize = IeesgoParams::COUNT;

/// An IEESGO instance.
#[derive(Debug, Clone)]
pub struct Ieesgo {
    /// Parameters.
    pub p: IeesgoParams,
    /// Load reference `P0`, set at initialisation (`P0 = Pm0`), pu power.
    pub p0: f64,
    /// Which candidate states are bypassed (bit `k` for canonical index `k`), fixed at init.
    bypass: usize,
}

impl Ieesgo {
    /// Initialises for mechanical power `pm0` at `Δω = 0` (models.md §3.6, "Init"):
    /// `x1 = x2 = y = 0`, `P0 = Pm0`, `x3 = Pm0`, `x4 = K2·Pm0`, `x5 = K2·K3·Pm0`, `g = Pm0`.
    /// Returns the instance and the initial values of its own variables in local order (see
    /// [`Model::states`], [`Model::algebraics`]).
    pub fn init(p: IeesgoParams, pm0: f64) -> Result<(Ieesgo, Vec<f64>), IeesgoInitError> {
        if p.t3 == 0.0 && p.t2 != 0.0 {
            return Err(IeesgoInitError::LeadWithoutLag { t2: p.t2 });
        }
        if !(p.pmin..=p.pmax).contains(&pm0) {
            return Err(IeesgoInitError::OutsideValveLimits { value: pm0, lo: p.pmin, hi: p.pmax });
        }
        let bypass =
            p.time_constants().iter().enumerate().fold(0, |m, (k, t)| if *t == 0.0 { m | (1 << k) } else { m });
        let gov = Ieesgo { p, p0: pm0, bypass };
        let l = gov.layout();
        let x4 = p.k2 * pm0;
        let mut init = vec![0.0; N + 2];
        for (k, value) in [0.0, 0.0, pm0, x4, p.k3 * x4].into_iter().enumerate() {
            init[l.at[k]] = value;
        }
        (init[l.n_states], init[l.n_states + 1]) = (pm0, pm0);
        Ok((gov, init))
    }

    /// True when the canonical variable `k` is bypassed (an algebraic variable).
    pub fn is_bypassed(&self, k: usize) -> bool {
        self.bypass & (1 << k) != 0
    }

    /// True when the valve clamp holds `g` on a bound at `v` (`P0 − y ∉ [PMIN, PMAX]`).
    pub fn clamped(&self, v: &[f64]) -> bool {
        let d = self.valve_demand(v);
        d > self.p.pmax || d < self.p.pmin
    }

    fn layout(&self) -> &'static Layout {
        &LAYOUTS[self.bypass]
    }

    /// `P0 − y`, the valve demand ahead of the clamp (eq. 2–3).
    #[inline]
    fn valve_demand<T: Scalar>(&self, v: &[T]) -> T {
        let l = self.layout();
        let (x1, x2) = (v[l.at[X1]], v[l.at[X2]]);
        let y = if self.is_bypassed(X2) { x2 } else { x2 + (x1 - x2) * (self.p.t2 / self.p.t3) };
        c::<T>(self.p0) - y
    }
}

/// Canonical index of the controller lag state.
pub const X1: usize = 0;
/// Canonical index of the lead–lag state.
pub const X2: usize = 1;
/// Canonical index of the steam chest state; `X3 + 1` reheater, `X3 + 2` crossover.
pub const X3: usize = 2;
/// Number of candidate states.
const N: usize = 5;
const NAMES: [&str; N] = ["x1", "x2", "x3", "x4", "x5"];
const STATE_EQ: [&str; N] = [
    "T1 dx1/dt = K1·Δω − x1 (controller lag, models.md §3.6)",
    "T3 dx2/dt = x1 − x2 (lag of the lead–lag (1 + sT2)/(1 + sT3), §3.6)",
    "T4 dx3/dt = g − x3 (steam chest, §3.6)",
    "T5 dx4/dt = K2·x3 − x4 (reheater, §3.6)",
    "T6 dx5/dt = K3·x4 − x5 (crossover, §3.6)",
];
const BYPASS_EQ: [&str; N] = [
    "0 = x1 − K1·Δω (T1 = 0: lag bypassed, §3.6)",
    "0 = x2 − x1 (T3 = 0: lead–lag bypassed, y = x1, models.md §0.3)",
    "0 = x3 − g (T4 = 0: lag bypassed, §3.6)",
    "0 = x4 − K2·x3 (T5 = 0: lag bypassed, §3.6)",
    "0 = x5 − K3·x4 (T6 = 0: lag bypassed, §3.6)",
];
const PM_EQ: &str = "0 = Pm − ((1 − K2)x3 + (1 − K3)x4 + x5) (cascade output, models.md §3.6)";
const G_EQ: &str = "0 = g − clamp(P0 − y, PMIN, PMAX), y = x2 + (T2/T3)(x1 − x2) (static valve clamp, §3.6)";

/// Local layout of the own variables for one set of bypassed states.
type Layout = bypass::Layout<N, { N + 2 }>;

const BLOCKS: bypass::Spec<N> =
    bypass::Spec { names: NAMES, state_eq: STATE_EQ, bypass_eq: BYPASS_EQ, fixed: &[("Pm", PM_EQ), ("g", G_EQ)] };

/// Every layout, indexed by the bypass mask.
static LAYOUTS: [Layout; 1 << N] = bypass::all::<N, { N + 2 }, { 1 << N }>(&BLOCKS);

impl Model for Ieesgo {
    bypass::layout_governor!("ieesgo");

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let l = self.layout();
        let x = |k: usize| v[l.at[k]];
        let (pm, g, dw) = (v[l.n_states], v[l.n_states + 1], v[N + 2]);
        let t = p.time_constants();
        let b = |k: usize| self.is_bypassed(k);
        out[l.at[X1]] = lag(b(X1), t[X1], dw * p.k1, x(X1));
        out[l.at[X2]] = lag(b(X2), t[X2], x(X1), x(X2));
        out[l.at[X3]] = lag(b(X3), t[X3], g, x(X3));
        out[l.at[X3 + 1]] = lag(b(X3 + 1), t[X3 + 1], x(X3) * p.k2, x(X3 + 1));
        out[l.at[X3 + 2]] = lag(b(X3 + 2), t[X3 + 2], x(X3 + 1) * p.k3, x(X3 + 2));
        out[l.n_states] = pm - (x(X3) * (1.0 - p.k2) + x(X3 + 1) * (1.0 - p.k3) + x(X3 + 2));
        let demand = self.valve_demand(v);
        let valve = if demand.re() > p.pmax {
            c(p.pmax)
        } else if demand.re() < p.pmin {
            c(p.pmin)
        } else {
            demand
        };
        out[l.n_states + 1] = g - valve;
    }

    /// Sets a parameter; refuses (false) to move a time constant other than `T2` between zero
    /// and non-zero, which would change the layout, and a non-zero `T2` while `T3 = 0`.
    fn set(&mut self, param: usize, value: f64) -> bool {
        let Some(old) = self.get(param) else {
            return false;
        };
        let bypassable = matches!(param, 0 | 2..=5);
        if (bypassable && (old == 0.0) != (value == 0.0)) || (param == 1 && self.p.t3 == 0.0 && value != 0.0) {
            return false;
        }
        match param {
            _ if self.p.set(param, value) => {}
            _ => self.p0 = value,
        }
        true
    }

    fn get(&self, param: usize) -> Option<f64> {
        match param {
            PREF => Some(self.p0),
            _ => self.p.get(param),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::model_jacobian_mismatch;

    /// The typical data of models.md §3.6 (OpenIPSL defaults): T1 0.2, T2 0, T3 0.5, T4 0.12,
    /// T5 5, T6 0.5, K1 20, K2 0.59, K3 0.43, PMAX 0.98, PMIN 0.
    fn typical() -> IeesgoParams {
        IeesgoParams::from_slice(&[0.2, 0.0, 0.5, 0.12, 5.0, 0.5, 20.0, 0.59, 0.43, 0.98, 0.0]).expect("11 values")
    }

    /// The public PSS/E validation case of models.md §3.6 (weak governor, K1 = 0.1).
    fn validation() -> IeesgoParams {
        IeesgoParams::from_slice(&[0.01, 0.0, 0.15, 0.3, 8.0, 0.4, 0.1, 0.7, 0.43, 1.0, 0.0]).expect("11 values")
    }

    /// The typical data with a controller lead, so that `T2` is exercised.
    fn lead() -> IeesgoParams {
        IeesgoParams { t2: 0.1, ..typical() }
    }

    /// The typical data with the controller lag, the lead–lag and the crossover bypassed.
    fn bypassed() -> IeesgoParams {
        IeesgoParams { t1: 0.0, t3: 0.0, t6: 0.0, ..typical() }
    }

    fn residual(gov: &Ieesgo, v: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; N + 2];
        gov.residual(v, &mut out);
        out
    }

    /// Local vector from canonical values `[x1 … x5]`, `Pm`, `g` and `Δω`.
    fn local(gov: &Ieesgo, x: [f64; N], pm: f64, g: f64, dw: f64) -> Vec<f64> {
        let l = gov.layout();
        let mut v = vec![0.0; N + 3];
        for k in 0..N {
            v[l.at[k]] = x[k];
        }
        (v[l.n_states], v[l.n_states + 1], v[N + 2]) = (pm, g, dw);
        v
    }

    /// The steady state for a valve position `g` with `Δω` held (all but the clamp).
    fn steady(gov: &Ieesgo, g: f64, dw: f64) -> Vec<f64> {
        let p = &gov.p;
        let x1 = p.k1 * dw;
        local(gov, [x1, x1, g, p.k2 * g, p.k3 * p.k2 * g], g, g, dw)
    }

    #[test]
    fn from_slice_takes_catalogue_order() {
        let p = typical();
        assert_eq!((p.t1, p.t2, p.t3, p.t4, p.t5, p.t6), (0.2, 0.0, 0.5, 0.12, 5.0, 0.5));
        assert_eq!((p.k1, p.k2, p.k3, p.pmax, p.pmin), (20.0, 0.59, 0.43, 0.98, 0.0));
        assert!(IeesgoParams::from_slice(&[0.0; 12]).is_none());
        assert_eq!(SPEC.params.len(), PREF);
    }

    #[test]
    fn layouts_list_states_then_pm_and_g_then_bypassed_lags() {
        let (gov, init) = Ieesgo::init(typical(), 0.7).expect("inside limits");
        assert_eq!(gov.states(), ["x1", "x2", "x3", "x4", "x5"]);
        assert_eq!(gov.algebraics(), ["Pm", "g"]);
        assert_eq!((gov.equations().len(), init.len()), (7, 7));
        let (gov, _) = Ieesgo::init(bypassed(), 0.7).expect("inside limits");
        assert_eq!(gov.states(), ["x3", "x4"]);
        assert_eq!(gov.algebraics(), ["Pm", "g", "x1", "x2", "x5"]);
        assert!(gov.equations()[6].starts_with("0 = x5 − K3·x4"));
        assert!(gov.equations().iter().all(|e| !e.is_empty()));
    }

    #[test]
    fn initialisation_is_a_steady_state() {
        for p in [typical(), validation(), lead(), bypassed()] {
            for pm0 in [0.0, 0.45, 0.7, p.pmax] {
                let (gov, init) = Ieesgo::init(p, pm0).expect("inside limits");
                assert_eq!(gov.p0, pm0);
                let l = gov.layout();
                assert_eq!((init[l.at[X3]], init[l.n_states], init[l.n_states + 1]), (pm0, pm0, pm0));
                assert!((init[l.at[X3 + 2]] - p.k2 * p.k3 * pm0).abs() < 1e-16);
                let mut v = init.clone();
                v.push(0.0);
                for (i, r) in residual(&gov, &v).iter().enumerate() {
                    assert!(r.abs() < 1e-14, "{p:?} pm0 {pm0}, equation {i}: {r}");
                }
            }
        }
    }

    #[test]
    fn init_refuses_power_outside_the_valve_limits_and_a_lone_lead() {
        let err = Ieesgo::init(typical(), 0.99).expect_err("above PMAX");
        assert_eq!(err, IeesgoInitError::OutsideValveLimits { value: 0.99, lo: 0.0, hi: 0.98 });
        assert_eq!(err.param(), "PMAX");
        assert_eq!(Ieesgo::init(typical(), -0.01).expect_err("below PMIN").param(), "PMIN");
        let p = IeesgoParams { t3: 0.0, ..lead() };
        assert_eq!(Ieesgo::init(p, 0.5).err(), Some(IeesgoInitError::LeadWithoutLag { t2: 0.1 }));
    }

    #[test]
    fn cascade_fractions_give_pm_equal_to_x3_at_steady_state() {
        // models.md §3.6: x4 = K2·x3, x5 = K2·K3·x3 ⇒ Pm = (1 − K2)x3 + (1 − K3)K2·x3 + K2·K3·x3 = x3,
        // whatever the fractions; the shares are 0.41 / 0.34 / 0.25 for the typical data.
        for (k2, k3) in [(0.59, 0.43), (0.7, 0.43), (0.3, 0.9), (0.0, 0.5), (1.0, 1.0)] {
            let p = IeesgoParams { k2, k3, ..typical() };
            let (gov, _) = Ieesgo::init(p, 0.6).expect("inside limits");
            for x3 in [0.2, 0.6, 0.95] {
                let out = residual(&gov, &steady(&gov, x3, 0.0));
                let l = gov.layout();
                for k in [X3 + 1, X3 + 2] {
                    assert!(out[l.at[k]].abs() < 1e-15, "K2 {k2} K3 {k3}: stage {k}");
                }
                assert!(out[l.n_states].abs() < 1e-14, "K2 {k2} K3 {k3}, x3 {x3}: {}", out[l.n_states]);
            }
        }
        let p = typical();
        let shares = [1.0 - p.k2, p.k2 * (1.0 - p.k3), p.k2 * p.k3];
        assert!((shares[0] - 0.41).abs() < 1e-12 && (shares[1] - 0.3363).abs() < 1e-12);
        assert!((shares[2] - 0.2537).abs() < 1e-12);
    }

    #[test]
    fn residual_is_the_lead_lag_clamp_and_lags() {
        let (gov, _) = Ieesgo::init(lead(), 0.7).expect("inside limits");
        let (x, pm, g, dw) = ([-0.05, -0.04, 0.72, 0.42, 0.18], 0.71, 0.73, -0.003);
        let out = residual(&gov, &local(&gov, x, pm, g, dw));
        let y = -0.04 + (-0.05 + 0.04) * (0.1 / 0.5);
        let want = [
            (20.0 * dw + 0.05) / 0.2,
            (-0.05 + 0.04) / 0.5,
            (0.73 - 0.72) / 0.12,
            (0.59 * 0.72 - 0.42) / 5.0,
            (0.43 * 0.42 - 0.18) / 0.5,
        ];
        let l = gov.layout();
        for k in 0..N {
            assert!((out[l.at[k]] - want[k]).abs() < 1e-12, "{}: {} vs {}", NAMES[k], out[l.at[k]], want[k]);
        }
        let power = 0.41 * 0.72 + 0.57 * 0.42 + 0.18;
        assert!((out[l.n_states] - (pm - power)).abs() < 1e-12);
        assert!((out[l.n_states + 1] - (g - (0.7 - y))).abs() < 1e-12);
        // Clamped: a speed drop asking for more than PMAX, a rise asking for less than PMIN.
        let v = local(&gov, [-0.4, -0.4, 0.9, 0.5, 0.2], 0.9, 0.95, -0.02);
        assert!(gov.clamped(&v));
        assert_eq!(residual(&gov, &v)[l.n_states + 1], 0.95 - 0.98);
        let v = local(&gov, [0.8, 0.8, 0.1, 0.05, 0.02], 0.1, 0.05, 0.04);
        assert!(gov.clamped(&v));
        assert_eq!(residual(&gov, &v)[l.n_states + 1], 0.05);
    }

    #[test]
    fn steady_state_droop_is_k1() {
        // With Δω held and the valve inside its limits: x1 = y = K1·Δω, g = P0 − K1·Δω = Pm.
        for p in [typical(), validation(), lead(), bypassed()] {
            let pm0 = 0.6;
            let (gov, _) = Ieesgo::init(p, pm0).expect("inside limits");
            for dw in [-0.004, 0.003] {
                let v = steady(&gov, pm0 - p.k1 * dw, dw);
                assert!(!gov.clamped(&v));
                for (i, r) in residual(&gov, &v).iter().enumerate() {
                    assert!(r.abs() < 1e-12, "{p:?} Δω {dw}, equation {i}: {r}");
                }
            }
        }
    }

    #[test]
    fn clamped_valve_caps_the_steady_power_at_pmax() {
        // A speed drop asking for 0.7 + 20·0.02 = 1.1 > PMAX: g = PMAX and Pm = PMAX.
        let (gov, _) = Ieesgo::init(typical(), 0.7).expect("inside limits");
        let v = steady(&gov, 0.98, -0.02);
        assert!(gov.clamped(&v));
        for (i, r) in residual(&gov, &v).iter().enumerate() {
            assert!(r.abs() < 1e-12, "equation {i}: {r}");
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_on_every_clamp_branch_and_layout() {
        use num_dual::Dual64;
        for p in [lead(), bypassed()] {
            let (gov, _) = Ieesgo::init(p, 0.7).expect("inside limits");
            let inside = local(&gov, [-0.05, -0.04, 0.72, 0.42, 0.18], 0.71, 0.73, -0.003);
            let high = local(&gov, [-0.4, -0.4, 0.9, 0.5, 0.2], 0.9, 0.95, -0.02);
            let low = local(&gov, [0.8, 0.8, 0.1, 0.05, 0.02], 0.1, 0.05, 0.04);
            assert!(!gov.clamped(&inside) && gov.clamped(&high) && gov.clamped(&low));
            for v in [inside, high, low] {
                let err = model_jacobian_mismatch(&gov, &v);
                assert!(err < 1e-7, "{p:?} at {v:?}: {err}");
            }
        }
        // With T3 = 0, y = x2: g follows x2 one to one inside the limits and not at all while clamped.
        let (gov, _) = Ieesgo::init(bypassed(), 0.7).expect("inside limits");
        let l = gov.layout();
        let sens = |v: &[f64]| {
            let vd: Vec<Dual64> =
                (0..v.len()).map(|j| Dual64::new(v[j], if j == l.at[X2] { 1.0 } else { 0.0 })).collect();
            let mut out = vec![Dual64::from(0.0); N + 2];
            gov.residual(&vd, &mut out);
            out[l.n_states + 1].eps
        };
        assert_eq!(sens(&steady(&gov, 0.98, -0.02)), 0.0);
        assert_eq!(sens(&steady(&gov, 0.7, -0.001)), 1.0);
    }

    #[test]
    fn set_and_get_by_catalogue_index_then_p0() {
        let (mut gov, _) = Ieesgo::init(lead(), 0.7).expect("inside limits");
        for k in 0..=PREF {
            let value = 0.75 + k as f64;
            assert!(gov.set(k, value), "{k}");
            assert_eq!(gov.get(k), Some(value));
        }
        assert_eq!((gov.p.t1, gov.p.k1, gov.p.pmin, gov.p0), (0.75, 6.75, 10.75, 11.75));
        assert!(!gov.set(PREF + 1, 0.0));
        assert_eq!(gov.get(PREF + 1), None);
    }

    #[test]
    fn set_refuses_to_change_the_layout() {
        let (mut gov, _) = Ieesgo::init(bypassed(), 0.7).expect("inside limits");
        assert!(!gov.set(0, 0.1), "T1 = 0 → 0.1 would add a state");
        assert!(!gov.set(1, 0.1), "T2 ≠ 0 with T3 = 0");
        assert!(!gov.set(4, 0.0), "T5 → 0 would remove a state");
        assert!(gov.set(4, 7.0) && gov.set(5, 0.0) && gov.set(1, 0.0));
        assert_eq!((gov.p.t5, gov.p.t6), (7.0, 0.0));
    }
}
