//! One point of a sweep or one trial of a tune: a case with some parameters replaced, and the
//! metrics computed for it.

use crate::compile::compile;
use crate::ir::{Case, Metric, NamedMetric, ParamTarget, Study, Value};
use crate::results::expect::of_run;
use crate::{linear, solver};

/// `case` with the varied parameters set to `values` (same order as `targets`).
pub fn variant(case: &Case, targets: &[&ParamTarget], values: &[f64]) -> Case {
    let mut c = case.clone();
    let span = c.span;
    for (t, &v) in targets.iter().zip(values) {
        c.set_varied(t, Value { v, span });
    }
    c
}

/// The metrics of one case, NaN where a metric cannot be computed (the case does not
/// initialise, the run fails, the trace has not settled). The second value says why a point
/// failed, when it did.
pub fn evaluate(study: &Study, case: &Case, wanted: &[NamedMetric]) -> (Vec<f64>, Option<String>) {
    let nan = vec![f64::NAN; wanted.len()];
    let compiled = match compile(study, case) {
        Ok(c) => c,
        Err(d) => return (nan, Some(d.message)),
    };
    let after_run = |m: &NamedMetric| matches!(m.metric, Metric::Trace { .. } | Metric::Case(_));
    let needs_eig = !wanted.iter().all(after_run);
    let needs_run = wanted.iter().any(after_run);
    let mut dae = compiled.dae;
    let eigenvalues = if needs_eig {
        match linear::state_matrix(&mut dae, &compiled.z0).and_then(|a| linear::eigenvalues(&a)) {
            Ok(ev) => Some(ev),
            Err(e) => return (nan, Some(e.to_string())),
        }
    } else {
        None
    };
    let (trace, operations) = if needs_run {
        match solver::simulate(&mut dae, &compiled.z0, &compiled.schedule, &compiled.channels, compiled.options) {
            Ok(o) => (Some(o.trace), crate::results::operations(&o.log, &compiled.protected)),
            Err(f) => return (nan, Some(format!("the run failed at t = {:.4} s", f.t))),
        }
    } else {
        (None, Vec::new())
    };
    let d = &compiled.disturbance;
    let modes = eigenvalues.as_deref().map(linear::dynamic_modes);
    let values = wanted
        .iter()
        .map(|m| match (&m.metric, &modes, &trace) {
            (Metric::MinDamping, Some(ev), _) => linear::min_damping(ev),
            (Metric::MaxReal, Some(ev), _) => ev.iter().map(|e| e.0).fold(f64::NAN, f64::max),
            (Metric::LeastDampedFrequency, Some(ev), _) => least_damped_frequency(ev),
            (_, _, Some(tr)) => {
                of_run(study, case, tr, d, &operations, &m.metric).and_then(Result::ok).unwrap_or(f64::NAN)
            }
            _ => f64::NAN,
        })
        .collect();
    (values, None)
}

fn least_damped_frequency(ev: &[(f64, f64)]) -> f64 {
    let damping = |&(re, im): &(f64, f64)| {
        let m = f64::hypot(re, im);
        if m == 0.0 { 0.0 } else { -re / m }
    };
    ev.iter().min_by(|a, b| damping(a).total_cmp(&damping(b))).map_or(f64::NAN, |e| e.1.abs() / std::f64::consts::TAU)
}
