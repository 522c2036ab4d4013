//! `freqstudy test`: every study of every scenario file under a directory, run and compared
//! with its golden traces; `--bless` rewrites them (docs/testing.md).

use super::Selection;
use crate::diagnostic::render_all;
use crate::ir::Study;
use crate::report::{golden, write_atomic};
use crate::results::{CaseError, CaseRun, expect};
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
    describe(&st.name, case, &golden::compare(st, trace, &text))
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
