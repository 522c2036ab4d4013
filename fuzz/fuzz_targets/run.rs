//! `run` on tiny studies: check arbitrary text, then simulate every case of a study whose
//! work (steps × devices) fits the budget, and make what `run` writes, in memory.
#![no_main]

mod common;

use common::{MAX_WORK, assert_diagnostic, assert_finite_trace, checked, study_work};
use freqstudy::report;
use freqstudy::results::{CaseError, expect};
use freqstudy::study::{self, Selection};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((ir, sources)) = checked(data) else { return };
    let work: f64 = ir.studies.iter().filter(|s| s.in_root).map(study_work).sum();
    if work > MAX_WORK {
        return;
    }
    let runs = match study::run(&ir, &Selection::default(), &|_| {}) {
        Ok(r) => r,
        Err(d) => return assert_diagnostic(&d, &sources),
    };
    for r in &runs {
        let st = &ir.studies[r.study];
        assert_eq!(r.cases.len(), st.cases.len(), "a case left out of the run");
        for cr in &r.cases {
            let case = &st.cases[cr.case];
            match &cr.result {
                Ok(o) => assert_finite_trace(&o.trace, &format!("case `{}`", case.name)),
                Err(CaseError::Compile(d)) => assert_diagnostic(d, &sources),
                Err(CaseError::Solve(f, rep)) => assert_diagnostic(&study::failure_diag(st, case, f, rep), &sources),
            }
        }
        // What `run` writes and prints, without the files.
        let mut drawn = Vec::new();
        for cr in &r.cases {
            let Some(text) = report::trace_text(st, cr) else { continue };
            if cr.result.is_ok() {
                let data = text.split_once('\n').map_or("", |(_, rows)| rows);
                assert!(!data.contains("NaN") && !data.contains("inf"), "a non-finite value written in a trace");
            }
            drawn.extend(report::plot::drawn_case(st, cr, &text));
        }
        let _ = report::summary_text(st, r);
        let _ = report::log_csv(st, r);
        let _ = report::summary_table(st, r);
        let _ = report::solver_table(st, r);
        let checked = expect::check(st, r);
        let _ = report::expect::table(st, &checked, &sources);
        let _ = report::expect::csv(st, &checked, &sources);
        for p in &st.plots {
            let _ = report::plot::render(st, p, &drawn);
        }
    }
});
