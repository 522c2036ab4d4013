//! Batches split across machines (docs/cluster.md): `--shard I/N` runs the I-th of N slices
//! of each selected study's cases, of a sweep's grid points or of a tune's cases, and writes,
//! beside its part of the outputs, a manifest (`shard.json`); [`merge`] joins the shards'
//! directories into exactly the files the unsharded run writes.
//!
//! A slice is contiguous: shard I of N over n items holds items `⌊(I−1)·n/N⌋ … ⌊I·n/N⌋ − 1`
//! (sizes differ by at most one), so the shards' rows of `summary.csv`, `log.csv`,
//! `sweep.csv` and `tune.csv`, one after the other, are the unsharded file's rows. What
//! cannot be concatenated is made again from what the shards kept: the plots from the traces
//! as their CSV files hold them (`report::plot::Drawn`; the unsharded run draws from the same
//! numbers), the `expect` verdicts from the metric values each shard kept of its cases (exact,
//! as bit patterns), the module's own files (`source.study`, `flow_buses.csv`) from the
//! study's source, which every manifest carries and `merge` lowers again.

use super::Selection;
use super::output::write_study_files;
use crate::diagnostic::Diag;
use crate::ir::Ir;
use crate::limits::Limits;
use crate::report::plot::Drawn;
use crate::report::sweep::read_sweep_csv;
use crate::report::{self, StudyTables, Written, csv_out, write_atomic};
use crate::results::StudyRun;
use crate::results::expect::{self, Checked, Side};
use crate::results::frequency::Measured;
use crate::results::sweep::SweepResult;
use crate::results::tune::TunedCase;
use crate::source::{SourceFile, SourceMap};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// One slice of a batch: the `index`-th (from 1) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which slice, from 1.
    pub index: usize,
    /// How many slices.
    pub count: usize,
}

impl Shard {
    /// The items of this slice among `n`, in order.
    pub fn range(self, n: usize) -> Range<usize> {
        (self.index - 1) * n / self.count..self.index * n / self.count
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `I/N`, with 1 ≤ I ≤ N.
    fn from_str(s: &str) -> Result<Self, String> {
        let form = || format!("`{s}` is not I/N: write the shard's number and the number of shards, e.g. `2/8`");
        let (i, n) = s.split_once('/').ok_or_else(form)?;
        let (index, count): (usize, usize) =
            (i.trim().parse().map_err(|_| form())?, n.trim().parse().map_err(|_| form())?);
        if count == 0 {
            return Err("the number of shards must be at least 1".into());
        }
        if index == 0 || index > count {
            return Err(format!("shards are numbered from 1 to {count}: `{s}` names none of them"));
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The manifest's file name, in the shard's directory of the study, sweep or tune.
pub const MANIFEST: &str = "shard.json";

/// The manifest's layout; a manifest of another layout is refused.
const FORMAT: u32 = 1;

/// What a shard is a slice of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// A study's cases (`run`).
    Study,
    /// A sweep's grid points.
    Sweep,
    /// A tune's cases.
    Tune,
}

impl Kind {
    fn word(self) -> &'static str {
        match self {
            Kind::Study => "study",
            Kind::Sweep => "sweep",
            Kind::Tune => "tune",
        }
    }
}

/// What a shard's directory holds, in `shard.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The manifest's layout ([`FORMAT`]).
    pub format: u32,
    /// A study, a sweep or a tune.
    pub kind: Kind,
    /// Its name.
    pub name: String,
    /// Which shard, from 1.
    pub shard: usize,
    /// Of how many.
    pub of: usize,
    /// [`source_hash`] of the study files the shard ran.
    pub source_hash: String,
    /// The `--case` the run selected.
    pub case: Option<String>,
    /// Items (cases, points) of the whole batch.
    pub total: usize,
    /// This shard's first item.
    pub first: usize,
    /// How many items it holds.
    pub count: usize,
    /// Its cases, in order, with the files written for each (none for a sweep).
    pub items: Vec<Item>,
    /// The values of the `expect` sides of its cases.
    pub expects: Vec<ExpectValue>,
    /// Sweep points that could not be evaluated, and the first one's reason.
    pub failed_points: (usize, Option<String>),
    /// The study files, root first, as the run read them.
    pub sources: Vec<Source>,
}

/// A case of a shard.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Item {
    /// The case's name.
    pub name: String,
    /// It ran to the end (a study's case; `false`: it failed).
    pub ran: bool,
    /// The files written for it, relative to the shard's directory.
    pub files: Vec<String>,
}

