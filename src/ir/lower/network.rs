//! Lowering of the network: buses, branches, shunts, loads, dispatches, and network studies
//! (docs/language.md, "Networks").

use super::expect;
use super::{
    BASE_CASE, Bound, Branch, Bus, Case, Channel, ChannelKind, ChannelOf, Config, Control, Conventions, Conversion,
    Diag, Dim, Dispatch, Element, Event, EventAction, Generator, Grid, Load, LoadModel, LoadPower, Lowerer, ModelBlock,
    Network, NetworkCase, OutOfService, ParamSpec, SetTarget, Setpoint, Shunt, Span, Spanned, Study, SwitchedOff,
    System, ast, catalog, glob_match, is_pattern, names_list, sorted, unknown_help,
};
use crate::ir::COI;
use rustc_hash::{FxHashMap, FxHashSet};

/// The first position of each name.
fn first_positions<'a>(names: impl Iterator<Item = &'a str>) -> FxHashMap<&'a str, usize> {
    let mut at = FxHashMap::default();
    for (i, n) in names.enumerate() {
        at.entry(n).or_insert(i);
    }
    at
}

/// The network items of a module, collected in file order.
#[derive(Default)]
pub(super) struct NetworkItems<'a> {
    pub buses: Vec<&'a ast::BusDecl>,
    pub branches: Vec<&'a ast::BranchDecl>,
    pub attached: Vec<&'a ast::AttachedDecl>,
    pub dispatches: Vec<&'a ast::DispatchDecl>,
    pub relays: Vec<&'a ast::RelayDecl>,
}

/// Where a network study's cases come from, in the order written.
enum Cases<'a> {
    /// `case NAME …`
    Written(&'a ast::CaseDecl),
    /// `contingencies { … }`: one case per element.
    Contingencies(&'a ast::ContingenciesDecl),
}

/// What a study is lowered against.
pub(super) struct Context<'a> {
    pub system: &'a System,
    pub network: &'a Network,
    pub generators: &'a [Generator],
    pub dispatches: &'a [Dispatch],
    pub grid: &'a std::sync::Arc<Grid>,
}

/// Default fault reactance of a bolted fault, pu on the system base (ANDES's default; PSS/E's
/// scripts use an even larger admittance — the difference is immaterial for the bus voltage).
pub const BOLTED_FAULT_X: f64 = 1e-4;

impl Lowerer {
    pub(super) fn network(&mut self, items: &NetworkItems, system: &System) -> Network {
        self.unique_names(items.buses.iter().map(|b| &b.name), "bus");
        let mut net = Network::default();
        // Names already lowered (a duplicate is reported once, by `unique_names`, and skipped).
        let mut taken: FxHashSet<(u8, &str)> = FxHashSet::default();
        for b in &items.buses {
            if taken.contains(&(0, b.name.node.as_str())) {
                continue;
            }
            let spec = ParamSpec {
                name: "the nominal voltage",
                aliases: &[],
                dim: Dim::Voltage,
                bound: Bound::Positive,
                meaning: "nominal voltage",
            };
            if let Some(v) = self.value(&b.voltage, &spec, None, &format!("bus {}", b.name.node)) {
                taken.insert((0, b.name.node.as_str()));
                net.buses.push(Bus { name: b.name.node.clone(), kv: v.v, span: b.span });
            }
        }
        self.unique_names(items.branches.iter().map(|b| &b.name), "line or transformer");
        for b in &items.branches {
            if taken.contains(&(1, b.name.node.as_str())) {
                continue;
            }
            if let Some(branch) = self.branch(b, &net.buses, system) {
                taken.insert((1, b.name.node.as_str()));
                net.branches.push(branch);
            }
        }
        for (kind, what) in [
            (ast::AttachedKind::Load, "load"),
            (ast::AttachedKind::Shunt, "shunt"),
            (ast::AttachedKind::Motor, "motor"),
        ] {
            self.unique_names(items.attached.iter().filter(|a| a.kind == kind).map(|a| &a.name), what);
        }
        for a in &items.attached {
            let kind = match a.kind {
                ast::AttachedKind::Load => 2,
                ast::AttachedKind::Shunt => 3,
                ast::AttachedKind::Motor => 4,
            };
            if taken.contains(&(kind, a.name.node.as_str())) {
                continue;
            }
            let Some(bus) = self.find_bus(&a.bus, &net.buses) else { continue };
            let before = (net.loads.len(), net.shunts.len(), net.motors.len());
            match a.kind {
                ast::AttachedKind::Motor => net.motors.extend(self.motor(a, bus, system)),
                ast::AttachedKind::Shunt => {
                    let v = self.block(
                        &a.params,
                        catalog::SHUNT_PARAMS,
                        Some(system.base_mva),
                        &format!("shunt {}", a.name.node),
                    );
                    let get = |i: usize| v[i].map_or(0.0, |x| x.v);
                    net.shunts.push(Shunt { name: a.name.node.clone(), bus, g: get(0), b: get(1), span: a.span });
                }
                ast::AttachedKind::Load => {
                    let v = self.block(
                        &a.params,
                        catalog::LOAD_PARAMS,
                        Some(system.base_mva),
                        &format!("load {}", a.name.node),
                    );
                    let get = |i: usize| v[i].map_or(0.0, |x| x.v);
                    net.loads.push(Load {
                        name: a.name.node.clone(),
                        bus,
                        power: (get(0), get(1)),
                        current: (get(2), get(3)),
                        admittance: (get(4), get(5)),
                        kf: (get(6), get(7)),
                        span: a.span,
                    });
                }
            }
            if (net.loads.len(), net.shunts.len(), net.motors.len()) != before {
                taken.insert((kind, a.name.node.as_str()));
            }
        }
        net.relays = self.relays(&items.relays, &net, system);
        net
    }

