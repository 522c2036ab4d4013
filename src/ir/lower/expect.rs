//! `expect` and `tolerance` statements of a study (docs/language.md, "expect"): resolved after the study's
//! channels and cases, so that metrics name recorded channels and cases exist.

use super::Lowerer;
use super::metric::{channel_dim, metric_dim};
use crate::diagnostic::{Diag, unknown_help};
use crate::ir::catalog::{Bound, ParamSpec};
use crate::ir::units::Dim;
use crate::ir::{ChannelKind, Expect, ExpectTarget, Metric, NamedMetric, Relation, Study, Tolerance, glob_match};
use crate::source::Span;
use crate::syntax::ast;

/// The `expect` and `tolerance` statements of a study, gathered while its statements are read.
#[derive(Default)]
pub(super) struct Checks<'a> {
    pub expects: Vec<&'a ast::ExpectDecl>,
    pub tolerances: Vec<(&'a ast::ChannelRef, &'a [ast::Param], Span)>,
}

impl<'a> Checks<'a> {
    /// Takes the statement if it is one of these; returns whether it was.
    pub fn take(&mut self, st: &'a ast::StudyStmt) -> bool {
        match st {
            ast::StudyStmt::Expect(e) => self.expects.push(e),
            ast::StudyStmt::Tolerance { channel, params, span } => self.tolerances.push((channel, params, *span)),
            _ => return false,
        }
        true
    }
}

impl Lowerer {
    /// Completes a lowered study with its checks (they refer to its channels and cases).
    pub(super) fn with_checks(&mut self, mut study: Study, checks: &Checks) -> Study {
        study.expects = self.expects(&checks.expects, &study);
        study.tolerances = self.tolerances(&checks.tolerances, &study);
        study
    }

    /// Lowers the study's `expect` statements; a pattern case gives one per matching case.
    pub(super) fn expects(&mut self, decls: &[&ast::ExpectDecl], st: &Study) -> Vec<Expect> {
        decls.iter().flat_map(|d| self.expect(d, st)).collect()
    }

    fn expect(&mut self, d: &ast::ExpectDecl, st: &Study) -> Vec<Expect> {
        let cases: Vec<usize> = (0..st.cases.len()).filter(|&k| glob_match(&d.case.node, &st.cases[k].name)).collect();
        if cases.is_empty() {
            self.err(unknown_case(&d.case, st));
        }
        let metric = self.expect_metric(&d.metric, st);
        let relation = relation(&d.relation.node);
        let rhs = match &d.rhs {
            ast::ExpectRhs::Value(q) => {
                metric.as_ref().and_then(|m| self.in_metric_unit(q, m, st, "the bound")).map(ExpectTarget::Value)
            }
            ast::ExpectRhs::Metric { metric: other, case } => self.other_case(other, case, metric.as_ref(), st),
        };
        let within = d
            .within
            .as_ref()
            .and_then(|q| metric.as_ref().and_then(|m| self.in_metric_unit(q, m, st, "the tolerance")));
        match (relation, d.within.is_some()) {
            (Relation::Equal, false) => self.err(
                Diag::error("freqstudy::missing_parameter", "`==` needs a tolerance")
                    .label(d.relation.span, "equal within what?")
                    .help("write `== VALUE within TOL` (e.g. `== -0.012 pu within 1e-4 pu`)"),
            ),
            (Relation::Equal, true) if within.is_some_and(|w| w < 0.0) => self.err(
                Diag::error("freqstudy::out_of_range", "a tolerance is not negative")
                    .label(d.span, "negative `within`")
                    .help("write the allowed difference as a positive number"),
            ),
            (r, true) if r != Relation::Equal => self.err(
                Diag::error("freqstudy::conflicting_parameters", "`within` goes with `==` only")
                    .label(d.relation.span, "an inequality holds or not")
                    .help("remove `within …`, or compare with `==`"),
            ),
            _ => {}
        }
        let (Some(metric), Some(rhs)) = (metric, rhs) else { return Vec::new() };
        cases
            .into_iter()
            .map(|case| Expect {
                case,
                metric: metric.clone(),
                relation,
                rhs: rhs.clone(),
                within,
                known: d.known.as_ref().map(|k| k.node.clone()),
                span: d.span,
            })
            .collect()
    }

    /// A metric of a recorded channel or of the case (eigenvalue metrics belong to `sweep` and
    /// `tune`).
    fn expect_metric(&mut self, m: &ast::MetricRef, st: &Study) -> Option<NamedMetric> {
        let named = self.metric(m, st)?;
        if matches!(named.metric, Metric::Trace { .. } | Metric::Case(_)) {
            return Some(named);
        }
        self.err(
            Diag::error("freqstudy::not_available", format!("`{}` cannot be expected after a run", named.label))
                .label(m.span, "an eigenvalue metric")
                .help("expect a metric of a recorded channel (nadir, zenith, final, overshoot, settling_time, …); eigenvalue metrics go in a `sweep` or `tune`"),
        );
        None
    }

