//! PSS/E ST2CUT: dual-input power system stabiliser with a voltage cutoff (reference
//! models.md, ST2CUT).
//!
//! Canonical variables `xi1`, `xi2` (the input lags), `xw` (washout), `xl1…xl3` (lags of the
//! lead–lags); algebraics `Vss` (limited output) and `Vs` (PSS/E's VOTHSG, read by the exciter);
//! inputs `dw`, `Pe` (the machine's; the input codes select which each signal reads) and `vt`
//! (terminal voltage, for the cutoff).
//!
//! ```text
//! u_i  = Δω (code 1), Pe (code 3, on the machine's rating, MBASE), 0 (code 0)          (eq. S1)
//! T1 dxi1/dt = u_1 − xi1,  T2 dxi2/dt = u_2 − xi2                                 (eq. S2)
//! IN  = K1·xi1 + K2·xi2                                                           (eq. S3)
//! T4 dxw/dt  = IN − xw,   yw = (T3/T4)(IN − xw)    (sT3/(1 + sT4))                (eq. S4)
//! T6 dxl1/dt = yw − xl1,  y1 = xl1 + (T5/T6)(yw − xl1)                            (eq. S5)
//! T8 dxl2/dt = y1 − xl2,  y2 = xl2 + (T7/T8)(y1 − xl2)                            (eq. S6)
//! T10 dxl3/dt = y2 − xl3, y3 = xl3 + (T9/T10)(y2 − xl3)                           (eq. S7)
//! Vss = clamp(y3, LSMIN, LSMAX)                                                   (eq. S8)
//! Vs  = Vss if VCL < vt < VCU, else 0 (a bound of 0 is not used)                  (eq. S9)
//! ```
//!
//! A zero `T1`, `T2` bypasses its lag (`0 = xi − u`), and a zero `T6`, `T8`, `T10` its lead–lag
//! (which then needs a zero lead); `T4` must be positive. An input code 0 (no signal) keeps
//! its lag algebraic at zero. The clamp's sides and the cutoff's are modes the solver switches
//! on guards (§11.2). The electrical power is on the machine's rating, as ANDES reads it, not on
//! the system base as IEEEST's (ANDES's WECC data, tuned so, is unstable on the system base: a
//! 10 400 MVA unit's K1 = −0.04 acts as −4.2). Input codes 2, 4, 5 and 6 (bus frequency, accelerating power, bus
//! voltage and its derivative) are refused, naming the code; `IB1`, `IB2` (the remote buses of
//! codes 2, 5, 6) are read and not used.

use super::bypass::{self, lag};
pub use super::blocks::cutoff::Band;
pub use super::blocks::input_code::Signal;
use super::blocks::input_code::signal;
use super::exciter::lead_lag;
use super::nonwindup::Limit;
use super::spec::{self, Build, InitError, Kind, Limits, ModelSpec, StabiliserStart, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// ST2CUT parameters, PSS/E DYR order (the four ICONs first).
    pub struct St2cutParams {
        ics1: "ICS1", Switch, NonNegative, "first input signal code (0 none, 1 speed deviation, 3 electrical power)";
        ib1: "IB1", Switch, NonNegative, "remote bus of the first signal (0: own; codes 2, 5, 6)";
        ics2: "ICS2", Switch, NonNegative, "second input signal code (0 none, 1 speed deviation, 3 electrical power)";
        ib2: "IB2", Switch, NonNegative, "remote bus of the second signal (0: own; codes 2, 5, 6)";
        k1: "K1", PerUnit, Any, "first input gain";
        k2: "K2", PerUnit, Any, "second input gain";
        t1: "T1", Time, NonNegative, "first input lag time constant";
        t2: "T2", Time, NonNegative, "second input lag time constant";
        t3: "T3", Time, NonNegative, "washout numerator time constant";
        t4: "T4", Time, Positive, "washout denominator time constant";
        t5: "T5", Time, NonNegative, "first lead time constant";
        t6: "T6", Time, NonNegative, "first lag time constant";
        t7: "T7", Time, NonNegative, "second lead time constant";
        t8: "T8", Time, NonNegative, "second lag time constant";
        t9: "T9", Time, NonNegative, "third lead time constant";
        t10: "T10", Time, NonNegative, "third lag time constant";
        lsmax: "LSMAX", PerUnit, Any, "maximum output";
        lsmin: "LSMIN", PerUnit, Any, "minimum output";
        vcu: "VCU", PerUnit, NonNegative, "terminal voltage above which the output is cut off (0: not used)";
        vcl: "VCL", PerUnit, NonNegative, "terminal voltage below which the output is cut off (0: not used)";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "st2cut",
    dyr: &["ST2CUT"],
    // The codes are read (they select the inputs), so the four ICONs are parameters in place.
    dyr_icons: &[],
    kind: Kind::Stabiliser,
    params: St2cutParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "LSMIN", hi: "LSMAX", zero_hi_computed: false }],
    variables: &["xi1", "xi2", "xw", "xl1", "xl2", "xl3", "Vss", "Vs"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: None,
    doc: "docs/models.md, ST2CUT",
    build: Build::Stabiliser(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: StabiliserStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, St2cutParams::from_slice)?;
    let (m, own) = St2cut::init(p, at)?;
    let note = format!("inputs: {}, {}", m.signals[0].name(), m.signals[1].name());
    Ok(Started { device: Device::St2cut(m), own, note })
}

