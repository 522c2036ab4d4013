//! PSS/E IEEEST: IEEE standard power system stabiliser (reference models.md, IEEEST).
//!
//! Canonical variables `xf1…xf4` (the filter), `xl1`, `xl2` (lags of the lead–lags), `xw`
//! (washout); algebraics `Vss` (limited output) and `Vs` (PSS/E's VOTHSG, read by the
//! exciter); inputs the signal the input code `ICS` selects (`dw`, or the machine's `Pe`)
//! and `vt` (terminal voltage, for the cutoff).
//!
//! ```text
//! u   = Δω (ICS 1)  or  Pe·MBASE/SBASE (ICS 3, PSS/E's PELEC on the system base)   (eq. I1)
//! F(s) = (1 + A5 s + A6 s²) / ((1 + A1 s + A2 s²)(1 + A3 s + A4 s²))               (eq. I2)
//!      = N(s)/D(s),  D(s) = 1 + d1 s + d2 s² + d3 s³ + d4 s⁴ of degree n
//!   xf1 = z, xf2 = z′, …:  dxf_k/dt = xf_(k+1),  d_n z⁽ⁿ⁾ = u − Σ_(k<n) d_k z⁽ᵏ⁾
//!   y_f = z + A5 z′ + A6 z″  (z⁽ⁿ⁾ from the line above when n ≤ 2)
//! T2 dxl1/dt = y_f − xl1,  y1 = xl1 + (T1/T2)(y_f − xl1)                          (eq. I3)
//! T4 dxl2/dt = y1 − xl2,   y2 = xl2 + (T3/T4)(y1 − xl2)                           (eq. I4)
//! T6 dxw/dt  = y2 − xw,    yw = KS·(T5/T6)(y2 − xw)   (KS·sT5/(1 + sT6))          (eq. I5)
//! Vss = clamp(yw, LSMIN, LSMAX)                                                   (eq. I6)
//! Vs  = Vss if VCL < vt < VCU, else 0 (a bound of 0 is not used)                  (eq. I7)
//! ```
//!
//! The filter is one controllable canonical realisation of `F(s)` of the order of its
//! denominator (0 to 4 states; the unused `xf` are algebraic zeros); a numerator of higher
//! degree than the denominator is refused. `T2 = 0` (`T4 = 0`) bypasses its lead–lag (PSS/E:
//! a gain of 1, the lag algebraic `0 = x − input`, §0.3) and needs `T1 = 0` (`T3 = 0`). `T6`
//! must be positive. The clamp's sides and the cutoff's are modes the solver switches on
//! guards (§11.2). Input codes 2, 4, 5 and 6 (bus frequency, accelerating power, bus voltage
//! and its derivative) are refused, naming the code; `IB` (the remote bus of codes 2, 5, 6) is
//! read and not used.

