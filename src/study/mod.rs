//! Study drivers: `check` and `run`, from a file on disk to results in memory (`results`),
//! and the other commands' drivers in the submodules (eig here; sweep, tune, test, flow, emit).
//! Drivers call the stages (syntax → ir → compile → solver/linear) and hand what they produce
//! to `report`; nothing below imports them.
//!
//! The whole front end runs before anything is simulated, and everything is simulated before
//! anything is written, so bad input never leaves a partial output.

pub mod diff;
pub mod emit;
pub mod evaluate;
pub mod flow;
pub mod golden;
pub mod output;
pub mod shard;
pub mod sweep;
pub mod tune;

use crate::compile::{Compiled, compile};
use crate::diagnostic::{Diag, has_errors, unknown_help};
use crate::ir::{self, Ir};
use crate::limits::Limits;
use crate::results::{CaseError, CaseRun, Eig, FailureReport, StudyRun};
use crate::solver::{self, Failure, FailureKind, Outcome};
use crate::source::SourceMap;
use crate::syntax;
use rayon::prelude::*;
use std::path::Path;

/// A checked module: the IR plus every diagnostic (warnings included).
#[derive(Debug)]
pub struct Checked {
    /// The sources read.
    pub sources: SourceMap,
    /// The IR, when there is no error.
    pub ir: Option<Ir>,
    /// Diagnostics in the order found.
    pub diags: Vec<Diag>,
}

/// Parses, lowers and initialises every case of a file, without simulating.
pub fn check(path: &Path) -> Checked {
    check_within(path, &Limits::default())
}

/// [`check`] with other resource limits (`--allow-large`).
pub fn check_within(path: &Path, limits: &Limits) -> Checked {
    let mut sources = SourceMap::new();
    let module = syntax::load_within(path, &mut sources, limits);
    finish_check(sources, module, limits)
}

/// What `flow` needs of a file: read and lowered, its studies not compiled (their
/// initialisation runs the power flow of each case again; `check` and `run` report it).
pub fn lower_within(path: &Path, limits: &Limits) -> Checked {
    let mut sources = SourceMap::new();
    let module = syntax::load_within(path, &mut sources, limits);
    let Checked { sources, ir, diags } = lowered(sources, module, limits);
    let ir = if has_errors(&diags) { None } else { ir };
    Checked { sources, ir, diags }
}

/// The module lowered; the IR kept even beside errors (so initialisation can report its own).
fn lowered(sources: SourceMap, module: Result<syntax::Module, Vec<Diag>>, limits: &Limits) -> Checked {
    let module = match module {
        Ok(m) => m,
        Err(diags) => return Checked { sources, ir: None, diags },
    };
    if let Some(d) = empty_root(&module) {
        return Checked { sources, ir: None, diags: vec![d] };
    }
    let (ir, diags) = ir::lower_within(&module, limits);
    Checked { sources, ir, diags }
}

/// [`check`] for text that is not on disk; includes resolve relative to `dir`.
pub fn check_str(name: &str, text: &str, dir: &Path) -> Checked {
    let mut sources = SourceMap::new();
    let module = syntax::load_str(name, text, dir, &mut sources);
    finish_check(sources, module, &Limits::default())
}

/// A file on the command line with no statement at all (empty, or comments only): the same
/// error for every command, rather than `run` doing nothing and `sweep` finding no sweep.
fn empty_root(module: &syntax::Module) -> Option<Diag> {
    let (_, file) = module.files.iter().find(|(id, _)| *id == module.root)?;
    file.items.is_empty().then(|| {
        Diag::error("freqstudy::empty_file", "the file holds no statement")
            .label(crate::source::Span::new(module.root, 0, 0), "nothing here but blanks and comments")
            .help("a study file declares `generator`s (or a network) and a `study`; docs/tutorial.md starts from an empty file")
    })
}

fn finish_check(sources: SourceMap, module: Result<syntax::Module, Vec<Diag>>, limits: &Limits) -> Checked {
    let Checked { sources, ir, mut diags } = lowered(sources, module, limits);
    if let Some(ir) = &ir {
        // Initialisation errors are input errors too: report them all now.
        for study in &ir.studies {
            for case in &study.cases {
                if let Err(d) = compile(study, case) {
                    diags.push(d);
                }
            }
        }
    }
    let ir = if has_errors(&diags) { None } else { ir };
    Checked { sources, ir, diags }
}

