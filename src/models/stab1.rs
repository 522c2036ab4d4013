//! PSS/E STAB1: speed-input power system stabiliser (reference models.md, STAB1).
//!
//! Own variables `x1` (washout), `x2`, `x3` (lags of the two lead–lags) and the output `Vs`
//! (PSS/E's VOTHSG, read by the exciter); input `dw` (rotor speed deviation, pu).
//!
//! ```text
//! T  dx1/dt = Δω − x1,  y1 = (K/T)(Δω − x1)          (eq. S1: washout K·s/(1 + sT))
//! T3 dx2/dt = y1 − x2,  y2 = x2 + (T1/T3)(y1 − x2)   (eq. S2: lead–lag (1 + sT1)/(1 + sT3))
//! T4 dx3/dt = y2 − x3,  y3 = x3 + (T2/T4)(y2 − x3)   (eq. S3: lead–lag (1 + sT2)/(1 + sT4))
//! Vs = clamp(y3, −HLIM, HLIM)                         (eq. S4: windup clamp)
//! ```
//!
//! The data give the ratios `K/T`, `T1/T3`, `T2/T4`. `T3 = 0` or `T4 = 0` bypasses its
//! lead–lag (PSS/E: a gain of 1; the lag becomes algebraic, `0 = x − input`, §0.3); `T` must
//! be positive. The clamp's sides are modes the solver switches on guards (§11.2).

use super::bypass::{self, lag};
use super::exciter::lead_lag;
use super::nonwindup::Limit;
use super::spec::{self, Build, InitError, Kind, ModelSpec, StabiliserStart, Started, Values};
use super::{Device, Model, Scalar};

