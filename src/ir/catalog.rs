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
    ModelSpec {
        name: "tgov1",
        kind: ComponentKind::Governor,
        params: TGOV1_PARAMS,
        optional: &[],
        reference: "docs/models.md, TGOV1",
    },
    ModelSpec {
        name: "ieeeg1",
        kind: ComponentKind::Governor,
        params: IEEEG1_PARAMS,
        optional: &[],
        reference: "docs/models.md, IEEEG1",
    },
    ModelSpec {
        name: "gast",
        kind: ComponentKind::Governor,
        params: GAST_PARAMS,
        optional: &[],
        reference: "docs/models.md, GAST",
    },
    ModelSpec {
        name: "ieesgo",
        kind: ComponentKind::Governor,
        params: IEESGO_PARAMS,
        optional: &[],
        reference: "docs/models.md, IEESGO",
    },
    ModelSpec {
        name: "degov",
        kind: ComponentKind::Governor,
        params: DEGOV_PARAMS,
        optional: &[],
        reference: "docs/models.md, DEGOV",
    },
    ModelSpec {
        name: "gencls",
        kind: ComponentKind::Machine,
        params: GENCLS_PARAMS,
        optional: &[],
        reference: "docs/models.md, GENCLS",
    },
    ModelSpec {
        name: "genrou",
        kind: ComponentKind::Machine,
        params: GENROU_PARAMS,
        optional: &[],
        reference: "docs/models.md, GENROU",
    },
    ModelSpec {
        name: "gensal",
        kind: ComponentKind::Machine,
        params: GENSAL_PARAMS,
        optional: &[],
        reference: "docs/models.md, GENSAL",
    },
    ModelSpec {
        name: "sexs",
        kind: ComponentKind::Exciter,
        params: SEXS_PARAMS,
        optional: &[],
        reference: "docs/models.md, SEXS",
    },
    ModelSpec {
        name: "esac1a",
        kind: ComponentKind::Exciter,
        params: ESAC1A_PARAMS,
        optional: &[],
        reference: "docs/models.md, ESAC1A",
    },
    ModelSpec {
        name: "ieeet1",
        kind: ComponentKind::Exciter,
        params: IEEET1_PARAMS,
        optional: &[],
        reference: "docs/models.md, IEEET1",
    },
    ModelSpec {
        name: "exdc2",
        kind: ComponentKind::Exciter,
        params: EXDC2_PARAMS,
        optional: &[],
        reference: "docs/models.md, EXDC2",
    },
    ModelSpec {
        name: "ieeex1",
        kind: ComponentKind::Exciter,
        params: EXDC2_PARAMS,
        optional: &[],
        reference: "docs/models.md, IEEEX1",
    },
];

/// Models of the reference documentation that later versions add; naming one gives a clear
/// "not implemented" error instead of an unknown-name error.
pub const PLANNED: &[(&str, ComponentKind)] = &[("degov1", ComponentKind::Governor)];

/// Parameters of the isolated unit (`isolated unit NAME { … }`): the rotor and its load.
/// `TM` and `H` are alternatives (TM = 2H).
pub const ISOLATED_PARAMS: &[ParamSpec] = &[
    p("TM", &["Tm"], Dim::Time, Bound::Positive, "mechanical starting time (2H)"),
    p("H", &[], Dim::Time, Bound::Positive, "inertia constant (TM = 2H)"),
    p("KD", &["Kd"], Dim::PerUnit, Bound::NonNegative, "load damping (pu power per pu speed)"),
    p("load", &[], Dim::Power, Bound::NonNegative, "initial load on the unit's rating"),
];