use super::bypass::{self, lag};
pub use super::blocks::cutoff::Band;
use super::exciter::lead_lag;
use super::nonwindup::Limit;
use super::spec::{self, Build, InitError, Kind, Limits, ModelSpec, StabiliserStart, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// IEEEST parameters, PSS/E DYR order (the two ICONs first).
    pub struct IeeestParams {
        ics: "ICS", Switch, Positive, "input signal code (1 speed deviation, 3 electrical power)";
        ib: "IB", Switch, NonNegative, "remote bus of a bus signal (0: own; codes 2, 5, 6)";
        a1: "A1", PerUnit, NonNegative, "filter denominator coefficient of s (s)";
        a2: "A2", PerUnit, NonNegative, "filter denominator coefficient of s² (s²)";
        a3: "A3", PerUnit, NonNegative, "second filter denominator coefficient of s (s)";
        a4: "A4", PerUnit, NonNegative, "second filter denominator coefficient of s² (s²)";
        a5: "A5", PerUnit, NonNegative, "filter numerator coefficient of s (s)";
        a6: "A6", PerUnit, NonNegative, "filter numerator coefficient of s² (s²)";
        t1: "T1", Time, NonNegative, "first lead time constant";
        t2: "T2", Time, NonNegative, "first lag time constant";
        t3: "T3", Time, NonNegative, "second lead time constant";
        t4: "T4", Time, NonNegative, "second lag time constant";
        t5: "T5", Time, NonNegative, "washout numerator time constant";
        t6: "T6", Time, Positive, "washout denominator time constant";
        ks: "KS", PerUnit, Any, "stabiliser gain";
        lsmax: "LSMAX", PerUnit, Any, "maximum output";
        lsmin: "LSMIN", PerUnit, Any, "minimum output";
        vcu: "VCU", PerUnit, NonNegative, "terminal voltage above which the output is cut off (0: not used)";
        vcl: "VCL", PerUnit, NonNegative, "terminal voltage below which the output is cut off (0: not used)";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "ieeest",
    dyr: &["IEEEST"],
    // ICS is read (it selects the input), so both ICONs are parameters (switches) in place.
    dyr_icons: &[],
    kind: Kind::Stabiliser,
    params: IeeestParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "LSMIN", hi: "LSMAX", zero_hi_computed: false }],
    variables: &["xf1", "xf2", "xf3", "xf4", "xl1", "xl2", "xw", "Vss", "Vs"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: None,
    doc: "docs/models.md, IEEEST",
    build: Build::Stabiliser(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: StabiliserStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, IeeestParams::from_slice)?;
    let (m, own) = Ieeest::init(p, at)?;
    let note = match m.signal {
        Signal::Speed => "input: speed deviation",
        Signal::Power => "input: electrical power",
    };
    Ok(Started { device: Device::Ieeest(m), own, note: note.into() })
}

/// The input signal (eq. I1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// ICS 1: rotor speed deviation, pu.
    Speed,
    /// ICS 3: electrical power, pu on the system base.
    Power,
}

/// The input code, or why it is refused.
fn signal(ics: f64) -> Result<Signal, InitError> {
    let refuse = |message: &'static str| InitError::Parameters {
        param: "ICS",
        message,
        help: "IEEEST runs with ICS 1 (rotor speed deviation) or ICS 3 (electrical power)",
    };
    match ics {
        1.0 => Ok(Signal::Speed),
        3.0 => Ok(Signal::Power),
        2.0 => Err(refuse("input signal code ICS 2 (bus frequency deviation) is not supported")),
        4.0 => Err(refuse("input signal code ICS 4 (accelerating power) is not supported")),
        5.0 => Err(refuse("input signal code ICS 5 (bus voltage) is not supported")),
        6.0 => Err(refuse("input signal code ICS 6 (derivative of bus voltage) is not supported")),
        _ => Err(refuse("input signal code ICS is not a PSS/E code (1 to 6)")),
    }
}

/// Canonical indices: the filter `xf1…xf4` (0 to 3), then:
const XL1: usize = 4;
const XL2: usize = 5;
const XW: usize = 6;
const N: usize = 7;
const L: usize = N + 2;
/// Local index of the input signal and of `vt`.
const IN_U: usize = L;
const IN_VT: usize = L + 1;
const BLOCKS: bypass::Spec<N> = bypass::Spec {
    names: ["xf1", "xf2", "xf3", "xf4", "xl1", "xl2", "xw"],
    state_eq: [
        "dxf1/dt = xf2, or d1·dxf1/dt = u − xf1 (filter F(s), models.md IEEEST eq. I2)",
        "dxf2/dt = xf3, or d2·dxf2/dt = u − xf1 − d1·xf2 (filter, eq. I2)",
        "dxf3/dt = xf4, or d3·dxf3/dt = u − xf1 − d1·xf2 − d2·xf3 (filter, eq. I2)",
        "d4·dxf4/dt = u − xf1 − d1·xf2 − d2·xf3 − d3·xf4 (filter, eq. I2)",
        "T2 dxl1/dt = y_f − xl1 (lag of the lead–lag (1 + sT1)/(1 + sT2), eq. I3)",
        "T4 dxl2/dt = y1 − xl2 (lag of the lead–lag (1 + sT3)/(1 + sT4), eq. I4)",
        "T6 dxw/dt = y2 − xw (washout KS·sT5/(1 + sT6), eq. I5)",
    ],
    bypass_eq: [
        "0 = xf1 − u (no filter: F = 1, eq. I2)",
        "0 = xf2 (filter of lower order, eq. I2)",
        "0 = xf3 (filter of lower order, eq. I2)",
        "0 = xf4 (filter of lower order, eq. I2)",
        "0 = xl1 − y_f (T2 = 0: lead–lag bypassed, §0.3)",
        "0 = xl2 − y1 (T4 = 0: lead–lag bypassed, §0.3)",
        "",
    ],
    fixed: &[
        ("Vss", "0 = Vss − clamp(yw, LSMIN, LSMAX) (eq. I6)"),
        ("Vs", "0 = Vs − Vss inside VCL < vt < VCU, 0 = Vs outside (eq. I7)"),
    ],
};
type Layout = bypass::Layout<N, L>;
static LAYOUTS: [Layout; 1 << N] = bypass::all::<N, L, { 1 << N }>(&BLOCKS);


