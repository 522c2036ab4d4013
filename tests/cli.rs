//! The command line as users meet it: exit codes, what is written and what is not.

mod common;

use common::freqstudy;

use std::path::{Path, PathBuf};
use std::process::Command;

/// `freqstudy ARGS` started in the background from the crate's directory, its output dropped.
fn spawn_quiet(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_freqstudy"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("starts")
}

fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(files_under(&p));
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn bad_inputs() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad"))
        .expect("corpus")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "study"))
        .collect();
    v.sort();
    v
}

#[test]
fn bad_input_exits_non_zero_and_writes_nothing() {
    let out = tempfile::tempdir().expect("tempdir");
    for f in bad_inputs() {
        let f = f.to_string_lossy().into_owned();
        let check = freqstudy(&["check", &f]);
        assert_eq!(check.status.code(), Some(1), "check {f}");
        let stderr = String::from_utf8_lossy(&check.stderr);
        assert!(stderr.contains("freqstudy::"), "{f}: no diagnostic code in\n{stderr}");
        assert!(!stderr.contains("panicked"), "{f} panicked");
        let dir = out.path().to_string_lossy().into_owned();
        let run = freqstudy(&["run", &f, "-o", &dir]);
        assert_eq!(run.status.code(), Some(1), "run {f}");
        assert!(files_under(out.path()).is_empty(), "{f} wrote {:?}", files_under(out.path()));
    }
}

#[test]
fn every_shipped_scenario_checks() {
    for dir in ["scenarios/hygov", "scenarios/linear", "scenarios/validation", "scenarios/validation/psse"] {
        for e in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(dir)).expect("scenarios").flatten() {
            let path = e.path();
            if path.extension().is_none_or(|x| x != "study") {
                continue;
            }
            let p = path.to_string_lossy().into_owned();
            let c = freqstudy(&["check", &p]);
            assert!(c.status.success(), "{p}:\n{}", String::from_utf8_lossy(&c.stderr));
        }
    }
}

#[test]
fn check_summary_counts_every_element_of_the_island_and_prints_them_aligned() {
    use freqstudy::ir::inventory::{ByModel, inventory};
    let file = "scenarios/examples/island_4bus.study";
    let ir = freqstudy::study::check(Path::new(file)).ir.expect("the example checks");
    let inv = inventory(&ir);
    assert_eq!((inv.buses, inv.buses_by_kv.clone()), (4, vec![(60.0, 1), (6.3, 2), (6.0, 1)]));
    assert_eq!((inv.lines, inv.transformers, inv.shunts, inv.loads), (0, 3, 0, 1));
    assert_eq!(inv.generators, 4);
    assert_eq!(inv.machines, ByModel { models: vec![("genrou", 3), ("constant_power", 1)], none: 0 });
    assert_eq!(inv.governors, ByModel { models: vec![("degov1", 2), ("hygov", 1)], none: 1 });
    assert_eq!(inv.exciters, ByModel { models: vec![("sexs", 3)], none: 1 });
    assert_eq!((inv.motors, inv.relays, inv.relay_stages), (2, 1, 4));
    assert_eq!(inv.dispatches, ["winter_valley"]);
    assert!(inv.isolated.is_empty());
    let c = freqstudy(&["check", "--summary", file]);
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    let printed = String::from_utf8_lossy(&c.stdout);
    insta::assert_snapshot!("check_summary_island_4bus", printed);
    let doc = std::fs::read_to_string("docs/language.md").expect("docs");
    assert!(doc.contains(&*printed), "docs/language.md's example of `check --summary` is not what it prints");
}

#[test]
fn check_summary_of_a_file_without_a_network_names_its_isolated_units() {
    let file = "scenarios/hygov/fig13.study";
    let inv = freqstudy::ir::inventory::inventory(&freqstudy::study::check(Path::new(file)).ir.expect("checks"));
    assert!(!inv.has_network());
    assert_eq!((inv.generators, inv.dispatches.len()), (0, 0));
    assert_eq!(inv.isolated, [("fig13".to_string(), "CHRF_G1".to_string(), 6)]);
    let c = freqstudy(&["check", "--summary", file]);
    assert_eq!(
        String::from_utf8_lossy(&c.stdout),
        format!("{file}: ok (1 studies, 6 cases)\n  no network\n  study fig13: isolated unit CHRF_G1, 6 cases\n")
    );
}

/// The `(pixel y, text)` of an SVG's y-axis tick labels (right-aligned text), top first.
fn y_tick_labels(svg: &str) -> Vec<(f64, String)> {
    let mut out = Vec::new();
    for element in svg.split("<text ").skip(1) {
        let Some((attrs, rest)) = element.split_once('>') else { continue };
        if !attrs.contains("text-anchor=\"end\"") {
            continue;
        }
        let y = attrs.split(" y=\"").nth(1).and_then(|a| a.split('"').next()).and_then(|v| v.parse().ok());
        let text = rest.split("</text>").next().unwrap_or_default().trim().to_string();
        out.extend(y.map(|y| (y, text)));
    }
    out
}

#[test]
fn a_plot_y_range_is_the_axis_and_the_trace_is_clipped_to_it() {
    let out = tempfile::tempdir().expect("tempdir");
    let file = out.path().join("y.study");
    let body = "at 1 s load step +0.1 pu\n  plot sp \"speed\" speed(G) y -2 % to 0.5 %";
    std::fs::write(&file, common::unit_study(10.0, 10.0, body)).expect("write");
    let dir = out.path().join("out").to_string_lossy().into_owned();
    let r = freqstudy(&["run", &file.to_string_lossy(), "-o", &dir]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    // The speed falls below the range: the axis must not follow it.
    let csv = std::fs::read_to_string(out.path().join("out/s/base.csv")).expect("csv");
    let nadir = csv.lines().skip(1).filter_map(|l| l.split(',').nth(1)?.parse::<f64>().ok()).fold(0.0, f64::min);
    assert!(nadir < -0.025, "nadir {nadir}");
    let svg = std::fs::read_to_string(out.path().join("out/s/sp.svg")).expect("svg");
    let ticks = y_tick_labels(&svg);
    let values: Vec<f64> = ticks.iter().map(|(_, t)| t.parse().expect("a number")).collect();
    assert!(values.len() >= 3, "{ticks:?}");
    assert_eq!(
        (values.iter().copied().fold(f64::INFINITY, f64::min), values.iter().copied().fold(0.0, f64::max)),
        (-0.02, 0.005),
        "{ticks:?}"
    );
    // Every point of the trace (the first palette colour) lies between the end ticks.
    let (top, bottom) = ticks.iter().fold((f64::INFINITY, 0.0_f64), |(a, b), (y, _)| (a.min(*y), b.max(*y)));
    let mut points = 0;
    for line in svg.split("<polyline ").skip(1).filter(|l| l.contains("stroke=\"#1F77B4\"")) {
        let list = line.split("points=\"").nth(1).and_then(|p| p.split('"').next()).unwrap_or_default();
        for p in list.split_whitespace() {
            let y: f64 = p.split(',').nth(1).and_then(|y| y.parse().ok()).expect("a point");
            assert!((top..=bottom).contains(&y), "point {p} outside the frame {top}..{bottom}");
            points += 1;
        }
    }
    assert!(points > 100, "only {points} points drawn");
}

#[test]
fn fig13_writes_six_traces_a_summary_two_plots_and_the_review_files() {
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    let r = freqstudy(&["run", "scenarios/hygov/fig13.study", "-o", &dir]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let names: Vec<String> = files_under(&out.path().join("fig13"))
        .iter()
        .map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default())
        .collect();
    let want = [
        "expects.csv",
        "fig13_speed.svg",
        "fig14_power.svg",
        "log.csv",
        "rt060_tr12.csv",
        "rt085_tr11.csv",
        "rt090_tr11.csv",
        "rt090_tr12.csv",
        "rt100_tr12.csv",
        "rt110_tr10.csv",
        "source.study",
        "summary.csv",
    ];
    assert_eq!(names, want);
    let csv = std::fs::read_to_string(out.path().join("fig13/rt085_tr11.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,speed(CHRF_G1),pm(CHRF_G1),gate(CHRF_G1)"));
    // 4001 grid points from 0 to 40 s, plus the row after the load step at 1 s.
    assert_eq!(csv.lines().count(), 1 + 4001 + 1);
    assert_eq!(csv.lines().filter(|l| l.starts_with("1,")).count(), 2);
    let summary = std::fs::read_to_string(out.path().join("fig13/summary.csv")).expect("summary");
    assert_eq!(summary.lines().count(), 1 + 6 * 3);
    let svg = std::fs::read_to_string(out.path().join("fig13/fig13_speed.svg")).expect("svg");
    assert!(svg.starts_with("<svg") && svg.contains("r = 0.85, Tr = 1.1 s"));
}

#[test]
fn a_solver_failure_is_reported_and_its_trace_kept_apart() {
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    // A good result of the same case from an earlier run must not survive under the good name.
    std::fs::create_dir_all(out.path().join("collapse")).expect("dir");
    std::fs::write(out.path().join("collapse/base.csv"), "stale").expect("stale file");
    let r = freqstudy(&["run", "--allow-outside", "tests/solver_faults/collapse.study", "-o", &dir]);
    assert_eq!(r.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("freqstudy::solver_newton"), "{stderr}");
    assert!(stderr.contains("failed at t = 1.6"), "time named: {stderr}");
    assert!(stderr.contains("TM·dΔω/dt"), "equation named: {stderr}");
    assert!(stderr.contains("of CHRF_G1 (rotor"), "device named: {stderr}");
    assert!(stderr.contains("good values: CHRF_G1.rotor.dw"), "{stderr}");
    assert!(!out.path().join("collapse/base.csv").exists());
    let failed = std::fs::read_to_string(out.path().join("collapse/base.failed.csv")).expect("failed trace kept");
    let last = failed.lines().last().expect("rows");
    let t: f64 = last.split(',').next().and_then(|t| t.parse().ok()).expect("time");
    assert!(t > 1.6 && t < 1.7, "trace kept up to the failure, last row at {t}");
}

#[test]
fn unknown_study_or_case_is_a_diagnostic() {
    let r = freqstudy(&["run", "scenarios/hygov/fig13.study", "--case", "rt085_tr12", "-o", "/nonexistent/never"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("has no case `rt085_tr12`"));
}

/// Runs `freqstudy ARGS… -o DIR` and returns the names of the files written under DIR/sub.
fn outputs(args: &[&str], sub: &str) -> Vec<String> {
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["-o", &dir]);
    let r = freqstudy(&all);
    assert!(r.status.success(), "{args:?}:\n{}", String::from_utf8_lossy(&r.stderr));
    files_under(&out.path().join(sub))
        .iter()
        .map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default())
        .collect()
}

