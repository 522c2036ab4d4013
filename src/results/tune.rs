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