const XI1: usize = 0;
const XI2: usize = 1;
const XW: usize = 2;
const XL1: usize = 3;
const XL2: usize = 4;
const XL3: usize = 5;
const N: usize = 6;
const L: usize = N + 2;
const IN_DW: usize = L;
const IN_PE: usize = L + 1;
const IN_VT: usize = L + 2;
const BLOCKS: bypass::Spec<N> = bypass::Spec {
    names: ["xi1", "xi2", "xw", "xl1", "xl2", "xl3"],
    state_eq: [
        "T1 dxi1/dt = u_1 − xi1 (first input lag, models.md ST2CUT eq. S2)",
        "T2 dxi2/dt = u_2 − xi2 (second input lag, eq. S2)",
        "T4 dxw/dt = IN − xw, IN = K1·xi1 + K2·xi2 (washout sT3/(1 + sT4), eqs. S3–S4)",
        "T6 dxl1/dt = yw − xl1 (lag of the lead–lag (1 + sT5)/(1 + sT6), eq. S5)",
        "T8 dxl2/dt = y1 − xl2 (lag of the lead–lag (1 + sT7)/(1 + sT8), eq. S6)",
        "T10 dxl3/dt = y2 − xl3 (lag of the lead–lag (1 + sT9)/(1 + sT10), eq. S7)",
    ],
    bypass_eq: [
        "0 = xi1 − u_1 (T1 = 0: lag bypassed, §0.3)",
        "0 = xi2 − u_2 (T2 = 0 or no second signal: lag bypassed, §0.3)",
        "",
        "0 = xl1 − yw (T6 = 0: lead–lag bypassed, §0.3)",
        "0 = xl2 − y1 (T8 = 0: lead–lag bypassed, §0.3)",
        "0 = xl3 − y2 (T10 = 0: lead–lag bypassed, §0.3)",
    ],
    fixed: &[
        ("Vss", "0 = Vss − clamp(y3, LSMIN, LSMAX) (eq. S8)"),
        ("Vs", "0 = Vs − Vss inside VCL < vt < VCU, 0 = Vs outside (eq. S9)"),
    ],
};
type Layout = bypass::Layout<N, L>;
static LAYOUTS: [Layout; 1 << N] = bypass::all::<N, L, { 1 << N }>(&BLOCKS);


/// An ST2CUT instance.
#[derive(Debug, Clone)]
pub struct St2cut {
    /// Parameters.
    pub p: St2cutParams,
    /// The two input signals.
    pub signals: [Signal; 2],
    /// Side of the output clamp (eq. S8).
    pub mode: Limit,
    /// Cutoff (eq. S9).
    pub band: Band,
    bypass: usize,
}

