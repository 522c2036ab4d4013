//! Checking a study's `expect` statements against the metrics of a run (docs/language.md,
//! "expect"). The metrics are those of `summary.csv` (docs/metrics.md), from the same traces.

use super::frequency::Measured;
use super::metrics::{Frame, case_metric, trace_metric};
use super::{Operation, StudyRun};
use crate::compile::Disturbance;
use crate::ir::{Case, Expect, ExpectTarget, Metric, NamedMetric, Study};
use crate::solver::Trace;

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

/// One side of an `expect` that names a case: the checked metric, or the metric of another
/// case it is compared with (`… of C`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Side {
    /// `expect CASE METRIC …`
    Left,
    /// `… METRIC of CASE`
    Right,
}

/// The metric and the case of one side of expect `k` (`None`: its right side is a number).
pub fn side(study: &Study, k: usize, side: Side) -> Option<(&NamedMetric, usize)> {
    let e = &study.expects[k];
    match (side, &e.rhs) {
        (Side::Left, _) => Some((&e.metric, e.case)),
        (Side::Right, ExpectTarget::Metric { metric, case }) => Some((metric, *case)),
        (Side::Right, ExpectTarget::Value(_)) => None,
    }
}

/// Checks every `expect` of the study against the run's traces, in the order written.
pub fn check(study: &Study, run: &StudyRun) -> Vec<Checked> {
    check_with(study, |k, s| side_value(study, run, k, s))
}

/// The value of one side of expect `k` in a run (`None`: its case was not run, or failed).
pub fn side_value(study: &Study, run: &StudyRun, k: usize, s: Side) -> Option<Measured> {
    side(study, k, s).and_then(|(m, case)| value(study, run, m, case))
}

/// Checks every `expect` of the study with the values `value(k, side)` gives (`None`: the case
/// was not run or failed), in the order written: [`check`] reads them from a run, `merge` from
/// the values its shards kept.
pub fn check_with(study: &Study, value: impl Fn(usize, Side) -> Option<Measured>) -> Vec<Checked> {
    study
        .expects
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let target = match &e.rhs {
                ExpectTarget::Value(v) => Some(Ok(*v)),
                ExpectTarget::Metric { .. } => value(k, Side::Right),
            };
            let Some((value, target)) = value(k, Side::Left).zip(target) else {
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
    of_run(study, &study.cases[case], &out.trace, d, &cr.operations, &m.metric)
}

/// A metric of a run of `case` (a case of `study`, or a sweep's variant of one): what an
/// `expect` checks and a sweep point computes, from the trace, the first event's disturbance
/// and what the protections did. `None` for the eigenvalue metrics, which are not of a run
/// (the lowering keeps them out of `expect`).
pub fn of_run(
    study: &Study,
    case: &Case,
    trace: &Trace,
    d: &Disturbance,
    operations: &[Operation],
    m: &Metric,
) -> Option<Measured> {
    match *m {
        Metric::Trace { kind, channel } => {
            let frame = Frame::new(case, &study.channels[channel], d);
            Some(trace_metric(kind, &trace.t, &trace.column(channel), &frame))
        }
        Metric::Case(c) => Some(case_metric(c, d, operations)),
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