/// Generator parameters outside component blocks. `rs`/`xs` are on the rating; the power
/// limits on the system base.
pub const GENERATOR_PARAMS: &[ParamSpec] = &[
    p("rating", &["MBASE"], Dim::ApparentPower, Bound::Positive, "rated apparent power (the unit's base)"),
    p("rs", &["ZR"], Dim::PerUnit, Bound::NonNegative, "source resistance on the rating"),
    p("xs", &["ZX"], Dim::PerUnit, Bound::Any, "source reactance on the rating"),
    p("qmax", &["QT"], Dim::ReactivePower, Bound::Any, "maximum reactive power in the power flow"),
    p("qmin", &["QB"], Dim::ReactivePower, Bound::Any, "minimum reactive power in the power flow"),
    p("pmax", &["PT"], Dim::Power, Bound::Any, "maximum active power"),
    p("pmin", &["PB"], Dim::Power, Bound::Any, "minimum active power"),
];

/// `line` parameters, pu on the system base.
pub const LINE_PARAMS: &[ParamSpec] = &[
    p("r", &["R"], Dim::PerUnit, Bound::NonNegative, "series resistance"),
    p("x", &["X"], Dim::PerUnit, Bound::Any, "series reactance"),
    p("b", &["B"], Dim::PerUnit, Bound::Any, "total line charging"),
    p("rating", &[], Dim::ApparentPower, Bound::Positive, "thermal rating"),
];

/// `transformer` parameters: r, x on the transformer's rating; the magnetising admittance on
/// the system base.
pub const TRANSFORMER_PARAMS: &[ParamSpec] = &[
    p("rating", &["SBASE"], Dim::ApparentPower, Bound::Positive, "rated apparent power (base of r and x)"),
    p("r", &["R"], Dim::PerUnit, Bound::NonNegative, "series resistance"),
    p("x", &["X"], Dim::PerUnit, Bound::Any, "series reactance"),
    p("tap", &["ratio"], Dim::PerUnit, Bound::Positive, "off-nominal turns ratio, from side"),
    p("shift", &["angle"], Dim::Angle, Bound::Any, "phase shift, positive when the from side leads"),
    p("gm", &[], Dim::PerUnit, Bound::Any, "magnetising conductance"),
    p("bm", &[], Dim::PerUnit, Bound::Any, "magnetising susceptance"),
];

/// `shunt` parameters at 1 pu voltage, system base.
pub const SHUNT_PARAMS: &[ParamSpec] = &[
    p("g", &["GL"], Dim::Power, Bound::Any, "conductance: MW absorbed at 1 pu"),
    p("b", &["BL"], Dim::ReactivePower, Bound::Any, "susceptance: Mvar injected at 1 pu (capacitive > 0)"),
];

/// `load` parameters at 1 pu voltage, system base (PSS/E's components).
pub const LOAD_PARAMS: &[ParamSpec] = &[
    p("p", &["PL"], Dim::Power, Bound::Any, "constant active power"),
    p("q", &["QL"], Dim::ReactivePower, Bound::Any, "constant reactive power"),
    p("ip", &["IP"], Dim::Power, Bound::Any, "constant-current active power at 1 pu"),
    p("iq", &["IQ"], Dim::ReactivePower, Bound::Any, "constant-current reactive power at 1 pu"),
    p("yp", &["YP"], Dim::Power, Bound::Any, "constant-admittance active power at 1 pu"),
    p("yq", &["YQ"], Dim::ReactivePower, Bound::Any, "constant-admittance reactive power at 1 pu (absorbed)"),
    p("kpf", &[], Dim::PerUnit, Bound::Any, "frequency sensitivity of P"),
    p("kqf", &[], Dim::PerUnit, Bound::Any, "frequency sensitivity of Q"),
];

/// A generator's entry in a dispatch (system base).
pub const SETPOINT_PARAMS: &[ParamSpec] = &[
    p("p", &["PG"], Dim::Power, Bound::Any, "active power"),
    p("v", &["VS"], Dim::PerUnit, Bound::Positive, "voltage set-point"),
    p("q", &["QG"], Dim::ReactivePower, Bound::Any, "reactive power (instead of a voltage)"),
];

/// `scale loads { … }` in a dispatch (system base).
pub const SCALE_PARAMS: &[ParamSpec] = &[
    p("p", &[], Dim::Power, Bound::Any, "total active load"),
    p("q", &[], Dim::ReactivePower, Bound::Any, "total reactive load"),
];