/// One side of an `expect` of a case of the shard: the metric's value as its bit pattern, or
/// why it is not available; `None` when the case failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpectValue {
    /// Index into the study's expects.
    pub expect: usize,
    /// Which side.
    pub side: Side,
    /// The value.
    pub value: Option<Result<u64, String>>,
}

/// A study file as read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Source {
    /// The name shown (as given on the command line or in `use`).
    pub name: String,
    /// The path it was read from.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
}

/// A digest of the study files (names and texts, in the order read): 64-bit FNV-1a, for
/// telling shards of one source from another's, not for security.
pub fn source_hash(sources: &SourceMap) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in (bytes.len() as u64).to_le_bytes().iter().chain(bytes) {
            h = (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    for f in sources.files() {
        eat(f.name.as_bytes());
        eat(f.text.as_bytes());
    }
    format!("{h:016x}")
}

impl Manifest {
    fn new(kind: Kind, name: &str, shard: Shard, sources: &SourceMap, total: usize) -> Self {
        let range = shard.range(total);
        Manifest {
            format: FORMAT,
            kind,
            name: name.to_string(),
            shard: shard.index,
            of: shard.count,
            source_hash: source_hash(sources),
            case: None,
            total,
            first: range.start,
            count: range.len(),
            items: Vec::new(),
            expects: Vec::new(),
            failed_points: (0, None),
            sources: sources
                .files()
                .iter()
                .map(|f| Source { name: f.name.clone(), path: f.path.clone(), text: f.text.to_string() })
                .collect(),
        }
    }

    fn write(&self, base: &Path, written: &mut Written) -> io::Result<()> {
        let path = base.join(MANIFEST);
        let json = serde_json::to_string_pretty(self).map_err(io::Error::other)?;
        write_atomic(&path, format!("{json}\n").as_bytes())?;
        written.files.push(path);
        Ok(())
    }
}

/// The case a file of a study's directory belongs to: the part of its name before the first
/// `.` (case names hold none).
fn case_of(file: &str) -> &str {
    file.split('.').next().unwrap_or(file)
}

/// The items of `names`, each with the files of `written` that are its own.
fn items(names: impl Iterator<Item = (String, bool)>, written: &[PathBuf]) -> Vec<Item> {
    let files: Vec<String> =
        written.iter().filter_map(|p| p.file_name()).map(|n| n.to_string_lossy().into_owned()).collect();
    names
        .map(|(name, ran)| Item { files: files.iter().filter(|f| case_of(f) == name).cloned().collect(), name, ran })
        .collect()
}

/// Writes a shard's part of a study's outputs under `dir/<study>/`: its cases' files, its rows
/// of `summary.csv` and `log.csv`, `source.study`, `flow_buses.csv` and the manifest.
pub fn write_study_shard(
    dir: &Path,
    ir: &Ir,
    sources: &SourceMap,
    sel: &Selection,
    shard: Shard,
    run: &StudyRun,
) -> io::Result<Written> {
    let st = &ir.studies[run.study];
    let base = dir.join(&st.name);
    let (mut w, _) = report::write_cases(&base, st, run, false)?;
    let names = run.cases.iter().map(|c| (st.cases[c.case].name.clone(), c.result.is_ok()));
    let items = items(names, &w.files);
    let tables = StudyTables { summary: report::summary_text(st, run), log: report::log_csv(st, run) };
    report::write_tables(&base, st, &tables, None, &mut w)?;
    write_study_files(&base, ir, sources, st, None, &mut w)?;
    let whole = Selection { study: Some(st.name.clone()), case: sel.case.clone(), shard: None };
    let total = super::select(ir, &whole).map_err(|d| io::Error::other(d.message))?.first().map_or(0, |(_, c)| c.len());
    let mut m = Manifest::new(Kind::Study, &st.name, shard, sources, total);
    m.case.clone_from(&sel.case);
    m.items = items;
    let ran = |case: usize| run.cases.iter().any(|c| c.case == case);
    for k in 0..st.expects.len() {
        for side in [Side::Left, Side::Right] {
            if expect::side(st, k, side).is_some_and(|(_, case)| ran(case)) {
                let value = expect::side_value(st, run, k, side).map(|v| v.map(f64::to_bits));
                m.expects.push(ExpectValue { expect: k, side, value });
            }
        }
    }
    m.write(&base, &mut w)?;
    Ok(w)
}

/// Writes a shard's part of a sweep's outputs under `dir/<sweep>/`: its rows of `sweep.csv`
/// and the manifest.
pub fn write_sweep_shard(
    dir: &Path,
    ir: &Ir,
    sources: &SourceMap,
    shard: Shard,
    r: &SweepResult,
) -> io::Result<Vec<PathBuf>> {
    let s = &ir.sweeps[r.sweep];
    let mut w = Written { files: report::sweep::write_sweep_part(dir, ir, r, false)?, failed: Vec::new() };
    let mut m = Manifest::new(Kind::Sweep, &s.name, shard, sources, super::sweep::grid(s).len());
    m.failed_points.clone_from(&r.failed);
    m.write(&dir.join(&s.name), &mut w)?;
    Ok(w.files)
}

/// Writes a shard's part of a tune's outputs under `dir/<tune>/`: its rows of `tune.csv`, its
/// cases' responses and the manifest.
pub fn write_tune_shard(
    dir: &Path,
    ir: &Ir,
    sources: &SourceMap,
    index: usize,
    shard: Shard,
    results: &[TunedCase],
) -> io::Result<Vec<PathBuf>> {
    let t = &ir.tunes[index];
    let study = &ir.studies[t.study];
    let mut w = Written { files: report::tune::write_tune(dir, ir, index, results)?, failed: Vec::new() };
    let mut m = Manifest::new(Kind::Tune, &t.name, shard, sources, t.cases.len());
    m.items = items(results.iter().map(|r| (study.cases[r.case].name.clone(), true)), &w.files);
    m.write(&dir.join(&t.name), &mut w)?;
    Ok(w.files)
}

/// What `merge` wrote.
#[derive(Debug)]
pub struct Merged {
    /// The study files the shards ran, lowered again.
    pub ir: Ir,
    /// Those files.
    pub sources: SourceMap,
    /// Each study, sweep and tune merged, in the order first met.
    pub parts: Vec<MergedPart>,
}

/// One study, sweep or tune merged.
#[derive(Debug)]
pub struct MergedPart {
    /// Which kind.
    pub kind: Kind,
    /// Its index in the IR's studies, sweeps or tunes.
    pub index: usize,
    /// How many shards.
    pub shards: usize,
    /// The files written and the cases that failed.
    pub written: Written,
    /// A study's `expect` statements, checked.
    pub checked: Option<Vec<Checked>>,
    /// A sweep's points that could not be evaluated, and the first one's reason.
    pub failed_points: (usize, Option<String>),
}

/// Why `merge` wrote nothing, or not everything.
#[derive(Debug)]
pub enum MergeError {
    /// The directories are not the complete shards of one run: nothing was written.
    Input(Vec<Diag>),
    /// Writing failed.
    Io(String),
}

fn refuse(message: impl Into<String>, help: impl Into<String>) -> MergeError {
    MergeError::Input(vec![Diag::error("freqstudy::merge", message).help(help)])
}

/// A manifest and where it was found.
struct Found {
    /// The shard's directory of the study (`DIR/<name>`).
    dir: PathBuf,
    manifest: Manifest,
}

/// Joins the outputs of the shards in `dirs` (the `-o` directories of `run`, `sweep` or `tune`
/// with `--shard I/N`) into `out`, where they become exactly the files the unsharded run
/// writes. Every study, sweep and tune the directories hold shards of is merged; all must come
/// from the same source, and each needs every one of its shards, once. Everything is read and
/// checked before anything is written.
pub fn merge(out: &Path, dirs: &[PathBuf], limits: &Limits) -> Result<Merged, MergeError> {
    let canonical = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    if let Some(d) = dirs.iter().find(|d| canonical(d) == canonical(out)) {
        return Err(refuse(
            format!("the output directory `{}` is one of the shards' directories", d.display()),
            "merge into a new directory: `freqstudy merge OUT DIR1 DIR2 …`",
        ));
    }
    let found = manifests(dirs)?;
    let groups = grouped(&found)?;
    let first = &groups[0].1[0].manifest;
    let files: Vec<SourceFile> =
        first.sources.iter().map(|s| SourceFile::new(s.name.clone(), &s.path, s.text.as_str())).collect();
    let mut sources = SourceMap::new();
    let module = crate::syntax::load_copies(&files, &mut sources).map_err(MergeError::Input)?;
    let (ir, diags) = crate::ir::lower_within(&module, limits);
    let Some(ir) = ir else { return Err(MergeError::Input(diags)) };
    if source_hash(&sources) != first.source_hash {
        return Err(refuse(
            format!("the source kept in `{}` is not the source the shard ran", groups[0].1[0].dir.display()),
            "a manifest was edited; run the shard again",
        ));
    }
    let plans = groups.iter().map(|(_, g)| plan(&ir, g)).collect::<Result<Vec<_>, _>>()?;
    let parts = plans
        .into_iter()
        .map(|p| p.write(out, &ir, &sources))
        .collect::<io::Result<Vec<_>>>()
        .map_err(|e| MergeError::Io(format!("cannot write the merged outputs under {}: {e}", out.display())))?;
    Ok(Merged { ir, sources, parts })
}

/// The manifests under each directory, in each directory's sorted order.
fn manifests(dirs: &[PathBuf]) -> Result<Vec<Found>, MergeError> {
    let mut found = Vec::new();
    for d in dirs {
        let entries = std::fs::read_dir(d)
            .map_err(|e| refuse(format!("cannot read the shard directory `{}`: {e}", d.display()), "check the path"))?;
        let mut subs: Vec<PathBuf> =
            entries.flatten().map(|e| e.path()).filter(|p| p.join(MANIFEST).is_file()).collect();
        if subs.is_empty() {
            return Err(refuse(
                format!("`{}` holds no shard (no `NAME/{MANIFEST}` in it)", d.display()),
                "pass the output directories (`-o`) of runs with `--shard I/N`",
            ));
        }
        subs.sort();
        for dir in subs {
            let path = dir.join(MANIFEST);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| refuse(format!("cannot read `{}`: {e}", path.display()), "run the shard again"))?;
            let sound = |m: &Manifest| m.format == FORMAT && (1..=m.of).contains(&m.shard);
            let manifest = serde_json::from_str::<Manifest>(&text).ok().filter(sound).ok_or_else(|| {
                refuse(
                    format!("`{}` is not a shard manifest this version of freqstudy reads", path.display()),
                    "run the shard again with this version",
                )
            })?;
            found.push(Found { dir, manifest });
        }
    }
    Ok(found)
}

