//! Golden traces for `freqstudy test` (docs/testing.md): writing them and comparing a run with
//! them. A golden file is a case's trace CSV thinned to at most [`MAX_ROWS`] rows (every k-th
//! row of the run, and the last), with [`DIGITS`] significant digits, so that it is small,
//! byte-identical across runs and its diffs stay readable.

use crate::ir::{Study, Tolerance};
use crate::results::diff::Column;
use crate::solver::Trace;
use std::fmt::Write;

/// Significant digits of golden values.
pub const DIGITS: usize = 8;
/// At most this many rows per golden file (plus the last row).
pub const MAX_ROWS: usize = 400;

/// Indices of the rows of a trace of `n` rows kept in its golden file.
pub fn kept_rows(n: usize) -> Vec<usize> {
    let k = n.div_ceil(MAX_ROWS).max(1);
    let mut rows: Vec<usize> = (0..n).step_by(k).collect();
    if n > 0 && rows.last() != Some(&(n - 1)) {
        rows.push(n - 1);
    }
    rows
}

/// The golden CSV of one case: header `row,t,<channels>`, then the kept rows.
pub fn golden_csv(study: &Study, trace: &Trace) -> String {
    let mut s = String::from("row,t");
    for c in &study.channels {
        let _ = write!(s, ",{}", super::csv_out::field(&c.name));
    }
    s.push('\n');
    let m = trace.vars.len();
    for i in kept_rows(trace.t.len()) {
        let _ = write!(s, "{i},{}", super::csv_out::time(trace.t[i]));
        for v in &trace.values[i * m..(i + 1) * m] {
            let _ = write!(s, ",{}", value(*v));
        }
        s.push('\n');
    }
    s
}

fn value(v: f64) -> String {
    if v == 0.0 || !v.is_finite() { super::csv_out::value(v) } else { format!("{:.*e}", DIGITS - 1, v) }
}

/// Where a channel left its golden trace.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// Channel name.
    pub channel: String,
    /// First time outside the tolerance, s.
    pub first_t: f64,
    /// Largest difference, in the channel's unit, and when.
    pub worst: (f64, f64),
    /// The allowed difference at the worst sample.
    pub allowed: f64,
}

/// What comparing one case with its golden file found.
#[derive(Debug, Clone, PartialEq)]
pub enum Comparison {
    /// Every channel within its tolerance.
    Same,
    /// The file cannot be compared (different channels or rows): why.
    Mismatch(String),
    /// Channels outside their tolerance.
    Diverged(Vec<Divergence>),
}

/// Compares a case's trace with its golden CSV. The allowance per sample is the channel's
/// [`Tolerance`] (`abs + rel·range`, range of the golden channel) plus the rounding of
/// [`DIGITS`] digits.
pub fn compare(study: &Study, trace: &Trace, golden: &str) -> Comparison {
    let mut lines = golden.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let names: Vec<String> = study.channels.iter().map(|c| super::csv_out::field(&c.name)).collect();
    if header.len() < 2 || header[2..] != names.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        return Comparison::Mismatch(format!(
            "the golden file records {}, the study {}",
            header[2..].join(" "),
            names.join(" ")
        ));
    }
    let rows: Result<Vec<Vec<f64>>, _> =
        lines.map(|l| l.split(',').map(str::parse::<f64>).collect::<Result<Vec<_>, _>>()).collect();
    let Ok(rows) = rows else { return Comparison::Mismatch("the golden file has a value that is not a number".into()) };
    let kept = kept_rows(trace.t.len());
    if kept.len() != rows.len() || kept.iter().zip(&rows).any(|(i, r)| r.first() != Some(&(*i as f64))) {
        return Comparison::Mismatch(format!(
            "the run has {} rows, the golden file was made from a run with a different number (step or end changed?)",
            trace.t.len()
        ));
    }
    let m = trace.vars.len();
    let divergences: Vec<Divergence> = (0..m)
        .filter_map(|j| {
            let golden: Vec<(f64, f64)> = rows.iter().map(|r| (r[1], r[2 + j])).collect();
            let ours: Vec<f64> = kept.iter().map(|&i| trace.values[i * m + j]).collect();
            diverged(&study.channels[j].name, &golden, &ours, study.tolerances.get(j).copied().unwrap_or_default())
        })
        .collect();
    if divergences.is_empty() { Comparison::Same } else { Comparison::Diverged(divergences) }
}

