//! `freqstudy emit ast|ir|dae`: the middle stages, for reviews and tests. The AST and the IR
//! are JSON; the DAE of a compiled case is aligned plain text ([`emit_dae`]), because its
//! tables (one line per variable, equation and Jacobian row) read and diff better as lines
//! than as JSON objects. The output is deterministic (declaration order everywhere, no maps,
//! numbers with fixed significant digits), so two runs on the same input give identical bytes
//! and a diff of two emits shows what a change to a study did to each stage. A driver: it
//! runs the front end (and `check`, and for the DAE the compile stage) up to the stage asked
//! for.

use super::Selection;
use crate::compile::{Compiled, compile};
use crate::dae::Dae;
use crate::diagnostic::Diag;
use crate::ir;
use crate::limits::Limits;
use crate::report::csv_out::time;
use crate::solver::Action;
use crate::source::SourceMap;
use crate::syntax::{self, ast};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Which stage to emit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The parsed files, includes first (spans are byte ranges in the file of that index).
    Ast,
    /// The lowered, per-unit, validated IR, every case expanded.
    Ir,
    /// The compiled DAE of each selected case, as text ([`emit_dae`]).
    Dae,
}

/// One parsed file of the AST emit.
#[derive(Serialize)]
struct EmittedFile<'a> {
    /// Its index, the `file` of every span in it.
    file: u32,
    /// The name as the command line or the `use` statement wrote it.
    name: &'a str,
    ast: &'a ast::File,
}

/// The text of `stage` for the study file at `path` (JSON for the AST and the IR; `sel` picks
/// the cases of the DAE and is ignored otherwise), or the diagnostics that stopped it (with
/// the sources to render them).
pub fn emit(path: &Path, stage: Stage, sel: &Selection, limits: &Limits) -> Result<String, (Vec<Diag>, SourceMap)> {
    match stage {
        Stage::Dae => emit_dae(path, sel, limits),
        Stage::Ast => {
            let mut sources = SourceMap::new();
            let module = syntax::load_within(path, &mut sources, limits).map_err(|d| (d, sources.clone()))?;
            let files: Vec<EmittedFile> = module
                .files
                .iter()
                .map(|(id, ast)| EmittedFile { file: id.0, name: &sources.file(*id).name, ast })
                .collect();
            to_json(&files).map_err(|d| (vec![d], sources.clone()))
        }
        Stage::Ir => {
            let c = super::check_within(path, limits);
            let Some(ir) = &c.ir else { return Err((c.diags, c.sources)) };
            to_json(ir).map_err(|d| (vec![d], c.sources.clone()))
        }
    }
}

fn to_json<T: Serialize>(value: &T) -> Result<String, Diag> {
    serde_json::to_string_pretty(value)
        .map(|mut s| {
            s.push('\n');
            s
        })
        .map_err(|e| {
            Diag::error("freqstudy::internal", format!("cannot write the JSON: {e}"))
                .help("this is a bug in freqstudy; please report it with the study file")
        })
}

/// Significant digits of the numbers `emit dae` prints (initial values, event values): fewer
/// than the CSV traces' ten, so that the last digit of a value computed through `exp` or `sin`
/// of another platform's libm does not show.
pub const DAE_DIGITS: usize = 8;

/// The DAE of every selected case of the study file at `path` (all cases of all the root
/// file's studies by default, like `check`), as text: one block per case, blank-line separated.
pub fn emit_dae(path: &Path, sel: &Selection, limits: &Limits) -> Result<String, (Vec<Diag>, SourceMap)> {
    let c = super::check_within(path, limits);
    let Some(ir) = &c.ir else { return Err((c.diags, c.sources)) };
    let fail = |d: Diag| (vec![d], c.sources.clone());
    let mut blocks = Vec::new();
    for (s, cases) in super::select(ir, sel).map_err(fail)? {
        let study = &ir.studies[s];
        for k in cases {
            let case = &study.cases[k];
            let compiled = compile(study, case).map_err(fail)?;
            blocks.push(dae_text(study, case, &compiled));
        }
    }
    if blocks.is_empty() {
        return Ok("no study in this file (only studies are compiled to a DAE)\n".into());
    }
    Ok(blocks.join("\n"))
}

