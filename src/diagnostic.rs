//! User-facing diagnostics.
//!
//! A [`Diag`] is plain data: a stable code (`freqstudy::unknown_name`), a message, labelled spans
//! and a help line. It is rendered through miette against a [`SourceMap`], so every stage can
//! produce diagnostics without holding the source text. Codes are listed in
//! `docs/diagnostics.md`; tests and documentation refer to them.

use crate::source::{SourceFile, SourceMap, Span};
use miette::{
    GraphicalReportHandler, GraphicalTheme, LabeledSpan, MietteError, MietteSpanContents, SourceCode, SourceSpan,
    SpanContents,
};
use std::collections::BTreeMap;
use std::fmt;

/// How serious a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// The input cannot be used.
    Error,
    /// The input is used, but something looks wrong.
    Warning,
}

/// One labelled span.
#[derive(Debug, Clone)]
pub struct Label {
    /// Where.
    pub span: Span,
    /// What the reader should see next to the caret.
    pub text: String,
}

/// A diagnostic: what is wrong, where, and how to fix it.
#[derive(Debug, Clone)]
pub struct Diag {
    /// Stable code, e.g. `freqstudy::unknown_name`.
    pub code: &'static str,
    /// One-sentence statement of what is wrong.
    pub message: String,
    /// Spans; the first is the primary one.
    pub labels: Vec<Label>,
    /// How to fix it.
    pub help: Option<String>,
    /// Error or warning.
    pub severity: Severity,
}

impl Diag {
    /// An error with a code and a message, no span yet.
    pub fn error(code: &'static str, message: impl Into<String>) -> Self {
        Diag { code, message: message.into(), labels: Vec::new(), help: None, severity: Severity::Error }
    }

    /// A warning with a code and a message.
    pub fn warning(code: &'static str, message: impl Into<String>) -> Self {
        Diag { severity: Severity::Warning, ..Diag::error(code, message) }
    }

    /// Adds a labelled span.
    #[must_use]
    pub fn label(mut self, span: Span, text: impl Into<String>) -> Self {
        self.labels.push(Label { span, text: text.into() });
        self
    }

    /// Sets the help line.
    #[must_use]
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// True for errors.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// Renders without colour, at a fixed width (the form used in snapshot tests).
    pub fn render_plain(&self, sources: &SourceMap) -> String {
        let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor()).with_width(100);
        self.render_with(&handler, sources)
    }

    /// Renders for a terminal (colour when `color` is true).
    pub fn render_terminal(&self, sources: &SourceMap, color: bool) -> String {
        let theme = if color { GraphicalTheme::unicode() } else { GraphicalTheme::unicode_nocolor() };
        let handler = GraphicalReportHandler::new_themed(theme).with_width(100);
        self.render_with(&handler, sources)
    }

    fn render_with(&self, handler: &GraphicalReportHandler, sources: &SourceMap) -> String {
        let report = Rendered::new(self, sources);
        let mut out = String::new();
        if handler.render_report(&mut out, &report).is_err() {
            // Rendering into a String cannot fail short of a bug in miette; keep the message.
            out = format!("{}: {}\n", self.code, self.message);
        }
        out
    }
}

/// The most diagnostics rendered in full by [`render_all`] and [`render_list`]; the rest are
/// counted by code.
pub const SHOWN: usize = 50;

/// Renders a list of diagnostics, one after the other (the plain form of [`render_list`]).
pub fn render_all(diags: &[Diag], sources: &SourceMap) -> String {
    let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor()).with_width(100);
    render_many(diags, sources, &handler)
}

/// Renders a list of diagnostics for a terminal: the first [`SHOWN`] in full, then one line
/// that counts the others by code.
pub fn render_list(diags: &[Diag], sources: &SourceMap, color: bool) -> String {
    let theme = if color { GraphicalTheme::unicode() } else { GraphicalTheme::unicode_nocolor() };
    render_many(diags, sources, &GraphicalReportHandler::new_themed(theme).with_width(100))
}

