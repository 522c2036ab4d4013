//! The engineering difference between two runs of a study (`freqstudy diff`, docs/review.md):
//! which cases appeared, vanished or were renamed, which metrics of `summary.csv` moved and
//! whether beyond the study's tolerance, which `expect` verdicts flipped, which relay and trip
//! operations appeared or vanished, and which parameters of the IR changed. Everything is
//! compared as the output files hold it, so a study file run now and an output directory
//! written earlier compare alike.

use crate::ir::{Tolerance, catalog};
use std::collections::{BTreeMap, BTreeSet};

/// What one side holds of one study: its output files' text.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StudyOutputs {
    /// The study's name.
    pub study: String,
    /// The step, s (the tolerance of the times).
    pub step: f64,
    /// Each channel's tolerance, by channel name (the study's `tolerance` statements).
    pub tolerances: BTreeMap<String, Tolerance>,
    /// `summary.csv`.
    pub summary: String,
    /// `expects.csv`, when the side has one.
    pub expects: Option<String>,
    /// `<case>.events.csv` of each case that has one, by case name.
    pub events: BTreeMap<String, String>,
    /// `<case>.csv` (or `<case>.failed.csv`) of each case, by case name.
    pub traces: BTreeMap<String, String>,
}

/// One metric of one case and channel that moved.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// Case (its new name when renamed).
    pub case: String,
    /// Channel, as recorded (`speed(CHRF_G1)`), or `case` for a case metric.
    pub channel: String,
    /// The metric's column in `summary.csv`.
    pub metric: String,
    /// The unit of the values.
    pub unit: String,
    /// Before.
    pub old: f64,
    /// After.
    pub new: f64,
    /// Whether the change is beyond the tolerance.
    pub beyond: bool,
}

/// An `expect` whose verdict is not what it was.
#[derive(Debug, Clone, PartialEq)]
pub struct Flip {
    /// Case.
    pub case: String,
    /// The checked metric, relation and target as written.
    pub statement: String,
    /// Verdict before (`pass`, `FAIL`, `known difference`).
    pub old: String,
    /// Verdict after.
    pub new: String,
}

/// A relay or trip operation that one side has and the other has not.
#[derive(Debug, Clone, PartialEq)]
pub struct Operation {
    /// Case.
    pub case: String,
    /// The relay or motor and stage, and what it opened.
    pub what: String,
    /// When, s.
    pub t: f64,
    /// True when it appeared (is in the new side only).
    pub appeared: bool,
}

/// A parameter of the IR that changed.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamChange {
    /// Where: `generators.CHRF_G1.governor.r`.
    pub path: String,
    /// Before, as JSON text (`absent` when there was none).
    pub old: String,
    /// After.
    pub new: String,
}

/// The difference of one study.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StudyDiff {
    /// The study.
    pub study: String,
    /// Cases in the new side only.
    pub added: Vec<String>,
    /// Cases in the old side only.
    pub removed: Vec<String>,
    /// Cases renamed (old, new): the same results under another name.
    pub renamed: Vec<(String, String)>,
    /// Metrics that moved, in case and channel order.
    pub changes: Vec<Change>,
    /// `expect` verdicts that changed.
    pub flips: Vec<Flip>,
    /// Operations that appeared or vanished.
    pub operations: Vec<Operation>,
}

impl StudyDiff {
    /// The cases with a metric beyond the tolerance, as (old name, new name).
    pub fn moved_cases(&self) -> Vec<(String, String)> {
        let mut out: Vec<(String, String)> = Vec::new();
        for c in self.changes.iter().filter(|c| c.beyond) {
            let old = self.renamed.iter().find(|(_, n)| *n == c.case).map_or(c.case.clone(), |(o, _)| o.clone());
            if !out.iter().any(|(_, n)| *n == c.case) {
                out.push((old, c.case.clone()));
            }
        }
        out
    }

