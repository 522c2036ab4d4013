//! The model catalogue: which dynamic models exist, their parameters (names as PSS/E and the
//! seed spell them, units, admissible ranges, meaning). Equations live in `models/`; this is
//! the data the lowering needs to check a parameter block.

use super::units::Dim;
use crate::syntax::ast::ComponentKind;

/// Admissible range of one parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// Strictly positive (time constants the model divides by).
    Positive,
    /// Zero or more.
    NonNegative,
    /// Any finite value.
    Any,
}

impl Bound {
    /// True when `v` lies in the range.
    pub fn admits(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Bound::Positive => v > 0.0,
                Bound::NonNegative => v >= 0.0,
                Bound::Any => true,
            }
    }

    /// The range as a reader writes it.
    pub fn describe(self) -> &'static str {
        match self {
            Bound::Positive => "> 0",
            Bound::NonNegative => ">= 0",
            Bound::Any => "finite",
        }
    }
}

/// One parameter of a model.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// Canonical name (PSS/E spelling).
    pub name: &'static str,
    /// Other accepted spellings (the seed's notation, upper case).
    pub aliases: &'static [&'static str],
    /// Unit family.
    pub dim: Dim,
    /// Admissible range.
    pub bound: Bound,
    /// What it is, for messages and the reference.
    pub meaning: &'static str,
}

impl ParamSpec {
    /// True when `name` is this parameter's name or one of its aliases.
    pub fn is_called(&self, name: &str) -> bool {
        self.name == name || self.aliases.contains(&name)
    }
}

/// A model that a component block may name.
#[derive(Debug, Clone, Copy)]
pub struct ModelSpec {
    /// Name as written after `governor`/`machine`/`exciter`.
    pub name: &'static str,
    /// Which block it belongs in.
    pub kind: ComponentKind,
    /// Parameters in PSS/E DYR order.
    pub params: &'static [ParamSpec],
    /// Parameters that may be left out (all others are required).
    pub optional: &'static [&'static str],
    /// Section of docs/models.md.
    pub reference: &'static str,
}

const fn p(
    name: &'static str,
    aliases: &'static [&'static str],
    dim: Dim,
    bound: Bound,
    meaning: &'static str,
) -> ParamSpec {
    ParamSpec { name, aliases, dim, bound, meaning }
}

/// HYGOV parameters, PSS/E DYR order (models.md §1.2).
pub const HYGOV_PARAMS: &[ParamSpec] = &[
    p("R", &["Rp", "RP"], Dim::PerUnit, Bound::NonNegative, "permanent droop"),
    p("r", &["RT", "Rt"], Dim::PerUnit, Bound::Positive, "temporary droop"),
    p("Tr", &["TR"], Dim::Time, Bound::Positive, "governor (dashpot reset) time constant"),
    p("Tf", &["TF"], Dim::Time, Bound::Positive, "filter time constant"),
    p("Tg", &["TG"], Dim::Time, Bound::Positive, "gate servo time constant"),
    p("VELM", &["Velm"], Dim::Rate, Bound::Positive, "gate velocity limit"),
    p("Gmax", &["GMAX"], Dim::PerUnit, Bound::Positive, "maximum gate opening"),
    p("Gmin", &["GMIN"], Dim::PerUnit, Bound::NonNegative, "minimum gate opening"),
    p("Tw", &["TW"], Dim::Time, Bound::Positive, "water time constant"),
    p("At", &["AT"], Dim::PerUnit, Bound::Positive, "turbine gain"),
    p("Dturb", &["DTURB"], Dim::PerUnit, Bound::NonNegative, "turbine damping"),
    p("qNL", &["QNL"], Dim::PerUnit, Bound::NonNegative, "no-load flow"),
];