/// One compiled case as text: a header, then the sections `devices`, `variables`,
/// `equations`, `jacobian`, `events`, `channels` (and `notes`, `hazards` when there are any).
/// Every variable and row is named by its device (`CHRF_G1.hygov.g`); indices are the global
/// ones of the DAE (states first, then algebraics).
pub fn dae_text(study: &ir::Study, case: &ir::Case, compiled: &Compiled) -> String {
    let Compiled { dae, z0, schedule, channels, notes, hazards, .. } = compiled;
    let mut out = String::new();
    let label = if case.label == case.name { String::new() } else { format!(" {:?}", case.label) };
    let entries = dae.pattern.len();
    let distinct: usize = dae.row_columns().iter().map(Vec::len).sum();
    let _ = writeln!(out, "study {} case {}{label}", study.name, case.name);
    let _ = writeln!(out, "  simulate {} s step {} s", time(study.end), time(study.step));
    let _ = writeln!(
        out,
        "  {}, {} ({}), {} ({}), {}, {} ({distinct} distinct)",
        count(dae.len(), "variable"),
        count(dae.n_states, "state"),
        runs(&(0..dae.n_states).collect::<Vec<_>>()),
        count(dae.len() - dae.n_states, "algebraic"),
        runs(&(dae.n_states..dae.len()).collect::<Vec<_>>()),
        count(dae.slots.len(), "device"),
        count(entries, "Jacobian entry"),
    );
    if !notes.is_empty() {
        out.push_str("\nnotes\n");
        for n in notes {
            let _ = writeln!(out, "  {n}");
        }
    }

    devices_table(&mut out, dae);
    variables_table(&mut out, dae, z0);
    equations_table(&mut out, dae);
    jacobian_table(&mut out, dae);

    out.push_str("\nevents\n");
    if schedule.is_empty() {
        out.push_str("  none\n");
    }
    for e in schedule {
        let _ = writeln!(out, "  at {} s: {}", time(e.t), e.label);
        for a in &e.actions {
            let line = match *a {
                Action::Set { device, param, value } => {
                    format!("set {} parameter {param} = {}", device_name(dae, device), number(value))
                }
                Action::Add { device, param, delta } => {
                    format!("add {} parameter {param} += {}", device_name(dae, device), number(delta))
                }
            };
            let _ = writeln!(out, "    {line}");
        }
    }
    if !hazards.is_empty() {
        out.push_str("\nhazards\n");
        for h in hazards {
            let _ = writeln!(out, "  at {} s: {}", time(h.t), h.what);
        }
    }

    out.push_str("\nchannels\n");
    let mut t = Table::new(&["channel", "index", "variable"], "lr");
    for (c, &i) in study.channels.iter().zip(channels) {
        t.row(vec![c.name.clone(), i.to_string(), dae.names[i].clone()]);
    }
    t.write(&mut out);
    out
}

/// The `devices` section: per device its model, mode, own variables and rows, inputs and
/// injected rows.
fn devices_table(out: &mut String, dae: &Dae) {
    out.push_str(
        "\ndevices (own: its variables and equation rows; inputs: variables it reads; injects: rows it adds to)\n",
    );
    let mut t = Table::new(&["device", "name", "model", "mode", "own", "inputs", "injects"], "rll");
    for (s, slot) in dae.slots.iter().enumerate() {
        let n_own = slot.device.n_own();
        let inputs: Vec<String> =
            slot.device.inputs().iter().zip(&slot.vars[n_own..]).map(|(name, v)| format!("{name}={v}")).collect();
        t.row(vec![
            s.to_string(),
            slot.name.clone(),
            slot.device.kind().to_string(),
            slot.device.mode().to_string(),
            runs(&slot.vars[..n_own]),
            dash(inputs.join(" ")),
            dash(runs(&slot.rows[n_own..])),
        ]);
    }
    t.write(out);
}

/// The `variables` section: per variable its device, name, kind and initial value.
fn variables_table(out: &mut String, dae: &Dae, z0: &[f64]) {
    out.push_str("\nvariables\n");
    let mut t = Table::new(&["index", "device", "model", "variable", "kind", "initial"], "rllllr");
    for (i, &(owner, _)) in dae.owner.iter().enumerate() {
        let slot = &dae.slots[owner];
        let kind = if i < dae.n_states { "state" } else { "algebraic" };
        t.row(vec![
            i.to_string(),
            slot.name.clone(),
            slot.device.kind().to_string(),
            dae.local_name(i).to_string(),
            kind.to_string(),
            z0.get(i).map_or_else(|| "?".into(), |&v| number(v)),
        ]);
    }
    t.write(out);
}

