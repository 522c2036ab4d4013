//! pest pairs to AST. pest appears nowhere else in the crate.

use super::ast::{
    Action, AttachedDecl, AttachedKind, BranchDecl, BranchKind, BusDecl, Call, CallArg, CaseDecl, CaseStmt, ChannelRef,
    Component, ComponentKind, ContingenciesDecl, ContingencyTrip, DispatchDecl, EventDecl, ExpectDecl, ExpectRhs, File,
    GeneratorDecl, Ident, IsolatedDecl, Item, MetricRef, Param, ParamValue, PlotDecl, Quantity, RecordDecl, RelayDecl,
    SearchStmt, SimulateDecl, StageDecl, StudyDecl, StudyStmt, SweepDecl, SwitchOff, SystemDecl, TuneDecl, Use,
    VaryDecl, VaryValues,
};
use crate::diagnostic::{Diag, unknown_help};
use crate::source::{FileId, Span, Spanned};
use pest::Parser as _;
use pest::iterators::Pair;
use rayon::prelude::*;
use std::sync::LazyLock;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/study.pest"]
struct StudyParser;

/// Parses one file's text. A large file is cut at top-level statements and its pieces parsed
/// side by side; if any piece fails, the whole text is parsed again in one piece, so that a
/// diagnostic is the one the whole file gives.
pub fn parse(file: FileId, text: &str) -> Result<File, Diag> {
    let pieces = statement_pieces(text, PIECE_BYTES);
    if pieces.len() > 1 && !may_leave_float_range(text) {
        let parsed: Option<Vec<Vec<Item>>> =
            pieces.par_iter().map(|&(start, end)| parse_piece(file, &text[start..end], start).ok()).collect();
        if let Some(parsed) = parsed {
            return Ok(File { items: parsed.into_iter().flatten().collect() });
        }
    }
    let items = parse_piece(file, text, 0)?;
    Ok(File { items })
}

/// The smallest piece a large file is cut into (the parser's cost is about 100 ns a byte).
const PIECE_BYTES: usize = 256 * 1024;

/// The items of `text`, which starts at byte `offset` of the file.
fn parse_piece(file: FileId, text: &str, offset: usize) -> Result<Vec<Item>, Diag> {
    let mut pairs = StudyParser::parse(Rule::file, text).map_err(|e| syntax_error(file, text, e))?;
    let root = pairs.next().ok_or_else(|| Diag::error("freqstudy::syntax", "empty parse"))?;
    if may_leave_float_range(text)
        && let Some(d) = root.clone().into_inner().flatten().find_map(|p| out_of_float_range(file, &p))
    {
        return Err(d);
    }
    let cx = Cx { file, offset };
    Ok(root.into_inner().filter(|p| p.as_rule() != Rule::EOI).map(|p| cx.item(p)).collect())
}

/// The keywords a top-level statement starts with (the grammar's `item`).
const STATEMENTS: [&str; 14] = [
    "bus",
    "line",
    "load",
    "transformer",
    "generator",
    "shunt",
    "relay",
    "motor",
    "use",
    "system",
    "dispatch",
    "study",
    "sweep",
    "tune",
];

/// Byte ranges that cover `text`, each at least `min` long but the last, cut at the start of a
/// line that begins a top-level statement: outside every `{ }` (braces in strings and comments
/// not counted). A statement never reaches past such a line's start, since only a bus's
/// optional unit follows its last token and a keyword is never a unit; a cut anywhere else
/// makes a piece fail and the file is parsed whole. One range if the braces do not balance.
fn statement_pieces(text: &str, min: usize) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    if b.len() < 2 * min {
        return vec![(0, b.len())];
    }
    let (mut cuts, mut depth, mut last) = (vec![0], 0usize, 0);
    let (mut in_string, mut in_comment, mut i) = (false, false, 0);
    while i < b.len() {
        let c = b[i];
        i += 1;
        if c == b'\n' {
            (in_string, in_comment) = (false, false);
            if depth == 0 && i - last >= min && b.len() - i >= min && starts_statement(&b[i..]) {
                cuts.push(i);
                last = i;
            }
        } else if in_comment {
        } else if in_string {
            match c {
                b'\\' => i += 1,
                b'"' => in_string = false,
                _ => {}
            }
        } else {
            match c {
                b'#' => in_comment = true,
                b'"' => in_string = true,
                b'{' => depth += 1,
                b'}' if depth == 0 => return vec![(0, b.len())],
                b'}' => depth -= 1,
                _ => {}
            }
        }
    }
    cuts.push(b.len());
    cuts.windows(2).map(|w| (w[0], w[1])).collect()
}

/// Whether a line starts (after blanks) with a statement keyword as a whole word.
fn starts_statement(line: &[u8]) -> bool {
    let line = line.trim_ascii_start();
    let word = line.iter().position(|c| !(c.is_ascii_alphanumeric() || *c == b'_')).map_or(line, |n| &line[..n]);
    STATEMENTS.iter().any(|k| k.as_bytes() == word)
}

struct Cx {
    file: FileId,
    /// Where the parsed text starts in the file, in bytes.
    offset: usize,
}

impl Cx {
    fn span(&self, p: &Pair<Rule>) -> Span {
        let s = p.as_span();
        Span::new(self.file, self.offset + s.start(), self.offset + s.end())
    }

    fn ident(&self, p: &Pair<Rule>) -> Ident {
        Spanned::new(p.as_str().to_string(), self.span(p))
    }

    fn item(&self, p: Pair<Rule>) -> Item {
        match p.as_rule() {
            Rule::use_stmt => Item::Use(self.use_stmt(p)),
            Rule::system => Item::System(self.system(p)),
            Rule::generator => Item::Generator(self.generator(p)),
            Rule::bus => {
                let span = self.span(&p);
                let mut name = Spanned::new(String::new(), span);
                let mut voltage = empty_quantity(span);
                for q in p.into_inner() {
                    match q.as_rule() {
                        Rule::name => name = self.ident(&q),
                        Rule::quantity => voltage = self.quantity(q),
                        _ => {}
                    }
                }
                Item::Bus(BusDecl { name, voltage, span })
            }
            Rule::line | Rule::transformer => Item::Branch(self.branch(p)),
            Rule::shunt | Rule::load_decl | Rule::motor_decl => Item::Attached(self.attached(p)),
            Rule::dispatch => Item::Dispatch(self.dispatch(p)),
            Rule::relay => Item::Relay(self.relay(p)),
            Rule::sweep => {
                let (name, stmts, span) = self.search(p);
                Item::Sweep(SweepDecl { name, stmts, span })
            }
            Rule::tune => {
                let (name, stmts, span) = self.search(p);
                Item::Tune(TuneDecl { name, stmts, span })
            }
            _ => Item::Study(self.study(p)),
        }
    }

    fn use_stmt(&self, p: Pair<Rule>) -> Use {
        let span = self.span(&p);
        let s = p.into_inner().find(|q| q.as_rule() == Rule::string);
        Use { path: s.map_or_else(|| Spanned::new(String::new(), span), |s| self.string(s)), span }
    }

