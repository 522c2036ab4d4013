//! `freqstudy diff` (docs/review.md): what moved between two versions of a study, its exit
//! status, and every kind of side (a study file, an output directory, `REV:path`).

mod common;

use common::freqstudy;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `fig13.study` and its unit copied into `dir`, the unit's governor of case rt085_tr11
/// retuned by `edit`.
fn fig13_in(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    std::fs::copy("scenarios/hygov/chrf_g1.study", dir.join("chrf_g1.study")).expect("copy");
    let text = std::fs::read_to_string("scenarios/hygov/fig13.study").expect("fig13");
    let path = dir.join(name);
    std::fs::write(&path, edit(text)).expect("write");
    path
}

fn diff(args: &[&str]) -> (Option<i32>, String, String) {
    let mut all = vec!["diff"];
    all.extend(args);
    let r: Output = freqstudy(&all);
    (r.status.code(), String::from_utf8_lossy(&r.stdout).into_owned(), String::from_utf8_lossy(&r.stderr).into_owned())
}

const OPTIMUM: &str = "governor CHRF_G1 { r 0.85  Tr 1.1 s }";

/// fig13 as shipped (`a.study`) and with its optimum case retuned to r 0.72, Tr 5 s
/// (`b.study`), in `dir`.
fn retuned_pair(dir: &Path) -> (PathBuf, PathBuf) {
    let a = fig13_in(dir, "a.study", |t| t);
    let b = fig13_in(dir, "b.study", |t| t.replace(OPTIMUM, "governor CHRF_G1 { r 0.72  Tr 5.0 s }"));
    (a, b)
}

#[test]
fn the_same_study_twice_is_no_change_and_exit_0() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let a = fig13_in(tmp.path(), "a.study", |t| t);
    let b = fig13_in(tmp.path(), "b.study", |t| t);
    let (code, out, err) = diff(&[&a.to_string_lossy(), &b.to_string_lossy()]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.contains("no change"), "{out}");
}

#[test]
fn a_retuned_governor_moves_its_case_names_the_parameters_and_flips_an_expect() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (a, b) = retuned_pair(tmp.path());
    let (code, out, err) = diff(&[&a.to_string_lossy(), &b.to_string_lossy()]);
    assert_eq!(code, Some(1), "{out}{err}");
    // The nadir against two independent runs of the two tunings.
    let nadir = |path: &Path| -> f64 {
        let o = tmp.path().join("out").join(path.file_stem().expect("stem"));
        let r = freqstudy(&["run", &path.to_string_lossy(), "-o", &o.to_string_lossy()]);
        assert!(r.status.success() || r.status.code() == Some(4));
        let summary = std::fs::read_to_string(o.join("fig13/summary.csv")).expect("summary");
        let row = summary.lines().find(|l| l.starts_with("rt085_tr11,speed(CHRF_G1)")).expect("row").to_string();
        row.split(',').nth(4).expect("nadir").parse().expect("number")
    };
    let (old, new) = (nadir(&a), nadir(&b));
    let line = out.lines().find(|l| l.contains("rt085_tr11") && l.contains(" nadir ")).expect("the nadir row");
    let cells: Vec<&str> = line.split_whitespace().collect();
    // Printed to five significant digits.
    let printed = |k: usize| cells[k].parse::<f64>().expect("a number");
    assert!((printed(4) - old).abs() <= 5e-5 * old.abs(), "{old}: {line}");
    assert!((printed(5) - new).abs() <= 5e-5 * new.abs(), "{new}: {line}");
    assert!(new > old, "a slower governor with less temporary droop… {old} → {new}");
    assert!(cells[6].starts_with('+'), "the change has the sign of new − old: {line}");
    assert!(!out.contains("rt060_tr12  speed"), "an untouched case did not move:\n{out}");
    assert!(out.contains("expect flipped: rt085_tr11 final(speed(CHRF_G1))"), "{out}");
    assert!(out.contains("governor.params.r") && out.contains("0.85") && out.contains("0.72"), "{out}");
    assert!(out.contains("governor.params.Tr"), "{out}");
}

#[test]
fn renamed_added_and_removed_cases_are_reported_as_such() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let a = fig13_in(tmp.path(), "a.study", |t| t);
    let b = fig13_in(tmp.path(), "b.study", |t| {
        t.replace("case rt085_tr11 ", "case optimum ")
            .replace("of rt085_tr11", "of optimum")
            .replace(
                "    case rt100_tr12 \"r = 1.00, Tr = 1.2 s\" colour blue { governor CHRF_G1 { r 1.00  Tr 1.2 s } }\n",
                "",
            )
            .replace(
                "    case rt110_tr10",
                "    case rt070_tr10 \"r = 0.70\" { governor CHRF_G1 { r 0.70  Tr 1.0 s } }\n    case rt110_tr10",
            )
    });
    let (code, out, err) = diff(&[&a.to_string_lossy(), &b.to_string_lossy()]);
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(out.contains("cases added: rt070_tr10"), "{out}");
    assert!(out.contains("cases removed: rt100_tr12"), "{out}");
    assert!(out.contains("cases renamed (same results): rt085_tr11 → optimum"), "{out}");
}

