//! `freqstudy import matpower`: a MATPOWER case file (`.m`, case format version 1 or 2) to a
//! `.study` module, through the same writer as the PSS/E import.
//!
//! The file is read as MATPOWER writes it, not as MATLAB would run it: assignments
//! `NAME = value` (the struct's fields `mpc.bus`, or the bare names of format version 1), with
//! numbers, strings and matrices `[ … ]` whose rows end at `;` or a line end and whose values
//! are separated by blanks or commas; `%` starts a comment and `...` continues a line. Cell
//! arrays (`mpc.bus_name = { … }`) and any other field are skipped and listed in the header.
//! What is read (MATPOWER's `caseformat`):
//!
//! | matrix | columns read (from 1) |
//! |---|---|
//! | `mpc.bus` (≥ 13 columns) | 1 `BUS_I`, 2 `BUS_TYPE` (1 PQ, 2 PV, 3 reference, 4 isolated), 3 `PD`, 4 `QD`, 5 `GS`, 6 `BS`, 8 `VM`, 10 `BASE_KV` |
//! | `mpc.gen` (≥ 10) | 1 `GEN_BUS`, 2 `PG`, 3 `QG`, 4 `QMAX`, 5 `QMIN`, 6 `VG`, 7 `MBASE`, 8 `GEN_STATUS`, 9 `PMAX`, 10 `PMIN` |
//! | `mpc.branch` (≥ 11) | 1 `F_BUS`, 2 `T_BUS`, 3 `BR_R`, 4 `BR_X`, 5 `BR_B`, 6 `RATE_A`, 9 `TAP`, 10 `SHIFT`, 11 `BR_STATUS` |
//!
//! and `mpc.baseMVA`. The conversion:
//!
//! * a bus's `PD`/`QD` is a constant-power load `LD<bus>_1`, its `GS`/`BS` a shunt `SH<bus>_1`
//!   (MW absorbed and Mvar injected at 1 pu, as in the study language);
//! * a branch with `TAP` = 0 and `SHIFT` = 0 is a π line; any other is a transformer with tap
//!   `TAP` (1 when 0) and phase shift `SHIFT` on the from side, r and x on the system base
//!   (its rating), and its charging `BR_B` split as MATPOWER's model has it: `b/2` behind the
//!   tap (the transformer's `bm = b/(2·TAP²)` at the from bus) and `b/2` at the to bus (a
//!   shunt). Both programs use `Y_ft = −y/conj(TAP·e^{jSHIFT})`, so the angle keeps its sign;
//! * parallel branches between the same buses are told apart by their circuit number (`_1`,
//!   `_2`, … in file order), generators at one bus likewise;
//! * every generator is a classical machine (GENCLS) with the defaults below, since a MATPOWER
//!   case has no dynamic data; the dispatch is the case's `PG` and `VG` (`PG`, `QG` at a PQ
//!   bus), the slack the first generator in service at the reference bus.

use super::dyr::{Block, Dynamics};
use super::lex::parse_f64;
use super::raw::{Branch, Bus, CaseId, FixedShunt, Generator, Load, RawCase, Transformer, Winding};
use super::write::{self, OtherOrigin};
use super::{Imported, file_name, plural};
use crate::diagnostic::{Diag, has_errors};
use crate::models::registry;
use crate::models::spec::Kind;
use crate::source::{FileId, SourceMap, Span};
use std::collections::HashMap;

/// Options of the MATPOWER import.
#[derive(Debug, Clone, Copy)]
pub struct MatpowerOptions {
    /// The system frequency (Hz): MATPOWER cases do not give it.
    pub frequency: f64,
}

impl Default for MatpowerOptions {
    fn default() -> Self {
        MatpowerOptions { frequency: 60.0 }
    }
}

/// Classical-machine defaults: a unit's rating is its `MBASE`, raised to `|PG + jQG| /
/// RATING_LOADING` when that is larger (many cases write `MBASE` = `baseMVA` for every unit,
/// whatever its size).
pub const RATING_LOADING: f64 = 0.8;
/// Inertia rule of thumb on the rating S: `H = H_AT_10_MVA + H_PER_DECADE·log10(S / 10 MVA)`,
/// within `[H_MIN, H_MAX]` (a 10 MVA diesel 2 s, a 100 MVA unit 3.5 s, a 1 000 MVA steam set
/// 5 s).
pub const H_AT_10_MVA: f64 = 2.0;
/// See [`H_AT_10_MVA`].
pub const H_PER_DECADE: f64 = 1.5;
/// See [`H_AT_10_MVA`].
pub const H_MIN: f64 = 2.0;
/// See [`H_AT_10_MVA`].
pub const H_MAX: f64 = 6.5;
/// Damping `D` (pu power per pu speed, on the rating): it stands for the damper windings and
/// the governors the classical model lacks.
pub const DAMPING: f64 = 2.0;
/// Source reactance `xs` (the transient reactance X'd), pu on the rating.
pub const SOURCE_REACTANCE: f64 = 0.3;

