//! PSS/E CSVGN1: a static var compensator, a shunt susceptance its voltage regulator controls
//! (docs/models.md, CSVGN1). It sits in the machine slot of its generator, as PSS/E attaches
//! it to a generator record (its MBASE is the reactor's rating, its power flow a PV unit at
//! `P = 0`), and injects the current of a susceptance at its bus.
//!
//! ```text
//! u  = K·(|V| − V_ref)                                                     (eq. 1)
//! T3·dx1/dt = u − x1,   y1 = x1 + (T1/T3)(u − x1)     (T3 = 0: y1 = u)        (eq. 2)
//! T4·dx2/dt = y1 − x2,  y2 = x2 + (T2/T4)(y1 − x2)    (T4 = 0: y2 = y1)       (eq. 3)
//! yl = clamp(y2, VMIN, VMAX)                          (windup clamp)          (eq. 4)
//! T5·dR/dt = yl − R,   R ∈ [RMIN/MBASE, 1] non-windup (thyristor lag)       (eq. 5)
//! B  = CBASE/MBASE − R                                (pu of MBASE)          (eq. 6)
//! I  = −j·B·V·MBASE/SBASE,  so  P + jQ = j·B·|V|²                            (eq. 7)
//! ```
//!
//! `R` is the reactor's admittance, pu of MBASE: a voltage above `V_ref` raises it and so
//! lowers `B`. `RMIN` and `CBASE` are in Mvar (on MBASE once written in a block). Both limits
//! are hybrid modes (models/nonwindup.rs). Own variables: states `x1`, `x2` (the lead–lags;
//! a zero lag bypasses its block, models.md §0.3), `R`; algebraics `dw` (0: no rotor), `Pe`
//! (0), `vt`, `Qe`, `B`; inputs `Vr`, `Vi`, `Pm` (unused: the slot's mechanical power).

use super::bypass::{self, lag};
use super::exciter::lead_lag;
use super::nonwindup::{Limit, clamp_cross, clamp_guards, clamped};
use super::spec::{self, Build, InitError, Kind, Limits, MachineStart, ModelSpec, Started, StartedMachine, Values};
use super::{Device, Model, Scalar, c, magnitude};

crate::params! {
    /// CSVGN1 parameters, PSS/E DYR order, on the generator's rating (MBASE).
    pub struct Csvgn1Params {
        k: "K", PerUnit, Positive, "regulator gain (pu reactor admittance per pu voltage)";
        t1: "T1", Time, NonNegative, "first lead time constant";
        t2: "T2", Time, NonNegative, "second lead time constant";
        t3: "T3", Time, NonNegative, "first lag time constant";
        t4: "T4", Time, NonNegative, "second lag time constant";
        t5: "T5", Time, Positive, "thyristor firing lag";
        rmin: "RMIN", ReactivePower, NonNegative, "smallest reactor output";
        vmax: "VMAX", PerUnit, Any, "largest regulator output (pu reactor admittance)";
        vmin: "VMIN", PerUnit, Any, "smallest regulator output (pu reactor admittance)";
        cbase: "CBASE", ReactivePower, NonNegative, "capacitor bank at 1 pu voltage";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "csvgn1",
    dyr: &["CSVGN1"],
    dyr_icons: &[],
    kind: Kind::Machine,
    params: Csvgn1Params::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "VMIN", hi: "VMAX", zero_hi_computed: false }],
    variables: &["x1", "x2", "R", "dw", "Pe", "vt", "Qe", "B"],
    channels: &[("qe", "Qe")],
    source_reactance: None,
    grid_following: true,
    reference: None,
    doc: "docs/models.md, CSVGN1",
    build: Build::Machine(build),
};
const _: () = spec::check(&SPEC);

/// Index of `connected` for [`Model::set`] (1 in service, 0 tripped).
pub const CONNECTED: usize = Csvgn1Params::COUNT;

const X1: usize = 0;
const X2: usize = 1;
const R: usize = 2;
const N: usize = 3;
/// Own variables: the canonical ones and `dw`, `Pe`, `vt`, `Qe`, `B`.
const L: usize = N + 5;
const IN_VR: usize = L;
const IN_VI: usize = L + 1;