    fn branch(&mut self, b: &ast::BranchDecl, buses: &[Bus], system: &System) -> Option<Branch> {
        let transformer = b.kind == ast::BranchKind::Transformer;
        let owner = format!("{} {}", if transformer { "transformer" } else { "line" }, b.name.node);
        let from = self.find_bus(&b.from, buses);
        let to = self.find_bus(&b.to, buses);
        let specs = if transformer { catalog::TRANSFORMER_PARAMS } else { catalog::LINE_PARAMS };
        let (vals, written) = self.block_written(&b.params, specs, Some(system.base_mva), &owner);
        let (from, to) = (from?, to?);
        if from == to {
            self.err(
                Diag::error("freqstudy::same_bus", format!("{owner} connects bus `{}` to itself", b.from.node))
                    .label(b.to.span, "the same bus as the from side")
                    .help("a branch joins two different buses; a shunt element at one bus is a `shunt`"),
            );
            return None;
        }
        let get = |i: usize, d: f64| vals[i].map_or(d, |x| x.v);
        let (r, x, b_total, tap, shift, magnetising) = if transformer {
            let rating = self.require(vals[0], "rating", "rated apparent power", b.name.span, &owner, "20 MVA")?.v;
            // r and x are on the transformer's rating: to the system base.
            let z = system.base_mva / rating;
            (get(1, 0.0) * z, get(2, 0.0) * z, 0.0, get(3, 1.0), get(4, 0.0), (get(5, 0.0), get(6, 0.0)))
        } else {
            (get(0, 0.0), get(1, 0.0), get(2, 0.0), 1.0, 0.0, (0.0, 0.0))
        };
        if written.iter().any(|w| *w) && vals.iter().zip(&written).any(|(v, w)| *w && v.is_none()) {
            return None;
        }
        if r == 0.0 && x == 0.0 {
            self.err(
                Diag::error("freqstudy::out_of_range", format!("{owner} has zero impedance"))
                    .label(b.span, "r = 0 and x = 0")
                    .help("a branch needs r or x; to join two buses, merge them into one"),
            );
            return None;
        }
        Some(Branch {
            name: b.name.node.clone(),
            transformer,
            from,
            to,
            r,
            x,
            b: b_total,
            tap,
            shift,
            magnetising,
            span: b.span,
        })
    }

    pub(super) fn find_bus(&mut self, name: &ast::Ident, buses: &[Bus]) -> Option<usize> {
        if let Some(i) = self.bus_index.position(buses, |b| b.name.as_str(), &name.node) {
            return Some(i);
        }
        let accepted = if buses.is_empty() {
            "no bus is declared; add `bus NAME 60 kV`"
        } else {
            "declare a bus with `bus NAME VOLTAGE`"
        };
        let help = unknown_help(&name.node, buses.iter().map(|b| b.name.as_str()), accepted);
        self.err(
            Diag::error("freqstudy::unknown_bus", format!("unknown bus `{}`", name.node))
                .label(name.span, "not declared")
                .help(help),
        );
        None
    }

    pub(super) fn dispatches(
        &mut self,
        decls: &[&ast::DispatchDecl],
        gens: &[Generator],
        net: &Network,
        system: &System,
    ) -> Vec<Dispatch> {
        self.unique_names(decls.iter().map(|d| &d.name), "dispatch");
        let mut out: Vec<Dispatch> = Vec::new();
        for d in decls {
            if out.iter().any(|o| o.name == d.name.node) {
                continue;
            }
            if let Some(x) = self.dispatch(d, gens, net, system) {
                out.push(x);
            }
        }
        out
    }

    fn dispatch(
        &mut self,
        d: &ast::DispatchDecl,
        gens: &[Generator],
        net: &Network,
        system: &System,
    ) -> Option<Dispatch> {
        let before = self.error_count();
        let slack: Vec<usize> = d.slack.iter().filter_map(|s| self.find_generator_index(s, gens)).collect();
        let mut setpoints: Vec<Setpoint> = Vec::new();
        let mut motors = Vec::new();
        let mut loads: Vec<LoadPower> = Vec::new();
        let off = self.out_of_service(d, gens, net);
        let load_at = first_positions(net.loads.iter().map(|l| l.name.as_str()));
        let motor_at = first_positions(net.motors.iter().map(|m| m.name.as_str()));
        let mut has_setpoint = vec![false; gens.len()];
        let mut has_power = vec![false; net.loads.len()];
        for (name, params, span) in &d.generators {
            let generator = self.generator_position(gens, &name.node).is_some() || self.broken.contains(&name.node);
            if let Some(&l) = load_at.get(name.node.as_str()).filter(|_| !generator) {
                if has_power[l] {
                    self.err(
                        Diag::error(
                            "freqstudy::duplicate_name",
                            format!("`{}` has two entries in dispatch `{}`", name.node, d.name.node),
                        )
                        .label(*span, "second entry")
                        .help("give each load one entry"),
                    );
                    continue;
                }
                let power = self.load_power(l, (name, params, *span), net, system, &d.name.node);
                has_power[l] |= power.is_some();
                loads.extend(power);
                continue;
            }
            if let Some(&m) = motor_at.get(name.node.as_str()).filter(|_| !generator) {
                let run = self.motor_run(m, (name, params, *span), &motors, system, &d.name.node);
                motors.extend(run);
                continue;
            }
            let Some(g) = self.find_generator_index(name, gens) else { continue };
            if off.generators.contains(&g) {
                self.err(
                    Diag::error(
                        "freqstudy::conflicting_parameters",
                        format!("`{}` is out of service in dispatch `{}` and has a set-point", name.node, d.name.node),
                    )
                    .label(*span, "set-point of a generator written `off`")
                    .help("remove the set-point, or remove the generator from the `… off` list"),
                );
                continue;
            }
            if gens[g].bus.is_none() {
                self.err(
                    Diag::error("freqstudy::unknown_bus", format!("generator `{}` is not on a bus", name.node))
                        .label(name.span, "no `at BUS`")
                        .help("write `generator NAME at BUS { … }` to put it in the network"),
                );
                continue;
            }
            if has_setpoint[g] {
                self.err(
                    Diag::error(
                        "freqstudy::duplicate_name",
                        format!("`{}` has two set-points in dispatch `{}`", name.node, d.name.node),
                    )
                    .label(*span, "second set-point")
                    .help("give each generator one entry"),
                );
                continue;
            }
            let owner = format!("the set-point of {}", name.node);
            let v = self.block(params, catalog::SETPOINT_PARAMS, Some(system.base_mva), &owner);
            let p = v[0].map_or(0.0, |x| x.v);
            let control = match (v[1], v[2]) {
                (Some(vs), None) => Control::Voltage(vs.v),
                (None, Some(q)) => Control::Reactive(q.v),
                (None, None) if slack.contains(&g) => Control::Voltage(1.0),
                _ => {
                    self.err(
                        Diag::error("freqstudy::conflicting_parameters", format!("{owner} needs either v or q"))
                            .label(*span, "write one of `v … pu` (voltage control) and `q … Mvar`")
                            .help("a PV generator holds its voltage (v); a PQ one injects a fixed q"),
                    );
                    continue;
                }
            };
            has_setpoint[g] = true;
            setpoints.push(Setpoint { generator: g, p, control });
        }
        self.missing_setpoints(d, gens, &has_setpoint, &off);
        if slack.is_empty() && d.slack.is_empty() {
            self.err(
                Diag::error("freqstudy::no_slack", format!("dispatch `{}` has no slack generator", d.name.node))
                    .label(d.name.span, "no `slack` statement")
                    .help("write `slack GENERATOR`: one generator per island takes up the power balance"),
            );
        }
        let scale = self.dispatch_scale(d, !loads.is_empty(), system);
        if self.error_count() > before {
            return None;
        }
        Some(Dispatch { name: d.name.node.clone(), slack, setpoints, scale, loads, off, motors, span: d.span })
    }

