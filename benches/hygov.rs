//! Benchmarks of the spine (docs/performance.md): one fig13 case, and the whole table6 file,
//! integration only (parsing and checking happen once, outside the timed loop). One thread.

use freqstudy::ir::Ir;
use freqstudy::study;
use std::path::Path;

fn main() {
    divan::main();
}

fn load(path: &str) -> Ir {
    let c = study::check(Path::new(path));
    c.ir.unwrap_or_else(|| panic!("{path} does not check"))
}

/// One case of fig13 (r 0.85, Tr 1.1 s): 40 s at 10 ms, two limit crossings.
#[divan::bench]
fn fig13_one_case(b: divan::Bencher) {
    let ir = load("scenarios/hygov/fig13.study");
    let st = &ir.studies[0];
    let case = &st.cases[0];
    b.bench(|| study::run_case(st, divan::black_box(case)).map_or(0, |o| o.trace.len()));
}

/// All 22 cases of table6, one after the other on one core.
#[divan::bench]
fn table6_all_cases(b: divan::Bencher) {
    let ir = load("scenarios/hygov/table6.study");
    let st = &ir.studies[0];
    b.bench(|| {
        st.cases.iter().map(|c| study::run_case(st, divan::black_box(c)).map_or(0, |o| o.trace.len())).sum::<usize>()
    });
}

/// The front end alone: parse, lower and initialise fig13 (the part `check` does).
#[divan::bench]
fn fig13_check(b: divan::Bencher) {
    b.bench(|| study::check(divan::black_box(Path::new("scenarios/hygov/fig13.study"))).diags.len());
}

/// Fig. 9's locus: 99 × 146 = 14 454 eigen-analyses on rayon's pool (both cores).
#[divan::bench(sample_count = 20)]
fn fig9_locus(b: divan::Bencher) {
    let ir = load("scenarios/linear/fig9.study");
    b.bench(|| study::sweep::run_sweep(divan::black_box(&ir), 0, &|_| {}).values.len());
}

/// One eigen-analysis of the linear unit: compile, linearise, eigenvalues.
#[divan::bench]
fn linear_unit_eigenvalues(b: divan::Bencher) {
    let ir = load("scenarios/linear/table4.study");
    let st = &ir.studies[0];
    b.bench(|| study::eig_case(st, divan::black_box(6)).map_or(0, |e| e.modes.len()));
}
