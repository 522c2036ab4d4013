//! PSS/E DEGOV1: Woodward diesel governor with droop (reference models.md §3.2).
//!
//! DEGOV (`degov.rs`, §3.1) with a droop feedback into its control box. The blocks are DEGOV's
//! own code ([`DegovCore`]: control box, actuator with its non-windup limits, engine dead
//! time, `Pm = τ·(1 + Δω)`); this file forms their input and adds the feedback signal `fb`:
//!
//! ```text
//! u  = P_ref − Δω − DROOP·fb                                    (eq. 1: control-box input)
//! fb = y2                                   M = 0: throttle feedback              (eq. 2a)
//! TE dfb/dt = Pe − fb  (TE = 0: fb = Pe)    M = 1: electrical-power feedback      (eq. 2b)
//! P_ref = DROOP·fb0                                             (eq. 3: u = 0 at t = 0)
//! ```
//!
//! The actuator's integrator rests only at `u = 0`, so in a steady state
//! `Δω = −DROOP·(fb − fb0)`: a droop on the actuator output (M = 0) or on the electrical power
//! (M = 1). `DROOP = 0` is DEGOV.
//!
//! **Decisions** (docs/models.md, DEGOV1). `TE` filters the electrical power only: with
//! `M = 0` the actuator output `y2` (before the dead time) is fed back directly, as in the
//! PSS/E block diagram as PowerSimulationsDynamics, OpalRT's PSS/E library and InterPSS all
//! read it (the `1/(1 + sTE)` block sits on the `PELEC` path, before the switch); the reference
//! leaves this open. `Pe` is the machine's electrical power on the unit's rating (PSS/E's
//! `PELEC·SBASE/MBASE`), an input the compile stage connects to the machine's `Pe` (an isolated
//! unit's rotor then computes it, `models/isolated_rotor.rs`); `P_ref` starts at
//! `DROOP·Pe0`, the machine's initial electrical power, which is `Pm0` less the stator losses.
//!
//! Own variables `xa, xb, xi, xl, y2` (DEGOV's), `fb`, `Pm`: `fb` is a state for `M = 1`,
//! `TE > 0`, otherwise algebraic (listed after `Pm` with DEGOV's bypassed variables); inputs
//! `Δω`, and `Pe` for `M = 1`. The layout is fixed at [`Degov1::init`]; [`Model::set`] refuses
//! to change `M`, to move `TE` across zero with `M = 1`, and what DEGOV refuses.

use super::bypass;
use super::degov::{self, DegovCore, DegovParams, Slots};
use super::spec::{
    self, Bound, Build, Dim, GovernorStart, InitError, Kind, Limits, ModelSpec, ParamSpec, Started, Values,
};
use super::{Device, Model, Scalar, c};

const M: ParamSpec =
    spec::param("M", &[], Dim::Switch, Bound::ZeroOrOne, "droop signal (0: actuator output, 1: electrical power)");
const DROOP: ParamSpec = spec::param("DROOP", &[], Dim::PerUnit, Bound::NonNegative, "droop (0: isochronous, DEGOV)");
const TE: ParamSpec =
    spec::param("TE", &[], Dim::Time, Bound::NonNegative, "electrical power transducer lag (M = 1; 0: none)");

/// DEGOV1 parameters, PSS/E DYR order: `M`, DEGOV's ten, `DROOP`, `TE`.
pub const PARAMS: [ParamSpec; 13] = spec::join(&[&[M], DegovParams::SPECS, &[DROOP, TE]]);

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "degov1",
    dyr: &["DEGOV1"],
    // M is read, so it is a parameter (a switch), not an ICON kept aside.
    dyr_icons: &[],
    kind: Kind::Governor,
    params: &PARAMS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "TMIN", hi: "TMAX", zero_hi_computed: false }],
    variables: &["xa", "xb", "xi", "xl", "y2", "fb", "Pm"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: Some("Pref"),
    doc: "docs/models.md, DEGOV1",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, Degov1Params::from_slice)?;
    let (gov, own) = Degov1::init(p, at)?;
    Ok(Started::new(Device::Degov1(gov), own))
}