    fn other_case(
        &mut self,
        other: &ast::MetricRef,
        case: &ast::Ident,
        left: Option<&NamedMetric>,
        st: &Study,
    ) -> Option<ExpectTarget> {
        let k = st.cases.iter().position(|c| c.name == case.node);
        if k.is_none() {
            self.err(unknown_case(case, st));
        }
        let metric = self.expect_metric(other, st)?;
        let left = left?;
        if metric_dim(&left.metric, st) != metric_dim(&metric.metric, st) {
            self.err(
                Diag::error("freqstudy::wrong_unit", "the two sides of this `expect` are different quantities")
                    .label(other.span, format!("{} against {}", metric.label, left.label))
                    .help("compare a metric with the same kind of metric of the other case"),
            );
            return None;
        }
        Some(ExpectTarget::Metric { metric, case: k? })
    }

    /// A bound or tolerance converted to the unit the metric is reported in.
    fn in_metric_unit(&mut self, q: &ast::Quantity, m: &NamedMetric, st: &Study, what: &'static str) -> Option<f64> {
        let (dim, scale) = metric_dim(&m.metric, st);
        let spec = ParamSpec { name: what, aliases: &[], dim, bound: Bound::Any, meaning: what };
        self.value(q, &spec, MW_BASE, "expect").map(|v| v.v * scale)
    }
}

fn relation(text: &str) -> Relation {
    match text {
        "<" => Relation::Less,
        "<=" => Relation::LessEq,
        ">" => Relation::Greater,
        ">=" => Relation::GreaterEq,
        _ => Relation::Equal,
    }
}

fn unknown_case(case: &ast::Ident, st: &Study) -> Diag {
    let names = st.cases.iter().map(|c| c.name.as_str());
    let help = unknown_help(
        &case.node,
        names.clone(),
        format!("the cases of study `{}`: {}", st.name, names.collect::<Vec<_>>().join(", ")),
    );
    Diag::error("freqstudy::unknown_name", format!("no case of study `{}` matches `{}`", st.name, case.node))
        .label(case.span, "no such case")
        .help(help)
}

impl Lowerer {
    /// One golden tolerance per recorded channel: the default, then each `tolerance` statement
    /// in order for the channels it matches (later statements win).
    pub(super) fn tolerances(
        &mut self,
        decls: &[(&ast::ChannelRef, &[ast::Param], Span)],
        st: &Study,
    ) -> Vec<Tolerance> {
        let mut out = vec![Tolerance::default(); st.channels.len()];
        for &(c, params, _) in decls {
            let kind = c.kind.node.as_str();
            let hits: Vec<usize> = (0..st.channels.len())
                .filter(|&j| {
                    let ch = &st.channels[j];
                    ch.name.starts_with(&format!("{kind}(")) && glob_match(&c.target.node, &ch.device)
                })
                .collect();
            if hits.is_empty() {
                self.err(
                    Diag::error(
                        "freqstudy::unknown_name",
                        format!("`{kind}({})` matches no recorded channel", c.target.node),
                    )
                    .label(c.span, "not recorded by this study")
                    .help(unknown_help(
                        &format!("{kind}({})", c.target.node),
                        st.channels.iter().map(|ch| ch.name.as_str()),
                        "a tolerance applies to channels of the study's `record` statements",
                    )),
                );
                continue;
            }
            let owner = format!("`tolerance {kind}({})`", c.target.node);
            let t = self.tolerance_values(params, st.channels[hits[0]].kind, &owner);
            for j in hits {
                out[j] = t;
            }
        }
        out
    }

    fn tolerance_values(&mut self, params: &[ast::Param], kind: ChannelKind, owner: &str) -> Tolerance {
        let (dim, scale) = channel_dim(kind);
        let specs = [
            ParamSpec { name: "abs", aliases: &[], dim, bound: Bound::NonNegative, meaning: "absolute tolerance" },
            ParamSpec {
                name: "rel",
                aliases: &[],
                dim: Dim::PerUnit,
                bound: Bound::NonNegative,
                meaning: "tolerance relative to the channel's range",
            },
        ];
        let (vals, _) = self.block_written(params, &specs, MW_BASE, owner);
        let d = Tolerance::default();
        Tolerance { abs: vals[0].map_or(d.abs, |v| v.v * scale), rel: vals[1].map_or(d.rel, |v| v.v) }
    }
}

/// The base of `MW` and `Mvar` in a bound: the channels that record powers record them in MW
/// and Mvar.
pub(super) const MW_BASE: Option<f64> = Some(1.0);
