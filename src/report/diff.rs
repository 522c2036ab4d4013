//! What `freqstudy diff` prints: per study, the cases that came, went or were renamed, a table
//! of the metrics that moved beyond the tolerance (case, channel, metric, old, new, change;
//! those within it counted), the `expect` verdicts that flipped and the operations that appeared or
//! vanished; then the parameters that changed. As text for a terminal, or as markdown for a
//! CI job's summary (`--markdown`).

use super::text::{Align, Table, eng};
use crate::results::diff::{Column, ParamChange, StudyDiff, StudyOutputs};
use std::fmt::Write;

/// At most this many parameter changes are listed; the rest are counted.
const MAX_PARAMS: usize = 40;

/// Everything a diff found, ready to print.
#[derive(Debug, Clone, Default)]
pub struct Found<'a> {
    /// The sides, as written.
    pub old: &'a str,
    /// The new side.
    pub new: &'a str,
    /// Studies of both sides, compared.
    pub studies: &'a [StudyDiff],
    /// Studies of one side only: (name, in the new side).
    pub lone: &'a [(String, bool)],
    /// Parameters.
    pub params: &'a [ParamChange],
}

impl Found<'_> {
    /// True when the review has something to look at (the exit status 1 of `diff`).
    pub fn moved(&self) -> bool {
        self.studies.iter().any(StudyDiff::moved) || !self.lone.is_empty() || !self.params.is_empty()
    }
}

fn change(old: f64, new: f64) -> String {
    let d = new - old;
    if !d.is_finite() {
        return "—".into();
    }
    let sign = if d > 0.0 { "+" } else { "" };
    if old != 0.0 && old.is_finite() {
        format!("{sign}{} ({sign}{:.2} %)", eng(d), 100.0 * d / old.abs())
    } else {
        format!("{sign}{}", eng(d))
    }
}

/// How a diff is printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Aligned text tables, for a terminal.
    Text,
    /// GitHub markdown, for a CI job's summary.
    Markdown,
    /// The body of an HTML page ([`page`]).
    Html,
}

/// What is printed, in one format.
struct Out {
    format: Format,
    s: String,
}

impl Out {
    fn heading(&mut self, level: usize, text: &str) {
        let _ = match self.format {
            Format::Text => writeln!(self.s, "{text}"),
            Format::Markdown => writeln!(self.s, "\n{} {text}\n", "#".repeat(level)),
            Format::Html => writeln!(self.s, "<h{level}>{}</h{level}>", super::html::escape(text)),
        };
    }

    fn line(&mut self, text: &str) {
        let _ = match self.format {
            Format::Text => writeln!(self.s, "{text}"),
            Format::Markdown => writeln!(self.s, "{text}  "),
            Format::Html => writeln!(self.s, "<p>{}</p>", super::html::escape(text)),
        };
    }

    fn table(&mut self, t: &Table) {
        let text = match self.format {
            Format::Text => t.render(),
            Format::Markdown => t.markdown(),
            Format::Html => t.html(),
        };
        self.s.push_str(&text);
    }
}

/// The text of a diff in `format`.
pub fn render(f: &Found, format: Format) -> String {
    let mut o = Out { format, s: String::new() };
    o.heading(2, &format!("freqstudy diff {} → {}", f.old, f.new));
    if !f.moved() && f.studies.iter().all(|d| d.changes.is_empty()) {
        o.line("no change");
        return o.s;
    }
    for (name, added) in f.lone {
        o.line(&format!("study `{name}` {}", if *added { "added" } else { "removed" }));
    }
    for d in f.studies {
        study(&mut o, d);
    }
    parameters(&mut o, f.params);
    o.s
}

/// A self-contained HTML page of a diff (`diff --html`): the tables, then the overlay plots
/// `(study, file, SVG)` inline, in the style of the report pages.
pub fn page(f: &Found, overlays: &[(String, String, String)]) -> String {
    let mut h = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>diff {} → {} — freqstudy</title>\n<style>{}</style></head>\n<body>\n",
        super::html::escape(f.old),
        super::html::escape(f.new),
        super::html::STYLE
    );
    h.push_str(&render(f, Format::Html));
    if !overlays.is_empty() {
        h.push_str("<h3>Old (dashed) and new traces of the cases that moved</h3>\n");
    }
    for (study, file, svg) in overlays {
        let _ = writeln!(
            h,
            "<figure class=\"plot\">{}<figcaption>{}/{}</figcaption></figure>",
            super::html::strip_xml_header(svg),
            super::html::escape(study),
            super::html::escape(file)
        );
    }
    h.push_str("</body></html>\n");
    h
}

fn study(o: &mut Out, d: &StudyDiff) {
    o.heading(3, &format!("study {}", d.study));
    study_body(o, d);
}