impl St2cut {
    /// Initialises at rest (models.md ST2CUT, "Init"): each input lag at its signal at rest
    /// (0 for the speed, `Pe0` on the rating for the power), `xw = IN0`, the lead–lags at
    /// 0, so `Vss = Vs = 0`. Refuses an unsupported input code, a lead without its lag and
    /// `0 ∉ [LSMIN, LSMAX]`.
    pub fn init(p: St2cutParams, at: StabiliserStart) -> Result<(St2cut, Vec<f64>), InitError> {
        let signals = [signal("ICS1", p.ics1)?, signal("ICS2", p.ics2)?];
        for (lead, lag, name) in [(p.t5, p.t6, "T6"), (p.t7, p.t8, "T8"), (p.t9, p.t10, "T10")] {
            if lag == 0.0 && lead != 0.0 {
                return Err(InitError::Parameters {
                    param: name,
                    message: "a lead without a lag: a lead–lag with a zero lag time constant needs a zero lead",
                    help: "set the lag time constant above zero, or the lead to 0 to bypass the lead–lag",
                });
            }
        }
        if !(p.lsmin..=p.lsmax).contains(&0.0) {
            return Err(InitError::OutsideLimits {
                param: if p.lsmin > 0.0 { "LSMIN" } else { "LSMAX" },
                reason: format!("the output at rest, 0, is outside [LSMIN, LSMAX] = [{}, {}]", p.lsmin, p.lsmax),
            });
        }
        let bit = |k: usize, zero: bool| usize::from(zero) << k;
        let bypass = bit(XI1, p.t1 == 0.0)
            | bit(XI2, p.t2 == 0.0 || signals[1] == Signal::None)
            | bit(XL1, p.t6 == 0.0)
            | bit(XL2, p.t8 == 0.0)
            | bit(XL3, p.t10 == 0.0);
        let mut m =
            St2cut { p, signals, mode: Limit::Free, band: Band::In, bypass };
        m.band = m.band_at(at.vt0);
        let rest = |s: Signal| match s {
            Signal::Power => at.pe0,
            Signal::None | Signal::Speed => 0.0,
        };
        let (u1, u2) = (rest(signals[0]), rest(signals[1]));
        let l = m.layout();
        let mut own = vec![0.0; L];
        (own[l.at[XI1]], own[l.at[XI2]], own[l.at[XW]]) = (u1, u2, p.k1 * u1 + p.k2 * u2);
        Ok((m, own))
    }

    fn layout(&self) -> &'static Layout {
        &LAYOUTS[self.bypass]
    }

    fn is_bypassed(&self, k: usize) -> bool {
        self.bypass & (1 << k) != 0
    }

    fn band_at(&self, vt: f64) -> Band {
        Band::at(vt, self.p.vcu, self.p.vcl)
    }

    /// Input signal `i` (eq. S1).
    #[inline]
    fn input<T: Scalar>(&self, v: &[T], i: usize) -> T {
        match self.signals[i] {
            Signal::None => c(0.0),
            Signal::Speed => v[IN_DW],
            Signal::Power => v[IN_PE],
        }
    }

    /// `[IN, yw, y1, y2, y3]` (eqs. S3–S7).
    #[inline]
    fn chain<T: Scalar>(&self, v: &[T]) -> [T; 5] {
        let p = &self.p;
        let at = self.layout().at;
        let input = v[at[XI1]] * p.k1 + v[at[XI2]] * p.k2;
        let yw = (input - v[at[XW]]) * (p.t3 / p.t4);
        let y1 = lead_lag(self.is_bypassed(XL1), p.t5, p.t6, yw, v[at[XL1]]);
        let y2 = lead_lag(self.is_bypassed(XL2), p.t7, p.t8, y1, v[at[XL2]]);
        let y3 = lead_lag(self.is_bypassed(XL3), p.t9, p.t10, y2, v[at[XL3]]);
        [input, yw, y1, y2, y3]
    }
}