/// The golden file's channels and the run's at the golden file's rows (its row indices, when
/// they are the run's; else every kept row of the run): the two sides of the metric table and
/// the overlay plots of a case that failed. A golden channel the study no longer records is
/// left out; a golden value that is not a number reads NaN.
pub fn sides(study: &Study, trace: &Trace, golden: &str) -> (Vec<Column>, Vec<Column>) {
    let mut lines = golden.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let rows: Vec<Vec<f64>> =
        lines.map(|l| l.split(',').map(|c| c.trim().parse::<f64>().unwrap_or(f64::NAN)).collect()).collect();
    let m = trace.vars.len();
    let n = trace.t.len();
    let in_run = |r: &Vec<f64>| r.first().is_some_and(|i| i.fract() == 0.0 && *i >= 0.0 && (*i as usize) < n);
    let at: Vec<usize> =
        if rows.iter().all(in_run) { rows.iter().map(|r| r[0] as usize).collect() } else { kept_rows(n) };
    let mut old = Vec::new();
    let mut new = Vec::new();
    for (j, c) in study.channels.iter().enumerate().filter(|(j, _)| *j < m) {
        let name = super::csv_out::field(&c.name);
        new.push((c.name.clone(), at.iter().map(|&i| (trace.t[i], trace.values[i * m + j])).collect()));
        if let Some(k) = header.iter().position(|h| *h == name).filter(|k| *k >= 2) {
            let points = rows.iter().map(|r| (cell(r, 1), cell(r, k))).collect();
            old.push((c.name.clone(), points));
        }
    }
    (old, new)
}

fn cell(row: &[f64], k: usize) -> f64 {
    row.get(k).copied().unwrap_or(f64::NAN)
}

fn diverged(name: &str, golden: &[(f64, f64)], ours: &[f64], tol: Tolerance) -> Option<Divergence> {
    let (lo, hi) = golden.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(_, g)| (lo.min(g), hi.max(g)));
    let range = if hi >= lo { hi - lo } else { 0.0 };
    let mut first = None;
    let mut worst = (0.0, 0.0, 0.0);
    for (&(t, g), &x) in golden.iter().zip(ours) {
        let allowed = tol.abs + tol.rel * range + 0.5 * 10f64.powi(1 - DIGITS as i32) * g.abs();
        let e = if g.is_nan() && x.is_nan() { 0.0 } else { (x - g).abs() };
        let e = if e.is_nan() { f64::INFINITY } else { e };
        if e > allowed {
            first.get_or_insert(t);
            if e - allowed > worst.0 - worst.2 || worst.0 == 0.0 {
                worst = (e, t, allowed);
            }
        }
    }
    first.map(|first_t| Divergence { channel: name.to_string(), first_t, worst: (worst.0, worst.1), allowed: worst.2 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn golden_rows_are_thinned_to_the_limit_and_keep_the_last() {
        assert_eq!(kept_rows(0), Vec::<usize>::new());
        assert_eq!(kept_rows(3), vec![0, 1, 2]);
        let r = kept_rows(4002);
        assert!(r.len() <= MAX_ROWS + 1 && r[0] == 0 && *r.last().expect("rows") == 4001);
        assert!(r.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn a_sample_outside_abs_plus_rel_of_the_range_diverges_from_its_first_time() {
        let golden = [(0.0, 0.0), (1.0, -1.0), (2.0, -0.5), (3.0, -0.5)];
        let tol = Tolerance { abs: 1e-3, rel: 1e-2 }; // allowed ≈ 1e-3 + 1e-2·1 = 0.011
        assert!(diverged("x", &golden, &[0.0, -1.005, -0.495, -0.5], tol).is_none());
        let d = diverged("x", &golden, &[0.0, -1.0, -0.48, -0.45], tol).expect("diverges");
        assert_eq!((d.first_t, d.worst.1), (2.0, 3.0));
        // abs + rel·range + the rounding of 8 digits at the worst sample (|g| = 0.5).
        assert!((d.worst.0 - 0.05).abs() < 1e-12 && (d.allowed - (1e-3 + 1e-2 + 0.5e-7 * 0.5)).abs() < 1e-15);
        let nan = diverged("x", &golden, &[0.0, f64::NAN, -0.5, -0.5], tol).expect("NaN diverges");
        assert_eq!(nan.first_t, 1.0);
    }
}
