//! The pass/fail table of a study's `expect` statements, as `run` prints it, and
//! `expects.csv`.

use super::text::{Align::Left, Align::Right, Table, eng_pair};
use crate::ir::{ExpectTarget, Study};
use crate::results::expect::{Checked, Verdict};
use crate::source::{SourceMap, Span};

/// The 1-based line a span starts on.
pub fn line_of(sources: &SourceMap, span: Span) -> usize {
    let text = &sources.file(span.file).text;
    let end = (span.start as usize).min(text.len());
    text.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count() + 1
}

/// One checked expect in words: `[at, case, metric, value, relation, target, result]`, numbers
/// at engineering precision ([`eng_pair`]: as many digits as it takes to tell the value from
/// its target).
fn cells(study: &Study, c: &Checked, sources: &SourceMap) -> [String; 7] {
    let e = &study.expects[c.expect];
    let at = format!("{}:{}", sources.file(e.span.file).name, line_of(sources, e.span));
    let (value, target_value) = eng_pair(c.value, c.target);
    let mut target = match &e.rhs {
        // A number the study wrote is shown as written.
        ExpectTarget::Value(x) => format!("{x}"),
        ExpectTarget::Metric { metric, case } => {
            format!("{target_value} ({} of {})", metric.label, study.cases[*case].name)
        }
    };
    if let Some(w) = e.within {
        target.push_str(&format!(" ± {w}"));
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
        value,
        e.relation.symbol().to_string(),
        target,
        result.to_string(),
    ]
}

/// The table, one row per checked `expect`, and the number that failed. A row names the file
/// and line of its statement.
pub fn table(study: &Study, checked: &[Checked], sources: &SourceMap) -> (String, usize) {
    if checked.is_empty() {
        return (String::new(), 0);
    }
    let mut t = Table::new(&[
        ("expect at", Left),
        ("case", Left),
        ("metric", Left),
        ("value", Right),
        ("", Left),
        ("target", Left),
        ("result", Left),
    ]);
    for c in checked {
        t.row(cells(study, c, sources).to_vec());
        if let Some(note) = &c.note {
            t.note(note.clone());
        }
        if let Some(why) = study.expects[c.expect].known.as_ref().filter(|_| c.verdict == Verdict::Known) {
            t.note(format!("known: {why}"));
        }
    }
    (t.render(), checked.iter().filter(|c| c.verdict == Verdict::Fail).count())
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
