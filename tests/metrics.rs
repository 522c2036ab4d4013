//! The frequency-study metrics of `summary.csv` (docs/metrics.md) recomputed from the traces
//! `run` writes, by a computation of their own (row arithmetic on the CSV, not the library's
//! interpolation), on tests/network/frequency_response.study: a generator trip, the trip of the
//! slack generator and a load step, each 20 s into an 80 s run at 10 ms. And the reasons a run
//! too short gives in place of a number.

mod common;

use common::freqstudy;
use std::collections::HashMap;
use std::path::Path;

/// A CSV file as its header and rows of fields (no quoting needed for these files).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("header").split(',').map(str::to_string).collect();
    (header, lines.map(|l| l.split(',').map(str::to_string).collect()).collect())
}

fn number(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("not a number: {s:?}"))
}

/// The rows of `summary.csv` by (case, channel), each as column → field.
fn summary(dir: &Path) -> HashMap<(String, String), HashMap<String, String>> {
    let (header, rows) = read_csv(&dir.join("summary.csv"));
    rows.into_iter()
        .map(|r| {
            let fields: HashMap<String, String> = header.iter().cloned().zip(r.iter().cloned()).collect();
            ((r[0].clone(), r[1].clone()), fields)
        })
        .collect()
}

/// The BAL-003 quantities of one column of a trace with its event at `te`: the pre-event rows
/// end with the first of the two rows at `te`, the post-event rows start with the second.
struct Independent {
    value_a: f64,
    point_c: (f64, f64),
    value_b: f64,
    rocof: f64,
}

/// Trapezoidal time-mean over the rows `rows` (consecutive, strictly increasing times).
fn trapezoid_mean(t: &[f64], x: &[f64], rows: std::ops::RangeInclusive<usize>) -> f64 {
    let (a, b) = (*rows.start(), *rows.end());
    let area: f64 = (a + 1..=b).map(|i| 0.5 * (x[i] + x[i - 1]) * (t[i] - t[i - 1])).sum();
    area / (t[b] - t[a])
}

fn independent(t: &[f64], x: &[f64], te: f64, step: f64) -> Independent {
    let row = |s: f64| t.iter().position(|v| (v - s).abs() < 1e-9).expect("a row at that time");
    let pre = row(te);
    assert_eq!(t[pre + 1], te, "two rows at the event");
    let post = pre + 1;
    let value_a = trapezoid_mean(t, x, row(te - 16.0)..=pre);
    let value_b = trapezoid_mean(t, x, row(te + 20.0)..=row(te + 52.0));
    let end_c = row(te + 12.0);
    let point_c = (post..=end_c).map(|i| (x[i], t[i])).fold((f64::INFINITY, 0.0), |m, p| if p.0 < m.0 { p } else { m });
    // 500 ms is 50 rows after the event: slopes over every 50-row span, the steepest.
    let span = (0.5 / step).round() as usize;
    let rocof = (post..t.len() - span)
        .map(|i| (x[i + span] - x[i]) / (t[i + span] - t[i]))
        .fold(0.0_f64, |m, s| if s.abs() > m.abs() { s } else { m });
    Independent { value_a, point_c, value_b, rocof }
}

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "{what}: summary.csv {got}, from the trace {want} (± {tol:e})");
}

#[test]
fn summary_csv_frequency_metrics_are_those_of_the_traces() {
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    let r = freqstudy(&["run", "tests/network/frequency_response.study", "-o", &dir]);
    assert!(r.status.success(), "{}\n{}", String::from_utf8_lossy(&r.stdout), String::from_utf8_lossy(&r.stderr));
    let base = out.path().join("bal003");
    let rows = summary(&base);
    // The MW lost: G3's dispatch, the load step as written, and the slack's output in the
    // power flow — which for G1, a classical machine without stator resistance or governor, is
    // its initial mechanical power (pu of its 1000 MVA).
    let (header, g1) = read_csv(&base.join("trip_g1.csv"));
    let pm_g1 = number(&g1[0][header.iter().position(|h| h == "pm(G1)").expect("pm(G1) recorded")]) * 1000.0;
    let lost = [("trip_g3", 70.0), ("trip_g1", pm_g1), ("step_ld7", 50.0)];
    for (case, p_lost) in lost {
        let (header, trace) = read_csv(&base.join(format!("{case}.csv")));
        let t: Vec<f64> = trace.iter().map(|r| number(&r[0])).collect();
        for (channel, hz_per_unit) in [("frequency(coi)", 1.0), ("frequency(B7)", 1.0), ("speed(G2)", 60.0)] {
            let j = header.iter().position(|h| h == channel).expect("recorded");
            let x: Vec<f64> = trace.iter().map(|r| number(&r[j])).collect();
            let want = independent(&t, &x, 20.0, 0.01);
            let row = &rows[&(case.to_string(), channel.to_string())];
            let got = |col: &str| number(&row[col]);
            let what = |col: &str| format!("{case} {channel} {col}");
            // The trace holds 10 significant digits: each sample is off by up to 5e-10 of the
            // channel's largest value, a mean as much, a 0.5 s slope twice that over 0.5 s.
            let rounding = 5e-10 * x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            close(&what("value_a"), got("value_a"), want.value_a, 2.0 * rounding);
            close(&what("value_b"), got("value_b"), want.value_b, 2.0 * rounding);
            close(&what("point_c"), got("point_c"), want.point_c.0, 2.0 * rounding);
            close(&what("t_point_c"), got("t_point_c"), want.point_c.1, 1e-9);
            close(&what("rocof_500ms"), got("rocof_500ms"), want.rocof, 2.0 * 2.0 * rounding / 0.5);
            let fr = p_lost / (10.0 * hz_per_unit * (want.value_b - want.value_a));
            // B − A carries the rounding of both means.
            let fr_tol = fr.abs() * 2.0 * 2.0 * rounding / (want.value_b - want.value_a).abs();
            close(&what("frequency_response"), got("frequency_response"), fr, fr_tol);
            close(&what("power_lost_mw"), got("power_lost_mw"), p_lost, 1e-9 * p_lost);
            assert!(fr < 0.0, "BAL-003's sign: a loss of generation gives a negative response");
        }
        // A mechanical power is not a frequency: no frequency metrics, the case's MW lost.
        let pm = &rows[&(case.to_string(), "pm(G2)".to_string())];
        for col in ["rocof_500ms", "value_a", "point_c", "t_point_c", "value_b", "frequency_response"] {
            assert_eq!(pm[col], "", "{case} pm(G2) {col}");
        }
        close(&format!("{case} pm(G2) power_lost_mw"), number(&pm["power_lost_mw"]), p_lost, 1e-9 * p_lost);
    }
    // The frequency response, MW/0.1 Hz, per trip, for the record (docs/metrics.md).
    let fr = |case: &str| number(&rows[&(case.to_string(), "frequency(coi)".to_string())]["frequency_response"]);
    assert!(fr("trip_g1") < fr("trip_g3"), "five governors left respond more than four");
}