type Group<'a> = ((Kind, String), Vec<&'a Found>);

/// The manifests by study, sweep or tune, each group's shards in order, checked: one source,
/// one shard count, every shard once.
fn grouped(found: &[Found]) -> Result<Vec<Group<'_>>, MergeError> {
    let Some(first) = found.first() else {
        return Err(refuse("no shard directory given", "pass the output directory of every shard"));
    };
    if let Some(other) = found.iter().find(|f| f.manifest.source_hash != first.manifest.source_hash) {
        return Err(refuse(
            format!(
                "the shards come from different sources: `{}` ran source {} and `{}` ran source {}",
                first.dir.display(),
                first.manifest.source_hash,
                other.dir.display(),
                other.manifest.source_hash
            ),
            "merge the shards of one run: every shard must run the same study files, unchanged",
        ));
    }
    let mut groups: Vec<Group> = Vec::new();
    for f in found {
        let key = (f.manifest.kind, f.manifest.name.clone());
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, g)) => g.push(f),
            None => groups.push((key, vec![f])),
        }
    }
    for ((kind, name), g) in &mut groups {
        let what = format!("{} `{name}`", kind.word());
        let m0 = &g[0].manifest;
        if let Some(f) = g.iter().find(|f| f.manifest.of != m0.of || f.manifest.case != m0.case) {
            return Err(refuse(
                format!(
                    "the shards of {what} are of different runs: `{}` is shard {}/{} and `{}` is shard {}/{}{}",
                    g[0].dir.display(),
                    m0.shard,
                    m0.of,
                    f.dir.display(),
                    f.manifest.shard,
                    f.manifest.of,
                    if f.manifest.of == m0.of { ", of another `--case`" } else { "" }
                ),
                "merge the shards of one run, all run with the same `--shard I/N` count and selection",
            ));
        }
        g.sort_by_key(|f| f.manifest.shard);
        if let Some(w) = g.windows(2).find(|w| w[0].manifest.shard == w[1].manifest.shard) {
            return Err(refuse(
                format!(
                    "shard {}/{} of {what} is given twice: `{}` and `{}`",
                    w[0].manifest.shard,
                    m0.of,
                    w[0].dir.display(),
                    w[1].dir.display()
                ),
                "pass each shard's directory once",
            ));
        }
        let missing: Vec<String> =
            (1..=m0.of).filter(|i| !g.iter().any(|f| f.manifest.shard == *i)).map(|i| i.to_string()).collect();
        if !missing.is_empty() {
            return Err(refuse(
                format!(
                    "{what} is missing shard{} {} of {}",
                    if missing.len() == 1 { "" } else { "s" },
                    missing.join(", "),
                    m0.of
                ),
                "pass the output directory of every shard; run the missing ones first",
            ));
        }
    }
    Ok(groups)
}

