//! PSS/E DEGOV: Woodward diesel governor, isochronous (reference models.md §3.1).
//!
//! Own variables `xa`, `xb` (electric control box), `xi` (actuator integrator), `xl` (actuator
//! lead–lag), `y2` (actuator output lag) and `Pm`; input `Δω`.
//!
//! ```text
//! u  = n_ref − Δω                                                          (speed error)
//! dxa/dt = xb,  T1·T2·dxb/dt = u − xa − T1·xb,  y1 = xa + T3·xb   (eq. 1: (1 + sT3)/(1 + sT1 + s²T1T2))
//! dxi/dt = K·y1                                 non-windup xi ∈ [TMIN, TMAX]  (eq. 2: actuator integrator)
//! T5 dxl/dt = xi − xl,  y_ll = xl + (T4/T5)(xi − xl)                           (eq. 3: lead–lag)
//! T6 dy2/dt = y_ll − y2                         non-windup y2 ∈ [TMIN, TMAX]  (eq. 4: lag)
//! τ(t) = y2(t − TD)                                                       (eq. 5: engine dead time)
//! Pm = τ·(1 + Δω)                                                         (eq. 6: torque × speed)
//! ```
//!
//! **Zero time constants.** `T2 = 0` makes the control box first order: `xb` becomes the
//! algebraic `(u − xa)/T1` (the derivative of `xa`), so `y1 = xa + T3·(u − xa)/T1` is the
//! lead–lag `(1 + sT3)/(1 + sT1)`; `T1 = 0` bypasses the box (`y1 = u`, `T3` must be 0);
//! `T5 = 0` bypasses the lead–lag (`T4` must be 0); `T6 = 0` the output lag, `y2` then being
//! the lead–lag's output clamped to `[TMIN, TMAX]` (the clamp as hybrid modes, so Newton sees
//! a smooth equation in each). `K > 0` (the catalogue).
//!
//! **Limits** (a decision, docs/models.md: PSS/E does not document the arrangement inside the
//! actuator): the integrator and the output lag each have a non-windup limit `[TMIN, TMAX]`,
//! so the integrator cannot wind up behind a saturated actuator and the output follows the
//! lead's overshoot only up to the limit.
//!
//! **Dead time.** With `TD > 0` the solver keeps the history of `y2` and sets `τ` before each
//! solve ([`Model::dead_time`], `solver::delay`); `TD` must then be at least the step (checked
//! when the case is compiled). `TD = 0` is `τ = y2`.

use super::bypass::{self, lag};
use super::nonwindup::Limit;
use super::spec::{self, Build, GovernorStart, InitError, Kind, Limits, ModelSpec, Started, Values};
use super::{DeadTime, Device, Model, Scalar, c};

crate::params! {
    /// DEGOV parameters, PSS/E DYR order, on the unit's rating.
    pub struct DegovParams {
        t1: "T1", Time, NonNegative, "control box time constant (0: box bypassed)";
        t2: "T2", Time, NonNegative, "control box time constant (0: first order)";
        t3: "T3", Time, NonNegative, "control box lead";
        k: "K", PerUnit, Positive, "actuator gain";
        t4: "T4", Time, NonNegative, "actuator lead";
        t5: "T5", Time, NonNegative, "actuator lag (0: lead–lag bypassed)";
        t6: "T6", Time, NonNegative, "actuator output lag (0: bypassed, the output a clamp)";
        td: "TD", Time, NonNegative, "engine dead time (0, or at least the step)";
        tmax: "TMAX", PerUnit, Any, "maximum actuator output (torque)";
        tmin: "TMIN", PerUnit, Any, "minimum actuator output (torque)";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "degov",
    dyr: &["DEGOV"],
    dyr_icons: &[],
    kind: Kind::Governor,
    params: DegovParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "TMIN", hi: "TMAX", zero_hi_computed: false }],
    variables: &["xa", "xb", "xi", "xl", "y2", "Pm"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: Some("nref"),
    doc: "docs/models.md, DEGOV",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, DegovParams::from_slice)?;
    let (gov, own) = Degov::init(p, at.pm0)?;
    Ok(Started::new(Device::Degov(gov), own))
}

impl spec::LimitError for DegovInitError {
    fn param(&self) -> &'static str {
        DegovInitError::param(self)
    }
}

