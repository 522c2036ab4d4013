//! The result of a `sweep` block (`study::sweep` computes it, `report::sweep` writes it).

/// The result of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResult {
    /// Index into the IR's sweeps.
    pub sweep: usize,
    /// Parameter values of each point, in grid order (first parameter outermost).
    pub points: Vec<Vec<f64>>,
    /// Metric values of each point, in the sweep's metric order.
    pub values: Vec<Vec<f64>>,
    /// Points that could not be evaluated, with the reason of the first one.
    pub failed: (usize, Option<String>),
}