    /// Every generator of the network needs a set-point in a dispatch, or `off`.
    fn missing_setpoints(&mut self, d: &ast::DispatchDecl, gens: &[Generator], has: &[bool], off: &OutOfService) {
        let mut is_off = vec![false; gens.len()];
        for &g in &off.generators {
            is_off[g] = true;
        }
        for (i, g) in gens.iter().enumerate() {
            if g.bus.is_some() && !has[i] && !is_off[i] {
                self.err(
                    Diag::error(
                        "freqstudy::missing_parameter",
                        format!("dispatch `{}` has no set-point for `{}`", d.name.node, g.name),
                    )
                    .label(d.name.span, format!("needs `{} {{ p … MW  v … pu }}`", g.name))
                    .help(format!(
                        "every generator of the network needs an entry in each dispatch, or `{} off` when it is out of service",
                        g.name
                    )),
                );
            }
        }
    }

    /// `scale loads { p … q … }`, which per-load entries exclude.
    fn dispatch_scale(&mut self, d: &ast::DispatchDecl, per_load: bool, system: &System) -> Option<(f64, f64)> {
        d.scale.first().and_then(|(params, span)| {
            if per_load {
                self.err(
                    Diag::error(
                        "freqstudy::conflicting_parameters",
                        format!("dispatch `{}` both scales the loads and gives loads their power", d.name.node),
                    )
                    .label(*span, "`scale loads` with per-load entries")
                    .help("give every load its power in the dispatch, or scale them all; not both"),
                );
            }
            let v = self.block(params, catalog::SCALE_PARAMS, Some(system.base_mva), "scale loads");
            Some((v[0]?.v, v[1]?.v))
        })
    }

    /// `NAME … off`: the generators, branches and shunts out of service in a dispatch.
    fn out_of_service(&mut self, d: &ast::DispatchDecl, gens: &[Generator], net: &Network) -> OutOfService {
        let mut off = OutOfService::default();
        for name in &d.off {
            let n = name.node.as_str();
            if let Some(g) = self.generator_position(gens, n) {
                if d.slack.iter().any(|s| s.node == n) {
                    self.err(
                        Diag::error("freqstudy::conflicting_parameters", format!("the slack `{n}` is out of service"))
                            .label(name.span, "written `off`")
                            .help("choose a generator in service as the slack"),
                    );
                }
                off.generators.push(g);
            } else if let Some(b) = net.branches.iter().position(|b| b.name == n) {
                off.branches.push(b);
            } else if let Some(s) = net.shunts.iter().position(|s| s.name == n) {
                off.shunts.push(s);
            } else if !self.broken.contains(&name.node) {
                let known = gens
                    .iter()
                    .map(|g| g.name.as_str())
                    .chain(net.branches.iter().map(|b| b.name.as_str()))
                    .chain(net.shunts.iter().map(|s| s.name.as_str()));
                let accepted = if net.motors.iter().any(|m| m.name == n) {
                    "a motor the dispatch does not name is stopped already; remove it from the list".into()
                } else if net.loads.iter().any(|l| l.name == n) {
                    format!("a load's power in this dispatch is written `{n} {{ p … MW  q … Mvar }}`")
                } else {
                    "only generators, lines, transformers and shunts can be out of service".to_string()
                };
                let help = unknown_help(n, known, accepted);
                self.err(
                    Diag::error("freqstudy::unknown_name", format!("`{n}` is not a generator, branch or shunt"))
                        .label(name.span, "in the `… off` list")
                        .help(help),
                );
            }
        }
        off
    }

