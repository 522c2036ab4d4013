//! `freqstudy diff OLD NEW` (docs/review.md): each side is a study file (run now), an output
//! directory of `run` (read as written), or `REV:path`, a study file at a git revision (the
//! revision's tree is unpacked into a temporary directory with `git archive`, so its includes
//! are of the same revision, and run). Both sides become the files a run writes; the
//! comparison itself is `results::diff`.

use super::Selection;
use crate::diagnostic::Diag;
use crate::ir::{Ir, Study};
use crate::limits::Limits;
use crate::report;
use crate::results::diff::{self, ParamChange, StudyDiff, StudyOutputs};
use crate::results::{StudyRun, expect};
use crate::source::SourceMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One side of a diff, as written on the command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SideSpec {
    /// A study file, run now.
    File(PathBuf),
    /// An output directory: `DIR` of `run -o DIR`, or one study's `DIR/<study>`.
    Dir(PathBuf),
    /// A study file at a git revision: `REV:path`.
    Revision {
        /// The revision (`origin/main`, `HEAD~1`, a commit).
        rev: String,
        /// The path, relative to the current directory.
        path: PathBuf,
    },
}

impl SideSpec {
    /// Reads a side: an existing directory or file is one; otherwise `REV:path`.
    pub fn parse(s: &str) -> SideSpec {
        let p = Path::new(s);
        if p.is_dir() {
            return SideSpec::Dir(p.to_path_buf());
        }
        match s.split_once(':') {
            Some((rev, path)) if !p.exists() && !rev.is_empty() => {
                SideSpec::Revision { rev: rev.to_string(), path: PathBuf::from(path) }
            }
            _ => SideSpec::File(p.to_path_buf()),
        }
    }
}

impl std::fmt::Display for SideSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SideSpec::File(p) | SideSpec::Dir(p) => write!(f, "{}", p.display()),
            SideSpec::Revision { rev, path } => write!(f, "{rev}:{}", path.display()),
        }
    }
}

/// A side, loaded: each study's outputs and the IR (as `emit ir` writes it) when it could be
/// had (an output directory whose source no longer lowers has none).
#[derive(Debug, Clone)]
pub struct Side {
    /// As written on the command line.
    pub label: String,
    /// Each study's outputs.
    pub studies: Vec<StudyOutputs>,
    /// The IR as JSON.
    pub ir: Option<serde_json::Value>,
}

/// Why a side could not be loaded.
#[derive(Debug)]
pub enum SideError {
    /// Diagnostics of its study file, with the sources to render them.
    Input(Vec<Diag>, SourceMap),
    /// Anything else (a revision that does not exist, an unreadable directory), as a diagnostic.
    Other(Diag),
}

/// Loads one side; `progress` is told of each case run.
pub fn load(spec: &SideSpec, limits: &Limits, progress: &(dyn Fn(usize) + Sync)) -> Result<Side, SideError> {
    let label = spec.to_string();
    match spec {
        SideSpec::File(path) => run_file(path, label, limits, progress),
        SideSpec::Dir(dir) => read_dir(dir, label, limits),
        SideSpec::Revision { rev, path } => {
            let tree = unpack(rev, path)?;
            let root = tree.path().join(git_prefix()?).join(path);
            run_file(&root, label, limits, progress)
        }
    }
}

/// What two sides differ in.
#[derive(Debug, Clone, Default)]
pub struct Compared {
    /// The studies of both sides, compared.
    pub studies: Vec<StudyDiff>,
    /// The studies of one side only: (name, true when in the new side).
    pub lone: Vec<(String, bool)>,
    /// The parameters that changed.
    pub params: Vec<ParamChange>,
}

