//! `tune` on tiny tunes: check arbitrary text, then search every tune whose evaluations ×
//! work of a run fit the budget, with a small evaluation budget, and make its table and CSV
//! in memory.
#![no_main]

mod common;

use common::{MAX_WORK, assert_finite_trace, checked, work};
use freqstudy::optimize::Settings;
use freqstudy::report;
use freqstudy::results::tune::no_optimum;
use freqstudy::study::tune;
use libfuzzer_sys::fuzz_target;

/// The search of `tune` with a budget of a dozen evaluations: a 3-point grid, one start.
fn settings() -> Settings {
    Settings { grid_points: 3, starts: 1, max_evaluations: 12, ..tune::settings() }
}

fuzz_target!(|data: &[u8]| {
    let Some((ir, _)) = checked(data) else { return };
    let settings = settings();
    // Each case: the search, then the start and the optimum evaluated and run again.
    let runs = (settings.max_evaluations + 4) as f64;
    let chosen: Vec<usize> = (0..ir.tunes.len()).filter(|&i| ir.tunes[i].in_root).collect();
    let tune_work = |i: usize| {
        let (t, study) = (&ir.tunes[i], &ir.studies[ir.tunes[i].study]);
        t.cases.iter().map(|&c| runs * work(study, &study.cases[c])).sum::<f64>()
    };
    if chosen.iter().map(|&i| tune_work(i)).sum::<f64>() > MAX_WORK {
        return;
    }
    for i in chosen {
        let t = &ir.tunes[i];
        let results = tune::run_tune(&ir, i, &settings, &|_| {});
        assert_eq!(results.iter().map(|r| r.case).collect::<Vec<_>>(), t.cases, "the cases tuned are not the tune's");
        for r in &results {
            let o = &r.optimum;
            assert!(o.evaluations <= settings.max_evaluations, "{} evaluations past the budget", o.evaluations);
            assert_eq!(o.history.len(), o.evaluations);
            if !o.x.is_empty() {
                assert_eq!(o.x.len(), t.vars.len());
                for (x, v) in o.x.iter().zip(&t.vars) {
                    assert!(
                        *x >= v.values[0] && *x <= v.values[1],
                        "the optimum {x} is outside [{}, {}]",
                        v.values[0],
                        v.values[1]
                    );
                }
            }
            // No optimum is a value with its reason, never a silent +∞.
            assert_eq!(o.value.is_finite(), no_optimum(t, r).is_none());
            for (k, resp) in [&r.responses.0, &r.responses.1].into_iter().enumerate() {
                if let Some(out) = resp {
                    assert_finite_trace(
                        &out.trace,
                        if k == 0 { "the start's response" } else { "the optimum's response" },
                    );
                }
            }
        }
        // What `tune` prints and writes, without the files.
        let _ = report::tune::tune_table(&ir, i, &results);
        let _ = report::tune::tune_csv(&ir, i, &results);
    }
});