/// Fault impedance of `fault bus B { … }`, pu on the system base.
pub const FAULT_PARAMS: &[ParamSpec] = &[
    p("r", &[], Dim::PerUnit, Bound::NonNegative, "fault resistance"),
    p("x", &[], Dim::PerUnit, Bound::NonNegative, "fault reactance"),
];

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

// ---------------------------------------------------------------------------------------------
// Network-era models (reference models.md §3–§5). Parameter names follow PSS/E's DYR order and
// spelling, made into identifiers: primes are written `'` (`Tdo'`), `S(1.0)` is `S10`,
// `SE(E1)` is `SE1`, `TA/TB` is `TA_TB`. A time constant that may be 0 ("bypass the block",
// PSS/E) is `NonNegative`; one the model divides by is `Positive`.

const T0: Bound = Bound::NonNegative;
const TP: Bound = Bound::Positive;
const ANY: Bound = Bound::Any;
const NN: Bound = Bound::NonNegative;

/// GENCLS (models.md §4.2); the source impedance comes from the generator (`rs`, `xs`).
pub const GENCLS_PARAMS: &[ParamSpec] =
    &[p("H", &[], Dim::Time, NN, "inertia constant (0: infinite bus)"), p("D", &[], Dim::PerUnit, NN, "damping")];

/// GENROU (models.md §4.4).
pub const GENROU_PARAMS: &[ParamSpec] = &[
    p("Tdo'", &[], Dim::Time, TP, "d-axis transient open-circuit time constant"),
    p("Tdo''", &[], Dim::Time, TP, "d-axis subtransient open-circuit time constant"),
    p("Tqo'", &[], Dim::Time, TP, "q-axis transient open-circuit time constant"),
    p("Tqo''", &[], Dim::Time, TP, "q-axis subtransient open-circuit time constant"),
    p("H", &[], Dim::Time, TP, "inertia constant"),
    p("D", &[], Dim::PerUnit, NN, "damping"),
    p("Xd", &[], Dim::PerUnit, TP, "d-axis synchronous reactance"),
    p("Xq", &[], Dim::PerUnit, TP, "q-axis synchronous reactance"),
    p("Xd'", &[], Dim::PerUnit, TP, "d-axis transient reactance"),
    p("Xq'", &[], Dim::PerUnit, TP, "q-axis transient reactance"),
    p("Xd''", &[], Dim::PerUnit, TP, "subtransient reactance (X''q = X''d)"),
    p("Xl", &[], Dim::PerUnit, NN, "stator leakage reactance"),
    p("S10", &[], Dim::PerUnit, NN, "saturation at 1.0 pu flux"),
    p("S12", &[], Dim::PerUnit, NN, "saturation at 1.2 pu flux"),
];

/// GENSAL (models.md §4.5).
pub const GENSAL_PARAMS: &[ParamSpec] = &[
    p("Tdo'", &[], Dim::Time, TP, "d-axis transient open-circuit time constant"),
    p("Tdo''", &[], Dim::Time, TP, "d-axis subtransient open-circuit time constant"),
    p("Tqo''", &[], Dim::Time, TP, "q-axis subtransient open-circuit time constant"),
    p("H", &[], Dim::Time, TP, "inertia constant"),
    p("D", &[], Dim::PerUnit, NN, "damping"),
    p("Xd", &[], Dim::PerUnit, TP, "d-axis synchronous reactance"),
    p("Xq", &[], Dim::PerUnit, TP, "q-axis synchronous reactance"),
    p("Xd'", &[], Dim::PerUnit, TP, "d-axis transient reactance"),
    p("Xd''", &[], Dim::PerUnit, TP, "subtransient reactance (X''q = X''d)"),
    p("Xl", &[], Dim::PerUnit, NN, "stator leakage reactance"),
    p("S10", &[], Dim::PerUnit, NN, "saturation at 1.0 pu"),
    p("S12", &[], Dim::PerUnit, NN, "saturation at 1.2 pu"),
];