/// Compares two loaded sides: studies matched by name, and the parameters.
pub fn compare(old: &Side, new: &Side) -> Compared {
    let studies = new
        .studies
        .iter()
        .filter_map(|n| old.studies.iter().find(|o| o.study == n.study).map(|o| diff::compare(o, n)))
        .collect();
    let mut lone = Vec::new();
    for (side, other, added) in [(old, new, false), (new, old, true)] {
        for st in side.studies.iter().filter(|st| !other.studies.iter().any(|o| o.study == st.study)) {
            lone.push((st.study.clone(), added));
        }
    }
    let params = match (&old.ir, &new.ir) {
        (Some(a), Some(b)) => diff::parameters(a, b),
        _ => Vec::new(),
    };
    Compared { studies, lone, params }
}

fn run_file(path: &Path, label: String, limits: &Limits, progress: &(dyn Fn(usize) + Sync)) -> Result<Side, SideError> {
    let checked = super::check_within(path, limits);
    let Some(ir) = checked.ir else { return Err(SideError::Input(checked.diags, checked.sources)) };
    let runs = match super::run(&ir, &Selection::default(), progress) {
        Ok(r) => r,
        Err(d) => return Err(SideError::Input(vec![d], checked.sources)),
    };
    let studies = runs.iter().map(|r| outputs_of_run(&ir.studies[r.study], r, &checked.sources)).collect();
    Ok(Side { label, studies, ir: serde_json::to_value(&ir).ok() })
}

/// What `run` would write of a study, as the comparison reads it.
fn outputs_of_run(st: &Study, run: &StudyRun, sources: &SourceMap) -> StudyOutputs {
    let checked = expect::check(st, run);
    let events = run
        .cases
        .iter()
        .filter(|cr| !cr.operations.is_empty())
        .map(|cr| (st.cases[cr.case].name.clone(), report::csv_out::events_csv(&cr.operations)))
        .collect();
    let traces =
        run.cases.iter().filter_map(|cr| Some((st.cases[cr.case].name.clone(), report::trace_text(st, cr)?))).collect();
    StudyOutputs {
        study: st.name.clone(),
        step: st.step,
        tolerances: tolerances(st),
        summary: report::summary_text(st, run),
        expects: Some(report::expect::csv(st, &checked, sources)),
        events,
        traces,
    }
}

/// Each channel's tolerance by its name.
pub(super) fn tolerances(st: &Study) -> std::collections::BTreeMap<String, crate::ir::Tolerance> {
    st.channels.iter().zip(&st.tolerances).map(|(c, t)| (c.name.clone(), *t)).collect()
}

/// An output directory: one study's (it holds `summary.csv`) or a `-o` directory of several.
fn read_dir(dir: &Path, label: String, limits: &Limits) -> Result<Side, SideError> {
    let unreadable = |why: String| {
        SideError::Other(
            Diag::error("freqstudy::file_unreadable", format!("cannot read the outputs in `{}`: {why}", dir.display()))
                .help("give an output directory of `run` (it holds `summary.csv`, or folders that do) or a study file"),
        )
    };
    let mut study_dirs: Vec<PathBuf> = if dir.join("summary.csv").is_file() {
        vec![dir.to_path_buf()]
    } else {
        let entries = std::fs::read_dir(dir).map_err(|e| unreadable(e.to_string()))?;
        entries.flatten().map(|e| e.path()).filter(|p| p.join("summary.csv").is_file()).collect()
    };
    study_dirs.sort();
    if study_dirs.is_empty() {
        return Err(unreadable("no `summary.csv` in it or in a folder of it".into()));
    }
    let ir = ir_of_outputs(&study_dirs[0], limits);
    let mut studies = Vec::new();
    for d in &study_dirs {
        studies.push(outputs_of_dir(d, ir.as_ref()).map_err(|e| unreadable(e.to_string()))?);
    }
    Ok(Side { label, studies, ir: ir.and_then(|ir| serde_json::to_value(&ir).ok()) })
}