    /// `LOAD { p … MW  q … Mvar }` in a dispatch: the load's power at 1 pu voltage there; its
    /// components keep the proportions of its declaration.
    fn load_power(
        &mut self,
        load: usize,
        (name, params, span): (&ast::Ident, &[ast::Param], Span),
        net: &Network,
        system: &System,
        dispatch: &str,
    ) -> Option<LoadPower> {
        let owner = format!("the power of load {} in dispatch {dispatch}", name.node);
        let v = self.block(params, catalog::LOAD_POWER_PARAMS, Some(system.base_mva), &owner);
        let declared = net.loads[load].at_nominal_voltage();
        for (value, total, what) in [(v[0], declared.0, "active"), (v[1], declared.1, "reactive")] {
            if value.is_some_and(|x| x.v != 0.0) && total == 0.0 {
                self.err(
                    Diag::error(
                        "freqstudy::out_of_range",
                        format!("load {} declares no {what} power to scale in dispatch {dispatch}", name.node),
                    )
                    .label(span, "a dispatch sets the amount; the declaration says the composition")
                    .help(format!(
                        "write the {what} power in the load's declaration (e.g. `{} 1 {}`)",
                        if what == "active" { "p" } else { "q" },
                        if what == "active" { "MW" } else { "Mvar" }
                    )),
                );
                return None;
            }
        }
        Some(LoadPower { load, p: v[0].map_or(declared.0, |x| x.v), q: v[1].map_or(declared.1, |x| x.v) })
    }

    /// Lowers a study of the network.
    pub(super) fn network_study(&mut self, s: &ast::StudyDecl, ctx: &Context, in_root: bool) -> Option<Study> {
        let mut dispatch_names = Vec::new();
        let mut simulate = Vec::new();
        let mut checks = expect::Checks::default();
        let mut events = Vec::new();
        let mut records = Vec::new();
        let mut cases = Vec::new();
        let mut plots = Vec::new();
        let mut loads = LoadModel::AsWritten;
        let mut conventions = Conventions::Psse;
        let mut switches = Vec::new();
        for st in &s.stmts {
            match st {
                ast::StudyStmt::Off(off) => switches.push(off),
                ast::StudyStmt::Dispatch(d) => dispatch_names.push(d),
                ast::StudyStmt::Loads { model, .. } => loads = self.load_model(model).unwrap_or(loads),
                ast::StudyStmt::Conventions { name, .. } => conventions = self.conventions(name).unwrap_or(conventions),
                ast::StudyStmt::Isolated(i) => self.err(
                    Diag::error(
                        "freqstudy::conflicting_parameters",
                        "a study is either an isolated unit or a network study",
                    )
                    .label(i.span, "an isolated unit in a network study")
                    .help("remove the `dispatch` statement, or move the isolated unit to a study of its own"),
                ),
                ast::StudyStmt::Simulate(d) => simulate.push(d),
                ast::StudyStmt::Expect(_) | ast::StudyStmt::Tolerance { .. } => {
                    checks.take(st);
                }
                ast::StudyStmt::Event(e) => events.push(e),
                ast::StudyStmt::Record(r) => records.push(r),
                ast::StudyStmt::Case(c) => cases.push(Cases::Written(c)),
                ast::StudyStmt::Contingencies(c) => cases.push(Cases::Contingencies(c)),
                ast::StudyStmt::Plot(p) => plots.push(&**p),
            }
        }
        let dispatch = match dispatch_names.as_slice() {
            [] if ctx.dispatches.len() == 1 => Some(0),
            // The module's dispatch did not lower: its own error says why.
            [] if ctx.dispatches.is_empty() && self.error_count() > 0 => None,
            [] => {
                self.err(
                    Diag::error("freqstudy::missing_statement", format!("study `{}` names no dispatch", s.name.node))
                        .label(s.name.span, "which operating point?")
                        .help(format!(
                            "add `dispatch NAME`; dispatches: {}",
                            names_list(ctx.dispatches.iter().map(|d| d.name.as_str()))
                        )),
                );
                None
            }
            [d, rest @ ..] => {
                for extra in rest {
                    self.err(
                        Diag::error("freqstudy::duplicate_name", "a study has one dispatch")
                            .label(extra.span, "second `dispatch`")
                            .help("differences between operating points belong in separate studies"),
                    );
                }
                self.find_dispatch(d, ctx.dispatches)
            }
        };
        let (end, step) =
            self.one(&simulate, s, "simulate", "simulate 20 s step 5 ms").map_or((None, None), |d| self.simulate(d));
        let end_known = end;
        let end = end.unwrap_or(f64::INFINITY);
        let base_events: Vec<Event> = events.iter().filter_map(|e| self.network_event(e, ctx, end)).collect();
        let channels = self.network_records(&records, s, ctx, dispatch);
        // The cases as written, each `contingencies` statement expanded into its cases.
        let cases: Vec<ast::CaseDecl> = cases
            .into_iter()
            .flat_map(|c| match c {
                Cases::Written(c) => vec![c.clone()],
                Cases::Contingencies(c) => self.contingency_cases(c, ctx, dispatch, end),
            })
            .collect();
        let cases: Vec<&ast::CaseDecl> = cases.iter().collect();
        self.case_names(cases.iter().map(|c| &c.name));
        let dispatch = dispatch?;
        let mut base = NetworkCase {
            dispatch,
            grid: ctx.grid.clone(),
            loads,
            conventions,
            generators: ctx.generators.to_vec(),
            off: SwitchedOff::default(),
        };
        for off in switches {
            self.switch_off(off, &mut base, ctx.network);
        }
        let cases = self.network_cases(&cases, s, &base, &base_events, ctx, end);
        let plots = self.plots(&plots, &channels, &cases, end);
        let (end, step) = (end_known?, step?);
        let study = self.with_checks(Study::lowered(s, in_root, (end, step), (channels, cases, plots)), &checks);
        self.trace_memory(&study);
        Some(study)
    }