/// SEXS (models.md §5.1).
pub const SEXS_PARAMS: &[ParamSpec] = &[
    p("TA_TB", &[], Dim::PerUnit, NN, "lead/lag ratio TA/TB"),
    p("TB", &[], Dim::Time, T0, "lag time constant"),
    p("K", &[], Dim::PerUnit, TP, "gain"),
    p("TE", &[], Dim::Time, T0, "exciter time constant"),
    p("EMIN", &[], Dim::PerUnit, ANY, "minimum field voltage"),
    p("EMAX", &[], Dim::PerUnit, ANY, "maximum field voltage"),
];

/// IEEET1 (models.md §5.2).
pub const IEEET1_PARAMS: &[ParamSpec] = &[
    p("TR", &[], Dim::Time, T0, "voltage transducer time constant"),
    p("KA", &[], Dim::PerUnit, TP, "regulator gain"),
    p("TA", &[], Dim::Time, T0, "regulator time constant"),
    p("VRMAX", &[], Dim::PerUnit, ANY, "maximum regulator output"),
    p("VRMIN", &[], Dim::PerUnit, ANY, "minimum regulator output"),
    p("KE", &[], Dim::PerUnit, ANY, "exciter constant"),
    p("TE", &[], Dim::Time, TP, "exciter time constant"),
    p("KF", &[], Dim::PerUnit, NN, "rate feedback gain"),
    p("TF", &[], Dim::Time, TP, "rate feedback time constant"),
    p("SWITCH", &[], Dim::PerUnit, ANY, "unused (PSS/E)"),
    p("E1", &[], Dim::PerUnit, NN, "first saturation point"),
    p("SE1", &[], Dim::PerUnit, NN, "saturation at E1"),
    p("E2", &[], Dim::PerUnit, NN, "second saturation point"),
    p("SE2", &[], Dim::PerUnit, NN, "saturation at E2"),
];

/// ESAC1A (models.md §5.3), PSS/E's 19-value order.
pub const ESAC1A_PARAMS: &[ParamSpec] = &[
    p("TR", &[], Dim::Time, T0, "voltage transducer time constant"),
    p("TB", &[], Dim::Time, T0, "regulator lag time constant"),
    p("TC", &[], Dim::Time, T0, "regulator lead time constant"),
    p("KA", &[], Dim::PerUnit, TP, "regulator gain"),
    p("TA", &[], Dim::Time, T0, "regulator time constant"),
    p("VAMAX", &[], Dim::PerUnit, ANY, "maximum regulator output"),
    p("VAMIN", &[], Dim::PerUnit, ANY, "minimum regulator output"),
    p("TE", &[], Dim::Time, TP, "alternator field time constant"),
    p("KF", &[], Dim::PerUnit, NN, "rate feedback gain"),
    p("TF", &[], Dim::Time, TP, "rate feedback time constant"),
    p("KC", &[], Dim::PerUnit, NN, "rectifier loading factor"),
    p("KD", &[], Dim::PerUnit, NN, "demagnetising factor"),
    p("KE", &[], Dim::PerUnit, ANY, "exciter field constant"),
    p("E1", &[], Dim::PerUnit, NN, "first saturation point"),
    p("SE1", &[], Dim::PerUnit, NN, "saturation at E1"),
    p("E2", &[], Dim::PerUnit, NN, "second saturation point"),
    p("SE2", &[], Dim::PerUnit, NN, "saturation at E2"),
    p("VRMAX", &[], Dim::PerUnit, ANY, "maximum exciter field voltage"),
    p("VRMIN", &[], Dim::PerUnit, ANY, "minimum exciter field voltage"),
];