/// Why a DEGOV cannot start at the requested power.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DegovInitError {
    /// The torque the power needs, `Pm0`, lies outside `[TMIN, TMAX]`.
    #[error("DEGOV actuator y2 = Pm0 = {value} outside [TMIN, TMAX] = [{lo}, {hi}]")]
    OutsideLimits {
        /// The actuator output the power needs.
        value: f64,
        /// TMIN.
        lo: f64,
        /// TMAX.
        hi: f64,
    },
    /// `T1 = 0` with `T3 ≠ 0`: a lead without a lag (models.md §0.3).
    #[error("DEGOV T1 = 0 bypasses the control box, which needs T3 = 0 (T3 = {t3})")]
    BoxLeadWithoutLag {
        /// T3.
        t3: f64,
    },
    /// `T5 = 0` with `T4 ≠ 0`: a lead without a lag.
    #[error("DEGOV T5 = 0 bypasses the actuator lead–lag, which needs T4 = 0 (T4 = {t4})")]
    ActuatorLeadWithoutLag {
        /// T4.
        t4: f64,
    },
}

impl DegovInitError {
    /// Catalogue name of the parameter the initial point violates.
    pub fn param(&self) -> &'static str {
        match *self {
            DegovInitError::OutsideLimits { value, hi, .. } => {
                if value > hi {
                    "TMAX"
                } else {
                    "TMIN"
                }
            }
            DegovInitError::BoxLeadWithoutLag { .. } => "T3",
            DegovInitError::ActuatorLeadWithoutLag { .. } => "T4",
        }
    }
}

/// Index of the speed reference `n_ref` in [`Model::set`]: right after the 10 catalogue
/// parameters.
pub const NREF: usize = DegovParams::COUNT;
/// Index of the delayed torque `τ = y2(t − TD)`, which the solver sets (dead time only).
pub const TAU: usize = NREF + 1;

/// A DEGOV instance: the blocks, driven by the speed error `u = n_ref − Δω`.
#[derive(Debug, Clone)]
pub struct Degov {
    /// The control box, actuator and engine.
    pub core: DegovCore,
    /// Speed reference, pu (0 at initialisation: isochronous).
    pub nref: f64,
}

/// DEGOV's blocks (eqs. 1–6 but the speed error): the control box, the actuator with its
/// limits, the engine's dead time and the speed factor, with the limit modes. Shared with a
/// droop governor that forms the control box's input `u` itself; the local indices
/// of the variables come from the model's layout ([`Slots`]).
#[derive(Debug, Clone)]
pub struct DegovCore {
    /// Parameters.
    pub p: DegovParams,
    /// The delayed actuator output `τ`, pu torque (set by the solver when `TD > 0`).
    pub tau: f64,
    /// Limit mode of the integrator `xi`.
    pub integrator: Limit,
    /// Limit mode of the output `y2`.
    pub output: Limit,
    /// Which blocks' variables are bypassed (bit `k` for canonical index `k`), fixed at init.
    bypass: usize,
}

/// Where the blocks' variables sit in a model's local vector.
#[derive(Debug, Clone, Copy)]
pub struct Slots {
    /// Local index of each canonical variable `xa, xb, xi, xl, y2`.
    pub at: [usize; N],
    /// Local index of `Pm`.
    pub pm: usize,
    /// Local index of the input `Δω`.
    pub dw: usize,
}

/// Canonical indices.
pub const XA: usize = 0;
const XB: usize = 1;
const XI: usize = 2;
const XL: usize = 3;
/// Canonical index of the actuator output.
pub const Y2: usize = 4;
/// Number of candidate states.
pub const N: usize = 5;
/// The blocks' variables, canonical order.
pub const NAMES: [&str; N] = ["xa", "xb", "xi", "xl", "y2"];
/// Their equations as states.
pub const STATE_EQ: [&str; N] = [
    "dxa/dt = xb, or T1 dxa/dt = u − xa when T2 = 0 (control box, models.md §3.1)",
    "T1·T2 dxb/dt = u − xa − T1·xb (control box, second order, §3.1)",
    "dxi/dt = K·y1, non-windup xi ∈ [TMIN, TMAX] (actuator integrator, §3.1)",
    "T5 dxl/dt = xi − xl (actuator lead–lag, §3.1)",
    "T6 dy2/dt = xl + (T4/T5)(xi − xl) − y2, non-windup y2 ∈ [TMIN, TMAX] (actuator lag, §3.1)",
];
/// Their equations when bypassed.
pub const BYPASS_EQ: [&str; N] = [
    "0 = xa − u (T1 = 0: control box bypassed, models.md §0.3)",
    "0 = xb − (u − xa)/T1, or 0 = xb when T1 = 0 (control box first order or bypassed, §3.1)",
    "",
    "0 = xl − xi (T5 = 0: lead–lag bypassed, §0.3)",
    "0 = y2 − clamp(xl + (T4/T5)(xi − xl), TMIN, TMAX) (T6 = 0: lag bypassed, §3.1)",
];
/// The equation of `Pm`, the one fixed algebraic variable.
pub const PM_EQ: &str = "0 = Pm − τ·(1 + Δω), τ = y2(t − TD) (dead time, torque × speed, §3.1)";

