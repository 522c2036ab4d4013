//! The canonical layout of a `.study` file (`freqstudy fmt`; docs/language.md, "Layout").
//!
//! The AST keeps no comments, so the layout is printed from the pest parse tree and the source
//! text: every statement is re-printed from its tokens (joined by single spaces, parameter
//! blocks re-laid), and the comments found in the source are put back, each before the line
//! that follows it (a comment on its own line) or at the end of the line that holds the token
//! before it (a trailing comment). The crate's parser checks the text first, so a file that
//! does not parse gets the same diagnostics as `freqstudy check` and is never rewritten.

use crate::diagnostic::Diag;
use crate::source::FileId;
use pest::Parser as _;
use pest::iterators::Pair;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/study.pest"]
struct LayoutParser;

/// Widest line a parameter block (or a case body) is kept on; longer ones are broken, one
/// parameter (statement) a line.
pub const WIDTH: usize = 100;

const INDENT: &str = "    ";

/// The text in the canonical layout; the parser's diagnostics (file id 0) if it does not parse.
pub fn format(text: &str) -> Result<String, Vec<Diag>> {
    super::parse(FileId(0), text).map_err(|d| vec![d])?;
    let file = LayoutParser::parse(Rule::file, text)
        .ok()
        .and_then(|mut p| p.next())
        .ok_or_else(|| vec![Diag::error("freqstudy::syntax", "the layout parser refused a file the parser accepts")])?;
    let mut p = Printer { text, comments: scan_comments(text), lines: Vec::new() };
    for item in file.into_inner().filter(|i| i.as_rule() != Rule::EOI) {
        p.stmt(&item, 0);
    }
    Ok(p.finish())
}

/// A line comment: where its `#` is, its text, and whether only whitespace precedes it on its
/// line.
#[derive(Debug, Clone)]
struct Comment {
    pos: usize,
    text: String,
    own_line: bool,
}

