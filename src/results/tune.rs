//! The result of a `tune` block (`study::tune` computes it, `report::tune` writes it).

use crate::ir::{NamedMetric, Tune};
use crate::optimize::Optimum;
use crate::solver::Outcome;

/// The tuning of one case.
#[derive(Debug, Clone)]
pub struct TunedCase {
    /// Index into the study's cases.
    pub case: usize,
    /// The case's own values of the varied parameters (the start point).
    pub start: Vec<f64>,
    /// Objective and constraint values at the start point.
    pub start_values: Vec<f64>,
    /// The search's result.
    pub optimum: Optimum,
    /// Objective and constraint values at the optimum.
    pub optimum_values: Vec<f64>,
    /// Responses at the start point and at the optimum (None when a run failed).
    pub responses: (Option<Outcome>, Option<Outcome>),
}

/// The objective and constraints of a tune, in that order.
pub fn tune_metrics(t: &Tune) -> Vec<NamedMetric> {
    std::iter::once(t.objective.clone()).chain(t.constraints.iter().map(|c| c.metric.clone())).collect()
}

/// Why a tuned case has no optimum, or `None` when its search found a feasible point: the
/// search ends on +∞ only when no point it evaluated met every constraint (or gave a value of
/// the objective). Names each constraint the reported point breaks.
pub fn no_optimum(t: &Tune, r: &TunedCase) -> Option<String> {
    if r.optimum.value.is_finite() {
        return None;
    }
    let broken: Vec<String> = t
        .constraints
        .iter()
        .zip(r.optimum_values.iter().skip(1))
        .filter(|(c, v)| !c.holds(**v))
        .map(|(c, v)| format!("{} {} {} (it is {v:.6} there)", c.metric.label, c.relation(), c.bound))
        .collect();
    let evaluations = r.optimum.evaluations;
    Some(if broken.is_empty() {
        format!("none of the {evaluations} points evaluated gave a value of {}", t.objective.label)
    } else {
        format!(
            "none of the {evaluations} points evaluated meets every constraint; at the point reported: {}",
            broken.join(", ")
        )
    })
}