/// EXDC2 and IEEEX1 (models.md §5.4, §5.5): the same 16 values.
pub const EXDC2_PARAMS: &[ParamSpec] = &[
    p("TR", &[], Dim::Time, T0, "voltage transducer time constant"),
    p("KA", &[], Dim::PerUnit, TP, "regulator gain"),
    p("TA", &[], Dim::Time, T0, "regulator time constant"),
    p("TB", &[], Dim::Time, T0, "lag time constant"),
    p("TC", &[], Dim::Time, T0, "lead time constant"),
    p("VRMAX", &[], Dim::PerUnit, ANY, "maximum regulator output"),
    p("VRMIN", &[], Dim::PerUnit, ANY, "minimum regulator output"),
    p("KE", &[], Dim::PerUnit, ANY, "exciter constant"),
    p("TE", &[], Dim::Time, TP, "exciter time constant"),
    p("KF", &[], Dim::PerUnit, NN, "rate feedback gain"),
    p("TF1", &[], Dim::Time, TP, "rate feedback time constant"),
    p("SWITCH", &[], Dim::PerUnit, ANY, "unused (PSS/E)"),
    p("E1", &[], Dim::PerUnit, NN, "first saturation point"),
    p("SE1", &[], Dim::PerUnit, NN, "saturation at E1"),
    p("E2", &[], Dim::PerUnit, NN, "second saturation point"),
    p("SE2", &[], Dim::PerUnit, NN, "saturation at E2"),
];

/// TGOV1 (models.md §3.3).
pub const TGOV1_PARAMS: &[ParamSpec] = &[
    p("R", &[], Dim::PerUnit, TP, "droop"),
    p("T1", &[], Dim::Time, TP, "governor lag"),
    p("VMAX", &[], Dim::PerUnit, ANY, "maximum valve position"),
    p("VMIN", &[], Dim::PerUnit, ANY, "minimum valve position"),
    p("T2", &[], Dim::Time, T0, "reheater lead"),
    p("T3", &[], Dim::Time, TP, "reheater lag"),
    p("Dt", &[], Dim::PerUnit, NN, "turbine damping"),
];

/// DEGOV (models.md §3.1), PSS/E DYR order.
pub const DEGOV_PARAMS: &[ParamSpec] = &[
    p("T1", &[], Dim::Time, T0, "control box time constant (0: box bypassed)"),
    p("T2", &[], Dim::Time, T0, "control box time constant (0: first order)"),
    p("T3", &[], Dim::Time, T0, "control box lead"),
    p("K", &[], Dim::PerUnit, TP, "actuator gain"),
    p("T4", &[], Dim::Time, T0, "actuator lead"),
    p("T5", &[], Dim::Time, T0, "actuator lag (0: lead–lag bypassed)"),
    p("T6", &[], Dim::Time, T0, "actuator output lag (0: bypassed, the output a clamp)"),
    p("TD", &[], Dim::Time, T0, "engine dead time (0, or at least the step)"),
    p("TMAX", &[], Dim::PerUnit, ANY, "maximum actuator output (torque)"),
    p("TMIN", &[], Dim::PerUnit, ANY, "minimum actuator output (torque)"),
];

/// IEEEG1 (models.md §3.4).
pub const IEEEG1_PARAMS: &[ParamSpec] = &[
    p("K", &[], Dim::PerUnit, NN, "governor gain (1/droop)"),
    p("T1", &[], Dim::Time, T0, "governor lag"),
    p("T2", &[], Dim::Time, T0, "governor lead"),
    p("T3", &[], Dim::Time, TP, "servo time constant"),
    p("UO", &[], Dim::Rate, ANY, "maximum valve opening rate"),
    p("UC", &[], Dim::Rate, ANY, "maximum valve closing rate (< 0)"),
    p("PMAX", &[], Dim::PerUnit, ANY, "maximum valve position"),
    p("PMIN", &[], Dim::PerUnit, ANY, "minimum valve position"),
    p("T4", &[], Dim::Time, T0, "steam chest time constant"),
    p("K1", &[], Dim::PerUnit, ANY, "HP fraction after T4"),
    p("K2", &[], Dim::PerUnit, ANY, "LP fraction after T4"),
    p("T5", &[], Dim::Time, T0, "second stage time constant"),
    p("K3", &[], Dim::PerUnit, ANY, "HP fraction after T5"),
    p("K4", &[], Dim::PerUnit, ANY, "LP fraction after T5"),
    p("T6", &[], Dim::Time, T0, "third stage time constant"),
    p("K5", &[], Dim::PerUnit, ANY, "HP fraction after T6"),
    p("K6", &[], Dim::PerUnit, ANY, "LP fraction after T6"),
    p("T7", &[], Dim::Time, T0, "fourth stage time constant"),
    p("K7", &[], Dim::PerUnit, ANY, "HP fraction after T7"),
    p("K8", &[], Dim::PerUnit, ANY, "LP fraction after T7"),
];