/// The signal the droop feeds back (`M`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feedback {
    /// `M = 0`: the actuator output `y2`.
    Throttle,
    /// `M = 1`: the electrical power `Pe`, through the `TE` lag.
    Power,
}

impl Feedback {
    fn of(m: f64) -> Option<Feedback> {
        if m == 0.0 {
            Some(Feedback::Throttle)
        } else if m == 1.0 {
            Some(Feedback::Power)
        } else {
            None
        }
    }

    fn code(self) -> f64 {
        match self {
            Feedback::Throttle => 0.0,
            Feedback::Power => 1.0,
        }
    }
}

/// DEGOV1 parameters ([`PARAMS`] order), on the unit's rating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Degov1Params {
    /// `M`.
    pub m: Feedback,
    /// `T1` … `TMIN`, DEGOV's.
    pub degov: DegovParams,
    /// `DROOP`, pu speed per pu of the feedback signal.
    pub droop: f64,
    /// `TE`, s.
    pub te: f64,
}

impl Degov1Params {
    /// From values in [`PARAMS`] order; `None` unless there are 13 and `M` is 0 or 1.
    pub fn from_slice(v: &[f64]) -> Option<Self> {
        let [m, degov @ .., droop, te] = v else { return None };
        Some(Degov1Params { m: Feedback::of(*m)?, degov: DegovParams::from_slice(degov)?, droop: *droop, te: *te })
    }
}

/// Catalogue indices of the parameters DEGOV lacks.
const M_AT: usize = 0;
const DROOP_AT: usize = 1 + DegovParams::COUNT;
const TE_AT: usize = DROOP_AT + 1;
/// Index of the power reference `P_ref` in [`Model::set`]: right after the 13 parameters.
pub const PREF: usize = PARAMS.len();
/// Index of the delayed torque `τ` (dead time only; see DEGOV).
pub const TAU: usize = PREF + 1;

/// Canonical index of `fb`, after DEGOV's five.
const FB: usize = degov::N;
/// Number of candidate states.
const N: usize = degov::N + 1;
/// Local index of the inputs `Δω` and `Pe` (after the `N + 1` own variables).
const DW: usize = N + 1;
const PE: usize = DW + 1;

const FB_EQ: &str = "TE dfb/dt = Pe − fb, u = P_ref − Δω − DROOP·fb (M = 1: power transducer, models.md §3.2)";

/// The layout's pieces, with the equation of a bypassed `fb` for each feedback.
const fn blocks(fb_bypass: &'static str) -> bypass::Spec<N> {
    let (names, state, bypassed) = (degov::NAMES, degov::STATE_EQ, degov::BYPASS_EQ);
    bypass::Spec {
        names: [names[0], names[1], names[2], names[3], names[4], "fb"],
        state_eq: [state[0], state[1], state[2], state[3], state[4], FB_EQ],
        bypass_eq: [bypassed[0], bypassed[1], bypassed[2], bypassed[3], bypassed[4], fb_bypass],
        fixed: &[("Pm", degov::PM_EQ)],
    }
}

type Layout = bypass::Layout<N, { N + 1 }>;

static THROTTLE: [Layout; 1 << N] = bypass::all::<N, { N + 1 }, { 1 << N }>(&blocks(
    "0 = fb − y2, u = P_ref − Δω − DROOP·fb (M = 0: throttle feedback, models.md §3.2)",
));
static POWER: [Layout; 1 << N] = bypass::all::<N, { N + 1 }, { 1 << N }>(&blocks(
    "0 = fb − Pe, u = P_ref − Δω − DROOP·fb (M = 1, TE = 0: power feedback unfiltered, §3.2)",
));

/// A DEGOV1 instance.
#[derive(Debug, Clone)]
pub struct Degov1 {
    /// DEGOV's blocks.
    pub core: DegovCore,
    /// Which signal the droop feeds back.
    pub feedback: Feedback,
    /// DROOP.
    pub droop: f64,
    /// TE, s.
    pub te: f64,
    /// Power reference, set at initialisation (eq. 3).
    pub pref: f64,
    /// The bypass mask: DEGOV's bits and `FB`'s, fixed at init.
    bypass: usize,
}