    /// True when something moved beyond the tolerance, a case came or went, a verdict flipped
    /// or an operation appeared or vanished: what a review must look at (exit status 1).
    pub fn moved(&self) -> bool {
        !self.added.is_empty()
            || !self.removed.is_empty()
            || self.changes.iter().any(|c| c.beyond)
            || !self.flips.is_empty()
            || !self.operations.is_empty()
    }
}

/// One row of `summary.csv`: its metrics by column.
#[derive(Debug, Clone, PartialEq)]
struct SummaryRow {
    channel: String,
    unit: String,
    values: Vec<(String, f64)>,
}

/// `summary.csv` as rows by case, in file order.
fn summary_rows(text: &str) -> Vec<(String, Vec<SummaryRow>)> {
    let mut reader = csv::ReaderBuilder::new().flexible(true).from_reader(text.as_bytes());
    let header: Vec<String> = reader.headers().map(|h| h.iter().map(str::to_string).collect()).unwrap_or_default();
    let mut out: Vec<(String, Vec<SummaryRow>)> = Vec::new();
    for record in reader.records().flatten() {
        let cell = |i: usize| record.get(i).unwrap_or_default().to_string();
        let values = (3..header.len()).map(|i| (header[i].clone(), number(&cell(i)))).collect();
        let row = SummaryRow { channel: cell(1), unit: cell(2), values };
        match out.last_mut() {
            Some((case, rows)) if *case == cell(0) => rows.push(row),
            _ => out.push((cell(0), vec![row])),
        }
    }
    out
}

/// A CSV number; an empty cell (a metric a channel has not) is NaN, like `NaN`.
fn number(s: &str) -> f64 {
    s.trim().parse().unwrap_or(f64::NAN)
}

/// Whether two values are the same, NaN being the same as NaN.
fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

/// Columns that are times (compared to the step) and case metrics in MW or counts (compared
/// exactly, to the default tolerance of their value).
fn is_time(metric: &str) -> bool {
    metric.starts_with("t_") || metric == "settling_time"
}

/// The columns in the channel's unit, whose tolerance is the channel's.
fn in_channel_unit(metric: &str) -> bool {
    matches!(metric, "initial" | "nadir" | "zenith" | "final" | "overshoot" | "value_a" | "point_c" | "value_b")
}

/// Compares two sides' outputs of one study.
pub fn compare(old: &StudyOutputs, new: &StudyOutputs) -> StudyDiff {
    let (a, b) = (summary_rows(&old.summary), summary_rows(&new.summary));
    let names = |rows: &[(String, Vec<SummaryRow>)]| rows.iter().map(|(c, _)| c.clone()).collect::<BTreeSet<_>>();
    let (in_a, in_b) = (names(&a), names(&b));
    let mut removed: Vec<String> = a.iter().map(|(c, _)| c.clone()).filter(|c| !in_b.contains(c)).collect();
    let mut added: Vec<String> = b.iter().map(|(c, _)| c.clone()).filter(|c| !in_a.contains(c)).collect();
    let rows_of =
        |rows: &[(String, Vec<SummaryRow>)], case: &str| rows.iter().find(|(c, _)| c == case).map(|(_, r)| r.clone());
    // A removed case whose every number reappears under an added name was renamed.
    let mut renamed = Vec::new();
    removed.retain(|r| {
        let Some(old_rows) = rows_of(&a, r) else { return true };
        match added.iter().position(|n| rows_of(&b, n).is_some_and(|new_rows| rows_equal(&old_rows, &new_rows))) {
            Some(k) => {
                renamed.push((r.clone(), added.remove(k)));
                false
            }
            None => true,
        }
    });
    let mut pairs: Vec<(String, String)> =
        a.iter().map(|(c, _)| c.clone()).filter(|c| in_b.contains(c)).map(|c| (c.clone(), c)).collect();
    pairs.extend(renamed.iter().cloned());
    let mut changes = Vec::new();
    for (old_case, new_case) in &pairs {
        let (Some(ra), Some(rb)) = (rows_of(&a, old_case), rows_of(&b, new_case)) else { continue };
        changes.extend(row_changes(new_case, &ra, &rb, old, new));
    }
    StudyDiff {
        study: new.study.clone(),
        added,
        removed,
        renamed: renamed.clone(),
        changes,
        flips: flips(old.expects.as_deref(), new.expects.as_deref(), &renamed),
        operations: operations(old, new, &pairs),
    }
}

