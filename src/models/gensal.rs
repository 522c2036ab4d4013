//! GENSAL: salient-pole machine, quadratic saturation of `E'q` on the d axis (reference
//! models.md §4.5), PSS/E's swing equation (§4.1). Stator as GENROU with `X'' = X''d`.

use super::machine::{NO_SATURATION_CURVE, Saturation, SwingForm, Terminal, get_param, set_param, stator_currents, swing, to_dq};
use super::spec::{self, Build, InitError, Kind, MachineStart, ModelSpec, Started, StartedMachine, Values};
use super::{Device, Model, Scalar, c};
use num_complex::Complex64;

crate::params! {
    /// GENSAL parameters, PSS/E DYR order, on the machine base.
    pub struct GensalParams {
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
        s10: "S10", PerUnit, NonNegative, "saturation at 1.0 pu";
        s12: "S12", PerUnit, NonNegative, "saturation at 1.2 pu";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "gensal",
    dyr: &["GENSAL"],
    dyr_icons: &[],
    kind: Kind::Machine,
    params: GensalParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[],
    variables: &["delta", "dw", "Eq'", "psikd", "Ed''", "Pe", "Qe", "vt", "angle", "XadIfd"],
    channels: &[],
    source_reactance: Some("Xd''"),
    grid_following: false,
    reference: None,
    doc: "docs/models.md, GENSAL",
    build: Build::Machine(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: MachineStart) -> Result<StartedMachine, InitError> {
    let p = spec::params(values, SPEC.name, GensalParams::from_slice)?;
    let mut m = Gensal::new(p, at.source.0, at.base_ratio, at.wb).ok_or(NO_SATURATION_CURVE)?;
    m.swing = SwingForm::of(at.conventions);
    let (own, pm0, efd0) = init(&m, at.v0, at.s0);
    let started = Started::new(Device::Gensal(m), own.to_vec());
    Ok(StartedMachine { started, pm0, efd0: Some(efd0), inertia: p.h, connected: CONNECTED })
}


/// A GENSAL instance, parameters on the machine base.
#[derive(Debug, Clone, PartialEq)]
pub struct Gensal {
    /// Parameters, DYR order.
    pub p: GensalParams,
    /// Stator resistance (ZSORCE).
    pub ra: f64,
    /// Saturation curve from S10, S12.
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

impl Gensal {
    /// A machine from its DYR parameters; `None` when S10/S12 do not give a saturation curve.
    pub fn new(p: GensalParams, ra: f64, base_ratio: f64, wb: f64) -> Option<Gensal> {
        Some(Gensal {
            p,
            ra,
            sat: Saturation::quadratic(p.s10, p.s12)?,
            base_ratio,
            wb,
            connected: true,
            swing: SwingForm::Psse,
        })
    }
}

/// Initial own values `[δ, Δω, E'q, ψkd, E''d, Pe, Qe, vt, angle, XadIfd]`, `Pm0` and `Efd0`
/// (models.md §4.5).
pub fn init(m: &Gensal, v0: Complex64, s0: Complex64) -> ([f64; 10], f64, f64) {
    let GensalParams { xd, xq, xd1, x2, xl, .. } = m.p;
    let i0 = (s0 / v0).conj();
    let delta = (v0 + Complex64::new(m.ra, xq) * i0).arg();
    let (s, co) = delta.sin_cos();
    let (vd, vq) = to_dq(s, co, v0.re, v0.im);
    let (id, iq) = to_dq(s, co, i0.re, i0.im);
    let ed2 = (xq - x2) * iq;
    let eq1 = vq + m.ra * iq + xd1 * id;
    let eq2 = eq1 - (xd1 - x2) * id;
    let efd0 = eq1 * (1.0 + m.sat.of(eq1)) + (xd - xd1) * id;
    debug_assert!((ed2 - (vd + m.ra * id - x2 * iq)).abs() < 1e-9);
    let own = [delta, 0.0, eq1, eq1 - (xd1 - xl) * id, ed2, s0.re, s0.im, v0.norm(), delta.to_degrees(), efd0];
    (own, ed2 * id + eq2 * iq, efd0)
}

impl Model for Gensal {
    fn kind(&self) -> &'static str {
        "gensal"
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
            "T'do·dE'q/dt = Efd − XadIfd (§4.5)",
            "T''do·dψkd/dt = E'q − ψkd − (X'd − Xl)·Id (§4.5)",
            "T''qo·dE''d/dt = −E''d + (Xq − X'')·Iq (§4.5)",
            "0 = Pe − Re(V·I*) (terminal active power)",
            "0 = Qe − Im(V·I*) (terminal reactive power)",
            "0 = vt − |V| (terminal voltage)",
            "0 = angle − δ·180/π (rotor angle in degrees)",
            "0 = XadIfd − field current expression (§4.5)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let GensalParams { tdo1: td1, tdo2: td2, tqo2: tq2, h, d: damping, xd, xq, xd1, x2, xl, .. } = self.p;
        let (k3d, k4d) = ((x2 - xl) / (xd1 - xl), (xd1 - x2) / (xd1 - xl));
        let gd2 = (xd1 - x2) / (xd1 - xl).powi(2);
        let (delta, dw, eq1, psikd, ed2) = (v[0], v[1], v[2], v[3], v[4]);
        let (pe, qe, vt, angle, xadifd) = (v[5], v[6], v[7], v[8], v[9]);
        let (vr, vi, pm, efd) = (v[10], v[11], v[12], v[13]);
        let (s, co) = delta.sin_cos();
        let (vd, vq) = to_dq(s, co, vr, vi);
        let eq2 = eq1 * k3d + psikd * k4d;
        let (id, iq) = stator_currents(self.connected, self.ra, x2, (ed2, eq2), (vd, vq));
        let field = eq1 + self.sat.of(eq1) * eq1 + (id + (eq1 - psikd - id * (xd1 - xl)) * gd2) * (xd - xd1);
        let te = ed2 * id + eq2 * iq;
        let moving = self.connected;
        out[0] = if moving { dw * self.wb } else { c(0.0) };
        out[1] = if moving { swing(self.swing, h, damping, pm, dw, te) } else { c(0.0) };
        out[2] = if moving { (efd - field) / td1 } else { c(0.0) };
        out[3] = if moving { (eq1 - psikd - id * (xd1 - xl)) / td2 } else { c(0.0) };
        out[4] = if moving { (iq * (xq - x2) - ed2) / tq2 } else { c(0.0) };
        let terminal = Terminal { delta: (delta, s, co), v: (vr, vi), v_dq: (vd, vq), i_dq: (id, iq) };
        terminal.rows(&mut out[5..], [pe, qe, vt, angle, xadifd], field, self.base_ratio);
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        let mut values = self.p.to_array();
        let done = set_param(&mut values, &mut self.sat, &mut self.connected, CONNECTED, (p, value));
        if let Some(changed) = GensalParams::from_slice(&values) {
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
    use crate::models::testing::model_jacobian_mismatch;

    fn machine(s10: f64, s12: f64, ra: f64) -> Gensal {
        let p = GensalParams::from_slice(&[5.0, 0.05, 0.1, 3.0, 0.0, 1.0, 0.6, 0.3, 0.2, 0.15, s10, s12])
            .expect("every parameter");
        Gensal::new(p, ra, 1.0, 2.0 * std::f64::consts::PI * 60.0).expect("valid saturation")
    }

    #[test]
    fn initialisation_is_a_steady_state_with_the_requested_power() {
        let (v0, s0) = (Complex64::from_polar(1.01, -0.05), Complex64::new(0.7, 0.25));
        for (s10, s12, ra) in [(0.0, 0.0, 0.0), (0.1, 0.3, 0.0), (0.1, 0.3, 0.004)] {
            let m = machine(s10, s12, ra);
            let (own, pm0, efd0) = init(&m, v0, s0);
            let mut v = own.to_vec();
            v.extend([v0.re, v0.im, pm0, efd0]);
            let mut out = [f64::NAN; 12];
            m.residual(&v, &mut out);
            assert!(out[..10].iter().all(|r| r.abs() < 1e-12), "{s10} {ra}: {out:?}");
            assert!((v0 * Complex64::new(out[10], out[11]).conj() - s0).norm() < 1e-12);
            assert!((pm0 - (0.7 + ra * (s0 / v0).norm_sqr())).abs() < 1e-12, "Pm0 = P0 + Ra|I|²");
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let m = machine(0.1, 0.3, 0.002);
        let v = [0.5, -0.002, 1.1, 1.0, 0.2, 0.7, 0.2, 1.0, 28.0, 1.6, 0.9, 0.3, 0.71, 1.62];
        assert!(model_jacobian_mismatch(&m, &v) < 1e-7);
    }
}