/// Every `#` comment of a text that parses (a `#` inside a string is not one).
fn scan_comments(text: &str) -> Vec<Comment> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let (mut i, mut in_str) = (0, false);
    while i < b.len() {
        match b[i] {
            b'"' => in_str = !in_str,
            b'\\' if in_str => i += 1,
            b'\n' => in_str = false,
            b'#' if !in_str => {
                let end = text[i..].find('\n').map_or(text.len(), |n| i + n);
                let line_start = text[..i].rfind('\n').map_or(0, |n| n + 1);
                out.push(Comment {
                    pos: i,
                    text: text[i..end].trim_end().to_string(),
                    own_line: text[line_start..i].trim().is_empty(),
                });
                i = end;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// True when the source line before the one holding `pos` is blank and only whitespace
/// precedes `pos` on its own line.
fn blank_before(text: &str, pos: usize) -> bool {
    let before = &text[..pos];
    let Some(line_start) = before.rfind('\n') else { return false };
    if !before[line_start + 1..].trim().is_empty() {
        return false;
    }
    let prev = &before[..line_start];
    let prev_start = prev.rfind('\n').map_or(0, |n| n + 1);
    prev[prev_start..].trim().is_empty()
}

/// One token: a leaf of the parse tree, or punctuation written between leaves.
#[derive(Debug, Clone)]
struct Tok {
    text: String,
    start: usize,
    /// False for punctuation (`{`, `(`, `,`, `--`, …).
    word: bool,
}

/// How an output line was produced.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// A statement, a parameter of a broken block, or an opener.
    Stmt,
    /// The `}` of a broken block or body.
    Closer,
    /// A continuation of a long `plot`.
    Continuation,
}

#[derive(Debug, Clone)]
struct Line {
    indent: usize,
    text: String,
    /// Source offset of the line's first token.
    start: usize,
    kind: Kind,
}

struct Printer<'a> {
    text: &'a str,
    comments: Vec<Comment>,
    lines: Vec<Line>,
}

fn width(indent: usize, s: &str) -> usize {
    indent * INDENT.len() + s.chars().count()
}

/// Canonical spelling of a number: a `0` before a leading `.`, no `.` without digits after it,
/// no leading zeros in the integer part or the exponent, a lower-case `e`, no `+` in the
/// exponent. Digits after the point are kept as written (`1.10` stays `1.10`).
fn number(s: &str) -> String {
    let (sign, rest) = match s.as_bytes().first() {
        Some(b'+' | b'-') => s.split_at(1),
        _ => ("", s),
    };
    let (mant, exp) = match rest.find(['e', 'E']) {
        Some(i) => (&rest[..i], Some(&rest[i + 1..])),
        None => (rest, None),
    };
    let (int, frac) = mant.split_once('.').map_or((mant, ""), |(i, f)| (i, f));
    let int = int.trim_start_matches('0');
    let mut out = format!("{sign}{}", if int.is_empty() { "0" } else { int });
    if !frac.is_empty() {
        out.push('.');
        out.push_str(frac);
    }
    if let Some(exp) = exp {
        let (esign, digits) = match exp.as_bytes().first() {
            Some(b'-') => ("-", &exp[1..]),
            Some(b'+') => ("", &exp[1..]),
            _ => ("", exp),
        };
        let digits = digits.trim_start_matches('0');
        out.push('e');
        out.push_str(esign);
        out.push_str(if digits.is_empty() { "0" } else { digits });
    }
    out
}

/// Punctuation written between `from` and `to` (whitespace and comments skipped).
fn gap_tokens(text: &str, from: usize, to: usize, out: &mut Vec<Tok>) {
    let mut i = from;
    while i < to {
        let rest = &text[i..to];
        let c = rest.chars().next().unwrap_or(' ');
        if c.is_whitespace() {
            i += c.len_utf8();
        } else if c == '#' {
            i += rest.find('\n').unwrap_or(rest.len());
        } else {
            let n = if rest.starts_with("--") || rest.starts_with("->") { 2 } else { c.len_utf8() };
            out.push(Tok { text: rest[..n].to_string(), start: i, word: false });
            i += n;
        }
    }
}

/// The tokens of a pair, in order.
fn tokens(text: &str, pair: &Pair<Rule>, out: &mut Vec<Tok>) {
    let span = pair.as_span();
    match pair.as_rule() {
        Rule::number => {
            out.push(Tok { text: number(pair.as_str()), start: span.start(), word: true });
            return;
        }
        Rule::string => {
            out.push(Tok { text: pair.as_str().to_string(), start: span.start(), word: true });
            return;
        }
        _ => {}
    }
    let mut cursor = span.start();
    let mut any = false;
    for child in pair.clone().into_inner() {
        any = true;
        gap_tokens(text, cursor, child.as_span().start(), out);
        cursor = child.as_span().end();
        tokens(text, &child, out);
    }
    if any {
        gap_tokens(text, cursor, span.end(), out);
    } else {
        let s = pair.as_str().trim_end();
        // Keyword-less punctuation rules (`<=`) are not words: no difference in spacing here.
        out.push(Tok { text: s.to_string(), start: span.start(), word: true });
    }
}

/// The tokens joined: one space between tokens, none inside `(…)`, `[…]`, around `.`, before
/// `,`, or between a name and its `(`.
fn join(toks: &[Tok]) -> String {
    let mut s = String::new();
    for (i, t) in toks.iter().enumerate() {
        if i > 0 {
            let a = &toks[i - 1];
            let tight = matches!(t.text.as_str(), ")" | "," | "." | "]")
                || matches!(a.text.as_str(), "(" | "." | "[")
                || (t.text == "(" && a.word);
            if !tight {
                s.push(' ');
            }
        }
        s.push_str(&t.text);
    }
    s
}

/// The block a statement ends with (`line … { … }`, `at 1 s fault bus B { … }`), if any.
fn trailing_block<'i>(pair: &Pair<'i, Rule>) -> Option<Pair<'i, Rule>> {
    let last = pair.clone().into_inner().last()?;
    if last.as_rule() == Rule::block { Some(last) } else { trailing_block(&last) }
}

