//! Outputs: trace CSVs, the summary table, SVG plots. Every file is written atomically
//! (a temporary file in the same directory, then a rename), so an interrupted run never
//! leaves a half-written file in place of a good one.

pub mod contour;
pub mod csv_out;
pub mod diff;
pub mod eig;
pub mod expect;
pub mod flow;
pub mod golden;
pub mod html;
pub mod inventory;
pub mod plot;
pub mod sweep;
pub mod text;
pub mod transaction;
pub mod tune;

use crate::ir::Study;
use crate::results::frequency::Measured;
use crate::results::{CaseError, StudyRun, metrics};
use std::io;
use std::path::{Path, PathBuf};

/// The plural ending of a count of `n`: `""` for one, `"s"` otherwise.
pub fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, bytes, None)
}

/// [`write_atomic`], the new file given `permissions` when set.
fn write_atomic_with(path: &Path, bytes: &[u8], permissions: Option<std::fs::Permissions>) -> io::Result<()> {
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = std::fs::write(&tmp, bytes)
        .and_then(|()| permissions.map_or(Ok(()), |p| std::fs::set_permissions(&tmp, p)))
        .and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Rewrites an existing file the user named (`fmt`): through a symbolic link to its target,
/// keeping its permissions, and, when it has other hard links, in place so that they all see
/// the new text — after a copy of the old bytes is written beside it (`.NAME.fmt-backup-PID`,
/// removed once the new bytes are on disk), since an in-place write is not atomic.
pub fn rewrite_in_place(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let target = std::fs::canonicalize(path)?;
    let meta = std::fs::metadata(&target)?;
    if hard_links(&meta) <= 1 {
        return write_atomic_with(&target, bytes, Some(meta.permissions()));
    }
    let dir = target.parent().unwrap_or_else(|| Path::new("."));
    let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let backup = dir.join(format!(".{name}.fmt-backup-{}", std::process::id()));
    write_atomic(&backup, &std::fs::read(&target)?)?;
    let mut file = std::fs::OpenOptions::new().write(true).truncate(true).open(&target)?;
    io::Write::write_all(&mut file, bytes).and_then(|()| file.sync_all())?;
    std::fs::remove_file(&backup)
}

#[cfg(unix)]
fn hard_links(meta: &std::fs::Metadata) -> u64 {
    std::os::unix::fs::MetadataExt::nlink(meta)
}

#[cfg(not(unix))]
fn hard_links(_: &std::fs::Metadata) -> u64 {
    1
}

/// Removes a file if it exists.
fn remove_stale(path: &Path) -> io::Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// What was written for one study.
#[derive(Debug, Clone, Default)]
pub struct Written {
    /// Files written, in order.
    pub files: Vec<PathBuf>,
    /// Cases that failed (their partial traces are in `<case>.failed.csv`).
    pub failed: Vec<String>,
}

/// Writes a study's outputs under `dir/<study>/`: one CSV per case (`<case>.failed.csv` for a
/// case that failed, the trace up to the failure), `summary.csv`, `log.csv`, and one SVG per
/// plot.
pub fn write_study(dir: &Path, study: &Study, run: &StudyRun) -> io::Result<Written> {
    let base = dir.join(&study.name);
    let (mut w, drawn) = write_cases(&base, study, run, true)?;
    let tables = StudyTables { summary: summary_text(study, run), log: log_csv(study, run) };
    write_tables(&base, study, &tables, Some(&drawn), &mut w)?;
    Ok(w)
}

/// A case's trace CSV (`None` for a case that did not compile). The file and the plots (which
/// draw the numbers as written) share it.
pub fn trace_text(study: &Study, cr: &crate::results::CaseRun) -> Option<String> {
    match &cr.result {
        Ok(o) => Some(csv_out::trace_csv(study, &o.trace)),
        Err(CaseError::Solve(f, _)) => Some(csv_out::trace_csv(study, &f.trace)),
        Err(CaseError::Compile(_)) => None,
    }
}

/// The files of the whole study that are not of one case: `summary.csv` and `log.csv`, one
/// block of rows per case in case order.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyTables {
    /// `summary.csv`.
    pub summary: String,
    /// `log.csv`.
    pub log: String,
}

/// A run's `summary.csv`.
pub fn summary_text(study: &Study, run: &StudyRun) -> String {
    csv_out::summary_csv(study, &metrics::summary_rows(study, run))
}