/// Everything read and checked for one study, sweep or tune, ready to be written.
struct Plan {
    kind: Kind,
    index: usize,
    name: String,
    shards: usize,
    /// Files copied as they are: (from, case, file name).
    copies: Vec<(PathBuf, String, String)>,
    /// Cases that failed.
    failed: Vec<String>,
    made: Made,
}

/// What is made again rather than copied.
enum Made {
    Study { tables: StudyTables, drawn: Vec<Drawn>, checked: Vec<Checked> },
    Sweep(SweepResult),
    Tune { csv: String },
}

fn not_as_written(path: &Path) -> MergeError {
    refuse(
        format!("`{}` is missing or not as freqstudy wrote it", path.display()),
        "the shard's directory was changed after the run; run the shard again",
    )
}

fn read(path: &Path) -> Result<String, MergeError> {
    std::fs::read_to_string(path).map_err(|_| not_as_written(path))
}

/// One table's parts, one after the other under the first part's header line; `None` when a
/// part's header differs.
fn joined(parts: &[String]) -> Option<String> {
    let header = |t: &str| t.split_inclusive('\n').next().map(str::to_string).unwrap_or_default();
    let head = header(parts.first()?);
    let mut out = head.clone();
    for p in parts {
        (header(p) == head).then_some(())?;
        out.push_str(&p[head.len()..]);
    }
    Some(out)
}

