//! PSS/E IEEEG1: IEEE type 1 steam turbine–governor (reference models.md §3.4).
//!
//! Own variables `x1` (lag of the speed lead–lag), `GV` (valve, the servo output), `x4 … x7`
//! (the four turbine stages) and `Pm`; input `Δω`.
//!
//! ```text
//! T1 dx1/dt = K·Δω − x1,  y_w = x1 + (T2/T1)(K·Δω − x1)        (eq. 1: K(1 + sT2)/(1 + sT1))
//! dGV/dt    = clamp((P_ref − y_w − GV)/T3, UC, UO), non-windup GV ∈ [PMIN, PMAX]   (eq. 2)
//! T4 dx4/dt = GV − x4 ;  T5 dx5/dt = x4 − x5 ;  T6 dx6/dt = x5 − x6 ;  T7 dx7/dt = x6 − x7   (eq. 3)
//! Pm        = (K1 + K2)·x4 + (K3 + K4)·x5 + (K5 + K6)·x6 + (K7 + K8)·x7                       (eq. 4)
//! ```
//!
//! `Pm` is `PMECH_HP + PMECH_LP`, the single-shaft output. The rate limits and the position
//! limits of `GV` are hybrid modes (as HYGOV's gate command): rate-limited, `dGV/dt = UO` or
//! `UC` exactly; at a position limit, `dGV/dt = 0` with `GV` on the bound.
//!
//! **Zero time constants.** `T1 = 0` bypasses the lead–lag (`y_w = K·Δω`; `T2` must then be 0,
//! models.md §0.3), a zero `T4 … T7` bypasses that stage. A bypassed block has no state: its
//! variable becomes an algebraic one, `0 = x − input`, listed after `Pm` (so the state matrix
//! gets no spurious eigenvalue and the trace still shows the stage's value). Own variables are
//! therefore `[states in the order x1, GV, x4 … x7, minus the bypassed ones; Pm; the bypassed
//! ones, same order]`. The layout is fixed at [`Ieeeg1::init`]; [`Model::set`] refuses to turn
//! a bypassable time constant from zero to non-zero or back.

use super::bypass::{self, lag};
use super::spec::{self, Build, GovernorStart, InitError, Kind, Limits, ModelSpec, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// IEEEG1 parameters, PSS/E DYR order, on the unit's rating.
    pub struct Ieeeg1Params {
        k: "K", PerUnit, NonNegative, "governor gain (1/droop)";
        t1: "T1", Time, NonNegative, "governor lag";
        t2: "T2", Time, NonNegative, "governor lead";
        t3: "T3", Time, Positive, "servo time constant";
        uo: "UO", Rate, Any, "maximum valve opening rate";
        uc: "UC", Rate, Any, "maximum valve closing rate (< 0)";
        pmax: "PMAX", PerUnit, Any, "maximum valve position";
        pmin: "PMIN", PerUnit, Any, "minimum valve position";
        t4: "T4", Time, NonNegative, "steam chest time constant";
        k1: "K1", PerUnit, Any, "HP fraction after T4";
        k2: "K2", PerUnit, Any, "LP fraction after T4";
        t5: "T5", Time, NonNegative, "second stage time constant";
        k3: "K3", PerUnit, Any, "HP fraction after T5";
        k4: "K4", PerUnit, Any, "LP fraction after T5";
        t6: "T6", Time, NonNegative, "third stage time constant";
        k5: "K5", PerUnit, Any, "HP fraction after T6";
        k6: "K6", PerUnit, Any, "LP fraction after T6";
        t7: "T7", Time, NonNegative, "fourth stage time constant";
        k7: "K7", PerUnit, Any, "HP fraction after T7";
        k8: "K8", PerUnit, Any, "LP fraction after T7";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "ieeeg1",
    dyr: &["IEEEG1"],
    // The record starts with two ICONs: JBUS and M (the low-pressure unit of a
    // cross-compound set), before the 20 CONs.
    dyr_icons: &["JBUS", "M"],
    kind: Kind::Governor,
    params: Ieeeg1Params::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "PMIN", hi: "PMAX", zero_hi_computed: false }],
    variables: &["x1", "GV", "x4", "x5", "x6", "x7", "Pm"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: Some("Pref"),
    doc: "docs/models.md, IEEEG1",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, Ieeeg1Params::from_slice)?;
    let (gov, own) = Ieeeg1::init(p, at.pm0)?;
    Ok(Started::new(Device::Ieeeg1(gov), own))
}

