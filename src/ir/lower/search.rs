//! Lowering of `sweep` and `tune` blocks: the target study and case, the varied parameters
//! with their values, the metrics, plots and constraints.

use super::{
    Bound, Case, Config, Constraint, Diag, Lowerer, NamedMetric, ParamSpec, Span, Study, Sweep, SweepPlot, Tune,
    Varied, ast, unknown_help,
};

/// What a block may contain, for messages and checks.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Sweep,
    Tune,
}

impl Kind {
    fn keyword(self) -> &'static str {
        match self {
            Kind::Sweep => "sweep",
            Kind::Tune => "tune",
        }
    }
}

impl Lowerer {
    /// Lowers every sweep and tune. `declared` holds all study names written (a study that
    /// failed to lower is not reported again as unknown).
    pub(super) fn searches(
        &mut self,
        sweeps: &[(&ast::SweepDecl, bool)],
        tunes: &[(&ast::TuneDecl, bool)],
        studies: &[Study],
        declared: &[&str],
    ) -> (Vec<Sweep>, Vec<Tune>) {
        let names = sweeps.iter().map(|(s, _)| &s.name).chain(tunes.iter().map(|(t, _)| &t.name));
        self.unique_names(names, "sweep or tune");
        let sw = sweeps.iter().filter_map(|(s, root)| self.sweep(s, studies, declared, *root)).collect();
        let tu = tunes.iter().filter_map(|(t, root)| self.tune(t, studies, declared, *root)).collect();
        (sw, tu)
    }

    fn sweep(&mut self, d: &ast::SweepDecl, studies: &[Study], declared: &[&str], in_root: bool) -> Option<Sweep> {
        let before = self.error_count();
        let (study, cases) = self.target(&d.stmts, studies, declared, d.name.span, Kind::Sweep)?;
        let st = &studies[study];
        let case = match cases.as_slice() {
            [one] => *one,
            _ if st.cases.len() == 1 => 0,
            _ => {
                self.err(
                    Diag::error(
                        "freqstudy::missing_statement",
                        format!("sweep `{}` needs one case of `{}`", d.name.node, st.name),
                    )
                    .label(d.name.span, "which case?")
                    .help(format!(
                        "write `study {} case NAME`; its cases: {}",
                        st.name,
                        case_names(st)
                    )),
                );
                return None;
            }
        };
        let vars = self.varied(&d.stmts, &st.cases[case], Kind::Sweep);
        let mut metrics = Vec::new();
        let mut plots = Vec::new();
        for s in &d.stmts {
            match s {
                ast::SearchStmt::Compute(ms) => metrics.extend(ms.iter().filter_map(|m| self.metric(m, st))),
                ast::SearchStmt::Plot { .. } => {}
                other => self.misplaced(other, Kind::Sweep),
            }
        }
        for s in &d.stmts {
            if let ast::SearchStmt::Plot { name, title, metric, .. } = s {
                let Some(m) = self.metric(metric, st) else { continue };
                let index = metrics.iter().position(|x: &NamedMetric| x.label == m.label).unwrap_or_else(|| {
                    metrics.push(m);
                    metrics.len() - 1
                });
                plots.push(SweepPlot { name: name.node.clone(), title: title.node.clone(), metric: index });
            }
        }
        let computes = d.stmts.iter().any(|s| matches!(s, ast::SearchStmt::Compute(_) | ast::SearchStmt::Plot { .. }));
        if !computes {
            self.err(
                Diag::error("freqstudy::missing_statement", format!("sweep `{}` computes nothing", d.name.node))
                    .label(d.name.span, "no `compute` statement")
                    .help(
                        "add `compute min_damping` or a metric of a recorded channel, e.g. `compute nadir(speed(G))`",
                    ),
            );
        }
        self.unique_names(
            d.stmts.iter().filter_map(|s| if let ast::SearchStmt::Plot { name, .. } = s { Some(name) } else { None }),
            "plot",
        );
        let points: usize = vars.iter().map(|(v, _)| v.values.len()).product();
        if points > self.limits.sweep_points {
            let (most, way_out) = (self.limits.sweep_points, self.limits.way_out());
            self.err(
                Diag::error("freqstudy::too_large", format!("sweep `{}` has {points} points", d.name.node))
                    .label(d.name.span, "too many points")
                    .help(format!("at most {most} points; use a coarser step{way_out}")),
            );
        }
        if self.error_count() > before {
            return None;
        }
        self.check_points(&d.name.node, &st.cases[case], &vars);
        if self.error_count() > before {
            return None;
        }
        let vars = vars.into_iter().map(|(v, _)| v).collect();
        Some(Sweep { name: d.name.node.clone(), study, case, vars, metrics, plots, in_root, span: d.span })
    }