/// The nominal voltage (kV) written for a bus whose `BASE_KV` is 0 (not known).
pub const UNKNOWN_KV: f64 = 1.0;

/// The classical machine's inertia constant (s) for a unit of `rating` MVA.
pub fn inertia(rating: f64) -> f64 {
    (H_AT_10_MVA + H_PER_DECADE * (rating / 10.0).log10()).clamp(H_MIN, H_MAX)
}

/// The rating (MVA) a generator is given: [`RATING_LOADING`].
pub fn rating(mbase: f64, pg: f64, qg: f64) -> f64 {
    mbase.max(pg.hypot(qg) / RATING_LOADING)
}

// ---------------------------------------------------------------------------------------------
// Reading

#[derive(Debug, Clone, PartialEq)]
enum Tok<'a> {
    Ident(&'a str),
    Num(f64),
    Str(&'a str),
    /// One of `= [ ] { } ( ) ; ,`.
    Punct(u8),
    /// A line end (significant inside a matrix and between statements).
    Newline,
    /// Anything else (an operator): skipped outside matrices, an error inside.
    Other(&'a str),
}

struct Lexer<'a> {
    text: &'a str,
    file: FileId,
    toks: Vec<(Tok<'a>, Span)>,
}

fn is_ident_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_' || c == b'.'
}

impl<'a> Lexer<'a> {
    fn run(text: &'a str, file: FileId) -> Vec<(Tok<'a>, Span)> {
        let mut lx = Lexer { text, file, toks: Vec::new() };
        lx.lex();
        lx.toks
    }

    fn push(&mut self, tok: Tok<'a>, start: usize, end: usize) {
        self.toks.push((tok, Span::new(self.file, start, end)));
    }

    /// The end of the line from `i` (the `\n` itself excluded).
    fn line_end(&self, i: usize) -> usize {
        self.text[i..].find('\n').map_or(self.text.len(), |k| i + k)
    }

    fn lex(&mut self) {
        let b = self.text.as_bytes();
        let mut i = 0;
        while i < b.len() {
            let c = b[i];
            match c {
                b' ' | b'\t' | b'\r' | 0x0c => i += 1,
                b'\n' => {
                    self.push(Tok::Newline, i, i + 1);
                    i += 1;
                }
                b'%' | b'#' => i = self.line_end(i),
                b'.' if self.text[i..].starts_with("...") => {
                    // Continuation: the rest of the line and its end are ignored.
                    let end = self.line_end(i);
                    i = (end + 1).min(b.len());
                }
                b'\'' | b'"' => {
                    let end = self.text[i + 1..].find([c as char, '\n']).map_or(b.len(), |k| i + 1 + k);
                    let closed = end < b.len() && b[end] == c;
                    self.push(Tok::Str(&self.text[i + 1..end]), i, if closed { end + 1 } else { end });
                    i = if closed { end + 1 } else { end };
                }
                b'=' | b'[' | b']' | b'{' | b'}' | b'(' | b')' | b';' | b',' => {
                    self.push(Tok::Punct(c), i, i + 1);
                    i += 1;
                }
                _ if c.is_ascii_digit() || ((c == b'-' || c == b'+' || c == b'.') && self.starts_number(i)) => {
                    i = self.number(i);
                }
                _ if is_ident_start(c) => {
                    let start = i;
                    while i < b.len() && is_ident(b[i]) {
                        i += 1;
                    }
                    let word = &self.text[start..i];
                    match word.to_ascii_lowercase().as_str() {
                        "inf" => self.push(Tok::Num(f64::INFINITY), start, i),
                        "nan" => self.push(Tok::Other(word), start, i),
                        _ => self.push(Tok::Ident(word), start, i),
                    }
                }
                _ => {
                    let start = i;
                    i += self.text[i..].chars().next().map_or(1, char::len_utf8);
                    self.push(Tok::Other(&self.text[start..i]), start, i);
                }
            }
        }
    }

    /// True when a sign or a point at `i` starts a number (`-1`, `+.5`, `-Inf`).
    fn starts_number(&self, i: usize) -> bool {
        let rest = &self.text.as_bytes()[i..];
        let after_sign = if rest[0] == b'.' { rest } else { &rest[1..] };
        match after_sign.first() {
            Some(c) if c.is_ascii_digit() => true,
            Some(b'.') => after_sign.get(1).is_some_and(u8::is_ascii_digit),
            Some(b'I' | b'i') => {
                rest[0] != b'.' && after_sign.len() >= 3 && after_sign[..3].eq_ignore_ascii_case(b"inf")
            }
            _ => false,
        }
    }

    /// Reads the number at `i`; returns the index after it.
    fn number(&mut self, start: usize) -> usize {
        let b = self.text.as_bytes();
        let mut i = start;
        if b[i] == b'-' || b[i] == b'+' {
            i += 1;
        }
        if b.get(i).is_some_and(|c| *c == b'I' || *c == b'i') {
            let end = i + 3;
            let v = if b[start] == b'-' { f64::NEG_INFINITY } else { f64::INFINITY };
            self.push(Tok::Num(v), start, end);
            return end;
        }
        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
            i += 1;
        }
        if i < b.len() && (b[i] == b'e' || b[i] == b'E' || b[i] == b'd' || b[i] == b'D') {
            let mut j = i + 1;
            if j < b.len() && (b[j] == b'-' || b[j] == b'+') {
                j += 1;
            }
            if j < b.len() && b[j].is_ascii_digit() {
                i = j;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
        }
        // A number running into letters (`1O`, `2x`) is one bad token, not two.
        while i < b.len() && is_ident(b[i]) {
            i += 1;
        }
        let text = &self.text[start..i];
        match parse_f64(text) {
            Some(v) => self.push(Tok::Num(v), start, i),
            None => self.push(Tok::Other(text), start, i),
        }
        i
    }
}

/// One row of a matrix: its values and where each was written.
#[derive(Debug, Clone)]
pub(crate) struct MatRow {
    pub values: Vec<f64>,
    pub spans: Vec<Span>,
    pub span: Span,
}

/// A matrix assigned to a name.
#[derive(Debug, Clone)]
struct Matrix {
    rows: Vec<MatRow>,
    /// The name as written (`mpc.bus`).
    name_span: Span,
}

/// What the reader found.
#[derive(Debug, Default)]
struct Parsed {
    /// The function's name (`case9`).
    function: Option<String>,
    /// Where the file's first statement is (the place a missing matrix is reported).
    first: Option<Span>,
    base_mva: Option<(f64, Span)>,
    version: Option<(String, Span)>,
    matrices: HashMap<String, Matrix>,
    /// Names assigned and not used, in file order.
    skipped: Vec<String>,
}

/// The field of an assignment target: `mpc.bus` → `bus`, `bus` → `bus`.
fn field(target: &str) -> &str {
    target.rsplit('.').next().unwrap_or(target)
}

struct Reader<'a, 'd> {
    toks: Vec<(Tok<'a>, Span)>,
    pos: usize,
    diags: &'d mut Vec<Diag>,
    out: Parsed,
}

impl<'a> Reader<'a, '_> {
    fn peek(&self) -> Option<&(Tok<'a>, Span)> {
        self.toks.get(self.pos)
    }

    fn next(&mut self) -> Option<(Tok<'a>, Span)> {
        let t = self.toks.get(self.pos).cloned();
        self.pos += 1;
        t
    }

    /// Skips to the end of the statement (`;`, `,` or a line end outside brackets).
    fn skip_statement(&mut self) {
        let mut depth = 0usize;
        while let Some((t, _)) = self.peek() {
            match t {
                Tok::Punct(b'[' | b'{' | b'(') => depth += 1,
                Tok::Punct(b']' | b'}' | b')') => depth = depth.saturating_sub(1),
                Tok::Punct(b';' | b',') | Tok::Newline if depth == 0 => {
                    self.pos += 1;
                    return;
                }
                _ => {}
            }
            self.pos += 1;
        }
    }

    fn statements(&mut self) {
        while let Some((tok, span)) = self.next() {
            match tok {
                Tok::Newline | Tok::Punct(b';' | b',') => {}
                Tok::Ident("function") => {
                    self.out.first.get_or_insert(span);
                    self.function();
                }
                Tok::Ident(target) if matches!(self.peek(), Some((Tok::Punct(b'='), _))) => {
                    self.out.first.get_or_insert(span);
                    self.pos += 1;
                    self.assignment(target, span);
                }
                _ => {
                    self.out.first.get_or_insert(span);
                    self.skip_statement();
                }
            }
        }
    }

    /// `function mpc = NAME` (or `function [a, b] = NAME`): the name is the case's title.
    fn function(&mut self) {
        let mut last = None;
        while let Some((t, _)) = self.peek() {
            match t {
                Tok::Newline | Tok::Punct(b';') => break,
                Tok::Ident(n) => last = Some((*n).to_string()),
                _ => {}
            }
            self.pos += 1;
        }
        self.out.function = last;
    }

    fn assignment(&mut self, target: &'a str, target_span: Span) {
        let name = field(target);
        match self.peek().map(|(t, s)| (t.clone(), *s)) {
            Some((Tok::Punct(b'['), _)) if matches!(name, "bus" | "gen" | "branch") => {
                self.pos += 1;
                let rows = self.matrix(target, target_span);
                if let Some(prev) = self.out.matrices.get(name) {
                    self.diags.push(
                        Diag::error("freqstudy::import_duplicate_matrix", format!("{target} is assigned twice"))
                            .label(target_span, "assigned again here")
                            .label(prev.name_span, "first assigned here")
                            .help("a case assigns each matrix once; remove one of them"),
                    );
                    return;
                }
                self.out.matrices.insert(name.to_string(), Matrix { rows, name_span: target_span });
            }
            Some((Tok::Num(v), s)) if name == "baseMVA" => {
                self.pos += 1;
                self.out.base_mva = Some((v, target_span.to(s)));
                self.skip_statement();
            }
            Some((Tok::Str(v), s)) if name == "version" => {
                self.pos += 1;
                self.out.version = Some((v.to_string(), s));
                self.skip_statement();
            }
            _ => {
                if !self.out.skipped.iter().any(|s| s == target) {
                    self.out.skipped.push(target.to_string());
                }
                self.skip_statement();
            }
        }
    }

    /// The rows of a matrix, after its `[`, to its `]`.
    fn matrix(&mut self, target: &str, target_span: Span) -> Vec<MatRow> {
        let mut rows = Vec::new();
        let mut cur = MatRow { values: Vec::new(), spans: Vec::new(), span: target_span };
        let finish = |cur: &mut MatRow, rows: &mut Vec<MatRow>| {
            if !cur.values.is_empty() {
                let first = cur.spans[0];
                let last = cur.spans[cur.spans.len() - 1];
                cur.span = first.to(last);
                rows.push(std::mem::replace(cur, MatRow { values: Vec::new(), spans: Vec::new(), span: target_span }));
            }
        };
        while let Some((tok, span)) = self.next() {
            match tok {
                Tok::Num(v) => {
                    cur.values.push(v);
                    cur.spans.push(span);
                }
                Tok::Punct(b',') => {}
                Tok::Punct(b';') | Tok::Newline => finish(&mut cur, &mut rows),
                Tok::Punct(b']') => {
                    finish(&mut cur, &mut rows);
                    self.skip_statement();
                    return rows;
                }
                Tok::Ident(w) | Tok::Str(w) | Tok::Other(w) => {
                    self.diags.push(
                        Diag::error("freqstudy::import_bad_number", format!("`{w}` in {target} is not a number"))
                            .label(span, "not a number")
                            .help("the case's matrices hold numbers only (Inf for an unlimited value)"),
                    );
                    // The value's place is kept so that the row's column count stays right.
                    cur.values.push(f64::NAN);
                    cur.spans.push(span);
                }
                Tok::Punct(_) => {
                    self.diags.push(
                        Diag::error(
                            "freqstudy::import_bad_number",
                            format!("{target} has `{}` inside its brackets", tok_text(&tok)),
                        )
                        .label(span, "unexpected here")
                        .help("a matrix is written `[ 1 2 3; 4 5 6 ]`, rows ended by `;` or a line end"),
                    );
                    self.skip_statement();
                    return rows;
                }
            }
        }
        let (at, what) = rows.last().map_or((target_span, "opened here"), |r: &MatRow| (r.span, "the last row read"));
        self.diags.push(
            Diag::error("freqstudy::import_unclosed_matrix", format!("{target} has no closing `]`"))
                .label(at, what)
                .help("end the matrix with `];`"),
        );
        rows
    }
}

fn tok_text(t: &Tok<'_>) -> String {
    match t {
        Tok::Punct(c) => (*c as char).to_string(),
        Tok::Ident(s) | Tok::Str(s) | Tok::Other(s) => (*s).to_string(),
        Tok::Num(v) => v.to_string(),
        Tok::Newline => "a line end".to_string(),
    }
}

fn read(text: &str, file: FileId, diags: &mut Vec<Diag>) -> Parsed {
    let mut r = Reader { toks: Lexer::run(text, file), pos: 0, diags, out: Parsed::default() };
    r.statements();
    r.out
}

// ---------------------------------------------------------------------------------------------
// Checking and converting

/// Columns each matrix needs at least, and what they are (for the help line).
const BUS_COLUMNS: (usize, &str) = (13, "BUS_I BUS_TYPE PD QD GS BS BUS_AREA VM VA BASE_KV ZONE VMAX VMIN");
const GEN_COLUMNS: (usize, &str) = (10, "GEN_BUS PG QG QMAX QMIN VG MBASE GEN_STATUS PMAX PMIN");
const BRANCH_COLUMNS: (usize, &str) =
    (11, "F_BUS T_BUS BR_R BR_X BR_B RATE_A RATE_B RATE_C TAP SHIFT BR_STATUS (ANGMIN ANGMAX)");

/// The rows of `name`, each with at least the columns it needs and all of one width; an error
/// for a missing matrix or a row of another width.
fn rows_of<'p>(
    parsed: &'p Parsed,
    name: &str,
    (need, columns): (usize, &str),
    file: FileId,
    diags: &mut Vec<Diag>,
) -> &'p [MatRow] {
    let Some(m) = parsed.matrices.get(name) else {
        let at = parsed.first.unwrap_or(Span::new(file, 0, 0));
        diags.push(
            Diag::error("freqstudy::import_missing_matrix", format!("the case has no mpc.{name} matrix"))
                .label(at, "the case starts here")
                .help(format!("a MATPOWER case assigns `mpc.{name} = [ … ];` with the columns {columns}")),
        );
        return &[];
    };
    let mut ok = true;
    let width = m.rows.first().map_or(0, |r| r.values.len());
    for (k, r) in m.rows.iter().enumerate() {
        let n = r.values.len();
        if n < need {
            diags.push(
                Diag::error(
                    "freqstudy::import_column_count",
                    format!(
                        "row {} of mpc.{name} has {}; it needs at least {need}",
                        k + 1,
                        plural(n, "column", "columns")
                    ),
                )
                .label(r.span, format!("{n} values"))
                .help(format!("the columns of mpc.{name} are {columns}")),
            );
            ok = false;
        } else if n != width {
            diags.push(
                Diag::error(
                    "freqstudy::import_column_count",
                    format!("row {} of mpc.{name} has {n} columns, its first row {width}", k + 1),
                )
                .label(r.span, format!("{n} values"))
                .label(m.rows[0].span, format!("{width} values"))
                .help("every row of a matrix has the same number of columns"),
            );
            ok = false;
        }
    }
    if ok { &m.rows } else { &[] }
}