impl spec::LimitError for Ieeeg1InitError {
    fn param(&self) -> &'static str {
        Ieeeg1InitError::param(self)
    }
}

impl Ieeeg1Params {
    /// `ΣK = K1 + … + K8`, grouped by stage as eq. 4.
    fn fraction_sum(&self) -> f64 {
        (self.k1 + self.k2) + (self.k3 + self.k4) + (self.k5 + self.k6) + (self.k7 + self.k8)
    }

    /// Time constant of each candidate state, in canonical order.
    fn time_constants(&self) -> [f64; N] {
        [self.t1, self.t3, self.t4, self.t5, self.t6, self.t7]
    }
}

/// Where the valve `GV` is (models.md §0.3: rate limit plus non-windup position limit): the
/// shared gate block, opening at UO and closing at UC between PMIN and PMAX.
pub type ServoMode = super::blocks::gate::GateMode;
use super::blocks::gate::GateLimits;

/// Why an IEEEG1 cannot start at the requested power.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Ieeeg1InitError {
    /// The valve the power needs, `GV0 = Pm0/ΣK`, lies outside `[PMIN, PMAX]`.
    #[error("IEEEG1 valve GV0 = Pm0/ΣK = {value} outside [PMIN, PMAX] = [{lo}, {hi}]")]
    OutsideValveLimits {
        /// The valve position the power needs.
        value: f64,
        /// PMIN.
        lo: f64,
        /// PMAX.
        hi: f64,
    },
    /// `UC ≤ 0 ≤ UO` does not hold, so the valve cannot be at rest at `t = 0`.
    #[error("IEEEG1 rate limits [UC, UO] = [{uc}, {uo}] exclude 0: the valve cannot rest")]
    RateLimitsExcludeZero {
        /// UO.
        uo: f64,
        /// UC.
        uc: f64,
    },
    /// `K1 + … + K8 = 0`: the turbine produces no power.
    #[error("IEEEG1 fractions K1 … K8 sum to 0: the turbine produces no power")]
    NoPowerFraction,
    /// `T1 = 0` with `T2 ≠ 0`: a lead without a lag (models.md §0.3 requires `T2 = 0`).
    #[error("IEEEG1 T1 = 0 bypasses the lead–lag, which needs T2 = 0 (T2 = {t2})")]
    LeadWithoutLag {
        /// T2.
        t2: f64,
    },
}

impl Ieeeg1InitError {
    /// Catalogue name of the parameter the initial point violates (the first, when several).
    pub fn param(&self) -> &'static str {
        match *self {
            Ieeeg1InitError::OutsideValveLimits { value, hi, .. } => {
                if value > hi {
                    "PMAX"
                } else {
                    "PMIN"
                }
            }
            Ieeeg1InitError::RateLimitsExcludeZero { uo, .. } => {
                if uo < 0.0 {
                    "UO"
                } else {
                    "UC"
                }
            }
            Ieeeg1InitError::NoPowerFraction => "K1",
            Ieeeg1InitError::LeadWithoutLag { .. } => "T2",
        }
    }
}

/// Index of `P_ref` in [`Model::set`]: right after the parameters.
pub const PREF: usize = Ieeeg1Params::COUNT;

/// An IEEEG1 instance.
#[derive(Debug, Clone)]
pub struct Ieeeg1 {
    /// Parameters.
    pub p: Ieeeg1Params,
    /// Load reference, set at initialisation (`P_ref = GV0`), pu valve.
    pub pref: f64,
    /// Valve limit mode.
    pub mode: ServoMode,
    /// Which candidate states are bypassed (bit `k` for canonical index `k`), fixed at init.
    bypass: usize,
}

