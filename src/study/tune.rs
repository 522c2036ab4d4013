//! `tune` blocks: for every case of the target, the parameter values within bounds that
//! minimise the objective subject to the constraints (a coarse grid, then a local search;
//! `crate::optimize`). Deterministic: the same input gives the same optimum, evaluation count
//! and history on any number of threads.

use super::evaluate::{evaluate, variant};
use super::shard::Shard;
use crate::ir::{Ir, ParamTarget, Tune};
use crate::optimize::{self, Settings};
use crate::results::tune::{TunedCase, tune_metrics};
use rayon::prelude::*;

/// Search settings for governor tuning: the optimiser's defaults, with tolerances suited to
/// governor parameters — 1e-4 of each parameter's range (0.1 ms on a 1 s range of a reset
/// time), a microsecond on a settling time — and a budget of 800 simulations per case.
pub fn settings() -> Settings {
    Settings { x_tol: 1e-4, f_tol: 1e-6, max_evaluations: 800, ..Settings::default() }
}

/// The objective with the constraints applied: +∞ where a constraint is violated or a value
/// cannot be computed.
pub fn penalised(t: &Tune, values: &[f64]) -> f64 {
    let feasible = t.constraints.iter().zip(&values[1..]).all(|(c, v)| c.holds(*v));
    if feasible && values[0].is_finite() { values[0] } else { f64::INFINITY }
}

/// Runs tune `index` of `ir`; `progress(n)` is called per evaluation.
pub fn run_tune(ir: &Ir, index: usize, settings: &Settings, progress: &(dyn Fn(usize) + Sync)) -> Vec<TunedCase> {
    run_tune_part(ir, index, settings, None, progress)
}

/// [`run_tune`] on a shard's slice of the tune's cases (all of them for `None`).
pub fn run_tune_part(
    ir: &Ir,
    index: usize,
    settings: &Settings,
    shard: Option<Shard>,
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<TunedCase> {
    let t = &ir.tunes[index];
    let cases = shard.map_or(&t.cases[..], |s| &t.cases[s.range(t.cases.len())]);
    let study = &ir.studies[t.study];
    let targets: Vec<&ParamTarget> = t.vars.iter().map(|v| &v.target).collect();
    let bounds: Vec<(f64, f64)> = t.vars.iter().map(|v| (v.values[0], v.values[1])).collect();
    let wanted = tune_metrics(t);
    // Cases are independent searches: run them side by side, results in case order.
    cases
        .par_iter()
        .map(|&ci| {
            let case = &study.cases[ci];
            let f = |x: &[f64]| {
                progress(1);
                penalised(t, &evaluate(study, &variant(case, &targets, x), &wanted).0)
            };
            let optimum = optimize::minimize(f, &bounds, settings);
            let start = start_values(case, &targets);
            let at = |x: &[f64]| evaluate(study, &variant(case, &targets, x), &wanted).0;
            let response = |x: &[f64]| super::run_case(study, &variant(case, &targets, x)).ok();
            TunedCase {
                case: ci,
                start_values: at(&start),
                optimum_values: at(&optimum.x),
                responses: (response(&start), response(&optimum.x)),
                start,
                optimum,
            }
        })
        .collect()
}

/// The case's values of the varied parameters.
fn start_values(case: &crate::ir::Case, targets: &[&ParamTarget]) -> Vec<f64> {
    targets.iter().map(|t| case.varied_value(t).unwrap_or(f64::NAN)).collect()
}
