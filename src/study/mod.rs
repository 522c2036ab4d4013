//! Study drivers: `check` and `run`, from a file on disk to results in memory.
//!
//! The whole front end runs before anything is simulated, and everything is simulated before
//! anything is written, so bad input never leaves a partial output.

pub mod evaluate;
pub mod expect;
pub mod flow;
pub mod golden;
pub mod metrics;
pub mod sweep;
pub mod tune;

use crate::compile::{Compiled, Hazard, compile};
use crate::diagnostic::{Diag, has_errors};
use crate::ir::{self, Ir};
use crate::limits::Limits;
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

/// [`check`] for text that is not on disk; includes resolve relative to `dir`.
pub fn check_str(name: &str, text: &str, dir: &Path) -> Checked {
    let mut sources = SourceMap::new();
    let module = syntax::load_str(name, text, dir, &mut sources);
    finish_check(sources, module, &Limits::default())
}

fn finish_check(sources: SourceMap, module: Result<syntax::Module, Vec<Diag>>, limits: &Limits) -> Checked {
    let module = match module {
        Ok(m) => m,
        Err(diags) => return Checked { sources, ir: None, diags },
    };
    let (ir, mut diags) = ir::lower_within(&module, limits);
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

/// The result of one case.
#[derive(Debug, Clone)]
pub struct CaseRun {
    /// Index into the study's cases.
    pub case: usize,
    /// The trace, or how it failed.
    pub result: Result<Outcome, CaseError>,
    /// What the case uses, in words (model forms).
    pub notes: Vec<String>,
}

/// All cases of one study.
#[derive(Debug, Clone)]
pub struct StudyRun {
    /// Index into the IR's studies.
    pub study: usize,
    /// One per selected case, in the study's order.
    pub cases: Vec<CaseRun>,
}

/// Which studies and cases to run.
#[derive(Debug, Clone, Default)]
pub struct Selection {
    /// Only this study.
    pub study: Option<String>,
    /// Only this case.
    pub case: Option<String>,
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
                let r = run_case(study, &study.cases[c]);
                progress(1);
                let notes = compile(study, &study.cases[c]).map(|k| k.notes).unwrap_or_default();
                CaseRun { case: c, result: r, notes }
            })
            .collect();
        out.push(StudyRun { study: i, cases: runs });
    }
    Ok(out)
}

fn unknown_selection(message: String, name: &str, names: &[&str], what: &str) -> Diag {
    let help = match crate::diagnostic::did_you_mean(name, names.iter().copied()) {
        Some(s) => format!("did you mean `{s}`? {what}: {}", names.join(", ")),
        None => format!("{what}: {}", names.join(", ")),
    };
    Diag::error("freqstudy::unknown_name", message).help(help)
}

/// Why a case produced no result.
#[derive(Debug, Clone)]
pub enum CaseError {
    /// The case could not be compiled (caught by `check` already; kept for direct callers).
    Compile(Diag),
    /// The solver stopped.
    Solve(Box<Failure>, FailureReport),
}

/// Compiles and integrates one case.
pub fn run_case(study: &ir::Study, case: &ir::Case) -> Result<Outcome, CaseError> {
    let Compiled { mut dae, z0, schedule, channels, options, hazards, .. } =
        compile(study, case).map_err(CaseError::Compile)?;
    solver::simulate(&mut dae, &z0, &schedule, &channels, options).map_err(|f| {
        let mut report = FailureReport::new(&dae, &f);
        report.hazard = hazards.into_iter().rfind(|h| h.t <= f.t + 1e-9 * options.step).map(Box::new);
        CaseError::Solve(f, report)
    })
}

/// A solver failure in words: what went wrong, in which equation of which device, and the
/// device's last good values.
#[derive(Debug, Clone, PartialEq)]
pub struct FailureReport {
    /// What went wrong.
    pub what: String,
    /// `equation` of `DEVICE (model, mode …)`, when the failing equation is known.
    pub location: Option<String>,
    /// Where the device was declared.
    pub span: Option<crate::source::Span>,
    /// `name = value` of the device's variables at the last accepted step.
    pub last_good: Vec<String>,
    /// The event that made the failure certain, when one is known.
    pub hazard: Option<Box<Hazard>>,
}

impl FailureReport {
    /// Describes `f` using the names in `dae`.
    pub fn new(dae: &crate::dae::Dae, f: &Failure) -> Self {
        let what = match &f.kind {
            // h = 0 is the re-solve of the algebraic variables after an event (docs/solver.md).
            FailureKind::NewtonDiverged { residual } if f.h == 0.0 => format!(
                "the network could not be solved after the event (residual {residual:.3e}): no operating point exists with the states held"
            ),
            FailureKind::NewtonDiverged { residual } => {
                format!("Newton did not converge (residual {residual:.3e} after halving the step to {:.3e} s)", f.h)
            }
            FailureKind::NotFinite => "a residual became NaN or infinite".into(),
            FailureKind::Singular => "the Jacobian is singular".into(),
            FailureKind::Chattering { crossings } => {
                format!("{crossings} limit switches followed each other without time advancing (chattering)")
            }
            FailureKind::NotSteady { derivative } => {
                format!("the initial point is not a steady state (derivative {derivative:.3e})")
            }
        };
        let Some(row) = f.row.filter(|&r| r < dae.len()) else {
            return FailureReport { what, location: None, span: None, last_good: Vec::new(), hazard: None };
        };
        let (slot, equation) = dae.describe_row(row);
        let location = format!("`{equation}` of {} ({}, mode {})", slot.name, slot.device.kind(), slot.device.mode());
        let last_good = slot
            .vars
            .iter()
            .filter_map(|&i| f.last_good.get(i).map(|v| format!("{} = {v:.6}", dae.names[i])))
            .collect();
        FailureReport { what, location: Some(location), span: Some(slot.span), last_good, hazard: None }
    }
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
    let advice = if r.hazard.is_some() {
        ""
    } else {
        "; check the device's parameters and the disturbance, or try a smaller step"
    };
    let mut diag = Diag::error(code, message).label(r.span.unwrap_or(case.span), label);
    if let Some(h) = &r.hazard {
        diag = diag.label(h.span, format!("this event: {}", h.what));
    }
    diag.help(format!("{lead}{last}the trace up to the failure is in {}.failed.csv{advice}", case.name))
}

/// The first event's time (settling is measured from it), 0 when there is none.
pub fn disturbance_time(case: &ir::Case) -> f64 {
    case.events.first().map_or(0.0, |e| e.t)
}

/// The linear analysis of one case at its initial operating point.
#[derive(Debug, Clone)]
pub struct Eig {
    /// Index into the study's cases.
    pub case: usize,
    /// The reduced state matrix.
    pub matrix: crate::linear::StateMatrix,
    /// Its modes, least damped first.
    pub modes: Vec<crate::linear::Mode>,
    /// What the case uses, in words (model forms).
    pub notes: Vec<String>,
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
/// indices)`; the same selection rules as [`run`].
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
        out.push((i, cases));
    }
    Ok(out)
}