/// GAST (models.md §3.5).
pub const GAST_PARAMS: &[ParamSpec] = &[
    p("R", &[], Dim::PerUnit, TP, "droop"),
    p("T1", &[], Dim::Time, TP, "fuel valve time constant"),
    p("T2", &[], Dim::Time, TP, "fuel system time constant"),
    p("T3", &[], Dim::Time, TP, "load-limit time constant"),
    p("AT", &[], Dim::PerUnit, ANY, "ambient load limit"),
    p("KT", &[], Dim::PerUnit, NN, "load-limit gain"),
    p("VMAX", &[], Dim::PerUnit, ANY, "maximum valve position"),
    p("VMIN", &[], Dim::PerUnit, ANY, "minimum valve position"),
    p("Dturb", &[], Dim::PerUnit, NN, "turbine damping"),
];

/// IEESGO (models.md §3.6).
pub const IEESGO_PARAMS: &[ParamSpec] = &[
    p("T1", &[], Dim::Time, T0, "controller lag"),
    p("T2", &[], Dim::Time, T0, "controller lead"),
    p("T3", &[], Dim::Time, T0, "governor lag"),
    p("T4", &[], Dim::Time, T0, "steam chest time constant"),
    p("T5", &[], Dim::Time, T0, "reheater time constant"),
    p("T6", &[], Dim::Time, T0, "crossover time constant"),
    p("K1", &[], Dim::PerUnit, NN, "governor gain (1/droop)"),
    p("K2", &[], Dim::PerUnit, NN, "fraction after the reheater"),
    p("K3", &[], Dim::PerUnit, NN, "fraction after the crossover"),
    p("PMAX", &[], Dim::PerUnit, ANY, "maximum valve position"),
    p("PMIN", &[], Dim::PerUnit, ANY, "minimum valve position"),
];

/// Every model's parameter table, implemented or not, by name (the importer writes these).
pub const ALL_PARAMS: &[(&str, ComponentKind, &[ParamSpec])] = &[
    ("hygov", ComponentKind::Governor, HYGOV_PARAMS),
    ("hydro_linear", ComponentKind::Governor, HYDRO_LINEAR_PARAMS),
    ("tgov1", ComponentKind::Governor, TGOV1_PARAMS),
    ("ieeeg1", ComponentKind::Governor, IEEEG1_PARAMS),
    ("gast", ComponentKind::Governor, GAST_PARAMS),
    ("ieesgo", ComponentKind::Governor, IEESGO_PARAMS),
    ("degov", ComponentKind::Governor, DEGOV_PARAMS),
    ("gencls", ComponentKind::Machine, GENCLS_PARAMS),
    ("genrou", ComponentKind::Machine, GENROU_PARAMS),
    ("gensal", ComponentKind::Machine, GENSAL_PARAMS),
    ("sexs", ComponentKind::Exciter, SEXS_PARAMS),
    ("ieeet1", ComponentKind::Exciter, IEEET1_PARAMS),
    ("esac1a", ComponentKind::Exciter, ESAC1A_PARAMS),
    ("exdc2", ComponentKind::Exciter, EXDC2_PARAMS),
    ("ieeex1", ComponentKind::Exciter, EXDC2_PARAMS),
];
