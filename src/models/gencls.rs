//! GENCLS: classical machine, constant EMF behind the source reactance (reference models.md
//! §4.2), with PSS/E's swing equation in torque form (§4.1).
//!
//! ```text
//! E' = |E'|·e^{jδ},   I = (E' − V)/(Ra + jX'd)            (machine base)
//! dδ/dt  = ω_b·Δω
//! 2H·dΔω/dt = (Pm − D·Δω)/(1 + Δω) − Te,   Te = Re(E'·I*)
//! ```
//!
//! `H = 0` is PSS/E's infinite bus: δ and Δω are held. The current is injected into the bus,
//! converted to the system base.

use super::machine::{SwingForm, swing};
use super::spec::{
    self, Bound, Build, Dim, InitError, Kind, MachineStart, ModelSpec, ParamSpec, Started, StartedMachine, Values,
};
use super::{Device, Model, Scalar, c, magnitude};
use num_complex::Complex64;

/// GENCLS parameters (models.md §4.2); the source impedance comes from the generator (`rs`, `xs`).
pub const PARAMS: &[ParamSpec] = &[
    spec::param("H", &[], Dim::Time, Bound::NonNegative, "inertia constant (0: infinite bus)"),
    spec::param("D", &[], Dim::PerUnit, Bound::NonNegative, "damping"),
];

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "gencls",
    dyr: &["GENCLS"],
    dyr_icons: &[],
    kind: Kind::Machine,
    params: PARAMS,
    optional: &[],
    one_of: None,
    limits: &[],
    variables: &["delta", "dw", "Pe", "vt", "angle"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: None,
    doc: "docs/models.md, GENCLS",
    build: Build::Machine(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: MachineStart) -> Result<StartedMachine, InitError> {
    let [h, d] = spec::required(values, SPEC.name)?[..] else {
        return Err(InitError::Internal("GENCLS parameter count".into()));
    };
    let (ra, xd) = at.source;
    let m = Gencls {
        h,
        d,
        ra,
        xd,
        e: 0.0,
        base_ratio: at.base_ratio,
        wb: at.wb,
        connected: true,
        swing: SwingForm::of(at.conventions),
    };
    let (m, own, pm0) = init(m, at.v0, at.s0);
    let started = Started::new(Device::Gencls(m), own.to_vec());
    Ok(StartedMachine { started, pm0, efd0: None, inertia: h, connected: CONNECTED })
}

/// A GENCLS instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Gencls {
    /// Inertia constant, s (0: infinite bus).
    pub h: f64,
    /// Damping, pu.
    pub d: f64,
    /// Source resistance and reactance on the machine base.
    pub ra: f64,
    /// Source reactance X'd on the machine base.
    pub xd: f64,
    /// |E'|, set at initialisation.
    pub e: f64,
    /// Machine base / system base.
    pub base_ratio: f64,
    /// ω_b = 2π f0, rad/s.
    pub wb: f64,
    /// In service (a trip opens the breaker: no current, states held).
    pub connected: bool,
    /// Swing equation form (models.md §4.1).
    pub swing: SwingForm,
}

/// Index of `connected` for [`Model::set`] (1 in service, 0 tripped).
pub const CONNECTED: usize = 2;

/// Initial values `[δ, Δω, Pe, vt, angle]` and the mechanical power, from the terminal
/// voltage `v0` and the power `s0` delivered (both per unit, machine base for `s0`).
pub fn init(mut m: Gencls, v0: Complex64, s0: Complex64) -> (Gencls, [f64; 5], f64) {
    let i0 = (s0 / v0).conj();
    let e0 = v0 + Complex64::new(m.ra, m.xd) * i0;
    m.e = e0.norm();
    let pm0 = (e0 * i0.conj()).re;
    let delta = e0.arg();
    (m, [delta, 0.0, (v0 * i0.conj()).re, v0.norm(), delta.to_degrees()], pm0)
}