fn plan(ir: &Ir, g: &[&Found]) -> Result<Plan, MergeError> {
    let m0 = &g[0].manifest;
    let what = format!("{} `{}`", m0.kind.word(), m0.name);
    let absent =
        || refuse(format!("the shards' source has no {what}"), "the manifests were edited; run the shards again");
    // The items each shard should hold, from the batch as the unsharded run sees it.
    let (index, names): (usize, Option<Vec<String>>) = match m0.kind {
        Kind::Study => {
            let sel = Selection { study: Some(m0.name.clone()), case: m0.case.clone(), shard: None };
            let (i, cases) = super::select(ir, &sel).ok().and_then(|v| v.into_iter().next()).ok_or_else(absent)?;
            (i, Some(cases.iter().map(|&c| ir.studies[i].cases[c].name.clone()).collect()))
        }
        Kind::Sweep => (ir.sweeps.iter().position(|s| s.in_root && s.name == m0.name).ok_or_else(absent)?, None),
        Kind::Tune => {
            let i = ir.tunes.iter().position(|t| t.in_root && t.name == m0.name).ok_or_else(absent)?;
            let t = &ir.tunes[i];
            (i, Some(t.cases.iter().map(|&c| ir.studies[t.study].cases[c].name.clone()).collect()))
        }
    };
    let total = match m0.kind {
        Kind::Sweep => super::sweep::grid(&ir.sweeps[index]).len(),
        _ => names.as_ref().map_or(0, Vec::len),
    };
    for f in g {
        let m = &f.manifest;
        let range = Shard { index: m.shard, count: m.of }.range(total);
        let held: Vec<&str> = m.items.iter().map(|i| i.name.as_str()).collect();
        let slice_ok = m.total == total
            && m.first == range.start
            && m.count == range.len()
            && names.as_ref().is_none_or(|n| held == n[range.clone()].iter().map(String::as_str).collect::<Vec<_>>());
        if !slice_ok {
            return Err(refuse(
                format!("`{}` does not hold the slice shard {}/{} of {what} has", f.dir.display(), m.shard, m.of),
                "the shard was run on another version of the study, or its manifest edited; run it again",
            ));
        }
    }
    let mut copies = Vec::new();
    let mut failed = Vec::new();
    for f in g {
        for item in &f.manifest.items {
            if !item.ran {
                failed.push(item.name.clone());
            }
            for file in &item.files {
                let from = f.dir.join(file);
                // A file of the case itself, beside the manifest: nothing is read or written
                // elsewhere, whatever a manifest says.
                let own = Path::new(file).file_name().is_some_and(|n| n == file.as_str()) && case_of(file) == item.name;
                if !own || !from.is_file() {
                    return Err(not_as_written(&from));
                }
                copies.push((from, item.name.clone(), file.clone()));
            }
        }
    }
    let table = |file: &str| -> Result<String, MergeError> {
        let parts = g.iter().map(|f| read(&f.dir.join(file))).collect::<Result<Vec<_>, _>>()?;
        joined(&parts).ok_or_else(|| not_as_written(&g[0].dir.join(file)))
    };
    let made = match m0.kind {
        Kind::Study => plan_study(ir, index, g, &table)?,
        Kind::Sweep => plan_sweep(ir, index, g)?,
        Kind::Tune => Made::Tune { csv: table("tune.csv")? },
    };
    Ok(Plan { kind: m0.kind, index, name: m0.name.clone(), shards: g.len(), copies, failed, made })
}

