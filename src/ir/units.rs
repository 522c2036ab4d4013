//! Units: every dimensional number carries one, converted here into the IR's units
//! (seconds, per unit on the device's rating, Hz, MVA). docs/language.md lists them.

use crate::diagnostic::{Diag, unknown_help};
use crate::syntax::ast::Quantity;

pub use crate::models::spec::Dim;

/// Every unit the language knows, for "did you mean" help.
pub const KNOWN_UNITS: &[&str] =
    &["s", "ms", "pu", "%", "pu/s", "%/s", "/s", "MW", "Mvar", "MVA", "kV", "Hz", "Hz/s", "MW/0.1Hz", "deg", "rad"];

impl Dim {
    /// Units accepted, in the order shown to users.
    pub fn units(self) -> &'static [&'static str] {
        match self {
            Dim::Time => &["s", "ms"],
            Dim::PerUnit => &["pu", "%"],
            Dim::Rate => &["pu/s", "%/s"],
            Dim::Power => &["pu", "%", "MW"],
            Dim::ApparentPower => &["MVA"],
            Dim::Frequency => &["Hz"],
            Dim::FrequencyRate => &["Hz/s"],
            Dim::InverseTime => &["/s"],
            Dim::ReactivePower => &["Mvar", "pu"],
            Dim::Voltage => &["kV"],
            Dim::Angle => &["deg", "rad"],
            Dim::Switch => &[],
            Dim::FrequencyResponse => &["MW/0.1Hz"],
            Dim::Megawatts => &["MW"],
        }
    }

    /// A bare number is accepted (dimensionless quantities only).
    pub fn bare_ok(self) -> bool {
        matches!(self, Dim::PerUnit | Dim::Switch)
    }

    /// The unit the IR stores, for messages.
    pub fn ir_unit(self) -> &'static str {
        match self {
            Dim::Time => "s",
            Dim::PerUnit | Dim::Power | Dim::ReactivePower => "pu",
            Dim::Rate => "pu/s",
            Dim::ApparentPower => "MVA",
            Dim::Frequency => "Hz",
            Dim::FrequencyRate => "Hz/s",
            Dim::InverseTime => "/s",
            Dim::Voltage => "kV",
            Dim::Angle => "rad",
            Dim::Switch => "",
            Dim::FrequencyResponse => "MW/0.1Hz",
            Dim::Megawatts => "MW",
        }
    }

    /// What the quantity is, for messages.
    pub fn noun(self) -> &'static str {
        match self {
            Dim::Time => "a time",
            Dim::PerUnit => "a per-unit value",
            Dim::Rate => "a rate",
            Dim::Power => "a power",
            Dim::ApparentPower => "an apparent power",
            Dim::Frequency => "a frequency",
            Dim::FrequencyRate => "a rate of change of frequency",
            Dim::InverseTime => "a gain per second",
            Dim::ReactivePower => "a reactive power",
            Dim::Voltage => "a voltage",
            Dim::Angle => "an angle",
            Dim::Switch => "a switch",
            Dim::FrequencyResponse => "a frequency response",
            Dim::Megawatts => "a power in MW",
        }
    }
}

/// Converts a written quantity. `rating_mva` is the base for `MW` and `Mvar`: the device's
/// rating for device quantities, the system base for network quantities.
/// `what` names the thing being set, for the message ("Tw", "the end time").
pub fn convert(q: &Quantity, dim: Dim, rating_mva: Option<f64>, what: &str) -> Result<f64, Diag> {
    let Some(unit) = &q.unit else {
        if dim.bare_ok() {
            return Ok(q.value);
        }
        return Err(Diag::error("freqstudy::missing_unit", format!("{what} needs a unit"))
            .label(q.span, format!("{} without a unit", q.text))
            .help(format!("{what} is {}: write `{} {}`", dim.noun(), q.text, dim.units()[0])));
    };
    let u = unit.node.as_str();
    let factor = match (dim, u) {
        // The units the IR stores (`ir_unit`).
        (Dim::Time, "s")
        | (Dim::PerUnit | Dim::Power | Dim::ReactivePower, "pu")
        | (Dim::Rate, "pu/s")
        | (Dim::ApparentPower, "MVA")
        | (Dim::Frequency, "Hz")
        | (Dim::FrequencyRate, "Hz/s")
        | (Dim::InverseTime, "/s")
        | (Dim::Voltage, "kV")
        | (Dim::Angle, "rad")
        | (Dim::FrequencyResponse, "MW/0.1Hz")
        | (Dim::Megawatts, "MW") => 1.0,
        (Dim::Angle, "deg") => std::f64::consts::PI / 180.0,
        (Dim::Time, "ms") => 1e-3,
        (Dim::PerUnit | Dim::Power, "%") | (Dim::Rate, "%/s") => 1e-2,
        (Dim::Power, "MW") | (Dim::ReactivePower, "Mvar") => match rating_mva {
            Some(r) => 1.0 / r,
            None => return Err(wrong_unit(q, dim, what)),
        },
        _ => return Err(wrong_unit(q, dim, what)),
    };
    Ok(q.value * factor)
}

fn wrong_unit(q: &Quantity, dim: Dim, what: &str) -> Diag {
    let Some(unit) = &q.unit else {
        return Diag::error("freqstudy::missing_unit", format!("{what} needs a unit"));
    };
    let accepted = dim.units().iter().map(|u| format!("`{u}`")).collect::<Vec<_>>().join(", ");
    if dim.units().is_empty() {
        return Diag::error("freqstudy::wrong_unit", format!("{what} is {}, without a unit", dim.noun()))
            .label(unit.span, format!("`{}` after a switch", unit.node))
            .help(format!("write the number alone: `{what} {}`", q.value));
    }
    if KNOWN_UNITS.contains(&unit.node.as_str()) {
        Diag::error("freqstudy::wrong_unit", format!("{what} is {}, not in `{}`", dim.noun(), unit.node))
            .label(unit.span, format!("`{}` is not a unit of {}", unit.node, dim.noun()))
            .help(format!("use one of {accepted}"))
    } else {
        let help = unknown_help(&unit.node, KNOWN_UNITS.iter().copied(), format!("{what} accepts {accepted}"));
        Diag::error("freqstudy::unknown_unit", format!("unknown unit `{}`", unit.node))
            .label(unit.span, "not a unit freqstudy knows")
            .help(help)
    }
}
