//! What the drivers produce, as plain data, and the pure computations on it that the reports
//! need: a case's run or failure ([`CaseRun`], [`CaseError`], [`FailureReport`]), a case's
//! modes ([`Eig`]), trace metrics and the summary ([`metrics`], RoCoF and the BAL-003
//! quantities in [`frequency`]), `expect` verdicts ([`expect`]), sweep and tune results
//! ([`sweep`], [`tune`]).
//!
//! It sits below both `report` and the drivers in `study` (docs/architecture.md, "Layers"), so
//! a report never imports a driver: drivers compute these values, reports write them.

pub mod diff;
pub mod expect;
pub mod frequency;
pub mod metrics;
pub mod sweep;
pub mod tune;

use crate::compile::{Disturbance, Hazard};
use crate::diagnostic::Diag;
use crate::solver::{Failure, FailureKind, Outcome};

/// The result of one case.
#[derive(Debug, Clone)]
pub struct CaseRun {
    /// Index into the study's cases.
    pub case: usize,
    /// The trace, or how it failed.
    pub result: Result<Outcome, CaseError>,
    /// What the case uses, in words (model forms).
    pub notes: Vec<String>,
    /// The protection operations (relay stages, trips), in time order.
    pub operations: Vec<Operation>,
    /// The first event and the MW it takes away (`None` when the case did not compile).
    pub disturbance: Option<Disturbance>,
    /// Wall time to compile and integrate the case, s: for `run --stats`, never written to a
    /// file (it depends on the machine).
    pub seconds: f64,
}

/// One element disconnected by a protection: a relay stage shedding part of a load, a motor
/// trip.
#[derive(Debug, Clone, PartialEq)]
pub struct Operation {
    /// When the breaker opened, s.
    pub t: f64,
    /// The relay (or tripped device).
    pub device: String,
    /// The stage, from 1.
    pub stage: usize,
    /// The element disconnected.
    pub element: String,
    /// Its initial power taken off, MW.
    pub mw: f64,
}

/// The operations recorded in an event log, one per element each stage disconnects.
pub fn operations(log: &[crate::solver::LogEntry], protected: &[crate::compile::Protected]) -> Vec<Operation> {
    let mut out = Vec::new();
    for e in log {
        let Some(k) = e.operated else { continue };
        let Some(p) = protected.iter().find(|p| p.device == e.device) else { continue };
        for (element, mw) in p.stages.get(k).into_iter().flatten() {
            out.push(Operation { t: e.t, device: e.device.clone(), stage: k + 1, element: element.clone(), mw: *mw });
        }
    }
    out
}

/// The total MW the protections took off.
pub fn mw_shed(ops: &[Operation]) -> f64 {
    // A fold from +0: `Sum` of no f64 is −0, which prints as "-0.000000".
    ops.iter().fold(0.0, |s, o| s + o.mw)
}

/// How many relay stages operated.
pub fn stages_operated(ops: &[Operation]) -> usize {
    let mut stages: Vec<(&str, usize)> = ops.iter().map(|o| (o.device.as_str(), o.stage)).collect();
    stages.sort_unstable();
    stages.dedup();
    stages.len()
}

/// All cases of one study.
#[derive(Debug, Clone)]
pub struct StudyRun {
    /// Index into the IR's studies.
    pub study: usize,
    /// One per selected case, in the study's order.
    pub cases: Vec<CaseRun>,
}

/// Why a case produced no result.
#[derive(Debug, Clone)]
pub enum CaseError {
    /// The case could not be compiled (caught by `check` already; kept for direct callers).
    Compile(Diag),
    /// The solver stopped.
    Solve(Box<Failure>, FailureReport),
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
            FailureKind::OutOfMemory { bytes } => {
                format!("its trace needs {:.0} MB, which the system could not give", *bytes as f64 / 1e6)
            }
            FailureKind::Ringing { since, low, high } => format!(
                "the solution rings: {} alternates between {low:.6} and {high:.6} every step since t = {since:.6} s without decaying (a mode far faster than the step, which the trapezoidal rule does not damp)",
                f.row.and_then(|r| dae.names.get(r)).map_or("a variable", String::as_str)
            ),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dae::DaeBuilder;
    use crate::models::Device;
    use crate::models::probe::{Fault, Probe};
    use crate::solver::{Options, simulate};
    use crate::source::{FileId, Span};

    #[test]
    fn a_failure_is_described_by_its_equation_device_and_last_good_values() {
        // A probe whose residual turns NaN at t = 0.5 (solver/trapezoid.rs tests the failure).
        let mut b = DaeBuilder::new();
        let probe = Probe { fault: Fault::Root, t_fault: 0.5, k: 1.0, on: false };
        b.add("P", Span::new(FileId(0), 0, 0), Device::Probe(probe));
        let mut dae = b.build().expect("no inputs");
        let opts = Options { steady_tol: f64::INFINITY, ..Options::new(1.0, 0.01) };
        let f = simulate(&mut dae, &[0.0, 0.5f64.sqrt()], &[], &[0, 1], opts).expect_err("the probe fails");
        let r = FailureReport::new(&dae, &f);
        assert_eq!(r.what, "a residual became NaN or infinite");
        assert_eq!(r.location.as_deref(), Some("`0 = y − output (probe output)` of P (probe, mode off)"));
        assert_eq!(r.last_good[0], format!("P.probe.x = {:.6}", f.t));
        assert_eq!(r.span, Some(Span::new(FileId(0), 0, 0)));
    }
}
