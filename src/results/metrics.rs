//! Summary metrics of a trace (definitions in docs/metrics.md, repeated here):
//!
//! * `initial` — the first sample; `final` — the last sample.
//! * `nadir`/`zenith` — the minimum/maximum sample, with the time of its first occurrence.
//! * peak deviation — the sample farthest from `final` (first occurrence), `D = |x_p − final|`.
//! * `overshoot` — how far the trace goes past `final` after the peak, in the direction it
//!   recovers: `max(0, max_{t ≥ t_p} s·(x − final))`, `s = sign(final − x_p)`. For a speed dip
//!   this is the rise above the settled speed (the seed's "small overshoot between 6 and 8 s").
//! * `settling_time` — time from the disturbance (the first event; 0 without events) until the
//!   trace enters, for the last time, the band `|x − final| ≤ 2 % · D`; the crossing is
//!   interpolated linearly between samples. Zero when the trace never leaves the band.
//!   **Not settled** (NaN) when the trace is still outside the band somewhere in the last
//!   20 % of the time between the disturbance and the end: `final` is then not a settled
//!   value and a settling time measured against it would mislead.
//!
//! `final` is the value at the end of the run, so a run must be long enough for the trace to
//! settle for `final`, `overshoot` and `settling_time` to mean what they say.

use super::StudyRun;
use super::frequency::{self, FrequencySummary, Measured};
use crate::compile::Disturbance;
use crate::ir::{self, CaseMetric, ChannelKind, TraceMetric};
use serde::Serialize;

pub use crate::ir::SETTLING_BAND;

/// The trace must stay in the band over this last fraction of the time after the disturbance
/// for the run to count as settled.
pub const SETTLED_TAIL: f64 = 0.2;

/// Metrics of one channel in one case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// First sample.
    pub initial: f64,
    /// Minimum.
    pub nadir: f64,
    /// Time of the minimum, s.
    pub t_nadir: f64,
    /// Maximum.
    pub zenith: f64,
    /// Time of the maximum, s.
    pub t_zenith: f64,
    /// Last sample.
    pub final_value: f64,
    /// Excursion past the final value after the peak, ≥ 0.
    pub overshoot: f64,
    /// Time from the disturbance to the last entry into the 2 % band, s; NaN when the trace
    /// has not settled by the end of the run.
    pub settling_time: f64,
}

/// Computes the metrics of `x(t)`; `t_disturbance` is the time settling is measured from.
/// Returns `None` for an empty trace.
pub fn summarize(t: &[f64], x: &[f64], t_disturbance: f64) -> Option<Summary> {
    let n = t.len().min(x.len());
    if n == 0 {
        return None;
    }
    let (t, x) = (&t[..n], &x[..n]);
    let first_extreme = |better: fn(f64, f64) -> bool| {
        let mut k = 0;
        for i in 1..n {
            if better(x[i], x[k]) {
                k = i;
            }
        }
        k
    };
    let i_min = first_extreme(|a, b| a < b);
    let i_max = first_extreme(|a, b| a > b);
    let final_value = x[n - 1];
    let dev = |i: usize| (x[i] - final_value).abs();
    let mut p = 0;
    for i in 1..n {
        if dev(i) > dev(p) {
            p = i;
        }
    }
    let peak = dev(p);
    let sign = (final_value - x[p]).signum();
    let overshoot = if peak > 0.0 { x[p..].iter().map(|v| sign * (v - final_value)).fold(0.0, f64::max) } else { 0.0 };
    let settling_time = settled(t, x, final_value, SETTLING_BAND * peak, t_disturbance);
    Some(Summary {
        initial: x[0],
        nadir: x[i_min],
        t_nadir: t[i_min],
        zenith: x[i_max],
        t_zenith: t[i_max],
        final_value,
        overshoot,
        settling_time,
    })
}

/// Integral of time × absolute error after the disturbance, `∫ (t − t_d)·|x − final| dt`
/// over `t ≥ t_d`, by the trapezoidal rule on the samples (two rows at one time add nothing).
pub fn itae(t: &[f64], x: &[f64], t_disturbance: f64) -> f64 {
    let n = t.len().min(x.len());
    let Some(&final_value) = x[..n].last() else { return f64::NAN };
    let g = |i: usize| (t[i] - t_disturbance).max(0.0) * (x[i] - final_value).abs();
    (1..n).filter(|&i| t[i - 1] >= t_disturbance).map(|i| 0.5 * (g(i) + g(i - 1)) * (t[i] - t[i - 1])).sum()
}

