//! User-facing diagnostics.
//!
//! A [`Diag`] is plain data: a stable code (`freqstudy::unknown_name`), a message, labelled spans
//! and a help line. It is rendered through miette against a [`SourceMap`], so every stage can
//! produce diagnostics without holding the source text. Codes are listed in
//! `docs/diagnostics.md`; tests and documentation refer to them.

use crate::source::{SourceMap, Span};
use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, SourceCode};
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

/// Renders a list of diagnostics, one after the other.
pub fn render_all(diags: &[Diag], sources: &SourceMap) -> String {
    diags.iter().map(|d| d.render_plain(sources)).collect()
}

/// True when any diagnostic is an error.
pub fn has_errors(diags: &[Diag]) -> bool {
    diags.iter().any(Diag::is_error)
}

/// A diagnostic bound to its source text, in the shape miette wants. Labels in a file other
/// than the primary one become related diagnostics of their own ("first defined here").
#[derive(Debug)]
struct Rendered {
    code: &'static str,
    message: String,
    help: Option<String>,
    severity: Severity,
    source: Option<NamedSource<String>>,
    labels: Vec<LabeledSpan>,
    related: Vec<Rendered>,
}

impl Rendered {
    fn new(diag: &Diag, sources: &SourceMap) -> Self {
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
        let source = primary.map(|f| {
            let file = sources.file(f);
            NamedSource::new(file.name.clone(), file.text.to_string())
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

impl fmt::Display for Rendered {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Rendered {}

impl miette::Diagnostic for Rendered {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help.as_ref().map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.source.as_ref().map(|s| s as &dyn SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        if self.labels.is_empty() { None } else { Some(Box::new(self.labels.iter().cloned())) }
    }

    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn miette::Diagnostic> + 'a>> {
        if self.related.is_empty() {
            None
        } else {
            Some(Box::new(self.related.iter().map(|r| r as &dyn miette::Diagnostic)))
        }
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