#[test]
fn linear_scenarios_write_their_csv_and_svg() {
    let eig = outputs(&["eig", "scenarios/linear/table4.study"], "table4");
    assert_eq!(eig, ["eig.csv"]);
    // The TR = 1 s and (TR 2 s, RT 0.38) cases are unstable (positive real parts in the eig
    // table): their speed collapses, the run reports it and keeps their traces apart; the
    // stable cases and the plot are written, and the exit status says a case failed.
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    let r = freqstudy(&["run", "scenarios/linear/table4.study", "-o", &dir]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("the unit is unstable or cannot carry its load"));
    let t4 = out.path().join("table4");
    for unstable in ["tr01_rt038", "tr01_rt072", "tr01_rt100", "tr02_rt038"] {
        assert!(t4.join(format!("{unstable}.failed.csv")).exists() && !t4.join(format!("{unstable}.csv")).exists());
    }
    assert!(t4.join("tr05_rt038.csv").exists() && t4.join("speed.svg").exists());
    for fig in ["fig9", "fig10", "fig11"] {
        let files = outputs(&["sweep", &format!("scenarios/linear/{fig}.study")], fig);
        assert_eq!(files, [format!("{fig}.svg"), "sweep.csv".to_string()]);
    }
}

#[test]
// The names are the ones freqstudy writes, checked exactly (`.optimum.csv` is no extension).
#[allow(clippy::case_sensitive_file_extension_comparisons)]
fn tuning_scenarios_write_their_csv_and_svg() {
    let fig15 = outputs(&["run", "scenarios/hygov/fig15.study"], "fig15");
    assert!(fig15.contains(&"fig15_tw089.svg".to_string()) && fig15.contains(&"tw400_tuned.csv".to_string()));
    let tune = outputs(&["tune", "scenarios/hygov/tune_table6.study", "--tune", "table6_itae"], "table6_itae");
    assert!(tune.contains(&"tune.csv".to_string()));
    // Eleven units, each with two responses and a plot.
    assert_eq!(tune.iter().filter(|f| f.ends_with(".svg")).count(), 11);
    assert_eq!(tune.iter().filter(|f| f.ends_with(".optimum.csv")).count(), 11);
}