/// Local layout of the own variables for one set of bypassed states.
type Layout = bypass::Layout<N, { N + 1 }>;

const BLOCKS: bypass::Spec<N> =
    bypass::Spec { names: NAMES, state_eq: STATE_EQ, bypass_eq: BYPASS_EQ, fixed: &[("Pm", PM_EQ)] };

/// Every layout, indexed by the bypass mask.
static LAYOUTS: [Layout; 1 << N] = bypass::all::<N, { N + 1 }, { 1 << N }>(&BLOCKS);

impl Degov {
    /// Initialises for mechanical power `pm0` at `Δω = 0` (models.md §3.1, "Initialisation"):
    /// `xi = xl = y2 = Pm0`, control box at rest, `n_ref = 0`. Returns the instance and the
    /// initial values of its own variables in local order.
    pub fn init(p: DegovParams, pm0: f64) -> Result<(Degov, Vec<f64>), DegovInitError> {
        let gov = Degov { core: DegovCore::init(p, pm0)?, nref: 0.0 };
        let mut init = vec![0.0; N + 1];
        gov.core.place_initial(&gov.slots(), pm0, &mut init);
        Ok((gov, init))
    }

    fn layout(&self) -> &'static Layout {
        &LAYOUTS[self.core.bypass]
    }

    fn slots(&self) -> Slots {
        let l = self.layout();
        Slots { at: l.at, pm: l.n_states, dw: N + 1 }
    }
}

impl DegovCore {
    /// Checks the data and the initial torque `pm0` (at `Δω = 0`) and fixes the layout: a
    /// zero `T1`, `T2`, `T5` or `T6` bypasses its block (module docs).
    pub fn init(p: DegovParams, pm0: f64) -> Result<DegovCore, DegovInitError> {
        if p.t1 == 0.0 && p.t3 != 0.0 {
            return Err(DegovInitError::BoxLeadWithoutLag { t3: p.t3 });
        }
        if p.t5 == 0.0 && p.t4 != 0.0 {
            return Err(DegovInitError::ActuatorLeadWithoutLag { t4: p.t4 });
        }
        let Some(pm0) = spec::in_band(pm0, p.tmin, p.tmax) else {
            return Err(DegovInitError::OutsideLimits { value: pm0, lo: p.tmin, hi: p.tmax });
        };
        let bypass = [(p.t1, XA), (p.t1 * p.t2, XB), (p.t5, XL), (p.t6, Y2)]
            .iter()
            .fold(0, |m, &(t, k)| if t == 0.0 { m | 1 << k } else { m });
        Ok(DegovCore { p, tau: pm0, integrator: Limit::Free, output: Limit::Free, bypass })
    }

    /// The bypass mask (bit `k`: canonical variable `k` algebraic), for the model's layout.
    pub fn bypass(&self) -> usize {
        self.bypass
    }

    /// Writes the steady state of torque `pm0` into `own`: `xi = xl = y2 = Pm = Pm0`, the
    /// control box at rest.
    pub fn place_initial(&self, s: &Slots, pm0: f64, own: &mut [f64]) {
        for (k, value) in [0.0, 0.0, pm0, pm0, pm0].into_iter().enumerate() {
            own[s.at[k]] = value;
        }
        own[s.pm] = pm0;
    }

    fn is_bypassed(&self, k: usize) -> bool {
        self.bypass & (1 << k) != 0
    }

    /// The actuator output `y2`.
    #[inline]
    pub fn y2<T: Scalar>(s: &Slots, v: &[T]) -> T {
        v[s.at[Y2]]
    }

