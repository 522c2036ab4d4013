//! Study drivers: `check` and `run`, from a file on disk to results in memory.
//!
//! The whole front end runs before anything is simulated, and everything is simulated before
//! anything is written, so bad input never leaves a partial output.

pub mod compile;
pub mod metrics;

use crate::diagnostic::{Diag, has_errors};
use crate::ir::{self, Ir};
use crate::solver::{self, Failure, FailureKind, Outcome};
use crate::source::SourceMap;
use crate::syntax;
use rayon::prelude::*;
use std::path::Path;

pub use compile::{Compiled, compile};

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
    let mut sources = SourceMap::new();
    let module = syntax::load(path, &mut sources);
    finish_check(sources, module)
}

/// [`check`] for text that is not on disk; includes resolve relative to `dir`.
pub fn check_str(name: &str, text: &str, dir: &Path) -> Checked {
    let mut sources = SourceMap::new();
    let module = syntax::load_str(name, text, dir, &mut sources);
    finish_check(sources, module)
}

fn finish_check(sources: SourceMap, module: Result<syntax::Module, Vec<Diag>>) -> Checked {
    let module = match module {
        Ok(m) => m,
        Err(diags) => return Checked { sources, ir: None, diags },
    };
    let (ir, mut diags) = ir::lower(&module);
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
    let studies: Vec<usize> = ir
        .studies
        .iter()
        .enumerate()
        .filter(|(_, s)| s.in_root && sel.study.as_ref().is_none_or(|n| *n == s.name))
        .map(|(i, _)| i)
        .collect();
    if let Some(n) = &sel.study {
        if studies.is_empty() {
            let names: Vec<&str> = ir.studies.iter().filter(|s| s.in_root).map(|s| s.name.as_str()).collect();
            return Err(Diag::error("freqstudy::unknown_name", format!("no study named `{n}`"))
                .help(format!("studies in this file: {}", names.join(", "))));
        }
    }
    let mut out = Vec::new();
    for i in studies {
        let study = &ir.studies[i];
        let cases: Vec<usize> =
            (0..study.cases.len()).filter(|&c| sel.case.as_ref().is_none_or(|n| *n == study.cases[c].name)).collect();
        if let Some(n) = &sel.case {
            if cases.is_empty() {
                let names: Vec<&str> = study.cases.iter().map(|c| c.name.as_str()).collect();
                return Err(Diag::error(
                    "freqstudy::unknown_name",
                    format!("study `{}` has no case `{n}`", study.name),
                )
                .help(format!("its cases: {}", names.join(", "))));
            }
        }
        let runs = cases
            .par_iter()
            .map(|&c| {
                let r = run_case(study, &study.cases[c]);
                progress(1);
                CaseRun { case: c, result: r }
            })
            .collect();
        out.push(StudyRun { study: i, cases: runs });
    }
    Ok(out)
}

/// Why a case produced no result.
#[derive(Debug, Clone)]
pub enum CaseError {
    /// The case could not be compiled (caught by `check` already; kept for direct callers).
    Compile(Diag),
    /// The solver stopped.
    Solve(Box<Failure>),
}

/// Compiles and integrates one case. A solver failure's log ends with a line naming the
/// equation, the device and the last good values.
pub fn run_case(study: &ir::Study, case: &ir::Case) -> Result<Outcome, CaseError> {
    let Compiled { mut dae, z0, schedule, channels, options } = compile(study, case).map_err(CaseError::Compile)?;
    solver::simulate(&mut dae, &z0, &schedule, &channels, options).map_err(|mut f| {
        f.log.push(solver::LogEntry { t: f.t, device: String::new(), text: describe_failure(&dae, &f) });
        CaseError::Solve(f)
    })
}

/// A failure as a diagnostic: time, equation, device, the source line of the device.
pub fn failure_diag(study: &ir::Study, case: &ir::Case, f: &Failure) -> Diag {
    let message = format!("case `{}` of study `{}` failed at t = {:.6} s", case.name, study.name, f.t);
    let text = f.log.last().map(|l| l.text.clone()).unwrap_or_default();
    let span = compile(study, case).ok().and_then(|c| f.row.map(|r| c.dae.describe_row(r).0.span)).unwrap_or(case.span);
    let code = match f.kind {
        FailureKind::NewtonDiverged { .. } => "freqstudy::solver_newton",
        FailureKind::NotFinite => "freqstudy::solver_not_finite",
        FailureKind::Singular => "freqstudy::solver_singular",
        FailureKind::Chattering { .. } => "freqstudy::solver_chattering",
        FailureKind::NotSteady { .. } => "freqstudy::init_not_steady",
    };
    Diag::error(code, message)
        .label(span, text)
        .help("the trace up to the failure is in <case>.failed.csv; a smaller step or a check of the device's parameters usually helps")
}

/// One line naming the failure, the equation and the device, with the last good values.
pub fn describe_failure(dae: &crate::dae::Dae, f: &Failure) -> String {
    let what = match &f.kind {
        FailureKind::NewtonDiverged { residual } => {
            format!("Newton did not converge (residual {residual:.3e}, step {:.3e} s)", f.h)
        }
        FailureKind::NotFinite => "a residual became NaN or infinite".into(),
        FailureKind::Singular => "the Jacobian is singular".into(),
        FailureKind::Chattering { crossings } => {
            format!("{crossings} limit switches without time advancing (chattering)")
        }
        FailureKind::NotSteady { derivative } => {
            format!("the initial point is not steady (derivative {derivative:.3e})")
        }
    };
    let Some(row) = f.row.filter(|&r| r < dae.len()) else { return what };
    let (slot, equation) = dae.describe_row(row);
    let last: Vec<String> = slot
        .vars
        .iter()
        .take(slot.device.n_local())
        .filter_map(|&i| f.last_good.get(i).map(|v| format!("{} = {v:.6}", dae.names[i])))
        .collect();
    format!(
        "{what} in `{equation}` of {} ({}, mode {}); last good values: {}",
        slot.name,
        slot.device.kind(),
        slot.device.mode(),
        last.join(", ")
    )
}

/// The first event's time (settling is measured from it), 0 when there is none.
pub fn disturbance_time(case: &ir::Case) -> f64 {
    case.events.first().map_or(0.0, |e| e.t)
}