const BLOCKS: bypass::Spec<N> = bypass::Spec {
    names: ["x1", "x2", "R"],
    state_eq: [
        "T3·dx1/dt = K·(|V| − V_ref) − x1 (first lead–lag, models.md CSVGN1 eqs. 1–2)",
        "T4·dx2/dt = y1 − x2 (second lead–lag, eq. 3)",
        "T5·dR/dt = clamp(y2, VMIN, VMAX) − R, R in [RMIN/MBASE, 1] non-windup (eqs. 4–5)",
    ],
    bypass_eq: [
        "0 = x1 − K·(|V| − V_ref) (T3 = 0: first lead–lag bypassed, §0.3)",
        "0 = x2 − y1 (T4 = 0: second lead–lag bypassed, §0.3)",
        "",
    ],
    fixed: &[
        ("dw", "0 = dw (no rotor)"),
        ("Pe", "0 = Pe (a susceptance takes no active power)"),
        ("vt", "0 = vt − |V|"),
        ("Qe", "0 = Qe − B·|V|² (eq. 7)"),
        ("B", "0 = B − (CBASE/MBASE − R) (eq. 6)"),
    ],
};
type Layout = bypass::Layout<N, L>;
static LAYOUTS: [Layout; 1 << N] = bypass::all::<N, L, { 1 << N }>(&BLOCKS);

/// The two limits' modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Modes {
    /// The regulator output clamp (eq. 4).
    pub y: Limit,
    /// The thyristor lag's non-windup limit (eq. 5).
    pub r: Limit,
}

/// A CSVGN1 instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Csvgn1 {
    /// Parameters (`RMIN`, `CBASE` in pu of MBASE).
    pub p: Csvgn1Params,
    /// Voltage reference, set at initialisation (`V_ref = vt0 − R0/K`), pu.
    pub vref: f64,
    /// MBASE over the system base (the injection is on the system base).
    pub base_ratio: f64,
    /// In service.
    pub connected: bool,
    /// Hybrid mode.
    pub mode: Modes,
    bypass: usize,
}

fn build(values: Values<'_>, at: MachineStart) -> Result<StartedMachine, InitError> {
    let p = spec::params(values, SPEC.name, Csvgn1Params::from_slice)?;
    let (m, own) = Csvgn1::init(p, at)?;
    let started = Started::new(Device::Csvgn1(m), own);
    Ok(StartedMachine { started, pm0: 0.0, efd0: None, inertia: 0.0, connected: CONNECTED })
}

/// A relative margin for round-off when an initial value sits on a limit.
const ROUND_OFF: f64 = 1e-9;

impl Csvgn1 {
    /// Initialises at the power flow's operating point: `B0 = Q0/|V0|²`, `R0 = CBASE − B0`
    /// (pu of MBASE), the lead–lags at rest at `R0` and `V_ref = |V0| − R0/K`. Refuses an active
    /// power, a lead with its lag bypassed, `R0` outside `[RMIN, 1]` and `R0` outside
    /// `[VMIN, VMAX]`.
    pub fn init(p: Csvgn1Params, at: MachineStart) -> Result<(Csvgn1, Vec<f64>), InitError> {
        for (lead, lag, name) in [(p.t1, p.t3, "T3"), (p.t2, p.t4, "T4")] {
            if lag == 0.0 && lead != 0.0 {
                return Err(InitError::Parameters {
                    param: name,
                    message: "a zero lag bypasses its lead–lag, which then needs a zero lead",
                    help: "give the lag a time constant, or set its lead (T1 with T3, T2 with T4) to 0",
                });
            }
        }
        if p.rmin >= 1.0 {
            return Err(InitError::Parameters {
                param: "RMIN",
                message: "RMIN must be below the reactor's rating (the generator's rating, MBASE)",
                help: "the reactor's admittance runs from RMIN to MBASE: lower RMIN or raise the rating",
            });
        }
        let vt0 = at.v0.norm();
        if at.s0.re.abs() > 1e-6 {
            let reason = format!("a static var compensator takes no active power; the power flow gives it {:.4} pu", at.s0.re);
            return Err(InitError::OutsideLimits { param: "CBASE", reason });
        }
        let b0 = at.s0.im / (vt0 * vt0);
        let r0 = p.cbase - b0;
        let tol = ROUND_OFF * (1.0 - p.rmin).max(p.vmax - p.vmin).max(1.0);
        let (lo, hi) = (p.rmin.max(p.vmin), p.vmax.min(1.0));
        if r0 < lo - tol || r0 > hi + tol {
            let param = if r0 < lo { if p.vmin > p.rmin { "VMIN" } else { "RMIN" } } else if p.vmax < 1.0 { "VMAX" } else { "CBASE" };
            let reason = format!(
                "the power flow's {:.4} pu reactive power needs a reactor admittance R0 = CBASE − Q0/V0² = {r0:.4} pu, outside [{lo}, {hi}]",
                at.s0.im
            );
            return Err(InitError::OutsideLimits { param, reason });
        }
        let r0 = r0.clamp(lo, hi);
        let bypass = [(X1, p.t3), (X2, p.t4)].iter().fold(0, |m, &(k, t)| if t == 0.0 { m | (1 << k) } else { m });
        let mode = Modes { y: Limit::Free, r: Limit::Free };
        let m = Csvgn1 { p, vref: vt0 - r0 / p.k, base_ratio: at.base_ratio, connected: true, mode, bypass };
        let l = m.layout();
        let mut own = vec![0.0; L];
        for (k, value) in [r0, r0, r0].into_iter().enumerate() {
            own[l.at[k]] = value;
        }
        own[l.n_states..l.n_states + 5].copy_from_slice(&[0.0, 0.0, vt0, at.s0.im, b0]);
        Ok((m, own))
    }

