//! PSS/E PSS2A: IEEE dual-input power system stabiliser type 2A (reference models.md, PSS2A).
//!
//! Canonical variables: the ramp-tracking path's `xw1 xw2 x6 xw3 xw4 x7 xr1…xr8`
//! (models/blocks/ramp_tracking.rs), then `xl1`, `xl2` (lags of the lead–lags); algebraic `Vs`
//! (PSS/E's VOTHSG, read by the exciter); inputs `dw`, `Pe` (the machine's; the input codes
//! select which each signal reads).
//!
//! ```text
//! u_i = Δω (code 1), Pe (code 3, on the machine's rating), 0 (code 0)              (eq. P0)
//! e   = Ks1·(R(s)·(yt1 + Ks3·yt2) − yt2)   (washouts, integral, ramp tracking; eqs. P1–P6)
//! T2 dxl1/dt = e − xl1,   y1 = xl1 + (T1/T2)(e − xl1)                              (eq. P7)
//! T4 dxl2/dt = y1 − xl2,  y2 = xl2 + (T3/T4)(y1 − xl2)                             (eq. P8)
//! Vs = clamp(y2, VSTMIN, VSTMAX)                                                    (eq. P9)
//! ```
//!
//! A zero `Tw2`, `Tw4`, `T6` bypasses its block and a zero `T7` leaves the gain `Ks2`; a zero
//! `T2`, `T4` bypasses its lead–lag (which then needs a zero lead); `Tw1`, `Tw3` must be
//! positive. `M·N ≤ 8` (`M = 0` or `N = 0`: no filter). The clamp's sides are modes the
//! solver switches on guards (§11.2). The electrical power is on the machine's rating (PSS/E:
//! "generator electrical power on MBASE base"). Input codes 2, 4, 5 and 6 (bus frequency,
//! accelerating power, bus voltage and its derivative) are refused, naming the code; `IB1`,
//! `IB2` (the remote buses of codes 2, 5, 6) are read and not used.

use super::bypass::{self, lag};
use super::exciter::lead_lag;
use super::nonwindup::Limit;
use super::blocks::ramp_tracking::{self as rt, PATH, Path, RampTracking};
use super::spec::{self, Build, InitError, Kind, Limits, ModelSpec, StabiliserStart, Started, Values};
pub use super::blocks::input_code::Signal;
use super::blocks::input_code::signal;
use super::{Device, Model, Scalar, c};

crate::params! {
    /// PSS2A parameters, PSS/E DYR order (the six ICONs first).
    pub struct Pss2aParams {
        ics1: "ICS1", Switch, NonNegative, "first input signal code (1 speed deviation, 3 electrical power)";
        ib1: "IB1", Switch, NonNegative, "remote bus of the first signal (0: own; codes 2, 5, 6)";
        ics2: "ICS2", Switch, NonNegative, "second input signal code (1 speed deviation, 3 electrical power)";
        ib2: "IB2", Switch, NonNegative, "remote bus of the second signal (0: own; codes 2, 5, 6)";
        m: "M", Switch, NonNegative, "ramp-tracking filter: lags per section (M·N ≤ 8)";
        n: "N", Switch, NonNegative, "ramp-tracking filter: sections (0: no filter)";
        tw1: "TW1", Time, Positive, "first washout time constant of the first input";
        tw2: "TW2", Time, NonNegative, "second washout time constant of the first input (0: bypassed)";
        t6: "T6", Time, NonNegative, "lag time constant of the first input (0: bypassed)";
        tw3: "TW3", Time, Positive, "first washout time constant of the second input";
        tw4: "TW4", Time, NonNegative, "second washout time constant of the second input (0: bypassed)";
        t7: "T7", Time, NonNegative, "lag time constant of the power integral";
        ks2: "KS2", PerUnit, Any, "gain of the power integral";
        ks3: "KS3", PerUnit, Any, "gain of the power integral into the filter";
        t8: "T8", Time, NonNegative, "ramp-tracking filter lead time constant";
        t9: "T9", Time, NonNegative, "ramp-tracking filter lag time constant";
        ks1: "KS1", PerUnit, Any, "stabiliser gain";
        t1: "T1", Time, NonNegative, "first lead time constant";
        t2: "T2", Time, NonNegative, "first lag time constant";
        t3: "T3", Time, NonNegative, "second lead time constant";
        t4: "T4", Time, NonNegative, "second lag time constant";
        vstmax: "VSTMAX", PerUnit, Any, "maximum output";
        vstmin: "VSTMIN", PerUnit, Any, "minimum output";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "pss2a",
    dyr: &["PSS2A"],
    // The codes and the filter's order are read (they select the inputs and the layout), so
    // the six ICONs are parameters in place.
    dyr_icons: &[],
    kind: Kind::Stabiliser,
    params: Pss2aParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "VSTMIN", hi: "VSTMAX", zero_hi_computed: false }],
    variables: &[
        "xw1", "xw2", "x6", "xw3", "xw4", "x7", "xr1", "xr2", "xr3", "xr4", "xr5", "xr6", "xr7", "xr8", "xl1", "xl2", "Vs",
    ],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: None,
    doc: "docs/models.md, PSS2A",
    build: Build::Stabiliser(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: StabiliserStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, Pss2aParams::from_slice)?;
    let (m, own) = Pss2a::init(p, at)?;
    let note = format!("inputs: {}, {}", m.signals[0].name(), m.signals[1].name());
    Ok(Started { device: Device::Pss2a(m), own, note })
}