/// `hydro_linear` parameters, in the seed's notation (models.md, "hydro_linear"). `TG` selects
/// the PI + servo-lag form (§2.1), `ks` the mechanical-hydraulic loop (§2.2); exactly one.
pub const HYDRO_LINEAR_PARAMS: &[ParamSpec] = &[
    p("TW", &["Tw"], Dim::Time, Bound::Positive, "effective water starting time"),
    p("TG", &["Tg"], Dim::Time, Bound::Positive, "gate servo time constant (form §2.1)"),
    p("RP", &["Rp", "R"], Dim::PerUnit, Bound::Positive, "permanent droop"),
    p("RT", &["Rt", "r"], Dim::PerUnit, Bound::NonNegative, "temporary droop"),
    p("TR", &["Tr"], Dim::Time, Bound::Positive, "dashpot reset time"),
    p("ks", &["Ks", "KS"], Dim::InverseTime, Bound::Positive, "servo gain of the loop form (§2.2)"),
];

/// Models available in this version.
pub const MODELS: &[ModelSpec] = &[
    ModelSpec {
        name: "hygov",
        kind: ComponentKind::Governor,
        params: HYGOV_PARAMS,
        optional: &[],
        reference: "docs/models.md, HYGOV",
    },
    ModelSpec {
        name: "hydro_linear",
        kind: ComponentKind::Governor,
        params: HYDRO_LINEAR_PARAMS,
        optional: &["TG", "ks"],
        reference: "docs/models.md, hydro_linear",
    },
];

/// Models of the reference documentation that later versions add; naming one gives a clear
/// "not implemented" error instead of an unknown-name error.
pub const PLANNED: &[(&str, ComponentKind)] = &[
    ("degov", ComponentKind::Governor),
    ("degov1", ComponentKind::Governor),
    ("tgov1", ComponentKind::Governor),
    ("ieeeg1", ComponentKind::Governor),
    ("gast", ComponentKind::Governor),
    ("ieesgo", ComponentKind::Governor),
    ("gencls", ComponentKind::Machine),
    ("genrou", ComponentKind::Machine),
    ("gensal", ComponentKind::Machine),
    ("sexs", ComponentKind::Exciter),
    ("ieeet1", ComponentKind::Exciter),
    ("esac1a", ComponentKind::Exciter),
    ("exdc2", ComponentKind::Exciter),
    ("ieeex1", ComponentKind::Exciter),
];

/// Parameters of the isolated unit (`isolated unit NAME { … }`): the rotor and its load.
/// `TM` and `H` are alternatives (TM = 2H).
pub const ISOLATED_PARAMS: &[ParamSpec] = &[
    p("TM", &["Tm"], Dim::Time, Bound::Positive, "mechanical starting time (2H)"),
    p("H", &[], Dim::Time, Bound::Positive, "inertia constant (TM = 2H)"),
    p("KD", &["Kd"], Dim::PerUnit, Bound::NonNegative, "load damping (pu power per pu speed)"),
    p("load", &[], Dim::Power, Bound::NonNegative, "initial load on the unit's rating"),
];

/// Generator parameters outside component blocks.
pub const GENERATOR_PARAMS: &[ParamSpec] =
    &[p("rating", &["MBASE"], Dim::ApparentPower, Bound::Positive, "rated apparent power (the unit's base)")];

/// System parameters.
pub const SYSTEM_PARAMS: &[ParamSpec] = &[
    p("frequency", &["f0"], Dim::Frequency, Bound::Positive, "nominal frequency"),
    p("base", &["Sbase"], Dim::ApparentPower, Bound::Positive, "system base power"),
];

/// Looks up an implemented model.
pub fn model(kind: ComponentKind, name: &str) -> Option<&'static ModelSpec> {
    MODELS.iter().find(|m| m.kind == kind && m.name == name)
}

/// The parameter table of a model by name (including the pseudo-models of the isolated unit).
pub fn model_params(model: &str) -> Option<&'static [ParamSpec]> {
    MODELS.iter().find(|m| m.name == model).map(|m| m.params)
}