/// An IEEEST instance.
#[derive(Debug, Clone)]
pub struct Ieeest {
    /// Parameters.
    pub p: IeeestParams,
    /// The input signal.
    pub signal: Signal,
    /// Rating over the system base (the electrical power signal's scale).
    base_ratio: f64,
    /// Denominator `[1, d1, d2, d3, d4]` of the filter and its degree `n` (eq. I2).
    d: [f64; 5],
    n: usize,
    /// Side of the output clamp (eq. I6).
    pub mode: Limit,
    /// Cutoff (eq. I7).
    pub band: Band,
    bypass: usize,
}

impl Ieeest {
    /// Initialises at the machine's operating point (models.md IEEEST, "Init"): the input at
    /// rest `u0` (0 for the speed, `Pe0` on the system base for the power) passes the filter and
    /// the lead–lags (gain 1 at rest), `xf1 = xl1 = xl2 = xw = u0`, the other filter states 0,
    /// so `Vss = Vs = 0`. Refuses an unsupported `ICS`, a filter numerator of higher degree than
    /// its denominator, a lead without its lag, and `0 ∉ [LSMIN, LSMAX]`.
    pub fn init(p: IeeestParams, at: StabiliserStart) -> Result<(Ieeest, Vec<f64>), InitError> {
        let signal = signal(p.ics)?;
        let d = [
            1.0,
            p.a1 + p.a3,
            p.a2 + p.a4 + p.a1 * p.a3,
            p.a1 * p.a4 + p.a2 * p.a3,
            p.a2 * p.a4,
        ];
        let n = (0..5).rev().find(|&k| d[k] != 0.0).unwrap_or(0);
        let numerator = if p.a6 == 0.0 { usize::from(p.a5 != 0.0) } else { 2 };
        if numerator > n {
            return Err(InitError::Parameters {
                param: if numerator == 2 { "A6" } else { "A5" },
                message: "the filter's numerator (A5, A6) is of higher degree than its denominator (A1 to A4)",
                help: "give the denominator at least the numerator's degree (A2 or A4 > 0 for A6 > 0), or set A5, A6 to 0",
            });
        }
        for (lead, lag, name) in [(p.t1, p.t2, "T2"), (p.t3, p.t4, "T4")] {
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
        let filter_bypass = (n..4).fold(0, |m, k| m | 1 << k);
        let bypass = filter_bypass | usize::from(p.t2 == 0.0) << XL1 | usize::from(p.t4 == 0.0) << XL2;
        let u0 = match signal {
            Signal::Speed => 0.0,
            Signal::Power => at.pe0 * at.base_ratio,
        };
        let mut m = Ieeest { p, signal, base_ratio: at.base_ratio, d, n, mode: Limit::Free, band: Band::In, bypass };
        m.band = m.band_at(at.vt0);
        let at = m.layout().at;
        let mut own = vec![0.0; L];
        for k in [0, XL1, XL2, XW] {
            own[at[k]] = u0;
        }
        Ok((m, own))
    }

    fn layout(&self) -> &'static Layout {
        &LAYOUTS[self.bypass]
    }

    fn is_bypassed(&self, k: usize) -> bool {
        self.bypass & (1 << k) != 0
    }

    /// The band a terminal voltage `vt` is in, from the inside.
    fn band_at(&self, vt: f64) -> Band {
        Band::at(vt, self.p.vcu, self.p.vcl)
    }

