//! PSS/E STAB2A: power-sensitive stabiliser (ASEA) (reference models.md, STAB2A).
//!
//! Own variables `w1`, `w2`, `w3` (the three washouts), `x3` (the low-pass filter), `x4`, `x5`
//! (the two output lags) and the output `Vs` (PSS/E's VOTHSG, read by the exciter); input `Pe`
//! (the machine's electrical power, on its rating; PSS/E's PELEC is on the system base).
//!
//! ```text
//! P          = Pe·MBASE/SBASE                                        (eq. S1: PELEC)
//! T2 dw1/dt  = P − w1,   y1 = −K2·(P − w1)                           (eq. S2: −K2·sT2/(1 + sT2))
//! T2 dw2/dt  = y1 − w2,  y2 = K2·(y1 − w2)                           (eq. S3:  K2·sT2/(1 + sT2))
//! T2 dw3/dt  = y2 − w3,  y3 = K2·(y2 − w3)                           (eq. S4:  K2·sT2/(1 + sT2))
//! T3 dx3/dt  = K3·y3 − x3                                            (eq. S5: K3/(1 + sT3))
//! T5 dx4/dt  = K5·(x3 + K4·y3) − x4,  T5 dx5/dt = K5·x4 − x5          (eq. S6: (K5/(1 + sT5))²)
//! Vs         = clamp(x5, −HLIM, HLIM)                                 (eq. S7: windup clamp)
//! ```
//!
//! The block structure is PSS/E's as OpenIPSL and iPSL (the Nordic 44 models' library) write it:
//! three washouts of gain `K2` (the first with a sign change), a low-pass branch in parallel with
//! a gain `K4`, two equal output lags each of gain `K5`. `T3 = 0` or `T5 = 0` bypasses its lag
//! (a static gain; the variable becomes algebraic, §0.3); `T2` must be positive.

use super::bypass::{self, lag};
use super::nonwindup::Limit;
use super::spec::{self, Build, InitError, Kind, ModelSpec, StabiliserStart, Started, Values};
use super::{Device, Model, Scalar};

