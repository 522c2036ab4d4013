//! The IR: names resolved, units converted, parameters checked, cases expanded.
//!
//! Plain data, serialisable, and the only input of everything downstream; the parser is never
//! called from below this layer. Values are in seconds, Hz, MVA, and per unit on the device's
//! rating (docs/architecture.md, "Numerical conventions"). Each value keeps the span it was
//! written at, so later stages (initialisation, the solver) can point at the line responsible.

pub mod builtins;
pub mod catalog;
mod lower;
pub mod units;

use crate::source::Span;
use serde::Serialize;

pub use lower::{BASE_CASE, glob_match, lower};

/// A lowered module: every study with its cases expanded.
#[derive(Debug, Clone, Serialize)]
pub struct Ir {
    /// System data.
    pub system: System,
    /// Generators, in declaration order.
    pub generators: Vec<Generator>,
    /// Studies, in declaration order.
    pub studies: Vec<Study>,
    /// Parameter sweeps.
    pub sweeps: Vec<Sweep>,
    /// Tuning searches.
    pub tunes: Vec<Tune>,
}

/// `system "title" { frequency …  base … }`
#[derive(Debug, Clone, Serialize)]
pub struct System {
    /// Title, empty when none.
    pub title: String,
    /// Nominal frequency, Hz.
    pub f0_hz: f64,
    /// System base, MVA.
    pub base_mva: f64,
}

/// A parameter value and where it was written.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Value {
    /// In IR units.
    pub v: f64,
    /// The text that set it (the override, for a case that overrides it).
    pub span: Span,
}

/// The parameters of one model instance, in the catalogue's order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Params {
    /// Model name (`hygov`).
    pub model: &'static str,
    /// One value per catalogue parameter; `None` only for an optional parameter not written.
    pub values: Vec<Option<Value>>,
}

impl Params {
    /// The value of parameter `name` (canonical name).
    pub fn get(&self, name: &str) -> Option<Value> {
        let spec = catalog::model_params(self.model)?;
        spec.iter().position(|p| p.name == name).and_then(|i| self.values[i])
    }
}

/// A generator's governor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Governor {
    /// Model and parameters.
    pub params: Params,
    /// Parameters set by a built-in function, evaluated per case (their arguments may be
    /// parameters of the case's unit). Empty in a lowered case: every formula is evaluated.
    pub formulas: Vec<Formula>,
    /// The `governor MODEL { … }` block.
    pub span: Span,
}

/// `PARAM FUNCTION(ARG, …)`, waiting for the case it is evaluated in.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Formula {
    /// Catalogue index of the parameter it sets.
    pub param: usize,
    /// The function.
    pub builtin: builtins::Builtin,
    /// Arguments, in IR units or as parameter names.
    pub args: Vec<FormulaArg>,
    /// The call as written.
    pub span: Span,
}

/// An argument of a [`Formula`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum FormulaArg {
    /// A number, converted to IR units.
    Value(f64),
    /// A parameter of the governor or of the isolated unit (`Tw`, `TM`).
    Param(String),
}

/// `generator NAME { … }`
#[derive(Debug, Clone, Serialize)]
pub struct Generator {
    /// Name.
    pub name: String,
    /// Rated apparent power, MVA (the unit's base).
    pub rating_mva: f64,
    /// Governor, if any (constant mechanical power without one).
    pub governor: Option<Governor>,
    /// The declaration.
    pub span: Span,
}

/// One unit feeding its own load (seed section IV.B), with the values of one case.
#[derive(Debug, Clone, Serialize)]
pub struct IsolatedUnit {
    /// The generator, with the case's governor overrides applied.
    pub generator: Generator,
    /// Mechanical starting time TM = 2H, s.
    pub tm: Value,
    /// Load damping, pu power per pu speed.
    pub kd: Value,
    /// Initial load, pu of rating.
    pub load: Value,
    /// The `isolated unit` statement.
    pub span: Span,
}

/// A timed event.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// Time, s.
    pub t: f64,
    /// What happens.
    pub action: EventAction,
    /// The `at …` statement.
    pub span: Span,
}

/// What an event does.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum EventAction {
    /// Change the unit's load by `delta` (pu of rating).
    LoadStep {
        /// Signed change, pu.
        delta: f64,
    },
    /// Set a parameter.
    Set {
        /// What is set.
        target: SetTarget,
        /// New value, IR units.
        value: f64,
    },
}

/// The parameter an `at T set PATH = VALUE` event changes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum SetTarget {
    /// A governor parameter, by catalogue index, or the speed reference `nref`.
    Governor {
        /// Generator name.
        unit: String,
        /// Catalogue index of the parameter; `None` for `nref`.
        param: Option<usize>,
        /// The parameter's name as in the catalogue (or `nref`).
        name: String,
    },
    /// A parameter of the isolated unit.
    Unit {
        /// Generator name.
        unit: String,
        /// Which one.
        param: UnitParam,
    },
}

/// Settable parameters of the isolated unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum UnitParam {
    /// Mechanical starting time.
    Tm,
    /// Load damping.
    Kd,
    /// Load.
    Load,
}

/// What a channel measures (docs/language.md, "Channels"; meanings fixed for all studies).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ChannelKind {
    /// Speed deviation Δω, pu.
    Speed,
    /// Mechanical power, pu of the unit's rating.
    Pm,
    /// Gate opening g, pu.
    Gate,
    /// Turbine flow q, pu.
    Flow,
}

impl ChannelKind {
    /// Spelling in the language.
    pub fn keyword(self) -> &'static str {
        match self {
            ChannelKind::Speed => "speed",
            ChannelKind::Pm => "pm",
            ChannelKind::Gate => "gate",
            ChannelKind::Flow => "flow",
        }
    }

    /// Unit of the values, for plot axes and tables.
    pub fn unit(self) -> &'static str {
        "pu"
    }

    /// All kinds available in this version.
    pub const ALL: [ChannelKind; 4] = [ChannelKind::Speed, ChannelKind::Pm, ChannelKind::Gate, ChannelKind::Flow];
}

