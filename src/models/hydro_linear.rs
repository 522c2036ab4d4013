//! `hydro_linear`: Kundur's linear isolated hydro unit governor and turbine, in deviations
//! (reference models.md §2; docs/models.md, "hydro_linear").
//!
//! Two forms, chosen by the parameters written:
//!
//! * **PI + servo lag** (§2.1, with `TG`): the HYGOV governor linearised with `Tf → 0`,
//!   `At = 1`, `qNL = 0`, `Dturb = 0`. States `ξ` (PI integrator), `ΔG`, `x_w`:
//!   ```text
//!   c      = (Δu − Δω + RT·ξ)/(RT + RP)
//!   dξ/dt  = (Δu − Δω − RP·ξ)/(TR·(RT + RP))
//!   dΔG/dt = (c − ΔG)/TG
//!   ```
//! * **Mechanical-hydraulic loop** (§2.2, with `ks`): servo gain `Ks` on an integrating gate
//!   servo, permanent droop `RP` and transient droop `RT·sTR/(1 + sTR)` fed back from the gate.
//!   States `ΔG`, `z` (dashpot), `x_w`:
//!   ```text
//!   dΔG/dt = Ks·(Δu − Δω − RP·ΔG − RT·(ΔG − z))
//!   dz/dt  = (ΔG − z)/TR
//!   ```
//!
//! Both with the linear ideal turbine `ΔPm/ΔG = (1 − TW·s)/(1 + 0.5·TW·s)` (§1.4) realised as
//! `ΔPm = −2ΔG + x_w`, `dx_w/dt = (2/TW)(3ΔG − x_w)`, and `Pm = P0 + ΔPm` to the rotor. The
//! gate is reported as `g = G0 + ΔG`, with `G0 = P0` for the ideal turbine.

use super::spec::{
    self, Bound, Build, Dim, GovernorStart, InitError, Kind, ModelSpec, OneOf, ParamSpec, Started, Values,
};
use super::{Device, Model, Scalar, c};

/// `hydro_linear` parameters, in the seed's notation (models.md, "hydro_linear"). `TG` selects
/// the PI + servo-lag form (§2.1), `ks` the mechanical-hydraulic loop (§2.2); exactly one.
pub const PARAMS: &[ParamSpec] = &[
    spec::param("TW", &["Tw"], Dim::Time, Bound::Positive, "effective water starting time"),
    spec::param("TG", &["Tg"], Dim::Time, Bound::Positive, "gate servo time constant (form §2.1)"),
    spec::param("RP", &["Rp", "R"], Dim::PerUnit, Bound::Positive, "permanent droop"),
    spec::param("RT", &["Rt", "r"], Dim::PerUnit, Bound::NonNegative, "temporary droop"),
    spec::param("TR", &["Tr"], Dim::Time, Bound::Positive, "dashpot reset time"),
    spec::param("ks", &["Ks", "KS"], Dim::InverseTime, Bound::Positive, "servo gain of the loop form (§2.2)"),
];

/// The declaration (models/spec.rs). Not a PSS/E model: no DYR name.
pub const SPEC: ModelSpec = ModelSpec {
    name: "hydro_linear",
    dyr: &[],
    dyr_icons: &[],
    kind: Kind::Governor,
    params: PARAMS,
    optional: &[],
    one_of: Some(OneOf {
        params: ["TG", "ks"],
        selects: ["the PI + servo-lag form (§2.1)", "the mechanical-hydraulic loop (§2.2)"],
        help: "write `TG 0.2 s` for the linearised HYGOV form (models.md §2.1), or `ks 5 /s` for the loop form with that servo gain (§2.2)",
    }),
    limits: &[],
    variables: &["xi", "dG", "z", "xw", "Pm", "g"],
    channels: &[("gate", "g")],
    source_reactance: None,
    grid_following: false,
    reference: Some("nref"),
    doc: "docs/models.md, hydro_linear",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let value = |k: usize| values.get(k).copied().flatten();
    let need =
        |k: usize| value(k).ok_or_else(|| InitError::Internal(format!("hydro_linear without {}", PARAMS[k].name)));
    let form = match (value(param::TG), value(param::KS)) {
        (Some(tg), None) => Form::PiServo { tg },
        (None, Some(ks)) => Form::Loop { ks },
        _ => return Err(InitError::Internal("hydro_linear needs exactly one of TG and ks".into())),
    };
    let gov = HydroLinear {
        tw: need(param::TW)?,
        rp: need(param::RP)?,
        rt: need(param::RT)?,
        tr: need(param::TR)?,
        form,
        p0: at.pm0,
        du: 0.0,
    };
    let note = gov.describe();
    Ok(Started { device: Device::HydroLinear(gov), own: vec![0.0, 0.0, 0.0, at.pm0, at.pm0], note })
}