fn render_many(diags: &[Diag], sources: &SourceMap, handler: &GraphicalReportHandler) -> String {
    let mut out: String = diags.iter().take(SHOWN).map(|d| d.render_with(handler, sources)).collect();
    if diags.len() > SHOWN {
        let rest = &diags[SHOWN..];
        let mut by_code: BTreeMap<&str, usize> = BTreeMap::new();
        for d in rest {
            *by_code.entry(d.code).or_default() += 1;
        }
        let mut counts: Vec<(&str, usize)> = by_code.into_iter().collect();
        counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
        let errors = rest.iter().filter(|d| d.is_error()).count();
        let what = match (errors, rest.len() - errors) {
            (e, 0) => format!("{e} more error{}", if e == 1 { "" } else { "s" }),
            (0, w) => format!("{w} more warning{}", if w == 1 { "" } else { "s" }),
            (e, w) => format!("{e} more error{} and {w} warning{}", plural(e), plural(w)),
        };
        let list: Vec<String> = counts.iter().map(|(c, n)| format!("{n} × {c}")).collect();
        out.push_str(&format!("… and {what} not shown: {}\n", list.join(", ")));
    }
    out
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// True when any diagnostic is an error.
pub fn has_errors(diags: &[Diag]) -> bool {
    diags.iter().any(Diag::is_error)
}

/// A diagnostic bound to its source text, in the shape miette wants. Labels in a file other
/// than the primary one become related diagnostics of their own ("first defined here").
#[derive(Debug)]
struct Rendered<'a> {
    code: &'static str,
    message: String,
    help: Option<String>,
    severity: Severity,
    source: Option<Excerpt<'a>>,
    labels: Vec<LabeledSpan>,
    related: Vec<Rendered<'a>>,
}

impl<'a> Rendered<'a> {
    fn new(diag: &Diag, sources: &'a SourceMap) -> Self {
        let primary = diag.labels.first().map(|l| l.span.file);
        let mut labels = Vec::new();
        let mut related = Vec::new();
        for (i, l) in diag.labels.iter().enumerate() {
            if Some(l.span.file) == primary {
                let span: miette::SourceSpan = (l.span.start as usize, l.span.len()).into();
                labels.push(if i == 0 {
                    LabeledSpan::new_primary_with_span(Some(l.text.clone()), span)
                } else {
                    LabeledSpan::new_with_span(Some(l.text.clone()), span)
                });
            } else {
                let sub = Diag {
                    code: diag.code,
                    message: l.text.clone(),
                    labels: vec![Label { span: l.span, text: l.text.clone() }],
                    help: None,
                    severity: Severity::Warning,
                };
                related.push(Rendered::new(&sub, sources));
            }
        }
        let source = primary.map(|f| Excerpt {
            file: sources.file(f),
            labels: labels.iter().map(|l| (l.offset(), l.offset() + l.len())).collect(),
        });
        Rendered {
            code: diag.code,
            message: diag.message.clone(),
            help: diag.help.clone(),
            severity: diag.severity,
            source,
            labels,
            related,
        }
    }
}

impl fmt::Display for Rendered<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Rendered<'_> {}

impl miette::Diagnostic for Rendered<'_> {
    fn code<'r>(&'r self) -> Option<Box<dyn fmt::Display + 'r>> {
        Some(Box::new(self.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'r>(&'r self) -> Option<Box<dyn fmt::Display + 'r>> {
        self.help.as_ref().map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.source.as_ref().map(|s| s as &dyn SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        if self.labels.is_empty() { None } else { Some(Box::new(self.labels.iter().cloned())) }
    }

    fn related<'r>(&'r self) -> Option<Box<dyn Iterator<Item = &'r dyn miette::Diagnostic> + 'r>> {
        if self.related.is_empty() {
            None
        } else {
            Some(Box::new(self.related.iter().map(|r| r as &dyn miette::Diagnostic)))
        }
    }
}