/// An integer value of a row (a bus number, a type, a status), or an error at it.
fn integer(r: &MatRow, k: usize, what: &str, diags: &mut Vec<Diag>) -> Option<i64> {
    let v = r.values[k];
    if v.is_finite() && v.fract() == 0.0 && v.abs() < 1e15 {
        return Some(v as i64);
    }
    if !v.is_nan() {
        diags.push(
            Diag::error("freqstudy::import_bad_number", format!("{what} must be an integer, not {v}"))
                .label(r.spans[k], "not an integer")
                .help(format!("column {} is {what}", k + 1)),
        );
    }
    None
}

/// A finite value of a row, or an error at it (an unlimited value is not allowed here).
fn finite(r: &MatRow, k: usize, what: &str, diags: &mut Vec<Diag>) -> Option<f64> {
    let v = r.values[k];
    if v.is_finite() {
        return Some(v);
    }
    if !v.is_nan() {
        diags.push(
            Diag::error("freqstudy::import_out_of_range", format!("{what} must be a finite number"))
                .label(r.spans[k], "infinite")
                .help(format!("column {} is {what}; only limits may be Inf", k + 1)),
        );
    }
    None
}

fn out_of_range(r: &MatRow, k: usize, message: String, label: &str, help: &str) -> Diag {
    Diag::error("freqstudy::import_out_of_range", message).label(r.spans[k], label.to_string()).help(help.to_string())
}