const XL1: usize = PATH;
const XL2: usize = PATH + 1;
const N: usize = PATH + 2;
const L: usize = N + 1;
const IN_DW: usize = L;
const IN_PE: usize = L + 1;
static BLOCKS: bypass::Spec<N> = bypass::Spec {
    names: rt::splice(rt::PATH_NAMES, ["xl1", "xl2"]),
    state_eq: rt::splice(
        rt::PATH_STATE_EQ,
        [
            "T2 dxl1/dt = e − xl1 (lag of the lead–lag (1 + sT1)/(1 + sT2), models.md PSS2A eq. P7)",
            "T4 dxl2/dt = y1 − xl2 (lag of the lead–lag (1 + sT3)/(1 + sT4), eq. P8)",
        ],
    ),
    bypass_eq: rt::splice(
        rt::PATH_BYPASS_EQ,
        ["0 = xl1 − e (T2 = 0: lead–lag bypassed, §0.3)", "0 = xl2 − y1 (T4 = 0: lead–lag bypassed, §0.3)"],
    ),
    fixed: &[("Vs", "0 = Vs − clamp(y2, VSTMIN, VSTMAX) (eq. P9)")],
};
type Layout = bypass::Layout<N, L>;
static LAYOUTS: bypass::Interned<N, L> = bypass::Interned::new(&BLOCKS);

/// A PSS2A instance.
#[derive(Debug, Clone)]
pub struct Pss2a {
    /// Parameters.
    pub p: Pss2aParams,
    /// The two input signals.
    pub signals: [Signal; 2],
    /// Side of the output clamp (eq. P9).
    pub mode: Limit,
    path: Path,
    bypass: usize,
    layout: &'static Layout,
}