impl Degov1 {
    /// Initialises at `Δω = 0` for the mechanical power `at.pm0` (DEGOV's steady state) and the
    /// feedback `fb0` (`Pm0` for `M = 0`, the machine's `Pe0` for `M = 1`), with
    /// `P_ref = DROOP·fb0` so that `u = 0`. Returns the instance and its own values in local
    /// order.
    pub fn init(p: Degov1Params, at: GovernorStart) -> Result<(Degov1, Vec<f64>), InitError> {
        let core = DegovCore::init(p.degov, at.pm0).map_err(InitError::from)?;
        let fb0 = match p.m {
            Feedback::Throttle => at.pm0,
            Feedback::Power => at.pe0,
        };
        if !fb0.is_finite() {
            return Err(InitError::Internal(format!("DEGOV1: no initial electrical power ({fb0})")));
        }
        let fb_algebraic = p.m == Feedback::Throttle || p.te == 0.0;
        let bypass = core.bypass() | usize::from(fb_algebraic) << FB;
        let gov = Degov1 { core, feedback: p.m, droop: p.droop, te: p.te, pref: p.droop * fb0, bypass };
        let mut own = vec![0.0; N + 1];
        gov.core.place_initial(&gov.slots(), at.pm0, &mut own);
        own[gov.layout().at[FB]] = fb0;
        Ok((gov, own))
    }

    fn layout(&self) -> &'static Layout {
        match self.feedback {
            Feedback::Throttle => &THROTTLE[self.bypass],
            Feedback::Power => &POWER[self.bypass],
        }
    }

    fn slots(&self) -> Slots {
        let l = self.layout();
        let [xa, xb, xi, xl, y2, _] = l.at;
        Slots { at: [xa, xb, xi, xl, y2], pm: l.n_states, dw: DW }
    }

    fn input_names(&self) -> &'static [&'static str] {
        match self.feedback {
            Feedback::Throttle => &["dw"],
            Feedback::Power => &["dw", "Pe"],
        }
    }

    /// The control-box input (eq. 1).
    #[inline]
    fn speed_error<T: Scalar>(&self, v: &[T]) -> T {
        c::<T>(self.pref) - v[DW] - v[self.layout().at[FB]] * self.droop
    }
}