    /// The output of the control box, `y1` (eq. 1).
    #[inline]
    fn box_output<T: Scalar>(&self, s: &Slots, v: &[T]) -> T {
        v[s.at[XA]] + v[s.at[XB]] * self.p.t3
    }

    /// The output of the actuator's lead–lag (eq. 3).
    #[inline]
    fn lead<T: Scalar>(&self, s: &Slots, v: &[T]) -> T {
        let (xi, xl) = (v[s.at[XI]], v[s.at[XL]]);
        if self.is_bypassed(XL) { xi } else { xl + (xi - xl) * (self.p.t4 / self.p.t5) }
    }

    /// The free rates of the integrator (eq. 2) and of the output lag (eq. 4; unused when the
    /// lag is bypassed).
    #[inline]
    fn free_rates<T: Scalar>(&self, s: &Slots, v: &[T]) -> (T, T) {
        let p = &self.p;
        let t6 = if self.is_bypassed(Y2) { 1.0 } else { p.t6 };
        (self.box_output(s, v) * p.k, (self.lead(s, v) - v[s.at[Y2]]) / t6)
    }

    /// The equation of a bypassed output lag: `y2` is the lead–lag's output, or the limit it
    /// sits on.
    #[inline]
    fn clamped_output<T: Scalar>(&self, s: &Slots, v: &[T]) -> T {
        let y2 = v[s.at[Y2]];
        match self.output {
            Limit::Free => y2 - self.lead(s, v),
            Limit::AtMax => y2 - self.p.tmax,
            Limit::AtMin => y2 - self.p.tmin,
        }
    }

    /// The blocks' equations (eqs. 1–6) for the control box input `u`, into `out` at the
    /// blocks' slots and `Pm`'s.
    pub fn residual<T: Scalar>(&self, s: &Slots, v: &[T], u: T, out: &mut [T]) {
        let p = &self.p;
        let x = |k: usize| v[s.at[k]];
        out[s.at[XA]] = match (self.is_bypassed(XA), self.is_bypassed(XB)) {
            (true, _) => x(XA) - u,
            (false, true) => (u - x(XA)) / p.t1,
            (false, false) => x(XB),
        };
        out[s.at[XB]] = match (self.is_bypassed(XA), self.is_bypassed(XB)) {
            (true, _) => x(XB),
            (false, true) => x(XB) - (u - x(XA)) / p.t1,
            (false, false) => (u - x(XA) - x(XB) * p.t1) / (p.t1 * p.t2),
        };
        let (integrator, output) = self.free_rates(s, v);
        out[s.at[XI]] = self.integrator.rate(integrator);
        out[s.at[XL]] = lag(self.is_bypassed(XL), p.t5, x(XI), x(XL));
        out[s.at[Y2]] = if self.is_bypassed(Y2) { self.clamped_output(s, v) } else { self.output.rate(output) };
        let tau = if p.td > 0.0 { c(self.tau) } else { x(Y2) };
        out[s.pm] = v[s.pm] - tau * (c::<T>(1.0) + v[s.dw]);
    }

    /// Guards (positive while the mode holds), models.md §0.3: the integrator's two, then the
    /// output's two (`Limit::guards`; for a bypassed lag, a clamp of the lead–lag's output:
    /// Free `TMAX − y_ll`, `y_ll − TMIN`; AtMax `y_ll − TMAX`; AtMin `TMIN − y_ll`).
    pub fn guards(&self, s: &Slots, v: &[f64], out: &mut [f64]) {
        let p = &self.p;
        let (integrator, output) = self.free_rates(s, v);
        out[..2].copy_from_slice(&self.integrator.guards(v[s.at[XI]], integrator, p.tmin, p.tmax));
        let clamp = if self.is_bypassed(Y2) {
            let lead = self.lead(s, v);
            match self.output {
                Limit::Free => [p.tmax - lead, lead - p.tmin],
                Limit::AtMax => [lead - p.tmax, f64::INFINITY],
                Limit::AtMin => [p.tmin - lead, f64::INFINITY],
            }
        } else {
            self.output.guards(v[s.at[Y2]], output, p.tmin, p.tmax)
        };
        out[2..4].copy_from_slice(&clamp);
    }