crate::params! {
    /// STAB1 parameters, PSS/E DYR order.
    pub struct Stab1Params {
        k_t: "K_T", PerUnit, Any, "washout gain over its time constant K/T (pu/s)";
        t: "T", Time, Positive, "washout time constant";
        t1_t3: "T1_T3", PerUnit, NonNegative, "first lead/lag ratio T1/T3";
        t3: "T3", Time, NonNegative, "first lag time constant";
        t2_t4: "T2_T4", PerUnit, NonNegative, "second lead/lag ratio T2/T4";
        t4: "T4", Time, NonNegative, "second lag time constant";
        hlim: "HLIM", PerUnit, Positive, "output limit (±HLIM)";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "stab1",
    dyr: &["STAB1"],
    dyr_icons: &[],
    kind: Kind::Stabiliser,
    params: Stab1Params::SPECS,
    optional: &[],
    one_of: None,
    limits: &[],
    variables: &["x1", "x2", "x3", "Vs"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: None,
    doc: "docs/models.md, STAB1",
    build: Build::Stabiliser(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, _at: StabiliserStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, Stab1Params::from_slice)?;
    let (m, own) = Stab1::init(p);
    Ok(Started::new(Device::Stab1(m), own))
}

/// Canonical indices.
const X1: usize = 0;
const X2: usize = 1;
const X3: usize = 2;
const N: usize = 3;
const L: usize = N + 1;
const BLOCKS: bypass::Spec<N> = bypass::Spec {
    names: ["x1", "x2", "x3"],
    state_eq: [
        "T dx1/dt = Δω − x1 (washout K·s/(1 + sT), models.md STAB1 eq. S1)",
        "T3 dx2/dt = y1 − x2 (lag of the lead–lag (1 + sT1)/(1 + sT3), eq. S2)",
        "T4 dx3/dt = y2 − x3 (lag of the lead–lag (1 + sT2)/(1 + sT4), eq. S3)",
    ],
    bypass_eq: [
        "",
        "0 = x2 − y1 (T3 = 0: lead–lag bypassed, §0.3)",
        "0 = x3 − y2 (T4 = 0: lead–lag bypassed, §0.3)",
    ],
    fixed: &[("Vs", "0 = Vs − clamp(y3, −HLIM, HLIM) (eq. S4)")],
};
type Layout = bypass::Layout<N, L>;
static LAYOUTS: [Layout; 1 << N] = bypass::all::<N, L, { 1 << N }>(&BLOCKS);

/// A STAB1 instance.
#[derive(Debug, Clone)]
pub struct Stab1 {
    /// Parameters.
    pub p: Stab1Params,
    /// Which side of the output clamp `Vs` is on.
    pub mode: Limit,
    bypass: usize,
}

impl Stab1 {
    /// Initialises at rest (`Δω = 0`): every state and `Vs` zero. Returns the instance and its
    /// own values in local order.
    pub fn init(p: Stab1Params) -> (Stab1, Vec<f64>) {
        let bypass = usize::from(p.t3 == 0.0) << X2 | usize::from(p.t4 == 0.0) << X3;
        (Stab1 { p, mode: Limit::Free, bypass }, vec![0.0; L])
    }

    fn layout(&self) -> &'static Layout {
        &LAYOUTS[self.bypass]
    }

    fn is_bypassed(&self, k: usize) -> bool {
        self.bypass & (1 << k) != 0
    }

    /// `(y1, y2, y3)`, the outputs of the washout and the lead–lags (eqs. S1–S3).
    #[inline]
    fn chain<T: Scalar>(&self, v: &[T]) -> (T, T, T) {
        let p = &self.p;
        let at = self.layout().at;
        let y1 = (v[L] - v[at[X1]]) * p.k_t;
        let y2 = lead_lag(self.is_bypassed(X2), p.t1_t3 * p.t3, p.t3, y1, v[at[X2]]);
        let y3 = lead_lag(self.is_bypassed(X3), p.t2_t4 * p.t4, p.t4, y2, v[at[X3]]);
        (y1, y2, y3)
    }
}

impl Model for Stab1 {
    fn kind(&self) -> &'static str {
        "stab1"
    }

    fn states(&self) -> &'static [&'static str] {
        self.layout().states()
    }

    fn algebraics(&self) -> &'static [&'static str] {
        self.layout().algebraics()
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["dw"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &self.layout().equations
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let l = self.layout();
        let (y1, y2, y3) = self.chain(v);
        out[l.at[X1]] = (v[L] - v[l.at[X1]]) / p.t;
        out[l.at[X2]] = lag(self.is_bypassed(X2), p.t3, y1, v[l.at[X2]]);
        out[l.at[X3]] = lag(self.is_bypassed(X3), p.t4, y2, v[l.at[X3]]);
        let vs = v[l.n_states];
        out[l.n_states] = match self.mode {
            Limit::Free => vs - y3,
            Limit::AtMax => vs - p.hlim,
            Limit::AtMin => vs + p.hlim,
        };
    }

    fn n_guards(&self) -> usize {
        2
    }

    /// Clamp sides (Free: `HLIM − y3`, `y3 + HLIM`; AtMax: `y3 − HLIM`; AtMin: `−HLIM − y3`).
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let h = self.p.hlim;
        let y3 = self.chain(v).2;
        let g = match self.mode {
            Limit::Free => [h - y3, y3 + h],
            Limit::AtMax => [y3 - h, f64::INFINITY],
            Limit::AtMin => [-h - y3, f64::INFINITY],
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

    /// `T3`, `T4` cannot cross zero (that would change the layout); `T` and `HLIM` stay positive.
    fn set(&mut self, param: usize, value: f64) -> bool {
        let p = &self.p;
        let ok = match param {
            1 | 6 => value > 0.0,
            3 => (value == 0.0) == (p.t3 == 0.0),
            5 => (value == 0.0) == (p.t4 == 0.0),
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
    use crate::models::testing::{model_jacobian_mismatch, own_residual};

    /// The PSS/E benchmark's data (OMIB_SSS.dyr): K/T 6, T 1.5, T1/T3 13.3, T3 0.0447,
    /// T2/T4 13.3, T4 0.0447, HLIM 0.2.
    fn reference() -> Stab1Params {
        Stab1Params::from_slice(&[6.0, 1.5, 13.3, 0.0447, 13.3, 0.0447, 0.2]).expect("7 values")
    }

    fn variants() -> [Stab1Params; 4] {
        let p = reference();
        [p, Stab1Params { t3: 0.0, ..p }, Stab1Params { t4: 0.0, ..p }, Stab1Params { t3: 0.0, t4: 0.0, ..p }]
    }

    fn local(_m: &Stab1, own: &[f64], dw: f64) -> Vec<f64> {
        assert_eq!(own.len(), L);
        own.iter().copied().chain([dw]).collect()
    }

    /// `dx/dt` of the states with the algebraics solved (they are explicit here).
    fn settle_algebraics(m: &Stab1, v: &mut [f64]) {
        for _ in 0..4 {
            let r = own_residual(m, v);
            for j in m.states().len()..L {
                v[j] -= r[j];
            }
        }
    }

    /// RK4 over `t` s from rest with `Δω` held at `dw`; the output `Vs` at each of `samples`.
    fn step_response(m: &Stab1, dw: f64, t: f64, h: f64) -> Vec<(f64, f64)> {
        let n = m.states().len();
        let (_, own) = Stab1::init(m.p);
        let mut v = local(m, &own, dw);
        let f = |v: &[f64]| {
            let mut w = v.to_vec();
            settle_algebraics(m, &mut w);
            own_residual(m, &w)[..n].to_vec()
        };
        let mut out = Vec::new();
        for k in 0..(t / h).round() as usize {
            let add = |k: &[f64], s: f64| {
                let mut w = v.clone();
                w.iter_mut().zip(k).for_each(|(w, k)| *w += s * k);
                w
            };
            let k1 = f(&v);
            let k2 = f(&add(&k1, h / 2.0));
            let k3 = f(&add(&k2, h / 2.0));
            let k4 = f(&add(&k3, h));
            for i in 0..n {
                v[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            settle_algebraics(m, &mut v);
            out.push(((k + 1) as f64 * h, v[m.layout().n_states]));
        }
        out
    }

    #[test]
    fn from_slice_takes_catalogue_order() {
        let p = reference();
        assert_eq!((p.k_t, p.t, p.t1_t3, p.t3, p.t2_t4, p.t4, p.hlim), (6.0, 1.5, 13.3, 0.0447, 13.3, 0.0447, 0.2));
        assert_eq!(SPEC.params.len(), 7);
    }

    #[test]
    fn initialisation_is_a_steady_state_with_zero_output() {
        for p in variants() {
            let (m, own) = Stab1::init(p);
            let v = local(&m, &own, 0.0);
            let r = own_residual(&m, &v);
            assert!(r.iter().all(|x| *x == 0.0), "{p:?}: {r:?}");
            assert_eq!(v[m.layout().n_states], 0.0);
        }
    }

    #[test]
    fn bypassed_lead_lags_are_algebraic() {
        let [full, t3, _, both] = variants().map(|p| Stab1::init(p).0);
        assert_eq!((full.states(), full.algebraics()), (&["x1", "x2", "x3"][..], &["Vs"][..]));
        assert_eq!((t3.states(), t3.algebraics()), (&["x1", "x3"][..], &["Vs", "x2"][..]));
        assert_eq!((both.states(), both.algebraics()), (&["x1"][..], &["Vs", "x2", "x3"][..]));
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        for p in variants() {
            let (mut m, own) = Stab1::init(p);
            for mode in [Limit::Free, Limit::AtMax, Limit::AtMin] {
                m.mode = mode;
                let v: Vec<f64> = own.iter().enumerate().map(|(i, _)| 0.01 * (i as f64 + 1.0)).chain([0.003]).collect();
                let e = model_jacobian_mismatch(&m, &v);
                assert!(e < 1e-6, "{p:?} {mode:?}: {e}");
            }
        }
    }

    #[test]
    fn step_response_is_the_washout_through_the_lead_lags() {
        // Both lead–lags bypassed: Vs(t) = K·u·e^(−t/T)/T = (K/T)·u·e^(−t/T) (eq. S1), below
        // the clamp. One lead–lag (1 + sT1)/(1 + sT3) after the washout K·s/(1 + sT):
        // Vs(t) = (K/T)·u·[a·e^(−t/T) + b·(T/T3)·e^(−t/T3)] with a = (T − T1)/(T − T3),
        // b = (T1 − T3)/(T − T3) (partial fractions of K·(1 + sT1)/((1 + sT)(1 + sT3)));
        // at t = 0⁺ it is (K/T)·u·T1/T3, the lead passing the washout's jump.
        let u = 1e-3;
        let p = Stab1Params { t3: 0.0, t4: 0.0, ..reference() };
        let m = Stab1::init(p).0;
        for (t, vs) in step_response(&m, u, 3.0, 1e-3) {
            let want = p.k_t * u * (-t / p.t).exp();
            assert!((vs - want).abs() < 1e-9, "t {t}: {vs} vs {want}");
        }
        let p = Stab1Params { t1_t3: 3.0, t3: 0.1, t4: 0.0, ..reference() };
        let m = Stab1::init(p).0;
        let (tw, t1, t3) = (p.t, p.t1_t3 * p.t3, p.t3);
        let (a, b) = ((tw - t1) / (tw - t3), (t1 - t3) / (tw - t3));
        for (t, vs) in step_response(&m, u, 3.0, 1e-3) {
            let want = p.k_t * u * (a * (-t / tw).exp() + b * (tw / t3) * (-t / t3).exp());
            assert!((vs - want).abs() < 1e-8, "t {t}: {vs} vs {want}");
        }
    }

    #[test]
    fn the_output_stops_at_hlim() {
        let (mut m, own) = Stab1::init(reference());
        // A speed step of 0.01 pu: y3 = (K/T)(1 − 0)·u·(T1/T3)(T2/T4) ≈ 10.6 pu at once.
        let mut v = local(&m, &own, 0.01);
        let mut g = [0.0; 2];
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0, "{g:?}");
        m.cross(0, &mut v);
        assert_eq!((m.mode, v[m.layout().n_states]), (Limit::AtMax, 0.2));
        assert_eq!(own_residual(&m, &v)[m.layout().n_states], 0.0);
        m.guards(&v, &mut g);
        assert!(g[0] > 0.0, "stays while y3 > HLIM");
        v[L] = -0.01;
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0, "leaves when y3 falls below HLIM");
    }

    #[test]
    fn time_constants_cannot_cross_zero() {
        let (mut m, _) = Stab1::init(reference());
        assert!(!m.set(3, 0.0) && !m.set(1, 0.0) && !m.set(6, -1.0));
        assert!(m.set(3, 0.05) && m.get(3) == Some(0.05));
    }
}