/// A line longer than this (bytes) is not shown whole: only [`MARGIN`] bytes either side of
/// the label on it.
const LONG_LINE: usize = 400;
/// What is kept of a long line either side of a label.
const MARGIN: usize = 120;

/// A file's text as miette reads it for one diagnostic. miette's own reading of a `str` scans
/// the text from its start for every span (and a `NamedSource` is a copy of it), so a long
/// file with many diagnostics took time in their product; this one finds lines by binary
/// search in the file's line index and hands miette a few lines around each span. A line
/// longer than [`LONG_LINE`] is cut to [`MARGIN`] bytes either side of the span, so that
/// the columns miette pads to stay small (it panics past 65 535) and a long line is not
/// printed once per diagnostic on it.
#[derive(Debug)]
struct Excerpt<'a> {
    file: &'a SourceFile,
    /// The diagnostic's labels in this file (start, end): a cut never goes through one.
    labels: Vec<(usize, usize)>,
}

impl Excerpt<'_> {
    /// The start and end (after its line break) of line `k`.
    fn line(&self, k: usize) -> (usize, usize) {
        let starts = self.file.line_starts();
        (starts[k], starts.get(k + 1).copied().unwrap_or(self.file.text.len()))
    }

    fn long(&self, k: usize) -> bool {
        let (a, b) = self.line(k);
        b - a > LONG_LINE
    }

    /// `at` moved left past any label it would cut, then to a character boundary.
    fn cut_left(&self, mut at: usize, floor: usize) -> usize {
        for &(a, b) in &self.labels {
            if a < at && at < b {
                at = a.max(floor);
            }
        }
        while at > floor && !self.file.text.is_char_boundary(at) {
            at -= 1;
        }
        at
    }

    /// `at` moved right past any label it would cut, then to a character boundary.
    fn cut_right(&self, mut at: usize, ceiling: usize) -> usize {
        for &(a, b) in &self.labels {
            if a < at && at < b {
                at = b.min(ceiling);
            }
        }
        while at < ceiling && !self.file.text.is_char_boundary(at) {
            at += 1;
        }
        at
    }
}

impl SourceCode for Excerpt<'_> {
    fn read_span<'b>(
        &'b self,
        span: &SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn SpanContents<'b> + 'b>, MietteError> {
        let text = self.file.text.as_bytes();
        let (off, end) = (span.offset(), span.offset() + span.len());
        if end > text.len() {
            return Err(MietteError::OutOfBounds);
        }
        let (first, last) = (self.file.line_of(off), self.file.line_of(end.saturating_sub(1).max(off)));
        let is_label = self.labels.contains(&(off, end));
        if !is_label && (first..=last).any(|k| self.long(k)) {
            // A span miette made by joining two labels' contexts across a long line: refused,
            // so the two are shown apart, each cut around its own label.
            return Err(MietteError::OutOfBounds);
        }
        // miette's reading, on whole lines enough around the span to give the same answer.
        let lines = self.file.line_starts();
        // From one byte before the span: miette looks there for the end of an empty span.
        let w_line = self.file.line_of(off.saturating_sub(1)).saturating_sub(before);
        let w0 = lines[w_line];
        let w1 = lines.get(last + after + 3).copied().unwrap_or(text.len());
        let window = &text[w0..w1];
        let c = <[u8] as SourceCode>::read_span(window, &(off - w0, span.len()).into(), before, after)?;
        let (mut s, mut e) = (c.span().offset() + w0, c.span().offset() + w0 + c.span().len());
        let mut line = c.line() + w_line;
        if self.long(first) {
            let (first_start, _) = self.line(first);
            let cut = self.cut_left(off.saturating_sub(MARGIN).max(first_start), first_start);
            if cut > s {
                // The lines before are dropped with the start of this one.
                s = cut;
                line = first;
            }
        }
        if self.long(last) {
            let (_, last_end) = self.line(last);
            let cut = self.cut_right((end + MARGIN).min(last_end), last_end);
            e = e.min(cut.max(s));
        }
        let data = &text[s..e];
        Ok(Box::new(MietteSpanContents::new_named(
            self.file.name.clone(),
            data,
            (s, e - s).into(),
            line,
            c.column(),
            c.line_count() + w_line,
        )))
    }
}

