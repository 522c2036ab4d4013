//! The pass/fail table of a study's `expect` statements, as `run` prints it, and
//! `expects.csv`.

use crate::ir::{ExpectTarget, Study};
use crate::results::expect::{Checked, Verdict};
use crate::source::{SourceMap, Span};
use std::fmt::Write;

/// The 1-based line a span starts on.
pub fn line_of(sources: &SourceMap, span: Span) -> usize {
    let text = &sources.file(span.file).text;
    let end = (span.start as usize).min(text.len());
    text.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count() + 1
}

/// One checked expect in words: `[at, case, metric, value, relation, target, result]`.
fn cells(study: &Study, c: &Checked, sources: &SourceMap) -> [String; 7] {
    let e = &study.expects[c.expect];
    let at = format!("{}:{}", sources.file(e.span.file).name, line_of(sources, e.span));
    let mut target = match &e.rhs {
        ExpectTarget::Value(_) => number(c.target),
        ExpectTarget::Metric { metric, case } => {
            format!("{} ({} of {})", number(c.target), metric.label, study.cases[*case].name)
        }
    };
    if let Some(w) = e.within {
        target.push_str(&format!(" ± {}", number(w)));
    }
    let result = match (c.verdict, &e.known) {
        (Verdict::Pass, None) => "pass",
        (Verdict::Pass, Some(_)) => "pass (marked known: remove `known`)",
        (Verdict::Fail, _) => "FAIL",
        (Verdict::NotEvaluated, _) => "not run",
        (Verdict::Known, _) => "known difference",
    };
    [
        at,
        study.cases[e.case].name.clone(),
        e.metric.label.clone(),
        number(c.value),
        e.relation.symbol().to_string(),
        target,
        result.to_string(),
    ]
}

/// The table, one row per checked `expect`, and the number that failed. A row names the file
/// and line of its statement.
pub fn table(study: &Study, checked: &[Checked], sources: &SourceMap) -> (String, usize) {
    let mut s = String::new();
    if checked.is_empty() {
        return (s, 0);
    }
    let _ = writeln!(
        s,
        "expect {:<28} {:<10} {:<34} {:>14} {:>2} {:>14}  result",
        "at", "case", "metric", "value", "", "target"
    );
    for c in checked {
        let [at, case, metric, value, relation, target, result] = cells(study, c, sources);
        let _ = writeln!(s, "       {at:<28} {case:<10} {metric:<34} {value:>14} {relation:>2} {target:>14}  {result}");
        if let Some(note) = &c.note {
            let _ = writeln!(s, "       {:<28} {note}", "");
        }
        if let Some(why) = study.expects[c.expect].known.as_ref().filter(|_| c.verdict == Verdict::Known) {
            let _ = writeln!(s, "       {:<28} known: {why}", "");
        }
    }
    (s, checked.iter().filter(|c| c.verdict == Verdict::Fail).count())
}

/// `expects.csv`: `at,case,metric,value,relation,target,result,note`, one row per checked
/// expect; `note` says why a value is not available.
pub fn csv(study: &Study, checked: &[Checked], sources: &SourceMap) -> String {
    let mut s = String::from("at,case,metric,value,relation,target,result,note\n");
    for c in checked {
        let mut row: Vec<String> = cells(study, c, sources).iter().map(|x| super::csv_out::field(x)).collect();
        let known = study.expects[c.expect].known.as_deref().map(|k| format!("known: {k}"));
        let note = [c.note.clone(), known].into_iter().flatten().collect::<Vec<_>>().join("; ");
        row.push(super::csv_out::field(&note));
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

fn number(v: f64) -> String {
    if v.is_nan() { "NaN".into() } else { format!("{v:.6}") }
}