#[test]
fn a_run_too_short_for_value_b_says_so_in_the_summary_and_the_expect_table() {
    let dir = tempfile::tempdir().expect("tempdir");
    let network = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/network/all_models.study");
    let study = format!(
        "use \"{}\"\nstudy short {{\n    loads constant impedance\n    simulate 30 s step 10 ms\n    \
         at 1 s trip generator G3\n    record frequency(coi)\n    \
         expect base value_b(frequency(coi)) > 59 Hz\n    expect base value_a(frequency(coi)) == 60 Hz within 1e-9 Hz\n}}\n",
        network.display()
    );
    let file = dir.path().join("short.study");
    std::fs::write(&file, study).expect("write");
    let out = dir.path().join("out");
    let r = freqstudy(&["run", "--allow-outside", &file.to_string_lossy(), "-o", &out.to_string_lossy()]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert_eq!(r.status.code(), Some(4), "the expect on Value B fails:\n{stdout}");
    let why = "the run ends 29 s after the event at 1 s; Value B needs 52 s (simulate at least 53 s)";
    assert!(stdout.contains(&format!("not available: {why}")), "{stdout}");
    let (header, rows) = read_csv(&out.join("short/expects.csv"));
    let note = header.iter().position(|h| h == "note").expect("a note column");
    let result = header.iter().position(|h| h == "result").expect("a result column");
    assert_eq!(rows.len(), 2);
    assert_eq!((rows[0][result].as_str(), rows[0][note].as_str()), ("FAIL", format!("not available: {why}").as_str()));
    // Value A falls back to the 1 s before the event, the steady start: it passes.
    assert_eq!((rows[1][result].as_str(), rows[1][note].as_str()), ("pass", ""));
    let row = &summary(&out.join("short"))[&("base".to_string(), "frequency(coi)".to_string())];
    assert_eq!(row["value_b"], "NaN");
    assert_eq!(row["frequency_response"], "NaN");
    assert!(number(&row["point_c"]) < 60.0, "Point C needs 12 s only");
    // The review page marks the failed row, the note column after the result notwithstanding.
    let r = freqstudy(&["report", &out.to_string_lossy()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let page = std::fs::read_to_string(out.join("short/report.html")).expect("page");
    assert_eq!(page.matches("<tr class=\"fail\">").count(), 1, "the Value B row only");
    assert!(page.contains(why));
}

/// `settling_time(CH, BAND)`: the band written as a fraction of the peak deviation. The 2 %
/// band written out is the default's number, `5 %` and `0.05` are the same band, a wider band
/// is entered sooner, and a band outside (0, 1) or of the wrong unit is refused.
#[test]
fn a_settling_band_can_be_written_and_a_wider_band_is_entered_sooner() {
    use freqstudy::results::expect;
    use freqstudy::study::{self, Selection};
    let expects = "at 1 s load step +0.1 pu\n  \
         expect * settling_time(speed(G)) > 0 s\n  expect * settling_time(speed(G), 2 %) > 0 s\n  \
         expect * settling_time(speed(G), 5 %) > 0 s\n  expect * settling_time(speed(G), 0.05) > 0 s";
    let ir = common::ir_of(&common::unit_study(40.0, 10.0, expects));
    let sel = Selection { study: None, case: None, shard: None };
    let runs = study::run(&ir, &sel, &|_| {}).expect("runs");
    let v: Vec<f64> = expect::check(&ir.studies[0], &runs[0]).iter().map(|c| c.value).collect();
    assert_eq!(v[0].to_bits(), v[1].to_bits(), "{v:?}");
    assert_eq!(v[2].to_bits(), v[3].to_bits(), "{v:?}");
    assert!(v[2] > 0.0 && v[2] < v[0], "{v:?}");
    for bad in ["0 %", "100 %", "5 s"] {
        let text = common::unit_study(40.0, 10.0, &format!("expect * settling_time(speed(G), {bad}) > 0 s"));
        let d = common::diagnostics_of(&text);
        assert_eq!(d.len(), 1, "{bad}: {d:?}");
        assert!(d[0].contains(if bad == "5 s" { "wrong_unit" } else { "out_of_range" }), "{bad}: {}", d[0]);
    }
}