impl Ieeeg1 {
    /// Initialises for mechanical power `pm0` at `Δω = 0` (models.md §3.4, "Init"):
    /// `GV = x4 … x7 = Pm0/ΣK`, `x1 = 0`, `P_ref = GV0`. Returns the instance and the initial
    /// values of its own variables in local order (see [`Model::states`],
    /// [`Model::algebraics`]).
    pub fn init(p: Ieeeg1Params, pm0: f64) -> Result<(Ieeeg1, Vec<f64>), Ieeeg1InitError> {
        if p.t1 == 0.0 && p.t2 != 0.0 {
            return Err(Ieeeg1InitError::LeadWithoutLag { t2: p.t2 });
        }
        if !(p.uc <= 0.0 && p.uo >= 0.0) {
            return Err(Ieeeg1InitError::RateLimitsExcludeZero { uo: p.uo, uc: p.uc });
        }
        let sum = p.fraction_sum();
        if sum == 0.0 {
            return Err(Ieeeg1InitError::NoPowerFraction);
        }
        let Some(gv0) = spec::in_band(pm0 / sum, p.pmin, p.pmax) else {
            return Err(Ieeeg1InitError::OutsideValveLimits { value: pm0 / sum, lo: p.pmin, hi: p.pmax });
        };
        let bypass = p
            .time_constants()
            .iter()
            .zip(BYPASSABLE)
            .enumerate()
            .fold(0, |m, (k, (t, can))| if can && *t == 0.0 { m | (1 << k) } else { m });
        let gov = Ieeeg1 { p, pref: gv0, mode: ServoMode::Free, bypass };
        let l = gov.layout();
        let mut init = vec![0.0; N + 1];
        for (k, value) in [0.0, gv0, gv0, gv0, gv0, gv0].into_iter().enumerate() {
            init[l.at[k]] = value;
        }
        init[l.n_states] = pm0;
        Ok((gov, init))
    }

    /// True when the canonical variable `k` is bypassed (an algebraic variable).
    pub fn is_bypassed(&self, k: usize) -> bool {
        self.bypass & (1 << k) != 0
    }

    fn layout(&self) -> &'static Layout {
        &LAYOUTS[self.bypass]
    }

    /// The speed path output `y_w` (eq. 1) from the local vector.
    #[inline]
    fn speed_output<T: Scalar>(&self, v: &[T]) -> T {
        let p = &self.p;
        let x1 = v[self.layout().at[X1]];
        if self.is_bypassed(X1) { x1 } else { x1 + (v[N + 1] * p.k - x1) * (p.t2 / p.t1) }
    }

    /// The free valve rate `(P_ref − y_w − GV)/T3` of eq. 2.
    #[inline]
    fn servo_rate<T: Scalar>(&self, v: &[T]) -> T {
        (c::<T>(self.pref) - self.speed_output(v) - v[self.layout().at[GV]]) / self.p.t3
    }

    /// The valve's rates (UO, UC) and positions (PMAX, PMIN) for the gate block.
    fn valve_limits(&self) -> GateLimits {
        GateLimits { up: self.p.uo, down: self.p.uc, gmax: self.p.pmax, gmin: self.p.pmin }
    }
}

/// Canonical index of the speed lead–lag state.
pub const X1: usize = 0;
/// Canonical index of the valve.
pub const GV: usize = 1;
/// Canonical index of the first turbine stage; `X4 + i` is stage `x(4 + i)`.
pub const X4: usize = 2;
/// Number of candidate states.
const N: usize = 6;
/// Which candidate states a zero time constant bypasses (`GV`'s `T3` is always positive).
const BYPASSABLE: [bool; N] = [true, false, true, true, true, true];
const NAMES: [&str; N] = ["x1", "GV", "x4", "x5", "x6", "x7"];
const STATE_EQ: [&str; N] = [
    "T1 dx1/dt = K·Δω − x1 (lag of the speed lead–lag K(1 + sT2)/(1 + sT1), models.md §3.4)",
    "dGV/dt = clamp((P_ref − y_w − GV)/T3, UC, UO), non-windup GV ∈ [PMIN, PMAX] (servo, §3.4)",
    "T4 dx4/dt = GV − x4 (steam chest, §3.4)",
    "T5 dx5/dt = x4 − x5 (second stage, §3.4)",
    "T6 dx6/dt = x5 − x6 (third stage, §3.4)",
    "T7 dx7/dt = x6 − x7 (fourth stage, §3.4)",
];
const BYPASS_EQ: [&str; N] = [
    "0 = x1 − K·Δω (T1 = 0: lead–lag bypassed, y_w = K·Δω, models.md §0.3)",
    "",
    "0 = x4 − GV (T4 = 0: stage bypassed, §3.4)",
    "0 = x5 − x4 (T5 = 0: stage bypassed, §3.4)",
    "0 = x6 − x5 (T6 = 0: stage bypassed, §3.4)",
    "0 = x7 − x6 (T7 = 0: stage bypassed, §3.4)",
];
const PM_EQ: &str = "0 = Pm − ((K1 + K2)x4 + (K3 + K4)x5 + (K5 + K6)x6 + (K7 + K8)x7) (PMECH_HP + PMECH_LP, §3.4)";