    fn layout(&self) -> &'static Layout {
        &LAYOUTS[self.bypass]
    }

    fn is_bypassed(&self, k: usize) -> bool {
        self.bypass & (1 << k) != 0
    }

    #[inline]
    fn x<T: Scalar>(&self, v: &[T], k: usize) -> T {
        v[self.layout().at[k]]
    }

    /// `(u, y1, y2)` of eqs. 1–3.
    fn regulator<T: Scalar>(&self, v: &[T]) -> (T, T, T) {
        let p = &self.p;
        let u = (magnitude(v[IN_VR], v[IN_VI]) - self.vref) * p.k;
        let y1 = lead_lag(self.is_bypassed(X1), p.t1, p.t3, u, self.x(v, X1));
        let y2 = lead_lag(self.is_bypassed(X2), p.t2, p.t4, y1, self.x(v, X2));
        (u, y1, y2)
    }

    /// The thyristor lag's free rate (eq. 5).
    fn free_rate<T: Scalar>(&self, v: &[T]) -> T {
        let p = &self.p;
        let (.., y2) = self.regulator(v);
        (clamped(self.mode.y, y2, c(p.vmin), c(p.vmax)) - self.x(v, R)) / p.t5
    }
}

impl Model for Csvgn1 {
    fn kind(&self) -> &'static str {
        "csvgn1"
    }

    fn states(&self) -> &'static [&'static str] {
        self.layout().states()
    }

    fn algebraics(&self) -> &'static [&'static str] {
        self.layout().algebraics()
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["Vr", "Vi", "Pm"]
    }

    fn n_injections(&self) -> usize {
        2
    }

    fn equations(&self) -> &'static [&'static str] {
        &self.layout().equations
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let l = self.layout();
        let (u, y1, _) = self.regulator(v);
        out[l.at[X1]] = lag(self.is_bypassed(X1), p.t3, u, self.x(v, X1));
        out[l.at[X2]] = lag(self.is_bypassed(X2), p.t4, y1, self.x(v, X2));
        out[l.at[R]] = self.mode.r.rate(self.free_rate(v));
        let f = l.n_states;
        let (dw, pe, vt, qe, b) = (v[f], v[f + 1], v[f + 2], v[f + 3], v[f + 4]);
        let (vr, vi) = (v[IN_VR], v[IN_VI]);
        let vm = magnitude(vr, vi);
        let b_on = if self.connected { b } else { c(0.0) };
        out[f] = dw;
        out[f + 1] = pe;
        out[f + 2] = vt - vm;
        out[f + 3] = qe - b_on * vm * vm;
        out[f + 4] = b - (c::<T>(p.cbase) - self.x(v, R));
        // I = −j·B·V (eq. 7), on the system base.
        out[L] = b_on * vi * self.base_ratio;
        out[L + 1] = -b_on * vr * self.base_ratio;
    }

    fn n_guards(&self) -> usize {
        4
    }

    /// The regulator clamp on `y2` (0, 1), [`clamp_guards`]; the lag's non-windup limit on `R`
    /// (2, 3), [`Limit::guards`].
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let p = &self.p;
        let (.., y2) = self.regulator(v);
        out[0..2].copy_from_slice(&clamp_guards(self.mode.y, y2, p.vmin, p.vmax));
        out[2..4].copy_from_slice(&self.mode.r.guards(self.x(v, R), self.free_rate(v), p.rmin, 1.0));
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let from = self.mode;
        if k < 2 {
            self.mode.y = clamp_cross(from.y, k);
        } else {
            let at = self.layout().at[R];
            self.mode.r = from.r.cross(k - 2, &mut v[at], self.p.rmin, 1.0);
        }
        format!("{} → {}", mode_name(from), mode_name(self.mode))
    }

    fn mode(&self) -> &'static str {
        mode_name(self.mode)
    }

    fn set(&mut self, i: usize, value: f64) -> bool {
        if i == CONNECTED {
            self.connected = value != 0.0;
            return true;
        }
        false
    }

    fn get(&self, i: usize) -> Option<f64> {
        if i == CONNECTED { Some(if self.connected { 1.0 } else { 0.0 }) } else { self.p.get(i) }
    }
}