    fn string(&self, p: Pair<Rule>) -> Spanned<String> {
        let span = self.span(&p);
        let inner = p.into_inner().next().map_or("", |q| q.as_str());
        Spanned::new(inner.replace("\\\"", "\"").replace("\\\\", "\\"), span)
    }

    fn system(&self, p: Pair<Rule>) -> SystemDecl {
        let span = self.span(&p);
        let mut title = None;
        let mut params = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::string => title = Some(self.string(q)),
                Rule::block => params = self.block(q),
                _ => {}
            }
        }
        SystemDecl { title, params, span }
    }

    fn block(&self, p: Pair<Rule>) -> Vec<Param> {
        p.into_inner().filter(|q| q.as_rule() == Rule::param).map(|q| self.param(q)).collect()
    }

    fn param(&self, p: Pair<Rule>) -> Param {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = it.next().map(|q| self.ident(&q));
        let value = it.next().map(|q| match q.as_rule() {
            Rule::call => ParamValue::Call(self.call(q)),
            _ => ParamValue::Number(self.quantity(q)),
        });
        Param {
            name: name.unwrap_or_else(|| Spanned::new(String::new(), span)),
            value: value.unwrap_or_else(|| ParamValue::Number(empty_quantity(span))),
            span,
        }
    }

    fn call(&self, p: Pair<Rule>) -> Call {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let function = it.next().map_or_else(|| Spanned::new(String::new(), span), |q| self.ident(&q));
        let args = it
            .filter(|q| q.as_rule() == Rule::call_arg)
            .filter_map(|q| q.into_inner().next())
            .map(|a| match a.as_rule() {
                Rule::quantity => CallArg::Number(self.quantity(a)),
                _ => CallArg::Name(self.ident(&a)),
            })
            .collect();
        Call { function, args, span }
    }

    fn quantity(&self, p: Pair<Rule>) -> Quantity {
        // pest's span of a non-atomic rule includes whitespace skipped while trying the
        // optional unit; the quantity is the number through its unit, nothing after.
        let mut span = self.span(&p);
        if let Some(last) = p.clone().into_inner().last() {
            span.end = self.span(&last).end;
        }
        let mut value = f64::NAN;
        let mut text = String::new();
        let mut unit = None;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::number => {
                    text = q.as_str().to_string();
                    // The grammar only admits valid decimal literals; NaN marks the impossible.
                    value = text.parse::<f64>().unwrap_or(f64::NAN);
                }
                Rule::unit => unit = Some(self.ident(&q)),
                _ => {}
            }
        }
        Quantity { value, text, unit, span }
    }

    fn branch(&self, p: Pair<Rule>) -> BranchDecl {
        let span = self.span(&p);
        let kind = if p.as_rule() == Rule::line { BranchKind::Line } else { BranchKind::Transformer };
        let mut names = Vec::new();
        let mut params = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name => names.push(self.ident(&q)),
                Rule::block => params = self.block(q),
                _ => {}
            }
        }
        let mut names = names.into_iter();
        let mut next = || names.next().unwrap_or_else(|| Spanned::new(String::new(), span));
        let (name, from, to) = (next(), next(), next());
        BranchDecl { kind, name, from, to, params, span }
    }

    fn relay(&self, p: Pair<Rule>) -> RelayDecl {
        let span = self.span(&p);
        let empty = || Spanned::new(String::new(), span);
        let (mut names, mut kind) = (Vec::new(), empty());
        let (mut loads, mut buses, mut stages, mut params) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name => names.push(self.ident(&q)),
                Rule::word => kind = self.ident(&q),
                Rule::relay_loads => loads.extend(self.names(q)),
                Rule::relay_buses => buses.extend(self.names(q)),
                Rule::relay_stage => stages.push(self.stage(q)),
                Rule::param => params.push(self.param(q)),
                _ => {}
            }
        }
        let mut names = names.into_iter();
        let (name, bus) = (names.next().unwrap_or_else(empty), names.next().unwrap_or_else(empty));
        RelayDecl { name, kind, bus, loads, buses, stages, params, span }
    }

    fn names(&self, p: Pair<Rule>) -> Vec<Ident> {
        p.into_inner().filter(|q| q.as_rule() == Rule::name).map(|q| self.ident(&q)).collect()
    }

    fn stage(&self, p: Pair<Rule>) -> StageDecl {
        let span = self.span(&p);
        let mut q: Vec<Quantity> =
            p.into_inner().filter(|q| q.as_rule() == Rule::quantity).map(|q| self.quantity(q)).collect();
        let below = (q.len() > 3).then(|| q.remove(3));
        let mut q = q.into_iter();
        let mut next = || q.next().unwrap_or_else(|| empty_quantity(span));
        let (threshold, pickup, fraction) = (next(), next(), next());
        StageDecl { threshold, pickup, fraction, below, span }
    }

    fn switch_off(&self, p: Pair<Rule>) -> SwitchOff {
        let span = self.span(&p);
        let mut what = Spanned::new(String::new(), span);
        let mut pattern = None;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::pattern => pattern = Some(self.ident(&q)),
                Rule::kw_shedding | Rule::kw_governor | Rule::kw_relay | Rule::kw_motor => what = self.ident(&q),
                _ => {}
            }
        }
        SwitchOff { what, pattern, span }
    }

    fn attached(&self, p: Pair<Rule>) -> AttachedDecl {
        let span = self.span(&p);
        let kind = match p.as_rule() {
            Rule::shunt => AttachedKind::Shunt,
            Rule::motor_decl => AttachedKind::Motor,
            _ => AttachedKind::Load,
        };
        let mut names = Vec::new();
        let mut params = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name => names.push(self.ident(&q)),
                Rule::block => params = self.block(q),
                _ => {}
            }
        }
        let mut names = names.into_iter();
        let mut next = || names.next().unwrap_or_else(|| Spanned::new(String::new(), span));
        let (name, bus) = (next(), next());
        AttachedDecl { kind, name, bus, params, span }
    }

    fn dispatch(&self, p: Pair<Rule>) -> DispatchDecl {
        let span = self.span(&p);
        let mut name = Spanned::new(String::new(), span);
        let (mut slack, mut generators, mut scale, mut off) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for q in p.into_inner() {
            let qs = self.span(&q);
            match q.as_rule() {
                Rule::name => name = self.ident(&q),
                Rule::dispatch_slack => {
                    slack.extend(q.into_inner().filter(|r| r.as_rule() == Rule::name).map(|r| self.ident(&r)));
                }
                Rule::dispatch_scale => {
                    let params =
                        q.into_inner().find(|r| r.as_rule() == Rule::block).map(|b| self.block(b)).unwrap_or_default();
                    scale.push((params, qs));
                }
                Rule::dispatch_off => {
                    off.extend(q.into_inner().filter(|r| r.as_rule() == Rule::name).map(|r| self.ident(&r)));
                }
                Rule::dispatch_gen => {
                    let mut g = Spanned::new(String::new(), qs);
                    let mut params = Vec::new();
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::name => g = self.ident(&r),
                            Rule::block => params = self.block(r),
                            _ => {}
                        }
                    }
                    generators.push((g, params, qs));
                }
                _ => {}
            }
        }
        DispatchDecl { name, slack, generators, scale, off, span }
    }

    fn generator(&self, p: Pair<Rule>) -> GeneratorDecl {
        let span = self.span(&p);
        let mut name = None;
        let mut bus = None;
        let mut params = Vec::new();
        let mut components = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name if name.is_none() => name = Some(self.ident(&q)),
                Rule::name => bus = Some(self.ident(&q)),
                Rule::param => params.push(self.param(q)),
                Rule::component => components.push(self.component(q)),
                _ => {}
            }
        }
        GeneratorDecl { name: name.unwrap_or_else(|| Spanned::new(String::new(), span)), bus, params, components, span }
    }

    fn component(&self, p: Pair<Rule>) -> Component {
        let span = self.span(&p);
        let mut kind = Spanned::new(ComponentKind::Governor, span);
        let mut model = Spanned::new(String::new(), span);
        let mut params = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::component_kind => {
                    let k = match q.as_str() {
                        "machine" => ComponentKind::Machine,
                        "exciter" => ComponentKind::Exciter,
                        "stabiliser" => ComponentKind::Stabiliser,
                        "electrical" => ComponentKind::Electrical,
                        "plant" => ComponentKind::Plant,
                        "compensator" => ComponentKind::Compensator,
                        _ => ComponentKind::Governor,
                    };
                    kind = Spanned::new(k, self.span(&q));
                }
                Rule::model_name => model = self.ident(&q),
                Rule::block => params = self.block(q),
                _ => {}
            }
        }
        Component { kind, model, params, span }
    }

    /// The name and statements of a `sweep` or `tune` block.
    fn search(&self, p: Pair<Rule>) -> (Ident, Vec<SearchStmt>, Span) {
        let span = self.span(&p);
        let mut name = Spanned::new(String::new(), span);
        let mut stmts = Vec::new();
        for q in p.into_inner() {
            let qs = self.span(&q);
            match q.as_rule() {
                Rule::name => name = self.ident(&q),
                Rule::target => {
                    let mut names = q.into_inner().filter(|r| r.as_rule() == Rule::name).map(|r| self.ident(&r));
                    let study = names.next().unwrap_or_else(|| Spanned::new(String::new(), qs));
                    stmts.push(SearchStmt::Target { study, case: names.next(), span: qs });
                }
                Rule::vary => stmts.push(SearchStmt::Vary(self.vary(q))),
                Rule::compute => stmts.push(SearchStmt::Compute(
                    q.into_inner().filter(|r| r.as_rule() == Rule::metric).map(|r| self.metric(r)).collect(),
                )),
                Rule::sweep_plot => {
                    let mut plot_name = Spanned::new(String::new(), qs);
                    let mut title = Spanned::new(String::new(), qs);
                    let mut metric = None;
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::name => plot_name = self.ident(&r),
                            Rule::string => title = self.string(r),
                            Rule::metric => metric = Some(self.metric(r)),
                            _ => {}
                        }
                    }
                    if let Some(metric) = metric {
                        stmts.push(SearchStmt::Plot { name: plot_name, title, metric, span: qs });
                    }
                }
                Rule::minimize => {
                    if let Some(m) = q.into_inner().find(|r| r.as_rule() == Rule::metric) {
                        stmts.push(SearchStmt::Minimize(self.metric(m)));
                    }
                }
                Rule::subject_to => {
                    let mut metric = None;
                    let mut at_most = true;
                    let mut bound = empty_quantity(qs);
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::metric => metric = Some(self.metric(r)),
                            Rule::comparison => at_most = r.as_str() == "<=",
                            Rule::quantity => bound = self.quantity(r),
                            _ => {}
                        }
                    }
                    if let Some(metric) = metric {
                        stmts.push(SearchStmt::SubjectTo { metric, at_most, bound, span: qs });
                    }
                }
                _ => {}
            }
        }
        (name, stmts, span)
    }

    fn vary(&self, p: Pair<Rule>) -> VaryDecl {
        let span = self.span(&p);
        let mut path = Vec::new();
        let mut values = VaryValues::List(Vec::new());
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::vary_path => path = q.into_inner().map(|w| self.ident(&w)).collect(),
                Rule::range => {
                    let mut v = q.into_inner().filter(|r| r.as_rule() == Rule::quantity).map(|r| self.quantity(r));
                    let from = v.next().unwrap_or_else(|| empty_quantity(span));
                    let to = v.next().unwrap_or_else(|| empty_quantity(span));
                    values = VaryValues::Range { from, to, step: v.next().map(Box::new) };
                }
                Rule::list => {
                    values = VaryValues::List(
                        q.into_inner().filter(|r| r.as_rule() == Rule::quantity).map(|r| self.quantity(r)).collect(),
                    );
                }
                _ => {}
            }
        }
        VaryDecl { path, values, span }
    }

    fn expect(&self, p: Pair<Rule>) -> ExpectDecl {
        let span = self.span(&p);
        let mut case = Spanned::new(String::new(), span);
        let (mut metric, mut rhs, mut within, mut known) = (None, None, None, None);
        let mut relation = Spanned::new(String::new(), span);
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::pattern => case = Spanned::new(q.as_str().to_string(), self.span(&q)),
                Rule::metric => metric = Some(self.metric(q)),
                Rule::relation => relation = Spanned::new(q.as_str().to_string(), self.span(&q)),
                Rule::quantity => rhs = Some(ExpectRhs::Value(self.quantity(q))),
                Rule::other_case => {
                    let (mut m, mut c) = (None, Spanned::new(String::new(), span));
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::metric => m = Some(self.metric(r)),
                            Rule::name => c = self.ident(&r),
                            _ => {}
                        }
                    }
                    rhs = m.map(|metric| ExpectRhs::Metric { metric, case: c });
                }
                Rule::within => {
                    within = q.into_inner().find(|r| r.as_rule() == Rule::quantity).map(|r| self.quantity(r));
                }
                Rule::known => known = q.into_inner().find(|r| r.as_rule() == Rule::string).map(|r| self.string(r)),
                _ => {}
            }
        }
        let empty = || MetricRef { name: Spanned::new(String::new(), span), channel: None, argument: None, span };
        ExpectDecl {
            case,
            metric: metric.unwrap_or_else(empty),
            relation,
            rhs: rhs.unwrap_or_else(|| ExpectRhs::Value(empty_quantity(span))),
            within,
            known,
            span,
        }
    }

    fn metric(&self, p: Pair<Rule>) -> MetricRef {
        let span = self.span(&p);
        let mut name = Spanned::new(String::new(), span);
        let (mut channel, mut argument) = (None, None);
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::word => name = self.ident(&q),
                Rule::channel => channel = Some(self.channel(q)),
                Rule::quantity => argument = Some(self.quantity(q)),
                _ => {}
            }
        }
        MetricRef { name, channel, argument, span }
    }

    fn study(&self, p: Pair<Rule>) -> StudyDecl {
        let span = self.span(&p);
        let mut name = Spanned::new(String::new(), span);
        let mut stmts = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name => name = self.ident(&q),
                Rule::isolated => stmts.push(StudyStmt::Isolated(self.isolated(q))),
                Rule::switch_off => stmts.push(StudyStmt::Off(self.switch_off(q))),
                Rule::use_dispatch => {
                    if let Some(n) = q.into_inner().find(|r| r.as_rule() == Rule::name) {
                        stmts.push(StudyStmt::Dispatch(self.ident(&n)));
                    }
                }
                Rule::convert_loads => {
                    let span = self.span(&q);
                    let words: Vec<Pair<Rule>> =
                        q.into_inner().filter(|r| matches!(r.as_rule(), Rule::word | Rule::load_axis)).collect();
                    let text: Vec<&str> = words.iter().map(pest::iterators::Pair::as_str).collect();
                    let at = words.first().map_or(span, |w| self.span(w).to(self.span(&words[words.len() - 1])));
                    stmts.push(StudyStmt::Loads { model: Spanned::new(text.join(" "), at), span });
                }
                Rule::conventions => {
                    let span = self.span(&q);
                    if let Some(w) = q.into_inner().find(|r| r.as_rule() == Rule::word) {
                        let name = Spanned::new(w.as_str().to_string(), self.span(&w));
                        stmts.push(StudyStmt::Conventions { name, span });
                    }
                }
                Rule::expect => stmts.push(StudyStmt::Expect(Box::new(self.expect(q)))),
                Rule::tolerance => {
                    let span = self.span(&q);
                    let (mut channel, mut params) = (None, Vec::new());
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::channel => channel = Some(self.channel(r)),
                            Rule::block => params = self.block(r),
                            _ => {}
                        }
                    }
                    if let Some(channel) = channel {
                        stmts.push(StudyStmt::Tolerance { channel, params, span });
                    }
                }
                Rule::simulate => stmts.push(StudyStmt::Simulate(self.simulate(q))),
                Rule::event => stmts.push(StudyStmt::Event(self.event(q))),
                Rule::record => stmts.push(StudyStmt::Record(self.record(q))),
                Rule::case => stmts.push(StudyStmt::Case(self.case(q))),
                Rule::plot => stmts.push(StudyStmt::Plot(Box::new(self.plot(q)))),
                Rule::contingencies => stmts.push(StudyStmt::Contingencies(self.contingencies(q))),
                _ => {}
            }
        }
        StudyDecl { name, stmts, span }
    }

    fn contingencies(&self, p: Pair<Rule>) -> ContingenciesDecl {
        let span = self.span(&p);
        let mut at = None;
        let mut trips = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::quantity => at = Some(self.quantity(q)),
                Rule::contingency => {
                    let span = self.span(&q);
                    let mut words = q.into_inner().filter(|r| matches!(r.as_rule(), Rule::word | Rule::pattern));
                    let mut next =
                        || words.next().map_or_else(|| Spanned::new(String::new(), span), |w| self.ident(&w));
                    let (kind, pattern) = (next(), next());
                    trips.push(ContingencyTrip { kind, pattern, span });
                }
                _ => {}
            }
        }
        ContingenciesDecl { at, trips, span }
    }

    fn isolated(&self, p: Pair<Rule>) -> IsolatedDecl {
        let span = self.span(&p);
        let mut unit = Spanned::new(String::new(), span);
        let mut params = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name => unit = self.ident(&q),
                Rule::block => params = self.block(q),
                _ => {}
            }
        }
        IsolatedDecl { unit, params, span }
    }

    fn simulate(&self, p: Pair<Rule>) -> SimulateDecl {
        let span = self.span(&p);
        let mut q = p.into_inner().filter(|q| q.as_rule() == Rule::quantity).map(|q| self.quantity(q));
        let end = q.next().unwrap_or_else(|| empty_quantity(span));
        let step = q.next().unwrap_or_else(|| empty_quantity(span));
        SimulateDecl { end, step, span }
    }

    fn event(&self, p: Pair<Rule>) -> EventDecl {
        let span = self.span(&p);
        let mut at = empty_quantity(span);
        let mut action = Action::LoadStep { load: None, delta: empty_quantity(span) };
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::quantity => at = self.quantity(q),
                Rule::load_step => {
                    let mut load = None;
                    let mut delta = empty_quantity(span);
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::name => load = Some(self.ident(&r)),
                            Rule::quantity => delta = self.quantity(r),
                            _ => {}
                        }
                    }
                    action = Action::LoadStep { load, delta };
                }
                Rule::set_action => action = self.set_action(q, span),
                Rule::fault => {
                    let mut bus = Spanned::new(String::new(), span);
                    let mut params = Vec::new();
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::name => bus = self.ident(&r),
                            Rule::block => params = self.block(r),
                            _ => {}
                        }
                    }
                    action = Action::Fault { bus, params };
                }
                Rule::clear_fault => {
                    let bus = q
                        .into_inner()
                        .find(|r| r.as_rule() == Rule::name)
                        .map_or_else(|| Spanned::new(String::new(), span), |r| self.ident(&r));
                    action = Action::ClearFault { bus };
                }
                Rule::trip => {
                    let mut kind = Spanned::new(String::new(), span);
                    let mut name = Spanned::new(String::new(), span);
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::element => kind = self.ident(&r),
                            Rule::name => name = self.ident(&r),
                            _ => {}
                        }
                    }
                    action = Action::Trip { kind, name };
                }
                _ => {}
            }
        }
        EventDecl { at, action, span }
    }

    fn set_action(&self, p: Pair<Rule>, span: Span) -> Action {
        let mut path = Vec::new();
        let mut value = empty_quantity(span);
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::path => path = q.into_inner().map(|w| self.ident(&w)).collect(),
                Rule::quantity => value = self.quantity(q),
                _ => {}
            }
        }
        Action::Set { path, value }
    }

    fn record(&self, p: Pair<Rule>) -> RecordDecl {
        let span = self.span(&p);
        let channels = p.into_inner().filter(|q| q.as_rule() == Rule::channel).map(|q| self.channel(q)).collect();
        RecordDecl { channels, span }
    }

    fn channel(&self, p: Pair<Rule>) -> ChannelRef {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let kind = it.next().map(|q| self.ident(&q));
        let target = it.next().map(|q| self.ident(&q));
        ChannelRef {
            kind: kind.unwrap_or_else(|| Spanned::new(String::new(), span)),
            target: target.unwrap_or_else(|| Spanned::new(String::new(), span)),
            span,
        }
    }

    fn case(&self, p: Pair<Rule>) -> CaseDecl {
        let span = self.span(&p);
        let mut name = Spanned::new(String::new(), span);
        let (mut label, mut colour, mut dashed) = (None, None, false);
        let mut stmts = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name => name = self.ident(&q),
                Rule::string => label = Some(self.string(q)),
                Rule::case_colour => colour = q.into_inner().last().map(|v| self.colour(v)),
                Rule::dashed => dashed = true,
                Rule::governor_set => stmts.push(self.governor_set(q)),
                Rule::switch_off => stmts.push(CaseStmt::Off(self.switch_off(q))),
                Rule::isolated => stmts.push(CaseStmt::Isolated(self.isolated(q))),
                Rule::event => stmts.push(CaseStmt::Event(self.event(q))),
                _ => {}
            }
        }
        CaseDecl { name, label, colour, dashed, stmts, span }
    }

    /// The value of `colour`: a name as written, a string's text.
    fn colour(&self, v: Pair<Rule>) -> Spanned<String> {
        if v.as_rule() == Rule::string { self.string(v) } else { self.ident(&v) }
    }

    fn governor_set(&self, p: Pair<Rule>) -> CaseStmt {
        let span = self.span(&p);
        let mut pattern = Spanned::new(String::new(), span);
        let mut component = Spanned::new(String::from("governor"), span);
        let mut params = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::component_kind => component = self.ident(&q),
                Rule::pattern => pattern = self.ident(&q),
                Rule::block => params = self.block(q),
                _ => {}
            }
        }
        CaseStmt::Governor { component, pattern, params, span }
    }

    fn plot(&self, p: Pair<Rule>) -> PlotDecl {
        let span = self.span(&p);
        let mut name = Spanned::new(String::new(), span);
        let mut title = Spanned::new(String::new(), span);
        let mut channels = Vec::new();
        let mut cases = None;
        let (mut range, mut y) = (None, None);
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name => name = self.ident(&q),
                Rule::string => title = self.string(q),
                Rule::channel => channels.push(self.channel(q)),
                Rule::plot_cases => {
                    cases =
                        Some(q.into_inner().filter(|r| r.as_rule() == Rule::name).map(|r| self.ident(&r)).collect());
                }
                Rule::plot_range => range = self.quantity_pair(q),
                Rule::plot_y => y = self.quantity_pair(q),
                _ => {}
            }
        }
        PlotDecl { name, title, channels, cases, range, y, span }
    }

    /// The two quantities of `from A to B`, `y A to B`.
    fn quantity_pair(&self, p: Pair<Rule>) -> Option<(Quantity, Quantity)> {
        let mut it = p.into_inner().filter(|r| r.as_rule() == Rule::quantity);
        Some((self.quantity(it.next()?), self.quantity(it.next()?)))
    }
}