fn plan_study(
    ir: &Ir,
    index: usize,
    g: &[&Found],
    table: &dyn Fn(&str) -> Result<String, MergeError>,
) -> Result<Made, MergeError> {
    let st = &ir.studies[index];
    let tables = StudyTables { summary: table("summary.csv")?, log: table("log.csv")? };
    let case_index = |name: &str| st.cases.iter().position(|c| c.name == name);
    let plotted = |c: usize| st.plots.iter().any(|p| p.cases.contains(&c));
    let mut drawn = Vec::new();
    let mut values: HashMap<(usize, Side), Option<Measured>> = HashMap::new();
    for f in g {
        for item in f.manifest.items.iter().filter(|i| i.ran) {
            let Some(case) = case_index(&item.name).filter(|&c| plotted(c)) else { continue };
            let path = f.dir.join(format!("{}.csv", item.name));
            let trace = csv_out::read_trace_csv(st, &read(&path)?).ok_or_else(|| not_as_written(&path))?;
            let events = format!("{}.events.csv", item.name);
            let operations = if item.files.contains(&events) {
                let path = f.dir.join(&events);
                csv_out::read_event_times(&read(&path)?).ok_or_else(|| not_as_written(&path))?
            } else {
                Vec::new()
            };
            drawn.push(Drawn { case, trace, operations });
        }
        for e in &f.manifest.expects {
            values.insert((e.expect, e.side), e.value.clone().map(|v| v.map(f64::from_bits)));
        }
    }
    let checked = expect::check_with(st, |k, side| values.get(&(k, side)).cloned().flatten());
    Ok(Made::Study { tables, drawn, checked })
}

fn plan_sweep(ir: &Ir, index: usize, g: &[&Found]) -> Result<Made, MergeError> {
    let s = &ir.sweeps[index];
    let points = super::sweep::grid(s);
    let mut values = Vec::with_capacity(points.len());
    let mut failed = (0, None);
    for f in g {
        let path = f.dir.join("sweep.csv");
        let rows = read_sweep_csv(s, &read(&path)?).ok_or_else(|| not_as_written(&path))?;
        let m = &f.manifest;
        let expected = &points[m.first..m.first + m.count];
        let same = rows.len() == expected.len()
            && rows.iter().zip(expected).all(|((p, _), e)| {
                p.iter().zip(e).all(|(a, b)| a.to_bits() == csv_out::value_as_written(*b).to_bits())
            });
        if !same {
            return Err(not_as_written(&path));
        }
        values.extend(rows.into_iter().map(|(_, v)| v));
        failed.0 += m.failed_points.0;
        if failed.1.is_none() {
            failed.1.clone_from(&m.failed_points.1);
        }
    }
    Ok(Made::Sweep(SweepResult { sweep: index, points, values, failed }))
}

