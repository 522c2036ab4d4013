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
    spec::param(
        "Te",
        &["TE"],
        Dim::Time,
        Bound::NonNegative,
        "elastic wave travel time L/a of the penstock (0 or left out: rigid water column)",
    ),
];

/// The declaration (models/spec.rs). Not a PSS/E model: no DYR name.
pub const SPEC: ModelSpec = ModelSpec {
    name: "hydro_linear",
    dyr: &[],
    dyr_icons: &[],
    kind: Kind::Governor,
    params: PARAMS,
    optional: &["Te"],
    one_of: Some(OneOf {
        params: ["TG", "ks"],
        selects: ["the PI + servo-lag form (§2.1)", "the mechanical-hydraulic loop (§2.2)"],
        help: "write `TG 0.2 s` for the linearised HYGOV form (models.md §2.1), or `ks 5 /s` for the loop form with that servo gain (§2.2)",
    }),
    limits: &[],
    variables: &["xi", "dG", "z", "xw", "q", "y1", "y2", "Pm", "g"],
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
        te: value(param::TE).unwrap_or(0.0),
        p0: at.pm0,
        du: 0.0,
    };
    let note = gov.describe();
    let water = if gov.elastic() { 3 } else { 1 };
    let mut own = vec![0.0; 2 + water];
    own.extend([at.pm0, at.pm0]);
    Ok(Started { device: Device::HydroLinear(gov), own, note })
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
    /// Elastic wave travel time `Te = L/a`, s; 0: the rigid (inelastic) water column.
    pub te: f64,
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
    /// Te.
    pub const TE: usize = 6;
    /// The reference Δu.
    pub const NREF: usize = 7;
}

impl HydroLinear {
    /// Which form, in words, for run reports.
    pub fn describe(&self) -> String {
        let form = match self.form {
            Form::PiServo { tg } => format!("PI + servo lag (models.md §2.1), TG = {tg} s"),
            Form::Loop { ks } => format!("mechanical-hydraulic loop (models.md §2.2), Ks = {ks} /s"),
        };
        if self.elastic() {
            format!("{form}; elastic water column, lumped n = 1, Te = {} s", self.te)
        } else {
            form
        }
    }

    /// True with an elastic water column (`Te > 0`).
    pub fn elastic(&self) -> bool {
        self.te > 0.0
    }

    /// `b = (2·Te/π)²` of the lumped elastic column (reference models.md §1.5).
    fn b(&self) -> f64 {
        (2.0 * self.te / std::f64::consts::PI).powi(2)
    }
}