/// A quantity with no value (NaN) and no text, at `span`.
fn empty_quantity(span: Span) -> Quantity {
    Quantity { value: f64::NAN, text: String::new(), unit: None, span }
}

/// Maps a pest error to a diagnostic, with grammar rules named as a reader would name them.
/// A number literal that a 64-bit float cannot hold: past ±1.8e308 it would read as ±∞ (and
/// then be refused as "must be > 0" or the like), below 2.2e-308 as 0. Said as what it is.
/// Whether the text may hold a number outside a 64-bit float's range, by a scan of its bytes
/// (walking every parsed pair costs a tenth of the parse). Conservative: a number whose
/// digits and point run under 20 characters lies in [1e-19, 1e19] or is 0, and an exponent of
/// at most two digits moves it by at most 1e±99, so only a long run or a three-digit exponent
/// can leave the range.
fn may_leave_float_range(text: &str) -> bool {
    let b = text.as_bytes();
    let mut run = 0;
    for (i, &c) in b.iter().enumerate() {
        if c.is_ascii_digit() || c == b'.' {
            run += 1;
            if run >= 20 {
                return true;
            }
            continue;
        }
        run = 0;
        if c == b'e' || c == b'E' {
            let rest = &b[i + 1..];
            let rest = rest.strip_prefix(b"+").or_else(|| rest.strip_prefix(b"-")).unwrap_or(rest);
            if rest.get(..3).is_some_and(|d| d.iter().all(u8::is_ascii_digit)) {
                return true;
            }
        }
    }
    false
}