impl Model for St2cut {
    fn kind(&self) -> &'static str {
        "st2cut"
    }

    fn states(&self) -> &'static [&'static str] {
        self.layout().states()
    }

    fn algebraics(&self) -> &'static [&'static str] {
        self.layout().algebraics()
    }

    /// Both machine signals are read whatever the codes (an unused one has a zero column).
    fn inputs(&self) -> &'static [&'static str] {
        &["dw", "Pe", "vt"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &self.layout().equations
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let l = self.layout();
        let at = l.at;
        let [input, yw, y1, y2, y3] = self.chain(v);
        out[at[XI1]] = lag(self.is_bypassed(XI1), p.t1, self.input(v, 0), v[at[XI1]]);
        out[at[XI2]] = lag(self.is_bypassed(XI2), p.t2, self.input(v, 1), v[at[XI2]]);
        out[at[XW]] = (input - v[at[XW]]) / p.t4;
        out[at[XL1]] = lag(self.is_bypassed(XL1), p.t6, yw, v[at[XL1]]);
        out[at[XL2]] = lag(self.is_bypassed(XL2), p.t8, y1, v[at[XL2]]);
        out[at[XL3]] = lag(self.is_bypassed(XL3), p.t10, y2, v[at[XL3]]);
        let (vss, vs) = (v[l.n_states], v[l.n_states + 1]);
        out[l.n_states] = match self.mode {
            Limit::Free => vss - y3,
            Limit::AtMax => vss - p.lsmax,
            Limit::AtMin => vss - p.lsmin,
        };
        out[l.n_states + 1] = match self.band {
            Band::In => vs - vss,
            Band::Above | Band::Below => vs,
        };
    }

    fn n_guards(&self) -> usize {
        4
    }

    /// Clamp sides on `y3` (0, 1) and the cutoff (2: `VCU − vt` inside, `vt − VCU` above;
    /// 3: `vt − VCL` inside, `VCL − vt` below; `+∞` for a bound not used).
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let p = &self.p;
        let y3 = self.chain(v)[4];
        let clamp = match self.mode {
            Limit::Free => [p.lsmax - y3, y3 - p.lsmin],
            Limit::AtMax => [y3 - p.lsmax, f64::INFINITY],
            Limit::AtMin => [p.lsmin - y3, f64::INFINITY],
        };
        let vt = v[IN_VT];
        let band = self.band.guards(vt, p.vcu, p.vcl);
        out[..4].copy_from_slice(&[clamp[0], clamp[1], band[0], band[1]]);
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        if k < 2 {
            let from = self.mode;
            self.mode = from.cross(k, &mut v[self.layout().n_states], self.p.lsmin, self.p.lsmax);
            return format!("Vss {} → {}", mode_name(from), mode_name(self.mode));
        }
        let text;
        (self.band, text) = self.band.cross(k - 2);
        text
    }

    fn mode(&self) -> &'static str {
        match self.band {
            Band::In => mode_name(self.mode),
            other => other.name(),
        }
    }

    /// The codes and buses (0 to 3) are fixed (they decide the inputs); a lag time constant
    /// cannot cross zero, nor a lead become non-zero without its lag; `T4` stays positive.
    fn set(&mut self, param: usize, value: f64) -> bool {
        let p = &self.p;
        let same_zero = |old: f64| (value == 0.0) == (old == 0.0);
        let ok = match param {
            0..=3 => false,
            6 => same_zero(p.t1),
            7 => same_zero(p.t2),
            9 => value > 0.0,
            10 => p.t6 != 0.0 || value == 0.0,
            11 => same_zero(p.t6),
            12 => p.t8 != 0.0 || value == 0.0,
            13 => same_zero(p.t8),
            14 => p.t10 != 0.0 || value == 0.0,
            15 => same_zero(p.t10),
            _ => true,
        };
        ok && self.p.set(param, value)
    }

    fn get(&self, param: usize) -> Option<f64> {
        self.p.get(param)
    }
}