impl Printer<'_> {
    fn toks(&self, pair: &Pair<Rule>) -> Vec<Tok> {
        let mut v = Vec::new();
        tokens(self.text, pair, &mut v);
        v
    }

    fn has_comment(&self, from: usize, to: usize) -> bool {
        self.comments.iter().any(|c| c.pos >= from && c.pos < to)
    }

    fn push(&mut self, indent: usize, text: String, start: usize, kind: Kind) {
        self.lines.push(Line { indent, text, start, kind });
    }

    fn stmt(&mut self, pair: &Pair<Rule>, indent: usize) {
        match pair.as_rule() {
            Rule::generator
            | Rule::relay
            | Rule::study
            | Rule::sweep
            | Rule::tune
            | Rule::dispatch
            | Rule::contingencies => {
                self.body(pair, indent, false);
            }
            Rule::case => self.body(pair, indent, true),
            Rule::plot => self.plot(pair, indent),
            _ => self.simple(pair, indent),
        }
    }

    /// A statement holding statements: `head {`, one statement a line, `}`. A case with one
    /// short statement and no comment stays on one line.
    fn body(&mut self, pair: &Pair<Rule>, indent: usize, may_inline: bool) {
        let toks = self.toks(pair);
        let start = pair.as_span().start();
        let Some(open) = toks.iter().position(|t| t.text == "{") else {
            self.push(indent, join(&toks), start, Kind::Stmt);
            return;
        };
        let head = join(&toks[..open]);
        let open_pos = toks[open].start;
        let close_pos = toks.last().map_or(open_pos, |t| t.start);
        let children: Vec<Pair<Rule>> = pair.clone().into_inner().filter(|c| c.as_span().start() > open_pos).collect();
        let commented = self.has_comment(open_pos, close_pos);
        if children.is_empty() && !commented {
            self.push(indent, format!("{head} {{}}"), start, Kind::Stmt);
            return;
        }
        if may_inline && children.len() == 1 && !commented {
            let mark = self.lines.len();
            self.stmt(&children[0], indent + 1);
            if self.lines.len() == mark + 1 {
                let inner = self.lines.pop().map(|l| l.text).unwrap_or_default();
                let one = format!("{head} {{ {inner} }}");
                if width(indent, &one) <= WIDTH {
                    self.push(indent, one, start, Kind::Stmt);
                    return;
                }
            } else {
                self.lines.truncate(mark);
            }
        }
        self.push(indent, format!("{head} {{"), start, Kind::Stmt);
        for c in &children {
            self.stmt(c, indent + 1);
        }
        self.push(indent, "}".into(), close_pos, Kind::Closer);
    }

    /// `plot` on one line; when too long, its `cases`, `from … to` and `y … to` on
    /// continuation lines.
    fn plot(&mut self, pair: &Pair<Rule>, indent: usize) {
        let toks = self.toks(pair);
        let start = pair.as_span().start();
        let one = join(&toks);
        if width(indent, &one) <= WIDTH {
            self.push(indent, one, start, Kind::Stmt);
            return;
        }
        let cuts: Vec<usize> = pair
            .clone()
            .into_inner()
            .filter(|c| matches!(c.as_rule(), Rule::plot_cases | Rule::plot_range | Rule::plot_y))
            .map(|c| c.as_span().start())
            .collect();
        let mut from = 0;
        for (k, &cut) in cuts.iter().chain(std::iter::once(&usize::MAX)).enumerate() {
            let to = toks.iter().position(|t| t.start >= cut).unwrap_or(toks.len());
            if to > from {
                let (i, kind) = if k == 0 { (indent, Kind::Stmt) } else { (indent + 1, Kind::Continuation) };
                self.push(i, join(&toks[from..to]), toks[from].start, kind);
            }
            from = to;
        }
    }

    /// A one-line statement; its trailing parameter block on the line when short and without
    /// comments, else one parameter a line.
    fn simple(&mut self, pair: &Pair<Rule>, indent: usize) {
        let toks = self.toks(pair);
        let start = pair.as_span().start();
        let Some(block) = trailing_block(pair) else {
            self.push(indent, join(&toks), start, Kind::Stmt);
            return;
        };
        let bstart = block.as_span().start();
        let head = join(&toks.iter().filter(|t| t.start < bstart).cloned().collect::<Vec<_>>());
        let close_pos = toks.last().map_or(bstart, |t| t.start);
        let params: Vec<(String, usize)> =
            block.into_inner().map(|p| (join(&self.toks(&p)), p.as_span().start())).collect();
        if !self.has_comment(bstart, close_pos) {
            let one = if params.is_empty() {
                format!("{head} {{}}")
            } else {
                let ps: Vec<&str> = params.iter().map(|(s, _)| s.as_str()).collect();
                format!("{head} {{ {} }}", ps.join("  "))
            };
            if width(indent, &one) <= WIDTH {
                self.push(indent, one, start, Kind::Stmt);
                return;
            }
        }
        self.push(indent, format!("{head} {{"), start, Kind::Stmt);
        for (p, at) in params {
            self.push(indent + 1, p, at, Kind::Stmt);
        }
        self.push(indent, "}".into(), close_pos, Kind::Closer);
    }

    /// The lines with the comments put back and blank lines kept (one at most).
    fn finish(self) -> String {
        let n = self.lines.len();
        // Comments before each line (index n: after the last), and trailing each line.
        let mut before: Vec<Vec<(String, bool)>> = vec![Vec::new(); n + 1];
        let mut trail: Vec<Option<String>> = vec![None; n];
        let inner_indent =
            |i: usize| self.lines.get(i).map_or(0, |l: &Line| l.indent + usize::from(l.kind == Kind::Closer));
        for c in &self.comments {
            let i = self.lines.partition_point(|l| l.start < c.pos);
            if c.own_line || i == 0 {
                before[i].push((c.text.clone(), blank_before(self.text, c.pos)));
            } else if let Some(prev) = trail[i - 1].replace(c.text.clone()) {
                // Two comments trail the same line: the earlier goes on its own line before it.
                before[i - 1].push((prev, false));
            }
        }
        let mut out = String::new();
        let mut opener = true; // at the start of the file or just after a `{`
        let emit = |out: &mut String, indent: usize, text: &str, blank: bool, opener: &mut bool| {
            if blank && !*opener {
                out.push('\n');
            }
            for _ in 0..indent {
                out.push_str(INDENT);
            }
            out.push_str(text);
            out.push('\n');
        };
        for i in 0..=n {
            let ind = inner_indent(i);
            for (text, blank) in &before[i] {
                emit(&mut out, ind, text, *blank, &mut opener);
                opener = false;
            }
            let Some(l) = self.lines.get(i) else { break };
            let blank = l.kind == Kind::Stmt && blank_before(self.text, l.start);
            let text = match &trail[i] {
                Some(c) => format!("{}  {c}", l.text),
                None => l.text.clone(),
            };
            emit(&mut out, l.indent, &text, blank, &mut opener);
            opener = l.text.ends_with('{');
        }
        out
    }
}