    /// The input signal `u` (eq. I1).
    #[inline]
    fn input<T: Scalar>(&self, v: &[T]) -> T {
        match self.signal {
            Signal::Speed => v[IN_U],
            Signal::Power => v[IN_U] * self.base_ratio,
        }
    }

    /// `(z⁽ⁿ⁾, y_f)`: the filter's highest derivative and its output (eq. I2).
    #[inline]
    fn filter<T: Scalar>(&self, v: &[T], u: T) -> (T, T) {
        let at = self.layout().at;
        let n = self.n;
        if n == 0 {
            return (u, v[at[0]]);
        }
        let mut rest = u;
        for k in 0..n {
            rest -= v[at[k]] * self.d[k];
        }
        let top = rest / self.d[n];
        let z = |j: usize| if j < n { v[at[j]] } else { top };
        let mut y = z(0);
        if self.p.a5 != 0.0 {
            y += z(1) * self.p.a5;
        }
        if self.p.a6 != 0.0 {
            y += z(2) * self.p.a6;
        }
        (top, y)
    }

    /// `(y_f, y1, y2, yw)`: the outputs of the filter, the lead–lags and the washout
    /// (eqs. I2–I5), and `z⁽ⁿ⁾`.
    #[inline]
    fn chain<T: Scalar>(&self, v: &[T]) -> ([T; 4], T) {
        let p = &self.p;
        let at = self.layout().at;
        let u = self.input(v);
        let (top, yf) = self.filter(v, u);
        let y1 = lead_lag(self.is_bypassed(XL1), p.t1, p.t2, yf, v[at[XL1]]);
        let y2 = lead_lag(self.is_bypassed(XL2), p.t3, p.t4, y1, v[at[XL2]]);
        let yw = (y2 - v[at[XW]]) * (p.ks * p.t5 / p.t6);
        ([yf, y1, y2, yw], top)
    }
}