/// Which studies and cases to run.
#[derive(Debug, Clone, Default)]
pub struct Selection {
    /// Only this study.
    pub study: Option<String>,
    /// Only this case.
    pub case: Option<String>,
    /// Only this slice of each study's selected cases (`--shard I/N`).
    pub shard: Option<shard::Shard>,
}

/// Runs the selected studies of the root file. Cases run in parallel; results come back in
/// the study's order whatever the thread count.
pub fn run(ir: &Ir, sel: &Selection, progress: &(dyn Fn(usize) + Sync)) -> Result<Vec<StudyRun>, Diag> {
    let mut out = Vec::new();
    for (i, cases) in select(ir, sel)? {
        let study = &ir.studies[i];
        let runs = cases
            .par_iter()
            .map(|&c| {
                let run = simulate_case(study, c);
                progress(1);
                run
            })
            .collect();
        out.push(StudyRun { study: i, cases: runs });
    }
    Ok(out)
}

fn unknown_selection(message: String, name: &str, names: &[&str], what: &str) -> Diag {
    let help = unknown_help(name, names.iter().copied(), format!("{what}: {}", names.join(", ")));
    Diag::error("freqstudy::unknown_name", message).help(help)
}

/// Compiles and integrates case `c` of a study, with what it used and what its protections
/// did.
pub fn simulate_case(study: &ir::Study, c: usize) -> CaseRun {
    let start = std::time::Instant::now();
    let compiled = match compile(study, &study.cases[c]) {
        Ok(k) => k,
        Err(d) => {
            return CaseRun {
                case: c,
                result: Err(CaseError::Compile(d)),
                notes: Vec::new(),
                operations: Vec::new(),
                disturbance: None,
                seconds: start.elapsed().as_secs_f64(),
            };
        }
    };
    let (notes, protected) = (compiled.notes.clone(), compiled.protected.clone());
    let disturbance = Some(compiled.disturbance.clone());
    let result = integrate(compiled);
    let log = match &result {
        Ok(o) => &o.log,
        Err(CaseError::Solve(f, _)) => &f.log,
        Err(CaseError::Compile(_)) => &Vec::new(),
    };
    let operations = crate::results::operations(log, &protected);
    CaseRun { case: c, result, notes, operations, disturbance, seconds: start.elapsed().as_secs_f64() }
}

/// Compiles and integrates one case.
pub fn run_case(study: &ir::Study, case: &ir::Case) -> Result<Outcome, CaseError> {
    integrate(compile(study, case).map_err(CaseError::Compile)?)
}

fn integrate(compiled: Compiled) -> Result<Outcome, CaseError> {
    let Compiled { mut dae, z0, schedule, channels, options, hazards, .. } = compiled;
    solver::simulate(&mut dae, &z0, &schedule, &channels, options).map_err(|f| {
        let mut report = FailureReport::new(&dae, &f);
        report.hazard = hazards.into_iter().rfind(|h| h.t <= f.t + 1e-9 * options.step).map(Box::new);
        CaseError::Solve(f, report)
    })
}