/// Which form of the governor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Form {
    /// PI with temporary droop and a servo lag `TG` (§2.1).
    PiServo {
        /// Servo time constant, s.
        tg: f64,
    },
    /// Mechanical-hydraulic loop with servo gain `Ks` (§2.2).
    Loop {
        /// Servo gain, 1/s.
        ks: f64,
    },
}

/// A `hydro_linear` instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydroLinear {
    /// Effective water starting time TW (at the operating point), s.
    pub tw: f64,
    /// Permanent droop RP, pu.
    pub rp: f64,
    /// Temporary droop RT, pu.
    pub rt: f64,
    /// Dashpot reset time TR, s.
    pub tr: f64,
    /// Form and its servo parameter.
    pub form: Form,
    /// Mechanical power at the operating point, pu.
    pub p0: f64,
    /// Speed/load reference deviation Δu, pu.
    pub du: f64,
}

/// Parameter indices for [`Model::set`]: catalogue order, then `nref` (Δu).
pub mod param {
    /// TW.
    pub const TW: usize = 0;
    /// TG.
    pub const TG: usize = 1;
    /// RP.
    pub const RP: usize = 2;
    /// RT.
    pub const RT: usize = 3;
    /// TR.
    pub const TR: usize = 4;
    /// ks.
    pub const KS: usize = 5;
    /// The reference Δu.
    pub const NREF: usize = 6;
}

impl HydroLinear {
    /// Which form, in words, for run reports.
    pub fn describe(&self) -> String {
        match self.form {
            Form::PiServo { tg } => format!("PI + servo lag (models.md §2.1), TG = {tg} s"),
            Form::Loop { ks } => format!("mechanical-hydraulic loop (models.md §2.2), Ks = {ks} /s"),
        }
    }
}

