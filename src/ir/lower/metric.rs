//! Metrics as written in `expect`, `compute`, `minimize` and `subject_to`, resolved against a
//! study's recorded channels (docs/language.md, "Metrics"; definitions in docs/metrics.md), and
//! the unit each is reported in.

use super::{Bound, Diag, Dim, Lowerer, Metric, NamedMetric, ParamSpec, Study, TraceMetric, ast, unknown_help};
use crate::ir::{COI, CaseMetric, ChannelKind, ROCOF_WINDOW_S, SETTLING_BAND};

/// Metrics of the whole system at the initial operating point (sweeps and tunes).
const SYSTEM: &[(&str, Metric)] = &[
    ("min_damping", Metric::MinDamping),
    ("max_real", Metric::MaxReal),
    ("least_damped_frequency", Metric::LeastDampedFrequency),
];

/// Metrics of a recorded channel. `rocof`'s window and `settling_time`'s band are the defaults
/// until one is written.
const TRACE: &[(&str, TraceMetric)] = &[
    ("nadir", TraceMetric::Nadir),
    ("zenith", TraceMetric::Zenith),
    ("final", TraceMetric::Final),
    ("overshoot", TraceMetric::Overshoot),
    ("relative_overshoot", TraceMetric::RelativeOvershoot),
    ("settling_time", TraceMetric::SettlingTime { band: SETTLING_BAND }),
    ("itae", TraceMetric::Itae),
    ("rocof", TraceMetric::Rocof { window: ROCOF_WINDOW_S }),
    ("value_a", TraceMetric::ValueA),
    ("point_c", TraceMetric::PointC),
    ("t_point_c", TraceMetric::TimePointC),
    ("value_b", TraceMetric::ValueB),
    ("frequency_response", TraceMetric::FrequencyResponse),
];

/// Every metric name, for "did you mean" and the list in the help.
fn all_names() -> Vec<&'static str> {
    let case = CaseMetric::ALL.iter().map(|c| c.name());
    SYSTEM.iter().map(|m| m.0).chain(TRACE.iter().map(|m| m.0)).chain(case).collect()
}

/// A frequency channel: what the rate of change and the BAL-003 quantities are defined for.
pub(super) fn is_frequency(kind: ChannelKind) -> bool {
    matches!(kind, ChannelKind::Frequency | ChannelKind::CoiFrequency | ChannelKind::Speed)
}