fn out_of_float_range(file: FileId, p: &Pair<Rule>) -> Option<Diag> {
    if p.as_rule() != Rule::number {
        return None;
    }
    let text = p.as_str();
    let value = text.parse::<f64>().ok()?;
    let mantissa = text.split(['e', 'E']).next().unwrap_or(text);
    let nonzero = mantissa.chars().any(|c| c.is_ascii_digit() && c != '0');
    let (what, help) = if value.is_infinite() {
        ("overflows", "the largest number a study file can hold is about 1.8e308; write the value in range")
    } else if value == 0.0 && nonzero {
        ("underflows to 0", "the smallest number a study file can hold is about 2.2e-308; write 0 if that is meant")
    } else {
        return None;
    };
    let shown =
        if text.len() > 24 { format!("{}… ({} characters)", &text[..20], text.len()) } else { text.to_string() };
    let s = p.as_span();
    Some(
        Diag::error(
            "freqstudy::number_out_of_range",
            format!("the number `{shown}` {what}: it does not fit a 64-bit float"),
        )
        .label(Span::new(file, s.start(), s.end()), what)
        .help(help),
    )
}

fn syntax_error(file: FileId, text: &str, e: pest::error::Error<Rule>) -> Diag {
    let expected: Vec<&'static str> = match &e.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => expected_words(positives),
        pest::error::ErrorVariant::CustomError { .. } => Vec::new(),
    };
    let e = e.renamed_rules(|r| rule_phrase(*r).to_string());
    let (start, end) = match e.location {
        pest::error::InputLocation::Pos(p) => (p, p),
        pest::error::InputLocation::Span((s, t)) => (s, t),
    };
    if let Some(d) = character_error(file, text, start) {
        return d;
    }
    let message = e.variant.message().into_owned();
    let help = syntax_help(text, start, &expected);
    // Point at the whole offending token; at the end of the file, at the last character.
    let content_end = text.trim_end().len();
    let (start, end) = if start >= content_end && content_end > 0 {
        let last = text[..content_end].char_indices().last().map_or(0, |(i, _)| i);
        (last, content_end)
    } else if end > start {
        (start, end)
    } else {
        (start, token_end(text, start))
    };
    Diag::error("freqstudy::syntax", format!("syntax error: {message}"))
        .label(Span::new(file, start, end), message)
        .help(help)
}