#[test]
fn a_relay_stage_that_operates_only_in_the_new_version_appears() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string("tests/network/ufls.study").expect("ufls");
    let (a, b) = (tmp.path().join("a.study"), tmp.path().join("b.study"));
    std::fs::write(&a, &text).expect("write");
    std::fs::write(&b, text.replace("stage 49.5 Hz for 4 s shed 30 %", "stage 49.5 Hz for 1 s shed 30 %"))
        .expect("write");
    let (code, out, err) = diff(&[&a.to_string_lossy(), &b.to_string_lossy()]);
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(out.contains("operation appeared: with_shedding SLOW3 stage 1 → LD3"), "{out}");
    assert!(out.contains("mw_shed"), "the MW shed moved: {out}");
}

#[test]
fn an_output_directory_compares_alike_with_the_study_that_wrote_it() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let a = fig13_in(tmp.path(), "fig13.study", |t| t);
    let out = tmp.path().join("out");
    let r = freqstudy(&["run", &a.to_string_lossy(), "-o", &out.to_string_lossy()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for dir in [out.clone(), out.join("fig13")] {
        let (code, stdout, err) = diff(&[&dir.to_string_lossy(), &a.to_string_lossy()]);
        assert_eq!(code, Some(0), "{}: {stdout}{err}", dir.display());
        assert!(stdout.contains("no change"), "{stdout}");
    }
}

fn git(dir: &Path, args: &[&str]) {
    let r = Command::new("git").args(args).current_dir(dir).output().expect("git");
    assert!(r.status.success(), "git {args:?}: {}", String::from_utf8_lossy(&r.stderr));
}

/// A fixture repository: fig13 committed, then retuned and committed again.
fn repository() -> tempfile::TempDir {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path();
    git(dir, &["init", "-q"]);
    git(dir, &["config", "user.email", "review@example.org"]);
    git(dir, &["config", "user.name", "Review"]);
    std::fs::create_dir_all(dir.join("studies")).expect("mkdir");
    fig13_in(&dir.join("studies"), "fig13.study", |t| t);
    git(dir, &["add", "."]);
    git(dir, &["commit", "-qm", "fig13"]);
    fig13_in(&dir.join("studies"), "fig13.study", |t| t.replace(OPTIMUM, "governor CHRF_G1 { r 0.60  Tr 1.2 s }"));
    git(dir, &["commit", "-qam", "retune"]);
    tmp
}

#[test]
fn revisions_of_a_repository_are_compared_with_their_own_includes() {
    let repo = repository();
    let r = Command::new(env!("CARGO_BIN_EXE_freqstudy"))
        .args(["diff", "HEAD~1:studies/fig13.study", "HEAD:studies/fig13.study"])
        .current_dir(repo.path())
        .output()
        .expect("runs");
    let out = String::from_utf8_lossy(&r.stdout);
    assert_eq!(r.status.code(), Some(1), "{out}{}", String::from_utf8_lossy(&r.stderr));
    assert!(out.contains("freqstudy diff HEAD~1:studies/fig13.study → HEAD:studies/fig13.study"), "{out}");
    assert!(out.contains("rt085_tr11") && out.contains("governor.params.r"), "{out}");
    // The same revision on both sides: no change.
    let r = Command::new(env!("CARGO_BIN_EXE_freqstudy"))
        .args(["diff", "HEAD:studies/fig13.study", "HEAD:studies/fig13.study"])
        .current_dir(repo.path())
        .output()
        .expect("runs");
    assert_eq!(r.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&r.stdout).contains("no change"));
}

#[test]
fn a_revision_or_path_that_does_not_exist_is_a_clear_error_and_exit_2() {
    let repo = repository();
    for (args, says) in [
        (
            ["diff", "HEAD~5:studies/fig13.study", "HEAD:studies/fig13.study"],
            "`HEAD~5` is not a revision of this repository",
        ),
        (
            ["diff", "HEAD:studies/nothing.study", "HEAD:studies/fig13.study"],
            "`studies/nothing.study` does not exist at revision `HEAD`",
        ),
    ] {
        let r =
            Command::new(env!("CARGO_BIN_EXE_freqstudy")).args(args).current_dir(repo.path()).output().expect("runs");
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert!(err.contains("freqstudy::revision_not_found") && err.contains(says), "{err}");
    }
}