impl Model for Degov1 {
    bypass::layout_governor!("degov1", inputs: input_names);

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let s = self.slots();
        self.core.residual(&s, v, self.speed_error(v), out);
        let at = self.layout().at[FB];
        let fb = v[at];
        out[at] = match self.feedback {
            Feedback::Throttle => fb - DegovCore::y2(&s, v),
            Feedback::Power if self.te == 0.0 => fb - v[PE],
            Feedback::Power => (v[PE] - fb) / self.te,
        };
    }

    degov::core_limits!(TAU);

    /// Sets a catalogue parameter, `P_ref` at [`PREF`] or `τ` at [`TAU`]. Refuses a new `M`,
    /// `TE` across zero with `M = 1` (either changes the layout) and what [`DegovCore::set`]
    /// refuses.
    fn set(&mut self, param: usize, value: f64) -> bool {
        match param {
            M_AT => return value == self.feedback.code(),
            1..DROOP_AT => return self.core.set(param - 1, value),
            DROOP_AT => self.droop = value,
            TE_AT if self.feedback == Feedback::Power && (self.te == 0.0) != (value == 0.0) => return false,
            TE_AT => self.te = value,
            PREF => self.pref = value,
            TAU => self.core.tau = value,
            _ => return false,
        }
        true
    }

    fn get(&self, param: usize) -> Option<f64> {
        match param {
            M_AT => Some(self.feedback.code()),
            1..DROOP_AT => self.core.p.get(param - 1),
            DROOP_AT => Some(self.droop),
            TE_AT => Some(self.te),
            PREF => Some(self.pref),
            TAU => Some(self.core.tau),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::degov::testing::{full, layouts, reference};
    use crate::models::degov::{Degov, NREF};
    use crate::models::nonwindup::Limit;
    use crate::models::testing::{model_jacobian_mismatch, own_residual};

    fn params(m: Feedback, degov: DegovParams) -> Degov1Params {
        Degov1Params { m, degov, droop: 0.05, te: 0.05 }
    }

    /// Every layout of DEGOV with each feedback, `TE` lagged and not.
    fn cases() -> Vec<Degov1Params> {
        let mut out = Vec::new();
        for degov in layouts() {
            out.push(params(Feedback::Throttle, degov));
            out.push(params(Feedback::Power, degov));
            out.push(Degov1Params { te: 0.0, ..params(Feedback::Power, degov) });
        }
        out
    }

    fn start(pm0: f64, pe0: f64) -> GovernorStart {
        GovernorStart { pm0, pe0 }
    }

    /// The initial own values followed by the inputs `Δω` (and `Pe` with power feedback).
    fn local(gov: &Degov1, own: &[f64], dw: f64, pe: f64) -> Vec<f64> {
        let inputs = [dw, pe];
        [own, &inputs[..gov.inputs().len()]].concat()
    }

    /// Local index of an own variable by name.
    fn at(gov: &Degov1, name: &str) -> usize {
        gov.states().iter().chain(gov.algebraics()).position(|n| *n == name).expect("own variable")
    }

    #[test]
    fn the_table_is_degovs_between_the_switch_and_the_droop() {
        let names: Vec<&str> = PARAMS.iter().map(|p| p.name).collect();
        assert_eq!(names, ["M", "T1", "T2", "T3", "K", "T4", "T5", "T6", "TD", "TMAX", "TMIN", "DROOP", "TE"]);
        let p = Degov1Params::from_slice(&[1.0, 0.0, 0.0, 0.0, 18.0, 12.0, 5.0, 0.2, 0.0, 2.0, -0.1, 0.07, 0.05])
            .expect("13 values");
        assert_eq!(p, Degov1Params { m: Feedback::Power, degov: reference(), droop: 0.07, te: 0.05 });
        assert!(Degov1Params::from_slice(&[2.0; 13]).is_none(), "M is 0 or 1");
        assert!(Degov1Params::from_slice(&[0.0; 12]).is_none());
        assert_eq!((PREF, TAU), (13, 14));
    }

    #[test]
    fn initialisation_is_a_steady_state_for_either_feedback() {
        // With power feedback the machine's Pe0 (here below Pm0: stator losses) sets P_ref.
        for p in cases() {
            for (pm0, pe0) in [(0.8, 0.79), (-0.1, -0.1), (2.0, 1.97)] {
                let (gov, own) = Degov1::init(p, start(pm0, pe0)).expect("inside limits");
                let fb0 = if p.m == Feedback::Power { pe0 } else { pm0 };
                assert_eq!((own[at(&gov, "fb")], gov.pref), (fb0, 0.05 * fb0), "{p:?}");
                for (i, r) in own_residual(&gov, &local(&gov, &own, 0.0, pe0)).iter().enumerate() {
                    assert!(r.abs() < 1e-14, "{p:?}, Pm0 {pm0}, equation {i}: {r}");
                }
            }
        }
    }

    #[test]
    fn the_feedback_is_a_state_only_for_lagged_power() {
        let layout = |p: Degov1Params| Degov1::init(p, start(0.8, 0.8)).expect("inside").0;
        let lagged = layout(params(Feedback::Power, full()));
        assert_eq!(lagged.states(), ["xa", "xb", "xi", "xl", "y2", "fb"]);
        assert_eq!(lagged.inputs(), ["dw", "Pe"]);
        let throttle = layout(params(Feedback::Throttle, reference()));
        assert_eq!((throttle.states(), throttle.algebraics()), (&["xi", "xl", "y2"][..], &["Pm", "xa", "xb", "fb"][..]));
        assert_eq!(throttle.inputs(), ["dw"]);
        let unfiltered = layout(Degov1Params { te: 0.0, ..params(Feedback::Power, full()) });
        assert_eq!(unfiltered.algebraics(), ["Pm", "fb"]);
        assert!(unfiltered.equations().iter().any(|e| e.starts_with("0 = fb − Pe")));
    }

    #[test]
    fn residual_is_degovs_at_the_speed_error_with_droop() {
        // At a point off steady state, DEGOV1's blocks are DEGOV's with n_ref replaced by
        // P_ref − DROOP·fb (eq. 1), and fb follows its own equation (eq. 2).
        let (dw, pe, fb) = (-0.004, 0.83, 0.81);
        for p in cases() {
            let (gov, mut own) = Degov1::init(p, start(0.8, 0.8)).expect("inside limits");
            let (deg, _) = Degov::init(p.degov, 0.8).expect("inside limits");
            let point = [("xa", 0.01), ("xb", -0.02), ("xi", 0.9), ("xl", 0.85), ("y2", 0.82), ("Pm", 0.83)];
            for (name, x) in point {
                own[at(&gov, name)] = x;
            }
            own[at(&gov, "fb")] = fb;
            let out = own_residual(&gov, &local(&gov, &own, dw, pe));
            let mut deg = deg;
            assert!(deg.set(NREF, 0.05 * 0.8 - 0.05 * fb));
            let deg_local: Vec<f64> = deg
                .states()
                .iter()
                .chain(deg.algebraics())
                .map(|n| own[at(&gov, n)])
                .chain([dw])
                .collect();
            let want = own_residual(&deg, &deg_local);
            for (k, name) in deg.states().iter().chain(deg.algebraics()).enumerate() {
                assert!((out[at(&gov, name)] - want[k]).abs() < 1e-15, "{p:?} {name}");
            }
            let fb_eq = match (p.m, p.te) {
                (Feedback::Throttle, _) => fb - 0.82,
                (Feedback::Power, 0.0) => fb - pe,
                (Feedback::Power, te) => (pe - fb) / te,
            };
            assert!((out[at(&gov, "fb")] - fb_eq).abs() < 1e-15, "{p:?}");
        }
        // By hand, the control box bypassed: 0 = xa − u, u = P_ref − Δω − DROOP·fb.
        let (gov, mut own) = Degov1::init(params(Feedback::Power, reference()), start(0.8, 0.8)).expect("inside");
        own[at(&gov, "fb")] = fb;
        let out = own_residual(&gov, &local(&gov, &own, dw, pe));
        let u = 0.05 * 0.8 - dw - 0.05 * fb;
        assert!((out[at(&gov, "xa")] - (0.0 - u)).abs() < 1e-15);
    }

    #[test]
    fn the_integrator_rests_only_on_the_droop_line() {
        // Box bypassed (xa = u): dxi/dt = K·u vanishes exactly when Δω = −DROOP·(fb − fb0).
        let (gov, own) = Degov1::init(params(Feedback::Throttle, reference()), start(0.8, 0.8)).expect("inside");
        let rate = |dw: f64, y2: f64| {
            let mut own = own.clone();
            let u = gov.pref - dw - 0.05 * y2;
            (own[at(&gov, "xa")], own[at(&gov, "y2")], own[at(&gov, "fb")]) = (u, y2, y2);
            own_residual(&gov, &local(&gov, &own, dw, 0.0))[at(&gov, "xi")]
        };
        assert!(rate(-0.05 * 0.1, 0.9).abs() < 1e-15, "on the line");
        assert!(rate(-0.006, 0.9) > 0.0, "below it the actuator opens");
        assert!(rate(-0.004, 0.9) < 0.0, "above it the actuator closes");
    }

    #[test]
    fn with_no_droop_it_is_degov() {
        for p in cases() {
            let p = Degov1Params { droop: 0.0, ..p };
            let (gov, mut own) = Degov1::init(p, start(0.8, 0.8)).expect("inside limits");
            let (deg, _) = Degov::init(p.degov, 0.8).expect("inside limits");
            assert_eq!(gov.pref, 0.0);
            for (name, x) in [("xa", 0.01), ("xb", -0.02), ("xi", 0.9), ("xl", 0.85), ("y2", 0.82), ("fb", 0.7)] {
                own[at(&gov, name)] = x;
            }
            let out = own_residual(&gov, &local(&gov, &own, -0.004, 0.83));
            let names: Vec<&str> = deg.states().iter().chain(deg.algebraics()).copied().collect();
            let v: Vec<f64> = names.iter().map(|n| own[at(&gov, n)]).chain([-0.004]).collect();
            let want = own_residual(&deg, &v);
            for (k, name) in names.iter().enumerate() {
                assert_eq!(out[at(&gov, name)], want[k], "{p:?} {name}: bit for bit");
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_for_either_feedback_and_mode() {
        for p in cases() {
            let (gov, mut own) = Degov1::init(p, start(0.8, 0.8)).expect("inside limits");
            for (name, x) in [("xa", 0.01), ("xb", -0.02), ("xi", 0.9), ("xl", 0.85), ("y2", 0.82), ("fb", 0.7)] {
                own[at(&gov, name)] = x;
            }
            for (integrator, output) in
                [(Limit::Free, Limit::Free), (Limit::AtMax, Limit::Free), (Limit::Free, Limit::AtMin)]
            {
                let mut g = gov.clone();
                (g.core.integrator, g.core.output) = (integrator, output);
                let err = model_jacobian_mismatch(&g, &local(&g, &own, -0.004, 0.83));
                assert!(err < 1e-7, "{p:?} {integrator:?}/{output:?}: {err}");
            }
        }
    }

    #[test]
    fn set_refuses_a_new_layout_and_reaches_every_parameter() {
        let (mut gov, _) = Degov1::init(params(Feedback::Power, full()), start(0.8, 0.8)).expect("inside");
        assert!(!gov.set(M_AT, 0.0) && gov.set(M_AT, 1.0), "M is fixed");
        assert!(!gov.set(TE_AT, 0.0), "TE to 0 would make fb algebraic");
        assert!(gov.set(TE_AT, 0.1) && gov.get(TE_AT) == Some(0.1));
        assert!(gov.set(4, 20.0) && gov.core.p.k == 20.0, "K is parameter 4, after M");
        assert!(!gov.set(2, 0.0), "DEGOV's refusals hold: T2 to 0");
        assert!(gov.set(DROOP_AT, 0.04) && gov.get(DROOP_AT) == Some(0.04));
        assert!(gov.set(PREF, 0.03) && gov.get(PREF) == Some(0.03));
        assert!(gov.set(TAU, 0.7) && gov.core.tau == 0.7);
        assert_eq!((gov.get(TAU + 1), gov.set(TAU + 1, 0.0)), (None, false));
        let (mut throttle, _) = Degov1::init(params(Feedback::Throttle, full()), start(0.8, 0.8)).expect("inside");
        assert!(throttle.set(TE_AT, 0.0), "unused with throttle feedback");
    }

    #[test]
    fn the_dead_time_is_degovs_on_y2() {
        let p = params(Feedback::Power, DegovParams { td: 0.5, ..full() });
        let (gov, _) = Degov1::init(p, start(0.8, 0.8)).expect("inside limits");
        let d = gov.dead_time().expect("TD > 0");
        assert_eq!((d.var, d.param, d.delay), (at(&gov, "y2"), TAU, 0.5));
    }

    #[test]
    fn refuses_what_degov_refuses_and_a_missing_power() {
        let high = Degov1::init(params(Feedback::Throttle, reference()), start(2.1, 2.1)).expect_err("above TMAX");
        assert!(matches!(high, InitError::OutsideLimits { param: "TMAX", .. }), "{high:?}");
        let nan = Degov1::init(params(Feedback::Power, reference()), start(0.8, f64::NAN)).expect_err("no Pe");
        assert!(matches!(nan, InitError::Internal(_)));
    }
}