fn mode_name(m: Limit) -> &'static str {
    match m {
        Limit::Free => "free",
        Limit::AtMax => "at LSMAX",
        Limit::AtMin => "at LSMIN",
    }
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::{model_jacobian_mismatch, own_residual};

    const AT: StabiliserStart = StabiliserStart { vt0: 1.02, pe0: 0.9, base_ratio: 2.0 };

    /// ANDES ieee14 unit 2's record: speed input, K1 10, T3 = T4 = 3, three lead–lags.
    fn ieee14() -> St2cutParams {
        let v = [1., 0., 0., 0., 10., 0., 0., 0., 3., 3., 0.15, 0.05, 0.15, 0.05, 0.15, 0.05, 0.05, -0.05, 0., 0.];
        St2cutParams::from_slice(&v).expect("20 values")
    }

    /// Both inputs, both lags, a cutoff band.
    fn full() -> St2cutParams {
        St2cutParams { ics2: 3.0, k2: 0.4, t1: 0.02, t2: 0.3, vcu: 1.2, vcl: 0.8, ..ieee14() }
    }

    fn local(own: &[f64], dw: f64, pe: f64, vt: f64) -> Vec<f64> {
        own.iter().copied().chain([dw, pe, vt]).collect()
    }

    fn variants() -> Vec<St2cutParams> {
        let f = full();
        vec![
            ieee14(),
            f,
            St2cutParams { ics1: 3.0, ics2: 1.0, ..f },
            St2cutParams { t1: 0.0, t2: 0.0, t5: 0.0, t6: 0.0, t9: 0.0, t10: 0.0, ..f },
            St2cutParams { ics2: 0.0, t8: 0.0, t7: 0.0, ..f },
        ]
    }

    #[test]
    fn initialisation_is_at_rest_with_zero_output() {
        for p in variants() {
            let (m, own) = St2cut::init(p, AT).expect("init");
            let v = local(&own, 0.0, AT.pe0, AT.vt0);
            let r = own_residual(&m, &v);
            assert!(r.iter().all(|r| r.abs() < 1e-12), "{p:?}: {r:?}");
            let l = m.layout();
            assert_eq!((own[l.n_states], own[l.n_states + 1]), (0.0, 0.0));
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        for p in variants() {
            let (mut m, own) = St2cut::init(p, AT).expect("init");
            let v: Vec<f64> = own.iter().map(|x| x * 1.1 + 0.01).chain([0.003, 0.95, 1.01]).collect();
            for mode in [Limit::Free, Limit::AtMax, Limit::AtMin] {
                for band in [Band::In, Band::Above] {
                    (m.mode, m.band) = (mode, band);
                    let e = model_jacobian_mismatch(&m, &v);
                    assert!(e < 1e-6, "{p:?} {mode:?} {band:?}: {e}");
                }
            }
        }
    }

    #[test]
    fn a_speed_step_passes_the_washout_and_reaches_the_clamp() {
        let (mut m, own) = St2cut::init(ieee14(), AT).expect("init");
        // At once the washout passes T3/T4 = 1 and each lead–lag T5/T6 = 3: 10·0.01·27 = 2.7.
        let mut v = local(&own, 0.01, AT.pe0, AT.vt0);
        v[m.layout().at[XI1]] = 0.01; // T1 = 0: the input lag is the signal itself
        assert!((m.chain(&v)[4] - 2.7).abs() < 1e-12, "{}", m.chain(&v)[4]);
        let mut g = [0.0; 4];
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0, "{g:?}");
        m.cross(0, &mut v.clone());
        assert_eq!(m.mode(), "at LSMAX");
    }

    #[test]
    fn unsupported_input_codes_are_refused_by_name() {
        for (p, name, code) in [
            (St2cutParams { ics1: 2.0, ..ieee14() }, "ICS1", "code 2"),
            (St2cutParams { ics2: 4.0, ..ieee14() }, "ICS2", "code 4"),
            (St2cutParams { ics1: 6.0, ..ieee14() }, "ICS1", "code 6"),
        ] {
            let Err(InitError::Parameters { param, message, .. }) = St2cut::init(p, AT) else { panic!("{p:?}") };
            assert_eq!(param, name);
            assert!(message.contains(code), "{message}");
        }
        assert!(St2cut::init(St2cutParams { t6: 0.0, ..ieee14() }, AT).is_err(), "lead without lag");
    }

    #[test]
    fn set_keeps_the_layout() {
        let (mut m, _) = St2cut::init(ieee14(), AT).expect("init");
        assert!(!m.set(0, 3.0) && !m.set(9, 0.0) && !m.set(6, 0.1) && !m.set(11, 0.0));
        assert!(m.set(4, 12.0) && m.get(4) == Some(12.0));
    }
}