    fn tune(&mut self, d: &ast::TuneDecl, studies: &[Study], declared: &[&str], in_root: bool) -> Option<Tune> {
        let before = self.error_count();
        let (study, cases) = self.target(&d.stmts, studies, declared, d.name.span, Kind::Tune)?;
        let st = &studies[study];
        let cases = if cases.is_empty() { (0..st.cases.len()).collect() } else { cases };
        let vars = self.varied(&d.stmts, &st.cases[cases[0]], Kind::Tune).into_iter().map(|(v, _)| v).collect();
        let mut objective = None;
        let mut constraints = Vec::new();
        for s in &d.stmts {
            match s {
                ast::SearchStmt::Minimize(m) => {
                    if objective.is_some() {
                        self.err(
                            Diag::error("freqstudy::duplicate_name", "a tune has one objective")
                                .label(m.span, "second `minimize`")
                                .help("combine objectives by choosing one; constraints go in `subject_to`"),
                        );
                    }
                    objective = self.metric(m, st);
                }
                ast::SearchStmt::SubjectTo { metric, at_most, bound, .. } => {
                    if let Some(m) = self.metric(metric, st) {
                        let (dim, scale) = super::metric::metric_dim(&m.metric, st);
                        let spec = ParamSpec {
                            name: "the bound",
                            aliases: &[],
                            dim,
                            bound: Bound::Any,
                            meaning: "constraint bound",
                        };
                        if let Some(b) = self.value(bound, &spec, None, "subject_to") {
                            constraints.push(Constraint { metric: m, at_most: *at_most, bound: b.v * scale });
                        }
                    }
                }
                other => self.misplaced(other, Kind::Tune),
            }
        }
        let Some(objective) = objective else {
            self.err(
                Diag::error("freqstudy::missing_statement", format!("tune `{}` has no objective", d.name.node))
                    .label(d.name.span, "no `minimize` statement")
                    .help("add e.g. `minimize settling_time(speed(G))` or `minimize itae(speed(G))`"),
            );
            return None;
        };
        if self.error_count() > before {
            return None;
        }
        Some(Tune { name: d.name.node.clone(), study, cases, vars, objective, constraints, in_root, span: d.span })
    }

    /// `study S [case C]`: the study's index and the named case (empty: not named).
    fn target(
        &mut self,
        stmts: &[ast::SearchStmt],
        studies: &[Study],
        declared: &[&str],
        at: Span,
        kind: Kind,
    ) -> Option<(usize, Vec<usize>)> {
        let targets: Vec<(&ast::Ident, &Option<ast::Ident>, Span)> = stmts
            .iter()
            .filter_map(|s| {
                if let ast::SearchStmt::Target { study, case, span } = s { Some((study, case, *span)) } else { None }
            })
            .collect();
        let Some(&(name, case, span)) = targets.first() else {
            self.err(
                Diag::error("freqstudy::missing_statement", format!("this {} names no study", kind.keyword()))
                    .label(at, "no `study` statement")
                    .help("add `study NAME` (and `case NAME` to pick one case)"),
            );
            return None;
        };
        if let Some(&(_, _, second)) = targets.get(1) {
            self.err(
                Diag::error("freqstudy::duplicate_name", format!("a {} works on one study", kind.keyword()))
                    .label(second, "second `study` statement")
                    .label(span, "first one here")
                    .help("write one `study` statement"),
            );
        }
        let Some(index) = studies.iter().position(|s| s.name == name.node) else {
            if !declared.contains(&name.node.as_str()) {
                let help =
                    unknown_help(&name.node, declared.iter().copied(), format!("studies: {}", declared.join(", ")));
                self.err(
                    Diag::error("freqstudy::unknown_name", format!("unknown study `{}`", name.node))
                        .label(name.span, "no such study")
                        .help(help),
                );
            }
            return None;
        };
        let Some(case) = case else { return Some((index, Vec::new())) };
        let c = self.find_case(case, &studies[index].cases)?;
        Some((index, vec![c]))
    }

    /// The `vary` statements, resolved against the case, each with its span.
    fn varied(&mut self, stmts: &[ast::SearchStmt], case: &Case, kind: Kind) -> Vec<(Varied, Span)> {
        let decls: Vec<&ast::VaryDecl> =
            stmts.iter().filter_map(|s| if let ast::SearchStmt::Vary(v) = s { Some(v) } else { None }).collect();
        let max = if kind == Kind::Sweep { 2 } else { 4 };
        if decls.is_empty() || decls.len() > max {
            let at = decls.get(max).map_or_else(|| stmts.first().map_or(case.span, search_span), |v| v.span);
            self.err(
                Diag::error("freqstudy::out_of_range", format!("a {} varies 1 to {max} parameters, not {}", kind.keyword(), decls.len()))
                    .label(at, "here")
                    .help("write `vary governor.PARAM from A to B step H` (a sweep) or `vary governor.PARAM from A to B` (a tune)"),
            );
        }
        let mut out: Vec<(Varied, Span)> = Vec::new();
        for v in decls.into_iter().take(max) {
            if let Some(var) = self.vary(v, case, kind) {
                if out.iter().any(|(o, _)| o.target.overlaps(&var.target)) {
                    self.err(
                        Diag::error("freqstudy::duplicate_name", format!("`{}` is varied twice", var.label))
                            .label(v.span, "varied again here")
                            .help("vary each parameter once"),
                    );
                    continue;
                }
                out.push((var, super::vary::written_span(v)));
            }
        }
        out
    }