#[test]
fn markdown_output_is_a_table_a_ci_summary_can_show() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (a, b) = retuned_pair(tmp.path());
    let (code, out, _) = diff(&["--markdown", &a.to_string_lossy(), &b.to_string_lossy()]);
    assert_eq!(code, Some(1));
    assert!(out.contains("## freqstudy diff"), "{out}");
    assert!(out.contains("| case | channel | metric | unit | old | new | change |"), "{out}");
    assert!(out.contains("|---|---|---|---|---:|---:|---:|"), "{out}");
}

#[test]
fn overlay_plots_are_written_for_the_moved_case_alone() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (a, b) = retuned_pair(tmp.path());
    let plots = tmp.path().join("plots");
    let (code, out, err) = diff(&[&a.to_string_lossy(), &b.to_string_lossy(), "-o", &plots.to_string_lossy()]);
    assert_eq!(code, Some(1), "{out}{err}");
    let mut files: Vec<String> = std::fs::read_dir(plots.join("fig13"))
        .expect("plots written")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["rt085_tr11.gate_CHRF_G1.svg", "rt085_tr11.pm_CHRF_G1.svg", "rt085_tr11.speed_CHRF_G1.svg"]);
    let svg = std::fs::read_to_string(plots.join("fig13/rt085_tr11.speed_CHRF_G1.svg")).expect("svg");
    assert!(svg.contains(">\nold\n</text>") && svg.contains(">\nnew\n</text>"), "a legend of both");
    // The old trace, dashed, is drawn as many short polylines; the new as one per piece.
    assert!(svg.matches("<polyline").count() > 50, "the old trace is dashed");
}

#[test]
fn the_ci_review_script_writes_the_markdown_summary_of_a_pull_request() {
    let repo = tempfile::tempdir().expect("tempdir");
    let dir = repo.path();
    git(dir, &["init", "-q", "-b", "main"]);
    git(dir, &["config", "user.email", "review@example.org"]);
    git(dir, &["config", "user.name", "Review"]);
    std::fs::create_dir_all(dir.join("studies")).expect("mkdir");
    fig13_in(&dir.join("studies"), "fig13.study", |t| t);
    git(dir, &["add", "."]);
    git(dir, &["commit", "-qm", "fig13"]);
    git(dir, &["checkout", "-qb", "retune"]);
    fig13_in(&dir.join("studies"), "fig13.study", |t| t.replace(OPTIMUM, "governor CHRF_G1 { r 0.60  Tr 1.2 s }"));
    git(dir, &["commit", "-qam", "retune the optimum"]);
    let summary = dir.join("summary.md");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("ci/github/review.sh");
    let r = Command::new("sh")
        .arg(&script)
        .current_dir(dir)
        .env("BASE", "main")
        .env("FREQSTUDY", env!("CARGO_BIN_EXE_freqstudy"))
        .env("GITHUB_STEP_SUMMARY", &summary)
        .output()
        .expect("sh");
    let md = std::fs::read_to_string(&summary).unwrap_or_default();
    assert_eq!(r.status.code(), Some(1), "{md}{}", String::from_utf8_lossy(&r.stderr));
    assert!(md.contains("## freqstudy diff main:studies/fig13.study → HEAD:studies/fig13.study"), "{md}");
    assert!(md.contains("| case | channel | metric | unit | old | new | change |"), "{md}");
    assert!(md.contains("| rt085_tr11 | speed(CHRF_G1) | nadir |"), "{md}");
    assert!(!md.contains("canonical layout"), "fig13 is formatted: {md}");
}

#[test]
fn the_html_page_holds_the_tables_and_the_overlays_in_one_file() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (a, b) = retuned_pair(tmp.path());
    let page = tmp.path().join("diff.html");
    let (code, out, err) = diff(&[&a.to_string_lossy(), &b.to_string_lossy(), "--html", &page.to_string_lossy()]);
    assert_eq!(code, Some(1), "{out}{err}");
    let html = std::fs::read_to_string(&page).expect("page written");
    assert!(html.starts_with("<!DOCTYPE html>") && html.ends_with("</html>\n"));
    assert!(
        html.contains("<th class=\"text\">case</th>") && html.contains("<td class=\"text\">rt085_tr11</td>"),
        "{html}"
    );
    assert_eq!(html.matches("<svg").count(), 3, "the three channels of the moved case, inline");
    assert!(html.contains("expect flipped: rt085_tr11"), "the flipped verdict");
    assert!(!html.contains("src=\"") && !html.contains("href=\""), "self-contained");
}