/// A unified diff (`---`/`+++` headers, `@@` hunks with three lines of context) from `old` to
/// `new`, line by line; empty when they are equal.
pub fn diff(old: &str, new: &str, name: &str) -> String {
    const CONTEXT: usize = 3;
    if old == new {
        return String::new();
    }
    let a: Vec<&str> = old.lines().collect();
    let b: Vec<&str> = new.lines().collect();
    let ops = diff_ops(&a, &b);
    let mut out = format!("--- {name}\n+++ {name} (formatted)\n");
    let changed: Vec<usize> = (0..ops.len()).filter(|&k| ops[k].0 != ' ').collect();
    let mut k = 0;
    while k < changed.len() {
        let first = changed[k];
        let mut last = first;
        while k + 1 < changed.len() && changed[k + 1] <= last + 2 * CONTEXT + 1 {
            k += 1;
            last = changed[k];
        }
        k += 1;
        let lo = first.saturating_sub(CONTEXT);
        let hi = (last + CONTEXT + 1).min(ops.len());
        // Line numbers where the hunk starts, 1-based.
        let a0 = ops[..lo].iter().filter(|o| o.0 != '+').count();
        let b0 = ops[..lo].iter().filter(|o| o.0 != '-').count();
        let an = ops[lo..hi].iter().filter(|o| o.0 != '+').count();
        let bn = ops[lo..hi].iter().filter(|o| o.0 != '-').count();
        out.push_str(&format!("@@ -{},{an} +{},{bn} @@\n", a0 + usize::from(an > 0), b0 + usize::from(bn > 0)));
        for (tag, line) in &ops[lo..hi] {
            out.push(*tag);
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// Line operations (`' '` kept, `-` removed, `+` added): a longest common subsequence of the
/// lines between the common prefix and suffix (replaced wholesale when that part is huge).
fn diff_ops<'a>(a: &[&'a str], b: &[&'a str]) -> Vec<(char, &'a str)> {
    let pre = a.iter().zip(b).take_while(|(x, y)| x == y).count();
    let suf = a[pre..].iter().rev().zip(b[pre..].iter().rev()).take_while(|(x, y)| x == y).count();
    let (am, bm) = (&a[pre..a.len() - suf], &b[pre..b.len() - suf]);
    let mut ops: Vec<(char, &str)> = a[..pre].iter().map(|l| (' ', *l)).collect();
    if am.len().saturating_mul(bm.len()) > 25_000_000 {
        ops.extend(am.iter().map(|l| ('-', *l)));
        ops.extend(bm.iter().map(|l| ('+', *l)));
    } else {
        let (n, m) = (am.len(), bm.len());
        // lcs[i][j]: LCS length of am[i..] and bm[j..].
        let mut lcs = vec![0u32; (n + 1) * (m + 1)];
        for i in (0..n).rev() {
            for j in (0..m).rev() {
                lcs[i * (m + 1) + j] = if am[i] == bm[j] {
                    lcs[(i + 1) * (m + 1) + j + 1] + 1
                } else {
                    lcs[(i + 1) * (m + 1) + j].max(lcs[i * (m + 1) + j + 1])
                };
            }
        }
        let (mut i, mut j) = (0, 0);
        while i < n || j < m {
            if i < n && j < m && am[i] == bm[j] {
                ops.push((' ', am[i]));
                i += 1;
                j += 1;
            } else if i < n && (j == m || lcs[(i + 1) * (m + 1) + j] >= lcs[i * (m + 1) + j + 1]) {
                ops.push(('-', am[i]));
                i += 1;
            } else {
                ops.push(('+', bm[j]));
                j += 1;
            }
        }
    }
    ops.extend(a[a.len() - suf..].iter().map(|l| (' ', *l)));
    ops
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(number("0.0333"), "0.0333");
        assert_eq!(number("1.10"), "1.10");
        assert_eq!(number(".5"), "0.5");
        assert_eq!(number("-.5"), "-0.5");
        assert_eq!(number("+0.1"), "+0.1");
        assert_eq!(number("5."), "5");
        assert_eq!(number("007"), "7");
        assert_eq!(number("1E+05"), "1e5");
        assert_eq!(number("1e-07"), "1e-7");
        assert_eq!(number("2.e0"), "2e0");
    }
}
