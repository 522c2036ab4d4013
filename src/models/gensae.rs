//! GENSAE: salient-pole machine with exponential saturation of the subtransient flux
//! magnitude on both axes (docs/models.md, GENSAE): GENSAL's rotor (reference models.md §4.5)
//! with `Se(ψ'') = B·ψ''^A` through `S(1.0) = S10`, `S(1.2) = S12` acting on `E''q` in the
//! field current and on `E''d` in the q-axis equation, as GENROU splits it (`1 : γqd`).
//! Stator as GENROU with `X'' = X''d`; PSS/E's swing equation (§4.1).

use super::machine::{
    NO_EXPONENTIAL_CURVE, Saturation, SwingForm, Terminal, get_param, set_param, stator_currents, swing, to_dq,
};
use super::spec::{self, Build, InitError, Kind, MachineStart, ModelSpec, Started, StartedMachine, Values};
use super::{Device, Model, Scalar, c, magnitude};
use num_complex::Complex64;

crate::params! {
    /// GENSAE parameters, PSS/E DYR order, on the machine base.
    pub struct GensaeParams {
        tdo1: "Tdo'", Time, Positive, "d-axis transient open-circuit time constant";
        tdo2: "Tdo''", Time, Positive, "d-axis subtransient open-circuit time constant";
        tqo2: "Tqo''", Time, Positive, "q-axis subtransient open-circuit time constant";
        h: "H", Time, Positive, "inertia constant";
        d: "D", PerUnit, NonNegative, "damping";
        xd: "Xd", PerUnit, Positive, "d-axis synchronous reactance";
        xq: "Xq", PerUnit, Positive, "q-axis synchronous reactance";
        xd1: "Xd'", PerUnit, Positive, "d-axis transient reactance";
        x2: "Xd''", PerUnit, Positive, "subtransient reactance (X''q = X''d)";
        xl: "Xl", PerUnit, NonNegative, "stator leakage reactance";
        s10: "S10", PerUnit, NonNegative, "saturation at 1.0 pu flux (exponential curve)";
        s12: "S12", PerUnit, NonNegative, "saturation at 1.2 pu flux (exponential curve)";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "gensae",
    dyr: &["GENSAE"],
    dyr_icons: &[],
    kind: Kind::Machine,
    params: GensaeParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[],
    variables: &["delta", "dw", "Eq'", "psikd", "Ed''", "Pe", "Qe", "vt", "angle", "XadIfd"],
    channels: &[],
    source_reactance: Some("Xd''"),
    grid_following: false,
    reference: None,
    doc: "docs/models.md, GENSAE",
    build: Build::Machine(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: MachineStart) -> Result<StartedMachine, InitError> {
    let p = spec::params(values, SPEC.name, GensaeParams::from_slice)?;
    let mut m = Gensae::new(p, at.source.0, at.base_ratio, at.wb).ok_or(NO_EXPONENTIAL_CURVE)?;
    m.swing = SwingForm::of(at.conventions);
    let (own, pm0, efd0) = init(&m, at.v0, at.s0);
    let started = Started::new(Device::Gensae(m), own.to_vec());
    Ok(StartedMachine { started, pm0, efd0: Some(efd0), inertia: p.h, connected: CONNECTED })
}

/// A GENSAE instance, parameters on the machine base.
#[derive(Debug, Clone, PartialEq)]
pub struct Gensae {
    /// Parameters, DYR order.
    pub p: GensaeParams,
    /// Stator resistance (ZSORCE).
    pub ra: f64,
    /// Exponential saturation curve from S10, S12 (X2).
    pub sat: Saturation,
    /// Machine base / system base.
    pub base_ratio: f64,
    /// ω_b, rad/s.
    pub wb: f64,
    /// In service.
    pub connected: bool,
    /// Swing equation form (models.md §4.1).
    pub swing: SwingForm,
}

/// Index of `connected` for [`Model::set`].
pub const CONNECTED: usize = 12;

impl Gensae {
    /// A machine from its DYR parameters; `None` when S10/S12 do not give an exponential
    /// curve (S12 > S10 > 0, or S10 = 0 for none).
    pub fn new(p: GensaeParams, ra: f64, base_ratio: f64, wb: f64) -> Option<Gensae> {
        Some(Gensae {
            p,
            ra,
            sat: Saturation::exponential(p.s10, p.s12)?,
            base_ratio,
            wb,
            connected: true,
            swing: SwingForm::Psse,
        })
    }

    /// `γqd = (Xq − Xl)/(Xd − Xl)` (SE3).
    fn gqd(&self) -> f64 {
        (self.p.xq - self.p.xl) / (self.p.xd - self.p.xl)
    }
}

/// Initial own values `[δ, Δω, E'q, ψkd, E''d, Pe, Qe, vt, angle, XadIfd]`, `Pm0` and `Efd0`
/// (docs/models.md, GENSAE (SE8)): `|ψ''| = |V + (Ra + jX'')I|` does not depend on δ, so the
/// saturated q reactance `Xqs` gives δ in closed form, as for GENROU.
pub fn init(m: &Gensae, v0: Complex64, s0: Complex64) -> ([f64; 10], f64, f64) {
    let GensaeParams { xd, xq, xd1, x2, xl, .. } = m.p;
    let gqd = m.gqd();
    let i0 = (s0 / v0).conj();
    let se = m.sat.of((v0 + Complex64::new(m.ra, x2) * i0).norm());
    let xqs = (xq + se * gqd * x2) / (1.0 + se * gqd);
    let delta = (v0 + Complex64::new(m.ra, xqs) * i0).arg();
    let (s, co) = delta.sin_cos();
    let (vd, vq) = to_dq(s, co, v0.re, v0.im);
    let (id, iq) = to_dq(s, co, i0.re, i0.im);
    let ed2 = (xq - x2) * iq / (1.0 + se * gqd);
    let eq1 = vq + m.ra * iq + xd1 * id;
    let eq2 = eq1 - (xd1 - x2) * id;
    let efd0 = eq1 + se * eq2 + (xd - xd1) * id;
    debug_assert!((ed2 - (vd + m.ra * id - x2 * iq)).abs() < 1e-9);
    let own = [delta, 0.0, eq1, eq1 - (xd1 - xl) * id, ed2, s0.re, s0.im, v0.norm(), delta.to_degrees(), efd0];
    (own, ed2 * id + eq2 * iq, efd0)
}

impl Model for Gensae {
    fn kind(&self) -> &'static str {
        "gensae"
    }

    fn states(&self) -> &'static [&'static str] {
        &["delta", "dw", "Eq'", "psikd", "Ed''"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pe", "Qe", "vt", "angle", "XadIfd"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["Vr", "Vi", "Pm", "Efd"]
    }

    fn n_injections(&self) -> usize {
        2
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "dδ/dt = ω_b·Δω (models.md §4.1)",
            "2H·dΔω/dt = (Pm − D·Δω)/(1 + Δω) − Te (swing, §4.1; ANDES convention: Pm − D·Δω − Te)",
            "T'do·dE'q/dt = Efd − XadIfd (SE5)",
            "T''do·dψkd/dt = E'q − ψkd − (X'd − Xl)·Id (SE6)",
            "T''qo·dE''d/dt = −E''d + (Xq − X'')·Iq − Se(ψ'')·γqd·E''d (SE7)",
            "0 = Pe − Re(V·I*) (terminal active power)",
            "0 = Qe − Im(V·I*) (terminal reactive power)",
            "0 = vt − |V| (terminal voltage)",
            "0 = angle − δ·180/π (rotor angle in degrees)",
            "0 = XadIfd − E'q − Se(ψ'')·E''q − (Xd − X'd)·[Id + γd2·(E'q − ψkd − (X'd − Xl)·Id)] (SE4)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let GensaeParams { tdo1: td1, tdo2: td2, tqo2: tq2, h, d: damping, xd, xq, xd1, x2, xl, .. } = self.p;
        let (k3d, k4d) = ((x2 - xl) / (xd1 - xl), (xd1 - x2) / (xd1 - xl));
        let gd2 = (xd1 - x2) / (xd1 - xl).powi(2);
        let gqd = self.gqd();
        let (delta, dw, eq1, psikd, ed2) = (v[0], v[1], v[2], v[3], v[4]);
        let (pe, qe, vt, angle, xadifd) = (v[5], v[6], v[7], v[8], v[9]);
        let (vr, vi, pm, efd) = (v[10], v[11], v[12], v[13]);
        let (s, co) = delta.sin_cos();
        let (vd, vq) = to_dq(s, co, vr, vi);
        // (SE1) the d-axis subtransient flux, (SE2) the stator, (SE3) the saturation.
        let eq2 = eq1 * k3d + psikd * k4d;
        let (id, iq) = stator_currents(self.connected, self.ra, x2, (ed2, eq2), (vd, vq));
        let se = self.sat.of(magnitude(ed2, eq2));
        // (SE4) the field current.
        let field = eq1 + se * eq2 + (id + (eq1 - psikd - id * (xd1 - xl)) * gd2) * (xd - xd1);
        let te = ed2 * id + eq2 * iq;
        let moving = self.connected;
        out[0] = if moving { dw * self.wb } else { c(0.0) };
        out[1] = if moving { swing(self.swing, h, damping, pm, dw, te) } else { c(0.0) };
        out[2] = if moving { (efd - field) / td1 } else { c(0.0) };
        out[3] = if moving { (eq1 - psikd - id * (xd1 - xl)) / td2 } else { c(0.0) };
        out[4] = if moving { (iq * (xq - x2) - ed2 - se * gqd * ed2) / tq2 } else { c(0.0) };
        let terminal = Terminal { delta: (delta, s, co), v: (vr, vi), v_dq: (vd, vq), i_dq: (id, iq) };
        terminal.rows(&mut out[5..], [pe, qe, vt, angle, xadifd], field, self.base_ratio);
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        let mut values = self.p.to_array();
        let done = set_param(&mut values, &mut self.sat, &mut self.connected, CONNECTED, (p, value));
        if let Some(changed) = GensaeParams::from_slice(&values) {
            self.p = changed;
        }
        done
    }

    fn get(&self, p: usize) -> Option<f64> {
        get_param(&self.p.to_array(), self.connected, CONNECTED, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::gensal::{Gensal, GensalParams};
    use crate::models::machine::Curve;
    use crate::models::testing::model_jacobian_mismatch;

    /// ThreeBus_GENSAE.dyr without S10, S12.
    const DATA: [f64; 10] = [5.0, 0.05, 0.2, 5.0, 0.0, 1.0, 0.75, 0.4, 0.25, 0.1];

    fn machine(s10: f64, s12: f64, ra: f64) -> Gensae {
        let mut v = DATA.to_vec();
        v.extend([s10, s12]);
        let p = GensaeParams::from_slice(&v).expect("every parameter");
        Gensae::new(p, ra, 1.0, 2.0 * std::f64::consts::PI * 60.0).expect("valid saturation")
    }

    fn quadratic_twin(s10: f64, s12: f64, ra: f64) -> Gensal {
        let mut v = DATA.to_vec();
        v.extend([s10, s12]);
        let p = GensalParams::from_slice(&v).expect("every parameter");
        Gensal::new(p, ra, 1.0, 2.0 * std::f64::consts::PI * 60.0).expect("valid saturation")
    }

    #[test]
    fn the_curve_passes_through_s10_and_s12() {
        for (s10, s12) in [(0.11, 0.62), (0.05, 0.3)] {
            let m = machine(s10, s12, 0.0);
            assert_eq!(m.sat.curve, Curve::Exponential);
            assert!((m.sat.of(1.0f64) - s10).abs() < 1e-14 && (m.sat.of(1.2f64) - s12).abs() < 1e-14);
            assert!((m.sat.a - (s12 / s10).ln() / 1.2f64.ln()).abs() < 1e-14 && m.sat.b == s10);
        }
    }

    #[test]
    fn initialisation_is_a_steady_state_at_a_saturated_point() {
        let (v0, s0) = (Complex64::from_polar(1.01, -0.05), Complex64::new(0.7, 0.25));
        for (s10, s12, ra) in [(0.0, 0.0, 0.0), (0.11, 0.62, 0.0), (0.11, 0.62, 0.004), (0.3, 1.5, 0.002)] {
            let m = machine(s10, s12, ra);
            let (own, pm0, efd0) = init(&m, v0, s0);
            let mut v = own.to_vec();
            v.extend([v0.re, v0.im, pm0, efd0]);
            let mut out = [f64::NAN; 12];
            m.residual(&v, &mut out);
            assert!(out[..10].iter().all(|r| r.abs() < 1e-12), "{s10} {ra}: {out:?}");
            assert!((v0 * Complex64::new(out[10], out[11]).conj() - s0).norm() < 1e-12);
            assert!((pm0 - (0.7 + ra * (s0 / v0).norm_sqr())).abs() < 1e-12, "Pm0 = P0 + Ra|I|²");
            if s10 > 0.0 {
                // Saturated: the q-axis flux is below the unsaturated (Xq − X'')·Iq.
                let (s, co) = own[0].sin_cos();
                let i0 = (s0 / v0).conj();
                let (_, iq) = to_dq(s, co, i0.re, i0.im);
                assert!(own[4] < (0.75 - 0.25) * iq * 0.95, "E''d {} vs {}", own[4], 0.5 * iq);
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for (s10, s12) in [(0.11, 0.62), (0.3, 1.5)] {
            let m = machine(s10, s12, 0.002);
            let v = [0.5, -0.002, 1.1, 1.0, 0.2, 0.7, 0.2, 1.0, 28.0, 1.6, 0.9, 0.3, 0.71, 1.62];
            assert!(model_jacobian_mismatch(&m, &v) < 1e-7, "{s10} {s12}");
        }
    }

    #[test]
    fn without_saturation_it_is_gensal_exactly() {
        let (v0, s0) = (Complex64::from_polar(1.02, 0.1), Complex64::new(1.0, 0.3));
        for ra in [0.0, 0.003] {
            let (e, u) = (machine(0.0, 0.0, ra), quadratic_twin(0.0, 0.0, ra));
            assert_eq!(init(&e, v0, s0), crate::models::gensal::init(&u, v0, s0));
            for k in 0..20i32 {
                let x = f64::from(k) * 0.05;
                let v = [0.5 + x, -0.002, 1.1 - x, 1.0, 0.2 + x, 0.7, 0.2, 1.0, 28.0, 1.6, 0.9, 0.3, 0.71, 1.62];
                let (mut re, mut ru) = ([0.0; 12], [0.0; 12]);
                e.residual(&v, &mut re);
                u.residual(&v, &mut ru);
                assert_eq!(re, ru, "point {k}");
            }
        }
    }

    #[test]
    fn saturation_acts_on_both_axes_through_the_air_gap_flux() {
        // At one point, the field current exceeds GENSAL's unsaturated value by Se(|ψ''|)·E''q
        // and the q-axis derivative falls by Se(|ψ''|)·γqd·E''d/T''qo.
        let (e, u) = (machine(0.11, 0.62, 0.0), quadratic_twin(0.0, 0.0, 0.0));
        let v = [0.5, 0.0, 1.1, 1.0, 0.2, 0.7, 0.2, 1.0, 28.0, 1.6, 0.9, 0.3, 0.71, 1.62];
        let (mut re, mut ru) = ([0.0; 12], [0.0; 12]);
        e.residual(&v, &mut re);
        u.residual(&v, &mut ru);
        let eq2 = 1.1 * (0.25 - 0.1) / (0.4 - 0.1) + 1.0 * (0.4 - 0.25) / (0.4 - 0.1);
        let se = e.sat.of((eq2 * eq2 + 0.2f64 * 0.2).sqrt());
        let gqd = (0.75 - 0.1) / (1.0 - 0.1);
        assert!(((ru[9] - re[9]) - se * eq2).abs() < 1e-12, "XadIfd row");
        assert!(((ru[4] - re[4]) - se * gqd * 0.2 / 0.2).abs() < 1e-12, "E''d row");
    }

    #[test]
    fn set_refits_the_exponential_curve() {
        let mut m = machine(0.11, 0.62, 0.0);
        assert!(m.set(11, 0.9) && (m.sat.of(1.2f64) - 0.9).abs() < 1e-12);
        assert!(!m.set(10, 1.0), "S10 above S12 refused");
        assert_eq!(m.get(10), Some(0.11));
    }
}