impl Plan {
    /// Writes the merged directory `out/NAME` as one transaction (`report::transaction`).
    fn write(self, out: &Path, ir: &Ir, sources: &SourceMap) -> io::Result<MergedPart> {
        let lock = report::transaction::lock(out, &self.name)?;
        let mut part = lock.replace(|d| self.write_under(d, ir, sources))?;
        part.written.files.iter_mut().for_each(|p| *p = lock.final_path(p));
        Ok(part)
    }

    fn write_under(self, out: &Path, ir: &Ir, sources: &SourceMap) -> io::Result<MergedPart> {
        let base = out.join(&self.name);
        let mut w = Written { files: Vec::new(), failed: self.failed };
        for (from, case, file) in &self.copies {
            let bytes = std::fs::read(from)?;
            let path = if *file == format!("{case}.csv") {
                report::write_trace(&base, case, true, &bytes)?
            } else if *file == format!("{case}.failed.csv") {
                report::write_trace(&base, case, false, &bytes)?
            } else {
                let path = base.join(file);
                write_atomic(&path, &bytes)?;
                path
            };
            w.files.push(path);
        }
        let mut part = MergedPart {
            kind: self.kind,
            index: self.index,
            shards: self.shards,
            written: w,
            checked: None,
            failed_points: (0, None),
        };
        match self.made {
            Made::Study { tables, drawn, checked } => {
                let st = &ir.studies[self.index];
                report::write_tables(&base, st, &tables, Some(&drawn), &mut part.written)?;
                write_study_files(&base, ir, sources, st, Some(&checked), &mut part.written)?;
                part.checked = Some(checked);
            }
            Made::Sweep(r) => {
                part.written.files.extend(report::sweep::write_sweep(out, ir, &r)?);
                part.failed_points = r.failed;
            }
            Made::Tune { csv } => {
                let path = base.join("tune.csv");
                write_atomic(&path, csv.as_bytes())?;
                part.written.files.push(path);
            }
        }
        Ok(part)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_slice_contiguously() {
        let s: Shard = "2/3".parse().expect("2/3");
        assert_eq!(s, Shard { index: 2, count: 3 });
        assert_eq!(s.to_string(), "2/3");
        for bad in ["0/3", "4/3", "1/0", "3", "a/b", "-1/2", ""] {
            assert!(bad.parse::<Shard>().is_err(), "`{bad}` accepted");
        }
        assert!("4/3".parse::<Shard>().unwrap_err().contains("from 1 to 3"));
        // Every item in exactly one slice, in order, sizes within one of each other.
        for n in [0, 1, 2, 7, 10, 100] {
            for count in 1..=8 {
                let ranges: Vec<Range<usize>> = (1..=count).map(|index| Shard { index, count }.range(n)).collect();
                let joined: Vec<usize> = ranges.iter().cloned().flatten().collect();
                assert_eq!(joined, (0..n).collect::<Vec<_>>(), "{n} items in {count}");
                let (lo, hi) = (ranges.iter().map(Range::len).min(), ranges.iter().map(Range::len).max());
                assert!(hi.zip(lo).is_some_and(|(h, l)| h - l <= 1), "{n} items in {count}: {ranges:?}");
            }
        }
    }

    #[test]
    fn tables_join_under_one_header() {
        let parts = ["h\na\n".to_string(), "h\n".to_string(), "h\nb\nc\n".to_string()];
        assert_eq!(joined(&parts).as_deref(), Some("h\na\nb\nc\n"));
        assert_eq!(joined(&["h\na\n".to_string(), "g\nb\n".to_string()]), None);
        assert_eq!(case_of("trip_G1.events.csv"), "trip_G1");
    }
}