/// The conversion's state: the case being built and the numbers of the elements at each bus.
struct Convert {
    case: RawCase,
    dynamics: Dynamics,
    /// Generators and loads at each bus, for their ids.
    at_bus: HashMap<i64, usize>,
    /// Branches between each ordered pair of buses, for their circuit numbers.
    between: HashMap<(i64, i64), usize>,
    notes: Vec<String>,
}

impl Convert {
    fn buses(&mut self, rows: &[MatRow], diags: &mut Vec<Diag>) {
        let mut unknown_kv: Vec<Span> = Vec::new();
        for r in rows {
            let (Some(n), Some(ide)) = (integer(r, 0, "BUS_I", diags), integer(r, 1, "BUS_TYPE", diags)) else {
                continue;
            };
            if n <= 0 {
                diags.push(out_of_range(
                    r,
                    0,
                    format!("bus number {n} is not positive"),
                    "BUS_I",
                    "bus numbers are positive integers",
                ));
                self.case.rejected_buses.push(n);
                continue;
            }
            if !(1..=4).contains(&ide) {
                diags.push(out_of_range(
                    r,
                    1,
                    format!("bus type {ide} is not one of 1, 2, 3, 4"),
                    "BUS_TYPE",
                    "1 PQ, 2 PV, 3 reference, 4 isolated",
                ));
                self.case.rejected_buses.push(n);
                continue;
            }
            let values: Option<Vec<f64>> = [(2, "PD"), (3, "QD"), (4, "GS"), (5, "BS"), (7, "VM"), (9, "BASE_KV")]
                .iter()
                .map(|&(k, w)| finite(r, k, w, diags))
                .collect();
            let Some([pd, qd, gs, bs, vm, kv]) = values.as_deref().map(|v| [v[0], v[1], v[2], v[3], v[4], v[5]]) else {
                self.case.rejected_buses.push(n);
                continue;
            };
            if kv < 0.0 {
                diags.push(out_of_range(
                    r,
                    9,
                    format!("bus {n} has a negative base voltage"),
                    "BASE_KV",
                    "BASE_KV is in kV, 0 when not known",
                ));
                self.case.rejected_buses.push(n);
                continue;
            }
            if kv == 0.0 {
                unknown_kv.push(r.spans[9]);
            }
            let base_kv = if kv == 0.0 { UNKNOWN_KV } else { kv };
            self.case.buses.push(Bus { number: n, name: String::new(), base_kv, ide, vm, span: r.span });
            if pd != 0.0 || qd != 0.0 {
                self.case.loads.push(Load::power(n, "1", (pd, qd), r.spans[2].to(r.spans[3])));
            }
            if gs != 0.0 || bs != 0.0 {
                self.case.fixed_shunts.push(FixedShunt {
                    bus: n,
                    id: "1".into(),
                    status: true,
                    gl: gs,
                    bl: bs,
                    span: r.spans[4].to(r.spans[5]),
                    note: Some("bus shunt GS, BS".into()),
                });
            }
        }
        if let Some(first) = unknown_kv.first() {
            diags.push(
                Diag::warning(
                    "freqstudy::import_no_base_voltage",
                    format!(
                        "{} BASE_KV 0 (not known); written as {} kV",
                        plural(unknown_kv.len(), "bus has", "buses have"),
                        write::num(UNKNOWN_KV)
                    ),
                )
                .label(*first, "the first of them")
                .help("the study needs a nominal voltage; per-unit results do not depend on it"),
            );
        }
    }