    fn vary(&mut self, v: &ast::VaryDecl, case: &Case, kind: Kind) -> Option<Varied> {
        let r = match &case.config {
            Config::Isolated(unit) => self.vary_unit_target(v, unit)?,
            Config::Network(net) if kind == Kind::Sweep => self.vary_network_target(v, net)?,
            Config::Network(_) => {
                self.err(
                    Diag::error("freqstudy::not_implemented", "a tune of a network study is not implemented yet")
                        .label(v.span, "varies a network case")
                        .help("tunes work on isolated-unit studies in this version; a `sweep` varies a network study"),
                );
                return None;
            }
        };
        let label: Vec<&str> = v.path.iter().map(|p| p.node.as_str()).collect();
        let label = label.join(".");
        let convert = |s: &mut Self, q: &ast::Quantity| s.vary_value(&r, q);
        let values = match (&v.values, kind) {
            (ast::VaryValues::Range { from, to, step: Some(step) }, Kind::Sweep) => {
                let (a, b) = (convert(self, from)?, convert(self, to)?);
                let h = self.value(step, &super::vary::step_spec(r.spec), r.rating, "the step")?.v;
                self.grid(a, b, h, v)?
            }
            (ast::VaryValues::List(items), Kind::Sweep) => {
                items.iter().map(|q| convert(self, q)).collect::<Option<Vec<f64>>>()?
            }
            (ast::VaryValues::Range { from, to, step: None }, Kind::Tune) => {
                let (a, b) = (convert(self, from)?, convert(self, to)?);
                if a >= b {
                    self.err(
                        Diag::error("freqstudy::out_of_range", "the lower bound must be below the upper bound")
                            .label(v.span, format!("{a} to {b}"))
                            .help("write `from LOWER to UPPER`"),
                    );
                    return None;
                }
                vec![a, b]
            }
            (ast::VaryValues::Range { step: None, .. }, Kind::Sweep) => {
                self.err(
                    Diag::error("freqstudy::missing_statement", "a sweep range needs a step")
                        .label(v.span, "no `step`")
                        .help("write `from A to B step H`, or list the values: `in [A, B, C]`"),
                );
                return None;
            }
            (_, Kind::Tune) => {
                self.err(
                    Diag::error("freqstudy::not_available", "a tune searches an interval")
                        .label(v.span, "a step or a list")
                        .help("write `vary PATH from LOWER to UPPER`; the search picks the points"),
                );
                return None;
            }
        };
        Some(Varied { label, target: r.target, values, unit: r.spec.dim.ir_unit() })
    }

    /// `a, a + h, …, b`, each computed from its index (no accumulated round-off).
    fn grid(&mut self, a: f64, b: f64, h: f64, v: &ast::VaryDecl) -> Option<Vec<f64>> {
        let n = (b - a) / h;
        let most = self.limits.sweep_points;
        if n.is_nan() || n < 0.0 || n > most as f64 {
            self.err(
                Diag::error("freqstudy::out_of_range", "the range is empty or has too many points")
                    .label(v.span, format!("{:.0} points", n + 1.0))
                    .help(format!(
                        "write `from A to B step H` with A ≤ B and at most {most} points{}",
                        self.limits.way_out()
                    )),
            );
            return None;
        }
        let count = (n + 1e-9).floor() as usize + 1;
        Some((0..count).map(|k| a + k as f64 * h).collect())
    }

    fn misplaced(&mut self, s: &ast::SearchStmt, kind: Kind) {
        let (what, hint) = match (s, kind) {
            (ast::SearchStmt::Minimize(_) | ast::SearchStmt::SubjectTo { .. }, Kind::Sweep) => {
                ("`minimize` and `subject_to`", "they belong in a `tune` block")
            }
            (ast::SearchStmt::Compute(_) | ast::SearchStmt::Plot { .. }, Kind::Tune) => {
                ("`compute` and `plot`", "they belong in a `sweep` block; a tune writes its own responses")
            }
            _ => return,
        };
        self.err(
            Diag::error("freqstudy::not_available", format!("{what} cannot be used in a {}", kind.keyword()))
                .label(search_span(s), "here")
                .help(hint),
        );
    }
}

fn search_span(s: &ast::SearchStmt) -> Span {
    match s {
        ast::SearchStmt::Target { span, .. }
        | ast::SearchStmt::Plot { span, .. }
        | ast::SearchStmt::SubjectTo { span, .. } => *span,
        ast::SearchStmt::Vary(v) => v.span,
        ast::SearchStmt::Compute(ms) => ms.first().map_or(Span::new(crate::source::FileId(0), 0, 0), |m| m.span),
        ast::SearchStmt::Minimize(m) => m.span,
    }
}

fn case_names(st: &Study) -> String {
    st.cases.iter().map(|c| format!("`{}`", c.name)).collect::<Vec<_>>().join(", ")
}