/// The `equations` section: per row its device and equation (and the devices that add to it).
fn equations_table(out: &mut String, dae: &Dae) {
    out.push_str("\nequations (row i is the equation of variable i; `+`: other devices add to it)\n");
    let sources: Vec<Vec<usize>> = (0..dae.len()).map(|i| dae.row_sources(i)).collect();
    let injected = sources.iter().any(|s| s.len() > 1);
    let header: &[&str] = if injected {
        &["row", "device", "model", "added by", "equation"]
    } else {
        &["row", "device", "model", "equation"]
    };
    let mut t = Table::new(header, "r");
    for (i, sources) in sources.iter().enumerate() {
        let (slot, equation) = dae.describe_row(i);
        let mut cells = vec![i.to_string(), slot.name.clone(), slot.device.kind().to_string()];
        if injected {
            let by: Vec<String> = sources[1..].iter().map(|&s| format!("+ {}", device_name(dae, s))).collect();
            cells.push(by.join(" "));
        }
        cells.push(equation.to_string());
        t.row(cells);
    }
    t.write(out);
}

/// The `jacobian pattern` section: per row the columns of its entries.
fn jacobian_table(out: &mut String, dae: &Dae) {
    // The pattern is fixed at build time: each device's block (its rows × its variables) is
    // dense, whatever its residual really depends on.
    out.push_str("\njacobian pattern (per row, the columns of its entries: each device's rows × its variables)\n");
    let mut t = Table::new(&["row", "variable", "columns"], "r");
    for (i, cols) in dae.row_columns().iter().enumerate() {
        let cols: Vec<String> = cols.iter().map(usize::to_string).collect();
        t.row(vec![i.to_string(), dae.names[i].clone(), cols.join(" ")]);
    }
    t.write(out);
}

/// `CHRF_G1.hygov`: a device by name and model.
fn device_name(dae: &Dae, s: usize) -> String {
    dae.slots.get(s).map_or_else(|| format!("device {s}"), |slot| format!("{}.{}", slot.name, slot.device.kind()))
}

/// A value with [`DAE_DIGITS`] significant digits (`-4.9612345e-3`); zero (of either sign)
/// as `0`.
fn number(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_finite() {
        format!("{:.*e}", DAE_DIGITS - 1, v)
    } else {
        v.to_string()
    }
}

/// Indices as runs: `1-5 8`.
fn runs(ix: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut k = 0;
    while k < ix.len() {
        let mut end = k;
        while end + 1 < ix.len() && ix[end + 1] == ix[end] + 1 {
            end += 1;
        }
        parts.push(if end == k { ix[k].to_string() } else { format!("{}-{}", ix[k], ix[end]) });
        k = end + 1;
    }
    parts.join(" ")
}

/// `1 variable`, `3 variables`, `2 Jacobian entries`.
fn count(n: usize, what: &str) -> String {
    let plural = match what.strip_suffix('y') {
        _ if n == 1 => what.to_string(),
        Some(stem) => format!("{stem}ies"),
        None => format!("{what}s"),
    };
    format!("{n} {plural}")
}

fn dash(s: String) -> String {
    if s.is_empty() { "-".into() } else { s }
}

/// Columns padded to their widest cell, two spaces apart, no trailing blanks.
struct Table {
    header: Vec<String>,
    /// Per column, `r` to align right; columns past its end align left.
    align: Vec<bool>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn new(header: &[&str], align: &str) -> Self {
        Table {
            header: header.iter().map(|h| (*h).to_string()).collect(),
            align: align.chars().map(|c| c == 'r').collect(),
            rows: Vec::new(),
        }
    }

    fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    fn write(&self, out: &mut String) {
        let width = |k: usize| {
            std::iter::once(&self.header).chain(&self.rows).filter_map(|r| r.get(k)).map(|c| c.chars().count()).max()
        };
        let widths: Vec<usize> = (0..self.header.len()).map(|k| width(k).unwrap_or(0)).collect();
        for cells in std::iter::once(&self.header).chain(&self.rows) {
            let mut line = String::from(" ");
            for (k, cell) in cells.iter().enumerate() {
                let pad = widths[k].saturating_sub(cell.chars().count());
                line.push(' ');
                if self.align.get(k).copied().unwrap_or(false) {
                    line.extend(std::iter::repeat_n(' ', pad));
                    line.push_str(cell);
                } else {
                    line.push_str(cell);
                    line.extend(std::iter::repeat_n(' ', pad));
                }
                line.push(' ');
            }
            out.push_str(line.trim_end());
            out.push('\n');
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_and_numbers() {
        assert_eq!(runs(&[1, 2, 3, 4, 5, 8, 10, 11]), "1-5 8 10-11");
        assert_eq!(runs(&[]), "");
        assert_eq!(count(1, "Jacobian entry"), "1 Jacobian entry");
        assert_eq!(count(2, "Jacobian entry"), "2 Jacobian entries");
        assert_eq!(count(0, "state"), "0 states");
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(0.1), "1.0000000e-1");
        assert_eq!(number(-4.961_234_567e-3), "-4.9612346e-3");
    }
}