    /// `loads constant impedance|current|power`.
    fn load_model(&mut self, model: &Spanned<String>) -> Option<LoadModel> {
        let conversion = |text: &str| match text {
            "constant impedance" | "constant admittance" => Some(Conversion::Impedance),
            "constant current" => Some(Conversion::Current),
            "constant power" => Some(Conversion::Power),
            _ => None,
        };
        let text = model.node.as_str();
        let split = text
            .strip_prefix("p ")
            .and_then(|rest| rest.split_once(" q "))
            .and_then(|(p, q)| Some(LoadModel::Split { p: conversion(p)?, q: conversion(q)? }));
        let m = match conversion(text) {
            Some(Conversion::Impedance) => Some(LoadModel::Impedance),
            Some(Conversion::Current) => Some(LoadModel::Current),
            Some(Conversion::Power) => Some(LoadModel::Power),
            None => split,
        };
        if m.is_none() {
            let known = ["constant impedance", "constant admittance", "constant current", "constant power"];
            let help = unknown_help(
                text,
                known,
                "write `loads constant impedance`, `loads constant current`, `loads constant power` or, for P and Q apart, `loads p constant current q constant impedance`",
            );
            self.err(
                Diag::error("freqstudy::unknown_name", format!("unknown load representation `{text}`"))
                    .label(model.span, "not a load representation")
                    .help(help),
            );
        }
        m
    }

    /// `conventions psse|andes`.
    fn conventions(&mut self, name: &Spanned<String>) -> Option<Conventions> {
        match name.node.as_str() {
            "psse" => Some(Conventions::Psse),
            "andes" => Some(Conventions::Andes),
            _ => {
                let help = unknown_help(
                    &name.node,
                    ["psse", "andes"],
                    "write `conventions psse` (the default) or `conventions andes` (docs/models.md lists what changes)",
                );
                self.err(
                    Diag::error("freqstudy::unknown_name", format!("unknown conventions `{}`", name.node))
                        .label(name.span, "not a set of conventions")
                        .help(help),
                );
                None
            }
        }
    }

    fn find_dispatch(&mut self, n: &ast::Ident, ds: &[Dispatch]) -> Option<usize> {
        if let Some(i) = ds.iter().position(|d| d.name == n.node) {
            return Some(i);
        }
        let names = ds.iter().map(|d| d.name.as_str());
        let help = unknown_help(&n.node, names.clone(), format!("dispatches: {}", names_list(names)));
        self.err(
            Diag::error("freqstudy::unknown_name", format!("unknown dispatch `{}`", n.node))
                .label(n.span, "no such dispatch")
                .help(help),
        );
        None
    }

    fn network_event(&mut self, e: &ast::EventDecl, ctx: &Context, end: f64) -> Option<Event> {
        let t = self.time(&e.at, "the event time", Bound::NonNegative);
        let net = ctx.network;
        let action = match &e.action {
            ast::Action::LoadStep { load: Some(name), delta } => {
                let load = self.find_named(name, net.loads.iter().map(|l| l.name.as_str()), "load");
                let spec = ParamSpec { name: "the load step", bound: Bound::Any, ..catalog::LOAD_PARAMS[0] };
                let v = self.value(delta, &spec, Some(ctx.system.base_mva), "load step");
                Some(EventAction::LoadStep { load: Some(load?), delta: v?.v })
            }
            ast::Action::LoadStep { load: None, delta } => {
                self.err(
                    Diag::error("freqstudy::missing_parameter", "a network load step names its load")
                        .label(delta.span, "which load?")
                        .help("write `load step LOAD ±ΔP`, e.g. `load step LD1 +2 MW`"),
                );
                None
            }
            ast::Action::Fault { bus, params } => {
                let b = self.find_bus(bus, &net.buses);
                let v = self.block(params, catalog::FAULT_PARAMS, None, "the fault");
                let (r, x) = (v[0].map_or(0.0, |x| x.v), v[1].map_or(BOLTED_FAULT_X, |x| x.v));
                if r == 0.0 && x == 0.0 {
                    self.err(
                        Diag::error("freqstudy::out_of_range", "a fault needs a finite impedance")
                            .label(bus.span, "r = 0 and x = 0")
                            .help(format!("leave r and x out for a bolted fault (x = {BOLTED_FAULT_X} pu)")),
                    );
                    return None;
                }
                b.map(|bus| EventAction::Fault { bus, r, x })
            }
            ast::Action::ClearFault { bus } => {
                self.find_bus(bus, &net.buses).map(|bus| EventAction::ClearFault { bus })
            }
            ast::Action::Trip { kind, name } => self.trip(kind, name, ctx).map(EventAction::Trip),
            ast::Action::Set { path, value } => self.network_set(path, value, ctx),
        };
        self.timed(e, t, action, end)
    }