/// A parse that stopped on a character the grammar has no place for, or on a string that never
/// closes, said as that rather than as what the grammar expected there: a control character
/// (a NUL byte), a letter outside ASCII in a name (`Gé`), a `"` without its closing quote.
fn character_error(file: FileId, text: &str, at: usize) -> Option<Diag> {
    let c = text.get(at..)?.chars().next()?;
    let here = Span::new(file, at, at + c.len_utf8());
    let code = "freqstudy::syntax";
    if c.is_control() && !c.is_whitespace() {
        let u = format!("U+{:04X}", u32::from(c));
        return Some(
            Diag::error(code, format!("syntax error: a control character ({u}) in the text"))
                .label(here, format!("{u} here"))
                .help(
                    "a study file is text: remove the character (an editor or a copy from a binary file put it there)",
                ),
        );
    }
    if !c.is_ascii() {
        let in_name = text[..at].chars().next_back().is_some_and(|p| p.is_ascii_alphanumeric() || p == '_');
        let message = if in_name {
            format!("syntax error: `{c}` cannot be part of a name")
        } else {
            format!("syntax error: `{c}` is not allowed here")
        };
        return Some(
            Diag::error(code, message)
                .label(here, "not an ASCII letter, digit or `_`")
                .help("names are ASCII letters, digits and `_` (keywords and units are ASCII too); other characters may be written in strings and comments"),
        );
    }
    if c == '"' && !closed_on_its_line(&text[at + 1..]) {
        let line_end = text[at..].find('\n').map_or(text.len(), |i| at + i);
        return Some(
            Diag::error(code, "syntax error: the string is not terminated")
                .label(
                    Span::new(file, at, line_end.max(at + 1)),
                    "this string opens here and has no closing `\"` on its line",
                )
                .help("close the string with `\"` on the same line (a `\"` inside a string is written `\\\"`)"),
        );
    }
    None
}