crate::params! {
    /// STAB2A parameters, PSS/E DYR order.
    pub struct Stab2aParams {
        k2: "K2", PerUnit, Any, "washout gain (each of the three)";
        t2: "T2", Time, Positive, "washout time constant";
        k3: "K3", PerUnit, Any, "low-pass filter gain";
        t3: "T3", Time, NonNegative, "low-pass filter time constant";
        k4: "K4", PerUnit, Any, "gain of the washouts' output in parallel with the filter";
        k5: "K5", PerUnit, Any, "output lag gain (each of the two)";
        t5: "T5", Time, NonNegative, "output lag time constant";
        hlim: "HLIM", PerUnit, Positive, "output limit (±HLIM)";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "stab2a",
    dyr: &["STAB2A"],
    dyr_icons: &[],
    kind: Kind::Stabiliser,
    params: Stab2aParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[],
    variables: &["w1", "w2", "w3", "x3", "x4", "x5", "Vs"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: None,
    doc: "docs/models.md, STAB2A",
    build: Build::Stabiliser(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: StabiliserStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, Stab2aParams::from_slice)?;
    let (m, own) = Stab2a::init(p, at.pe0, at.base_ratio);
    Ok(Started::new(Device::Stab2a(m), own))
}

const W1: usize = 0;
const W2: usize = 1;
const W3: usize = 2;
const X3: usize = 3;
const X4: usize = 4;
const X5: usize = 5;
const N: usize = 6;
const L: usize = N + 1;
const IN_PE: usize = L;
const BLOCKS: bypass::Spec<N> = bypass::Spec {
    names: ["w1", "w2", "w3", "x3", "x4", "x5"],
    state_eq: [
        "T2 dw1/dt = P − w1, P = Pe·MBASE/SBASE (first washout, models.md STAB2A eqs. S1–S2)",
        "T2 dw2/dt = y1 − w2 (second washout, eq. S3)",
        "T2 dw3/dt = y2 − w3 (third washout, eq. S4)",
        "T3 dx3/dt = K3·y3 − x3 (low-pass filter, eq. S5)",
        "T5 dx4/dt = K5·(x3 + K4·y3) − x4 (first output lag, eq. S6)",
        "T5 dx5/dt = K5·x4 − x5 (second output lag, eq. S6)",
    ],
    bypass_eq: [
        "",
        "",
        "",
        "0 = x3 − K3·y3 (T3 = 0: a static gain, §0.3)",
        "0 = x4 − K5·(x3 + K4·y3) (T5 = 0: a static gain, §0.3)",
        "0 = x5 − K5·x4 (T5 = 0: a static gain, §0.3)",
    ],
    fixed: &[("Vs", "0 = Vs − clamp(x5, −HLIM, HLIM) (eq. S7)")],
};
type Layout = bypass::Layout<N, L>;
const T3_BIT: usize = 1 << X3;
const T5_BITS: usize = 1 << X4 | 1 << X5;
static LAYOUTS: [Layout; 4] = [
    bypass::layout::<N, L>(&BLOCKS, 0),
    bypass::layout::<N, L>(&BLOCKS, T3_BIT),
    bypass::layout::<N, L>(&BLOCKS, T5_BITS),
    bypass::layout::<N, L>(&BLOCKS, T3_BIT | T5_BITS),
];

/// A STAB2A instance.
#[derive(Debug, Clone)]
pub struct Stab2a {
    /// Parameters.
    pub p: Stab2aParams,
    /// Which side of the output clamp `Vs` is on.
    pub mode: Limit,
    /// Rating over the system base (PELEC's scale).
    base_ratio: f64,
    bypass: usize,
}

impl Stab2a {
    /// Initialises at rest for electrical power `pe0` (on the rating) and `base_ratio`
    /// (MBASE/SBASE): `w1 = P0`, every other variable zero. Returns the instance and its own
    /// values in local order.
    pub fn init(p: Stab2aParams, pe0: f64, base_ratio: f64) -> (Stab2a, Vec<f64>) {
        let bypass = usize::from(p.t3 == 0.0) | usize::from(p.t5 == 0.0) << 1;
        let m = Stab2a { p, mode: Limit::Free, base_ratio, bypass };
        let mut own = vec![0.0; L];
        own[m.layout().at[W1]] = pe0 * base_ratio;
        (m, own)
    }

    fn layout(&self) -> &'static Layout {
        &LAYOUTS[self.bypass]
    }

    /// `(y1, y2, y3)`, the washouts' outputs (eqs. S2–S4).
    #[inline]
    fn washouts<T: Scalar>(&self, v: &[T]) -> (T, T, T) {
        let k2 = self.p.k2;
        let at = self.layout().at;
        let y1 = (v[IN_PE] * self.base_ratio - v[at[W1]]) * (-k2);
        let y2 = (y1 - v[at[W2]]) * k2;
        let y3 = (y2 - v[at[W3]]) * k2;
        (y1, y2, y3)
    }
}

impl Model for Stab2a {
    fn kind(&self) -> &'static str {
        "stab2a"
    }

    fn states(&self) -> &'static [&'static str] {
        self.layout().states()
    }

    fn algebraics(&self) -> &'static [&'static str] {
        self.layout().algebraics()
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["Pe"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &self.layout().equations
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let l = self.layout();
        let x = |k: usize| v[l.at[k]];
        let (y1, y2, y3) = self.washouts(v);
        out[l.at[W1]] = (v[IN_PE] * self.base_ratio - x(W1)) / p.t2;
        out[l.at[W2]] = (y1 - x(W2)) / p.t2;
        out[l.at[W3]] = (y2 - x(W3)) / p.t2;
        let t3_off = self.bypass & 1 != 0;
        let t5_off = self.bypass & 2 != 0;
        out[l.at[X3]] = lag(t3_off, p.t3, y3 * p.k3, x(X3));
        out[l.at[X4]] = lag(t5_off, p.t5, (x(X3) + y3 * p.k4) * p.k5, x(X4));
        out[l.at[X5]] = lag(t5_off, p.t5, x(X4) * p.k5, x(X5));
        let vs = v[l.n_states];
        out[l.n_states] = match self.mode {
            Limit::Free => vs - x(X5),
            Limit::AtMax => vs - p.hlim,
            Limit::AtMin => vs + p.hlim,
        };
    }

    fn n_guards(&self) -> usize {
        2
    }

    /// Clamp sides (Free: `HLIM − x5`, `x5 + HLIM`; AtMax: `x5 − HLIM`; AtMin: `−HLIM − x5`).
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let h = self.p.hlim;
        let x5 = v[self.layout().at[X5]];
        let g = match self.mode {
            Limit::Free => [h - x5, x5 + h],
            Limit::AtMax => [x5 - h, f64::INFINITY],
            Limit::AtMin => [-h - x5, f64::INFINITY],
        };
        out[..2].copy_from_slice(&g);
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let from = self.mode;
        let h = self.p.hlim;
        self.mode = from.cross(k, &mut v[self.layout().n_states], -h, h);
        format!("Vs {} → {}", mode_name(from), mode_name(self.mode))
    }

    fn mode(&self) -> &'static str {
        mode_name(self.mode)
    }

    /// `T3`, `T5` cannot cross zero (that would change the layout); `T2` and `HLIM` stay
    /// positive.
    fn set(&mut self, param: usize, value: f64) -> bool {
        let p = &self.p;
        let ok = match param {
            1 | 7 => value > 0.0,
            3 => (value == 0.0) == (p.t3 == 0.0),
            6 => (value == 0.0) == (p.t5 == 0.0),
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
        Limit::AtMax => "at HLIM",
        Limit::AtMin => "at −HLIM",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::{model_jacobian_mismatch, own_residual, transfer_at};

    /// The nordic44 data (ANDES's N44_BC.dyr, bus 3115): K2 1, T2 4.5, K3 0.87, T3 2,
    /// K4 0.087, K5 1, T5 0.01, HLIM 0.04.
    fn nordic() -> Stab2aParams {
        Stab2aParams::from_slice(&[1.0, 4.5, 0.87, 2.0, 0.087, 1.0, 0.01, 0.04]).expect("8 values")
    }

    fn variants() -> [Stab2aParams; 4] {
        let p = Stab2aParams { k5: 1.3, ..nordic() };
        [p, Stab2aParams { t3: 0.0, ..p }, Stab2aParams { t5: 0.0, ..p }, Stab2aParams { t3: 0.0, t5: 0.0, ..p }]
    }

    fn local(own: &[f64], pe: f64) -> Vec<f64> {
        own.iter().copied().chain([pe]).collect()
    }

    #[test]
    fn from_slice_takes_catalogue_order() {
        let p = nordic();
        assert_eq!((p.k2, p.t2, p.k3, p.t3, p.k4, p.k5, p.t5, p.hlim), (1.0, 4.5, 0.87, 2.0, 0.087, 1.0, 0.01, 0.04));
        assert_eq!(SPEC.params.len(), 8);
    }

    #[test]
    fn initialisation_is_a_steady_state_with_zero_output() {
        for p in variants() {
            let (m, own) = Stab2a::init(p, 0.8, 2.5);
            let v = local(&own, 0.8);
            let r = own_residual(&m, &v);
            assert!(r.iter().all(|x| x.abs() < 1e-15), "{p:?}: {r:?}");
            assert_eq!(v[m.layout().n_states], 0.0);
        }
        let (m, _) = Stab2a::init(variants()[3], 0.8, 2.5);
        assert_eq!((m.states(), m.algebraics()), (&["w1", "w2", "w3"][..], &["Vs", "x3", "x4", "x5"][..]));
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        for p in variants() {
            let (mut m, own) = Stab2a::init(p, 0.8, 2.5);
            for mode in [Limit::Free, Limit::AtMax, Limit::AtMin] {
                m.mode = mode;
                let v: Vec<f64> = own.iter().enumerate().map(|(i, x)| x + 0.01 * (i as f64 + 1.0)).chain([0.83]).collect();
                let e = model_jacobian_mismatch(&m, &v);
                assert!(e < 1e-6, "{p:?} {mode:?}: {e}");
            }
        }
    }

    #[test]
    fn the_static_gain_is_minus_the_washouts_times_the_branches() {
        // T3 = T5 = 0: at t = 0⁺ of a power step ΔP the washouts pass it whole,
        // y3 = −K2³·ΔP·MBASE/SBASE, and Vs = K5²·(K3 + K4)·y3 (below the clamp).
        let p = Stab2aParams { t3: 0.0, t5: 0.0, k2: 0.5, hlim: 10.0, ..nordic() };
        let (m, mut own) = Stab2a::init(p, 0.8, 2.0);
        // Solve the algebraics (explicit, in order).
        let at = m.layout().at;
        let y3 = -(0.5f64.powi(3)) * 0.01 * 2.0;
        own[at[X3]] = p.k3 * y3;
        own[at[X4]] = p.k5 * (own[at[X3]] + p.k4 * y3);
        own[at[X5]] = p.k5 * own[at[X4]];
        own[m.layout().n_states] = own[at[X5]];
        let r = own_residual(&m, &local(&own, 0.81));
        assert!(r[m.layout().n_states..].iter().all(|x| x.abs() < 1e-15), "{r:?}");
        let want = p.k5 * p.k5 * (p.k3 + p.k4) * y3;
        assert!((own[m.layout().n_states] - want).abs() < 1e-15);
    }

    #[test]
    fn the_linearised_stabiliser_is_its_closed_form_transfer_function() {
        // Vs/Pe = −(MBASE/SBASE)·(K2·sT2/(1 + sT2))³·(K3/(1 + sT3) + K4)·(K5/(1 + sT5))².
        for p in variants() {
            let (m, own) = Stab2a::init(p, 0.8, 2.5);
            let v = local(&own, 0.8);
            for s in [0.0, 0.2, 1.0, 3.0, 40.0] {
                let w = p.k2 * s * p.t2 / (1.0 + s * p.t2);
                let want = -2.5 * w.powi(3) * (p.k3 / (1.0 + s * p.t3) + p.k4) * (p.k5 / (1.0 + s * p.t5)).powi(2);
                let got = transfer_at(&m, &v, L, m.layout().n_states, s);
                assert!((got - want).abs() < 1e-12 * (1.0 + want.abs()), "{p:?} s {s}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn the_output_stops_at_hlim() {
        let (mut m, own) = Stab2a::init(nordic(), 0.8, 1.0);
        let mut v = local(&own, 0.8);
        let x5 = m.layout().at[X5];
        v[x5] = 0.05;
        let mut g = [0.0; 2];
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0, "{g:?}");
        m.cross(0, &mut v);
        assert_eq!((m.mode, v[m.layout().n_states]), (Limit::AtMax, 0.04));
        assert_eq!(own_residual(&m, &v)[m.layout().n_states], 0.0);
    }

    #[test]
    fn time_constants_cannot_cross_zero() {
        let (mut m, _) = Stab2a::init(nordic(), 0.8, 1.0);
        assert!(!m.set(3, 0.0) && !m.set(1, 0.0) && !m.set(6, 0.0) && !m.set(7, -1.0));
        assert!(m.set(3, 0.05) && m.get(3) == Some(0.05));
    }
}
