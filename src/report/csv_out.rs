//! CSV text: traces and summaries. Numbers are written with a fixed number of significant
//! digits (not the shortest round-trip form), so files are byte-identical across runs and
//! platforms and diffs of golden files stay small.

use crate::ir::{CaseMetric, ROCOF_WINDOW_S, Study};
use crate::results::frequency::Measured;
use crate::results::metrics::SummaryRow;
use crate::solver::Trace;

/// Significant digits of values in CSV files.
pub const DIGITS: usize = 10;

/// A value with [`DIGITS`] significant digits, scientific notation (`-2.945123456e-2`).
pub fn value(v: f64) -> String {
    let mut out = String::new();
    push_value(&mut out, v);
    out
}

/// Appends [`value`]`(v)` to `out` without a temporary string (a trace has 10⁵ cells).
pub fn push_value(out: &mut String, v: f64) {
    use std::fmt::Write;
    if v == 0.0 {
        out.push('0');
    } else if v.is_nan() {
        out.push_str("NaN");
    } else if v.is_infinite() {
        out.push_str(if v > 0.0 { "inf" } else { "-inf" });
    } else {
        // Writing to a String cannot fail.
        let _ = write!(out, "{:.*e}", DIGITS - 1, v);
    }
}

/// The number a value's cell holds: `v` to [`DIGITS`] significant digits, as a reader of the
/// file gets it back (plots are drawn from it, so that the files redraw them).
pub fn value_as_written(v: f64) -> f64 {
    use std::io::Write;
    if v == 0.0 {
        return 0.0; // written "0", read back +0
    }
    if !v.is_finite() {
        return v;
    }
    // On the stack: "-d.ddddddddde-308" is 17 bytes.
    let mut buf = [0u8; 32];
    let mut cursor = std::io::Cursor::new(&mut buf[..]);
    if write!(cursor, "{:.*e}", DIGITS - 1, v).is_err() {
        return v;
    }
    let len = usize::try_from(cursor.position()).unwrap_or(0);
    std::str::from_utf8(&buf[..len]).ok().and_then(|s| s.parse().ok()).unwrap_or(v)
}

/// The number a time's cell holds: `t` to the nanosecond.
pub fn time_as_written(t: f64) -> f64 {
    time(t).parse().unwrap_or(t)
}

/// A time in seconds: nine decimals with trailing zeros removed (`1.01`, `40`).
pub fn time(t: f64) -> String {
    let s = format!("{t:.9}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

/// Escapes a CSV field when needed.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// The trace as CSV: `t` then one column per recorded channel, named as written.
pub fn trace_csv(study: &Study, trace: &Trace) -> String {
    let mut out = String::from("t");
    for c in &study.channels {
        out.push(',');
        out.push_str(&field(&c.name));
    }
    out.push('\n');
    let w = trace.vars.len();
    for (i, t) in trace.t.iter().enumerate() {
        out.push_str(&time(*t));
        for v in &trace.values[i * w..(i + 1) * w] {
            out.push(',');
            push_value(&mut out, *v);
        }
        out.push('\n');
    }
    out
}

/// A trace file [`trace_csv`] wrote for `study`, as its cells hold it (the recorded variables
/// numbered from 0); `None` for a file of other channels or a row that is not one of numbers.
pub fn read_trace_csv(study: &Study, text: &str) -> Option<Trace> {
    let mut lines = text.lines();
    let header = trace_csv(study, &Trace::default());
    if lines.next()? != header.trim_end() {
        return None;
    }
    let w = study.channels.len();
    let mut trace = Trace { vars: (0..w).collect(), ..Trace::default() };
    for l in lines {
        let mut cells = l.split(',').map(str::parse::<f64>);
        trace.t.push(cells.next()?.ok()?);
        for _ in 0..w {
            trace.values.push(cells.next()?.ok()?);
        }
        if cells.next().is_some() {
            return None;
        }
    }
    Some(trace)
}

/// The times of the operations of an `<case>.events.csv` [`events_csv`] wrote, as written;
/// `None` for another file.
pub fn read_event_times(text: &str) -> Option<Vec<f64>> {
    let mut lines = text.lines();
    if lines.next()? != "t,relay,stage,element,mw_shed" {
        return None;
    }
    lines.map(|l| l.split(',').next()?.parse().ok()).collect()
}

/// A case's protection operations (`<case>.events.csv`): one row per element each relay
/// stage or trip disconnected, with its share of the initial power.
pub fn events_csv(ops: &[crate::results::Operation]) -> String {
    let mut out = String::from("t,relay,stage,element,mw_shed\n");
    for o in ops {
        out.push_str(&format!(
            "{},{},{},{},{}\n",
            time(o.t),
            field(&o.device),
            o.stage,
            field(&o.element),
            value(o.mw)
        ));
    }
    out
}

/// Column names of `summary.csv` (docs/metrics.md defines each): the channel's unit (of every
/// value but the times, s, and the MW columns), the shape of the response, then the frequency metrics (empty for a channel that is not a frequency), then the case's
/// numbers ([`CaseMetric::ALL`]).
pub fn summary_header() -> String {
    let mut h = format!(
        "case,channel,unit,initial,nadir,t_nadir,zenith,t_zenith,final,overshoot,settling_time,\
         rocof_{}ms,value_a,point_c,t_point_c,value_b,frequency_response",
        ROCOF_WINDOW_S * 1e3
    );
    for m in CaseMetric::ALL {
        h.push(',');
        h.push_str(m.column());
    }
    h
}

/// One row per case and channel.
pub fn summary_csv(study: &Study, rows: &[SummaryRow]) -> String {
    let mut out = summary_header();
    out.push('\n');
    for r in rows {
        let s = &r.shape;
        let mut cells = vec![
            field(&study.cases[r.case].name),
            field(&study.channels[r.channel].name),
            study.channels[r.channel].kind.unit().to_string(),
            value(s.initial),
            value(s.nadir),
            time(s.t_nadir),
            value(s.zenith),
            time(s.t_zenith),
            value(s.final_value),
            value(s.overshoot),
            if s.settling_time.is_nan() { "NaN".into() } else { time(s.settling_time) },
        ];
        match &r.frequency {
            Some(f) => cells.extend([
                measured(&f.rocof, value),
                measured(&f.value_a, value),
                measured(&f.point_c, value),
                measured(&f.t_point_c, time),
                measured(&f.value_b, value),
                measured(&f.frequency_response, value),
            ]),
            None => cells.extend(std::iter::repeat_n(String::new(), 6)),
        }
        cells.extend(r.case_values.iter().map(|v| measured(v, value)));
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// A metric's cell: the value, or `NaN` when the run does not give it.
fn measured(m: &Measured, format: fn(f64) -> String) -> String {
    m.as_ref().map_or_else(|_| "NaN".into(), |v| format(*v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_fixed_width_and_stable() {
        assert_eq!(value(-0.029_451_234_567_8), "-2.945123457e-2");
        assert_eq!(value(0.0), "0");
        assert_eq!(value(1.0), "1.000000000e0");
        assert_eq!(time(0.07), "0.07");
        assert_eq!(time(7.0 * 0.01), "0.07");
        assert_eq!(time(40.0), "40");
        assert_eq!(time(1e-10), "0");
    }
}