impl Pss2a {
    /// Initialises at rest (models.md PSS2A, "Init"): each first washout at its signal at rest
    /// (0 for the speed, `Pe0` on the rating for the power), every other variable 0, so
    /// `Vs = 0`. Refuses an unsupported input code, a bad filter order, a lead without its lag
    /// and `0 ∉ [VSTMIN, VSTMAX]`.
    pub fn init(p: Pss2aParams, at: StabiliserStart) -> Result<(Pss2a, Vec<f64>), InitError> {
        let signals = [signal("ICS1", p.ics1)?, signal("ICS2", p.ics2)?];
        let filter = RampTracking::new(p.m, p.n, p.t8, p.t9)?;
        for (lead, lag, name) in [(p.t1, p.t2, "T2"), (p.t3, p.t4, "T4")] {
            if lag == 0.0 && lead != 0.0 {
                return Err(InitError::Parameters {
                    param: name,
                    message: "a lead without a lag: a lead–lag with a zero lag time constant needs a zero lead",
                    help: "set the lag time constant above zero, or the lead to 0 to bypass the lead–lag",
                });
            }
        }
        if !(p.vstmin..=p.vstmax).contains(&0.0) {
            return Err(InitError::OutsideLimits {
                param: if p.vstmin > 0.0 { "VSTMIN" } else { "VSTMAX" },
                reason: format!("the output at rest, 0, is outside [VSTMIN, VSTMAX] = [{}, {}]", p.vstmin, p.vstmax),
            });
        }
        let path = path_of(&p, filter);
        let bit = |k: usize, zero: bool| usize::from(zero) << k;
        let bypass = path.bypass() | bit(XL1, p.t2 == 0.0) | bit(XL2, p.t4 == 0.0);
        let layout = LAYOUTS.get(bypass);
        let m = Pss2a { p, signals, mode: Limit::Free, path, bypass, layout };
        let rest = |s: Signal| if s == Signal::Power { at.pe0 } else { 0.0 };
        let x = path.rest([rest(signals[0]), rest(signals[1])]);
        let mut own = vec![0.0; L];
        for (k, x) in x.iter().enumerate() {
            own[layout.at[k]] = *x;
        }
        Ok((m, own))
    }

    fn layout(&self) -> &'static Layout {
        self.layout
    }

    fn is_bypassed(&self, k: usize) -> bool {
        self.bypass & (1 << k) != 0
    }

    /// Input signal `i` (eq. P0).
    #[inline]
    fn input<T: Scalar>(&self, v: &[T], i: usize) -> T {
        match self.signals[i] {
            Signal::None => c(0.0),
            Signal::Speed => v[IN_DW],
            Signal::Power => v[IN_PE],
        }
    }

    /// `(e, y1, y2)` (eqs. P6–P8) and the path's residuals.
    #[inline]
    fn chain<T: Scalar>(&self, v: &[T]) -> ([T; 3], [T; PATH]) {
        let p = &self.p;
        let at = self.layout.at;
        let x: [T; PATH] = std::array::from_fn(|k| v[at[k]]);
        let (e, path) = self.path.residual([self.input(v, 0), self.input(v, 1)], &x, self.bypass);
        let y1 = lead_lag(self.is_bypassed(XL1), p.t1, p.t2, e, v[at[XL1]]);
        let y2 = lead_lag(self.is_bypassed(XL2), p.t3, p.t4, y1, v[at[XL2]]);
        ([e, y1, y2], path)
    }
}

impl Model for Pss2a {
    fn kind(&self) -> &'static str {
        "pss2a"
    }

    fn states(&self) -> &'static [&'static str] {
        self.layout().states()
    }

    fn algebraics(&self) -> &'static [&'static str] {
        self.layout().algebraics()
    }

    /// Both machine signals are read whatever the codes (an unused one has a zero column).
    fn inputs(&self) -> &'static [&'static str] {
        &["dw", "Pe"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &self.layout().equations
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let l = self.layout();
        let at = l.at;
        let ([e, y1, y2], path) = self.chain(v);
        for (k, r) in path.into_iter().enumerate() {
            out[at[k]] = r;
        }
        out[at[XL1]] = lag(self.is_bypassed(XL1), p.t2, e, v[at[XL1]]);
        out[at[XL2]] = lag(self.is_bypassed(XL2), p.t4, y1, v[at[XL2]]);
        let vs = v[l.n_states];
        out[l.n_states] = match self.mode {
            Limit::Free => vs - y2,
            Limit::AtMax => vs - p.vstmax,
            Limit::AtMin => vs - p.vstmin,
        };
    }

    fn n_guards(&self) -> usize {
        2
    }

    /// Clamp sides on `y2` (Free: `VSTMAX − y2`, `y2 − VSTMIN`; AtMax: `y2 − VSTMAX`; AtMin:
    /// `VSTMIN − y2`).
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let p = &self.p;
        let y2 = self.chain(v).0[2];
        let g = match self.mode {
            Limit::Free => [p.vstmax - y2, y2 - p.vstmin],
            Limit::AtMax => [y2 - p.vstmax, f64::INFINITY],
            Limit::AtMin => [p.vstmin - y2, f64::INFINITY],
        };
        out[..2].copy_from_slice(&g);
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let from = self.mode;
        self.mode = from.cross(k, &mut v[self.layout().n_states], self.p.vstmin, self.p.vstmax);
        format!("Vs {} → {}", mode_name(from), mode_name(self.mode))
    }

    fn mode(&self) -> &'static str {
        mode_name(self.mode)
    }

    /// The shared parameters as [`rt::Settable`] allows; the output limits freely.
    fn set(&mut self, param: usize, value: f64) -> bool {
        let ok = settable(&self.p, &self.path).allows(param, value).unwrap_or(true);
        if !(ok && self.p.set(param, value)) {
            return false;
        }
        self.path = path_of(&self.p, self.path.filter);
        true
    }

    fn get(&self, param: usize) -> Option<f64> {
        self.p.get(param)
    }
}