/// One channel's samples `(t, x)`, by its recorded name.
pub type Column = (String, Vec<(f64, f64)>);

/// The shape metrics (docs/metrics.md) of two traces of one case, channel by channel, and
/// the ones that moved, by the rule of [`compare`]: what `freqstudy test` prints for a case
/// that left its golden trace, whose golden side is a thinned trace and no `summary.csv`.
/// Both sides should be sampled alike (the golden file's rows), so that a metric moves only
/// when the trace did. `units` gives each channel's unit; `sides` the step and tolerances.
pub fn trace_changes(
    case: &str,
    old: &[Column],
    new: &[Column],
    units: &BTreeMap<String, String>,
    t_disturbance: f64,
    sides: &StudyOutputs,
) -> Vec<Change> {
    let rows = |cols: &[Column]| -> Vec<SummaryRow> {
        cols.iter().filter_map(|(name, points)| shape_row(name, units, points, t_disturbance)).collect()
    };
    row_changes(case, &rows(old), &rows(new), sides, sides)
}

/// The `summary.csv` shape columns of one channel.
fn shape_row(name: &str, units: &BTreeMap<String, String>, points: &[(f64, f64)], t_d: f64) -> Option<SummaryRow> {
    let (t, x): (Vec<f64>, Vec<f64>) = points.iter().copied().unzip();
    let s = super::metrics::summarize(&t, &x, t_d)?;
    let values = [
        ("initial", s.initial),
        ("nadir", s.nadir),
        ("t_nadir", s.t_nadir),
        ("zenith", s.zenith),
        ("t_zenith", s.t_zenith),
        ("final", s.final_value),
        ("overshoot", s.overshoot),
        ("settling_time", s.settling_time),
    ];
    Some(SummaryRow {
        channel: name.to_string(),
        unit: units.get(name).cloned().unwrap_or_default(),
        values: values.iter().map(|(k, v)| ((*k).to_string(), *v)).collect(),
    })
}

fn rows_equal(a: &[SummaryRow], b: &[SummaryRow]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.channel == y.channel
                && x.values.len() == y.values.len()
                && x.values.iter().zip(&y.values).all(|((_, u), (_, v))| same(*u, *v))
        })
}

/// The metrics of one case that moved, channel by channel (a channel only one side records
/// is left out: the parameter diff shows the `record` change).
fn row_changes(case: &str, a: &[SummaryRow], b: &[SummaryRow], old: &StudyOutputs, new: &StudyOutputs) -> Vec<Change> {
    let mut out = Vec::new();
    for ra in a {
        let Some(rb) = b.iter().find(|r| r.channel == ra.channel) else { continue };
        let tol = new.tolerances.get(&ra.channel).copied().unwrap_or_default();
        let value = |row: &SummaryRow, m: &str| row.values.iter().find(|(k, _)| k == m).map_or(f64::NAN, |(_, v)| *v);
        let range = (value(ra, "zenith") - value(ra, "nadir")).abs();
        for (metric, u) in &ra.values {
            let v = value(rb, metric);
            if same(*u, v) {
                continue;
            }
            let allowed = if is_time(metric) {
                0.5 * old.step.max(new.step)
            } else if in_channel_unit(metric) {
                tol.abs + tol.rel * if range.is_finite() { range } else { 0.0 }
            } else {
                let d = Tolerance::default();
                d.abs + d.rel * u.abs().max(v.abs())
            };
            let beyond = u.is_nan() != v.is_nan() || (v - u).abs() > allowed;
            let unit = if is_time(metric) {
                "s".to_string()
            } else if in_channel_unit(metric) {
                ra.unit.clone()
            } else {
                metric_unit(metric).to_string()
            };
            out.push(Change {
                case: case.to_string(),
                channel: ra.channel.clone(),
                metric: metric.clone(),
                unit,
                old: *u,
                new: v,
                beyond,
            });
        }
    }
    out
}

