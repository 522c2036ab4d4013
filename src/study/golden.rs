//! `freqstudy test`: every study of every scenario file under a directory, run and compared
//! with its golden traces; `--bless` rewrites them (docs/testing.md).

use super::Selection;
use crate::diagnostic::render_all;
use crate::ir::Study;
use crate::report::{self, golden, write_atomic};
use crate::results::diff::{self, StudyDiff, StudyOutputs};
use crate::results::{CaseError, CaseRun, expect};
use crate::solver::Trace;
use std::path::{Path, PathBuf};

/// What testing one scenario file found.
#[derive(Debug, Clone, Default)]
pub struct FileOutcome {
    /// The scenario file.
    pub file: PathBuf,
    /// Cases compared (or blessed).
    pub cases: usize,
    /// Golden files written (`--bless`).
    pub blessed: usize,
    /// Everything that failed, one readable paragraph each.
    pub problems: Vec<String>,
}

/// The `.study` files under `dir`, recursively, sorted. Symbolic links to directories are not
/// followed (two links to `.` would make the walk endless); a link to a file is read.
pub fn scenario_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else { return out };
    for e in entries.flatten() {
        let p = e.path();
        let Ok(kind) = e.file_type() else { continue };
        if kind.is_dir() {
            out.extend(scenario_files(&p));
        } else if !(kind.is_symlink() && p.is_dir()) && p.extension().is_some_and(|x| x == "study") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// The golden directory of a scenario file: `golden_root/<file relative to dir, no extension>`.
pub fn golden_dir(golden_root: &Path, dir: &Path, file: &Path) -> PathBuf {
    let rel = file.strip_prefix(dir).unwrap_or(file);
    golden_root.join(rel.with_extension(""))
}

/// [`test_file`] of every file, the files side by side (each also runs its cases side by side),
/// in the order given: a directory of small studies keeps both cores busy instead of one
/// file's few cases.
pub fn test_files(files: &[PathBuf], golden_of: impl Fn(&Path) -> PathBuf + Sync, bless: bool) -> Vec<FileOutcome> {
    use rayon::prelude::*;
    files.par_iter().map(|f| test_file(f, &golden_of(f), bless)).collect()
}

/// Runs every study declared in `file` and compares each case with `golden/<study>/<case>.csv`
/// (or writes it, with `bless`). `expect` failures count as problems too.
pub fn test_file(file: &Path, golden: &Path, bless: bool) -> FileOutcome {
    let mut o = FileOutcome { file: file.to_path_buf(), ..FileOutcome::default() };
    let c = super::check(file);
    let Some(ir) = c.ir else {
        o.problems.push(format!("does not check:\n{}", render_all(&c.diags, &c.sources)));
        return o;
    };
    let runs = match super::run(&ir, &Selection::default(), &|_| {}) {
        Ok(r) => r,
        Err(d) => {
            o.problems.push(render_all(&[d], &c.sources));
            return o;
        }
    };
    for r in &runs {
        let st = &ir.studies[r.study];
        for cr in &r.cases {
            if let Some(p) = case_against_golden(st, cr, &golden.join(&st.name), bless, &mut o) {
                o.problems.push(p);
            }
        }
        for e in expect::check(st, r).iter().filter(|e| e.verdict == expect::Verdict::Fail) {
            let ex = &st.expects[e.expect];
            let why = e.note.as_ref().map(|n| format!(" ({n})")).unwrap_or_default();
            o.problems.push(format!(
                "study {}, case {}: expect {} {} {:.6} failed: the value is {:.6}{why}",
                st.name,
                st.cases[ex.case].name,
                ex.metric.label,
                ex.relation.symbol(),
                e.target,
                e.value
            ));
        }
    }
    o
}

/// One case against its golden file. A run that fails (an unstable tuning of a study that
/// shows instability) has its trace up to the failure kept as `<case>.failed.csv`: that the
/// failure still happens, when, and how, is part of what is tested.
fn case_against_golden(st: &Study, cr: &CaseRun, dir: &Path, bless: bool, o: &mut FileOutcome) -> Option<String> {
    let case = &st.cases[cr.case].name;
    let (trace, failed_at) = match &cr.result {
        Ok(out) => (&out.trace, None),
        Err(CaseError::Solve(f, _)) => (&f.trace, Some(f.t)),
        Err(CaseError::Compile(d)) => return Some(format!("study {}, case {case}: {}", st.name, d.message)),
    };
    let (path, other) = if failed_at.is_some() {
        (dir.join(format!("{case}.failed.csv")), dir.join(format!("{case}.csv")))
    } else {
        (dir.join(format!("{case}.csv")), dir.join(format!("{case}.failed.csv")))
    };
    o.cases += 1;
    if let Err(e) = remove_review_files(dir, case) {
        return Some(format!("cannot remove the review files of {case} in {}: {e}", dir.display()));
    }
    if bless {
        let written =
            write_atomic(&path, golden::golden_csv(st, trace).as_bytes()).and_then(|()| remove_if_there(&other));
        return match written {
            Ok(()) => {
                o.blessed += 1;
                None
            }
            Err(e) => Some(format!("cannot write {}: {e}", path.display())),
        };
    }
    let Ok(text) = std::fs::read_to_string(&path) else {
        let why = match (failed_at, other.exists()) {
            (Some(t), true) => format!("the run failed at t = {t:.6} s; its golden run completed"),
            (None, true) => "the run completed; its golden run failed (see the .failed.csv golden file)".to_string(),
            _ => format!("no golden file {} (run `freqstudy test --bless` and review the new file)", path.display()),
        };
        return Some(format!("study {}, case {case}: {why}", st.name));
    };
    let comparison = golden::compare(st, trace, &text);
    let mut why = describe(&st.name, case, &comparison)?;
    why.push_str(&review(st, cr, trace, &text, &comparison, dir));
    Some(why)
}

/// What a reviewer of a failed case needs besides the divergence: the shape metrics of the
/// golden and the new trace (sampled at the golden rows) in the table `freqstudy diff` prints,
/// and, beside the golden file, the new run's golden file `<case>.new.csv` and an overlay
/// `<case>.new.<channel>.svg` of each channel that left its trace (every channel when the
/// files cannot be compared row by row). Blessing, or a pass, removes them.
fn review(st: &Study, cr: &CaseRun, trace: &Trace, text: &str, c: &golden::Comparison, dir: &Path) -> String {
    let case = &st.cases[cr.case].name;
    let (old, new) = golden::sides(st, trace, text);
    let units = st.channels.iter().map(|ch| (ch.name.clone(), ch.kind.unit().to_string())).collect();
    let frame = StudyOutputs {
        study: st.name.clone(),
        step: st.step,
        tolerances: super::diff::tolerances(st),
        ..StudyOutputs::default()
    };
    let t_d = cr.disturbance.as_ref().and_then(|d| d.t).unwrap_or(0.0);
    let d = StudyDiff {
        study: st.name.clone(),
        changes: diff::trace_changes(case, &old, &new, &units, t_d, &frame),
        ..StudyDiff::default()
    };
    let mut s = format!(
        "\nthe golden trace (old) and this run (new), sampled at the golden rows:\n{}",
        report::diff::study_text(&d)
    );
    let diverged: Vec<String> = match c {
        golden::Comparison::Diverged(ds) => ds.iter().map(|d| d.channel.clone()).collect(),
        _ => st.channels.iter().map(|ch| ch.name.clone()).collect(),
    };
    let plots = report::diff::case_overlays(&st.name, case, &old, &new, &|n| diverged.iter().any(|x| x == n));
    let mut files = vec![(format!("{case}.new.csv"), golden::golden_csv(st, trace))];
    files.extend(plots.into_iter().map(|(stem, svg)| (format!("{case}.new.{stem}.svg"), svg)));
    for (name, body) in &files {
        if let Err(e) = write_atomic(&dir.join(name), body.as_bytes()) {
            s.push_str(&format!("cannot write {}: {e}\n", dir.join(name).display()));
            return s;
        }
    }
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    s.push_str(&format!("wrote {} beside the golden file: {}", plural_files(files.len()), names.join(", ")));
    s
}

fn plural_files(n: usize) -> String {
    if n == 1 { "1 file".into() } else { format!("{n} files") }
}

/// Removes the `<case>.new.*` files an earlier failed test left beside the golden file.
fn remove_review_files(dir: &Path, case: &str) -> std::io::Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    let prefix = format!("{case}.new.");
    for e in entries.flatten() {
        if e.file_name().to_str().is_some_and(|n| n.starts_with(&prefix)) {
            remove_if_there(&e.path())?;
        }
    }
    Ok(())
}

fn remove_if_there(path: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

fn describe(study: &str, case: &str, c: &golden::Comparison) -> Option<String> {
    match c {
        golden::Comparison::Same => None,
        golden::Comparison::Mismatch(why) => Some(format!("study {study}, case {case}: {why}")),
        golden::Comparison::Diverged(ds) => Some(
            ds.iter()
                .map(|d| {
                    format!(
                        "study {study}, case {case}, channel {}: leaves its golden trace at t = {} s; worst error {:.3e} at t = {} s (allowed {:.3e})",
                        d.channel, d.first_t, d.worst.0, d.worst.1, d.allowed
                    )
                })
                .collect::<Vec<_>>()
                .join("\n"),
        ),
    }
}
