//! The Newton matrix's LU is analysed for the Jacobian entries seen nonzero (docs/solver.md,
//! "The pattern the factors are analysed for"). ESST1A's regulator starts inside its limits
//! and meets them after the fault: entries never seen before turn nonzero mid-run, the set
//! widens and the factors are analysed again; the run goes on without a halving, and its trace
//! is the one `tests/validation.rs` compares with PSS/E's.

use freqstudy::{compile, solver, study};
use std::path::Path;

fn integrate(file: &str) -> solver::Outcome {
    let text = std::fs::read_to_string(file).expect("scenario");
    let (dir, name) = (Path::new(file).parent().expect("a directory"), Path::new(file).file_name().expect("a name"));
    let ir = study::check_str(&name.to_string_lossy(), &text, dir).ir.unwrap_or_else(|| panic!("{file} checks"));
    let st = &ir.studies[0];
    let mut compiled = compile::compile(st, &st.cases[0]).expect("compiles");
    solver::simulate(&mut compiled.dae, &compiled.z0, &compiled.schedule, &compiled.channels, compiled.options)
        .unwrap_or_else(|f| panic!("{file} runs: {f:?}"))
}

#[test]
fn an_entry_that_turns_nonzero_mid_run_widens_the_analysed_pattern() {
    let out = integrate("scenarios/validation/psse_esst1a.study");
    let s = &out.stats;
    assert!(s.analyses >= 1, "the limits add entries after the start: {s:?}");
    assert_eq!(s.halvings, 0, "{s:?}");
    let per_step = s.iterations as f64 / s.steps as f64;
    assert!(per_step < 3.0, "the widened factors keep Newton converging: {per_step} iterations a step");
}

#[test]
fn a_run_that_meets_no_new_entry_analyses_only_at_the_start() {
    let out = integrate("scenarios/examples/island_4bus.study");
    assert_eq!(out.stats.analyses, 0, "{:?}", out.stats);
}