#[test]
fn import_writes_a_module_that_checks_and_bad_input_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let module = dir.path().join("gensal.study").to_string_lossy().into_owned();
    let ok = freqstudy(&[
        "import",
        "psse",
        "tests/reference/psse/GENSAL/ThreeBusMulti.raw",
        "tests/reference/psse/GENSAL/ThreeBus_GENSAL.dyr",
        "-o",
        &module,
    ]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    let check = freqstudy(&["check", &module]);
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    let flow = freqstudy(&["flow", &module, "-o", &dir.path().to_string_lossy()]);
    assert!(String::from_utf8_lossy(&flow.stdout).contains("B103"), "the flow report names the buses");

    let refused = dir.path().join("refused.study");
    let target = refused.to_string_lossy().into_owned();
    for args in [
        vec!["import", "psse", "tests/import/errors.raw", "-o", &target],
        vec!["import", "psse", "tests/reference/psse/GENSAL/missing.raw", "-o", &target],
    ] {
        let out = freqstudy(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
        assert!(!refused.exists(), "{args:?} wrote {target}");
    }
}

#[test]
fn import_matpower_writes_a_module_that_checks_and_bad_input_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let module = dir.path().join("case9.study").to_string_lossy().into_owned();
    let ok = freqstudy(&["import", "matpower", "tests/import/case9.m", "--frequency", "60", "-o", &module]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    assert!(String::from_utf8_lossy(&ok.stdout).starts_with("9 buses, 9 lines"));
    let check = freqstudy(&["check", &module]);
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    let refused = dir.path().join("refused.study");
    let target = refused.to_string_lossy().into_owned();
    for args in [
        vec!["import", "matpower", "tests/bad/matpower/missing_matrix_gen.m", "-o", &target],
        vec!["import", "matpower", "tests/import/case9.m", "--frequency", "0", "-o", &target],
        vec!["import", "matpower", "tests/import/no_such_case.m", "-o", &target],
    ] {
        let out = freqstudy(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
        assert!(!refused.exists(), "{args:?} wrote {target}");
    }
}

#[test]
fn generate_grid_writes_the_same_module_to_a_file_and_to_stdout() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("grid.study");
    let path = file.to_string_lossy().into_owned();
    let written = freqstudy(&["generate", "grid", "--buses", "30", "--seed", "5", "-o", &path]);
    assert!(written.status.success(), "{}", String::from_utf8_lossy(&written.stderr));
    assert!(String::from_utf8_lossy(&written.stdout).starts_with("30 buses, "));
    let printed = freqstudy(&["generate", "grid", "--buses", "30", "--seed", "5"]);
    assert!(printed.status.success());
    assert_eq!(std::fs::read(&file).expect("written"), printed.stdout);
    let check = freqstudy(&["check", &path]);
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    let refused = dir.path().join("refused.study");
    let out = freqstudy(&["generate", "grid", "--buses", "3", "-o", &refused.to_string_lossy()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--buses 3 is outside 5..=100000"));
    assert!(!refused.exists());
}

#[test]
fn emit_prints_the_ast_and_the_ir_as_json_the_same_bytes_every_time() {
    for stage in ["ast", "ir"] {
        let a = freqstudy(&["emit", stage, "scenarios/validation/psse_sexs.study"]);
        assert!(a.status.success(), "{stage}: {}", String::from_utf8_lossy(&a.stderr));
        let b = freqstudy(&["emit", stage, "scenarios/validation/psse_sexs.study"]);
        assert_eq!(a.stdout, b.stdout, "{stage}: two runs differ");
        let json: serde_json::Value = serde_json::from_slice(&a.stdout).expect("valid JSON");
        if stage == "ast" {
            let files = json.as_array().expect("a list of files");
            assert_eq!(files.len(), 2, "the study and the module it uses");
            assert!(files[0]["name"].as_str().is_some_and(|n| n.ends_with("psse/sexs.study")), "includes first");
        } else {
            assert_eq!(json["studies"][0]["name"], "sexs");
            assert_eq!(json["studies"][0]["cases"].as_array().map(Vec::len), Some(2));
            assert_eq!(json["network"]["buses"].as_array().map(Vec::len), Some(3));
        }
    }
    // A change of one parameter in a case shows in the IR and nowhere else in the structure.
    let te1 = freqstudy(&["emit", "ir", "scenarios/validation/psse_sexs.study"]);
    let json: serde_json::Value = serde_json::from_slice(&te1.stdout).expect("JSON");
    let exciter =
        |case: usize| json["studies"][0]["cases"][case]["config"]["Network"]["generators"][1]["exciter"].clone();
    assert_ne!(exciter(0), exciter(1), "case te0 overrides TE");
}

#[test]
fn emit_dae_prints_the_selected_cases_named_by_device() {
    let all = freqstudy(&["emit", "dae", "scenarios/validation/psse_sexs.study"]);
    assert!(all.status.success(), "{}", String::from_utf8_lossy(&all.stderr));
    let all = String::from_utf8_lossy(&all.stdout).into_owned();
    let headers: Vec<&str> = all.lines().filter(|l| l.starts_with("study ")).collect();
    assert_eq!(headers, ["study sexs case te1 \"TE 1 s\"", "study sexs case te0 \"TE 0\""]);
    for section in ["\ndevices", "\nvariables", "\nequations", "\njacobian pattern", "\nevents", "\nchannels"] {
        assert!(all.contains(section), "no {section:?} section:\n{all}");
    }
    assert!(all.contains("G102_1.sexs."), "variables are named by device and model");
    let one = freqstudy(&["emit", "dae", "scenarios/validation/psse_sexs.study", "--case", "te0"]);
    assert!(one.status.success(), "{}", String::from_utf8_lossy(&one.stderr));
    let one = String::from_utf8_lossy(&one.stdout).into_owned();
    assert_eq!(one.lines().filter(|l| l.starts_with("study ")).collect::<Vec<_>>(), ["study sexs case te0 \"TE 0\""]);
    let unknown = freqstudy(&["emit", "dae", "scenarios/validation/psse_sexs.study", "--case", "nope"]);
    assert_eq!(unknown.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("no case `nope`"));
    let misplaced = freqstudy(&["emit", "ast", "scenarios/validation/psse_sexs.study", "--case", "te0"]);
    assert_eq!(misplaced.status.code(), Some(1), "--case only selects the cases of `emit dae`");
    assert!(misplaced.stdout.is_empty());
}

#[test]
fn emit_of_bad_input_prints_the_diagnostics_and_nothing_else() {
    let out = tempfile::tempdir().expect("tempdir");
    let target = out.path().join("ir.json");
    let target_s = target.to_string_lossy().into_owned();
    for stage in ["ast", "ir", "dae"] {
        let bad = freqstudy(&["emit", stage, "tests/bad/syntax_error.study", "-o", &target_s]);
        assert_eq!(bad.status.code(), Some(1), "{stage}");
        assert!(String::from_utf8_lossy(&bad.stderr).contains("freqstudy::syntax"));
        assert!(bad.stdout.is_empty() && !target.exists(), "{stage}: nothing written");
    }
    let semantic = freqstudy(&["emit", "ir", "tests/bad/network_unknown_bus.study"]);
    assert_eq!(semantic.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&semantic.stderr).contains("freqstudy::unknown_bus"));
    // A case that cannot be initialised is bad input for `emit dae` as for `check`.
    let init = freqstudy(&["emit", "dae", "tests/bad/init_outside_limits.study"]);
    assert_eq!(init.status.code(), Some(1));
    assert!(init.stdout.is_empty());
}

#[test]
fn a_failing_expect_is_named_by_its_line_and_the_run_exits_4_with_every_output_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let study = dir.path().join("expects.study");
    let text = std::fs::read_to_string("tests/bad/expect_unknown_case.study")
        .expect("corpus file")
        .lines()
        .skip(1)
        .filter(|l| !l.contains("expect slow"))
        .collect::<Vec<_>>()
        .join("\n");
    // Line numbers below count from the first line of the written file.
    let text = text.replace(
        "    case fast",
        "    expect * nadir(speed(CHRF_G1)) > -0.05 pu\n    expect fast nadir(speed(CHRF_G1)) > -0.01 pu\n    case fast",
    );
    std::fs::write(&study, &text).expect("write");
    let failing_line = text.lines().position(|l| l.contains("> -0.01 pu")).expect("line") + 1;
    let out = dir.path().join("out");
    let r = freqstudy(&["run", &study.to_string_lossy(), "-o", &out.to_string_lossy()]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert_eq!(r.status.code(), Some(4), "{stdout}\n{}", String::from_utf8_lossy(&r.stderr));
    let fail_row = stdout.lines().find(|l| l.ends_with("FAIL")).expect("a FAIL row");
    assert!(fail_row.contains(&format!("expects.study:{failing_line}")), "{fail_row}");
    assert_eq!(stdout.lines().filter(|l| l.ends_with("pass")).count(), 1, "the pattern matched the one case");
    assert!(String::from_utf8_lossy(&r.stderr).contains("1 expect statement of study `load_step_up` failed"));
    assert!(out.join("load_step_up").join("fast.csv").exists(), "outputs are written all the same");
}

#[test]
fn every_output_file_is_the_same_bytes_on_one_and_two_threads() {
    for scenario in
        ["scenarios/hygov/fig13.study", "scenarios/validation/psse_sexs.study", "scenarios/linear/fig9.study"]
    {
        let outputs: Vec<Vec<(String, Vec<u8>)>> = ["1", "2", "2"]
            .iter()
            .map(|threads| {
                let dir = tempfile::tempdir().expect("tempdir");
                let d = dir.path().to_string_lossy().into_owned();
                let command = if scenario.contains("fig9") { "sweep" } else { "run" };
                let r = Command::new(env!("CARGO_BIN_EXE_freqstudy"))
                    .args([command, scenario, "-o", &d])
                    .env("RAYON_NUM_THREADS", threads)
                    .current_dir(env!("CARGO_MANIFEST_DIR"))
                    .output()
                    .expect("runs");
                assert!(r.status.success(), "{scenario}: {}", String::from_utf8_lossy(&r.stderr));
                files_under(dir.path())
                    .into_iter()
                    .map(|p| {
                        let rel =
                            p.strip_prefix(dir.path()).map(|r| r.to_string_lossy().into_owned()).unwrap_or_default();
                        (rel, std::fs::read(&p).expect("read"))
                    })
                    .collect()
            })
            .collect();
        assert!(!outputs[0].is_empty(), "{scenario}: nothing written");
        for other in &outputs[1..] {
            assert_eq!(outputs[0].len(), other.len(), "{scenario}: different files");
            for ((name, a), (_, b)) in outputs[0].iter().zip(other) {
                assert!(a == b, "{scenario}: {name} differs between runs");
            }
        }
    }
}

#[test]
fn report_makes_one_page_with_every_plot_table_case_and_the_source() {
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    for scenario in ["scenarios/hygov/fig13.study", "scenarios/validation/psse_sexs.study"] {
        let r = freqstudy(&["run", scenario, "-o", &dir]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    let r = freqstudy(&["report", &dir]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let page = std::fs::read_to_string(out.path().join("fig13/report.html")).expect("fig13 page");
    assert_eq!(page.matches("<svg").count(), 2, "both plots inline");
    assert!(page.contains("id=\"plot-fig13_speed\"") && page.contains("id=\"plot-fig14_power\""));
    for case in ["rt085_tr11", "rt060_tr12", "rt090_tr12", "rt090_tr11", "rt110_tr10", "rt100_tr12"] {
        assert!(page.contains(&format!("<td>{case}</td>")), "case {case} in the tables");
    }
    let expects = std::fs::read_to_string(out.path().join("fig13/expects.csv")).expect("expects.csv");
    let rows =
        page.split("<table id=\"expects\">").nth(1).and_then(|t| t.split("</table>").next()).expect("expects table");
    assert_eq!(rows.matches("<tr>").count(), expects.lines().count(), "every expect (and the header)");
    assert!(!page.contains("class=\"fail\""), "fig13's expects pass");
    assert!(page.contains("<h2>Study source</h2>") && page.contains("study fig13 {"));
    assert!(page.contains("<h2>Events and limit switches</h2>") && page.contains("load step"));
    let network = std::fs::read_to_string(out.path().join("sexs/report.html")).expect("sexs page");
    assert!(network.contains("<h2>Power flow</h2>") && network.contains("<td>B102</td>"));
    assert!(network.contains("<td>te0</td>") && network.contains("trip line"));
    assert!(!network.contains("<h2>Expectations</h2>"), "no expects, no empty table");
}

#[test]
fn a_network_left_without_a_source_is_reported_at_the_event_with_its_trace_kept() {
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    let r = freqstudy(&["run", "--allow-outside", "tests/solver_faults/all_generators_tripped.study", "-o", &dir]);
    assert_eq!(r.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("failed at t = 1.000000 s"), "time named: {stderr}");
    assert!(stderr.contains("could not be solved after"), "what happened: {stderr}");
    assert!(stderr.contains("(bus, mode normal)") && stderr.contains("good values: B"), "device and values: {stderr}");
    assert!(stderr.contains("this event: no generator is left in service"), "the cause: {stderr}");
    let failed = std::fs::read_to_string(out.path().join("trip_g3/base.failed.csv")).expect("trace kept");
    assert!(failed.lines().count() > 100, "the trace up to the event");
    assert!(!out.path().join("trip_g3/base.csv").exists());
}

#[test]
fn a_run_killed_mid_way_leaves_the_previous_results_intact() {
    let dir = tempfile::tempdir().expect("tempdir");
    let study = dir.path().join("long.study");
    let text = |end: &str| {
        std::fs::read_to_string("tests/bad/expect_unknown_case.study")
            .expect("corpus file")
            .lines()
            .skip(1)
            .filter(|l| !l.contains("expect slow"))
            .map(|l| if l.contains("simulate") { format!("    simulate {end}") } else { l.to_string() })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let out = dir.path().join("out");
    let (s, o) = (study.to_string_lossy().into_owned(), out.to_string_lossy().into_owned());
    std::fs::write(&study, text("20 s step 10 ms")).expect("write");
    assert!(freqstudy(&["run", &s, "-o", &o]).status.success());
    let snapshot = |out: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        files_under(out).into_iter().map(|p| (p.clone(), std::fs::read(&p).expect("read"))).collect()
    };
    let before = snapshot(&out);
    // The same study, now long enough to be killed while it integrates.
    std::fs::write(&study, text("4000 s step 1 ms")).expect("write");
    let mut child = spawn_quiet(&["run", &s, "-o", &o]);
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(child.try_wait().expect("status").is_none(), "the long run ended before it could be killed");
    child.kill().expect("kill");
    let _ = child.wait();
    let after = snapshot(&out);
    assert!(after == before, "the previous results are untouched and no partial file is left");
}

#[test]
fn an_overflowing_residual_is_named_and_no_infinity_is_written() {
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    let r = freqstudy(&["run", "--allow-outside", "tests/solver_faults/overflow.study", "-o", &dir]);
    assert_eq!(r.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("freqstudy::solver_not_finite"), "{stderr}");
    assert!(stderr.contains("failed at t = 1.000000 s: a residual became NaN or infinite"), "{stderr}");
    assert!(stderr.contains("(turbine power, eq. 8)` of CHRF_G1 (hygov, mode free)"), "equation, device: {stderr}");
    assert!(stderr.contains("last good values: CHRF_G1.hygov.e = 0.000000"), "{stderr}");
    let failed = std::fs::read_to_string(out.path().join("overflow/base.failed.csv")).expect("trace kept");
    assert_eq!(failed.lines().count(), 1 + 101, "header and 0 … 1 s");
    assert!(!failed.to_lowercase().contains("inf") && !failed.to_lowercase().contains("nan"), "{failed}");
    assert!(!out.path().join("overflow/base.csv").exists());
}

#[test]
fn a_solution_that_rings_every_step_fails_its_case_naming_time_equation_and_device() {
    // Dturb 1e300: Pm alternated between 0.7 and 0.9 every step and the summary showed 0.9.
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    let r = freqstudy(&["run", "--allow-outside", "tests/solver_faults/ringing.study", "-o", &dir]);
    assert_eq!(r.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("freqstudy::solver_ringing"), "{stderr}");
    assert!(
        stderr.contains("case `stiff` of study `ringing` failed at t = 1.520000 s: the solution rings"),
        "{stderr}"
    );
    assert!(stderr.contains("alternates between 0.700000 and 0.900000 every step since t = 1.020000 s"), "{stderr}");
    assert!(stderr.contains("(turbine power, eq. 8)` of CHRF_G1 (hygov, mode free)"), "equation, device: {stderr}");
    assert!(!stderr.contains("case `sound`") && !stderr.contains("case `damped`"), "{stderr}");
    let summary = std::fs::read_to_string(out.path().join("ringing/summary.csv")).expect("summary written");
    assert!(summary.contains("sound") && summary.contains("damped") && !summary.contains("stiff"), "{summary}");
    assert!(out.path().join("ringing/stiff.failed.csv").exists() && !out.path().join("ringing/stiff.csv").exists());
    assert!(out.path().join("ringing/sound.csv").exists() && out.path().join("ringing/damped.csv").exists());
}

#[test]
fn an_island_left_without_a_source_is_de_energised_and_the_run_goes_on() {
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    let r = freqstudy(&["run", "tests/network/dead_island.study", "-o", &dir]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let log = std::fs::read_to_string(out.path().join("lose_b3/log.csv")).expect("log written");
    assert!(log.contains("base,1,,trip line L23 (bus B3 de-energised: load LD3 lost)"), "{log}");
    assert!(out.path().join("lose_b3/base.csv").exists() && !out.path().join("lose_b3/base.failed.csv").exists());
}

#[test]
fn run_stats_prints_the_solver_work_of_every_case_and_changes_no_file() {
    let (plain, with) = (tempfile::tempdir().expect("tempdir"), tempfile::tempdir().expect("tempdir"));
    let file = "scenarios/examples/island_4bus.study";
    let a = freqstudy(&["run", file, "-o", &plain.path().to_string_lossy()]);
    let b = freqstudy(&["run", file, "-o", &with.path().to_string_lossy(), "--stats"]);
    assert!(a.status.success() && b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let text = String::from_utf8_lossy(&b.stdout);
    let header = text.lines().position(|l| l.starts_with("case") && l.contains("iter/step")).expect("the table");
    let rows: Vec<Vec<&str>> = text.lines().skip(header + 1).take(4).map(|l| l.split_whitespace().collect()).collect();
    assert_eq!(rows.iter().map(|r| r[0]).collect::<Vec<_>>(), ["A", "B", "C", "D"], "{text}");
    for r in &rows {
        // 50 s at 5 ms: at least 10 000 steps. A step whose prediction already meets the
        // tolerance takes no Newton iteration, so in the settled tail fewer than one a step.
        let steps: usize = r[1].parse().expect("steps");
        let iterations: f64 = r[2].parse().expect("iterations a step");
        assert!(steps >= 10_000 && (0.5..3.0).contains(&iterations), "{r:?}");
    }
    for f in ["A.csv", "summary.csv", "log.csv"] {
        let read = |d: &tempfile::TempDir| std::fs::read(d.path().join("diesel_trip").join(f)).expect("written");
        assert_eq!(read(&plain), read(&with), "{f}");
    }
}

#[test]
fn inputs_past_the_resource_limits_are_refused_unless_allowed() {
    let sweep = "tests/bad/sweep_too_many_points.study";
    // It uses a shipped scenario's module, outside tests/bad/.
    let r = freqstudy(&["check", "--allow-outside", sweep]);
    assert_eq!(r.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("freqstudy::too_large") && stderr.contains("or pass `--allow-large`"), "{stderr}");
    let r = freqstudy(&["check", "--allow-large", "--allow-outside", sweep]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    // 10⁹ steps are beyond even the raised limit, and the help says no more about the flag.
    let r = freqstudy(&["check", "--allow-large", "tests/bad/too_many_steps.study"]);
    assert_eq!(r.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("at most 100000000 steps") && !stderr.contains("--allow-large"), "{stderr}");
}

#[test]
fn a_study_file_over_16_mib_is_refused_before_it_is_read_unless_allowed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let study = std::fs::read_to_string("scenarios/hygov/fig13.study").expect("scenario");
    let unit = std::fs::read_to_string("scenarios/hygov/chrf_g1.study").expect("unit");
    let padding = "# padding\n".repeat((16 << 20) / 10 + 1);
    std::fs::write(dir.path().join("chrf_g1.study"), format!("{unit}{padding}")).expect("write");
    std::fs::write(dir.path().join("fig13.study"), &study).expect("write");
    let root = dir.path().join("fig13.study").to_string_lossy().into_owned();
    let r = freqstudy(&["check", &root]);
    assert_eq!(r.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("freqstudy::too_large") && stderr.contains("chrf_g1.study` is 16777"), "{stderr}");
    assert!(stderr.contains("included here") && stderr.contains("--allow-large"), "{stderr}");
    let r = freqstudy(&["check", "--allow-large", &root]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn raw_and_formatted_files_over_16_mib_are_refused_too_unless_allowed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let raw = std::fs::read_to_string("tests/import/v33_case.raw").expect("case");
    let (header, rest) = raw.split_once('\n').expect("a header line");
    let big_raw = dir.path().join("big.raw");
    std::fs::write(&big_raw, format!("{header} {}\n{rest}", "x".repeat(16 << 20))).expect("write");
    let out = dir.path().join("big.study").to_string_lossy().into_owned();
    let big_raw = big_raw.to_string_lossy().into_owned();
    let r = freqstudy(&["import", "psse", &big_raw, "-o", &out]);
    assert_eq!(r.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("freqstudy::too_large") && stderr.contains("--allow-large"), "{stderr}");
    assert!(!Path::new(&out).exists(), "nothing written");
    let r = freqstudy(&["import", "psse", "--allow-large", &big_raw, "-o", &out]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let big_study = dir.path().join("padded.study");
    let fig13 = std::fs::read_to_string("scenarios/hygov/fig13.study").expect("scenario");
    std::fs::write(&big_study, format!("{fig13}{}", "# padding\n".repeat((16 << 20) / 10 + 1))).expect("write");
    let big_study = big_study.to_string_lossy().into_owned();
    let r = freqstudy(&["fmt", "--check", &big_study]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("freqstudy::too_large"));
}

#[test]
fn a_missing_input_file_is_a_diagnostic_for_every_command() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.study").to_string_lossy().into_owned();
    for args in [
        vec!["check", "no_such.study"],
        vec!["run", "no_such.study", "-o", &out],
        vec!["fmt", "no_such.study"],
        vec!["import", "psse", "no_such.raw", "-o", &out],
    ] {
        let r = freqstudy(&args);
        assert_eq!(r.status.code(), Some(1), "{args:?}");
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert!(stderr.contains("freqstudy::file_unreadable") && stderr.contains("no_such"), "{args:?}: {stderr}");
        assert!(!Path::new(&out).exists(), "{args:?} wrote something");
    }
}

#[test]
fn a_known_difference_is_reported_and_does_not_fail_the_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let body = "at 1 s load step +0.1 pu\n  \
                expect base nadir(speed(G)) > 0 pu known \"a dip is what a load step gives\"\n  \
                expect base final(speed(G)) < 0 pu known \"holds: the droop leaves a deviation\"";
    let path = dir.path().join("known.study");
    std::fs::write(&path, common::unit_study(20.0, 10.0, body)).expect("write");
    let out = dir.path().join("out");
    let r = freqstudy(&["run", &path.to_string_lossy(), "-o", &out.to_string_lossy()]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "a known difference does not fail the run:\n{stdout}");
    assert!(
        stdout.contains("known difference") && stdout.contains("known: a dip is what a load step gives"),
        "{stdout}"
    );
    assert!(stdout.contains("pass (marked known: remove `known`)"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("s").join("expects.csv")).expect("expects.csv");
    assert!(csv.contains("known difference") && csv.contains("known: a dip is what a load step gives"), "{csv}");
}

/// The count in `wrote N files to DIR` lines of `stdout`, summed.
fn printed_file_count(stdout: &str) -> usize {
    stdout.lines().filter_map(|l| l.strip_prefix("wrote ")?.split_whitespace().next()?.parse::<usize>().ok()).sum()
}

#[test]
fn the_printed_file_count_is_what_lands_in_the_output_directory() {
    for args in [
        &["run", "scenarios/hygov/fig13.study"][..],
        &["run", "scenarios/examples/island_4bus.study"],
        &["sweep", "scenarios/linear/fig9.study"],
        &["tune", "scenarios/hygov/tune_table6.study", "--tune", "table6_itae"],
    ] {
        let out = tempfile::tempdir().expect("tempdir");
        let dir = out.path().to_string_lossy().into_owned();
        let mut all = args.to_vec();
        all.extend(["-o", &dir]);
        let r = freqstudy(&all);
        assert!(r.status.success(), "{args:?}:\n{}", String::from_utf8_lossy(&r.stderr));
        let stdout = String::from_utf8_lossy(&r.stdout);
        // The lock beside each output directory is not an output.
        let files: Vec<PathBuf> =
            files_under(out.path()).into_iter().filter(|p| p.extension().is_none_or(|x| x != "lock")).collect();
        assert!(!files.is_empty(), "{args:?} wrote nothing");
        assert_eq!(printed_file_count(&stdout), files.len(), "{args:?} printed\n{stdout}\nand wrote {files:?}");
    }
}

#[test]
fn eig_prints_a_zero_eigenvalue_as_zero_with_no_damping_ratio_or_time_constant() {
    let r = freqstudy(&["eig", "tests/network/ufls.study"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let stdout = String::from_utf8_lossy(&r.stdout);
    let zero: Vec<&str> = stdout.lines().filter(|l| l.contains("0 (at the origin)")).collect();
    assert!(!zero.is_empty(), "no zero mode printed:\n{stdout}");
    for line in zero {
        let cells: Vec<&str> = line.split_whitespace().collect();
        // mode, `0 (at the origin)` (four words), then f, ζ, τ.
        assert_eq!(&cells[5..8], ["—", "—", "∞"], "{line}");
    }
    assert!(!stdout.contains("-1.000"), "a damping ratio of −1 printed:\n{stdout}");
    assert!(!stdout.contains("e14") && !stdout.contains("e8"), "a huge time constant printed:\n{stdout}");
}

/// The `points` of every `<polyline>` of an SVG with at least `min` points, as (x, y) pairs.
fn polylines(svg: &str, min: usize) -> Vec<(String, Vec<(f64, f64)>)> {
    svg.split("<polyline")
        .skip(1)
        .filter_map(|p| {
            let stroke = p.split("stroke=\"").nth(1)?.split('"').next()?.to_string();
            let points: Vec<(f64, f64)> = p
                .split("points=\"")
                .nth(1)?
                .split('"')
                .next()?
                .split_whitespace()
                .filter_map(|xy| {
                    let (x, y) = xy.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect();
            (points.len() >= min).then_some((stroke, points))
        })
        .collect()
}

#[test]
fn plot_colours_follow_the_cases_and_the_legend_sits_outside_the_data() {
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    let r = freqstudy(&["run", "scenarios/hygov/fig13.study", "-o", &dir]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for plot in ["fig13_speed.svg", "fig14_power.svg"] {
        let svg = std::fs::read_to_string(out.path().join("fig13").join(plot)).expect("plot");
        let traces = polylines(&svg, 100);
        assert_eq!(traces.len(), 6, "{plot}: one trace per case");
        // The seed's colours, named in the study (`colour light_blue`, `colour red`), in both
        // plots: the optimum light blue, r = 0.60 red.
        assert_eq!(traces[0].0, "#5DADE2", "{plot}: the optimum's colour");
        assert_eq!(traces[1].0, "#D62728", "{plot}: r = 0.60's colour");
        let right = traces.iter().flat_map(|(_, p)| p).map(|p| p.0).fold(0.0, f64::max);
        let labels: Vec<f64> = svg
            .split("<text x=\"")
            .skip(1)
            .filter(|t| t.contains("r = 0.") || t.contains("r = 1."))
            .filter_map(|t| t.split('"').next()?.parse().ok())
            .collect();
        assert_eq!(labels.len(), 6, "{plot}: a legend entry per case");
        assert!(labels.iter().all(|&x| x > right), "{plot}: legend at {labels:?}, data up to x = {right}");
    }
}

/// Runs the binary with `args` in `dir`, failing the test if it has not exited within `secs`
/// seconds (the process is killed first); its output and the time it took.
fn within_in(dir: &Path, secs: u64, args: &[&str]) -> (std::process::Output, std::time::Duration) {
    use std::io::Read;
    use std::process::Stdio;
    let start = std::time::Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_freqstudy"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary runs");
    // Read both pipes meanwhile, so that a long output cannot stall the process.
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let out = drain(Box::new(child.stdout.take().expect("stdout")));
    let err = drain(Box::new(child.stderr.take().expect("stderr")));
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if start.elapsed() > std::time::Duration::from_secs(secs) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("`freqstudy {}` did not finish within {secs} s", args.join(" "));
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let elapsed = start.elapsed();
    let output = std::process::Output {
        status,
        stdout: out.join().expect("stdout reader"),
        stderr: err.join().expect("stderr reader"),
    };
    (output, elapsed)
}

fn within(secs: u64, args: &[&str]) -> (std::process::Output, std::time::Duration) {
    within_in(Path::new(env!("CARGO_MANIFEST_DIR")), secs, args)
}

/// A one-unit study whose unit is named `unit`, recording `record`, with `body` added.
fn one_unit(unit: &str, record: &str, body: &str) -> String {
    format!(
        "generator {unit} {{ rating 7.1375 MVA  governor hygov {{ {} }} }}\n\
         study s {{\n  isolated unit {unit} {{ TM 2.87 s  KD 1  load 0.7 pu }}\n  simulate 10 s step 10 ms\n  \
         record {record}\n{body}}}\n",
        common::HYGOV_SEED
    )
}

#[test]
fn a_diagnostic_past_column_65535_is_printed_without_a_panic() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("wide.study");
    std::fs::write(&file, format!("{}x\n", " ".repeat(65_600))).expect("write");
    let file = file.to_string_lossy().into_owned();
    let out = dir.path().join("out").to_string_lossy().into_owned();
    for args in [vec!["check", &file], vec!["run", &file, "-o", &out]] {
        let (r, _) = within(20, &args);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        // The true line and column in the header; only the part of the line around it shown.
        assert!(stderr.contains("freqstudy::syntax") && stderr.contains("wide.study:1:65601]"), "{stderr}");
        assert!(stderr.len() < 4000, "{args:?}: {} bytes of diagnostics", stderr.len());
    }
}

#[test]
fn a_pattern_of_many_stars_is_matched_in_bounded_time() {
    let dir = tempfile::tempdir().expect("tempdir");
    let unit = format!("G{}", "a".repeat(40));
    let file = dir.path().join("stars.study");
    std::fs::write(&file, one_unit(&unit, "speed(G*a*a*a*a*a*a*a*a*a*a*a*a*b)", "")).expect("write");
    let (r, took) = within(20, &["check", &file.to_string_lossy()]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("matches nothing"), "{stderr}");
    assert!(took.as_secs_f64() < 5.0, "{took:?}");
}

#[test]
fn freqstudy_test_does_not_follow_links_to_directories() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad/duplicate_generator.study"),
        dir.path().join("x.study"),
    )
    .expect("copy");
    for link in ["a", "b"] {
        if std::os::unix::fs::symlink(".", dir.path().join(link)).is_err() {
            eprintln!("skipped: no symbolic links here");
            return;
        }
    }
    let d = dir.path().to_string_lossy().into_owned();
    let golden = dir.path().join("golden").to_string_lossy().into_owned();
    let (r, _) = within(20, &["test", &d, "--golden", &golden]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(stdout.contains("1 files, 0 cases: 1 failed"), "{stdout}");
}

/// A FIFO at `path`, or false where `mkfifo` is not available.
fn mkfifo(path: &Path) -> bool {
    Command::new("mkfifo").arg(path).status().is_ok_and(|s| s.success())
}

#[test]
fn a_fifo_or_a_device_is_refused_as_not_a_regular_file_without_reading_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("zero.study"), "use \"/dev/zero\"\n").expect("write");
    let mut cases = vec![(vec!["check", "--allow-outside", "zero.study"], "cannot read included file `/dev/zero`")];
    if mkfifo(&dir.path().join("fifo.study")) {
        std::fs::write(dir.path().join("uses_fifo.study"), "use \"fifo.study\"\n").expect("write");
        cases.push((vec!["check", "fifo.study"], "cannot read `fifo.study`"));
        cases.push((vec!["run", "fifo.study", "-o", "out"], "cannot read `fifo.study`"));
        cases.push((vec!["check", "uses_fifo.study"], "cannot read included file `fifo.study`"));
    } else {
        eprintln!("skipped the FIFO cases: no mkfifo here");
    }
    for (args, what) in cases {
        let (r, took) = within_in(dir.path(), 20, &args);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(what) && stderr.contains("is not a regular file"), "{args:?}: {stderr}");
        assert!(took.as_secs_f64() < 5.0, "{args:?} took {took:?}");
    }
    assert!(!dir.path().join("out").exists(), "nothing written");
}

#[test]
fn a_use_outside_the_study_directory_is_refused_without_reading_it_unless_allowed() {
    // `use "../../etc/passwd"` was read and its first lines echoed in the syntax error.
    let dir = tempfile::tempdir().expect("tempdir");
    let project = dir.path().join("project");
    std::fs::create_dir_all(project.join("sub")).expect("mkdir");
    let secret = dir.path().join("secret.study");
    std::fs::write(&secret, "SECRET-LINE not a study\n").expect("write");
    std::os::unix::fs::symlink(&secret, project.join("link.study")).expect("symlink");
    let unit = "generator G { rating 1 MVA }\n";
    std::fs::write(project.join("sub/unit.study"), unit).expect("write");
    let cases = [
        ("up.study", "use \"../secret.study\"\n"),
        ("passwd.study", "use \"../../../../../../../../../../etc/passwd\"\n"),
        ("absolute.study", &*format!("use \"{}\"\n", secret.display())),
        ("through_link.study", "use \"link.study\"\n"),
    ];
    for (file, text) in cases {
        std::fs::write(project.join(file), text).expect("write");
        let (r, _) = within_in(&project, 20, &["check", file]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{file}: {stderr}");
        assert!(
            stderr.contains("freqstudy::include_outside") && stderr.contains("--allow-outside"),
            "{file}: {stderr}"
        );
        assert!(
            !stderr.contains("SECRET") && !stderr.contains("root:"),
            "{file} echoed what it must not read: {stderr}"
        );
    }
    // Below the study's directory is inside; `--allow-outside` reads anywhere.
    std::fs::write(project.join("down.study"), "use \"sub/unit.study\"\n").expect("write");
    assert!(within_in(&project, 20, &["check", "down.study"]).0.status.success());
    let (r, _) = within_in(&project, 20, &["check", "--allow-outside", "up.study"]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("SECRET-LINE") && !stderr.contains("include_outside"), "{stderr}");
    // The study's directory is the file's, wherever the command runs from.
    let from_above = freqstudy(&["check", &project.join("down.study").to_string_lossy()]);
    assert!(from_above.status.success(), "{}", String::from_utf8_lossy(&from_above.stderr));
}

#[test]
fn thousands_of_diagnostics_are_printed_quickly_the_first_fifty_in_full() {
    let dir = tempfile::tempdir().expect("tempdir");
    let expects = "  expect * nadir(speed(H)) > 0.9 pu\n".repeat(20_000);
    std::fs::write(dir.path().join("expects.study"), one_unit("G", "speed(G)", &expects)).expect("write");
    let record = vec!["speed(H)"; 4000].join(" ");
    std::fs::write(dir.path().join("one_line.study"), one_unit("G", &record, "")).expect("write");
    for (file, n) in [("expects.study", 20_000), ("one_line.study", 4000)] {
        let (r, took) = within_in(dir.path(), 30, &["check", file]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{file}");
        assert!(took.as_secs_f64() < 10.0, "{file} took {took:?}");
        assert!(stderr.len() < 1 << 20, "{file}: {} bytes of diagnostics", stderr.len());
        let rest = n - freqstudy::diagnostic::SHOWN;
        let more = format!("… and {rest} more errors not shown: {rest} × freqstudy::unknown_name");
        assert!(stderr.contains(&more), "{file}: {}", &stderr[stderr.len().saturating_sub(400)..]);
        assert!(stderr.contains(&format!("{file}: {n} errors")), "{file}");
        let shown = stderr.lines().filter(|l| *l == "freqstudy::unknown_name").count();
        assert_eq!(shown, freqstudy::diagnostic::SHOWN, "{file}");
    }
}

/// A generated grid of `buses` buses, written to `dir`.
fn generated_grid(dir: &Path, buses: usize, seed: u64) -> PathBuf {
    let file = dir.join(format!("grid{buses}.study"));
    let f = file.to_string_lossy().into_owned();
    let r = freqstudy(&["generate", "grid", "--buses", &buses.to_string(), "--seed", &seed.to_string(), "-o", &f]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    file
}

#[test]
fn check_of_a_20000_bus_grid_takes_seconds_not_minutes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = generated_grid(dir.path(), 20_000, 1).to_string_lossy().into_owned();
    let (r, took) = within(60, &["check", &file]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(took.as_secs_f64() < 20.0, "check took {took:?}");
}

/// A square lattice of `n` buses with a light load at each and a voltage-holding unit on one
/// bus in 25: a network as plain as a network gets, its size the only thing that is large.
fn plain_lattice(dir: &Path, n: usize) -> PathBuf {
    use std::fmt::Write;
    let w = (n as f64).sqrt() as usize;
    let mut s = String::from("system \"plain lattice\" { frequency 50 Hz  base 100 MVA }\n");
    let units: Vec<usize> = (12..n).step_by(25).collect();
    for i in 0..n {
        let _ = writeln!(s, "bus B{i} 230 kV");
        let branch = "{ r 0.002 pu  x 0.02 pu  b 0.002 pu }";
        if (i + 1) % w != 0 && i + 1 < n {
            let _ = writeln!(s, "line L{i}_{} B{i} -- B{} {branch}", i + 1, i + 1);
        }
        if i + w < n {
            let _ = writeln!(s, "line L{i}_{} B{i} -- B{} {branch}", i + w, i + w);
        }
        if i % 25 == 12 {
            let _ = writeln!(s, "generator G{i} at B{i} {{ rating 100 MVA  qmax 60 Mvar  qmin -30 Mvar }}");
        } else {
            let _ = writeln!(s, "load D{i} at B{i} {{ p 0.5 MW  q 0.15 Mvar }}");
        }
    }
    let share = 0.5 * (n - units.len()) as f64 / units.len() as f64;
    let _ = writeln!(s, "dispatch base {{\n    slack G{}", units[units.len() / 2]);
    for g in &units {
        let _ = writeln!(s, "    G{g} {{ p {share:.3} MW  v 1.02 pu }}");
    }
    s.push_str("}\n");
    let path = dir.join("lattice.study");
    std::fs::write(&path, s).expect("write");
    path
}

#[test]
fn check_and_flow_of_a_50000_bus_network_take_seconds() {
    // Quadratic name lookups made `check` of 50 000 buses take 40 s; it is linear now.
    let dir = tempfile::tempdir().expect("tempdir");
    let file = plain_lattice(dir.path(), 50_000).to_string_lossy().into_owned();
    let (r, took) = within(60, &["check", &file]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(took.as_secs_f64() < 15.0, "check took {took:?}");
    let out = dir.path().join("out").to_string_lossy().into_owned();
    let (r, took) = within(60, &["flow", &file, "-o", &out]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).contains("largest mismatch"), "the flow is reported");
    assert!(took.as_secs_f64() < 20.0, "flow took {took:?}");
}

#[test]
#[ignore = "generates a 20 000-bus grid and solves its flow: a minute"]
fn flow_of_a_20000_bus_grid_is_bounded() {
    // `generate grid` finds no power flow past about 20 000 buses (30 000 and 40 000 with seed
    // 1, 50 000 with seeds 1 to 6 do not converge), so this is the largest generated grid.
    let dir = tempfile::tempdir().expect("tempdir");
    let file = generated_grid(dir.path(), 20_000, 1).to_string_lossy().into_owned();
    let out = dir.path().join("out").to_string_lossy().into_owned();
    let (r, took) = within(120, &["flow", &file, "-o", &out]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(took.as_secs_f64() < 40.0, "flow took {took:?}");
}

#[test]
fn import_refuses_to_write_over_its_own_input_and_leaves_it_intact() {
    let dir = tempfile::tempdir().expect("tempdir");
    let raw = dir.path().join("in.raw");
    let dyr = dir.path().join("in.dyr");
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/import");
    std::fs::copy(case.join("v33_case.raw"), &raw).expect("raw");
    std::fs::write(&dyr, "").expect("dyr");
    let link = dir.path().join("link.raw");
    std::os::unix::fs::symlink(&raw, &link).expect("symlink");
    let before = std::fs::read(&raw).expect("read");
    let (r, d, l) = (raw.to_string_lossy(), dyr.to_string_lossy(), link.to_string_lossy());
    for (args, target) in [
        (vec!["import", "psse", &*r, &*d, "-o", &*r], &*r),
        (vec!["import", "psse", &*r, &*d, "-o", &*d], &*d),
        (vec!["import", "psse", &*r, "-o", &*l], &*l),
        (vec!["import", "matpower", &*r, "-o", &*r], &*r),
    ] {
        let o = freqstudy(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?} wrote over {target}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("freqstudy::output_is_input"), "{args:?}");
    }
    assert_eq!(std::fs::read(&raw).expect("read"), before, "the RAW file changed");
}

#[test]
fn import_refuses_what_check_would_refuse_exits_1_and_writes_nothing() {
    // A TGOV1 droop of 0 and a BASFRQ of 0: the import used to write both (the second as
    // 50 Hz), and only a later `check` refused the first.
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("case.study");
    let o = out.to_string_lossy();
    for (raw, dyr, code) in [
        (
            "tests/import/v33_case.raw",
            Some("tests/bad/psse/dyr_refused_by_check_tgov1_r_zero.dyr"),
            "freqstudy::import_refused_by_check",
        ),
        ("tests/bad/psse/raw_out_of_range_basfrq_zero.raw", None, "freqstudy::import_out_of_range"),
    ] {
        let mut args = vec!["import", "psse", raw];
        args.extend(dyr);
        args.extend(["-o", &*o]);
        let r = freqstudy(&args);
        assert_eq!(r.status.code(), Some(1), "{args:?}");
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert!(stderr.contains(code), "{stderr}");
        assert!(!out.exists(), "{args:?} wrote the module");
    }
}

#[test]
fn an_empty_file_is_one_error_in_every_command_and_a_byte_order_mark_is_no_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let empty = dir.path().join("empty.study");
    std::fs::write(&empty, "\n# nothing but a comment\n\n").expect("write");
    let e = empty.to_string_lossy();
    for command in ["check", "run", "eig", "sweep", "tune", "flow"] {
        let o = freqstudy(&[command, &e]);
        assert_eq!(o.status.code(), Some(1), "{command} of an empty file");
        assert!(String::from_utf8_lossy(&o.stderr).contains("freqstudy::empty_file"), "{command}");
    }
    // A study written by an editor that puts a byte-order mark first reads as without it.
    let hygov = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/hygov");
    let unit = hygov.join("chrf_g1.study").display().to_string();
    let fig13 = std::fs::read_to_string(hygov.join("fig13.study"))
        .expect("fig13")
        .replace("use \"chrf_g1.study\"", &format!("use \"{unit}\""));
    let bom = dir.path().join("bom.study");
    std::fs::write(&bom, format!("\u{feff}{fig13}")).expect("write");
    let o = freqstudy(&["check", "--allow-outside", &bom.to_string_lossy()]);
    assert!(o.status.success(), "a byte-order mark refused:\n{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_tune_with_no_feasible_point_reports_no_optimum_names_the_constraint_and_exits_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("tune.study");
    // Without an event the speed deviation stays at 0: a nadir of at least +0.1 pu is never met.
    let text = format!(
        "{}\ntune impossible {{\n    study s\n    vary governor.Tr from 0.5 s to 5 s\n    minimize itae(speed(G))\n    subject_to nadir(speed(G)) >= 0.1 pu\n}}\n",
        common::unit_study(10.0, 10.0, "")
    );
    std::fs::write(&file, text).expect("write");
    let out = dir.path().join("out");
    let o = freqstudy(&["tune", &file.to_string_lossy(), "-o", &out.to_string_lossy()]);
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(stdout.contains("no feasible point"), "{stdout}");
    assert!(stderr.contains("has no optimum") && stderr.contains("nadir(speed(G)) >= 0.1"), "{stderr}");
}

/// A study `name` of `cases` plotted cases of the fig13 unit (r = 0.60, 0.61, …), `seconds`
/// long at 10 ms, whose load steps by `step` pu: each step gives other bytes in every trace.
fn fig13_cases_study(name: &str, cases: usize, seconds: u64, step: &str) -> String {
    use std::fmt::Write;
    let mut case_lines = String::new();
    for k in 0..cases {
        let _ = writeln!(case_lines, "    case c{k} {{ governor CHRF_G1 {{ r 0.{} }} }}", 60 + k);
    }
    format!(
        "use \"chrf_g1.study\"\nstudy {name} {{\n    isolated unit CHRF_G1 {{ H 1.435 s  KD 1  load 0.7 pu }}\n    \
         simulate {seconds} s step 10 ms\n    at 1 s load step +{step} pu\n    record speed(CHRF_G1) pm(CHRF_G1) gate(CHRF_G1)\n\
         {case_lines}    plot speed \"speed\" speed(CHRF_G1)\n}}\n"
    )
}

fn ten_case_study(step: &str) -> String {
    fig13_cases_study("ten", 10, 60, step)
}

/// Every file under `dir`, with its bytes, by path relative to `dir`.
fn contents(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    files_under(dir)
        .into_iter()
        .map(|p| (p.strip_prefix(dir).expect("under dir").to_path_buf(), std::fs::read(&p).expect("read")))
        .collect()
}

/// The kill loop of docs/reliability.md, "Nothing lost": `kills` runs of two alternating
/// variants of a ten-case study into one directory, each killed (SIGKILL) at a pseudo-random
/// time — half anywhere in the run, half just after its staging directory appears, so that
/// many land while files are being written. After every kill the study's directory must be
/// exactly one complete run, A's or B's, with no temporary inside it; what a killed writer
/// leaves beside it is hidden and removed by the next run. Returns how many kills landed
/// while writing.
fn kill_loop(kills: usize) -> usize {
    let tmp = tempfile::tempdir().expect("tempdir");
    std::fs::copy("scenarios/hygov/chrf_g1.study", tmp.path().join("chrf_g1.study")).expect("copy");
    let variants = ["0.1", "0.12"].map(|step| {
        let path = tmp.path().join(format!("ten_{step}.study"));
        std::fs::write(&path, ten_case_study(step)).expect("write");
        path.to_string_lossy().into_owned()
    });
    let run_to = |study: &str, out: &Path| {
        let r = freqstudy(&["run", study, "-o", &out.to_string_lossy()]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    };
    let started = std::time::Instant::now();
    let refs = variants.clone().map(|v| {
        let out = tmp.path().join(format!("ref{}", v.len()));
        run_to(&v, &out);
        contents(&out.join("ten"))
    });
    let full_run = started.elapsed().as_secs_f64() / 2.0;
    assert_ne!(refs[0], refs[1]);
    let out = tmp.path().join("out");
    run_to(&variants[0], &out);
    let staging = |out: &Path| {
        std::fs::read_dir(out)
            .expect("out")
            .flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with(".ten.staging-"))
    };
    let (mut seed, mut while_writing) = (0x2545_f491_4f6c_dd1du64, 0);
    for k in 0..kills {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        let fraction = (seed >> 11) as f64 / (1u64 << 53) as f64;
        let mut child = spawn_quiet(&["run", &variants[k % 2], "-o", &out.to_string_lossy()]);
        let spawned = std::time::Instant::now();
        if k % 2 == 0 {
            std::thread::sleep(std::time::Duration::from_secs_f64(fraction * 1.2 * full_run));
        } else {
            while !staging(&out) && spawned.elapsed().as_secs_f64() < 4.0 * full_run + 5.0 {
                std::thread::sleep(std::time::Duration::from_micros(200));
            }
            std::thread::sleep(std::time::Duration::from_secs_f64(fraction * 0.02));
        }
        let _ = child.kill();
        let _ = child.wait();
        if staging(&out) {
            while_writing += 1;
        }
        let now = contents(&out.join("ten"));
        assert!(now == refs[0] || now == refs[1], "kill {k}: the directory mixes two runs or is incomplete");
        for e in std::fs::read_dir(&out).expect("out").flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            assert!(
                name == "ten" || name == ".ten.lock" || name.starts_with(".ten.staging-"),
                "kill {k}: unexpected `{name}` in the output directory"
            );
        }
    }
    run_to(&variants[1], &out);
    assert_eq!(contents(&out.join("ten")), refs[1]);
    assert!(!staging(&out), "the next run removes what killed runs left");
    while_writing
}

/// The loop of issue 16: 100 kills; a few seconds.
#[test]
fn killed_runs_never_leave_a_directory_that_mixes_two_runs() {
    let while_writing = kill_loop(100);
    eprintln!("{while_writing} of 100 kills landed while the outputs were written");
    assert!(while_writing > 0, "no kill landed while writing: the loop proves nothing");
}

#[test]
fn a_second_run_into_a_directory_being_written_is_refused_and_the_first_finishes() {
    let tmp = tempfile::tempdir().expect("tempdir");
    std::fs::copy("scenarios/hygov/chrf_g1.study", tmp.path().join("chrf_g1.study")).expect("copy");
    let study = tmp.path().join("ten.study");
    std::fs::write(&study, ten_case_study("0.1").replace("simulate 60 s", "simulate 600 s")).expect("write");
    let (s, out) = (study.to_string_lossy().into_owned(), tmp.path().join("out"));
    let o = out.to_string_lossy().into_owned();
    let first = spawn_quiet(&["run", &s, "-o", &o]);
    // The lock file appears once the first run holds the lock (it takes it before anything else).
    let lock = out.join(".ten.lock");
    let waited = std::time::Instant::now();
    while !lock.exists() && waited.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    std::thread::sleep(std::time::Duration::from_millis(20));
    let second = freqstudy(&["run", &s, "-o", &o]);
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("freqstudy::output_locked"), "{stderr}");
    assert!(stderr.contains("another freqstudy command is writing"), "{stderr}");
    let done = first.wait_with_output().expect("first run");
    assert!(done.status.success());
    assert_eq!(files_under(&out.join("ten")).len(), 10 + 4 + 1, "ten traces, summary, log, expects, source, the plot");
    // Another study's directory is not locked by it.
    let other = freqstudy(&["run", "scenarios/hygov/fig13.study", "-o", &o]);
    assert!(other.status.success());
}

#[test]
fn run_of_one_case_replaces_the_directory_says_so_and_keeps_eig() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let o = tmp.path().to_string_lossy().into_owned();
    assert!(freqstudy(&["run", "scenarios/hygov/fig13.study", "-o", &o]).status.success());
    assert!(freqstudy(&["eig", "scenarios/hygov/fig13.study", "-o", &o]).status.success());
    std::fs::write(tmp.path().join("fig13/.rt085_tr11.csv.tmp-4242"), "left by a killed run").expect("write");
    let r = freqstudy(&["run", "scenarios/hygov/fig13.study", "-o", &o, "--case", "rt060_tr12"]);
    assert!(r.status.success());
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(stdout.contains("the directory holds case `rt060_tr12` alone"), "{stdout}");
    let names: Vec<String> = files_under(&tmp.path().join("fig13"))
        .iter()
        .map(|p| p.file_name().expect("name").to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "eig.csv",
            "expects.csv",
            "fig13_speed.svg",
            "fig14_power.svg",
            "log.csv",
            "rt060_tr12.csv",
            "source.study",
            "summary.csv"
        ]
    );
    let summary = std::fs::read_to_string(tmp.path().join("fig13/summary.csv")).expect("summary");
    assert!(!summary.contains("rt085_tr11"), "the summary is of this run's case alone");
}

/// `long.study` of `cases` plotted fig13 cases, `seconds` long, in a new temporary directory.
fn long_study(cases: usize, seconds: u64) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().expect("tempdir");
    std::fs::copy("scenarios/hygov/chrf_g1.study", tmp.path().join("chrf_g1.study")).expect("copy");
    let study = tmp.path().join("long.study");
    std::fs::write(&study, fig13_cases_study("long", cases, seconds, "0.1")).expect("write");
    (tmp, study)
}

#[test]
fn a_study_whose_traces_would_not_fit_in_memory_is_refused_with_what_it_needs() {
    // Ten plotted cases of 10⁷ steps: about 7.4 GB of traces, past the 4 GB of the defaults.
    let (_tmp, study) = long_study(10, 100_000);
    let s = study.to_string_lossy().into_owned();
    let r = freqstudy(&["check", &s]);
    assert_eq!(r.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("freqstudy::too_large"), "{stderr}");
    assert!(stderr.contains("the traces of study `long` would take 7.4 GB"), "{stderr}");
    assert!(stderr.contains("10 cases × 10000001 steps × 3 channels"), "{stderr}");
    assert!(stderr.contains("or pass `--allow-large`"), "{stderr}");
    assert!(freqstudy(&["check", "--allow-large", &s]).status.success());
}

#[cfg(unix)]
#[test]
fn under_an_address_space_limit_the_trace_bound_follows_it_and_says_so() {
    // The run of the issue: 12 cases × 2·10⁶ steps (1.1 GB resident) under a 700 MB
    // `ulimit -v` aborted in an allocation (exit 134, no diagnostic); with the plots' copies and
    // one case's text it needs 1.7 GB.
    let (tmp, study) = long_study(12, 20_000);
    let script = format!(
        "ulimit -v 700000 && exec '{}' run '{}' -o '{}'",
        env!("CARGO_BIN_EXE_freqstudy"),
        study.display(),
        tmp.path().join("out").display()
    );
    let r = Command::new("sh").args(["-c", &script]).output().expect("sh");
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("freqstudy::too_large") && stderr.contains("would take 1.7 GB"), "{stderr}");
    let help = stderr.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(help.contains("at most 0.36 GB of traces per study run"), "{stderr}");
    assert!(help.contains("raise the address-space limit of 0.72 GB (`ulimit -v`)"), "{stderr}");
    assert!(!tmp.path().join("out/long").exists(), "nothing written");
}