/// A window in milliseconds as a label shows it (`500`, `62.5`).
fn milliseconds(window: f64) -> String {
    let s = format!("{:.6}", window * 1e3);
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A fraction in per cent as a label shows it (`5`, `2.5`).
fn percent(band: f64) -> String {
    let s = format!("{:.6}", band * 1e2);
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

impl Lowerer {
    /// Resolves a metric against a study's recorded channels.
    pub(super) fn metric(&mut self, m: &ast::MetricRef, st: &Study) -> Option<NamedMetric> {
        let name = m.name.node.as_str();
        if let Some((_, metric)) = SYSTEM.iter().find(|s| s.0 == name) {
            let why = "eigenvalue metrics (min_damping, max_real, least_damped_frequency) are of the whole system";
            return self.without_channel(m, metric.clone(), why);
        }
        if let Some(c) = CaseMetric::ALL.iter().find(|c| c.name() == name) {
            return self.without_channel(m, Metric::Case(*c), "it is a number of the whole case");
        }
        let Some(&(_, kind)) = TRACE.iter().find(|t| t.0 == name) else {
            self.unknown_metric(m);
            return None;
        };
        let Some(c) = &m.channel else {
            self.err(
                Diag::error("freqstudy::wrong_arguments", format!("`{name}` needs a channel"))
                    .label(m.span, "of which channel?")
                    .help(format!("write `{name}(speed(UNIT))`")),
            );
            return None;
        };
        let written = format!("{}({})", c.kind.node, c.target.node);
        let channel = self.recorded(c, &written, st)?;
        let kind = self.argument(kind, m)?;
        if kind.of_frequency() && !is_frequency(st.channels[channel].kind) {
            self.err(
                Diag::error("freqstudy::wrong_arguments", format!("`{name}` is a metric of a frequency channel"))
                    .label(c.span, "not a frequency")
                    .help(format!("use it on `frequency(BUS)`, `frequency({COI})` or `speed(UNIT)`")),
            );
            return None;
        }
        let label = match kind {
            TraceMetric::Rocof { window } => format!("{name}({written}, {} ms)", milliseconds(window)),
            TraceMetric::SettlingTime { band } if band != SETTLING_BAND => {
                format!("{name}({written}, {} %)", percent(band))
            }
            _ => format!("{name}({written})"),
        };
        Some(NamedMetric { label, metric: Metric::Trace { kind, channel } })
    }

    /// A metric that takes no channel.
    fn without_channel(&mut self, m: &ast::MetricRef, metric: Metric, why: &str) -> Option<NamedMetric> {
        if let Some(c) = &m.channel {
            self.err(
                Diag::error("freqstudy::wrong_arguments", format!("`{}` takes no channel", m.name.node))
                    .label(c.span, "remove this")
                    .help(why.to_string()),
            );
            return None;
        }
        Some(NamedMetric { label: m.name.node.clone(), metric })
    }

    /// The index of a recorded channel, or the error that it is not recorded.
    fn recorded(&mut self, c: &ast::ChannelRef, written: &str, st: &Study) -> Option<usize> {
        if let Some(j) = st.channels.iter().position(|ch| ch.name == written) {
            return Some(j);
        }
        let help = unknown_help(
            written,
            st.channels.iter().map(|c| c.name.as_str()),
            format!("metrics use channels the study `{}` records; add it to its `record`", st.name),
        );
        self.err(
            Diag::error("freqstudy::unknown_name", format!("`{written}` is not recorded by study `{}`", st.name))
                .label(c.span, "not a recorded channel")
                .help(help),
        );
        None
    }

    /// The metric with the quantity written after its channel: `rocof`'s window or
    /// `settling_time`'s band, which no other metric takes.
    fn argument(&mut self, kind: TraceMetric, m: &ast::MetricRef) -> Option<TraceMetric> {
        let Some(q) = &m.argument else { return Some(kind) };
        match kind {
            TraceMetric::Rocof { .. } => self.window(q),
            TraceMetric::SettlingTime { .. } => self.band(q),
            _ => {
                self.err(
                    Diag::error("freqstudy::wrong_arguments", format!("`{}` takes a channel only", m.name.node))
                        .label(q.span, "remove this")
                        .help("a second argument is `rocof`'s window (`500 ms`) or `settling_time`'s band (`5 %`)"),
                );
                None
            }
        }
    }

    /// `rocof`'s window, a time longer than zero.
    fn window(&mut self, q: &ast::Quantity) -> Option<TraceMetric> {
        let spec =
            ParamSpec { name: "the window", aliases: &[], dim: Dim::Time, bound: Bound::Any, meaning: "RoCoF window" };
        let window = self.value(q, &spec, None, "rocof")?.v;
        if window <= 0.0 {
            self.err(
                Diag::error("freqstudy::out_of_range", "a RoCoF window is longer than zero")
                    .label(q.span, "no time to average over")
                    .help("write the time the rate is averaged over, e.g. `rocof(frequency(B1), 500 ms)`"),
            );
            return None;
        }
        Some(TraceMetric::Rocof { window })
    }

    /// `settling_time`'s band, a fraction of the peak deviation strictly between 0 and 1.
    fn band(&mut self, q: &ast::Quantity) -> Option<TraceMetric> {
        let spec = ParamSpec {
            name: "the band",
            aliases: &[],
            dim: Dim::PerUnit,
            bound: Bound::Any,
            meaning: "settling band, a fraction of the peak deviation",
        };
        let band = self.value(q, &spec, None, "settling_time")?.v;
        if !(band > 0.0 && band < 1.0) {
            self.err(
                Diag::error("freqstudy::out_of_range", "a settling band lies between 0 and 100 % of the peak deviation")
                    .label(q.span, "not a band inside the peak deviation")
                    .help("write the band's half-width as a fraction of the peak deviation, e.g. `settling_time(speed(G), 5 %)`"),
            );
            return None;
        }
        Some(TraceMetric::SettlingTime { band })
    }

    fn unknown_metric(&mut self, m: &ast::MetricRef) {
        let all = all_names();
        let help = unknown_help(&m.name.node, all.iter().copied(), format!("metrics: {}", all.join(", ")));
        self.err(
            Diag::error("freqstudy::unknown_name", format!("unknown metric `{}`", m.name.node))
                .label(m.name.span, "no such metric")
                .help(help),
        );
    }
}

/// The unit family of a metric and the factor from that family's internal unit to the unit
/// the metric is reported in (angles are recorded in degrees).
pub(super) fn metric_dim(m: &Metric, st: &Study) -> (Dim, f64) {
    match m {
        Metric::MinDamping => (Dim::PerUnit, 1.0),
        Metric::MaxReal => (Dim::InverseTime, 1.0),
        Metric::LeastDampedFrequency => (Dim::Frequency, 1.0),
        Metric::Case(c) => (c.dim(), 1.0),
        Metric::Trace { kind, channel } => {
            let ch = st.channels[*channel].kind;
            match kind {
                TraceMetric::SettlingTime { .. } | TraceMetric::TimePointC => (Dim::Time, 1.0),
                TraceMetric::RelativeOvershoot | TraceMetric::Itae => (Dim::PerUnit, 1.0),
                TraceMetric::FrequencyResponse => (Dim::FrequencyResponse, 1.0),
                // A speed deviation changes in pu/s, a frequency in Hz/s.
                TraceMetric::Rocof { .. } if ch == ChannelKind::Speed => (Dim::Rate, 1.0),
                TraceMetric::Rocof { .. } => (Dim::FrequencyRate, 1.0),
                _ => channel_dim(ch),
            }
        }
    }
}

/// The unit family of a channel's samples and the factor from that family's internal unit to
/// the recorded one (angles are recorded in degrees).
pub(super) fn channel_dim(kind: ChannelKind) -> (Dim, f64) {
    match kind {
        ChannelKind::Frequency | ChannelKind::CoiFrequency => (Dim::Frequency, 1.0),
        ChannelKind::Angle | ChannelKind::BusAngle => (Dim::Angle, 180.0 / std::f64::consts::PI),
        ChannelKind::MotorP => (Dim::Power, 1.0),
        ChannelKind::MotorQ => (Dim::ReactivePower, 1.0),
        _ => (Dim::PerUnit, 1.0),
    }
}
