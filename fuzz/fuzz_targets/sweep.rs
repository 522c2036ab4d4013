//! `sweep` on tiny sweeps: check arbitrary text, then evaluate every sweep whose points ×
//! work of a run fit the budget, and make its CSV and plots in memory.
#![no_main]

mod common;

use common::{MAX_WORK, checked, work};
use freqstudy::report;
use freqstudy::study::sweep;
use libfuzzer_sys::fuzz_target;

/// Most points of one sweep.
const MAX_POINTS: usize = 16;

fuzz_target!(|data: &[u8]| {
    let Some((ir, _)) = checked(data) else { return };
    let points = |i: usize| ir.sweeps[i].vars.iter().map(|v| v.values.len()).product::<usize>();
    let chosen: Vec<usize> = (0..ir.sweeps.len()).filter(|&i| ir.sweeps[i].in_root).collect();
    let run = |i: usize| {
        let s = &ir.sweeps[i];
        let study = &ir.studies[s.study];
        work(study, &study.cases[s.case])
    };
    let total: f64 = chosen.iter().map(|&i| points(i) as f64 * run(i)).sum();
    if total > MAX_WORK || chosen.iter().any(|&i| points(i) > MAX_POINTS) {
        return;
    }
    for i in chosen {
        let s = &ir.sweeps[i];
        let r = sweep::run_sweep(&ir, i, &|_| {});
        assert_eq!(r.points, sweep::grid(s), "the points are not the sweep's grid");
        assert_eq!(r.values.len(), r.points.len(), "a point without values");
        assert!(r.values.iter().all(|v| v.len() == s.metrics.len()), "a point without every metric");
        let (failed, why) = &r.failed;
        assert!(*failed <= r.points.len());
        assert_eq!(*failed > 0, why.as_deref().is_some_and(|w| !w.is_empty()), "a failed point without a reason");
        // What `sweep` writes, without the files (the plots from the values as written).
        let _ = report::sweep::sweep_csv(s, &r);
        let written = freqstudy::results::sweep::SweepResult {
            values: r
                .values
                .iter()
                .map(|v| v.iter().map(|&x| report::csv_out::value_as_written(x)).collect())
                .collect(),
            ..r.clone()
        };
        for p in &s.plots {
            let _ = report::sweep::render(s, p, &written);
        }
    }
});