    fn generators(&mut self, rows: &[MatRow], diags: &mut Vec<Diag>) -> Option<()> {
        let gencls = registry::MODELS.iter().copied().find(|m| m.kind == Kind::Machine && m.dyr.contains(&"GENCLS"))?;
        for (k, r) in rows.iter().enumerate() {
            let Some(bus) = integer(r, 0, "GEN_BUS", diags) else { continue };
            let status = integer(r, 7, "GEN_STATUS", diags);
            let values: Option<Vec<f64>> =
                [(1, "PG"), (2, "QG"), (5, "VG"), (6, "MBASE")].iter().map(|&(k, w)| finite(r, k, w, diags)).collect();
            let (Some(v), Some(status)) = (values, status) else { continue };
            let [pg, qg, vg, mbase] = [v[0], v[1], v[2], v[3]];
            if mbase <= 0.0 {
                diags.push(out_of_range(
                    r,
                    6,
                    format!("MBASE {mbase} is not positive"),
                    "MBASE",
                    "MBASE is the unit's MVA base",
                ));
                continue;
            }
            let count = self.at_bus.entry(bus).or_insert(0);
            *count += 1;
            let s = rating(mbase, pg, qg);
            let index = self.case.generators.len();
            self.case.generators.push(Generator {
                bus,
                id: count.to_string(),
                pg,
                qg,
                qt: r.values[3],
                qb: r.values[4],
                vs: vg,
                ireg: 0,
                mbase: s,
                zr: 0.0,
                zx: SOURCE_REACTANCE,
                rt: 0.0,
                xt: 0.0,
                gtap: 1.0,
                status: status > 0,
                pt: r.values[8],
                pb: r.values[9],
                span: r.span,
            });
            let mut note = format!("mpc.gen row {}", k + 1);
            if s > mbase {
                note.push_str(&format!(
                    ", rated |PG + jQG|/{} (MBASE {})",
                    write::num(RATING_LOADING),
                    write::num(mbase)
                ));
            }
            self.notes.push(note);
            self.dynamics.blocks.push(Block {
                generator: index,
                kind: Kind::Machine,
                model: gencls.name,
                params: gencls.params,
                values: vec![round(inertia(s), 3), DAMPING],
                icons: Vec::new(),
                value_spans: vec![r.span; 2],
                span: r.span,
                line: 0,
            });
        }
        Some(())
    }