impl Model for HydroLinear {
    fn kind(&self) -> &'static str {
        "hydro_linear"
    }

    fn states(&self) -> &'static [&'static str] {
        match self.form {
            Form::PiServo { .. } => &["xi", "dG", "xw"],
            Form::Loop { .. } => &["dG", "z", "xw"],
        }
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pm", "g"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["dw"]
    }

    fn equations(&self) -> &'static [&'static str] {
        match self.form {
            Form::PiServo { .. } => &[
                "dξ/dt = (Δu − Δω − RP·ξ)/(TR·(RT + RP)) (PI integrator, models.md §2.1)",
                "dΔG/dt = (c − ΔG)/TG (gate servo, §2.1)",
                "dx_w/dt = (2/TW)(3ΔG − x_w) (linear turbine, §1.4)",
                "0 = Pm − P0 − (−2ΔG + x_w) (turbine power)",
                "0 = g − G0 − ΔG (gate)",
            ],
            Form::Loop { .. } => &[
                "dΔG/dt = Ks·(Δu − Δω − RP·ΔG − RT·(ΔG − z)) (gate servo loop, models.md §2.2)",
                "dz/dt = (ΔG − z)/TR (dashpot, §2.2)",
                "dx_w/dt = (2/TW)(3ΔG − x_w) (linear turbine, §1.4)",
                "0 = Pm − P0 − (−2ΔG + x_w) (turbine power)",
                "0 = g − G0 − ΔG (gate)",
            ],
        }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let (s0, s1, xw, pm, gate, dw) = (v[0], v[1], v[2], v[3], v[4], v[5]);
        let err = c::<T>(self.du) - dw;
        let dg = match self.form {
            Form::PiServo { tg } => {
                let (xi, dg) = (s0, s1);
                let sum = self.rt + self.rp;
                let cmd = (err + xi * self.rt) / sum;
                out[0] = (err - xi * self.rp) / (self.tr * sum);
                out[1] = (cmd - dg) / tg;
                dg
            }
            Form::Loop { ks } => {
                let (dg, z) = (s0, s1);
                out[0] = (err - dg * self.rp - (dg - z) * self.rt) * ks;
                out[1] = (dg - z) / self.tr;
                dg
            }
        };
        out[2] = (dg * 3.0 - xw) * (2.0 / self.tw);
        out[3] = pm - c::<T>(self.p0) - (xw - dg * 2.0);
        // Ideal turbine (At = 1, qNL = 0): the gate at the operating point equals P0.
        out[4] = gate - c::<T>(self.p0) - dg;
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        match (p, &mut self.form) {
            (param::TW, _) => self.tw = value,
            (param::TG, Form::PiServo { tg }) => *tg = value,
            (param::RP, _) => self.rp = value,
            (param::RT, _) => self.rt = value,
            (param::TR, _) => self.tr = value,
            (param::KS, Form::Loop { ks }) => *ks = value,
            (param::NREF, _) => self.du = value,
            _ => return false,
        }
        true
    }

    fn get(&self, p: usize) -> Option<f64> {
        Some(match (p, self.form) {
            (param::TW, _) => self.tw,
            (param::TG, Form::PiServo { tg }) => tg,
            (param::RP, _) => self.rp,
            (param::RT, _) => self.rt,
            (param::TR, _) => self.tr,
            (param::KS, Form::Loop { ks }) => ks,
            (param::NREF, _) => self.du,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{Device, testing::jacobian_mismatch};

    fn table3(form: Form) -> HydroLinear {
        HydroLinear { tw: 2.0, rp: 0.05, rt: 0.38, tr: 5.0, form, p0: 0.7, du: 0.0 }
    }

    #[test]
    fn zero_deviation_is_a_steady_state() {
        for form in [Form::PiServo { tg: 0.2 }, Form::Loop { ks: 100.0 }] {
            let g = table3(form);
            let mut out = [f64::NAN; 5];
            g.residual(&[0.0, 0.0, 0.0, 0.7, 0.7, 0.0], &mut out);
            assert!(out.iter().all(|r| r.abs() < 1e-15), "{form:?}: {out:?}");
        }
    }

    #[test]
    fn pi_form_rows_match_the_state_matrix_of_section_2_1() {
        // Row dξ: [−a/TR, −RP·a/TR] on (Δω, ξ); row dΔG: [−a/TG, RT·a/TG, −1/TG] on (Δω, ξ, ΔG).
        let g = table3(Form::PiServo { tg: 0.2 });
        let a = 1.0 / (0.38 + 0.05);
        let (dw, xi, dgate): (f64, f64, f64) = (0.01, -0.02, 0.03);
        let mut out = [0.0f64; 5];
        g.residual(&[xi, dgate, 0.0, 0.7, 0.7, dw], &mut out);
        assert!((out[0] - (-a / 5.0 * dw - 0.05 * a / 5.0 * xi)).abs() < 1e-15);
        assert!((out[1] - (-a / 0.2 * dw + 0.38 * a / 0.2 * xi - dgate / 0.2)).abs() < 1e-15);
    }

    #[test]
    fn jacobian_matches_finite_differences_in_both_forms() {
        for form in [Form::PiServo { tg: 0.2 }, Form::Loop { ks: 5.0 }] {
            let d = Device::HydroLinear(table3(form));
            assert!(jacobian_mismatch(&d, &[0.01, -0.02, 0.03, 0.71, 0.72, -0.004]) < 1e-8);
        }
    }
}