    /// `at T set R.SETTING = V` on a relay, `at T set G.governor.PARAM = V` on a generator.
    fn network_set(&mut self, path: &[ast::Ident], value: &ast::Quantity, ctx: &Context) -> Option<EventAction> {
        let (first, rest) = path.split_first()?;
        let relays = ctx.network.relays.iter().map(|r| r.name.as_str());
        let motors = ctx.network.motors.iter().map(|m| m.name.as_str());
        let gens = ctx.generators.iter().filter(|g| g.bus.is_some());
        let names = relays.clone().chain(motors.clone()).chain(gens.clone().map(|g| g.name.as_str()));
        let i = self.find_named(first, names, "relay, motor or generator")?;
        let (n, m) = (relays.count(), motors.count());
        if i < n {
            return self.set_relay(i, rest, value, ctx);
        }
        if i < n + m {
            return self.set_motor(i - n, rest, value, ctx);
        }
        let generator = gens.clone().nth(i - n - m)?;
        match rest {
            [part, param] if part.node == "governor" => self.set_governor(param, value, generator),
            [part, param] if part.node == "exciter" => self.set_exciter(param, value, generator),
            [part, _]
                if matches!(part.node.as_str(), "machine" | "stabiliser" | "electrical" | "plant" | "compensator") =>
            {
                self.err(
                    Diag::error(
                        "freqstudy::not_implemented",
                        format!("`set` on a generator's {} is not implemented", part.node),
                    )
                    .label(part.span, "not settable in this version")
                    .help(format!(
                        "a network study sets `{0}.governor.PARAM`, `{0}.exciter.PARAM` (or `Vref`), a relay's or a motor's trip settings",
                        generator.name
                    )),
                );
                None
            }
            _ => {
                let whole = first.span.to(path[path.len() - 1].span);
                let part = rest.first().map_or("", |p| p.node.as_str());
                let help = unknown_help(
                    part,
                    ["governor", "exciter", "machine"],
                    format!("write `{0}.governor.PARAM` or `{0}.governor.nref`", generator.name),
                );
                self.err(
                    Diag::error("freqstudy::unknown_name", "not a settable parameter of a generator")
                        .label(whole, "this path")
                        .help(help),
                );
                None
            }
        }
    }

    /// `at T set M.VT|TV|TVB|FT|TF|TFB = V` on a trip the motor's block declares.
    fn set_motor(
        &mut self,
        i: usize,
        path: &[ast::Ident],
        value: &ast::Quantity,
        ctx: &Context,
    ) -> Option<EventAction> {
        let motor = &ctx.network.motors[i];
        let trips = &catalog::MOTOR_PARAMS[catalog::MOTOR_PARAMS.len() - 6..];
        let names = trips.iter().map(|s| s.name);
        let found = match path {
            [p] => trips.iter().position(|s| s.name == p.node).map(|k| (p, k)),
            _ => None,
        };
        let Some((p, k)) = found else {
            let span = path.first().map_or(motor.span, |a| a.span.to(path[path.len() - 1].span));
            let list = names.clone().collect::<Vec<_>>().join(", ");
            let written = std::iter::once(motor.name.as_str()).chain(path.iter().map(|p| p.node.as_str()));
            let written = written.collect::<Vec<_>>().join(".");
            let full: Vec<String> = names.map(|s| format!("{}.{s}", motor.name)).collect();
            let help = unknown_help(
                &written,
                full.iter().map(String::as_str),
                format!("a motor event sets one of its trip settings, {list}"),
            );
            self.err(
                Diag::error("freqstudy::unknown_parameter", format!("motor {} has no such trip setting", motor.name))
                    .label(span, "not a trip setting")
                    .help(help),
            );
            return None;
        };
        let (has, what, threshold) = if k < 3 {
            (motor.under_voltage.is_some(), "under-voltage", "VT")
        } else {
            (motor.under_frequency.is_some(), "under-frequency", "FT")
        };
        if !has {
            self.err(
                Diag::error("freqstudy::not_available", format!("motor {} has no {what} trip", motor.name))
                    .label(p.span, "nothing to set")
                    .help(format!(
                        "a trip is declared in the motor's block (`{threshold}` with its times); a run cannot add one"
                    )),
            );
            return None;
        }
        let v = self.value(value, &trips[k], None, &format!("motor {}", motor.name))?;
        Some(EventAction::Set { target: SetTarget::Motor { motor: i, setting: k }, value: v.v })
    }

    fn trip(&mut self, kind: &Spanned<String>, name: &ast::Ident, ctx: &Context) -> Option<Element> {
        let net = ctx.network;
        match kind.node.as_str() {
            "line" | "transformer" => {
                let want = kind.node == "transformer";
                let names = net.branches.iter().filter(|b| b.transformer == want).map(|b| b.name.as_str());
                let i = self.find_named(name, names, &kind.node)?;
                let index =
                    net.branches.iter().enumerate().filter(|(_, b)| b.transformer == want).nth(i).map(|(k, _)| k)?;
                Some(if want { Element::Transformer(index) } else { Element::Line(index) })
            }
            "generator" => {
                let names = ctx.generators.iter().filter(|g| g.bus.is_some()).map(|g| g.name.as_str());
                let i = self.find_named(name, names, "generator")?;
                let index =
                    ctx.generators.iter().enumerate().filter(|(_, g)| g.bus.is_some()).nth(i).map(|(k, _)| k)?;
                Some(Element::Generator(index))
            }
            "motor" => self.find_named(name, net.motors.iter().map(|m| m.name.as_str()), "motor").map(Element::Motor),
            _ => self.find_named(name, net.loads.iter().map(|l| l.name.as_str()), "load").map(Element::Load),
        }
    }