    fn branches(&mut self, rows: &[MatRow], diags: &mut Vec<Diag>) {
        let base = self.case.case.sbase;
        for r in rows {
            let (Some(from), Some(to), Some(status)) =
                (integer(r, 0, "F_BUS", diags), integer(r, 1, "T_BUS", diags), integer(r, 10, "BR_STATUS", diags))
            else {
                continue;
            };
            let values: Option<Vec<f64>> = [(2, "BR_R"), (3, "BR_X"), (4, "BR_B"), (8, "TAP"), (9, "SHIFT")]
                .iter()
                .map(|&(k, w)| finite(r, k, w, diags))
                .collect();
            let Some(v) = values else { continue };
            let [br, bx, bb, tap, shift] = [v[0], v[1], v[2], v[3], v[4]];
            if from == to {
                diags.push(
                    Diag::error("freqstudy::import_same_bus", format!("a branch from bus {from} to itself"))
                        .label(r.spans[0].to(r.spans[1]), "F_BUS = T_BUS")
                        .help("correct the bus numbers; an element at one bus is a shunt (GS, BS)"),
                );
                continue;
            }
            let rate = r.values[5];
            let rating = if rate.is_finite() && rate > 0.0 { rate } else { 0.0 };
            let n = self.between.entry((from, to)).or_insert(0);
            *n += 1;
            let ckt = n.to_string();
            if tap == 0.0 && shift == 0.0 {
                self.case.branches.push(Branch::line(
                    from,
                    to,
                    ckt,
                    (br, bx, bb),
                    rating,
                    status > 0,
                    (r.span, r.spans[3]),
                ));
                continue;
            }
            let t = if tap == 0.0 { 1.0 } else { tap };
            if t < 0.0 {
                diags.push(out_of_range(
                    r,
                    8,
                    format!("tap ratio {t} is negative"),
                    "TAP",
                    "TAP is the off-nominal ratio, 0 for a line",
                ));
                continue;
            }
            let z_span = r.spans[2].to(r.spans[3]);
            self.case.transformers.push(Transformer {
                buses: [from, to, 0],
                ckt: ckt.clone(),
                name: String::new(),
                cw: 1,
                cz: 1,
                cm: 1,
                mag1: 0.0,
                mag2: bb / (2.0 * t * t),
                stat: i64::from(status > 0),
                z: [(br, bx, base), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)],
                windings: vec![
                    Winding { windv: t, nomv: 0.0, ang: shift, span: r.spans[8].to(r.spans[9]) },
                    Winding { windv: 1.0, nomv: 0.0, ang: 0.0, span: r.spans[8] },
                ],
                span: r.span,
                z_span,
                code_spans: [r.span; 3],
            });
            if bb != 0.0 {
                self.case.fixed_shunts.push(FixedShunt {
                    bus: to,
                    id: format!("T{from}_{ckt}"),
                    status: status > 0,
                    gl: 0.0,
                    bl: bb / 2.0 * base,
                    span: r.spans[4],
                    note: Some(format!("half the charging BR_B of transformer T{from}_{to}_{ckt}, at its to end")),
                });
            }
        }
    }
}