    /// Guard `k` reached zero: switch that limit's mode, snapping its state onto the bound.
    pub fn cross(&mut self, s: &Slots, k: usize, v: &mut [f64]) -> String {
        let (lo, hi) = (self.p.tmin, self.p.tmax);
        let (what, mode, at) =
            if k < 2 { ("integrator", &mut self.integrator, XI) } else { ("actuator", &mut self.output, Y2) };
        let from = *mode;
        *mode = from.cross(k % 2, &mut v[s.at[at]], lo, hi);
        format!("{what} {} → {}", limit_name(from), limit_name(*mode))
    }

    /// The limit modes, for logs.
    pub fn mode(&self) -> &'static str {
        use Limit::{Free, AtMax, AtMin};
        match (self.integrator, self.output) {
            (Free, Free) => "free",
            (Free, AtMax) => "actuator at TMAX",
            (Free, AtMin) => "actuator at TMIN",
            (AtMax, Free) => "integrator at TMAX",
            (AtMin, Free) => "integrator at TMIN",
            (AtMax, AtMax) => "integrator and actuator at TMAX",
            (AtMin, AtMin) => "integrator and actuator at TMIN",
            (AtMax, AtMin) => "integrator at TMAX, actuator at TMIN",
            (AtMin, AtMax) => "integrator at TMIN, actuator at TMAX",
        }
    }

    /// Sets DEGOV parameter `param` (catalogue order); refuses (false) to move a bypassable
    /// time constant (`T1`, `T2`, `T5`, `T6`) between zero and non-zero, which would change
    /// the layout, a lead (`T3`, `T4`) whose lag is bypassed, and any change of the dead time
    /// (the solver's history is sized for it).
    pub fn set(&mut self, param: usize, value: f64) -> bool {
        let Some(old) = self.p.get(param) else { return false };
        let bypassable = matches!(param, 0 | 1 | 5 | 6);
        let lead_without_lag = (param == 2 && self.p.t1 == 0.0 || param == 4 && self.p.t5 == 0.0) && value != 0.0;
        if (bypassable && (old == 0.0) != (value == 0.0)) || lead_without_lag || (param == 7 && value != old) {
            return false;
        }
        self.p.set(param, value)
    }

    /// The dead time: the history of `y2` into parameter `param` (the model's index of `τ`).
    pub fn dead_time(&self, s: &Slots, param: usize) -> Option<DeadTime> {
        (self.p.td > 0.0).then(|| DeadTime { var: s.at[Y2], param, delay: self.p.td })
    }
}

/// The [`Model`] methods a model built on [`DegovCore`] (its field `core`, its `slots()`) takes
/// from the core: the limits' guards and crossings, the mode, and the dead time into the
/// model's parameter `$tau`.
macro_rules! core_limits {
    ($tau:expr) => {
        fn n_guards(&self) -> usize {
            4
        }

        /// See [`DegovCore::guards`].
        fn guards(&self, v: &[f64], out: &mut [f64]) {
            self.core.guards(&self.slots(), v, out);
        }

        fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
            let s = self.slots();
            self.core.cross(&s, k, v)
        }

        fn mode(&self) -> &'static str {
            self.core.mode()
        }

        fn dead_time(&self) -> Option<$crate::models::DeadTime> {
            self.core.dead_time(&self.slots(), $tau)
        }
    };
}
pub(crate) use core_limits;

impl Model for Degov {
    bypass::layout_governor!("degov");

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let s = self.slots();
        self.core.residual(&s, v, c::<T>(self.nref) - v[s.dw], out);
    }

    core_limits!(TAU);

    /// Sets a catalogue parameter (refusing what [`DegovCore::set`] refuses), `n_ref` at
    /// [`NREF`] or `τ` at [`TAU`].
    fn set(&mut self, param: usize, value: f64) -> bool {
        match param {
            NREF => self.nref = value,
            TAU => self.core.tau = value,
            _ => return self.core.set(param, value),
        }
        true
    }

    fn get(&self, param: usize) -> Option<f64> {
        match param {
            NREF => Some(self.nref),
            TAU => Some(self.core.tau),
            _ => self.core.p.get(param),
        }
    }
}

fn limit_name(m: Limit) -> &'static str {
    match m {
        Limit::Free => "free",
        Limit::AtMax => "at TMAX",
        Limit::AtMin => "at TMIN",
    }
}

#[cfg(test)]
pub(crate) mod testing {
    //! Data sets shared with the tests of the governors built on [`DegovCore`].
    use super::DegovParams;

