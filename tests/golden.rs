//! Golden-output tests: `freqstudy test` over the shipped scenarios against `tests/golden/`,
//! and the workflow a maintainer meets when a change moves a result.

mod common;

use common::freqstudy;

use std::path::Path;

#[test]
fn every_shipped_scenario_matches_its_golden_traces() {
    let r = freqstudy(&["test", "scenarios"]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&r.stderr));
    assert!(stdout.contains(": 0 failed"), "{stdout}");
}

#[test]
fn a_changed_number_fails_with_a_readable_report_and_bless_makes_it_pass() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenarios = dir.path().join("scenarios");
    std::fs::create_dir_all(&scenarios).expect("mkdir");
    for f in ["fig13.study", "chrf_g1.study"] {
        std::fs::copy(Path::new("scenarios/hygov").join(f), scenarios.join(f)).expect("copy");
    }
    let (s, g) = (scenarios.to_string_lossy().into_owned(), dir.path().join("golden").to_string_lossy().into_owned());
    let bless = freqstudy(&["test", &s, "--golden", &g, "--bless"]);
    assert!(bless.status.success(), "{}", String::from_utf8_lossy(&bless.stdout));
    assert!(freqstudy(&["test", &s, "--golden", &g]).status.success(), "fresh golden files pass");

    // The water starting time of the unit, 0.89 s → 0.90 s: a one-line change.
    let module = scenarios.join("chrf_g1.study");
    let text = std::fs::read_to_string(&module).expect("read");
    assert!(text.contains("Tw 0.89 s"));
    std::fs::write(&module, text.replace("Tw 0.89 s", "Tw 0.90 s")).expect("write");
    let r = freqstudy(&["test", &s, "--golden", &g]);
    let report = String::from_utf8_lossy(&r.stdout);
    assert_eq!(r.status.code(), Some(4), "{report}");
    let line = report
        .lines()
        .find(|l| l.contains("case rt085_tr11, channel speed(CHRF_G1)"))
        .expect("the speed of the optimum case");
    assert!(line.contains("leaves its golden trace at t = 1.") && line.contains("worst error"), "{line}");
    assert!(report.contains("fig13.study: FAILED"), "{report}");
    // The metric table of `freqstudy diff`: a longer water starting time deepens the nadir.
    let nadir = report
        .lines()
        .find(|l| l.contains("rt085_tr11") && l.contains("speed(CHRF_G1)") && l.contains(" nadir "))
        .expect("the nadir row of the optimum case");
    let cells: Vec<&str> = nadir.split_whitespace().collect();
    let (old, new): (f64, f64) = (cells[4].parse().expect("old"), cells[5].parse().expect("new"));
    assert!(new < old && old < -0.029 && cells[6].starts_with('-'), "{nadir}");
    // The new trace and an overlay per diverged channel, beside the golden file.
    let beside = Path::new(&g).join("fig13/fig13");
    for f in ["rt085_tr11.new.csv", "rt085_tr11.new.speed_CHRF_G1.svg", "rt085_tr11.new.pm_CHRF_G1.svg"] {
        assert!(beside.join(f).is_file(), "{f} beside the golden file:\n{report}");
    }
    let svg = std::fs::read_to_string(beside.join("rt085_tr11.new.speed_CHRF_G1.svg")).expect("overlay");
    // The old trace, dashed, is drawn as many short polylines.
    assert!(svg.contains("old (dashed) and new") && svg.matches("<polyline").count() > 50, "the old trace is dashed");

    let bless = freqstudy(&["test", &s, "--golden", &g, "--bless"]);
    assert!(bless.status.success());
    assert!(freqstudy(&["test", &s, "--golden", &g]).status.success(), "blessed again, it passes");
    assert!(!beside.join("rt085_tr11.new.csv").exists(), "blessing removes the review files");
}