/// The closest candidate to `name` (edit distance at most a third of its length, at least 1),
/// for "did you mean …?" help lines. Case differences count half; swapping two neighbouring
/// letters counts as one edit (`Dtrub` is one edit from `Dturb`).
pub fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(1) * 2;
    candidates
        .into_iter()
        .filter(|c| *c != name)
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, c)| (*d, *c))
        .map(|(_, c)| c)
}

/// What to tell the reader about a name that is not known: the candidate it probably meant,
/// and the help line, "did you mean `X`? ACCEPTED" when a candidate is close, ACCEPTED (what
/// may be written there) alone otherwise. Every unknown-name diagnostic builds its help line
/// here, so that a misspelling gets the same suggestion in every context.
pub fn suggest<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
    accepted: impl fmt::Display,
) -> (Option<&'a str>, String) {
    let meant = did_you_mean(name, candidates);
    let accepted = accepted.to_string();
    let help = match (meant, accepted.is_empty()) {
        (Some(m), true) => format!("did you mean `{m}`?"),
        (Some(m), false) => format!("did you mean `{m}`? {accepted}"),
        (None, _) => accepted,
    };
    (meant, help)
}

/// The help line of [`suggest`] alone.
pub fn unknown_help<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
    accepted: impl fmt::Display,
) -> String {
    suggest(name, candidates, accepted).1
}