/// The old values a change of a shared parameter is checked against.
fn settable(p: &Pss2aParams, path: &Path) -> rt::Settable {
    rt::Settable { tw2: p.tw2, t6: p.t6, tw4: p.tw4, t7: p.t7, t2: p.t2, t4: p.t4, order: path.filter.order() }
}

/// The shared path's data from the parameters (the filter's order from `filter`).
fn path_of(p: &Pss2aParams, filter: RampTracking) -> Path {
    let filter = RampTracking { t8: p.t8, t9: p.t9, ..filter };
    Path { tw1: p.tw1, tw2: p.tw2, t6: p.t6, tw3: p.tw3, tw4: p.tw4, t7: p.t7, ks2: p.ks2, ks3: p.ks3, ks1: p.ks1, filter }
}

fn mode_name(m: Limit) -> &'static str {
    match m {
        Limit::Free => "free",
        Limit::AtMax => "at VSTMAX",
        Limit::AtMin => "at VSTMIN",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::{model_jacobian_mismatch, own_residual, transfer_at};

    const AT: StabiliserStart = StabiliserStart { vt0: 1.02, pe0: 0.9, base_ratio: 2.0 };

    /// The PSS/E benchmark's data (reference README, PSS2A): speed and power, M 5, N 1.
    pub(crate) fn benchmark() -> Pss2aParams {
        let v = [
            1., 0., 3., 0., 5., 1., 1.5, 1.5, 0., 1.5, 0., 1.5, 0.1875, 1., 0.5, 0.1, 2., 0.59451, 0.0447, 0.59451, 0.0447,
            0.1, -0.1,
        ];
        Pss2aParams::from_slice(&v).expect("23 values")
    }

    /// Every optional block live, another filter order.
    fn full() -> Pss2aParams {
        Pss2aParams { tw2: 2.0, t6: 0.05, tw4: 3.0, m: 2.0, n: 2.0, t8: 0.3, t9: 0.15, ..benchmark() }
    }

    fn variants() -> Vec<Pss2aParams> {
        let f = full();
        vec![
            benchmark(),
            f,
            Pss2aParams { ics1: 3.0, ics2: 1.0, ..f },
            Pss2aParams { t7: 0.0, t1: 0.0, t2: 0.0, m: 0.0, n: 0.0, ..f },
            Pss2aParams { ics2: 0.0, t3: 0.0, t4: 0.0, ..f },
        ]
    }

    fn local(own: &[f64], dw: f64, pe: f64) -> Vec<f64> {
        own.iter().copied().chain([dw, pe]).collect()
    }

    #[test]
    fn from_slice_takes_catalogue_order() {
        let p = benchmark();
        assert_eq!((p.ics1, p.ics2, p.m, p.n, p.tw1, p.t6, p.t7, p.ks2, p.t8, p.t9), (1., 3., 5., 1., 1.5, 0., 1.5, 0.1875, 0.5, 0.1));
        assert_eq!((p.ks1, p.t1, p.t2, p.vstmax, p.vstmin), (2., 0.59451, 0.0447, 0.1, -0.1));
        assert_eq!(SPEC.params.len(), 23);
    }

    #[test]
    fn the_layout_follows_the_bypassed_blocks_and_the_filter_order() {
        let (m, _) = Pss2a::init(benchmark(), AT).expect("init");
        // T6, Tw4 bypassed; the filter's five stages; both lead–lags.
        assert_eq!(m.states(), ["xw1", "xw2", "xw3", "x7", "xr1", "xr2", "xr3", "xr4", "xr5", "xl1", "xl2"]);
        assert_eq!(m.algebraics(), ["Vs", "x6", "xw4", "xr6", "xr7", "xr8"]);
        assert_eq!(m.equations().len(), L);
        let (m, _) = Pss2a::init(full(), AT).expect("init");
        assert_eq!(m.states().len(), 6 + 4 + 2);
    }

    #[test]
    fn initialisation_is_at_rest_with_zero_output() {
        for p in variants() {
            let (m, own) = Pss2a::init(p, AT).expect("init");
            let v = local(&own, 0.0, AT.pe0);
            let r = own_residual(&m, &v);
            assert!(r.iter().all(|r| r.abs() < 1e-12), "{p:?}: {r:?}");
            assert_eq!(own[m.layout().n_states], 0.0);
        }
        let (m, own) = Pss2a::init(benchmark(), AT).expect("init");
        assert_eq!((own[m.layout().at[rt::XW1]], own[m.layout().at[rt::XW3]]), (0.0, 0.9), "Pe0 on the rating");
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        for p in variants() {
            let (mut m, own) = Pss2a::init(p, AT).expect("init");
            for mode in [Limit::Free, Limit::AtMax, Limit::AtMin] {
                m.mode = mode;
                let v: Vec<f64> =
                    own.iter().enumerate().map(|(i, x)| x + 0.01 * (i as f64 + 1.0)).chain([0.003, 0.93]).collect();
                let e = model_jacobian_mismatch(&m, &v);
                assert!(e < 1e-6, "{p:?} {mode:?}: {e}");
            }
        }
    }

    /// The closed-form transfer functions of eqs. P1–P9 at a real `s`: from the speed (input 1)
    /// and from the power (input 2) to `Vs`.
    fn closed_form(p: &Pss2aParams, s: f64) -> [f64; 2] {
        let washout = |t: f64| if t == 0.0 { 1.0 } else { s * t / (1.0 + s * t) };
        let lag = |t: f64| 1.0 / (1.0 + s * t);
        let lead_lag = |a: f64, b: f64| (1.0 + s * a) / (1.0 + s * b);
        let r = if p.m == 0.0 || p.n == 0.0 { 1.0 } else { (lead_lag(p.t8, p.t9) * lag(p.t9).powf(p.m - 1.0)).powf(p.n) };
        let ll = p.ks1 * lead_lag(p.t1, p.t2) * lead_lag(p.t3, p.t4);
        let first = washout(p.tw1) * washout(p.tw2) * lag(p.t6) * r * ll;
        let integral = washout(p.tw3) * washout(p.tw4) * p.ks2 * lag(p.t7);
        let second = integral * (p.ks3 * r - 1.0) * ll;
        [first, second]
    }

    #[test]
    fn the_transfer_functions_are_the_closed_form() {
        for p in variants().into_iter().filter(|p| p.ics2 != 0.0) {
            let (m, own) = Pss2a::init(p, AT).expect("init");
            let v = local(&own, 0.0, AT.pe0);
            let speed_first = p.ics1 == 1.0;
            for s in [0.05, 0.4, 1.0, 3.0, 12.0] {
                let want = closed_form(&p, s);
                let from_dw = transfer_at(&m, &v, IN_DW, m.layout().n_states, s);
                let from_pe = transfer_at(&m, &v, IN_PE, m.layout().n_states, s);
                let (w_dw, w_pe) = if speed_first { (want[0], want[1]) } else { (want[1], want[0]) };
                assert!((from_dw - w_dw).abs() < 1e-9 * (1.0 + w_dw.abs()), "{p:?} s {s}: {from_dw} vs {w_dw}");
                assert!((from_pe - w_pe).abs() < 1e-9 * (1.0 + w_pe.abs()), "{p:?} s {s}: {from_pe} vs {w_pe}");
            }
        }
    }

    #[test]
    fn a_steady_power_ramp_leaves_no_output_when_the_filter_tracks_it() {
        // With Ks3 = 1 and T8 = M·T9 the filter passes a ramp of the power integral unchanged
        // (R(s) = 1 − 0.1 s² + …), so e = Ks1·(R − 1)·yt2 and the transfer function from the
        // power is O(s³), about −0.056 s³, while the integral's own, Ks1·Ks2·Tw3·s, is O(s).
        let p = benchmark();
        let (m, own) = Pss2a::init(p, AT).expect("init");
        let v = local(&own, 0.0, AT.pe0);
        for s in [1e-2, 1e-3] {
            let h = transfer_at(&m, &v, IN_PE, m.layout().n_states, s);
            assert!((h / s.powi(3) + 0.056).abs() < 0.01, "s {s}: {h}");
        }
    }

    /// Solves the bypassed blocks' algebraic equations (each `0 = x − input`, explicit).
    fn settle_bypassed(m: &Pss2a, v: &mut [f64]) {
        for _ in 0..L {
            let r = own_residual(m, v);
            for j in m.layout().n_states + 1..L {
                v[j] -= r[j];
            }
        }
    }

    #[test]
    fn the_output_stops_at_its_limits() {
        // Without the filter (its lags hold a step back) a speed step passes the washouts, the
        // bypassed lag and both leads at once: y2 = Ks1·0.01·(T1/T2)·(T3/T4) ≈ 3.5 ≫ VSTMAX.
        let (mut m, own) = Pss2a::init(Pss2aParams { m: 0.0, n: 0.0, ..benchmark() }, AT).expect("init");
        let mut v = local(&own, 0.01, AT.pe0);
        settle_bypassed(&m, &mut v);
        let mut g = [0.0; 2];
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0, "{g:?}");
        m.cross(0, &mut v);
        assert_eq!((m.mode, v[m.layout().n_states]), (Limit::AtMax, 0.1));
        assert_eq!(own_residual(&m, &v)[m.layout().n_states], 0.0);
        v[IN_DW] = -0.01;
        settle_bypassed(&m, &mut v);
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0, "leaves when y2 falls below VSTMAX");
        m.cross(0, &mut v);
        assert_eq!(m.mode, Limit::Free);
    }

    #[test]
    fn bad_data_is_refused_naming_the_parameter() {
        let refused = |p: Pss2aParams| match Pss2a::init(p, AT) {
            Err(InitError::Parameters { param, .. } | InitError::OutsideLimits { param, .. }) => param,
            other => panic!("{other:?}"),
        };
        let p = benchmark();
        assert_eq!(refused(Pss2aParams { ics1: 2.0, ..p }), "ICS1");
        assert_eq!(refused(Pss2aParams { ics2: 4.0, ..p }), "ICS2");
        assert_eq!(refused(Pss2aParams { m: 5.0, n: 2.0, ..p }), "N");
        assert_eq!(refused(Pss2aParams { t9: 0.0, ..p }), "T9");
        assert_eq!(refused(Pss2aParams { t2: 0.0, ..p }), "T2");
        assert_eq!(refused(Pss2aParams { vstmin: 0.01, ..p }), "VSTMIN");
    }

    #[test]
    fn layout_fixing_values_cannot_change() {
        let (mut m, _) = Pss2a::init(benchmark(), AT).expect("init");
        assert!(!m.set(4, 2.0) && !m.set(8, 0.1) && !m.set(6, 0.0) && !m.set(15, 0.0) && !m.set(18, 0.0));
        assert!(m.set(15, 0.12) && m.path.filter.t9 == 0.12 && m.get(15) == Some(0.12));
        assert!(m.set(16, 3.0) && m.path.ks1 == 3.0);
    }
}
