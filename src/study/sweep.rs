//! `sweep` blocks: every point of a one- or two-parameter grid evaluated, in parallel.
//!
//! Points run on rayon's pool, each with its own compiled system (faer runs sequentially
//! inside), and come back in grid order, so the output is identical for any thread count.

use super::evaluate::{evaluate, variant};
use super::shard::Shard;
use crate::ir::{Ir, ParamTarget, Sweep};
use crate::results::sweep::SweepResult;
use rayon::prelude::*;

/// The grid of a sweep, first parameter outermost.
pub fn grid(s: &Sweep) -> Vec<Vec<f64>> {
    let mut points: Vec<Vec<f64>> = vec![Vec::new()];
    for v in &s.vars {
        points =
            points.into_iter().flat_map(|p| v.values.iter().map(move |x| [p.as_slice(), &[*x]].concat())).collect();
    }
    points
}

/// Runs sweep `index` of `ir`. `progress(n)` is called as points finish.
pub fn run_sweep(ir: &Ir, index: usize, progress: &(dyn Fn(usize) + Sync)) -> SweepResult {
    run_sweep_part(ir, index, None, progress)
}

/// [`run_sweep`] on a shard's slice of the grid (the whole grid for `None`).
pub fn run_sweep_part(ir: &Ir, index: usize, shard: Option<Shard>, progress: &(dyn Fn(usize) + Sync)) -> SweepResult {
    let s = &ir.sweeps[index];
    let study = &ir.studies[s.study];
    let case = &study.cases[s.case];
    let targets: Vec<&ParamTarget> = s.vars.iter().map(|v| &v.target).collect();
    let mut points = grid(s);
    if let Some(shard) = shard {
        points = points[shard.range(points.len())].to_vec();
    }
    let evaluated: Vec<(Vec<f64>, Option<String>)> = points
        .par_iter()
        .map(|p| {
            let r = evaluate(study, &variant(case, &targets, p), &s.metrics);
            progress(1);
            r
        })
        .collect();
    let failed = evaluated.iter().filter(|(_, why)| why.is_some()).count();
    let first = evaluated.iter().find_map(|(_, why)| why.clone());
    SweepResult {
        sweep: index,
        points,
        values: evaluated.into_iter().map(|(v, _)| v).collect(),
        failed: (failed, first),
    }
}