/// The unit of a column that is not in the channel's unit (docs/metrics.md).
fn metric_unit(metric: &str) -> &'static str {
    if metric.starts_with("rocof") {
        "Hz/s"
    } else if metric == "frequency_response" {
        "MW/0.1 Hz"
    } else if metric.ends_with("_mw") || metric == "mw_shed" {
        "MW"
    } else {
        ""
    }
}

/// `expects.csv` rows by (case, metric relation target): the verdict.
fn verdicts(text: Option<&str>) -> BTreeMap<(String, String), String> {
    let Some(text) = text else { return BTreeMap::new() };
    let mut reader = csv::ReaderBuilder::new().flexible(true).from_reader(text.as_bytes());
    reader
        .records()
        .flatten()
        .map(|r| {
            let cell = |i: usize| r.get(i).unwrap_or_default().to_string();
            ((cell(1), format!("{} {} {}", cell(2), cell(4), cell(5))), cell(6))
        })
        .collect()
}

fn flips(old: Option<&str>, new: Option<&str>, renamed: &[(String, String)]) -> Vec<Flip> {
    let rename = |case: &str| renamed.iter().find(|(o, _)| o == case).map_or(case.to_string(), |(_, n)| n.clone());
    let a: BTreeMap<(String, String), String> =
        verdicts(old).into_iter().map(|((case, s), v)| ((rename(&case), s), v)).collect();
    let b = verdicts(new);
    // An expect written or removed with the study is in the parameter diff; a verdict that
    // changed is here.
    a.into_iter()
        .filter_map(|(k, old)| {
            let new = b.get(&k).filter(|v| **v != old)?.clone();
            Some(Flip { case: k.0, statement: k.1, old, new })
        })
        .collect()
}

/// The operations of a case's `events.csv`: (relay stage → element, t).
fn case_operations(text: Option<&String>) -> Vec<(String, f64)> {
    let Some(text) = text else { return Vec::new() };
    let mut reader = csv::ReaderBuilder::new().flexible(true).from_reader(text.as_bytes());
    reader
        .records()
        .flatten()
        .map(|r| {
            let cell = |i: usize| r.get(i).unwrap_or_default();
            (format!("{} stage {} → {}", cell(1), cell(2), cell(3)), number(cell(0)))
        })
        .collect()
}

fn operations(old: &StudyOutputs, new: &StudyOutputs, pairs: &[(String, String)]) -> Vec<Operation> {
    let mut out = Vec::new();
    for (old_case, new_case) in pairs {
        let (a, b) = (case_operations(old.events.get(old_case)), case_operations(new.events.get(new_case)));
        let has = |ops: &[(String, f64)], w: &str| ops.iter().any(|(x, _)| x == w);
        for (what, t) in &a {
            if !has(&b, what) {
                out.push(Operation { case: new_case.clone(), what: what.clone(), t: *t, appeared: false });
            }
        }
        for (what, t) in &b {
            if !has(&a, what) {
                out.push(Operation { case: new_case.clone(), what: what.clone(), t: *t, appeared: true });
            }
        }
    }
    out
}

/// The parameters that differ between two IRs as `emit ir` writes them: source positions left
/// out, lists of named things keyed by name, a model's parameter values by their catalogue
/// names.
pub fn parameters(old: &serde_json::Value, new: &serde_json::Value) -> Vec<ParamChange> {
    let mut out = Vec::new();
    walk(&named(old), &named(new), String::new(), &mut out);
    out
}

