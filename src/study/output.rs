//! What `run` writes for one study: the files of `report::write_study`, then `expects.csv`,
//! the study's source (`source.study`) and, for a network study, the operating point
//! (`flow_buses.csv`). A sharded run (`--shard I/N`) writes its cases' files, its rows of
//! `summary.csv` and `log.csv`, and the manifest `merge` needs (`super::shard`).

use super::Selection;
use super::shard;
use crate::ir::{Config, Ir, Study};
use crate::report::{self, Written};
use crate::results::StudyRun;
use crate::results::expect::{self, Checked};
use crate::source::SourceMap;
use std::io;
use std::path::Path;

/// What was written for one study.
#[derive(Debug, Clone)]
pub struct Outputs {
    /// The files written and the cases that failed.
    pub written: Written,
    /// The study's `expect` statements, checked (`None` for a shard: `merge` checks them, as
    /// one may compare cases of different shards).
    pub checked: Option<Vec<Checked>>,
}

/// Writes a run of the study `run.study` under `dir/<study>/`: everything, or a shard's part
/// when `sel.shard` is set.
pub fn write(dir: &Path, ir: &Ir, sources: &SourceMap, sel: &Selection, run: &StudyRun) -> io::Result<Outputs> {
    let st = &ir.studies[run.study];
    if let Some(s) = sel.shard {
        let written = shard::write_study_shard(dir, ir, sources, sel, s, run)?;
        return Ok(Outputs { written, checked: None });
    }
    let mut written = report::write_study(dir, st, run)?;
    let checked = expect::check(st, run);
    write_study_files(&dir.join(&st.name), ir, sources, st, Some(&checked), &mut written)?;
    Ok(Outputs { written, checked: Some(checked) })
}

/// The files of a study that come from the module rather than from its cases: `expects.csv`
/// (given the checked expects), `source.study` and, for a network study, `flow_buses.csv`.
pub(super) fn write_study_files(
    base: &Path,
    ir: &Ir,
    sources: &SourceMap,
    st: &Study,
    checked: Option<&[Checked]>,
    written: &mut Written,
) -> io::Result<()> {
    let mut files = Vec::new();
    if let Some(checked) = checked {
        files.push(("expects.csv", report::expect::csv(st, checked, sources)));
    }
    files.push((report::html::SOURCE_FILE, report::html::sources_text(sources)));
    // The operating point of a network study, for its report.
    if let Some(Config::Network(n)) = st.cases.first().map(|c| &c.config)
        && let Ok(f) = super::flow::solve_dispatch(ir, n.dispatch)
    {
        files.push(("flow_buses.csv", report::flow::buses_csv(ir, &f)));
    }
    for (name, text) in files {
        let path = base.join(name);
        report::write_atomic(&path, text.as_bytes())?;
        written.files.push(path);
    }
    Ok(())
}