/// One recorded channel, e.g. `speed(CHRF_G1)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Channel {
    /// Column name: as written, with patterns expanded (`speed(CHRF_G1)`).
    pub name: String,
    /// What it measures.
    pub kind: ChannelKind,
    /// Device name.
    pub device: String,
}

/// `plot NAME "title" …`
#[derive(Debug, Clone, Serialize)]
pub struct Plot {
    /// File stem of the SVG.
    pub name: String,
    /// Title.
    pub title: String,
    /// Indices into the study's channels.
    pub channels: Vec<usize>,
    /// Indices into the study's cases.
    pub cases: Vec<usize>,
    /// Time axis range, s (whole run when absent).
    pub range: Option<(f64, f64)>,
}

/// One case of a study, fully resolved: the base with the case's overrides applied.
#[derive(Debug, Clone, Serialize)]
pub struct Case {
    /// Name (`base` when the study has no cases).
    pub name: String,
    /// Label for plots and tables (the name when none is written).
    pub label: String,
    /// The unit with this case's values.
    pub unit: IsolatedUnit,
    /// Events in time order (base events, then the case's, stable for equal times).
    pub events: Vec<Event>,
    /// The `case` statement (the study for `base`).
    pub span: Span,
}

/// `study NAME { … }`
#[derive(Debug, Clone, Serialize)]
pub struct Study {
    /// Name (directory of its outputs).
    pub name: String,
    /// End time, s.
    pub end: f64,
    /// Integration and output step, s.
    pub step: f64,
    /// Recorded channels, in the order written.
    pub channels: Vec<Channel>,
    /// Cases; one named `base` when none is written.
    pub cases: Vec<Case>,
    /// Plots.
    pub plots: Vec<Plot>,
    /// The declaration.
    pub span: Span,
    /// Declared in the file named on the command line (studies of included files are checked
    /// but not run).
    pub in_root: bool,
}

/// A parameter a sweep or a tune changes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ParamTarget {
    /// A parameter of the unit's governor, by catalogue index.
    Governor {
        /// Catalogue index.
        param: usize,
    },
    /// A parameter of the isolated unit.
    Unit(UnitParam),
}

/// `vary PATH …`, resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Varied {
    /// The path as written (`governor.TR`): the CSV column name.
    pub label: String,
    /// What it changes.
    pub target: ParamTarget,
    /// The values, in IR units: every grid value for a sweep, `[lower, upper]` for a tune.
    pub values: Vec<f64>,
    /// IR unit of the values, for headers and axes.
    pub unit: &'static str,
}

/// What a trace metric measures (docs/metrics.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum TraceMetric {
    /// Smallest sample.
    Nadir,
    /// Largest sample.
    Zenith,
    /// Last sample.
    Final,
    /// Excursion past the final value after the peak, in the channel's unit.
    Overshoot,
    /// The overshoot as a fraction of the peak deviation.
    RelativeOvershoot,
    /// Time from the disturbance into the 2 % band (NaN when not settled), s.
    SettlingTime,
    /// Integral of time × absolute deviation from the final value, after the disturbance.
    Itae,
}

/// A number computed per point of a sweep or per trial of a tune.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Metric {
    /// Smallest damping ratio of all modes at the initial operating point.
    MinDamping,
    /// Largest real part of all eigenvalues, 1/s.
    MaxReal,
    /// Frequency of the least-damped mode, Hz (0 when it is real).
    LeastDampedFrequency,
    /// A metric of a recorded channel.
    Trace {
        /// Which metric.
        kind: TraceMetric,
        /// Index into the study's channels.
        channel: usize,
    },
}

/// A metric with its name as written (`settling_time(speed(CHRF_G1))`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedMetric {
    /// Column name.
    pub label: String,
    /// What it computes.
    pub metric: Metric,
}

/// `plot NAME "title" METRIC` in a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepPlot {
    /// File stem of the SVG.
    pub name: String,
    /// Title.
    pub title: String,
    /// Index into the sweep's metrics.
    pub metric: usize,
}

/// `sweep NAME { … }`, resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sweep {
    /// Name (directory of its outputs).
    pub name: String,
    /// Index into the IR's studies.
    pub study: usize,
    /// Index into that study's cases: the configuration swept.
    pub case: usize,
    /// One or two varied parameters; the grid is their product, the first outermost.
    pub vars: Vec<Varied>,
    /// Metrics computed at every point.
    pub metrics: Vec<NamedMetric>,
    /// Plots.
    pub plots: Vec<SweepPlot>,
    /// Declared in the file named on the command line.
    pub in_root: bool,
    /// The declaration.
    pub span: Span,
}

/// `subject_to METRIC <= BOUND`, resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Constraint {
    /// The constrained metric.
    pub metric: NamedMetric,
    /// `<=` when true, `>=` otherwise.
    pub at_most: bool,
    /// The bound, in the metric's unit.
    pub bound: f64,
}

/// `tune NAME { … }`, resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tune {
    /// Name (directory of its outputs).
    pub name: String,
    /// Index into the IR's studies.
    pub study: usize,
    /// The cases tuned, each on its own.
    pub cases: Vec<usize>,
    /// The parameters searched, `values = [lower, upper]`.
    pub vars: Vec<Varied>,
    /// What is minimised.
    pub objective: NamedMetric,
    /// Constraints a solution must meet.
    pub constraints: Vec<Constraint>,
    /// Declared in the file named on the command line.
    pub in_root: bool,
    /// The declaration.
    pub span: Span,
}