/// Local layout of the own variables for one set of bypassed states.
type Layout = bypass::Layout<N, { N + 1 }>;

const BLOCKS: bypass::Spec<N> =
    bypass::Spec { names: NAMES, state_eq: STATE_EQ, bypass_eq: BYPASS_EQ, fixed: &[("Pm", PM_EQ)] };

/// Every layout, indexed by the bypass mask.
static LAYOUTS: [Layout; 1 << N] = bypass::all::<N, { N + 1 }, { 1 << N }>(&BLOCKS);

impl Model for Ieeeg1 {
    bypass::layout_governor!("ieeeg1");

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let l = self.layout();
        let x = |k: usize| v[l.at[k]];
        let dw = v[N + 1];
        out[l.at[X1]] = lag(self.is_bypassed(X1), p.t1, dw * p.k, x(X1));
        out[l.at[GV]] = self.mode.rate(|| self.servo_rate(v), &self.valve_limits());
        let t = p.time_constants();
        for k in X4..N {
            out[l.at[k]] = lag(self.is_bypassed(k), t[k], x(k - 1), x(k));
        }
        let power =
            x(X4) * (p.k1 + p.k2) + x(X4 + 1) * (p.k3 + p.k4) + x(X4 + 2) * (p.k5 + p.k6) + x(X4 + 3) * (p.k7 + p.k8);
        out[l.n_states] = v[l.n_states] - power;
    }

    fn n_guards(&self) -> usize {
        4
    }

    /// Guards (positive while the mode holds), models.md §0.3 and §11.2, with `v` the free
    /// rate of eq. 2: Free: `UO − v`, `v − UC`, `PMAX − GV`, `GV − PMIN`; RateUp: `v − UO`,
    /// `PMAX − GV`; RateDown: `UC − v`, `GV − PMIN`; AtMax: `v`; AtMin: `−v`.
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let rate = self.servo_rate(v);
        let gv = v[self.layout().at[GV]];
        out[..4].copy_from_slice(&self.mode.guards(rate, gv, &self.valve_limits()));
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let from = self.mode;
        // On reaching a position limit GV is put exactly on it (the crossing was located to
        // the solver's time tolerance).
        let gv = self.layout().at[GV];
        let to = from.cross(k, &mut v[gv], &self.valve_limits());
        self.mode = to;
        format!("valve {} → {}", mode_name(from), mode_name(to))
    }

    fn mode(&self) -> &'static str {
        mode_name(self.mode)
    }

    /// Sets a parameter; refuses (false) to move a bypassable time constant (`T1`, `T4 … T7`)
    /// between zero and non-zero, which would change the layout, and a non-zero `T2` while
    /// `T1 = 0`.
    fn set(&mut self, param: usize, value: f64) -> bool {
        let Some(old) = self.get(param) else {
            return false;
        };
        let bypassable = matches!(param, 1 | 8 | 11 | 14 | 17);
        if (bypassable && (old == 0.0) != (value == 0.0)) || (param == 2 && self.p.t1 == 0.0 && value != 0.0) {
            return false;
        }
        match param {
            _ if self.p.set(param, value) => {}
            _ => self.pref = value,
        }
        true
    }

    fn get(&self, param: usize) -> Option<f64> {
        match param {
            PREF => Some(self.pref),
            _ => self.p.get(param),
        }
    }
}

