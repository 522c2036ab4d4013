//! GENROU: round-rotor machine with quadratic saturation of the subtransient flux (reference
//! models.md §4.4), PSS/E's swing equation (§4.1).
//!
//! The stator equations are solved in closed form for `(Id, Iq)` from the terminal voltage,
//! so the only algebraic variables are the reported ones; the current is injected into the
//! bus on the system base.

use super::machine::{
    NO_SATURATION_CURVE, ROUND_ROTOR_EQUATIONS, RoundRotor, Saturation, SwingForm, get_param, round_rotor_data, set_param,
};
use super::spec::{self, Build, InitError, Kind, MachineStart, ModelSpec, Started, StartedMachine, Values};
use super::{Device, Model, Scalar};
use num_complex::Complex64;

crate::params! {
    /// GENROU parameters, PSS/E DYR order, on the machine base.
    pub struct GenrouParams {
        tdo1: "Tdo'", Time, Positive, "d-axis transient open-circuit time constant";
        tdo2: "Tdo''", Time, Positive, "d-axis subtransient open-circuit time constant";
        tqo1: "Tqo'", Time, Positive, "q-axis transient open-circuit time constant";
        tqo2: "Tqo''", Time, Positive, "q-axis subtransient open-circuit time constant";
        h: "H", Time, Positive, "inertia constant";
        d: "D", PerUnit, NonNegative, "damping";
        xd: "Xd", PerUnit, Positive, "d-axis synchronous reactance";
        xq: "Xq", PerUnit, Positive, "q-axis synchronous reactance";
        xd1: "Xd'", PerUnit, Positive, "d-axis transient reactance";
        xq1: "Xq'", PerUnit, Positive, "q-axis transient reactance";
        x2: "Xd''", PerUnit, Positive, "subtransient reactance (X''q = X''d)";
        xl: "Xl", PerUnit, NonNegative, "stator leakage reactance";
        s10: "S10", PerUnit, NonNegative, "saturation at 1.0 pu flux";
        s12: "S12", PerUnit, NonNegative, "saturation at 1.2 pu flux";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "genrou",
    dyr: &["GENROU"],
    dyr_icons: &[],
    kind: Kind::Machine,
    params: GenrouParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[],
    variables: &["delta", "dw", "Eq'", "Ed'", "psikd", "psikq", "Pe", "Qe", "vt", "angle", "XadIfd"],
    channels: &[],
    source_reactance: Some("Xd''"),
    grid_following: false,
    reference: None,
    doc: "docs/models.md, GENROU",
    build: Build::Machine(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: MachineStart) -> Result<StartedMachine, InitError> {
    let p = spec::params(values, SPEC.name, GenrouParams::from_slice)?;
    let mut m = Genrou::new(p, at.source.0, at.base_ratio, at.wb).ok_or(NO_SATURATION_CURVE)?;
    m.swing = SwingForm::of(at.conventions);
    let (own, pm0, efd0) = init(&m, at.v0, at.s0);
    let started = Started::new(Device::Genrou(m), own.to_vec());
    Ok(StartedMachine { started, pm0, efd0: Some(efd0), inertia: p.h, connected: CONNECTED })
}


/// A GENROU instance, parameters on the machine base.
#[derive(Debug, Clone, PartialEq)]
pub struct Genrou {
    /// Parameters, DYR order.
    pub p: GenrouParams,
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
pub const CONNECTED: usize = 14;

impl Genrou {
    /// A machine from its DYR parameters; `None` when S10/S12 do not give a saturation curve.
    pub fn new(p: GenrouParams, ra: f64, base_ratio: f64, wb: f64) -> Option<Genrou> {
        Some(Genrou {
            p,
            ra,
            sat: Saturation::quadratic(p.s10, p.s12)?,
            base_ratio,
            wb,
            connected: true,
            swing: SwingForm::Psse,
        })
    }

    /// The round-rotor equations of this machine (models/machine.rs).
    fn rotor(&self) -> RoundRotor {
        RoundRotor {
            p: round_rotor_data(&self.p.to_array()),
            ra: self.ra,
            sat: self.sat,
            base_ratio: self.base_ratio,
            wb: self.wb,
            connected: self.connected,
            swing: self.swing,
        }
    }
}

/// Initial own values `[δ, Δω, E'q, E'd, ψkd, ψkq, Pe, Qe, vt, angle, XadIfd]`, `Pm0` and
/// `Efd0` from the terminal voltage and the power delivered (machine base), models.md §4.4.
pub fn init(m: &Genrou, v0: Complex64, s0: Complex64) -> ([f64; 11], f64, f64) {
    m.rotor().init(v0, s0)
}

impl Model for Genrou {
    fn kind(&self) -> &'static str {
        "genrou"
    }

    fn states(&self) -> &'static [&'static str] {
        &["delta", "dw", "Eq'", "Ed'", "psikd", "psikq"]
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
        ROUND_ROTOR_EQUATIONS
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        self.rotor().residual(v, out);
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        let mut values = self.p.to_array();
        let done = set_param(&mut values, &mut self.sat, &mut self.connected, CONNECTED, (p, value));
        if let Some(changed) = GenrouParams::from_slice(&values) {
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
    use crate::models::machine::to_dq;
    use crate::models::testing::model_jacobian_mismatch;

    /// The GENROU of the reference trace `psse/GENROU` (ThreeBus_GENROU.dyr).
    pub(crate) fn machine(s10: f64, s12: f64) -> Genrou {
        let p = GenrouParams::from_slice(&[8.0, 0.03, 0.4, 0.05, 6.5, 0.0, 1.8, 1.7, 0.3, 0.55, 0.25, 0.2, s10, s12])
            .expect("every parameter");
        Genrou::new(p, 0.0, 1.0, 2.0 * std::f64::consts::PI * 60.0).expect("valid saturation")
    }

    fn steady_residual(m: &Genrou, v0: Complex64, s0: Complex64) -> (Vec<f64>, f64) {
        let (own, pm0, efd0) = init(m, v0, s0);
        let mut v = own.to_vec();
        v.extend([v0.re, v0.im, pm0, efd0]);
        let mut out = vec![f64::NAN; 13];
        m.residual(&v, &mut out);
        let injected = Complex64::new(out[11], out[12]);
        (out[..11].to_vec(), (v0 * injected.conj() - s0).norm())
    }

    #[test]
    fn initialisation_is_a_steady_state_with_the_requested_power() {
        let v0 = Complex64::from_polar(1.02, 0.15);
        for (s10, s12) in [(0.0, 0.0), (0.1, 0.5), (0.3, 0.9)] {
            let mut m = machine(s10, s12);
            for ra in [0.0, 0.003] {
                m.ra = ra;
                let (res, mismatch) = steady_residual(&m, v0, Complex64::new(0.8, 0.35));
                assert!(res.iter().all(|r| r.abs() < 1e-12), "S10 {s10} Ra {ra}: {res:?}");
                assert!(mismatch < 1e-12, "{mismatch}");
            }
        }
    }

    #[test]
    fn unsaturated_field_voltage_is_the_textbook_value() {
        // Without saturation E_fd0 = |E_q| with E_q = V + (Ra + jXq)·I on the q axis plus
        // (Xd − Xq)·Id (the classical steady-state phasor diagram).
        let m = machine(0.0, 0.0);
        let (v0, s0) = (Complex64::from_polar(1.0, 0.1), Complex64::new(0.9, 0.3));
        let (own, _, efd0) = init(&m, v0, s0);
        let i0 = (s0 / v0).conj();
        let eq = v0 + Complex64::new(0.0, 1.7) * i0;
        let (sn, co) = own[0].sin_cos();
        let (id, _) = to_dq(sn, co, i0.re, i0.im);
        assert!((efd0 - (eq.norm() + (1.8 - 1.7) * id)).abs() < 1e-12);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let m = machine(0.1, 0.5);
        let v = [0.6, 0.003, 1.0, 0.3, 0.95, 0.45, 0.8, 0.3, 1.02, 35.0, 2.1, 0.97, 0.25, 0.81, 2.05];
        assert!(model_jacobian_mismatch(&m, &v) < 1e-7);
    }
}