impl Model for Gencls {
    fn kind(&self) -> &'static str {
        "gencls"
    }

    fn states(&self) -> &'static [&'static str] {
        &["delta", "dw"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pe", "vt", "angle"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["Vr", "Vi", "Pm"]
    }

    fn n_injections(&self) -> usize {
        2
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "dδ/dt = ω_b·Δω (models.md §4.1)",
            "2H·dΔω/dt = (Pm − D·Δω)/(1 + Δω) − Te (swing, §4.1; ANDES convention: Pm − D·Δω − Te)",
            "0 = Pe − Re(V·I*) (terminal power)",
            "0 = vt − |V| (terminal voltage)",
            "0 = angle − δ·180/π (rotor angle in degrees)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let (delta, dw, pe, vt, angle, vr, vi, pm) = (v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]);
        let (s, co) = delta.sin_cos();
        let (er, ei) = (co * self.e, s * self.e);
        // I = (E − V)/(Ra + jX): multiply by the conjugate over |Z|².
        let z2 = self.ra * self.ra + self.xd * self.xd;
        let (dr, di) = (er - vr, ei - vi);
        let (ir, ii) = if self.connected {
            ((dr * self.ra + di * self.xd) / z2, (di * self.ra - dr * self.xd) / z2)
        } else {
            (c(0.0), c(0.0))
        };
        let te = er * ir + ei * ii;
        let moving = self.h > 0.0 && self.connected;
        out[0] = if moving { dw * self.wb } else { c(0.0) };
        out[1] = if moving { swing(self.swing, self.h, self.d, pm, dw, te) } else { c(0.0) };
        out[2] = pe - (vr * ir + vi * ii);
        out[3] = vt - magnitude(vr, vi);
        out[4] = angle - delta * (180.0 / std::f64::consts::PI);
        out[5] = ir * self.base_ratio;
        out[6] = ii * self.base_ratio;
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        match p {
            0 => self.h = value,
            1 => self.d = value,
            CONNECTED => self.connected = value != 0.0,
            _ => return false,
        }
        true
    }

    fn get(&self, p: usize) -> Option<f64> {
        match p {
            0 => Some(self.h),
            1 => Some(self.d),
            CONNECTED => Some(if self.connected { 1.0 } else { 0.0 }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::model_jacobian_mismatch;

    fn machine() -> Gencls {
        Gencls {
            h: 3.148,
            d: 2.0,
            ra: 0.0,
            xd: 0.2995,
            e: 0.0,
            base_ratio: 1.0,
            wb: 2.0 * std::f64::consts::PI * 60.0,
            connected: true,
            swing: SwingForm::Psse,
        }
    }

    #[test]
    fn initialisation_is_a_steady_state_with_the_requested_power() {
        let v0 = Complex64::from_polar(1.04, 1.3118f64.to_radians());
        let s0 = Complex64::new(0.5, -0.20228);
        let (m, x, pm0) = init(machine(), v0, s0);
        let mut v = x.to_vec();
        v.extend([v0.re, v0.im, pm0]);
        let mut out = [f64::NAN; 7];
        m.residual(&v, &mut out);
        assert!(out[..5].iter().all(|r| r.abs() < 1e-12), "{out:?}");
        // The injected current delivers s0 at v0, and Pm0 = Te0 (lossless: P0).
        let i = Complex64::new(out[5], out[6]);
        assert!((v0 * i.conj() - s0).norm() < 1e-12);
        assert!((pm0 - 0.5).abs() < 1e-12);
        // The reference case's initial angle (Test01 trace: 9.6557°).
        assert!((x[4] - 9.6557).abs() < 1e-3, "δ0 = {}°", x[4]);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let m = Gencls { e: 1.1, ..machine() };
        assert!(model_jacobian_mismatch(&m, &[0.3, 0.004, 0.5, 1.0, 17.0, 1.01, 0.05, 0.52]) < 1e-8);
    }
}
