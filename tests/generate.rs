//! `freqstudy generate grid`: the module a size and a seed give checks (every machine,
//! exciter and governor initialised from its power flow), its power flow solves with the
//! slack near its own share, it holds what its summary states, the same seed gives the same
//! bytes, and its study runs.

use freqstudy::generate::{BUSES_PER_UNIT, GridOptions, MIN_UNITS, grid};
use freqstudy::ir::Ir;
use freqstudy::study;
use std::path::Path;

fn generated(buses: usize, seed: u64) -> freqstudy::generate::Generated {
    grid(&GridOptions { buses, seed }).unwrap_or_else(|e| panic!("{buses} buses, seed {seed}: {e}"))
}

/// The IR of a generated module, checked as `freqstudy check` does (every case compiled).
fn checked(text: &str) -> Ir {
    let c = study::check_str("generated.study", text, Path::new("."));
    c.ir.unwrap_or_else(|| panic!("does not check:\n{}", freqstudy::diagnostic::render_all(&c.diags, &c.sources)))
}

fn units_for(buses: usize) -> usize {
    MIN_UNITS.max((buses + BUSES_PER_UNIT / 2) / BUSES_PER_UNIT)
}

#[test]
fn generated_grids_check_and_their_power_flow_solves() {
    for (buses, seed) in [(5, 1), (10, 1), (10, 2), (100, 1), (100, 7), (1000, 3)] {
        let g = generated(buses, seed);
        let ir = checked(&g.text);
        let units = units_for(buses);
        // The counts the summary states are the module's.
        assert_eq!(g.counts.buses, buses);
        assert_eq!(g.counts.units, units);
        assert_eq!(g.counts.loads, buses - units);
        assert_eq!(ir.network.buses.len(), buses);
        assert_eq!(ir.generators.len(), units);
        assert_eq!(ir.network.loads.len(), buses - units);
        assert_eq!(ir.network.branches.len(), g.counts.lines);
        assert!(g.counts.lines >= buses - 1, "a connected grid has at least n − 1 lines");
        assert!(g.summary.starts_with(&format!(
            "{buses} buses, {} lines, {} loads, {units} units",
            g.counts.lines,
            buses - units
        )));
        // Every unit has its machine, exciter and governor.
        assert!(ir.generators.iter().all(|g| g.machine.is_some() && g.exciter.is_some() && g.governor.is_some()));
        // The dispatch solves, and the slack ends where the module says it does.
        let flow = study::flow::solve_dispatch(&ir, 0).unwrap_or_else(|d| panic!("{buses}/{seed}: {}", d.message));
        let d = &ir.dispatches[0];
        let slack = d.slack[0];
        let written = d.setpoints.iter().find(|s| s.generator == slack).map_or(f64::NAN, |s| s.p);
        let base = ir.system.base_mva;
        assert!(
            (flow.gen_p[slack] - written).abs() * base <= 1.0,
            "{buses}/{seed}: the slack solves at {} MW, written {} MW",
            flow.gen_p[slack] * base,
            written * base
        );
        // Each unit keeps governor headroom: loaded to at most 90 % of its rating.
        for (k, unit) in ir.generators.iter().enumerate() {
            assert!(
                flow.gen_p[k] * base <= 0.9 * unit.rating_mva,
                "{}: {} MW of {} MVA",
                unit.name,
                flow.gen_p[k] * base,
                unit.rating_mva
            );
        }
        // The study trips a unit other than the slack at 1 s, 20 s at 10 ms.
        let st = &ir.studies[0];
        assert_eq!(st.name, "gen_trip");
        assert!(g.text.contains("at 1 s trip generator"));
        assert!(g.text.contains("simulate 20 s step 10 ms"));
        assert!(!g.text.contains(&format!("trip generator {}\n", ir.generators[slack].name)));
    }
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_another_seed_another_grid() {
    let a = generated(100, 42);
    let b = generated(100, 42);
    assert_eq!(a.text, b.text);
    let c = generated(100, 43);
    assert_ne!(a.text, c.text);
    assert!(a.text.contains("--buses 100 --seed 42"));
}

#[test]
fn sizes_out_of_range_are_refused() {
    for buses in [0, 4, 100_001] {
        let e = grid(&GridOptions { buses, seed: 1 }).expect_err("refused");
        assert!(e.contains("outside 5..=100000"), "{e}");
    }
}

#[test]
fn the_generator_trip_study_runs_and_the_governors_arrest_the_fall() {
    let g = generated(10, 1);
    let ir = checked(&g.text);
    let st = &ir.studies[0];
    let out = study::run_case(st, &st.cases[0]).unwrap_or_else(|e| panic!("the run failed: {e:?}"));
    let j = st.channels.iter().position(|c| c.name == "frequency(coi)").expect("recorded");
    let f = out.trace.column(j);
    let (first, last) = (f[0], f[f.len() - 1]);
    let nadir = f.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(*out.trace.t.last().expect("rows"), 20.0);
    // Whatever unit the channel's scale is in, the frequency falls after the trip and the
    // governors bring it back up from its nadir to a lower steady value.
    assert!(nadir < last && last < first, "start {first}, nadir {nadir}, end {last}");
}
