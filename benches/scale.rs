//! The scale curve (docs/performance.md, "Scale"): synthetic grids of 10, 100 and 1 000 buses
//! (`freqstudy generate grid`, seed 1), the loss of the largest unit but the slack at 1 s,
//! 20 s at 10 ms; compile (power flow, initialisation) and integration, the grid generated
//! and checked outside the timed loop. One thread. `tools/scale.sh` times the whole `run`
//! command up to 10 000 buses and fits the exponent.

use freqstudy::generate::{GridOptions, grid};
use freqstudy::study;
use std::path::Path;

fn main() {
    divan::main();
}

#[divan::bench(args = [10, 100, 1000], sample_count = 3, sample_size = 1)]
fn generator_trip(b: divan::Bencher, buses: usize) {
    let g = grid(&GridOptions { buses, seed: 1 }).unwrap_or_else(|e| panic!("{buses} buses: {e}"));
    let c = study::check_str("generated.study", &g.text, Path::new("."));
    let ir = c.ir.unwrap_or_else(|| panic!("the {buses}-bus grid does not check"));
    let st = &ir.studies[0];
    let case = &st.cases[0];
    b.bench(|| study::run_case(st, divan::black_box(case)).map_or(0, |o| o.trace.len()));
}