fn mode_name(m: ServoMode) -> &'static str {
    match m {
        ServoMode::Free => "free",
        ServoMode::RateUp => "opening at UO",
        ServoMode::RateDown => "closing at UC",
        ServoMode::AtMax => "at PMAX",
        ServoMode::AtMin => "at PMIN",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::model_jacobian_mismatch;

    const MODES: [ServoMode; 5] =
        [ServoMode::Free, ServoMode::RateUp, ServoMode::RateDown, ServoMode::AtMax, ServoMode::AtMin];

    /// The public test data of models.md §3.4: K 20, T1 0.15, T2 0, T3 0.2, UO 0.1, UC −0.1,
    /// PMAX 0.903, PMIN 0, T4 0.25, K1 0.25, K2 0, T5 7.5, K3 0.25, K4 0, T6 0.4, K5 0.5, K6 0,
    /// T7 9999, K7 0, K8 0.
    fn example() -> Ieeeg1Params {
        Ieeeg1Params::from_slice(&[
            20.0, 0.15, 0.0, 0.2, 0.1, -0.1, 0.903, 0.0, 0.25, 0.25, 0.0, 7.5, 0.25, 0.0, 0.4, 0.5, 0.0, 9999.0, 0.0,
            0.0,
        ])
        .expect("20 values")
    }

    /// The example with a governor lead, asymmetric rate limits and LP fractions, so that every
    /// term is exercised, and ΣK = 0.9 ≠ 1.
    fn full() -> Ieeeg1Params {
        Ieeeg1Params {
            t2: 0.05,
            uc: -0.2,
            k2: 0.05,
            k4: 0.05,
            k5: 0.2,
            k6: 0.05,
            t7: 5.0,
            k7: 0.03,
            k8: 0.02,
            ..example()
        }
    }

    /// A non-reheat unit with the governor lag and the last two stages bypassed.
    fn bypassed() -> Ieeeg1Params {
        Ieeeg1Params { t1: 0.0, t2: 0.0, t6: 0.0, t7: 0.0, ..full() }
    }

    fn residual(gov: &Ieeeg1, v: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; N + 1];
        gov.residual(v, &mut out);
        out
    }

    /// Local vector from canonical values `[x1, GV, x4, x5, x6, x7]`, `Pm` and `Δω`.
    fn local(gov: &Ieeeg1, x: [f64; N], pm: f64, dw: f64) -> Vec<f64> {
        let l = gov.layout();
        let mut v = vec![0.0; N + 2];
        for k in 0..N {
            v[l.at[k]] = x[k];
        }
        v[l.n_states] = pm;
        v[N + 1] = dw;
        v
    }

    #[test]
    fn from_slice_takes_catalogue_order() {
        let p = example();
        assert_eq!((p.k, p.t1, p.t3, p.uo, p.uc, p.pmax), (20.0, 0.15, 0.2, 0.1, -0.1, 0.903));
        assert_eq!((p.t4, p.k1, p.t5, p.k3, p.t6, p.k5, p.t7), (0.25, 0.25, 7.5, 0.25, 0.4, 0.5, 9999.0));
        assert!(Ieeeg1Params::from_slice(&[0.0; 19]).is_none());
        assert_eq!(SPEC.params.len(), PREF);
    }

    #[test]
    fn layouts_list_states_then_pm_then_bypassed_stages() {
        let (gov, init) = Ieeeg1::init(example(), 0.7).expect("inside limits");
        assert_eq!(gov.states(), ["x1", "GV", "x4", "x5", "x6", "x7"]);
        assert_eq!(gov.algebraics(), ["Pm"]);
        assert_eq!(gov.equations().len(), 7);
        assert_eq!(init.len(), 7);
        let (gov, _) = Ieeeg1::init(bypassed(), 0.7).expect("inside limits");
        assert_eq!(gov.states(), ["GV", "x4", "x5"]);
        assert_eq!(gov.algebraics(), ["Pm", "x1", "x6", "x7"]);
        assert!(gov.equations()[4].starts_with("0 = x1 − K·Δω"));
        assert!(gov.equations()[6].starts_with("0 = x7 − x6"));
        assert!(gov.equations().iter().all(|e| !e.is_empty()));
    }

    #[test]
    fn initialisation_is_a_steady_state() {
        for p in [example(), full(), bypassed()] {
            for pm0 in [0.0, 0.5, 0.8] {
                let (gov, init) = Ieeeg1::init(p, pm0).expect("inside limits");
                let gv0 = pm0 / p.fraction_sum();
                assert_eq!(gov.pref, gv0);
                assert_eq!(init[gov.layout().at[GV]], gv0);
                assert_eq!(init[gov.layout().n_states], pm0);
                let mut v = init.clone();
                v.push(0.0);
                for (i, r) in residual(&gov, &v).iter().enumerate() {
                    assert!(r.abs() < 1e-14, "{p:?} pm0 {pm0}, equation {i}: {r}");
                }
            }
        }
    }

    #[test]
    fn init_refuses_what_cannot_start() {
        // GV0 = Pm0/ΣK: 0.85/0.9 = 0.944 > PMAX although Pm0 < PMAX.
        let err = Ieeeg1::init(full(), 0.85).expect_err("GV0 above PMAX");
        let Ieeeg1InitError::OutsideValveLimits { value, lo, hi } = err else { panic!("{err:?}") };
        assert!((value - 0.85 / 0.9).abs() < 1e-15 && lo == 0.0 && hi == 0.903);
        assert_eq!(err.param(), "PMAX");
        assert_eq!(Ieeeg1::init(example(), -0.1).expect_err("below PMIN").param(), "PMIN");
        let p = Ieeeg1Params { uc: 0.05, ..example() };
        assert_eq!(Ieeeg1::init(p, 0.5).err(), Some(Ieeeg1InitError::RateLimitsExcludeZero { uo: 0.1, uc: 0.05 }));
        let p = Ieeeg1Params { k1: 0.0, k3: 0.0, k5: 0.0, ..example() };
        assert_eq!(Ieeeg1::init(p, 0.5).err(), Some(Ieeeg1InitError::NoPowerFraction));
        let p = Ieeeg1Params { t1: 0.0, t2: 0.1, ..example() };
        assert_eq!(Ieeeg1::init(p, 0.5).err(), Some(Ieeeg1InitError::LeadWithoutLag { t2: 0.1 }));
    }

    #[test]
    fn residual_is_the_lead_lag_servo_and_stages() {
        // A hand-computed point for the full data: every coefficient appears once.
        let (gov, _) = Ieeeg1::init(full(), 0.63).expect("inside limits"); // P_ref = 0.7
        let dw = -0.002;
        let x = [-0.03, 0.72, 0.71, 0.69, 0.705, 0.7];
        let pm = 0.64;
        let out = residual(&gov, &local(&gov, x, pm, dw));
        let u = 20.0 * dw;
        let yw = -0.03 + (u + 0.03) * (0.05 / 0.15);
        let want = [
            (u + 0.03) / 0.15,
            (gov.pref - yw - 0.72) / 0.2,
            (0.72 - 0.71) / 0.25,
            (0.71 - 0.69) / 7.5,
            (0.69 - 0.705) / 0.4,
            (0.705 - 0.7) / 5.0,
        ];
        let l = gov.layout();
        for k in 0..N {
            assert!((out[l.at[k]] - want[k]).abs() < 1e-12, "{}: {} vs {}", NAMES[k], out[l.at[k]], want[k]);
        }
        let power = 0.3 * 0.71 + 0.3 * 0.69 + 0.25 * 0.705 + 0.05 * 0.7;
        assert!((out[l.n_states] - (pm - power)).abs() < 1e-15);
    }

    #[test]
    fn steady_state_droop_is_k_times_the_fractions() {
        // With Δω held: x1 = y_w = K·Δω, GV = P_ref − K·Δω = every stage, so
        // dPm = −ΣK·K·Δω (−K·Δω when ΣK = 1).
        for p in [example(), full(), bypassed()] {
            let pm0 = 0.5;
            let (gov, _) = Ieeeg1::init(p, pm0).expect("inside limits");
            for dw in [-0.003, 0.002] {
                let gv = gov.pref - p.k * dw;
                let pm = pm0 - p.fraction_sum() * p.k * dw;
                let out = residual(&gov, &local(&gov, [p.k * dw, gv, gv, gv, gv, gv], pm, dw));
                for (i, r) in out.iter().enumerate() {
                    assert!(r.abs() < 1e-12, "Δω {dw}, equation {i}: {r}");
                }
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode_and_layout() {
        for p in [full(), bypassed()] {
            let (gov, _) = Ieeeg1::init(p, 0.63).expect("inside limits");
            let v = local(&gov, [-0.03, 0.72, 0.71, 0.69, 0.705, 0.7], 0.64, -0.002);
            for mode in MODES {
                let err = model_jacobian_mismatch(&Ieeeg1 { mode, ..gov.clone() }, &v);
                assert!(err < 1e-7, "{mode:?}: {err}");
            }
        }
    }

    #[test]
    fn limited_modes_move_the_valve_at_the_limit_rate_or_not_at_all() {
        let (gov, _) = Ieeeg1::init(full(), 0.63).expect("inside limits");
        let v = local(&gov, [-0.3, 0.72, 0.71, 0.69, 0.705, 0.7], 0.64, -0.02);
        let gv = gov.layout().at[GV];
        for (mode, rate) in [(ServoMode::RateUp, 0.1), (ServoMode::RateDown, -0.2), (ServoMode::AtMax, 0.0)] {
            assert_eq!(residual(&Ieeeg1 { mode, ..gov.clone() }, &v)[gv], rate);
        }
    }

    #[test]
    fn guards_switch_to_the_right_modes_and_snap_the_valve() {
        let (mut gov, _) = Ieeeg1::init(bypassed(), 0.63).expect("inside limits"); // P_ref = 0.7
        let at = gov.layout().at;
        let mut g = [0.0; 4];
        // A large speed drop: the free rate exceeds UO.
        let mut v = local(&gov, [20.0 * -0.02, 0.8, 0.8, 0.8, 0.8, 0.8], 0.72, -0.02);
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0 && g[2] > 0.0 && g[3] > 0.0, "{g:?}");
        assert_eq!(gov.cross(0, &mut v), "valve free → opening at UO");
        gov.guards(&v, &mut g);
        assert!(g.iter().all(|g| *g > 0.0), "RateUp holds: {g:?}");
        // The valve reaches PMAX while opening.
        v[at[GV]] = 0.903 + 1e-9;
        gov.guards(&v, &mut g);
        assert!(g[1] < 0.0, "{g:?}");
        assert_eq!(gov.cross(1, &mut v), "valve opening at UO → at PMAX");
        assert_eq!((gov.mode, v[at[GV]]), (ServoMode::AtMax, 0.903));
        gov.guards(&v, &mut g);
        assert!(g[0] > 0.0, "still pushing up: {g:?}");
        // Speed back above nominal: the free rate points down, release.
        v[at[X1]] = 20.0 * 0.001;
        v[N + 1] = 0.001;
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0, "{g:?}");
        gov.cross(0, &mut v);
        assert_eq!(gov.mode, ServoMode::Free);
        // Closing: a speed rise beyond the closing rate, then PMIN.
        v[at[X1]] = 20.0 * 0.05;
        v[N + 1] = 0.05;
        gov.guards(&v, &mut g);
        assert!(g[1] < 0.0 && g[0] > 0.0, "{g:?}");
        assert_eq!(gov.cross(1, &mut v), "valve free → closing at UC");
        v[at[GV]] = -1e-9;
        gov.guards(&v, &mut g);
        assert!(g[1] < 0.0 && g[0] > 0.0, "{g:?}");
        gov.cross(1, &mut v);
        assert_eq!((gov.mode, v[at[GV]]), (ServoMode::AtMin, 0.0));
        gov.guards(&v, &mut g);
        assert!(g[0] > 0.0, "{g:?}");
        // Free-mode position guards lead straight to the limits too.
        for (k, mode, bound) in [(2, ServoMode::AtMax, 0.903), (3, ServoMode::AtMin, 0.0)] {
            gov.mode = ServoMode::Free;
            gov.cross(k, &mut v);
            assert_eq!((gov.mode, v[at[GV]]), (mode, bound));
        }
        // From RateDown, the rate guard releases to Free.
        gov.mode = ServoMode::RateDown;
        assert_eq!(gov.cross(0, &mut v), "valve closing at UC → free");
    }

    #[test]
    fn set_and_get_by_catalogue_index_then_pref() {
        let (mut gov, _) = Ieeeg1::init(full(), 0.5).expect("inside limits");
        for k in 0..=PREF {
            let value = 0.5 + k as f64;
            assert!(gov.set(k, value), "{k}");
            assert_eq!(gov.get(k), Some(value));
        }
        assert_eq!((gov.p.k, gov.p.t4, gov.p.k8, gov.pref), (0.5, 8.5, 19.5, 20.5));
        assert!(!gov.set(PREF + 1, 0.0));
        assert_eq!(gov.get(PREF + 1), None);
    }

    #[test]
    fn set_refuses_to_change_the_layout() {
        let (mut gov, _) = Ieeeg1::init(bypassed(), 0.5).expect("inside limits");
        assert!(!gov.set(1, 0.1), "T1 = 0 → 0.1 would add a state");
        assert!(!gov.set(2, 0.1), "T2 ≠ 0 with T1 = 0");
        assert!(!gov.set(8, 0.0), "T4 → 0 would remove a state");
        assert!(!gov.set(14, 1.0));
        assert!(gov.set(8, 0.3) && gov.set(17, 0.0) && gov.set(2, 0.0));
        assert_eq!((gov.p.t1, gov.p.t2, gov.p.t4, gov.p.t6), (0.0, 0.0, 0.3, 0.0));
    }
}