impl Model for HydroLinear {
    fn kind(&self) -> &'static str {
        "hydro_linear"
    }

    fn states(&self) -> &'static [&'static str] {
        match (self.form, self.elastic()) {
            (Form::PiServo { .. }, false) => &["xi", "dG", "xw"],
            (Form::Loop { .. }, false) => &["dG", "z", "xw"],
            (Form::PiServo { .. }, true) => &["xi", "dG", "q", "y1", "y2"],
            (Form::Loop { .. }, true) => &["dG", "z", "q", "y1", "y2"],
        }
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pm", "g"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["dw"]
    }

    fn equations(&self) -> &'static [&'static str] {
        const PI: [&str; 2] = [
            "dξ/dt = (Δu − Δω − RP·ξ)/(TR·(RT + RP)) (PI integrator, models.md §2.1)",
            "dΔG/dt = (c − ΔG)/TG (gate servo, §2.1)",
        ];
        const LOOP: [&str; 2] = [
            "dΔG/dt = Ks·(Δu − Δω − RP·ΔG − RT·(ΔG − z)) (gate servo loop, models.md §2.2)",
            "dz/dt = (ΔG − z)/TR (dashpot, §2.2)",
        ];
        const RIGID: [&str; 3] = [
            "dx_w/dt = (2/TW)(3ΔG − x_w) (linear turbine, §1.4)",
            "0 = Pm − P0 − (−2ΔG + x_w) (turbine power)",
            "0 = g − G0 − ΔG (gate)",
        ];
        const ELASTIC: [&str; 5] = [
            "dΔq/dt = 8(ΔG − Δq)/TW − 3·y2 (elastic column, lumped n = 1)",
            "dy1/dt = y2 (elastic column)",
            "dy2/dt = (Δq − y1)/b, b = (2Te/π)² (elastic column)",
            "0 = Pm − P0 − (3Δq − 2ΔG) (turbine power)",
            "0 = g − G0 − ΔG (gate)",
        ];
        const fn cat<const N: usize>(a: [&'static str; 2], b: &[&'static str]) -> [&'static str; N] {
            let mut out = [""; N];
            let mut i = 0;
            while i < N {
                out[i] = if i < 2 { a[i] } else { b[i - 2] };
                i += 1;
            }
            out
        }
        static PI_RIGID: [&str; 5] = cat(PI, &RIGID);
        static LOOP_RIGID: [&str; 5] = cat(LOOP, &RIGID);
        static PI_ELASTIC: [&str; 7] = cat(PI, &ELASTIC);
        static LOOP_ELASTIC: [&str; 7] = cat(LOOP, &ELASTIC);
        match (self.form, self.elastic()) {
            (Form::PiServo { .. }, false) => &PI_RIGID,
            (Form::Loop { .. }, false) => &LOOP_RIGID,
            (Form::PiServo { .. }, true) => &PI_ELASTIC,
            (Form::Loop { .. }, true) => &LOOP_ELASTIC,
        }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        // Own states: the governor's two, then the water column's one (rigid) or three.
        let n = if self.elastic() { 5 } else { 3 };
        let (pm, gate, dw) = (v[n], v[n + 1], v[n + 2]);
        let err = c::<T>(self.du) - dw;
        let dg = match self.form {
            Form::PiServo { tg } => {
                let (xi, dg) = (v[0], v[1]);
                let sum = self.rt + self.rp;
                let cmd = (err + xi * self.rt) / sum;
                out[0] = (err - xi * self.rp) / (self.tr * sum);
                out[1] = (cmd - dg) / tg;
                dg
            }
            Form::Loop { ks } => {
                let (dg, z) = (v[0], v[1]);
                out[0] = (err - dg * self.rp - (dg - z) * self.rt) * ks;
                out[1] = (dg - z) / self.tr;
                dg
            }
        };
        let dpm = if self.elastic() {
            // Normalised deviations of the ideal turbine: Δq = ΔG + Δh/2, ΔPm = Δq + Δh, and
            // the lumped column Δh = −TW·s·(1 + b s²/4)/(1 + b s²)·Δq (reference §1.5).
            let (q, y1, y2) = (v[2], v[3], v[4]);
            out[2] = (dg - q) * (8.0 / self.tw) - y2 * 3.0;
            out[3] = y2;
            out[4] = (q - y1) / self.b();
            q * 3.0 - dg * 2.0
        } else {
            let xw = v[2];
            out[2] = (dg * 3.0 - xw) * (2.0 / self.tw);
            xw - dg * 2.0
        };
        out[n] = pm - c::<T>(self.p0) - dpm;
        // Ideal turbine (At = 1, qNL = 0): the gate at the operating point equals P0.
        out[n + 1] = gate - c::<T>(self.p0) - dg;
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        let elastic = self.elastic();
        match (p, &mut self.form) {
            (param::TW, _) => self.tw = value,
            (param::TG, Form::PiServo { tg }) => *tg = value,
            (param::RP, _) => self.rp = value,
            (param::RT, _) => self.rt = value,
            (param::TR, _) => self.tr = value,
            (param::KS, Form::Loop { ks }) => *ks = value,
            // Te may move but not across zero: that changes the states.
            (param::TE, _) if (value > 0.0) == elastic && value >= 0.0 => self.te = value,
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
            (param::TE, _) => self.te,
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
        HydroLinear { tw: 2.0, rp: 0.05, rt: 0.38, tr: 5.0, form, te: 0.0, p0: 0.7, du: 0.0 }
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
    fn the_elastic_column_starts_at_rest_and_its_jacobian_is_the_derivative() {
        for form in [Form::PiServo { tg: 0.2 }, Form::Loop { ks: 5.0 }] {
            let g = HydroLinear { te: 0.3, ..table3(form) };
            assert_eq!(g.states().len(), 5);
            let mut out = [f64::NAN; 7];
            g.residual(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.7, 0.7, 0.0], &mut out);
            assert!(out.iter().all(|r| r.abs() < 1e-15), "{form:?}: {out:?}");
            let d = Device::HydroLinear(g);
            let v = [0.01, -0.02, 0.03, 0.025, -0.01, 0.71, 0.72, -0.004];
            assert!(jacobian_mismatch(&d, &v) < 1e-8);
        }
    }

    #[test]
    fn te_moves_but_not_across_zero() {
        let mut g = HydroLinear { te: 0.3, ..table3(Form::PiServo { tg: 0.2 }) };
        assert!(g.set(param::TE, 0.5) && g.get(param::TE) == Some(0.5));
        assert!(!g.set(param::TE, 0.0), "rigid would change the states");
        let mut rigid = table3(Form::PiServo { tg: 0.2 });
        assert!(!rigid.set(param::TE, 0.5) && rigid.set(param::TE, 0.0));
    }

    #[test]
    fn jacobian_matches_finite_differences_in_both_forms() {
        for form in [Form::PiServo { tg: 0.2 }, Form::Loop { ks: 5.0 }] {
            let d = Device::HydroLinear(table3(form));
            assert!(jacobian_mismatch(&d, &[0.01, -0.02, 0.03, 0.71, 0.72, -0.004]) < 1e-8);
        }
    }
}