/// A failure as a diagnostic: the time, what happened, the equation and the device, pointing
/// at the device's declaration.
pub fn failure_diag(study: &ir::Study, case: &ir::Case, f: &Failure, r: &FailureReport) -> Diag {
    let code = match f.kind {
        FailureKind::NewtonDiverged { .. } => "freqstudy::solver_newton",
        FailureKind::NotFinite => "freqstudy::solver_not_finite",
        FailureKind::Singular => "freqstudy::solver_singular",
        FailureKind::Chattering { .. } => "freqstudy::solver_chattering",
        FailureKind::NotSteady { .. } => "freqstudy::init_not_steady",
        FailureKind::OutOfMemory { .. } => "freqstudy::out_of_memory",
        FailureKind::Ringing { .. } => "freqstudy::solver_ringing",
    };
    let message = format!("case `{}` of study `{}` failed at t = {:.6} s: {}", case.name, study.name, f.t, r.what);
    let label = r.location.as_ref().map_or_else(|| "in this case".to_string(), |l| format!("in {l}"));
    let last =
        if r.last_good.is_empty() { String::new() } else { format!("last good values: {}; ", r.last_good.join(", ")) };
    // A speed far from nominal is the physics, not the numerics: say so first.
    let stalled = study
        .channels
        .iter()
        .position(|c| c.kind == ir::ChannelKind::Speed)
        .and_then(|j| f.trace.column(j).last().copied())
        .filter(|dw| dw.abs() > 0.5);
    let lead = match (&r.hazard, stalled) {
        (Some(h), _) => format!("{}; ", h.help),
        (None, Some(dw)) => {
            format!("the speed had reached Δω = {dw:.3} pu: the unit is unstable or cannot carry its load; ")
        }
        (None, None) => String::new(),
    };
    let advice = match f.kind {
        _ if r.hazard.is_some() => "",
        FailureKind::OutOfMemory { .. } => {
            "; every recorded channel takes 8 bytes a step: record fewer channels, lengthen the step, or run fewer cases at once (`--case`)"
        }
        FailureKind::Ringing { .. } => {
            "; look for a parameter of extreme magnitude in the device's block or the case (a gain or damping far outside its usual range, a time constant far below the step); a step shorter than the mode's time constant damps it"
        }
        _ => "; check the device's parameters and the disturbance, or try a smaller step",
    };
    let mut diag = Diag::error(code, message).label(r.span.unwrap_or(case.span), label);
    if let Some(h) = &r.hazard {
        diag = diag.label(h.span, format!("this event: {}", h.what));
    }
    diag.help(format!("{lead}{last}the trace up to the failure is in {}.failed.csv{advice}", case.name))
}

/// Linearises one case at its initial point and computes its modes.
pub fn eig_case(study: &ir::Study, index: usize) -> Result<Eig, Diag> {
    let case = &study.cases[index];
    let Compiled { mut dae, z0, notes, .. } = compile(study, case)?;
    let fail = |e: crate::linear::LinearError| {
        Diag::error("freqstudy::linear_failed", format!("case `{}`: {e}", case.name))
            .label(case.span, "in this case")
            .help("check the parameters of the case's models at the initial operating point")
    };
    let matrix = crate::linear::state_matrix(&mut dae, &z0).map_err(fail)?;
    let modes = crate::linear::modes(&matrix).map_err(fail)?;
    Ok(Eig { case: index, matrix, modes, notes })
}

/// The selected cases of the selected studies of the root file, as `(study index, case
/// indices)`; the same selection rules as [`run`]. A shard keeps its slice of each study's
/// selected cases.
pub fn select(ir: &Ir, sel: &Selection) -> Result<Vec<(usize, Vec<usize>)>, Diag> {
    let studies: Vec<usize> = ir
        .studies
        .iter()
        .enumerate()
        .filter(|(_, s)| s.in_root && sel.study.as_ref().is_none_or(|n| *n == s.name))
        .map(|(i, _)| i)
        .collect();
    if let Some(n) = &sel.study
        && studies.is_empty()
    {
        let names: Vec<&str> = ir.studies.iter().filter(|s| s.in_root).map(|s| s.name.as_str()).collect();
        return Err(unknown_selection(format!("no study named `{n}`"), n, &names, "studies in this file"));
    }
    let mut out = Vec::new();
    for i in studies {
        let study = &ir.studies[i];
        let cases: Vec<usize> =
            (0..study.cases.len()).filter(|&c| sel.case.as_ref().is_none_or(|n| *n == study.cases[c].name)).collect();
        if let Some(n) = &sel.case
            && cases.is_empty()
        {
            let names: Vec<&str> = study.cases.iter().map(|c| c.name.as_str()).collect();
            return Err(unknown_selection(format!("study `{}` has no case `{n}`", study.name), n, &names, "its cases"));
        }
        let cases = match sel.shard {
            Some(s) => cases[s.range(cases.len())].to_vec(),
            None => cases,
        };
        out.push((i, cases));
    }
    Ok(out)
}