/// The overshoot as a fraction of the peak deviation (0 when the trace never moves).
pub fn relative_overshoot(s: &Summary, x: &[f64]) -> f64 {
    let peak = x.iter().map(|v| (v - s.final_value).abs()).fold(0.0, f64::max);
    if peak > 0.0 { s.overshoot / peak } else { 0.0 }
}

/// The settling time into a band of `band` times the peak deviation (`settling_time(CH, 5 %)`),
/// measured and declared not settled as [`summarize`] does for the 2 % band; NaN for an empty
/// trace.
pub fn settling_time(t: &[f64], x: &[f64], t_disturbance: f64, band: f64) -> f64 {
    let n = t.len().min(x.len());
    let Some(&final_value) = x[..n].last() else { return f64::NAN };
    let peak = x[..n].iter().map(|v| (v - final_value).abs()).fold(0.0, f64::max);
    settled(&t[..n], &x[..n], final_value, band * peak, t_disturbance)
}

/// The settling time into `|x − final| ≤ band` from `t_disturbance`: 0 when the trace never
/// leaves the band, NaN when it is still outside it in the last [`SETTLED_TAIL`] of the run.
fn settled(t: &[f64], x: &[f64], final_value: f64, band: f64, t_disturbance: f64) -> f64 {
    let end = t[t.len() - 1];
    match settling(t, x, final_value, band) {
        None => 0.0,
        Some(ts) if ts > end - SETTLED_TAIL * (end - t_disturbance) => f64::NAN,
        Some(ts) => (ts - t_disturbance).max(0.0),
    }
}

/// The time the trace last enters `|x − final| ≤ band`, or `None` when it never leaves it.
fn settling(t: &[f64], x: &[f64], final_value: f64, band: f64) -> Option<f64> {
    let out = |i: usize| (x[i] - final_value).abs() > band;
    let last_out = (0..x.len()).rev().find(|&i| out(i))?;
    let Some(next) = (last_out + 1..x.len()).next() else {
        return Some(t[last_out]);
    };
    // Interpolate where |x − final| falls to the band between the two samples.
    let (d0, d1) = ((x[last_out] - final_value).abs(), (x[next] - final_value).abs());
    let frac = if d0 > d1 { (d0 - band) / (d0 - d1) } else { 1.0 };
    Some(t[last_out] + frac.clamp(0.0, 1.0) * (t[next] - t[last_out]))
}

/// What a metric needs besides the samples: the case's first event, and how the channel reads
/// in Hz.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// The case's first event and the MW it takes away.
    pub disturbance: &'a Disturbance,
    /// Hz per unit of the channel: 1 for a frequency, the nominal frequency for a speed
    /// deviation in pu; `None` for a channel that is not a frequency.
    pub hz_per_unit: Option<f64>,
}

impl<'a> Frame<'a> {
    /// The frame of `channel` in `case`.
    pub fn new(case: &ir::Case, channel: &ir::Channel, disturbance: &'a Disturbance) -> Self {
        let hz_per_unit = match channel.kind {
            ChannelKind::Frequency | ChannelKind::CoiFrequency => Some(1.0),
            ChannelKind::Speed => Some(case.f0_hz()),
            _ => None,
        };
        Frame { disturbance, hz_per_unit }
    }

    /// The time settling and the ITAE are measured from: the first event's, 0 without one.
    pub fn t_disturbance(&self) -> f64 {
        self.disturbance.t.unwrap_or(0.0)
    }
}

/// Why a settling time is NaN.
const NOT_SETTLED: &str = "the trace has not settled by the end of the run (docs/metrics.md, \"Not settled\")";