fn outputs_of_dir(d: &Path, ir: Option<&Ir>) -> std::io::Result<StudyOutputs> {
    let name = d.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let read = |f: &str| std::fs::read_to_string(d.join(f));
    let (mut events, mut traces) = (std::collections::BTreeMap::new(), std::collections::BTreeMap::new());
    for entry in std::fs::read_dir(d)?.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        if let Some(case) = file.strip_suffix(".events.csv") {
            events.insert(case.to_string(), std::fs::read_to_string(entry.path())?);
        } else if let Some(case) = file.strip_suffix(".failed.csv").or_else(|| file.strip_suffix(".csv"))
            && !crate::ir::RESERVED_CASE_NAMES.contains(&case)
        {
            traces.insert(case.to_string(), std::fs::read_to_string(entry.path())?);
        }
    }
    let study = ir.and_then(|ir| ir.studies.iter().find(|s| s.name == name));
    Ok(StudyOutputs {
        study: name,
        step: study.map_or(0.0, |s| s.step),
        tolerances: study.map(tolerances).unwrap_or_default(),
        summary: read("summary.csv")?,
        expects: read("expects.csv").ok(),
        events,
        traces,
    })
}

/// The IR of the source a run kept (`source.study`: each file after a `# file: NAME` line).
fn ir_of_outputs(d: &Path, limits: &Limits) -> Option<Ir> {
    let text = std::fs::read_to_string(d.join(report::html::SOURCE_FILE)).ok()?;
    let files: Vec<crate::source::SourceFile> = report::html::sources_of_text(&text)
        .into_iter()
        .map(|(name, body)| crate::source::SourceFile::new(name.clone(), Path::new(&name), body))
        .collect();
    let mut sources = SourceMap::new();
    let module = crate::syntax::load_copies(&files, &mut sources).ok()?;
    crate::ir::lower_within(&module, limits).0
}

fn git_error(what: String, help: &str) -> SideError {
    SideError::Other(Diag::error("freqstudy::revision_not_found", what).help(help.to_string()))
}

fn git(args: &[&str]) -> Result<std::process::Output, SideError> {
    Command::new("git")
        .args(args)
        .output()
        .map_err(|e| git_error(format!("cannot run git: {e}"), "`REV:path` needs git on the PATH"))
}

/// The current directory relative to the repository's top (`git rev-parse --show-prefix`).
fn git_prefix() -> Result<PathBuf, SideError> {
    let out = git(&["rev-parse", "--show-prefix"])?;
    if !out.status.success() {
        return Err(git_error(
            "the current directory is not in a git repository".into(),
            "run `freqstudy diff REV:path …` inside the repository the study is in",
        ));
    }
    Ok(PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()))
}

/// The tree of `rev`, unpacked into a temporary directory, once `rev:path` is known to exist.
fn unpack(rev: &str, path: &Path) -> Result<tempfile::TempDir, SideError> {
    let commit = format!("{rev}^{{commit}}");
    if !git(&["rev-parse", "--verify", "--quiet", &commit])?.status.success() {
        return Err(git_error(
            format!("`{rev}` is not a revision of this repository"),
            "name a branch, a tag or a commit (`git log --oneline` lists them), e.g. `HEAD~1:path`",
        ));
    }
    let object = format!("{rev}:./{}", path.display());
    if !git(&["cat-file", "-e", &object])?.status.success() {
        return Err(git_error(
            format!("`{}` does not exist at revision `{rev}`", path.display()),
            "the path is relative to the current directory; `git ls-tree -r --name-only REV` lists the files of a revision",
        ));
    }
    let dir = tempfile::tempdir().map_err(|e| {
        git_error(format!("cannot make a temporary directory: {e}"), "check the space in the temporary directory")
    })?;
    let archive = git(&["archive", "--format=tar", rev])?;
    let unpacked =
        Command::new("tar").args(["-x", "-C"]).arg(dir.path()).stdin(std::process::Stdio::piped()).spawn().and_then(
            |mut tar| {
                if let Some(mut stdin) = tar.stdin.take() {
                    std::io::Write::write_all(&mut stdin, &archive.stdout)?;
                }
                tar.wait()
            },
        );
    match unpacked {
        Ok(status) if status.success() && archive.status.success() => Ok(dir),
        _ => Err(git_error(format!("cannot unpack revision `{rev}`"), "`git archive REV | tar -x` must work here")),
    }
}
