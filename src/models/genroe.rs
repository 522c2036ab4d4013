//! GENROE: round-rotor machine with exponential saturation of the subtransient flux
//! (docs/models.md, GENROE): the equations of GENROU (reference models.md §4.4, shared in
//! `machine::RoundRotor`) with `Se(ψ'') = B·ψ''^A` through `S(1.0) = S10`, `S(1.2) = S12`.
//!
//! As GENROU, the stator equations are solved in closed form for `(Id, Iq)`, so the only
//! algebraic variables are the reported ones; the current is injected into the bus on the
//! system base.

use super::machine::{
    Curve, NO_EXPONENTIAL_CURVE, ROUND_ROTOR_EQUATIONS, RoundRotor, Saturation, SwingForm, get_param, round_rotor_data,
    set_param,
};
use super::spec::{self, Build, InitError, Kind, MachineStart, ModelSpec, Started, StartedMachine, Values};
use super::{Device, Model, Scalar};
use num_complex::Complex64;

crate::params! {
    /// GENROE parameters, PSS/E DYR order, on the machine base.
    pub struct GenroeParams {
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
        s10: "S10", PerUnit, NonNegative, "saturation at 1.0 pu flux (exponential curve)";
        s12: "S12", PerUnit, NonNegative, "saturation at 1.2 pu flux (exponential curve)";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "genroe",
    dyr: &["GENROE"],
    dyr_icons: &[],
    kind: Kind::Machine,
    params: GenroeParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[],
    variables: &["delta", "dw", "Eq'", "Ed'", "psikd", "psikq", "Pe", "Qe", "vt", "angle", "XadIfd"],
    channels: &[],
    source_reactance: Some("Xd''"),
    grid_following: false,
    reference: None,
    doc: "docs/models.md, GENROE",
    build: Build::Machine(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: MachineStart) -> Result<StartedMachine, InitError> {
    let p = spec::params(values, SPEC.name, GenroeParams::from_slice)?;
    let mut m = Genroe::new(p, at.source.0, at.base_ratio, at.wb).ok_or(NO_EXPONENTIAL_CURVE)?;
    m.swing = SwingForm::of(at.conventions);
    let (own, pm0, efd0) = init(&m, at.v0, at.s0);
    let started = Started::new(Device::Genroe(m), own.to_vec());
    Ok(StartedMachine { started, pm0, efd0: Some(efd0), inertia: p.h, connected: CONNECTED })
}

/// A GENROE instance, parameters on the machine base.
#[derive(Debug, Clone, PartialEq)]
pub struct Genroe {
    /// Parameters, DYR order.
    pub p: GenroeParams,
    /// Stator resistance (ZSORCE).
    pub ra: f64,
    /// Exponential saturation curve from S10, S12 (GE2).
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

impl Genroe {
    /// A machine from its DYR parameters; `None` when S10/S12 do not give an exponential
    /// curve (S12 > S10 > 0, or S10 = 0 for none).
    pub fn new(p: GenroeParams, ra: f64, base_ratio: f64, wb: f64) -> Option<Genroe> {
        Some(Genroe {
            p,
            ra,
            sat: Saturation::exponential(p.s10, p.s12)?,
            base_ratio,
            wb,
            connected: true,
            swing: SwingForm::Psse,
        })
    }

    /// The round-rotor equations (GE3–GE8) with this machine's curve.
    fn rotor(&self) -> RoundRotor {
        debug_assert_eq!(self.sat.curve, Curve::Exponential);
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
/// `Efd0` (docs/models.md, GENROE (GE9): GENROU's closed form with the exponential curve).
pub fn init(m: &Genroe, v0: Complex64, s0: Complex64) -> ([f64; 11], f64, f64) {
    m.rotor().init(v0, s0)
}

impl Model for Genroe {
    fn kind(&self) -> &'static str {
        "genroe"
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
        if let Some(changed) = GenroeParams::from_slice(&values) {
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
    use crate::models::genrou::{Genrou, GenrouParams};
    use crate::models::machine::to_dq;
    use crate::models::testing::model_jacobian_mismatch;

    const DATA: [f64; 12] = [8.0, 0.03, 0.4, 0.05, 6.175, 0.05, 1.8, 1.7, 0.3, 0.55, 0.25, 0.2];

    /// The GENROE of the reference trace `psse/GENROE` (ThreeBus_GENROE.dyr) with `S10`, `S12`.
    fn machine(s10: f64, s12: f64) -> Genroe {
        let mut v = DATA.to_vec();
        v.extend([s10, s12]);
        let p = GenroeParams::from_slice(&v).expect("every parameter");
        Genroe::new(p, 0.0, 1.0, 2.0 * std::f64::consts::PI * 60.0).expect("valid saturation")
    }

    fn quadratic_twin(s10: f64, s12: f64, ra: f64) -> Genrou {
        let mut v = DATA.to_vec();
        v.extend([s10, s12]);
        let p = GenrouParams::from_slice(&v).expect("every parameter");
        Genrou::new(p, ra, 1.0, 2.0 * std::f64::consts::PI * 60.0).expect("valid saturation")
    }

    fn steady_residual(m: &Genroe, v0: Complex64, s0: Complex64) -> (Vec<f64>, f64) {
        let (own, pm0, efd0) = init(m, v0, s0);
        let mut v = own.to_vec();
        v.extend([v0.re, v0.im, pm0, efd0]);
        let mut out = vec![f64::NAN; 13];
        m.residual(&v, &mut out);
        let injected = Complex64::new(out[11], out[12]);
        (out[..11].to_vec(), (v0 * injected.conj() - s0).norm())
    }

    #[test]
    fn the_curve_passes_through_s10_and_s12_and_is_a_power_of_the_flux() {
        for (s10, s12) in [(0.0392, 0.2672), (0.04, 0.8), (0.1, 0.11)] {
            let m = machine(s10, s12);
            assert!((m.sat.of(1.0f64) - s10).abs() < 1e-14, "{s10} {s12}");
            assert!((m.sat.of(1.2f64) - s12).abs() < 1e-14, "{s10} {s12}: {}", m.sat.of(1.2f64));
            // B·x^A: the ratio of two values is a power of the ratio of the fluxes.
            let (x1, x2) = (0.7f64, 1.35f64);
            let expected = (x2 / x1).powf((s12 / s10).ln() / 1.2f64.ln());
            assert!((m.sat.of(x2) / m.sat.of(x1) / expected - 1.0).abs() < 1e-12);
            assert!(m.sat.of(0.5f64) > 0.0, "no knee: saturated at any positive flux");
            assert_eq!(m.sat.of(0.0f64), 0.0);
            assert!((m.sat.times(1.1f64) - 1.1 * m.sat.of(1.1f64)).abs() < 1e-15);
        }
        // The high-saturation data: A = ln(0.8/0.04)/ln 1.2 = 16.43, B = 0.04.
        let high = machine(0.04, 0.8).sat;
        assert!((high.a - 16.431).abs() < 1e-3 && high.b == 0.04, "{high:?}");
        assert!(Saturation::exponential(0.3, 0.1).is_none() && Saturation::exponential(0.3, 0.3).is_none());
        assert!(Saturation::exponential(0.1, f64::INFINITY).is_none());
        assert_eq!(Saturation::exponential(0.0, 1.0).map(|s| s.of(1.3f64)), Some(0.0), "S10 = 0: none");
    }

    #[test]
    fn initialisation_is_a_steady_state_at_a_saturated_point() {
        let v0 = Complex64::from_polar(1.02, 0.15);
        for (s10, s12) in [(0.0, 0.0), (0.0392, 0.2672), (0.04, 0.8), (0.3, 0.9)] {
            let mut m = machine(s10, s12);
            for ra in [0.0, 0.003] {
                m.ra = ra;
                let (res, mismatch) = steady_residual(&m, v0, Complex64::new(0.8, 0.35));
                assert!(res.iter().all(|r| r.abs() < 1e-12), "S10 {s10} Ra {ra}: {res:?}");
                assert!(mismatch < 1e-12, "{mismatch}");
            }
        }
        // The point is saturated: the field voltage exceeds the unsaturated machine's by Se·E''q.
        let (v0, s0) = (Complex64::from_polar(1.02, 0.15), Complex64::new(0.8, 0.35));
        let (own, _, efd_sat) = init(&machine(0.04, 0.8), v0, s0);
        let (_, _, efd_none) = init(&machine(0.0, 0.0), v0, s0);
        let psi2 = (v0 + Complex64::new(0.0, 0.25) * (s0 / v0).conj()).norm();
        let se = 0.04 * psi2.powf((0.8f64 / 0.04).ln() / 1.2f64.ln());
        assert!(se > 0.05 && efd_sat > efd_none + 0.05, "Se {se}, Efd {efd_sat} vs {efd_none}");
        assert!(own[10] == efd_sat);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for (s10, s12) in [(0.0392, 0.2672), (0.04, 0.8)] {
            let mut m = machine(s10, s12);
            m.ra = 0.002;
            let v = [0.6, 0.003, 1.0, 0.3, 0.95, 0.45, 0.8, 0.3, 1.02, 35.0, 2.1, 0.97, 0.25, 0.81, 2.05];
            assert!(model_jacobian_mismatch(&m, &v) < 1e-7, "{s10} {s12}");
        }
    }

    #[test]
    fn without_saturation_it_is_genrou_exactly() {
        let (v0, s0) = (Complex64::from_polar(1.01, 0.2), Complex64::new(0.9, 0.25));
        for ra in [0.0, 0.004] {
            let mut e = machine(0.0, 0.0);
            e.ra = ra;
            let u = quadratic_twin(0.0, 0.0, ra);
            let (own_e, pm_e, efd_e) = init(&e, v0, s0);
            assert_eq!((own_e, pm_e, efd_e), crate::models::genrou::init(&u, v0, s0));
            // The same residual at any point, so the same trace.
            for k in 0..20i32 {
                let x = f64::from(k) * 0.05;
                let v = [0.6 + x, 0.003 - x * 0.01, 1.0 + x, 0.3, 0.95, 0.45 - x, 0.8, 0.3, 1.02, 35.0, 2.1, 0.97, 0.25, 0.81, 2.05];
                let (mut re, mut ru) = ([0.0; 13], [0.0; 13]);
                e.residual(&v, &mut re);
                u.residual(&v, &mut ru);
                assert_eq!(re, ru, "point {k}");
            }
        }
        // And with the same S10 the two curves agree at 1.0 pu only.
        let (e, u) = (machine(0.1, 0.5).sat, quadratic_twin(0.1, 0.5, 0.0).sat);
        assert!((e.of(1.0f64) - u.of(1.0f64)).abs() < 1e-12 && (e.of(1.1f64) - u.of(1.1f64)).abs() > 1e-3);
    }

    #[test]
    fn set_refits_the_exponential_curve() {
        let mut m = machine(0.0392, 0.2672);
        assert!(m.set(13, 0.8));
        assert_eq!(m.sat.curve, Curve::Exponential);
        assert!((m.sat.of(1.2f64) - 0.8).abs() < 1e-12);
        assert!(!m.set(13, 0.01), "S12 < S10 refused");
        assert_eq!(m.get(13), Some(0.8));
        assert!(m.set(CONNECTED, 0.0) && !m.connected);
    }

    #[test]
    fn unsaturated_field_voltage_is_the_textbook_value() {
        let m = machine(0.0, 0.0);
        let (v0, s0) = (Complex64::from_polar(1.0, 0.1), Complex64::new(0.9, 0.3));
        let (own, _, efd0) = init(&m, v0, s0);
        let i0 = (s0 / v0).conj();
        let eq = v0 + Complex64::new(0.0, 1.7) * i0;
        let (sn, co) = own[0].sin_cos();
        let (id, _) = to_dq(sn, co, i0.re, i0.im);
        assert!((efd0 - (eq.norm() + (1.8 - 1.7) * id)).abs() < 1e-12);
    }
}