fn round(x: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (x * k).round() / k
}

/// Converts a MATPOWER case file already in `sources`. On error, every diagnostic (errors and
/// warnings) is returned.
pub fn import_matpower(sources: &SourceMap, file: FileId, opts: &MatpowerOptions) -> Result<Imported, Vec<Diag>> {
    let mut diags = Vec::new();
    let src = sources.file(file);
    let parsed = read(&src.text, file, &mut diags);
    let name = file_name(&src.name);
    let Some(case) = convert(&parsed, file, opts.frequency, &mut diags) else {
        return Err(diags);
    };
    if has_errors(&diags) {
        return Err(diags);
    }
    let (case, dynamics, notes) = case;
    let mut header = vec!["Imported from MATPOWER by `freqstudy import matpower`.".to_string()];
    let version = parsed.version.as_ref().map_or_else(|| "2".to_string(), |(v, _)| v.clone());
    header.push(format!(
        "Case file: {name} ({}case format version {version}, system base {} MVA); frequency {} Hz, as given to the import (a case does not say)",
        parsed.function.as_ref().map(|f| format!("function {f}, ")).unwrap_or_default(),
        write::num(case.case.sbase),
        write::num(opts.frequency)
    ));
    header.push("Loads: constant power (PD, QD); bus shunts GS, BS as shunts".into());
    header.push(format!(
        "Machines: classical (GENCLS) for want of dynamic data: rating MBASE, or |PG + jQG|/{} when larger; \
         H = {} s + {} s·log10(rating/10 MVA) within [{} s, {} s]; D {}; xs {} pu on the rating",
        write::num(RATING_LOADING),
        write::num(H_AT_10_MVA),
        write::num(H_PER_DECADE),
        write::num(H_MIN),
        write::num(H_MAX),
        write::num(DAMPING),
        write::num(SOURCE_REACTANCE)
    ));
    if !parsed.skipped.is_empty() {
        header.push(format!("Not converted: {}", parsed.skipped.join(", ")));
    }
    let title = parsed.function.clone().unwrap_or_else(|| name.to_string());
    let origin = OtherOrigin {
        header,
        source: "the MATPOWER case",
        title,
        dispatch: ("matpower", "The case's power flow (PG, VG)"),
        generator_notes: notes,
    };
    let written = write::write_other(&case, &dynamics, origin, &mut diags);
    super::finish(written, crate::source::Span::new(file, 0, 0), diags)
}