/// Optimal-string-alignment distance in half-units: a change of case costs 1; an insertion, a
/// deletion, a substitution or the swap of two neighbours 2.
fn edit_distance(a: &str, b: &str) -> usize {
    if a == b {
        return 0;
    }
    if a.eq_ignore_ascii_case(b) {
        return 1;
    }
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let sub = |x: char, y: char| {
        if x == y {
            0
        } else if x.eq_ignore_ascii_case(&y) {
            1
        } else {
            2
        }
    };
    // Three rows: two back (for swaps), one back, and the current one.
    let mut before: Vec<usize> = vec![0; b.len() + 1];
    let mut prev: Vec<usize> = (0..=b.len()).map(|j| 2 * j).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = 2 * i;
        for j in 1..=b.len() {
            let mut d = (prev[j - 1] + sub(a[i - 1], b[j - 1])).min(prev[j] + 2).min(cur[j - 1] + 2);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d = d.min(before[j - 2] + 2);
            }
            cur[j] = d;
        }
        std::mem::swap(&mut before, &mut prev);
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::source::FileId;

    fn one_file(text: &str) -> (SourceMap, FileId) {
        let mut sources = SourceMap::new();
        let id = sources.add("t.study", "t.study", text);
        (sources, id)
    }

    #[test]
    fn a_label_far_along_a_long_line_is_shown_with_the_line_cut_around_it() {
        let text = format!("a\n{}x{}\nb\n", " ".repeat(70_000), " ".repeat(70_000));
        let (sources, f) = one_file(&text);
        let d = Diag::error("freqstudy::syntax", "here").label(Span::new(f, 70_002, 70_003), "this").help("h");
        let out = d.render_plain(&sources);
        assert!(out.contains("[t.study:2:70001]") && out.contains("╰── this"), "{out}");
        assert!(out.len() < 2 * (LONG_LINE + 2 * MARGIN), "{} bytes", out.len());
        // Two labels far apart on that line: each shown on its own cut, none panics.
        let d = d.label(Span::new(f, 5, 6), "and here");
        let out = d.render_plain(&sources);
        assert!(out.contains("╰── this") && out.contains("╰── and here"), "{out}");
        assert!(out.len() < 4 * (LONG_LINE + 2 * MARGIN), "{} bytes", out.len());
    }

    #[test]
    fn the_excerpt_reads_what_miette_reads_from_the_whole_text() {
        // Short lines, \r\n and lone \r breaks, spans anywhere, empty ones included.
        let text = "ab\ncd\r\nef\rgh\n\nij klm\nn\n";
        let (sources, f) = one_file(text);
        let file = sources.file(f);
        for off in 0..text.len() {
            for len in 0..=(text.len() - off).min(6) {
                let excerpt = Excerpt { file, labels: vec![(off, off + len)] };
                for (before, after) in [(0, 0), (1, 1), (2, 2)] {
                    let span: SourceSpan = (off, len).into();
                    let want = text.read_span(&span, before, after);
                    let got = excerpt.read_span(&span, before, after);
                    match (want, got) {
                        (Ok(w), Ok(g)) => {
                            let at = format!("{off}+{len} ({before}, {after})");
                            assert_eq!(w.data(), g.data(), "{at}");
                            assert_eq!(w.span(), g.span(), "{at}");
                            assert_eq!(
                                (w.line(), w.column(), w.line_count()),
                                (g.line(), g.column(), g.line_count()),
                                "{at}"
                            );
                        }
                        (Err(_), Err(_)) => {}
                        (w, g) => panic!("{off}+{len}: {:?} vs {:?}", w.is_ok(), g.is_ok()),
                    }
                }
            }
        }
    }

    #[test]
    fn past_fifty_diagnostics_the_rest_are_counted_by_code() {
        let (sources, f) = one_file("x\n");
        let mut diags: Vec<Diag> =
            (0..60).map(|_| Diag::error("freqstudy::syntax", "bad").label(Span::new(f, 0, 1), "here")).collect();
        diags.extend((0..3).map(|_| Diag::warning("freqstudy::unknown_name", "odd").label(Span::new(f, 0, 1), "here")));
        let out = render_all(&diags, &sources);
        assert_eq!(out.matches("× bad").count(), SHOWN);
        assert!(
            out.ends_with(
                "… and 10 more errors and 3 warnings not shown: 10 × freqstudy::syntax, 3 × freqstudy::unknown_name\n"
            ),
            "{out}"
        );
    }

    #[test]
    fn suggests_close_names_only() {
        let names = ["CHRF_G1", "CHRF_G2", "CTCL_G5"];
        assert_eq!(did_you_mean("CHRF_G3", names), Some("CHRF_G1"));
        assert_eq!(did_you_mean("chrf_g2", names), Some("CHRF_G2"));
        assert_eq!(did_you_mean("XYZ", names), None);
        assert_eq!(did_you_mean("Tww", ["Tw", "Tr", "Tg"]), Some("Tw"));
    }

    #[test]
    fn a_swap_of_neighbours_is_one_edit() {
        assert_eq!(edit_distance("Dtrub", "Dturb"), 2);
        assert_eq!(edit_distance("ab", "ba"), 2);
        assert_eq!(edit_distance("abc", "abc"), 0);
        assert_eq!(edit_distance("kitten", "sitting"), 6);
        assert_eq!(did_you_mean("Dtrub", ["Dturb", "Tw", "At", "qNL"]), Some("Dturb"));
        assert_eq!(did_you_mean("sepeed", ["speed", "pm"]), Some("speed"));
    }

    #[test]
    fn the_help_line_puts_the_suggestion_first() {
        assert_eq!(unknown_help("Dtrub", ["Dturb"], "hygov takes Dturb"), "did you mean `Dturb`? hygov takes Dturb");
        assert_eq!(unknown_help("XYZ", ["Dturb"], "hygov takes Dturb"), "hygov takes Dturb");
        assert_eq!(unknown_help("Dtrub", ["Dturb"], ""), "did you mean `Dturb`?");
        assert_eq!(suggest("Dtrub", ["Dturb"], "").0, Some("Dturb"));
    }
}