/// The mode as the log shows it.
fn mode_name(m: Modes) -> &'static str {
    match (m.y, m.r) {
        (Limit::Free, Limit::Free) => "free",
        (Limit::Free, Limit::AtMax) => "reactor at its rating",
        (Limit::Free, Limit::AtMin) => "reactor at RMIN",
        (Limit::AtMax, Limit::Free) => "regulator at VMAX",
        (Limit::AtMin, Limit::Free) => "regulator at VMIN",
        (Limit::AtMax, Limit::AtMax) => "regulator at VMAX, reactor at its rating",
        (Limit::AtMax, Limit::AtMin) => "regulator at VMAX, reactor at RMIN",
        (Limit::AtMin, Limit::AtMax) => "regulator at VMIN, reactor at its rating",
        (Limit::AtMin, Limit::AtMin) => "regulator at VMIN, reactor at RMIN",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::spec::Conventions;
    use crate::models::testing::{model_jacobian_mismatch, own_residual, transfer_at};
    use num_complex::Complex64;

    const LIMITS: [Limit; 3] = [Limit::Free, Limit::AtMax, Limit::AtMin];

    /// The PSS/E benchmark's data (docs/validation.md, CSVGN1), RMIN and CBASE on MBASE 500 MVA.
    fn benchmark() -> Csvgn1Params {
        Csvgn1Params::from_slice(&[20.0, 0.0, 1.0, 0.154_833, 1.0, 0.005_167, 0.0, 1.0, 0.0, 60.0 / 500.0])
            .expect("ten values")
    }

    fn start(q0: f64) -> MachineStart {
        MachineStart {
            v0: Complex64::from_polar(1.015, -0.4),
            s0: Complex64::new(0.0, q0),
            source: (0.0, 9999.0),
            base_ratio: 5.0,
            wb: std::f64::consts::TAU * 50.0,
            conventions: Conventions::Psse,
            controlled: false,
        }
    }

    fn local(own: &[f64], v: Complex64) -> Vec<f64> {
        own.iter().copied().chain([v.re, v.im, 0.0]).collect()
    }

    #[test]
    fn starts_at_rest_injecting_the_power_flows_reactive_power() {
        for p in [benchmark(), Csvgn1Params { t1: 0.2, t3: 0.0, t2: 0.0, t4: 0.0, ..benchmark() }] {
            let p = if p.t3 == 0.0 { Csvgn1Params { t1: 0.0, ..p } } else { p };
            let (m, own) = Csvgn1::init(p, start(0.05)).expect("starts");
            let v0 = start(0.05).v0;
            let v = local(&own, v0);
            let r = own_residual(&m, &v);
            assert!(r.iter().all(|x| x.abs() < 1e-14), "{r:?}");
            let mut out = [0.0; L + 2];
            m.residual(&v, &mut out);
            let s = v0 * Complex64::new(out[L], out[L + 1]).conj();
            // 0.05 pu of MBASE is 0.25 pu on the system base.
            assert!((s - Complex64::new(0.0, 0.25)).norm() < 1e-14, "{s}");
            // R0 = CBASE − B0 = 0.12 − 0.05/1.015²; V_ref = V0 − R0/K.
            let r0 = 0.12 - 0.05 / (1.015 * 1.015);
            assert!((m.vref - (1.015 - r0 / 20.0)).abs() < 1e-15, "{}", m.vref);
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        let (m, own) = Csvgn1::init(benchmark(), start(0.05)).expect("starts");
        let v = local(&own, Complex64::from_polar(1.03, -0.3));
        for y in LIMITS {
            for r in LIMITS {
                let mut d = m.clone();
                d.mode = Modes { y, r };
                let err = model_jacobian_mismatch(&d, &v);
                assert!(err < 1e-7, "{y:?} {r:?}: {err}");
            }
        }
    }

    #[test]
    fn linearised_is_the_block_diagrams_transfer_function() {
        // From Vr (Vi = 0, so |V| = Vr) to B: −K(1 + sT1)(1 + sT2)/((1 + sT3)(1 + sT4)(1 + sT5)).
        let p = Csvgn1Params { t1: 0.3, t2: 0.05, t3: 0.15, t4: 0.8, ..benchmark() };
        let (m, own) = Csvgn1::init(p, start(0.05)).expect("starts");
        let v = local(&own, Complex64::new(1.015, 0.0));
        let b = m.layout().n_states + 4;
        for s in [0.0, 0.7, 3.0, 40.0] {
            let want = -p.k * (1.0 + s * p.t1) * (1.0 + s * p.t2) / ((1.0 + s * p.t3) * (1.0 + s * p.t4) * (1.0 + s * p.t5));
            let got = transfer_at(&m, &v, IN_VR, b, s);
            assert!((got - want).abs() < 1e-9 * (1.0 + want.abs()), "s = {s}: {got} vs {want}");
        }
    }

    #[test]
    fn limits_switch_on_guards_and_hold_the_reactor() {
        let (mut m, own) = Csvgn1::init(benchmark(), start(0.05)).expect("starts");
        // A voltage 0.1 pu above the reference asks for K·0.1 = 2 pu of reactor, above VMAX.
        let vref = m.vref;
        let mut v = local(&own, Complex64::new(vref + 0.1, 0.0));
        let l = m.layout();
        v[l.at[X1]] = 2.0;
        v[l.at[X2]] = 2.0;
        let mut g = [0.0; 4];
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0, "{g:?}");
        assert_eq!(m.cross(0, &mut v), "free → regulator at VMAX");
        // The lag now runs towards VMAX = 1, not towards 2.
        let r = own_residual(&m, &v);
        assert!((r[l.at[R]] - (1.0 - v[l.at[R]]) / 0.005_167).abs() < 1e-9, "{r:?}");
        // The reactor reaches its rating, 1 pu of MBASE, and stays there: B = CBASE − 1.
        v[l.at[R]] = 1.000_000_1;
        m.guards(&v, &mut g);
        assert!(g[2] < 0.0, "{g:?}");
        assert_eq!(m.cross(2, &mut v), "regulator at VMAX → regulator at VMAX, reactor at its rating");
        assert_eq!(v[l.at[R]], 1.0, "snapped onto the limit");
        let r = own_residual(&m, &v);
        assert_eq!(r[l.at[R]], 0.0);
        v[l.n_states + 4] = 0.12 - 1.0;
        assert!(own_residual(&m, &v)[l.n_states + 4].abs() < 1e-15);
        // The regulator falls back to 0.5 pu: the clamp lets go, the lag's free rate turns
        // negative and the reactor leaves its rating.
        v[l.at[X1]] = 0.5;
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0, "{g:?}");
        m.cross(0, &mut v);
        m.guards(&v, &mut g);
        assert!(g[2] < 0.0, "{g:?}");
        assert_eq!(m.cross(2, &mut v), "reactor at its rating → free");
    }

    #[test]
    fn an_operating_point_beyond_the_reactor_or_with_active_power_is_refused() {
        // Q0 = 0.5 pu of MBASE capacitive needs R0 = 0.12 − 0.485 < 0 = RMIN.
        let e = Csvgn1::init(benchmark(), start(0.5)).expect_err("beyond the capacitor");
        assert!(matches!(e, InitError::OutsideLimits { param: "RMIN", .. }), "{e:?}");
        let mut at = start(0.05);
        at.s0.re = 0.1;
        let e = Csvgn1::init(benchmark(), at).expect_err("active power");
        assert!(matches!(e, InitError::OutsideLimits { .. }), "{e:?}");
        let p = Csvgn1Params { t3: 0.0, ..benchmark() };
        let p = Csvgn1Params { t1: 0.1, ..p };
        assert!(matches!(Csvgn1::init(p, start(0.05)), Err(InitError::Parameters { param: "T3", .. })));
    }
}