    /// The public test case of models.md §3.1 without its dead time.
    pub fn reference() -> DegovParams {
        DegovParams::from_slice(&[0.0, 0.0, 0.0, 18.0, 12.0, 5.0, 0.2, 0.0, 2.0, -0.1]).expect("10 values")
    }

    /// Every block present: a second-order box with its lead, the lead–lag.
    pub fn full() -> DegovParams {
        DegovParams { t1: 0.2, t2: 0.1, t3: 0.05, ..reference() }
    }

    /// One data set per kind of layout: bypassed box, full, first-order box, bypassed
    /// lead–lag, bypassed output lag.
    pub fn layouts() -> [DegovParams; 5] {
        [
            reference(),
            full(),
            DegovParams { t2: 0.0, ..full() },
            DegovParams { t4: 0.0, t5: 0.0, ..full() },
            DegovParams { t6: 0.0, ..full() },
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::testing::{full, layouts, reference};
    use super::*;
    use crate::models::testing::{model_jacobian_mismatch, own_residual};

    /// A local vector from canonical values `[xa, xb, xi, xl, y2]`, `Pm` and `Δω`.
    fn local(gov: &Degov, canonical: [f64; N], pm: f64, dw: f64) -> Vec<f64> {
        let l = gov.layout();
        let mut v = vec![0.0; N + 2];
        for (k, x) in canonical.into_iter().enumerate() {
            v[l.at[k]] = x;
        }
        v[l.n_states] = pm;
        v[N + 1] = dw;
        v
    }

    #[test]
    fn from_slice_takes_catalogue_order() {
        let p = reference();
        assert_eq!((p.k, p.t4, p.t5, p.t6, p.tmax, p.tmin), (18.0, 12.0, 5.0, 0.2, 2.0, -0.1));
        assert!(DegovParams::from_slice(&[0.0; 9]).is_none());
        assert_eq!(SPEC.params.len(), NREF);
    }

    #[test]
    fn a_dead_time_reads_the_delayed_torque_from_its_parameter() {
        let (mut gov, init) = Degov::init(DegovParams { td: 0.5, ..full() }, 0.8).expect("inside limits");
        let d = gov.dead_time().expect("TD > 0");
        assert_eq!((d.var, d.param, d.delay), (gov.layout().at[Y2], TAU, 0.5));
        assert_eq!(gov.core.tau, 0.8, "the history starts at rest");
        let mut v = init.clone();
        v.push(0.01);
        v[gov.layout().at[Y2]] = 0.9; // the actuator has moved, the engine has not yet
        assert!((own_residual(&gov, &v)[gov.layout().n_states] - (0.8 - 0.8 * 1.01)).abs() < 1e-15);
        assert!(gov.set(TAU, 0.85));
        assert!((own_residual(&gov, &v)[gov.layout().n_states] - (0.8 - 0.85 * 1.01)).abs() < 1e-15);
        assert!(Degov::init(full(), 0.8).expect("inside limits").0.dead_time().is_none());
    }

    #[test]
    fn initialisation_is_a_steady_state_in_every_layout() {
        for p in layouts() {
            for pm0 in [-0.1, 0.0, 0.8, 2.0] {
                let (gov, init) = Degov::init(p, pm0).expect("inside limits");
                let mut v = init.clone();
                v.push(0.0);
                for (i, r) in own_residual(&gov, &v).iter().enumerate() {
                    assert!(r.abs() < 1e-14, "{p:?}, pm0 {pm0}, equation {i}: {r}");
                }
            }
        }
    }

    #[test]
    fn refuses_what_it_cannot_start_or_realise() {
        let err = Degov::init(reference(), 2.1).expect_err("above TMAX");
        assert_eq!((err.param(), err), ("TMAX", DegovInitError::OutsideLimits { value: 2.1, lo: -0.1, hi: 2.0 }));
        assert_eq!(Degov::init(reference(), -0.2).expect_err("below TMIN").param(), "TMIN");
        let lead = DegovParams { t3: 0.1, ..reference() };
        assert_eq!(Degov::init(lead, 1.0).expect_err("T1 = 0").param(), "T3");
        let lead = DegovParams { t5: 0.0, ..reference() };
        assert_eq!(Degov::init(lead, 1.0).expect_err("T5 = 0").param(), "T4");
    }

    #[test]
    fn bypassed_blocks_leave_their_variables_algebraic() {
        let (gov, _) = Degov::init(reference(), 1.0).expect("inside limits");
        // T1 = T2 = 0: the box is bypassed (xa, xb algebraic); xi, xl, y2 are states.
        assert_eq!(gov.states(), ["xi", "xl", "y2"]);
        assert_eq!(gov.algebraics(), ["Pm", "xa", "xb"]);
        let (first, _) = Degov::init(DegovParams { t2: 0.0, ..full() }, 1.0).expect("inside limits");
        assert_eq!(first.states(), ["xa", "xi", "xl", "y2"]);
        let (all, _) = Degov::init(full(), 1.0).expect("inside limits");
        assert_eq!(all.states(), NAMES);
    }

    #[test]
    fn residual_is_the_control_box_the_actuator_and_the_speed_factor() {
        // Hand-computed at a point off steady state, every block present.
        let (gov, _) = Degov::init(full(), 0.8).expect("inside limits");
        let (xa, xb, xi, xl, y2, pm, dw) = (0.01, -0.02, 0.9, 0.85, 0.82, 0.83, -0.004);
        let out = own_residual(&gov, &local(&gov, [xa, xb, xi, xl, y2], pm, dw));
        let u = 0.004;
        let y1 = xa + 0.05 * xb;
        let lead = xl + (xi - xl) * 12.0 / 5.0;
        let expected = [xb, (u - xa - 0.2 * xb) / 0.02, 18.0 * y1, (xi - xl) / 5.0, (lead - y2) / 0.2];
        let l = gov.layout();
        for (k, e) in expected.iter().enumerate() {
            assert!((out[l.at[k]] - e).abs() < 1e-12, "{}: {} against {e}", NAMES[k], out[l.at[k]]);
        }
        assert!((out[l.n_states] - (pm - y2 * (1.0 + dw))).abs() < 1e-15);
    }

    #[test]
    fn a_first_order_box_is_the_lead_lag_of_t3_over_t1() {
        // T2 = 0: y1 = xa + T3·(u − xa)/T1, with xb carrying (u − xa)/T1.
        let (gov, _) = Degov::init(DegovParams { t2: 0.0, ..full() }, 0.8).expect("inside limits");
        let (xa, dw) = (0.003, -0.01);
        let xb = (0.01 - xa) / 0.2;
        let out = own_residual(&gov, &local(&gov, [xa, xb, 0.8, 0.8, 0.8], 0.8 * 0.99, dw));
        let l = gov.layout();
        assert!((out[l.at[XA]] - xb).abs() < 1e-15 && out[l.at[XB]].abs() < 1e-15);
        assert!((out[l.at[XI]] - 18.0 * (xa + 0.05 * xb)).abs() < 1e-12);
    }

    #[test]
    fn isochronous_only_zero_speed_error_is_a_steady_state() {
        // With the unit on its own load, the integrator rests only at Δω = n_ref: no droop.
        let (mut gov, _) = Degov::init(full(), 0.8).expect("inside limits");
        let at = |gov: &Degov, dw: f64, u: f64| {
            let v = local(gov, [u, 0.0, 0.9, 0.9, 0.9], 0.9 * (1.0 + dw), dw);
            own_residual(gov, &v)[gov.layout().at[XI]]
        };
        assert!(at(&gov, 0.0, 0.0).abs() < 1e-15);
        assert!(at(&gov, -0.01, 0.01) > 0.0, "below nominal speed the integrator opens");
        assert!(gov.set(NREF, 0.02));
        assert!(at(&gov, 0.02, 0.0).abs() < 1e-15, "at the new reference it rests again");
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_layout_and_mode() {
        for p in [reference(), full(), DegovParams { t2: 0.0, ..full() }, DegovParams { t4: 0.0, t5: 0.0, ..full() }] {
            let (gov, _) = Degov::init(p, 0.8).expect("inside limits");
            for (integrator, output) in
                [(Limit::Free, Limit::Free), (Limit::AtMax, Limit::Free), (Limit::Free, Limit::AtMin)]
            {
                let g = Degov { core: DegovCore { integrator, output, ..gov.core.clone() }, ..gov.clone() };
                let v = local(&g, [0.01, -0.02, 0.9, 0.85, 0.82], 0.83, -0.004);
                let err = model_jacobian_mismatch(&g, &v);
                assert!(err < 1e-7, "{p:?} {integrator:?}/{output:?}: {err}");
            }
        }
    }

    #[test]
    fn limits_hold_the_integrator_and_the_output_separately() {
        let (mut gov, _) = Degov::init(full(), 1.9).expect("inside limits");
        let l = gov.layout();
        let mut g = [0.0; 4];
        // The integrator runs past TMAX while the speed is low: its guard trips, it snaps.
        let mut v = local(&gov, [0.02, 0.0, 2.0 + 1e-9, 1.95, 1.95], 1.95, -0.02);
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0 && g[2] > 0.0, "{g:?}");
        assert_eq!(gov.cross(0, &mut v), "integrator free → at TMAX");
        assert_eq!((gov.core.integrator, v[l.at[XI]]), (Limit::AtMax, 2.0));
        assert_eq!(own_residual(&gov, &v)[l.at[XI]], 0.0, "held");
        assert_eq!(gov.mode(), "integrator at TMAX");
        // The output reaches TMAX behind it.
        v[l.at[Y2]] = 2.0 + 1e-9;
        gov.guards(&v, &mut g);
        assert!(g[2] < 0.0, "{g:?}");
        assert_eq!(gov.cross(2, &mut v), "actuator free → at TMAX");
        assert_eq!(gov.mode(), "integrator and actuator at TMAX");
        // Speed above the reference: the integrator's drive turns inwards and it is released.
        v[N + 1] = 0.01;
        v[l.at[XA]] = -0.01;
        gov.guards(&v, &mut g);
        assert!(g[0] < 0.0, "{g:?}");
        gov.cross(0, &mut v);
        assert_eq!(gov.core.integrator, Limit::Free);
    }

    #[test]
    fn a_bypassed_output_lag_is_a_clamp_of_the_lead_lag() {
        // T6 = 0 (public droop-governor data has it): y2 follows y_ll, and sits on TMAX above it.
        let (mut gov, _) = Degov::init(DegovParams { t6: 0.0, ..full() }, 1.9).expect("inside limits");
        let l = gov.layout();
        assert_eq!(gov.algebraics(), ["Pm", "y2"]);
        let lead = |xi: f64, xl: f64| xl + (xi - xl) * 12.0 / 5.0;
        let mut v = local(&gov, [0.0, 0.0, 1.99, 1.98, 1.9], 1.9, 0.0);
        assert!((own_residual(&gov, &v)[l.at[Y2]] - (1.9 - lead(1.99, 1.98))).abs() < 1e-15);
        let mut g = [0.0; 4];
        v[l.at[XI]] = 2.0;
        v[l.at[XL]] = 1.99;
        gov.guards(&v, &mut g);
        assert!(g[2] < 0.0 && g[3] > 0.0, "y_ll = {} above TMAX: {g:?}", lead(2.0, 1.99));
        assert_eq!(gov.cross(2, &mut v), "actuator free → at TMAX");
        assert_eq!(own_residual(&gov, &v)[l.at[Y2]], v[l.at[Y2]] - 2.0);
        gov.guards(&v, &mut g);
        assert!(g[2] > 0.0, "held while y_ll stays above: {g:?}");
        v[l.at[XI]] = 1.9;
        gov.guards(&v, &mut g);
        assert!(g[2] < 0.0, "released when it falls below: {g:?}");
        assert!(!gov.set(6, 0.1), "T6 stays bypassed");
    }

    #[test]
    fn set_refuses_layout_changes_and_a_new_dead_time() {
        let (mut gov, _) = Degov::init(full(), 0.8).expect("inside limits");
        assert!(gov.set(3, 20.0) && gov.get(3) == Some(20.0));
        assert!(gov.set(0, 0.3), "T1 stays non-zero");
        assert!(!gov.set(1, 0.0), "T2 to 0 would change the layout");
        assert!(!gov.set(7, 0.5), "the dead time is fixed");
        assert!(gov.set(7, 0.0), "setting it to what it is changes nothing");
        assert!(gov.set(NREF, 0.01) && gov.get(NREF) == Some(0.01));
        assert_eq!(gov.get(TAU + 1), None);
        let (mut bypassed, _) = Degov::init(reference(), 0.8).expect("inside limits");
        assert!(!bypassed.set(2, 0.1), "a lead on a bypassed box");
    }
}