impl Model for Ieeest {
    fn kind(&self) -> &'static str {
        "ieeest"
    }

    fn states(&self) -> &'static [&'static str] {
        self.layout().states()
    }

    fn algebraics(&self) -> &'static [&'static str] {
        self.layout().algebraics()
    }

    fn inputs(&self) -> &'static [&'static str] {
        match self.signal {
            Signal::Speed => &["dw", "vt"],
            Signal::Power => &["Pe", "vt"],
        }
    }

    fn equations(&self) -> &'static [&'static str] {
        &self.layout().equations
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let l = self.layout();
        let at = l.at;
        let ([yf, y1, y2, yw], top) = self.chain(v);
        if self.n == 0 {
            out[at[0]] = v[at[0]] - self.input(v);
        }
        for k in 0..4 {
            if k >= self.n {
                if k > 0 {
                    out[at[k]] = v[at[k]];
                }
            } else if k + 1 < self.n {
                out[at[k]] = v[at[k + 1]];
            } else {
                out[at[k]] = top;
            }
        }
        out[at[XL1]] = lag(self.is_bypassed(XL1), p.t2, yf, v[at[XL1]]);
        out[at[XL2]] = lag(self.is_bypassed(XL2), p.t4, y1, v[at[XL2]]);
        out[at[XW]] = (y2 - v[at[XW]]) / p.t6;
        let (vss, vs) = (v[l.n_states], v[l.n_states + 1]);
        out[l.n_states] = match self.mode {
            Limit::Free => vss - yw,
            Limit::AtMax => vss - p.lsmax,
            Limit::AtMin => vss - p.lsmin,
        };
        out[l.n_states + 1] = match self.band {
            Band::In => vs - vss,
            Band::Above | Band::Below => vs - c::<T>(0.0),
        };
    }

    fn n_guards(&self) -> usize {
        4
    }

    /// Clamp sides on `yw` (0, 1; as STAB1's) and the cutoff (2: `VCU − vt` inside, `vt − VCU`
    /// above; 3: `vt − VCL` inside, `VCL − vt` below; `+∞` for a bound not used).
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let p = &self.p;
        let yw = self.chain(v).0[3];
        let clamp = match self.mode {
            Limit::Free => [p.lsmax - yw, yw - p.lsmin],
            Limit::AtMax => [yw - p.lsmax, f64::INFINITY],
            Limit::AtMin => [p.lsmin - yw, f64::INFINITY],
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

    /// `ICS`, `IB` and the filter (`A1…A6`) are fixed (they decide the layout); `T2`, `T4`
    /// cannot cross zero; `T6` stays positive.
    fn set(&mut self, param: usize, value: f64) -> bool {
        let p = &self.p;
        let ok = match param {
            0..=7 => false,
            8 => p.t2 != 0.0 || value == 0.0,
            9 => (value == 0.0) == (p.t2 == 0.0),
            10 => p.t4 != 0.0 || value == 0.0,
            11 => (value == 0.0) == (p.t4 == 0.0),
            13 => value > 0.0,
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
    use num_complex::Complex64;

    const AT: StabiliserStart = StabiliserStart { vt0: 1.02, pe0: 0.9, base_ratio: 2.0 };

    /// The PSS/E benchmark's data: `ThreeBus_IEEEST.dyr` (no filter) and
    /// `ThreeBus_IEEEST_with_filter.dyr`.
    fn no_filter() -> IeeestParams {
        let v = [1., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0.02, 1.65, 1.65, 100., 0.1, -0.1, 0., 0.];
        IeeestParams::from_slice(&v).expect("19 values")
    }

    fn with_filter() -> IeeestParams {
        let v = [1., 0., 1.013, 0.013, 0., 0., 1.013, 0.113, 0., 0.02, 0., 0., 1.65, 1.65, 3., 0.1, -0.1, 0., 0.];
        IeeestParams::from_slice(&v).expect("19 values")
    }

    /// A fourth-order filter, both lead–lags live, power input, a cutoff band.
    fn full() -> IeeestParams {
        IeeestParams {
            ics: 3.0,
            a1: 0.2,
            a2: 0.008,
            a3: 0.1,
            a4: 0.02,
            a5: 0.05,
            a6: 0.001,
            t1: 0.3,
            t2: 0.05,
            t3: 0.2,
            t4: 0.04,
            vcu: 1.2,
            vcl: 0.8,
            ..with_filter()
        }
    }

    fn variants() -> [IeeestParams; 5] {
        let f = full();
        [no_filter(), with_filter(), f, IeeestParams { a2: 0.0, a4: 0.0, a6: 0.0, ..f }, IeeestParams { ics: 1.0, ..f }]
    }

    fn local(own: &[f64], u: f64, vt: f64) -> Vec<f64> {
        own.iter().copied().chain([u, vt]).collect()
    }

    #[test]
    fn from_slice_takes_catalogue_order() {
        let p = with_filter();
        assert_eq!((p.ics, p.a1, p.a2, p.a5, p.a6, p.t2, p.t5, p.t6, p.ks), (1.0, 1.013, 0.013, 1.013, 0.113, 0.02, 1.65, 1.65, 3.0));
        assert_eq!((p.lsmax, p.lsmin, p.vcu, p.vcl), (0.1, -0.1, 0.0, 0.0));
        assert_eq!(SPEC.params.len(), 19);
    }

    #[test]
    fn the_filter_order_is_the_denominator_degree() {
        let order = |p: IeeestParams| Ieeest::init(p, AT).expect("init").0.states().len();
        // Washout, plus the lag of the second lead–lag (T4 = 0.02) without a filter.
        assert_eq!(order(no_filter()), 2);
        assert_eq!(order(with_filter()), 2 + 2);
        assert_eq!(order(full()), 4 + 3);
        assert_eq!(order(IeeestParams { a2: 0.0, a4: 0.0, a6: 0.0, ..full() }), 2 + 3);
    }

    #[test]
    fn initialisation_is_a_steady_state_with_zero_output() {
        for p in variants() {
            let (m, own) = Ieeest::init(p, AT).expect("init");
            let u0 = if p.ics == 3.0 { AT.pe0 } else { 0.0 };
            let v = local(&own, u0, AT.vt0);
            let r = own_residual(&m, &v);
            assert!(r.iter().all(|x| x.abs() < 1e-15), "{p:?}: {r:?}");
            let n = m.layout().n_states;
            assert_eq!((v[n], v[n + 1]), (0.0, 0.0));
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        for p in variants() {
            let (mut m, own) = Ieeest::init(p, AT).expect("init");
            for (mode, band) in [(Limit::Free, Band::In), (Limit::AtMax, Band::In), (Limit::AtMin, Band::Above)] {
                (m.mode, m.band) = (mode, band);
                let v: Vec<f64> =
                    own.iter().enumerate().map(|(i, x)| x + 0.01 * (i as f64 + 1.0)).chain([0.93, 1.01]).collect();
                let e = model_jacobian_mismatch(&m, &v);
                assert!(e < 1e-6, "{p:?} {mode:?}: {e}");
            }
        }
    }

    /// The states' derivatives with the algebraic variables solved (explicit here).
    fn derivatives(m: &Ieeest, v: &mut [f64]) -> Vec<f64> {
        let n = m.states().len();
        for _ in 0..6 {
            let r = own_residual(m, v);
            for j in n..L {
                v[j] -= r[j];
            }
        }
        own_residual(m, v)[..n].to_vec()
    }

    /// RK4 from rest with the input held at `u` from t = 0; `Vs` at every step.
    fn step_response(m: &Ieeest, u: f64, t: f64, h: f64) -> Vec<(f64, f64)> {
        let (_, own) = Ieeest::init(m.p, AT).expect("init");
        let n = m.states().len();
        let mut v = local(&own, u, 1.0);
        let mut out = Vec::new();
        for k in 0..(t / h).round() as usize {
            let at = |v: &[f64], d: &[f64], s: f64| {
                let mut w = v.to_vec();
                w.iter_mut().zip(d).for_each(|(w, d)| *w += s * d);
                w
            };
            let k1 = derivatives(m, &mut v);
            let k2 = derivatives(m, &mut at(&v, &k1, h / 2.0));
            let k3 = derivatives(m, &mut at(&v, &k2, h / 2.0));
            let k4 = derivatives(m, &mut at(&v, &k3, h));
            for i in 0..n {
                v[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            derivatives(m, &mut v);
            out.push(((k + 1) as f64 * h, v[m.layout().n_states + 1]));
        }
        out
    }

    #[test]
    fn step_response_of_the_benchmark_without_filter() {
        // 1/(1 + sT4) then KS·sT5/(1 + sT6): for a step u, Vs is the inverse transform of
        // KS·u·T5/((1 + sT4)(1 + sT6)), Vs(t) = KS·u·T5/(T6 − T4)·(e^(−t/T6) − e^(−t/T4)).
        let p = no_filter();
        let m = Ieeest::init(p, AT).expect("init").0;
        let u = 1e-4; // below the clamp: peak ≈ KS·u ≈ 0.01
        for (t, vs) in step_response(&m, u, 2.0, 1e-4) {
            let want = p.ks * u * p.t5 / (p.t6 - p.t4) * ((-t / p.t6).exp() - (-t / p.t4).exp());
            assert!((vs - want).abs() < 1e-9, "t {t}: {vs} vs {want}");
        }
    }

    #[test]
    fn the_filter_has_the_closed_form_poles() {
        // The filter's own states (A1…A4 of `full`) linearised: the eigenvalues of the companion
        // matrix are the roots of (1 + A1 s + A2 s²)(1 + A3 s + A4 s²).
        let p = full();
        let (m, own) = Ieeest::init(p, AT).expect("init");
        let mut v = local(&own, AT.pe0, AT.vt0);
        let n = 4;
        let mut a = vec![0.0; n * n];
        let base = derivatives(&m, &mut v.clone());
        for j in 0..n {
            let mut w = v.clone();
            w[j] += 1e-7;
            let d = derivatives(&m, &mut w);
            for i in 0..n {
                a[i * n + j] = (d[i] - base[i]) / 1e-7;
            }
        }
        v.clear();
        let quad = |a1: f64, a2: f64| {
            let disc = Complex64::new(a1 * a1 - 4.0 * a2, 0.0).sqrt();
            [(-a1 + disc) / (2.0 * a2), (-a1 - disc) / (2.0 * a2)]
        };
        let want: Vec<_> = quad(p.a1, p.a2).into_iter().chain(quad(p.a3, p.a4)).collect();
        // Each closed-form pole makes A − pI singular: its smallest pivot (with partial
        // pivoting) vanishes against the matrix's scale.
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for w in &want {
            let mut m: Vec<Complex64> = a.iter().map(|x| Complex64::new(*x, 0.0)).collect();
            for i in 0..n {
                m[i * n + i] -= w;
            }
            let mut smallest = f64::INFINITY;
            for k in 0..n {
                let piv = (k..n).max_by(|&i, &j| m[i * n + k].norm().total_cmp(&m[j * n + k].norm())).unwrap_or(k);
                for j in 0..n {
                    m.swap(k * n + j, piv * n + j);
                }
                let d = m[k * n + k];
                smallest = smallest.min(d.norm());
                if d.norm() == 0.0 {
                    continue;
                }
                for i in k + 1..n {
                    let f = m[i * n + k] / d;
                    for j in k..n {
                        let x = m[k * n + j];
                        m[i * n + j] -= f * x;
                    }
                }
            }
            assert!(smallest < 1e-5 * scale, "pole {w}: pivot {smallest:e} (scale {scale:e})");
        }
        // The four poles are distinct, so they are all the eigenvalues of the 4 × 4 matrix.
        assert!(want.iter().enumerate().all(|(i, a)| want[i + 1..].iter().all(|b| (a - b).norm() > 1.0)));
    }

    #[test]
    fn the_output_is_clamped_and_cut_off() {
        let (mut m, own) = Ieeest::init(full(), AT).expect("init");
        let mut v = local(&own, AT.pe0, 1.0);
        v[m.layout().at[XW]] -= 1.0; // yw = KS·(T5/T6)·1 = 3 > LSMAX
        let mut g = [0.0; 4];
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[2] > 0.0 && g[3] > 0.0, "{g:?}");
        m.cross(0, &mut v);
        assert_eq!((m.mode, v[m.layout().n_states]), (Limit::AtMax, 0.1));
        v[IN_VT] = 1.25;
        m.guards(&v, &mut g);
        assert!(g[2] < 0.0, "{g:?}");
        m.cross(2, &mut v);
        assert_eq!(m.band, Band::Above);
        let r = own_residual(&m, &v);
        assert_eq!(r[m.layout().n_states + 1], v[m.layout().n_states + 1], "Vs = 0 above VCU");
        v[IN_VT] = 1.1;
        m.guards(&v, &mut g);
        assert!(g[2] < 0.0, "back inside below VCU");
        m.cross(2, &mut v);
        assert_eq!(m.band, Band::In);
        // No cutoff when the bounds are 0 (the benchmark).
        let (m, _) = Ieeest::init(no_filter(), StabiliserStart { vt0: 3.0, ..AT }).expect("init");
        assert_eq!(m.band, Band::In);
    }

    #[test]
    fn unsupported_input_codes_are_refused_naming_the_code() {
        for (ics, words) in [(2.0, "ICS 2 (bus frequency"), (4.0, "ICS 4"), (5.0, "ICS 5"), (6.0, "ICS 6"), (7.0, "not a PSS/E code")] {
            match Ieeest::init(IeeestParams { ics, ..no_filter() }, AT) {
                Err(InitError::Parameters { param: "ICS", message, .. }) => assert!(message.contains(words), "{message}"),
                other => panic!("ICS {ics}: {other:?}"),
            }
        }
        let improper = IeeestParams { a1: 0.0, a2: 0.0, a3: 0.1, a4: 0.0, a5: 0.0, a6: 0.1, ..no_filter() };
        assert!(matches!(Ieeest::init(improper, AT), Err(InitError::Parameters { param: "A6", .. })));
        let lead_only = IeeestParams { t1: 0.1, t2: 0.0, ..no_filter() };
        assert!(matches!(Ieeest::init(lead_only, AT), Err(InitError::Parameters { param: "T2", .. })));
    }

    #[test]
    fn the_power_input_is_on_the_system_base() {
        let (m, own) = Ieeest::init(IeeestParams { ics: 3.0, ..no_filter() }, AT).expect("init");
        // xw starts at Pe0·MBASE/SBASE = 1.8.
        assert_eq!(own[m.layout().at[XW]], 1.8);
        assert_eq!(m.inputs(), &["Pe", "vt"]);
    }
}