/// The value of one trace metric of `x(t)`, or why the run does not give it (an empty trace, a
/// trace that has not settled, a run too short for a BAL-003 window, no event).
pub(crate) fn trace_metric(kind: TraceMetric, t: &[f64], x: &[f64], frame: &Frame) -> Measured {
    let (td, d) = (frame.t_disturbance(), frame.disturbance);
    let shape = || summarize(t, x, td).ok_or_else(|| "the trace is empty".to_string());
    let hz = || frame.hz_per_unit.ok_or_else(|| "the channel is not a frequency".to_string());
    let point_c = || frequency::value_a(t, x, d).and_then(|a| frequency::point_c(t, x, d, a));
    match kind {
        TraceMetric::Nadir => shape().map(|s| s.nadir),
        TraceMetric::Zenith => shape().map(|s| s.zenith),
        TraceMetric::Final => shape().map(|s| s.final_value),
        TraceMetric::Overshoot => shape().map(|s| s.overshoot),
        TraceMetric::RelativeOvershoot => shape().map(|s| relative_overshoot(&s, x)),
        TraceMetric::SettlingTime { band } => shape().and_then(|s| {
            let ts = if band == SETTLING_BAND { s.settling_time } else { settling_time(t, x, td, band) };
            if ts.is_nan() { Err(NOT_SETTLED.into()) } else { Ok(ts) }
        }),
        TraceMetric::Itae => shape().map(|_| itae(t, x, td)),
        TraceMetric::Rocof { window } => hz().and_then(|_| frequency::rocof(t, x, d, window)),
        TraceMetric::ValueA => hz().and_then(|_| frequency::value_a(t, x, d)),
        TraceMetric::PointC => hz().and_then(|_| point_c()).map(|c| c.0),
        TraceMetric::TimePointC => hz().and_then(|_| point_c()).map(|c| c.1),
        TraceMetric::ValueB => hz().and_then(|_| frequency::value_b(t, x, d)),
        TraceMetric::FrequencyResponse => hz().and_then(|hz| {
            let (a, b) = (frequency::value_a(t, x, d), frequency::value_b(t, x, d));
            frequency::frequency_response(d, &a, &b, &point_c().map(|c| c.0), hz)
        }),
    }
}

/// The value of a number of the whole case (docs/metrics.md, "Per-case values"), or why the
/// case has none. Each [`CaseMetric`] is computed here.
pub fn case_metric(m: CaseMetric, d: &Disturbance, ops: &[crate::results::Operation]) -> Measured {
    match m {
        CaseMetric::PowerLost => d.p_lost_mw.clone(),
        CaseMetric::MwShed => Ok(crate::results::mw_shed(ops)),
        #[allow(clippy::cast_precision_loss)] // a count of stages
        CaseMetric::StagesOperated => Ok(crate::results::stages_operated(ops) as f64),
    }
}

/// One row of `summary.csv`: a case and one of its recorded channels.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Index into the study's cases.
    pub case: usize,
    /// Index into the study's channels.
    pub channel: usize,
    /// The shape of the response.
    pub shape: Summary,
    /// RoCoF and the BAL-003 quantities, for a frequency channel.
    pub frequency: Option<FrequencySummary>,
    /// The case's numbers ([`CaseMetric::ALL`] order), the same on each of its rows.
    pub case_values: Vec<Measured>,
}

