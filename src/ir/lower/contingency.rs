//! `contingencies [at T] { trip KIND PATTERN … }` (docs/language.md, "Contingencies"): N-1
//! screening written once. Each entry becomes one case per element its pattern matches,
//! `case trip_NAME "trip KIND NAME" { at T trip KIND NAME }`, lowered as a written case is, so
//! every check of a written trip holds for it.

use super::network::Context;
use super::{Bound, Diag, Lowerer, Spanned, ast, glob_match, is_pattern, unknown_help};

/// When the element trips when the statement gives no time, s.
pub const DEFAULT_TRIP_TIME_S: f64 = 1.0;

/// The kinds of element a contingency trips, as written.
const KINDS: [&str; 5] = ["generator", "line", "transformer", "load", "motor"];

impl Lowerer {
    /// The cases of one `contingencies` statement, in entry order and, within an entry, in the
    /// order the elements are declared. Errors (a bad time, an unknown kind, a pattern that
    /// matches nothing) are reported once, at the statement, and give no case.
    pub(super) fn contingency_cases(
        &mut self,
        c: &ast::ContingenciesDecl,
        ctx: &Context,
        dispatch: Option<usize>,
        end: f64,
    ) -> Vec<ast::CaseDecl> {
        let at = c.at.clone().unwrap_or_else(|| ast::Quantity {
            value: DEFAULT_TRIP_TIME_S,
            text: DEFAULT_TRIP_TIME_S.to_string(),
            unit: Some(Spanned::new("s".into(), c.span)),
            span: c.span,
        });
        let Some(t) = self.time(&at, "the contingencies' trip time", Bound::NonNegative) else { return Vec::new() };
        if self.after_end(t, at.span, end) {
            return Vec::new();
        }
        let mut out = Vec::new();
        for trip in &c.trips {
            for name in self.contingency_elements(trip, ctx, dispatch).unwrap_or_default() {
                let event = ast::EventDecl {
                    at: at.clone(),
                    action: ast::Action::Trip {
                        kind: trip.kind.clone(),
                        name: Spanned::new(name.clone(), trip.pattern.span),
                    },
                    span: trip.span,
                };
                out.push(ast::CaseDecl {
                    name: Spanned::new(format!("trip_{name}"), trip.span),
                    label: Some(Spanned::new(format!("trip {} {name}", trip.kind.node), trip.span)),
                    colour: None,
                    dashed: false,
                    stmts: vec![ast::CaseStmt::Event(event)],
                    span: trip.span,
                });
            }
        }
        out
    }

    /// The names an entry trips: a pattern's matches among the elements of its kind the study's
    /// dispatch has in service (running, for a motor); a name as it is (the trip checks it).
    fn contingency_elements(
        &mut self,
        trip: &ast::ContingencyTrip,
        ctx: &Context,
        dispatch: Option<usize>,
    ) -> Option<Vec<String>> {
        let net = ctx.network;
        let d = dispatch.and_then(|d| ctx.dispatches.get(d));
        let off_gen = |i: usize| d.is_some_and(|d| d.off.generators.contains(&i));
        let off_branch = |i: usize| d.is_some_and(|d| d.off.branches.contains(&i));
        let kind = trip.kind.node.as_str();
        let elements: Vec<&str> = match kind {
            "generator" => ctx
                .generators
                .iter()
                .enumerate()
                .filter(|(i, g)| g.bus.is_some() && !off_gen(*i))
                .map(|(_, g)| g.name.as_str())
                .collect(),
            "line" | "transformer" => net
                .branches
                .iter()
                .enumerate()
                .filter(|(i, b)| b.transformer == (kind == "transformer") && !off_branch(*i))
                .map(|(_, b)| b.name.as_str())
                .collect(),
            "load" => net.loads.iter().map(|l| l.name.as_str()).collect(),
            "motor" => net
                .motors
                .iter()
                .enumerate()
                .filter(|(i, _)| d.is_none_or(|d| d.motors.iter().any(|m| m.motor == *i)))
                .map(|(_, m)| m.name.as_str())
                .collect(),
            _ => {
                let kinds = "a generator, line, transformer, load or motor";
                let help = unknown_help(kind, KINDS, format!("a contingency trips {kinds}"));
                self.err(
                    Diag::error("freqstudy::unknown_name", format!("unknown element kind `{kind}`"))
                        .label(trip.kind.span, "not a kind of element that trips")
                        .help(help),
                );
                return None;
            }
        };
        if !is_pattern(&trip.pattern.node) {
            return Some(vec![trip.pattern.node.clone()]);
        }
        let matched: Vec<String> =
            elements.iter().filter(|e| glob_match(&trip.pattern.node, e)).map(|e| (*e).to_string()).collect();
        if matched.is_empty() {
            let accepted = if elements.is_empty() {
                format!("this network has no {kind} in service to trip")
            } else {
                format!("the pattern must match at least one {kind} in service (`*` matches every one)")
            };
            let help = unknown_help(&trip.pattern.node, elements.iter().copied(), accepted);
            self.err(
                Diag::error("freqstudy::unknown_name", format!("no {kind} matches `{}`", trip.pattern.node))
                    .label(trip.pattern.span, "matches nothing")
                    .help(help),
            );
            return None;
        }
        Some(matched)
    }
}