    /// The position of `name` among `names`, or an unknown-name error with "did you mean".
    fn find_named<'a>(
        &mut self,
        name: &ast::Ident,
        names: impl Iterator<Item = &'a str> + Clone,
        what: &str,
    ) -> Option<usize> {
        if let Some(i) = names.clone().position(|n| n == name.node) {
            return Some(i);
        }
        let help = unknown_help(&name.node, names, format!("name a {what} declared in the network"));
        self.err(
            Diag::error("freqstudy::unknown_name", format!("unknown {what} `{}`", name.node))
                .label(name.span, "not declared")
                .help(help),
        );
        None
    }

    fn network_records(
        &mut self,
        records: &[&ast::RecordDecl],
        s: &ast::StudyDecl,
        ctx: &Context,
        dispatch: Option<usize>,
    ) -> Vec<Channel> {
        if records.is_empty() {
            self.err(
                Diag::error("freqstudy::missing_statement", format!("study `{}` records nothing", s.name.node))
                    .label(s.name.span, "no `record` statement")
                    .help(format!("add e.g. `record frequency({COI}) speed(G*)`")),
            );
        }
        let mut out: Vec<(Channel, Span)> = Vec::new();
        for c in records.iter().flat_map(|r| &r.channels) {
            for ch in self.network_channel(c, ctx, dispatch) {
                if let Some((_, first)) = out.iter().find(|(o, _)| o.name == ch.name) {
                    let first = *first;
                    self.err(
                        Diag::error("freqstudy::duplicate_name", format!("`{}` is recorded twice", ch.name))
                            .label(c.span, "recorded again here")
                            .label(first, "first recorded here")
                            .help("record each channel once"),
                    );
                } else {
                    out.push((ch, c.span));
                }
            }
        }
        out.into_iter().map(|(c, _)| c).collect()
    }

    /// The channels a `record` entry names; a pattern leaves out the generators the study's
    /// dispatch has out of service (`speed(CTCL_*)` records the units that run).
    fn network_channel(&mut self, c: &ast::ChannelRef, ctx: &Context, dispatch: Option<usize>) -> Vec<Channel> {
        let k = c.kind.node.as_str();
        if k == "frequency" && c.target.node == COI {
            return vec![Channel {
                name: format!("frequency({COI})"),
                kind: ChannelKind::CoiFrequency,
                device: COI.into(),
            }];
        }
        let Some(&(kind, of)) = ChannelKind::NETWORK.iter().find(|(ch, _)| ch.keyword() == k) else {
            let names: Vec<&str> = ChannelKind::NETWORK.iter().map(|(c, _)| c.keyword()).collect();
            let help =
                unknown_help(k, names.iter().copied(), format!("channels: {}, and frequency({COI})", names.join(", ")));
            self.err(
                Diag::error("freqstudy::unknown_name", format!("unknown channel `{k}`"))
                    .label(c.kind.span, "no such channel")
                    .help(help),
            );
            return Vec::new();
        };
        let bus_angle = kind == ChannelKind::Angle
            && !ctx.generators.iter().any(|g| g.bus.is_some() && glob_match(&c.target.node, &g.name))
            && ctx.network.buses.iter().any(|b| glob_match(&c.target.node, &b.name));
        let (kind, of) = if bus_angle { (ChannelKind::BusAngle, ChannelOf::Bus) } else { (kind, of) };
        let pattern = is_pattern(&c.target.node);
        let off = dispatch.and_then(|d| ctx.dispatches.get(d)).map_or(&[][..], |d| d.off.generators.as_slice());
        let devices: Vec<&str> = match of {
            ChannelOf::Generator => ctx
                .generators
                .iter()
                .enumerate()
                .filter(|(i, g)| g.bus.is_some() && !(pattern && off.contains(i)))
                .map(|(_, g)| g.name.as_str())
                .collect(),
            ChannelOf::Bus => ctx.network.buses.iter().map(|b| b.name.as_str()).collect(),
            ChannelOf::Motor => ctx.network.motors.iter().map(|m| m.name.as_str()).collect(),
        };
        let matched: Vec<&str> = devices.iter().copied().filter(|d| glob_match(&c.target.node, d)).collect();
        let broken = of == ChannelOf::Generator && self.broken.iter().any(|b| glob_match(&c.target.node, b));
        if matched.is_empty() && !broken {
            let what = of.noun();
            let help = unknown_help(&c.target.node, devices.iter().copied(), format!("`{k}` is a channel of a {what}"));
            self.err(
                Diag::error("freqstudy::unknown_name", format!("no {what} matches `{}`", c.target.node))
                    .label(c.target.span, "matches nothing")
                    .help(help),
            );
        }
        let matched = if kind == ChannelKind::Efd { self.with_field(matched, c, ctx) } else { matched };
        matched.into_iter().map(|d| Channel { name: format!("{k}({d})"), kind, device: d.to_string() }).collect()
    }

    /// `efd(…)`: a pattern keeps the generators whose machine has a field winding; a name of a
    /// generator without one (a classical machine) is an error.
    fn with_field<'a>(&mut self, matched: Vec<&'a str>, c: &ast::ChannelRef, ctx: &Context) -> Vec<&'a str> {
        let without_field = |m: &ModelBlock| catalog::model_spec(m.params.model).is_some_and(|s| !s.has_field());
        let classical =
            |name: &str| ctx.generators.iter().any(|g| g.name == name && g.machine.as_ref().is_some_and(without_field));
        let pattern = is_pattern(&c.target.node);
        if !pattern && matched.iter().any(|d| classical(d)) {
            self.err(
                Diag::error("freqstudy::not_available", format!("`efd({})` does not exist", c.target.node))
                    .label(c.target.span, "a classical machine: constant EMF, no field voltage")
                    .help(format!("record efd of a generator with {}", catalog::field_machines())),
            );
        }
        matched.into_iter().filter(|d| !classical(d)).collect()
    }

    fn network_cases(
        &mut self,
        decls: &[&ast::CaseDecl],
        s: &ast::StudyDecl,
        base: &NetworkCase,
        base_events: &[Event],
        ctx: &Context,
        end: f64,
    ) -> Vec<Case> {
        let check = |lw: &mut Self, name: &str, events: Vec<Event>| {
            let events = sorted(events);
            lw.check_sequence(&events, name, ctx).then_some(events)
        };
        if decls.is_empty() {
            let Some(events) = check(self, BASE_CASE, base_events.to_vec()) else { return Vec::new() };
            return vec![Case {
                name: BASE_CASE.into(),
                label: BASE_CASE.into(),
                style: crate::ir::style::CaseStyle::default(),
                config: Config::Network(base.clone()),
                events,
                span: s.span,
            }];
        }
        let mut out: Vec<Case> = Vec::new();
        for c in decls {
            if out.iter().any(|o| o.name == c.name.node) {
                continue;
            }
            let before = self.error_count();
            let style = self.case_style(c);
            let mut config = base.clone();
            let mut events = base_events.to_vec();
            for st in &c.stmts {
                match st {
                    ast::CaseStmt::Governor { component, pattern, params, .. } => {
                        self.override_network_models(&mut config, component, pattern, params, ctx);
                    }
                    ast::CaseStmt::Event(e) => events.extend(self.network_event(e, ctx, end)),
                    ast::CaseStmt::Off(off) => self.switch_off(off, &mut config, ctx.network),
                    ast::CaseStmt::Isolated(i) => self.err(
                        Diag::error(
                            "freqstudy::conflicting_parameters",
                            "a network case cannot override an isolated unit",
                        )
                        .label(i.span, "isolated unit in a network study")
                        .help("override governors with `governor PATTERN { … }`"),
                    ),
                }
            }
            self.check_overrides(&config, base, &c.name.node);
            let Some(events) = check(self, &c.name.node, events) else { continue };
            if self.error_count() > before {
                continue;
            }
            out.push(Case {
                name: c.name.node.clone(),
                label: c.label.as_ref().map_or_else(|| c.name.node.clone(), |l| l.node.clone()),
                style,
                config: Config::Network(config),
                events,
                span: c.span,
            });
        }
        out
    }

    /// `governor|machine|exciter PATTERN { … }` in a case: new values for the matching
    /// generators' model of that kind.
    fn override_network_models(
        &mut self,
        config: &mut NetworkCase,
        component: &Spanned<String>,
        pattern: &Spanned<String>,
        params: &[ast::Param],
        ctx: &Context,
    ) {
        let hits: Vec<usize> =
            (0..config.generators.len()).filter(|&i| glob_match(&pattern.node, &config.generators[i].name)).collect();
        if hits.is_empty() {
            self.no_generator_matches(pattern, ctx.generators.iter().map(|g| g.name.as_str()), "overrides nothing");
            return;
        }
        for i in hits {
            let g = &mut config.generators[i];
            let rating = g.rating_mva;
            let block = match component.node.as_str() {
                "machine" => &mut g.machine,
                "exciter" => &mut g.exciter,
                "stabiliser" => &mut g.stabiliser,
                "electrical" => &mut g.electrical,
                "plant" => &mut g.plant,
                "compensator" => &mut g.compensator,
                _ => &mut g.governor,
            };
            let Some(block) = block else { continue };
            let specs = catalog::model_params(block.params.model).unwrap_or(&[]);
            let owner = format!("{} {}", component.node, block.params.model);
            let b = self.block_full(params, specs, Some(rating), &owner, false);
            for (k, v) in b.values.into_iter().enumerate() {
                if v.is_some() {
                    block.params.values[k] = v;
                }
            }
        }
    }

    /// The blocks a case overrides checked as their declarations are (limit order, one of two
    /// parameters, a machine's X''d equal to the source reactance).
    fn check_overrides(&mut self, config: &NetworkCase, base: &NetworkCase, case: &str) {
        let at = format!(" in case `{case}`");
        for (g, b) in config.generators.iter().zip(&base.generators) {
            self.recheck_source_reactance(g, b, &at);
            let pairs = [(&g.machine, &b.machine), (&g.exciter, &b.exciter), (&g.governor, &b.governor)];
            let controls = [
                (&g.stabiliser, &b.stabiliser),
                (&g.electrical, &b.electrical),
                (&g.plant, &b.plant),
                (&g.compensator, &b.compensator),
            ];
            for (block, was) in pairs.into_iter().chain(controls) {
                if let (Some(x), true) = (block, block != was) {
                    self.check_block(x, &at);
                }
            }
        }
    }

    /// A name or pattern that matches none of the generators `names`, with the closest one.
    pub(super) fn no_generator_matches<'a>(
        &mut self,
        pattern: &Spanned<String>,
        names: impl IntoIterator<Item = &'a str>,
        label: &str,
    ) {
        let help = unknown_help(&pattern.node, names, "the pattern must match at least one generator");
        self.err(
            Diag::error("freqstudy::unknown_name", format!("no generator matches `{}`", pattern.node))
                .label(pattern.span, label.to_string())
                .help(help),
        );
    }

    /// Faults cleared only after they were applied, elements tripped once.
    fn check_sequence(&mut self, events: &[Event], case: &str, ctx: &Context) -> bool {
        let before = self.error_count();
        let mut faulted: Vec<usize> = Vec::new();
        let mut tripped: Vec<Element> = Vec::new();
        let in_case = if case == BASE_CASE { String::new() } else { format!(" in case `{case}`") };
        for e in events {
            match &e.action {
                EventAction::Fault { bus, .. } => {
                    if faulted.contains(bus) {
                        self.err(
                            Diag::error(
                                "freqstudy::event_sequence",
                                format!("bus `{}` is faulted twice{in_case}", ctx.network.buses[*bus].name),
                            )
                            .label(e.span, "already faulted")
                            .help("clear the first fault before applying another at the same bus"),
                        );
                    }
                    faulted.push(*bus);
                }
                EventAction::ClearFault { bus } => {
                    if let Some(k) = faulted.iter().position(|b| b == bus) {
                        faulted.remove(k);
                    } else {
                        self.err(
                            Diag::error(
                                "freqstudy::event_sequence",
                                format!("no fault to clear at bus `{}`{in_case}", ctx.network.buses[*bus].name),
                            )
                            .label(e.span, "nothing to clear")
                            .help("a `clear fault` follows a `fault bus` at the same bus"),
                        );
                    }
                }
                EventAction::Trip(el) => {
                    if tripped.contains(el) {
                        self.err(
                            Diag::error("freqstudy::event_sequence", format!("an element is tripped twice{in_case}"))
                                .label(e.span, "already tripped")
                                .help("each element trips once; remove one of the events"),
                        );
                    }
                    tripped.push(*el);
                }
                _ => {}
            }
        }
        self.error_count() == before
    }
}