/// The summary of a run: one row per case that ran and recorded channel, in order.
pub fn summary_rows(study: &ir::Study, run: &StudyRun) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for cr in &run.cases {
        let (Ok(o), Some(d)) = (&cr.result, &cr.disturbance) else { continue };
        let case = &study.cases[cr.case];
        let case_values: Vec<Measured> = CaseMetric::ALL.iter().map(|&m| case_metric(m, d, &cr.operations)).collect();
        for (j, ch) in study.channels.iter().enumerate() {
            let x = o.trace.column(j);
            let Some(shape) = summarize(&o.trace.t, &x, d.t.unwrap_or(0.0)) else { continue };
            let frequency = Frame::new(case, ch, d).hz_per_unit.map(|hz| frequency::summarize(&o.trace.t, &x, d, hz));
            rows.push(SummaryRow { case: cr.case, channel: j, shape, frequency, case_values: case_values.clone() });
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damped_dip_with_overshoot() {
        // x = −a·e^{−t}·cos(t) + f(1 − e^{−t}) sampled finely; analytic checks below.
        let t: Vec<f64> = (0..=40_000).map(|i| f64::from(i) * 1e-3).collect();
        let x: Vec<f64> = t.iter().map(|&t| -(-t).exp() * (2.0 * t).sin() * 0.02).collect();
        let s = summarize(&t, &x, 0.0).expect("non-empty");
        // Minimum of −0.02·e^{−t} sin 2t at tan 2t = 2 → t = atan(2)/2.
        let tn = 2f64.atan() / 2.0;
        assert!((s.t_nadir - tn).abs() < 1e-3);
        // Sampling at 1 ms misses the true extremum by at most |x''|·(0.5 ms)²/2 ≈ 1e-8.
        assert!((s.nadir + 0.02 * (-tn).exp() * (2.0 * tn).sin()).abs() < 2e-8);
        // The next extremum (a maximum, above final = 0) half a period later.
        let tz = tn + std::f64::consts::FRAC_PI_2;
        assert!((s.overshoot + 0.02 * (-tz).exp() * (2.0 * tz).sin()).abs() < 2e-8);
        assert!(s.final_value.abs() < 1e-18);
        // Settled once the envelope-bounded trace stays within 2 % of the peak deviation.
        let band = 0.02 * s.nadir.abs();
        let last_out = t.iter().zip(&x).filter(|(_, v)| v.abs() > band).map(|(t, _)| *t).fold(0.0, f64::max);
        assert!((s.settling_time - last_out).abs() < 2e-3);
    }

    #[test]
    fn a_trace_still_moving_at_the_end_is_not_settled() {
        // A slow exponential cut off after one time constant.
        let t: Vec<f64> = (0..=100).map(|i| f64::from(i) * 0.1).collect();
        let x: Vec<f64> = t.iter().map(|t| (-t / 10.0).exp()).collect();
        let s = summarize(&t, &x, 0.0).expect("non-empty");
        assert!(s.settling_time.is_nan());
    }

    #[test]
    fn itae_of_an_exponential() {
        // x = e^{−t}, final ≈ 0: ∫ t·e^{−t} dt over [0, 20] ≈ 1.
        let t: Vec<f64> = (0..=20_000).map(|i| f64::from(i) * 1e-3).collect();
        let x: Vec<f64> = t.iter().map(|t| (-t).exp()).collect();
        assert!((itae(&t, &x, 0.0) - 1.0).abs() < 1e-5);
        // Measured from t_d = 1: ∫_1^20 (t − 1)·e^{−t} dt = e^{−1} to the same accuracy.
        assert!((itae(&t, &x, 1.0) - (-1f64).exp()).abs() < 1e-5);
    }

    #[test]
    fn constant_trace_is_settled() {
        let s = summarize(&[0.0, 1.0, 2.0], &[0.7, 0.7, 0.7], 1.0).expect("non-empty");
        assert_eq!((s.overshoot, s.settling_time), (0.0, 0.0));
        assert_eq!((s.nadir, s.zenith), (0.7, 0.7));
    }

    #[test]
    fn monotone_rise_has_no_overshoot() {
        let t: Vec<f64> = (0..=1000).map(|i| f64::from(i) * 0.01).collect();
        let x: Vec<f64> = t.iter().map(|t| 1.0 - (-t).exp()).collect();
        let s = summarize(&t, &x, 0.0).expect("non-empty");
        assert_eq!(s.overshoot, 0.0);
        // Band 2 % of the peak deviation xf = 1 − e^{−10}: e^{−t} − e^{−10} = 0.02·xf, i.e.
        // t = −ln(0.02·xf + e^{−10}) ≈ ln 50 ≈ 3.91 s.
        let xf = 1.0 - (-10f64).exp();
        let want = -(0.02 * xf + (1.0 - xf)).ln();
        assert!((s.settling_time - want).abs() < 1e-3, "{} vs {want}", s.settling_time);
        // The same in a 5 % band: t = −ln(0.05·xf + e^{−10}) ≈ ln 20 ≈ 3.00 s; the 2 % band
        // through the general function gives the summary's number exactly.
        let want5 = -(0.05 * xf + (1.0 - xf)).ln();
        let got5 = settling_time(&t, &x, 0.0, 0.05);
        assert!((got5 - want5).abs() < 1e-3, "{got5} vs {want5}");
        assert_eq!(settling_time(&t, &x, 0.0, SETTLING_BAND), s.settling_time);
        // Measured from a disturbance at 1 s.
        assert!((settling_time(&t, &x, 1.0, 0.05) - (want5 - 1.0)).abs() < 1e-3);
        // Not settled in a wider band either: e^{−t/10} cut at 10 s enters its 5 % band at
        // 9.2 s, inside the last 20 % of the run.
        let slow: Vec<f64> = t[..=1000].iter().map(|t| (-t / 10.0).exp()).collect();
        assert!(settling_time(&t[..=1000], &slow, 0.0, 0.05).is_nan());
    }
}
