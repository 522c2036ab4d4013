//! Checking a study's `expect` statements against the metrics of a run (docs/language.md,
//! "expect"). The metrics are those of `summary.csv` (docs/metrics.md), from the same traces.

use super::StudyRun;
use super::frequency::Measured;
use super::metrics::{Frame, case_metric, trace_metric};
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
    /// It does not hold, and the statement says so (`known "why"`): reported, not failed.
    Known,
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
    /// Why the value or the target is not available (NaN), when one is not.
    pub note: Option<String>,
}

/// Checks every `expect` of the study against the run's traces, in the order written.
pub fn check(study: &Study, run: &StudyRun) -> Vec<Checked> {
    study
        .expects
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let target = match &e.rhs {
                ExpectTarget::Value(v) => Some(Ok(*v)),
                ExpectTarget::Metric { metric: m, case } => value(study, run, m, *case),
            };
            let Some((value, target)) = value(study, run, &e.metric, e.case).zip(target) else {
                let (value, target) = (f64::NAN, f64::NAN);
                return Checked { expect: k, value, target, verdict: Verdict::NotEvaluated, note: None };
            };
            let note = match (&value, &target) {
                (Err(why), _) => Some(format!("not available: {why}")),
                (_, Err(why)) => Some(format!("target not available: {why}")),
                _ => None,
            };
            let (value, target) = (value.unwrap_or(f64::NAN), target.unwrap_or(f64::NAN));
            Checked { expect: k, value, target, verdict: verdict(e, value, target), note }
        })
        .collect()
}

/// A metric of a case that ran (`None`: it did not, or was not selected).
fn value(study: &Study, run: &StudyRun, m: &NamedMetric, case: usize) -> Option<Measured> {
    let cr = run.cases.iter().find(|c| c.case == case)?;
    let out = cr.result.as_ref().ok()?;
    let d = cr.disturbance.as_ref()?;
    match m.metric {
        Metric::Trace { kind, channel } => {
            let frame = Frame::new(&study.cases[case], &study.channels[channel], d);
            Some(trace_metric(kind, &out.trace.t, &out.trace.column(channel), &frame))
        }
        Metric::Case(c) => Some(case_metric(c, d, &cr.operations)),
        // The lowering keeps eigenvalue metrics out of `expect`.
        Metric::MinDamping | Metric::MaxReal | Metric::LeastDampedFrequency => None,
    }
}

fn verdict(e: &Expect, value: f64, target: f64) -> Verdict {
    match (e.relation.holds(value, target, e.within.unwrap_or(0.0)), &e.known) {
        (true, _) => Verdict::Pass,
        (false, None) => Verdict::Fail,
        (false, Some(_)) => Verdict::Known,
    }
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
