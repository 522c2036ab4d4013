//! Checking a study's `expect` statements against the metrics of a run (docs/language.md,
//! "expect"). The metrics are those of `summary.csv` (docs/metrics.md), from the same traces.

use super::metrics::trace_metric;
use super::{StudyRun, disturbance_time};
use crate::ir::{Expect, ExpectTarget, Metric, NamedMetric, Study};

/// How an `expect` came out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// It holds.
    Pass,
    /// It does not (a metric that cannot be computed — NaN, e.g. not settled — fails too).
    Fail,
    /// A case it needs was not run (`--case`), or failed to simulate.
    NotEvaluated,
}

/// One checked `expect` (one per case a pattern matched).
#[derive(Debug, Clone)]
pub struct Checked {
    /// Index into the study's expects.
    pub expect: usize,
    /// The metric's value.
    pub value: f64,
    /// What it was compared with.
    pub target: f64,
    /// The outcome.
    pub verdict: Verdict,
}

/// Checks every `expect` of the study against the run's traces, in the order written.
pub fn check(study: &Study, run: &StudyRun) -> Vec<Checked> {
    let metric = |m: &NamedMetric, case: usize| -> Option<f64> {
        let Metric::Trace { kind, channel } = m.metric else { return None };
        let cr = run.cases.iter().find(|c| c.case == case)?;
        let out = cr.result.as_ref().ok()?;
        let td = disturbance_time(&study.cases[case]);
        Some(trace_metric(kind, &out.trace.t, &out.trace.column(channel), td))
    };
    study
        .expects
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let target = match &e.rhs {
                ExpectTarget::Value(v) => Some(*v),
                ExpectTarget::Metric { metric: m, case } => metric(m, *case),
            };
            match (metric(&e.metric, e.case), target) {
                (Some(value), Some(target)) => Checked { expect: k, value, target, verdict: verdict(e, value, target) },
                _ => Checked { expect: k, value: f64::NAN, target: f64::NAN, verdict: Verdict::NotEvaluated },
            }
        })
        .collect()
}

fn verdict(e: &Expect, value: f64, target: f64) -> Verdict {
    if e.relation.holds(value, target, e.within.unwrap_or(0.0)) { Verdict::Pass } else { Verdict::Fail }
}

#[cfg(test)]
mod tests {
    use crate::ir::Relation;

    #[test]
    fn relations_hold_as_written_and_nan_never_holds() {
        assert!(Relation::Less.holds(1.0, 2.0, 0.0) && !Relation::Less.holds(2.0, 2.0, 0.0));
        assert!(Relation::LessEq.holds(2.0, 2.0, 0.0) && !Relation::LessEq.holds(2.1, 2.0, 0.0));
        assert!(Relation::Greater.holds(3.0, 2.0, 0.0) && !Relation::GreaterEq.holds(1.9, 2.0, 0.0));
        assert!(Relation::Equal.holds(2.05, 2.0, 0.1) && !Relation::Equal.holds(2.2, 2.0, 0.1));
        for r in [Relation::Less, Relation::LessEq, Relation::Greater, Relation::GreaterEq, Relation::Equal] {
            assert!(!r.holds(f64::NAN, 1.0, 1.0), "{r:?} with NaN");
        }
    }
}