/// True when the string whose text starts `rest` (after its opening quote) closes on its line.
fn closed_on_its_line(rest: &str) -> bool {
    let mut chars = rest.chars();
    while let Some(c) = chars.next() {
        match c {
            '"' => return true,
            '\\' => {
                chars.next();
            }
            '\n' => return false,
            _ => {}
        }
    }
    false
}

fn token_end(text: &str, start: usize) -> usize {
    let rest = &text[start..];
    let len = rest
        .char_indices()
        .find(|(_, c)| c.is_whitespace() || matches!(c, '{' | '}' | '(' | ')' | '"'))
        .map_or(rest.len(), |(i, _)| i);
    let len = if len == 0 { rest.chars().next().map_or(0, char::len_utf8) } else { len };
    start + len
}

/// The words the parser would have accepted where it stopped: the keywords the expected
/// rules' phrases quote (`trip line|transformer NAME` gives `trip`; placeholders such as
/// `NAME` are not words).
fn expected_words(positives: &[Rule]) -> Vec<&'static str> {
    let mut words: Vec<&'static str> = positives
        .iter()
        .flat_map(|r| rule_phrase(*r).split('`').skip(1).step_by(2))
        .filter_map(|quoted| quoted.split_whitespace().next())
        .flat_map(|first| first.split(['|', '/']))
        .filter(|w| is_identifier(w) && w.chars().any(|c| c.is_ascii_lowercase()))
        .collect();
    words.sort_unstable();
    words.dedup();
    words
}

/// A hint that depends on what was found where the parser stopped, and on the words it
/// `expected` there (a misspelt keyword gets "did you mean").
fn syntax_help(text: &str, pos: usize, expected: &[&str]) -> String {
    let found = &text[pos..token_end(text, pos)];
    let docs = "see docs/language.md for the statements a study file may contain";
    if KEYWORDS.contains(&found) {
        format!("`{found}` is a keyword of the language and cannot be used as a name; choose another, e.g. `{found}_1`")
    } else if found.is_empty() {
        "the file ends here: is a closing `}` missing?".into()
    } else if found.starts_with('}') {
        "a block closes here; check the statement just before it".into()
    } else if is_identifier(found) {
        unknown_help(found, expected.iter().copied(), docs)
    } else {
        docs.into()
    }
}

/// The grammar the parser is generated from (the same file `#[grammar]` names).
const GRAMMAR: &str = include_str!("../../grammar/study.pest");

/// The grammar's keywords: the alternatives of its `keyword` rule, read from the grammar text
/// itself so that the hints cannot drift from what the parser refuses as a name.
static KEYWORDS: LazyLock<Vec<&'static str>> = LazyLock::new(|| keyword_alternatives(GRAMMAR));

/// The words that cannot be names: the alternatives of the grammar's `keyword` rule, in its order.
pub fn keywords() -> &'static [&'static str] {
    &KEYWORDS
}