/// The JSON of the IR in the shape a reviewer reads: see [`parameters`].
fn named(v: &serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Object(map) => {
            if let (Some(Value::String(model)), Some(Value::Array(values))) = (map.get("model"), map.get("values"))
                && let Some(spec) = catalog::model_params(model)
            {
                let mut params = serde_json::Map::new();
                params.insert("model".into(), Value::String(model.clone()));
                for (p, v) in spec.iter().zip(values) {
                    params.insert(p.name.to_string(), v.get("v").cloned().unwrap_or(Value::Null));
                }
                return Value::Object(params);
            }
            Value::Object(
                map.iter().filter(|(k, _)| !k.ends_with("span")).map(|(k, v)| (k.clone(), named(v))).collect(),
            )
        }
        Value::Array(items)
            if !items.is_empty() && items.iter().all(|i| i.get("name").is_some_and(Value::is_string)) =>
        {
            Value::Object(
                items
                    .iter()
                    .map(|i| (i.get("name").and_then(Value::as_str).unwrap_or_default().to_string(), named(i)))
                    .collect(),
            )
        }
        Value::Array(items) => Value::Array(items.iter().map(named).collect()),
        other => other.clone(),
    }
}

fn walk(a: &serde_json::Value, b: &serde_json::Value, path: String, out: &mut Vec<ParamChange>) {
    use serde_json::Value;
    let join = |k: &str| if path.is_empty() { k.to_string() } else { format!("{path}.{k}") };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            for k in keys {
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => walk(u, v, join(k), out),
                    (u, v) => out.push(ParamChange { path: join(k), old: text(u), new: text(v) }),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                walk(u, v, format!("{path}[{i}]"), out);
            }
        }
        _ if a != b => out.push(ParamChange { path, old: text(Some(a)), new: text(Some(b)) }),
        _ => {}
    }
}