/// The case as the writer's records, the GENCLS blocks and the generators' comments.
fn convert(
    parsed: &Parsed,
    file: FileId,
    frequency: f64,
    diags: &mut Vec<Diag>,
) -> Option<(RawCase, Dynamics, Vec<String>)> {
    if let Some((v, span)) = &parsed.version
        && v != "1"
        && v != "2"
    {
        diags.push(
            Diag::error("freqstudy::import_unsupported_version", format!("case format version '{v}' is not 1 or 2"))
                .label(*span, "mpc.version")
                .help("MATPOWER's case formats are versions 1 and 2"),
        );
        return None;
    }
    let base = match parsed.base_mva {
        Some((b, span)) if !(b.is_finite() && b > 0.0) => {
            diags.push(
                Diag::error("freqstudy::import_out_of_range", format!("baseMVA {b} is not positive"))
                    .label(span, "mpc.baseMVA")
                    .help("the system base is in MVA, usually 100"),
            );
            return None;
        }
        Some((b, _)) => b,
        None => {
            let at = parsed.first.unwrap_or(Span::new(file, 0, 0));
            diags.push(
                Diag::error("freqstudy::import_missing_matrix", "the case has no mpc.baseMVA")
                    .label(at, "the case starts here")
                    .help("a MATPOWER case assigns `mpc.baseMVA = 100;` (the system base in MVA)"),
            );
            0.0
        }
    };
    let bus_rows = rows_of(parsed, "bus", BUS_COLUMNS, file, diags);
    let gen_rows = rows_of(parsed, "gen", GEN_COLUMNS, file, diags);
    let branch_rows = rows_of(parsed, "branch", BRANCH_COLUMNS, file, diags);
    if has_errors(diags) {
        return None;
    }
    let case = RawCase::new(CaseId {
        sbase: base,
        version: 0,
        frequency: Some(frequency),
        titles: [String::new(), String::new()],
    });
    let mut c = Convert {
        case,
        dynamics: Dynamics::default(),
        at_bus: HashMap::new(),
        between: HashMap::new(),
        notes: Vec::new(),
    };
    c.buses(bus_rows, diags);
    c.generators(gen_rows, diags)?;
    c.branches(branch_rows, diags);
    Some((c.case, c.dynamics, c.notes))
}