/// The per-case files of a run under `base`: `<case>.csv` (or `<case>.failed.csv`) and, for a
/// network with protections, `<case>.events.csv`; with `draw`, what the plots draw of each
/// case, read back from its file's text. One case's text is held at a time, so a run's
/// memory is its traces, not their text as well.
pub fn write_cases(base: &Path, study: &Study, run: &StudyRun, draw: bool) -> io::Result<(Written, Vec<plot::Drawn>)> {
    let mut w = Written::default();
    let mut drawn = Vec::new();
    for cr in &run.cases {
        let text = trace_text(study, cr);
        let case = &study.cases[cr.case];
        if has_protections(case) && !matches!(cr.result, Err(CaseError::Compile(_))) {
            let events = base.join(format!("{}.events.csv", case.name));
            write_atomic(&events, csv_out::events_csv(&cr.operations).as_bytes())?;
            w.files.push(events);
        }
        let bytes = text.as_deref().unwrap_or_default().as_bytes();
        match &cr.result {
            Ok(_) => w.files.push(write_trace(base, &case.name, true, bytes)?),
            Err(CaseError::Solve(..)) => {
                w.files.push(write_trace(base, &case.name, false, bytes)?);
                w.failed.push(case.name.clone());
            }
            Err(CaseError::Compile(_)) => w.failed.push(case.name.clone()),
        }
        if draw && let Some(d) = text.as_deref().and_then(|t| plot::drawn_case(study, cr, t)) {
            drawn.push(d);
        }
    }
    Ok((w, drawn))
}

/// The trace file of a case: `<case>.csv` when it ran to the end (`ok`), `<case>.failed.csv`
/// when it failed; the other one, left by an earlier run, is removed. Returns the path written.
pub fn write_trace(base: &Path, case: &str, ok: bool, bytes: &[u8]) -> io::Result<PathBuf> {
    let good = base.join(format!("{case}.csv"));
    let failed = base.join(format!("{case}.failed.csv"));
    let (path, stale) = if ok { (good, failed) } else { (failed, good) };
    write_atomic(&path, bytes)?;
    remove_stale(&stale)?;
    Ok(path)
}

/// Writes `summary.csv`, `log.csv` and, given what they draw, one SVG per plot under `base`.
pub fn write_tables(
    base: &Path,
    study: &Study,
    tables: &StudyTables,
    drawn: Option<&[plot::Drawn]>,
    w: &mut Written,
) -> io::Result<()> {
    for (name, text) in [("summary.csv", &tables.summary), ("log.csv", &tables.log)] {
        let path = base.join(name);
        write_atomic(&path, text.as_bytes())?;
        w.files.push(path);
    }
    let Some(drawn) = drawn else { return Ok(()) };
    for p in &study.plots {
        let path = base.join(format!("{}.svg", p.name));
        write_atomic(&path, plot::render(study, p, drawn).as_bytes())?;
        w.files.push(path);
    }
    Ok(())
}

/// True when the case's network has protections whose operations `<case>.events.csv` lists.
fn has_protections(case: &crate::ir::Case) -> bool {
    match &case.config {
        crate::ir::Config::Network(n) => {
            let net = &n.grid.network;
            !net.relays.is_empty()
                || net.motors.iter().any(|m| m.under_voltage.is_some() || m.under_frequency.is_some())
        }
        crate::ir::Config::Isolated(_) => false,
    }
}

/// The event log of every case (`case,t,device,event`): scheduled events and mode switches
/// in time order, up to the failure for a failed case.
pub fn log_csv(study: &Study, run: &StudyRun) -> String {
    let mut s = String::from("case,t,device,event\n");
    for cr in &run.cases {
        let log = match &cr.result {
            Ok(o) => &o.log,
            Err(CaseError::Solve(f, _)) => &f.log,
            Err(CaseError::Compile(_)) => continue,
        };
        for e in log {
            let case = &study.cases[cr.case].name;
            s.push_str(&format!(
                "{},{},{},{}\n",
                csv_out::field(case),
                csv_out::time(e.t),
                csv_out::field(&e.device),
                csv_out::field(&e.text)
            ));
        }
    }
    s
}