/// The string literals of the `keyword` rule's first group (`keyword = @{ ("a" | "b" …) ~ !(…) }`),
/// in the grammar's order. Empty if the rule is missing (a unit test rules that out).
fn keyword_alternatives(grammar: &'static str) -> Vec<&'static str> {
    let mut offset = 0;
    let mut body = "";
    for line in grammar.split_inclusive('\n') {
        if line.strip_prefix("keyword").is_some_and(|rest| rest.trim_start().starts_with('=')) {
            let rest = &grammar[offset..];
            // The alternatives end where the rule's tail (`~ !(…)`) starts.
            body = rest.find('~').map_or(rest, |end| &rest[..end]);
            break;
        }
        offset += line.len();
    }
    body.split('"').skip(1).step_by(2).filter(|s| is_identifier(s)).collect()
}

/// A word as a name or keyword spells it: a letter, then letters, digits and `_`.
fn is_identifier(s: &str) -> bool {
    s.starts_with(|c: char| c.is_ascii_alphabetic()) && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

// One arm per grammar rule, no wildcard, so that a new rule has to be named here.
#[allow(clippy::too_many_lines)]
fn rule_phrase(r: Rule) -> &'static str {
    match r {
        Rule::EOI => "end of file",
        Rule::item | Rule::use_stmt | Rule::system | Rule::generator | Rule::study | Rule::sweep | Rule::tune => {
            "`use`, `system`, `generator`, `study`, `sweep` or `tune`"
        }
        Rule::search_stmt | Rule::target | Rule::vary | Rule::compute | Rule::sweep_plot => {
            "a sweep or tune statement (`study`, `vary`, `compute`, `plot`, `minimize`, `subject_to`)"
        }
        Rule::minimize | Rule::subject_to => "`minimize METRIC` or `subject_to METRIC <= VALUE`",
        Rule::range => "`from A to B step H`",
        Rule::list => "`in [V, …]`",
        Rule::comparison => "`<=` or `>=`",
        Rule::metric => "a metric such as `min_damping` or `settling_time(speed(G))`",
        Rule::bus => "`bus NAME VOLTAGE`",
        Rule::line => "`line NAME FROM -- TO { … }`",
        Rule::transformer => "`transformer NAME FROM -> TO { … }`",
        Rule::shunt => "`shunt NAME at BUS { … }`",
        Rule::load_decl => "`load NAME at BUS { … }`",
        Rule::relay | Rule::relay_entry => "`relay NAME underfrequency|rocof at BUS { … }`",
        Rule::relay_loads => "`loads LOAD …`",
        Rule::relay_buses => "`buses BUS …`",
        Rule::relay_stage => "`stage THRESHOLD for PICKUP shed FRACTION [below FREQUENCY]`",
        Rule::switch_off => "`shedding off`, `governor NAME off`, `relay NAME off` or `motor NAME off`",
        Rule::motor_decl => "`motor NAME at BUS { … }`",
        Rule::convert_loads => "`loads constant impedance|current|power`",
        Rule::load_axis | Rule::load_split => "`p constant … q constant …`",
        Rule::dispatch_off => "`NAME … off` (elements out of service in the dispatch)",
        Rule::conventions => "`conventions psse|andes`",
        Rule::contingencies => "`contingencies [at T] { trip KIND PATTERN … }`",
        Rule::contingency => "`trip line|transformer|generator|load|motor PATTERN`",
        Rule::kw_contingencies => "`contingencies`",
        Rule::expect => "`expect CASE METRIC < VALUE`",
        Rule::relation => "a comparison (`<`, `<=`, `>`, `>=`, `==`)",
        Rule::other_case => "`METRIC of CASE`",
        Rule::within => "`within TOLERANCE`",
        Rule::known | Rule::kw_known => "`known \"why it differs\"`",
        Rule::case_style | Rule::case_colour | Rule::kw_colour => "`colour NAME` or `colour \"#rrggbb\"`",
        Rule::dashed | Rule::kw_dashed => "`dashed`",
        Rule::tolerance => "`tolerance CHANNEL { abs …  rel … }`",
        Rule::dispatch | Rule::dispatch_entry | Rule::dispatch_gen => {
            "a dispatch entry (`slack G`, `G { p … v … }`, `M { p … }`, `LOAD { p … q … }`, `NAME … off`, `scale loads { … }`)"
        }
        Rule::dispatch_slack => "`slack GENERATOR`",
        Rule::dispatch_scale => "`scale loads { p … q … }`",
        Rule::use_dispatch => "`dispatch NAME`",
        Rule::fault => "`fault bus NAME`",
        Rule::clear_fault => "`clear fault BUS`",
        Rule::trip => "`trip line|transformer|generator|load|motor NAME`",
        Rule::element => "`line`, `transformer`, `generator`, `load` or `motor`",
        Rule::kw_bus => "`bus`",
        Rule::kw_line => "`line`",
        Rule::kw_transformer => "`transformer`",
        Rule::kw_shunt => "`shunt`",
        Rule::kw_dispatch => "`dispatch`",
        Rule::kw_slack => "`slack`",
        Rule::kw_scale => "`scale`",
        Rule::kw_loads => "`loads`",
        Rule::kw_conventions => "`conventions`",
        Rule::kw_expect => "`expect`",
        Rule::kw_within => "`within`",
        Rule::kw_of => "`of`",
        Rule::kw_tolerance => "`tolerance`",
        Rule::kw_fault => "`fault`",
        Rule::kw_clear => "`clear`",
        Rule::kw_trip => "`trip`",
        Rule::kw_buses => "`buses`",
        Rule::kw_relay => "`relay`",
        Rule::kw_stage => "`stage`",
        Rule::kw_for => "`for`",
        Rule::kw_shed => "`shed`",
        Rule::kw_shedding => "`shedding`",
        Rule::kw_below => "`below`",
        Rule::kw_off => "`off`",
        Rule::kw_motor => "`motor`",
        Rule::kw_sweep => "`sweep`",
        Rule::kw_tune => "`tune`",
        Rule::kw_vary => "`vary`",
        Rule::kw_compute => "`compute`",
        Rule::kw_minimize => "`minimize`",
        Rule::kw_subject_to => "`subject_to`",
        Rule::kw_in => "`in`",
        Rule::generator_entry | Rule::component => {
            "a parameter or a `governor`/`machine`/`exciter`/`stabiliser`/`electrical`/`plant`/`compensator` block"
        }
        Rule::component_kind => {
            "`governor`, `machine`, `exciter`, `stabiliser`, `electrical`, `plant` or `compensator`"
        }
        Rule::model_name => "a model name (docs/models.md lists them)",
        Rule::study_stmt | Rule::isolated | Rule::simulate | Rule::event | Rule::record | Rule::case | Rule::plot => {
            "a study statement (`isolated unit`, `simulate`, `at`, `record`, `case`, `plot`)"
        }
        Rule::action | Rule::load_step | Rule::set_action => "an action (`load step …` or `set PATH = VALUE`)",
        Rule::path => "a dotted path such as `CHRF_G1.governor.nref`",
        Rule::vary_path => "a parameter path such as `governor.Tr` or `CHRF_*.governor.r`",
        Rule::channel => "a channel such as `speed(CHRF_G1)`",
        Rule::channel_kind => "a channel name (`speed`, `pm`, `gate`, `flow`)",
        Rule::pattern => "a device name or pattern",
        Rule::case_stmt | Rule::governor_set => "an override (`governor NAME { … }`, `isolated unit …`, `at …`)",
        Rule::plot_cases => "`cases NAME…`",
        Rule::plot_range => "`from T0 to T1`",
        Rule::plot_y => "`y LO to HI`",
        Rule::ctx_y => "`y`",
        Rule::block => "`{`",
        Rule::param => "a parameter (`NAME VALUE`)",
        Rule::call => "a function call such as `kundur_tr(Tw)`",
        Rule::call_arg => "a number or a parameter name",
        Rule::quantity | Rule::number => "a number",
        Rule::unit | Rule::unit_word => "a unit",
        Rule::string | Rule::string_inner => "a quoted string",
        Rule::name => "a name",
        Rule::word => "a parameter name",
        Rule::keyword | Rule::keyword_fast => "a keyword",
        Rule::kw_use => "`use`",
        Rule::kw_system => "`system`",
        Rule::kw_generator => "`generator`",
        Rule::kw_governor => "`governor`",
        Rule::kw_machine => "`machine`",
        Rule::kw_exciter => "`exciter`",
        Rule::kw_stabiliser => "`stabiliser`",
        Rule::kw_electrical => "`electrical`",
        Rule::kw_plant => "`plant`",
        Rule::kw_compensator => "`compensator`",
        Rule::kw_study => "`study`",
        Rule::kw_isolated => "`isolated`",
        Rule::kw_unit => "`unit`",
        Rule::kw_simulate => "`simulate`",
        Rule::kw_step => "`step`",
        Rule::kw_at => "`at`",
        Rule::kw_load => "`load`",
        Rule::kw_set => "`set`",
        Rule::kw_record => "`record`",
        Rule::kw_case => "`case`",
        Rule::kw_cases => "`cases`",
        Rule::kw_plot => "`plot`",
        Rule::kw_from => "`from`",
        Rule::kw_to => "`to`",
        Rule::file => "a study file",
        Rule::WHITESPACE | Rule::COMMENT => "whitespace",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    /// Every string literal of the grammar, in order (comments skipped, escapes kept as written).
    fn literals(text: &str) -> Vec<&str> {
        let mut out = Vec::new();
        for line in text.lines() {
            let mut chars = line.char_indices();
            while let Some((i, c)) = chars.next() {
                match c {
                    '/' if line[i..].starts_with("//") => break,
                    '"' => {
                        let mut end = line.len();
                        while let Some((j, c)) = chars.next() {
                            match c {
                                '\\' => {
                                    chars.next();
                                }
                                '"' => {
                                    end = j;
                                    break;
                                }
                                _ => {}
                            }
                        }
                        out.push(&line[i + 1..end]);
                    }
                    _ => {}
                }
            }
        }
        out
    }

    /// The whole of `text` is one `rule`.
    fn parses_as(rule: Rule, text: &str) -> bool {
        StudyParser::parse(rule, text).is_ok_and(|mut p| p.next().is_some_and(|p| p.as_str() == text))
    }

    #[test]
    fn a_word_that_goes_on_with_an_underscore_is_the_next_name_not_a_unit() {
        // `CSWITCH 0  RC_RFD 0`: `RC` is no unit of the 0 before it.
        assert!(parses_as(Rule::quantity, "0"));
        assert!(!parses_as(Rule::quantity, "0  RC_RFD"));
        assert!(parses_as(Rule::quantity, "0 RC"), "alone after the number, RC is a unit word");
        assert!(parses_as(Rule::quantity, "0.5 s"));
    }

    #[test]
    fn the_keyword_list_is_the_grammars_keyword_rule() {
        let keywords: BTreeSet<&str> = KEYWORDS.iter().copied().collect();
        assert_eq!(keywords.len(), KEYWORDS.len(), "a keyword is listed twice: {:?}", *KEYWORDS);
        assert!(keywords.len() >= 40, "only {} keywords read from the grammar: {keywords:?}", keywords.len());
        // Every identifier-like literal of the grammar (`"line"`, `"e"` of an exponent, `"abs"`
        // if it were one) is in the list exactly when the parser accepts it as a keyword.
        let identifiers: BTreeSet<&str> = literals(GRAMMAR).into_iter().filter(|s| is_identifier(s)).collect();
        for word in &identifiers {
            assert_eq!(
                parses_as(Rule::keyword, word),
                keywords.contains(word),
                "`{word}`: the parser's `keyword` rule and the hint list disagree"
            );
        }
        for word in &keywords {
            assert!(identifiers.contains(word), "`{word}` is listed but is no literal of the grammar");
            assert!(parses_as(Rule::keyword, word), "`{word}` is listed but is not a keyword");
            assert!(!parses_as(Rule::name, word), "`{word}` is listed but is accepted as a name");
        }
        // Each keyword has its `kw_` rule, and each `kw_` rule's word is a keyword.
        let kw_rules: BTreeSet<&str> =
            GRAMMAR.lines().filter(|l| l.starts_with("kw_")).filter_map(|l| l.split('"').nth(1)).collect();
        assert_eq!(kw_rules, keywords, "the `kw_` rules and the `keyword` rule list different words");
    }

    #[test]
    fn the_fast_keyword_rule_accepts_exactly_the_keywords() {
        // `keyword_fast` spells the list letter by letter for speed; `keyword` is the list.
        let mut words: BTreeSet<String> = literals(GRAMMAR).into_iter().map(str::to_string).collect();
        for k in KEYWORDS.iter() {
            for end in 1..=k.len() {
                words.insert(k[..end].to_string());
            }
            for tail in ["s", "_", "1", "x", "ing", "'"] {
                words.insert(format!("{k}{tail}"));
            }
        }
        for w in &words {
            assert_eq!(parses_as(Rule::keyword_fast, w), parses_as(Rule::keyword, w), "`{w}`");
            // As a name's guard: `keyword_fast` must refuse a keyword followed by more text.
            let glued = format!("{w} x");
            assert_eq!(
                StudyParser::parse(Rule::keyword_fast, &glued).is_ok(),
                StudyParser::parse(Rule::keyword, &glued).is_ok(),
                "`{glued}`"
            );
        }
    }

    #[test]
    fn a_large_file_parsed_in_pieces_is_the_file_parsed_whole() {
        let mut text = String::from("system \"pieces\" { frequency 50 Hz  base 100 MVA }\n# a { brace in a comment\n");
        for i in 0..3000 {
            text.push_str(&format!("bus B{i} 230 kV\nline L{i} B{i} -- B{} {{ r 0.002 pu  x 0.02 pu }}\n", i + 1));
            if i % 7 == 0 {
                text.push_str(&format!("load D{i} at B{i} {{ p 0.5 MW  q 0.15 Mvar }}  # }} {{\n"));
            }
            if i % 500 == 0 {
                text.push_str("study S { simulate 1 s step 5 ms\n  plot p \"a } { \\\" b\" speed(G1)\n}\n");
            }
        }
        text.push_str("bus LAST\n 230\n kV\n");
        let pieces = statement_pieces(&text, 4096);
        assert!(pieces.len() > 20, "{} pieces", pieces.len());
        assert_eq!(pieces.first().map(|p| p.0), Some(0));
        assert_eq!(pieces.last().map(|p| p.1), Some(text.len()));
        assert!(pieces.windows(2).all(|w| w[0].1 == w[1].0), "the pieces cover the text");
        let whole = parse_piece(FileId(3), &text, 0).expect("the file parses");
        let mut pieced = Vec::new();
        for &(a, b) in &pieces {
            pieced.extend(parse_piece(FileId(3), &text[a..b], a).expect("each piece parses"));
        }
        assert_eq!(pieced, whole, "the same items with the same spans");
        // A brace that does not close leaves the file in one piece; a piece that fails sends
        // the file to the whole parse, whose diagnostic is the one reported.
        assert_eq!(statement_pieces(&format!("}}{text}"), 4096).len(), 1);
        let broken = text.replacen("line L2000 B2000 -- B2001", "line L2000 B2000 B2001", 1);
        let whole_error = parse_piece(FileId(3), &broken, 0).expect_err("broken");
        let (small, large) = (statement_pieces(&broken, 4096).len(), statement_pieces(&broken, PIECE_BYTES).len());
        assert!(small > 1 && large == 1, "{small} {large}");
        let reported = parse(FileId(3), &broken.repeat(40)).expect_err("broken, in pieces");
        let alone = parse_piece(FileId(3), &broken.repeat(40), 0).expect_err("broken, whole");
        assert_eq!(format!("{reported:?}"), format!("{alone:?}"));
        assert!(format!("{whole_error:?}").contains("--"), "{whole_error:?}");
    }

    #[test]
    fn a_keyword_where_a_name_belongs_gets_the_keyword_hint() {
        for word in KEYWORDS.iter() {
            let text = format!("generator {word} {{ }}\n");
            let Err(d) = parse(FileId(0), &text) else { panic!("`{text}` was accepted") };
            let help = d.help.unwrap_or_default();
            assert!(help.contains("is a keyword"), "`{text}`: {help}");
        }
    }
}