fn text(v: Option<&serde_json::Value>) -> String {
    v.map_or_else(|| "absent".to_string(), ToString::to_string)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "case,channel,unit,initial,nadir,t_nadir,zenith,t_zenith,final,mw_shed\n";

    fn outputs(rows: &str) -> StudyOutputs {
        StudyOutputs { study: "s".into(), step: 0.01, summary: format!("{HEADER}{rows}"), ..Default::default() }
    }

    #[test]
    fn traces_compare_by_their_shape_metrics_with_the_channel_tolerance() {
        // A dip to −0.03 at t = 2 and one to −0.031 at t = 2, both settling at −0.005.
        let dip = |depth: f64| -> Vec<Column> {
            let x = [0.0, 0.0, -depth, -0.006, -0.005, -0.005, -0.005, -0.005, -0.005, -0.005, -0.005];
            vec![("speed(G)".into(), x.iter().enumerate().map(|(i, v)| (i as f64, *v)).collect())]
        };
        let units = BTreeMap::from([("speed(G)".to_string(), "pu".to_string())]);
        let sides = StudyOutputs { study: "s".into(), step: 0.01, ..Default::default() };
        let changes = trace_changes("a", &dip(0.03), &dip(0.031), &units, 1.0, &sides);
        let nadir = changes.iter().find(|c| c.metric == "nadir").expect("the nadir moved");
        assert_eq!((nadir.old, nadir.new, nadir.unit.as_str(), nadir.beyond), (-0.03, -0.031, "pu", true));
        assert!(changes.iter().all(|c| c.metric != "final" && c.metric != "t_nadir"), "{changes:?}");
        assert!(trace_changes("a", &dip(0.03), &dip(0.03), &units, 1.0, &sides).is_empty());
        // Within a tolerance of 2e-3 pu the same move is reported, not flagged.
        let loose = StudyOutputs {
            tolerances: BTreeMap::from([("speed(G)".to_string(), Tolerance { abs: 2e-3, rel: 0.0 })]),
            ..sides
        };
        let within = trace_changes("a", &dip(0.03), &dip(0.031), &units, 1.0, &loose);
        assert!(within.iter().any(|c| c.metric == "nadir" && !c.beyond), "{within:?}");
    }

    #[test]
    fn the_same_outputs_have_no_difference() {
        let a = outputs("a,speed(G),pu,0,-0.03,2.9,0,0,-0.005,0\n");
        let d = compare(&a, &a.clone());
        assert_eq!(d, StudyDiff { study: "s".into(), ..Default::default() });
        assert!(!d.moved());
    }

    #[test]
    fn a_nadir_beyond_the_tolerance_moves_and_one_within_it_does_not() {
        let a = outputs("a,speed(G),pu,0,-0.03,2.9,0,0,-0.005,0\n");
        let b = outputs("a,speed(G),pu,0,-0.031,2.904,0,0,-0.00500000000001,0\n");
        let d = compare(&a, &b);
        let by = |m: &str| d.changes.iter().find(|c| c.metric == m).cloned();
        let nadir = by("nadir").expect("nadir moved");
        assert!(nadir.beyond && nadir.old == -0.03 && nadir.new == -0.031 && nadir.unit == "pu");
        // 4 ms is within half a 10 ms step; 1e-14 pu is within 1e-9 + 1e-6 × 0.03.
        assert!(!by("t_nadir").expect("listed").beyond);
        assert!(!by("final").expect("listed").beyond);
        assert!(d.moved());
    }

    #[test]
    fn a_case_with_the_same_numbers_under_a_new_name_is_a_rename_not_a_removal() {
        let a = outputs("a,speed(G),pu,0,-0.03,2.9,0,0,-0.005,0\nb,speed(G),pu,0,-0.02,2,0,0,-0.004,0\n");
        let b = outputs(
            "a,speed(G),pu,0,-0.03,2.9,0,0,-0.005,0\nbb,speed(G),pu,0,-0.02,2,0,0,-0.004,0\nc,speed(G),pu,0,-0.1,2,0,0,-0.004,0\n",
        );
        let d = compare(&a, &b);
        assert_eq!(d.renamed, [("b".to_string(), "bb".to_string())]);
        assert_eq!(d.added, ["c"]);
        assert!(d.removed.is_empty() && d.changes.is_empty());
    }

    #[test]
    fn a_flipped_verdict_and_an_operation_that_appeared_are_listed() {
        let expects = |v: &str| {
            Some(format!(
                "at,case,metric,value,relation,target,result,note\ns.study:3,a,nadir(speed(G)),-0.03,>,-0.032,{v},\n"
            ))
        };
        let mut a = outputs("a,speed(G),pu,0,-0.03,2.9,0,0,-0.005,0\n");
        let mut b = a.clone();
        a.expects = expects("pass");
        b.expects = expects("FAIL");
        b.events.insert("a".into(), "t,relay,stage,element,mw_shed\n1.2,UF1,1,LD1,3.5\n".into());
        let d = compare(&a, &b);
        assert_eq!(d.flips.len(), 1);
        assert_eq!((d.flips[0].old.as_str(), d.flips[0].new.as_str()), ("pass", "FAIL"));
        assert_eq!(d.flips[0].statement, "nadir(speed(G)) > -0.032");
        assert_eq!(
            d.operations,
            [Operation { case: "a".into(), what: "UF1 stage 1 → LD1".into(), t: 1.2, appeared: true }]
        );
    }

    #[test]
    fn a_parameter_change_is_named_by_its_catalogue_name_and_spans_are_ignored() {
        let ir = |r: f64, start: u32| {
            serde_json::json!({"generators": [{"name": "G", "governor": {"params": {"model": "hygov",
                "values": [{"v": 0.05, "span": {"start": start}}, {"v": r, "span": {"start": start}}]}}}]})
        };
        let d = parameters(&ir(0.85, 10), &ir(0.72, 99));
        assert_eq!(
            d,
            [ParamChange { path: "generators.G.governor.params.r".into(), old: "0.85".into(), new: "0.72".into() }]
        );
    }
}