fn study_body(o: &mut Out, d: &StudyDiff) {
    let renamed: Vec<String> = d.renamed.iter().map(|(a, b)| format!("{a} → {b}")).collect();
    for (what, names) in
        [("cases added", &d.added), ("cases removed", &d.removed), ("cases renamed (same results)", &renamed)]
    {
        if !names.is_empty() {
            o.line(&format!("{what}: {}", names.join(", ")));
        }
    }
    if d.changes.is_empty() && !d.moved() {
        o.line("no metric moved");
    }
    let beyond: Vec<_> = d.changes.iter().filter(|c| c.beyond).collect();
    let within = d.changes.len() - beyond.len();
    if !beyond.is_empty() {
        let mut t = Table::new(&[
            ("case", Align::Left),
            ("channel", Align::Left),
            ("metric", Align::Left),
            ("unit", Align::Left),
            ("old", Align::Right),
            ("new", Align::Right),
            ("change", Align::Right),
        ]);
        for c in beyond {
            t.row(vec![
                c.case.clone(),
                c.channel.clone(),
                c.metric.clone(),
                c.unit.clone(),
                eng(c.old),
                eng(c.new),
                change(c.old, c.new),
            ]);
        }
        o.table(&t);
    }
    if within > 0 {
        o.line(&format!("{within} more metric{} moved within the tolerance", super::plural(within)));
    }
    for f in &d.flips {
        o.line(&format!("expect flipped: {} {}: {} → {}", f.case, f.statement, f.old, f.new));
    }
    for op in &d.operations {
        let how = if op.appeared { "appeared" } else { "vanished" };
        o.line(&format!("operation {how}: {} {} at {} s", op.case, op.what, eng(op.t)));
    }
}

fn parameters(o: &mut Out, params: &[ParamChange]) {
    if params.is_empty() {
        return;
    }
    o.heading(3, "parameters");
    let mut t = Table::new(&[("where", Align::Left), ("old", Align::Right), ("new", Align::Right)]);
    let number = |t: &str| t.parse::<f64>().map_or_else(|_| t.to_string(), eng);
    for p in params.iter().take(MAX_PARAMS) {
        t.row(vec![p.path.clone(), number(&p.old), number(&p.new)]);
    }
    o.table(&t);
    if params.len() > MAX_PARAMS {
        o.line(&format!("… and {} more", params.len() - MAX_PARAMS));
    }
}

/// A trace CSV as columns: the names after `t`, and each one's points.
fn columns(text: &str) -> Vec<Column> {
    let mut reader = csv::ReaderBuilder::new().flexible(true).from_reader(text.as_bytes());
    let mut cols: Vec<Column> = match reader.headers() {
        Ok(h) => h.iter().skip(1).map(|n| (n.to_string(), Vec::new())).collect(),
        Err(_) => return Vec::new(),
    };
    for record in reader.records().flatten() {
        let mut cells = record.iter().map(|c| c.trim().parse::<f64>().unwrap_or(f64::NAN));
        let Some(t) = cells.next() else { continue };
        for ((_, points), v) in cols.iter_mut().zip(cells) {
            points.push((t, v));
        }
    }
    cols
}

/// The overlay plots of a study's moved cases (`diff -o DIR`): for each case with a metric
/// beyond the tolerance and each channel both traces hold, the old trace dashed and the new
/// solid, as `(file name, SVG)`, the file named `<case>.<channel>.svg`.
pub fn overlays(old: &StudyOutputs, new: &StudyOutputs, d: &StudyDiff) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (old_case, new_case) in d.moved_cases() {
        let (Some(a), Some(b)) = (old.traces.get(&old_case), new.traces.get(&new_case)) else { continue };
        let plots = case_overlays(&d.study, &new_case, &columns(a), &columns(b), &|_| true);
        out.extend(plots.into_iter().map(|(stem, svg)| (format!("{new_case}.{stem}.svg"), svg)));
    }
    out
}

/// The overlays of one case: for each channel both sides hold and `wanted` picks, the old
/// trace dashed and the new solid, as `(channel as a file stem, SVG)`.
pub fn case_overlays(
    study: &str,
    case: &str,
    old: &[Column],
    new: &[Column],
    wanted: &dyn Fn(&str) -> bool,
) -> Vec<(String, String)> {
    let end = |p: &[(f64, f64)]| p.last().map_or(0.0, |x| x.0);
    new.iter()
        .filter(|(name, _)| wanted(name))
        .filter_map(|(name, new_points)| {
            let (_, old_points) = old.iter().find(|(n, _)| n == name)?;
            let range = (0.0, end(old_points).max(end(new_points)).max(f64::MIN_POSITIVE));
            let title = format!("{study} {case}: {name}, old (dashed) and new");
            Some((file_stem(name), super::plot::overlay(&title, name, old_points.clone(), new_points.clone(), range)))
        })
        .collect()
}

/// One study's metric table and what else moved, as text, without its heading: what
/// `freqstudy test` prints under a case that left its golden trace.
pub fn study_text(d: &StudyDiff) -> String {
    let mut o = Out { format: Format::Text, s: String::new() };
    study_body(&mut o, d);
    o.s
}

/// A channel name as a file name: `speed(CHRF_G1)` → `speed_CHRF_G1`.
fn file_stem(channel: &str) -> String {
    let s: String = channel.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    s.trim_matches('_').to_string()
}