/// The summary as a text table, one line per case and channel (what `run` prints), then the
/// frequency metrics of the frequency channels. Numbers at engineering precision
/// ([`text::eng`]); values are in the row's unit, times in s.
pub fn summary_table(study: &Study, run: &StudyRun) -> String {
    use std::fmt::Write;
    use text::{Align::Left, Align::Right, eng};
    let mut s = String::new();
    let _ = writeln!(s, "study {} — {} s, step {} ms", study.name, study.end, study.step * 1e3);
    let mut notes: Vec<&String> = run.cases.iter().flat_map(|c| &c.notes).collect();
    notes.sort();
    notes.dedup();
    for n in notes {
        let _ = writeln!(s, "  {n}");
    }
    let mut t = text::Table::new(&[
        ("case", Left),
        ("channel", Left),
        ("unit", Left),
        ("nadir", Right),
        ("at (s)", Right),
        ("final", Right),
        ("overshoot", Right),
        ("settling (s)", Right),
    ]);
    let rows = metrics::summary_rows(study, run);
    for cr in &run.cases {
        let case = &study.cases[cr.case];
        if cr.result.is_err() {
            t.row(vec![case.name.clone(), "failed".into()]);
            continue;
        }
        for r in rows.iter().filter(|r| r.case == cr.case) {
            let (m, ch) = (&r.shape, &study.channels[r.channel]);
            let settle =
                if m.settling_time.is_nan() { "not settled".to_string() } else { format!("{:.2}", m.settling_time) };
            t.row(vec![
                case.name.clone(),
                ch.name.clone(),
                ch.kind.unit().into(),
                eng(m.nadir),
                format!("{:.2}", m.t_nadir),
                eng(m.final_value),
                eng(m.overshoot),
                settle,
            ]);
        }
    }
    s.push_str(&t.render());
    s.push_str(&frequency_table(study, &rows));
    s
}

/// What the solver did in each case (`run --stats`): steps, and per step the Newton
/// iterations (one triangular solve each) and residual evaluations; factorisations, the LU's
/// analyses for a wider pattern after the start (`solver/pattern.rs`), located
/// crossings and the trial steps that located them, halvings; the wall time (docs/solver.md,
/// "Per-step work").
pub fn solver_table(study: &Study, run: &StudyRun) -> String {
    use text::{Align::Left, Align::Right};
    let mut t = text::Table::new(&[
        ("case", Left),
        ("steps", Right),
        ("iter/step", Right),
        ("resid/step", Right),
        ("factors", Right),
        ("analyses", Right),
        ("crossings", Right),
        ("trials", Right),
        ("halvings", Right),
        ("wall (ms)", Right),
        ("per step (µs)", Right),
    ]);
    for cr in &run.cases {
        let name = study.cases[cr.case].name.clone();
        let Ok(o) = &cr.result else {
            t.row(vec![name, "failed".into()]);
            continue;
        };
        let st = &o.stats;
        let per_step = |n: usize| format!("{:.2}", n as f64 / st.steps.max(1) as f64);
        t.row(vec![
            name,
            st.steps.to_string(),
            per_step(st.iterations),
            per_step(st.residuals),
            st.factorisations.to_string(),
            st.analyses.to_string(),
            st.crossings.to_string(),
            st.location_trials.to_string(),
            st.halvings.to_string(),
            format!("{:.1}", cr.seconds * 1e3),
            format!("{:.1}", cr.seconds * 1e6 / st.steps.max(1) as f64),
        ]);
    }
    t.render()
}

/// RoCoF and the BAL-003 quantities of the frequency channels (empty without any); `n/a` for a
/// quantity the run does not give (summary.csv: NaN; docs/metrics.md says why).
fn frequency_table(study: &Study, rows: &[metrics::SummaryRow]) -> String {
    use text::{Align::Left, Align::Right, eng};
    let cell = |m: &Measured| m.as_ref().map_or_else(|_| "n/a".into(), |v| eng(*v));
    let mut t = text::Table::new(&[
        ("case", Left),
        ("channel", Left),
        ("unit", Left),
        ("RoCoF (/s)", Right),
        ("value A", Right),
        ("point C", Right),
        ("at (s)", Right),
        ("value B", Right),
        ("MW/0.1 Hz", Right),
    ]);
    for r in rows {
        let Some(f) = &r.frequency else { continue };
        let ch = &study.channels[r.channel];
        t.row(vec![
            study.cases[r.case].name.clone(),
            ch.name.clone(),
            ch.kind.unit().into(),
            cell(&f.rocof),
            cell(&f.value_a),
            cell(&f.point_c),
            f.t_point_c.as_ref().map_or_else(|_| "n/a".into(), |v| format!("{v:.2}")),
            cell(&f.value_b),
            cell(&f.frequency_response),
        ]);
    }
    if t.is_empty() { String::new() } else { t.render() }
}
