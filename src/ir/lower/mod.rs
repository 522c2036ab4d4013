//! AST → IR: resolve names, convert units, check ranges, expand cases.
//!
//! Lowering never stops at the first problem: it collects every semantic error of the module
//! and returns them together (a value it could not lower is skipped, so one mistake does not
//! cause a cascade of follow-on errors).

use super::builtins;
use super::catalog::{self, Bound, ParamSpec};
use super::units::{self, Dim};
use super::{
    Branch, Bus, Case, Channel, ChannelKind, ChannelOf, Config, Constraint, Control, Conventions, Conversion, Dispatch,
    Element, Event, EventAction, Formula, FormulaArg, Generator, Grid, Ir, IsolatedUnit, Load, LoadModel, LoadPower,
    Metric, ModelBlock, NamedMetric, Network, NetworkCase, OutOfService, ParamTarget, Params, Plot, SetTarget,
    Setpoint, Shunt, Span, Study, Sweep, SweepPlot, SwitchedOff, System, TraceMetric, Tune, UnitParam, Value, Varied,
};
use crate::diagnostic::{Diag, has_errors, suggest, unknown_help};
use crate::limits::Limits;
use crate::source::Spanned;
use crate::syntax::Module;
use crate::syntax::ast::{self, ComponentKind};
use expect::MW_BASE;
use metric::channel_dim;
use rustc_hash::{FxHashMap, FxHashSet};

mod contingency;
mod expect;
mod metric;
mod motors;
mod network;
mod relay;
mod search;
mod vary;

/// Lowers a loaded module. Returns the IR when there is no error, and every diagnostic found
/// (warnings included) either way.
pub fn lower(module: &Module) -> (Option<Ir>, Vec<Diag>) {
    lower_within(module, &Limits::default())
}

/// [`lower`], refusing runs and sweeps larger than `limits` allow.
pub fn lower_within(module: &Module, limits: &Limits) -> (Option<Ir>, Vec<Diag>) {
    let mut cx = Lowerer { limits: *limits, ..Lowerer::default() };
    let ir = cx.module(module);
    let ok = !has_errors(&cx.diags);
    (ok.then_some(ir), cx.diags)
}

#[derive(Default)]
struct Lowerer {
    diags: Vec<Diag>,
    /// Generators whose declaration had an error: later references to their parts are not
    /// reported again.
    broken: Vec<String>,
    limits: Limits,
    /// Buses and generators by name (lookups stay constant-time in a network of any size).
    bus_index: NameIndex,
    generator_index: NameIndex,
}

/// The position of each name in a list, built on the first lookup in that list and rebuilt
/// when handed another list (another address or length). A position found is checked against
/// the list, and a name not found is looked for in the list itself, so a stale index can
/// only cost time, never give a wrong answer.
#[derive(Default)]
struct NameIndex {
    of: (usize, usize),
    at: FxHashMap<String, usize>,
}

impl NameIndex {
    /// The first position of `name` in `list`.
    fn position<T>(&mut self, list: &[T], name_of: impl Fn(&T) -> &str, name: &str) -> Option<usize> {
        let of = (list.as_ptr() as usize, list.len());
        if self.of != of {
            self.at.clear();
            for (i, x) in list.iter().enumerate() {
                self.at.entry(name_of(x).to_string()).or_insert(i);
            }
            self.of = of;
        }
        match self.at.get(name) {
            Some(&i) if list.get(i).is_some_and(|x| name_of(x) == name) => Some(i),
            _ => list.iter().position(|x| name_of(x) == name),
        }
    }
}

/// Name of the case run when a study has none.
pub const BASE_CASE: &str = "base";

impl Lowerer {
    fn err(&mut self, d: Diag) {
        self.diags.push(d);
    }

    fn module(&mut self, module: &Module) -> Ir {
        let mut systems = Vec::new();
        let mut gens = Vec::new();
        let mut studies = Vec::new();
        let mut sweeps = Vec::new();
        let mut tunes = Vec::new();
        let mut net = network::NetworkItems::default();
        for (file, ast) in &module.files {
            let root = *file == module.root;
            for item in &ast.items {
                match item {
                    ast::Item::Use(_) => {}
                    ast::Item::System(s) => systems.push(s),
                    ast::Item::Generator(g) => gens.push(g),
                    ast::Item::Study(s) => studies.push((s, root)),
                    ast::Item::Sweep(s) => sweeps.push((s, root)),
                    ast::Item::Tune(t) => tunes.push((t, root)),
                    ast::Item::Bus(b) => net.buses.push(b),
                    ast::Item::Branch(b) => net.branches.push(b),
                    ast::Item::Attached(a) => net.attached.push(a),
                    ast::Item::Dispatch(d) => net.dispatches.push(d),
                    ast::Item::Relay(r) => net.relays.push(r),
                }
            }
        }
        let system = self.system(&systems);
        let network = self.network(&net, &system);
        let generators = self.generators(&gens, &system, &network.buses);
        self.motor_names_distinct(&network, &generators);
        let dispatches = self.dispatches(&net.dispatches, &generators, &network, &system);
        self.unique_names(studies.iter().map(|(s, _)| &s.name), "study");
        let declared: Vec<&str> = studies.iter().map(|(s, _)| s.name.node.as_str()).collect();
        let grid = std::sync::Arc::new(Grid {
            system: system.clone(),
            network: network.clone(),
            dispatches: dispatches.clone(),
        });
        let ctx = network::Context {
            system: &system,
            network: &network,
            generators: &generators,
            dispatches: &dispatches,
            grid: &grid,
        };
        let studies: Vec<Study> = studies.iter().filter_map(|(s, root)| self.study(s, &ctx, *root)).collect();
        let (sweeps, tunes) = self.searches(&sweeps, &tunes, &studies, &declared);
        Ir { system, generators, network, dispatches, studies, sweeps, tunes }
    }

    fn system(&mut self, decls: &[&ast::SystemDecl]) -> System {
        for extra in decls.iter().skip(1) {
            self.err(
                Diag::error("freqstudy::duplicate_name", "more than one `system` block")
                    .label(extra.span, "second `system` block")
                    .label(decls[0].span, "first one here")
                    .help("a study module has one system; keep one `system` block"),
            );
        }
        let mut system = System { title: String::new(), f0_hz: 50.0, base_mva: 100.0 };
        if let Some(d) = decls.first() {
            system.title = d.title.as_ref().map(|t| t.node.clone()).unwrap_or_default();
            let vals = self.block(&d.params, catalog::SYSTEM_PARAMS, None, "system");
            if let Some(v) = vals[0] {
                system.f0_hz = v.v;
            }
            if let Some(v) = vals[1] {
                system.base_mva = v.v;
            }
        }
        system
    }

    /// Case names: unique, and none the name of a study's table ([`super::RESERVED_CASE_NAMES`]).
    pub(super) fn case_names<'a>(&mut self, names: impl Iterator<Item = &'a ast::Ident> + Clone) {
        self.unique_names(names.clone(), "case");
        for n in names.filter(|n| super::RESERVED_CASE_NAMES.contains(&n.node.as_str())) {
            self.err(
                Diag::error("freqstudy::duplicate_name", format!("a case cannot be called `{}`", n.node))
                    .label(n.span, format!("its trace would be written over `{}.csv`", n.node))
                    .help(format!(
                        "rename the case (e.g. `{}_case`); {} are the names of a study's tables",
                        n.node,
                        super::RESERVED_CASE_NAMES.join(", ")
                    )),
            );
        }
    }

    fn unique_names<'a>(&mut self, names: impl Iterator<Item = &'a ast::Ident>, what: &str) {
        let mut seen: FxHashMap<&str, &ast::Ident> = FxHashMap::default();
        for n in names {
            if let Some(first) = seen.get(n.node.as_str()) {
                self.err(
                    Diag::error("freqstudy::duplicate_name", format!("{what} `{}` is defined twice", n.node))
                        .label(n.span, "defined again here")
                        .label(first.span, "first defined here")
                        .help(format!("rename one of them; {what} names must be unique")),
                );
            } else {
                seen.insert(&n.node, n);
            }
        }
    }

    fn generators(&mut self, decls: &[&ast::GeneratorDecl], system: &System, buses: &[Bus]) -> Vec<Generator> {
        self.unique_names(decls.iter().map(|g| &g.name), "generator");
        let mut out: Vec<Generator> = Vec::new();
        let mut lowered_names = FxHashSet::default();
        for g in decls {
            if lowered_names.contains(g.name.node.as_str()) {
                continue;
            }
            if let Some(lowered) = self.generator(g, system, buses) {
                lowered_names.insert(g.name.node.as_str());
                out.push(lowered);
            }
        }
        out
    }

    fn generator(&mut self, g: &ast::GeneratorDecl, system: &System, buses: &[Bus]) -> Option<Generator> {
        let before = self.error_count();
        let lowered = self.generator_parts(g, system, buses);
        if self.error_count() > before {
            self.broken.push(g.name.node.clone());
        }
        lowered
    }

    fn generator_parts(&mut self, g: &ast::GeneratorDecl, system: &System, buses: &[Bus]) -> Option<Generator> {
        let owner = format!("generator {}", g.name.node);
        let rated = g.params.iter().find(|p| p.name.node == "rating" || p.name.node == "MBASE");
        // q and p limits are on the system base; rs/xs on the rating (bare pu).
        let vals = self.block(&g.params, catalog::GENERATOR_PARAMS, Some(system.base_mva), &owner);
        let rating = self.require(vals[0], "rating", "rated apparent power", g.name.span, &owner, "7.1375 MVA");
        let _ = rated;
        let bus = match &g.bus {
            Some(b) => Some(self.find_bus(b, buses)?),
            None => None,
        };
        let mut blocks: [Option<ModelBlock>; 7] = [None, None, None, None, None, None, None];
        for c in &g.components {
            let slot = match c.kind.node {
                ComponentKind::Machine => 0,
                ComponentKind::Exciter => 1,
                ComponentKind::Governor => 2,
                ComponentKind::Stabiliser => 3,
                ComponentKind::Electrical => 4,
                ComponentKind::Plant => 5,
                ComponentKind::Compensator => 6,
            };
            if blocks[slot].is_some() {
                self.err(
                    Diag::error(
                        "freqstudy::duplicate_name",
                        format!("{} has two {} blocks", g.name.node, c.kind.node.keyword()),
                    )
                    .label(c.span, format!("second {} block", c.kind.node.keyword()))
                    .help(format!("a unit has at most one {}; remove one block", c.kind.node.keyword())),
                );
                continue;
            }
            if let Some((params, formulas)) = self.component(c, rating.map(|r| r.v)) {
                blocks[slot] = Some(ModelBlock { params, formulas, span: c.span });
            }
        }
        let [machine, exciter, governor, stabiliser, electrical, plant, compensator] = blocks;
        let all = [&machine, &exciter, &governor, &stabiliser, &electrical, &plant, &compensator];
        for block in all.into_iter().flatten() {
            self.check_block(block, "");
        }
        if let (Some(c), None) = (&compensator, &exciter) {
            self.err(compensator_without_exciter(&g.name.node, c));
        }
        if let (Some(m), Some(xs)) = (&machine, vals[2]) {
            self.check_source_reactance(m, xs, "");
        }
        let v = |i: usize, default: f64| vals[i].map_or(default, |x| x.v);
        Some(Generator {
            name: g.name.node.clone(),
            rating_mva: rating?.v,
            bus,
            source: (v(1, 0.0), v(2, 0.0)),
            q_limits: (v(4, f64::NEG_INFINITY), v(3, f64::INFINITY)),
            machine,
            exciter,
            governor,
            stabiliser,
            electrical,
            plant,
            compensator,
            span: g.span,
        })
    }

    /// Lowers a component block of an implemented model; reports the others.
    fn component(&mut self, c: &ast::Component, rating: Option<f64>) -> Option<(Params, Vec<Formula>)> {
        let kind = c.kind.node;
        let name = c.model.node.as_str();
        let Some(spec) = catalog::model(kind, name) else {
            self.unknown_model(c);
            return None;
        };
        let owner = format!("{} {}", kind.keyword(), spec.name);
        let Block { values: vals, written, formulas } = self.block_full(&c.params, spec.params, rating, &owner, true);
        let missing: Vec<&str> = spec
            .params
            .iter()
            .zip(&written)
            .filter(|(p, w)| !**w && !spec.is_optional(p.name))
            .map(|(p, _)| p.name)
            .collect();
        if !missing.is_empty() {
            self.err(
                Diag::error("freqstudy::missing_parameter", format!("{owner} is missing {}", missing.join(", ")))
                    .label(c.model.span, format!("needs {}", missing.join(", ")))
                    .help(format!(
                        "every {} parameter is written out (no hidden defaults); see {}",
                        spec.name, spec.doc
                    )),
            );
        }
        // A parameter written with an error has no value: the block cannot be used (the
        // error is reported); an optional parameter not written is simply absent; one set by
        // a function is evaluated per case.
        let by_formula = |i: usize| formulas.iter().any(|f| f.param == i);
        if !missing.is_empty() || (0..vals.len()).any(|i| written[i] && vals[i].is_none() && !by_formula(i)) {
            return None;
        }
        Some((Params { model: spec.name, values: vals }, formulas))
    }

    fn unknown_model(&mut self, c: &ast::Component) {
        let kind = c.kind.node;
        let name = c.model.node.as_str();
        let help = unknown_help(name, catalog::models().map(|m| m.name), implemented_help(kind));
        self.err(
            Diag::error("freqstudy::unknown_name", format!("unknown {} model `{name}`", kind.keyword()))
                .label(c.model.span, "no such model")
                .help(help),
        );
    }

    /// Resolves a parameter block against a table: each written parameter once, with its unit
    /// converted and its range checked. Returns one slot per table entry.
    fn block(
        &mut self,
        params: &[ast::Param],
        specs: &[ParamSpec],
        rating: Option<f64>,
        owner: &str,
    ) -> Vec<Option<Value>> {
        self.block_full(params, specs, rating, owner, false).values
    }

    /// [`Self::block`], also saying which parameters were written (valid or not), so that an
    /// invalid value is not reported a second time as missing.
    fn block_written(
        &mut self,
        params: &[ast::Param],
        specs: &[ParamSpec],
        rating: Option<f64>,
        owner: &str,
    ) -> (Vec<Option<Value>>, Vec<bool>) {
        let b = self.block_full(params, specs, rating, owner, false);
        (b.values, b.written)
    }

    /// Resolves a parameter block against a table: each written parameter once, its unit
    /// converted and its range checked, or, where `formulas` is allowed, kept as a built-in
    /// function call to evaluate per case.
    fn block_full(
        &mut self,
        params: &[ast::Param],
        specs: &[ParamSpec],
        rating: Option<f64>,
        owner: &str,
        formulas: bool,
    ) -> Block {
        let mut b = Block { values: vec![None; specs.len()], written: vec![false; specs.len()], formulas: Vec::new() };
        let mut first: Vec<Option<&ast::Param>> = vec![None; specs.len()];
        for p in params {
            let Some(i) = specs.iter().position(|s| s.is_called(&p.name.node)) else {
                // A misspelt parameter is not also reported as missing.
                if let Some(meant) = self.unknown_param(p, specs, owner) {
                    b.written[meant] = true;
                }
                continue;
            };
            if let Some(f) = first[i] {
                self.err(
                    Diag::error("freqstudy::duplicate_name", format!("{} is set twice in {owner}", specs[i].name))
                        .label(p.name.span, "set again here")
                        .label(f.name.span, "first set here")
                        .help("keep one of the two lines"),
                );
                continue;
            }
            first[i] = Some(p);
            b.written[i] = true;
            match &p.value {
                ast::ParamValue::Number(q) => b.values[i] = self.value(q, &specs[i], rating, owner),
                ast::ParamValue::Call(c) if formulas => b.formulas.extend(self.formula(c, i, specs, rating)),
                ast::ParamValue::Call(c) => self.err(
                    Diag::error("freqstudy::not_available", format!("functions cannot set parameters of {owner}"))
                        .label(c.span, "a function call")
                        .help("built-in functions set governor parameters; write a number here"),
                ),
            }
        }
        b
    }

    /// Checks a built-in call that sets parameter `param` of a governor with parameter table
    /// `specs`: the function exists, its arguments have the right number and kind.
    fn formula(&mut self, c: &ast::Call, param: usize, specs: &[ParamSpec], rating: Option<f64>) -> Option<Formula> {
        let Some(sig) = builtins::lookup(&c.function.node) else {
            let help = unknown_help(
                &c.function.node,
                builtins::BUILTINS.iter().map(|b| b.name),
                format!("built-in functions: {}", builtin_list()),
            );
            self.err(
                Diag::error("freqstudy::unknown_name", format!("unknown function `{}`", c.function.node))
                    .label(c.function.span, "no such function")
                    .help(help),
            );
            return None;
        };
        let target = &specs[param];
        if sig.result != target.dim {
            self.err(
                Diag::error(
                    "freqstudy::wrong_unit",
                    format!("`{}` gives {}, but {} is {}", sig.name, sig.result.noun(), target.name, target.dim.noun()),
                )
                .label(c.span, sig.doc)
                .help("`kundur_tr` sets a reset time (Tr), `kundur_rt` a temporary droop (r)"),
            );
            return None;
        }
        if c.args.len() != sig.args.len() {
            let names: Vec<&str> = sig.args.iter().map(|(n, _)| *n).collect();
            self.err(
                Diag::error(
                    "freqstudy::wrong_arguments",
                    format!("`{}` takes {} argument(s), not {}", sig.name, sig.args.len(), c.args.len()),
                )
                .label(c.span, format!("{}({})", sig.name, names.join(", ")))
                .help(sig.doc),
            );
            return None;
        }
        let mut args = Vec::new();
        for (a, &(arg_name, dim)) in c.args.iter().zip(sig.args) {
            let arg = match a {
                ast::CallArg::Number(q) => {
                    let spec = ParamSpec { name: arg_name, aliases: &[], dim, bound: Bound::Any, meaning: "argument" };
                    FormulaArg::Value(self.value(q, &spec, rating, sig.name)?.v)
                }
                ast::CallArg::Name(n) => FormulaArg::Param(self.formula_arg(n, dim, specs, sig.name)?),
            };
            args.push(arg);
        }
        Some(Formula { param, builtin: sig.builtin, args, span: c.span })
    }

    /// Resolves a parameter name used as a function argument (a governor parameter, or `TM`,
    /// `H`, `KD`, `load` of the unit) and checks its kind. Returns the canonical name.
    fn formula_arg(&mut self, n: &ast::Ident, dim: Dim, specs: &[ParamSpec], function: &str) -> Option<String> {
        let found = specs.iter().chain(catalog::ISOLATED_PARAMS).find(|s| s.is_called(&n.node));
        let Some(spec) = found else {
            let all = specs.iter().chain(catalog::ISOLATED_PARAMS);
            let names = all.clone().map(|s| s.name).chain(all.flat_map(|s| s.aliases.iter().copied()));
            let help =
                unknown_help(&n.node, names, "arguments name a governor parameter or TM, H, KD, load of the unit");
            self.err(
                Diag::error("freqstudy::unknown_name", format!("`{}` is not a parameter of this unit", n.node))
                    .label(n.span, "unknown parameter")
                    .help(help),
            );
            return None;
        };
        if spec.dim != dim {
            self.err(
                Diag::error(
                    "freqstudy::wrong_unit",
                    format!("`{function}` needs {} here, but {} is {}", dim.noun(), spec.name, spec.dim.noun()),
                )
                .label(n.span, spec.meaning)
                .help(format!("pass {} (for example the water time constant Tw, or TM)", dim.noun())),
            );
            return None;
        }
        Some(spec.name.to_string())
    }

    /// Evaluates the unit's governor formulas with the case's values, checks the results'
    /// ranges, and stores them as ordinary parameter values. False when one is out of range.
    fn evaluate_formulas(&mut self, unit: &mut IsolatedUnit, case: &str) -> bool {
        let (tm, kd, load) = (unit.tm.v, unit.kd.v, unit.load.v);
        let Some(gov) = &mut unit.generator.governor else { return true };
        let specs = catalog::model_params(gov.params.model).unwrap_or(&[]);
        let formulas = std::mem::take(&mut gov.formulas);
        let mut ok = true;
        for f in &formulas {
            let args: Vec<f64> = f
                .args
                .iter()
                .map(|a| match a {
                    FormulaArg::Value(v) => *v,
                    FormulaArg::Param(name) => match name.as_str() {
                        "TM" => tm,
                        "H" => tm / 2.0,
                        "KD" => kd,
                        "load" => load,
                        other => gov.params.get(other).map_or(f64::NAN, |v| v.v),
                    },
                })
                .collect();
            let v = f.builtin.eval(&args);
            let spec = &specs[f.param];
            if !spec.bound.admits(v) {
                let why = if args.iter().any(|a| a.is_nan()) {
                    "an argument is itself set by a function; give it a number".to_string()
                } else {
                    format!("{} is the {}; adjust the arguments or write a number", spec.name, spec.meaning)
                };
                self.err(
                    Diag::error("freqstudy::out_of_range", format!("{} in case `{case}`", must_be(spec)))
                        .label(f.span, format!("gives {v:.4}"))
                        .help(why),
                );
                ok = false;
                continue;
            }
            gov.params.values[f.param] = Some(Value { v, span: f.span });
        }
        ok
    }

    fn value(&mut self, q: &ast::Quantity, spec: &ParamSpec, rating: Option<f64>, owner: &str) -> Option<Value> {
        let v = match units::convert(q, spec.dim, rating, spec.name) {
            Ok(v) => v,
            Err(d) => {
                self.err(d);
                return None;
            }
        };
        if !spec.bound.admits(v) {
            self.err(out_of_range(q, spec, owner));
            return None;
        }
        Some(Value { v, span: q.span })
    }

    /// Reports an unknown parameter; returns the index of the parameter it probably meant.
    fn unknown_param(&mut self, p: &ast::Param, specs: &[ParamSpec], owner: &str) -> Option<usize> {
        let names = specs.iter().map(|s| s.name).chain(specs.iter().flat_map(|s| s.aliases.iter().copied()));
        let list = specs.iter().map(|s| s.name).collect::<Vec<_>>().join(", ");
        let (meant, help) = suggest(&p.name.node, names, format!("{owner} takes {list}"));
        self.err(
            Diag::error("freqstudy::unknown_parameter", format!("{owner} has no parameter `{}`", p.name.node))
                .label(p.name.span, "unknown parameter")
                .help(help),
        );
        meant.and_then(|m| specs.iter().position(|s| s.is_called(m)))
    }

    fn require(
        &mut self,
        v: Option<Value>,
        name: &str,
        meaning: &str,
        at: Span,
        owner: &str,
        example: &str,
    ) -> Option<Value> {
        if v.is_none() && !self.reported_at(at) {
            self.err(
                Diag::error("freqstudy::missing_parameter", format!("{owner} is missing {name}"))
                    .label(at, format!("needs {name} ({meaning})"))
                    .help(format!("add `{name} {example}`")),
            );
        }
        v
    }

    /// True when a diagnostic already points inside `span`'s block (avoids a missing-value
    /// error on top of the error that made the value unusable).
    fn reported_at(&self, span: Span) -> bool {
        self.diags.iter().any(|d| d.labels.first().is_some_and(|l| l.span == span))
    }

    /// The machines with a subtransient reactance (GENROU, GENSAL and the others whose
    /// declaration names a `source_reactance`) inject through `X''d`; PSS/E requires ZSORCE's
    /// reactance to equal it (the importer adjusts it with a warning).
    fn check_source_reactance(&mut self, m: &ModelBlock, xs: Value, at: &str) {
        let Some(x2) = source_x2(m) else { return };
        if !source_reactance_ok(m, xs.v) {
            self.err(
                Diag::error(
                    "freqstudy::conflicting_parameters",
                    format!("xs must equal Xd'' of {}{at}", m.params.model),
                )
                .label(xs.span, format!("xs = {}", xs.v))
                .label(x2.span, format!("Xd'' = {}", x2.v))
                .help(format!(
                    "write `xs {} pu` (PSS/E's ZSORCE equals X''d for a machine with a subtransient reactance)",
                    x2.v
                )),
            );
        }
    }

    /// The machine of generator `g`, which a case or a sweep point changed from `base`'s,
    /// checked against the source reactance when the declaration was (it is when it writes
    /// `xs`; one that leaves `xs` out does not match X''d and is not checked).
    fn recheck_source_reactance(&mut self, g: &Generator, base: &Generator, at: &str) {
        let (Some(m), Some(b)) = (&g.machine, &base.machine) else { return };
        if m != b && source_reactance_ok(b, base.source.1) {
            self.check_source_reactance(m, Value { v: g.source.1, span: g.span }, at);
        }
    }

    /// Cross-parameter checks of a model block. `in_case` says where the values
    /// checked come from, for the message (` in case `c``, ` at point … of sweep `s``; empty
    /// for the declaration).
    fn check_block(&mut self, g: &ModelBlock, in_case: &str) {
        let p = &g.params;
        let Some(spec) = catalog::model_spec(p.model) else { return };
        for lim in spec.limits {
            let (lo, hi) = (lim.lo, lim.hi);
            let (Some(l), Some(h)) = (p.get(lo), p.get(hi)) else { continue };
            if lim.out_of_order(l.v, h.v) {
                self.err(
                    Diag::error("freqstudy::out_of_range", format!("{lo} must be below {hi}{in_case}"))
                        .label(l.span, format!("{lo} = {}", l.v))
                        .label(h.span, format!("{hi} = {}", h.v))
                        .help(format!("the {} limits need {lo} < {hi}", spec.name.to_uppercase())),
                );
            }
        }
        if let Some(one) = spec.one_of {
            let [a, b] = one.params;
            let d = match (p.get(a), p.get(b)) {
                (Some(va), Some(vb)) => Diag::error(
                    "freqstudy::conflicting_parameters",
                    format!("{} takes {a} or {b}, not both{in_case}", spec.name),
                )
                .label(va.span, format!("{a}: {}", one.selects[0]))
                .label(vb.span, format!("{b}: {}", one.selects[1])),
                (None, None) => {
                    Diag::error("freqstudy::missing_parameter", format!("{} needs {a} or {b}{in_case}", spec.name))
                        .label(g.span, format!("no {a} and no {b}"))
                }
                _ => return,
            };
            self.err(d.help(one.help));
        }
    }

    fn study(&mut self, s: &ast::StudyDecl, ctx: &network::Context, in_root: bool) -> Option<Study> {
        // A module with buses makes a network study even when its dispatch failed to lower
        // (its own error is reported; no cascade of isolated-unit errors).
        let isolated = s.stmts.iter().any(|st| matches!(st, ast::StudyStmt::Isolated(_)));
        let dispatch = s.stmts.iter().any(|st| matches!(st, ast::StudyStmt::Dispatch(_)));
        if dispatch || (!isolated && (!ctx.dispatches.is_empty() || !ctx.grid.network.buses.is_empty())) {
            return self.network_study(s, ctx, in_root);
        }
        self.isolated_study(s, ctx.generators, ctx.system.f0_hz, in_root)
    }

    fn isolated_study(&mut self, s: &ast::StudyDecl, gens: &[Generator], f0_hz: f64, in_root: bool) -> Option<Study> {
        let mut isolated = Vec::new();
        let mut simulate = Vec::new();
        let mut checks = expect::Checks::default();
        let mut events = Vec::new();
        let mut records = Vec::new();
        let mut cases = Vec::new();
        let mut plots = Vec::new();
        for st in &s.stmts {
            match st {
                ast::StudyStmt::Isolated(i) => isolated.push(i),
                ast::StudyStmt::Simulate(d) => simulate.push(d),
                ast::StudyStmt::Expect(_) | ast::StudyStmt::Tolerance { .. } => {
                    checks.take(st);
                }
                ast::StudyStmt::Event(e) => events.push(e),
                ast::StudyStmt::Record(r) => records.push(r),
                ast::StudyStmt::Case(c) => cases.push(c),
                ast::StudyStmt::Plot(p) => plots.push(&**p),
                ast::StudyStmt::Contingencies(c) => self.err(network_only(c.span, "`contingencies`")),
                ast::StudyStmt::Dispatch(_) => {}
                ast::StudyStmt::Off(off) => self.err(isolated_switch(off)),
                ast::StudyStmt::Conventions { span, .. } => self.err(
                    Diag::error("freqstudy::conflicting_parameters", "an isolated unit has one set of conventions")
                        .label(*span, "in an isolated-unit study")
                        .help("`conventions` selects machine and exciter variants of a network study; remove it"),
                ),
                ast::StudyStmt::Loads { span, .. } => self.err(
                    Diag::error(
                        "freqstudy::conflicting_parameters",
                        "an isolated unit has no network loads to convert",
                    )
                    .label(*span, "in an isolated-unit study")
                    .help("the isolated unit's load is `load` in `isolated unit NAME { … }`; remove this statement"),
                ),
            }
        }
        let unit = self
            .one(&isolated, s, "isolated unit", "isolated unit CHRF_G1 { TM 2.87 s  KD 1  load 0.7 pu }")
            .and_then(|i| self.isolated(i, gens, f0_hz));
        let (end, step) =
            self.one(&simulate, s, "simulate", "simulate 40 s step 10 ms").map_or((None, None), |d| self.simulate(d));
        // Without a unit nothing else can be resolved; without valid timing the rest is still
        // checked (events against no end time), so that one pass reports every error.
        let (unit, unit_ok) = unit?;
        let end_known = end;
        let end = end.unwrap_or(f64::INFINITY);
        let base_events: Vec<Event> = events.iter().filter_map(|e| self.event(e, &unit, end)).collect();
        let channels = self.records(&records, s, &unit);
        self.case_names(cases.iter().map(|c| &c.name));
        let cases = self.cases(&cases, s, &unit, &base_events, gens, end);
        let plots = self.plots(&plots, &channels, &cases, end);
        let (end, step) = (end_known?, step?);
        if !unit_ok {
            return None;
        }
        let study = self.with_checks(Study::lowered(s, in_root, (end, step), (channels, cases, plots)), &checks);
        self.trace_memory(&study);
        Some(study)
    }

    /// Refuses a study whose run would hold more trace memory than the limits allow: every
    /// case's trace (a time and a value per recorded channel, 8 bytes each, a row a step) is
    /// kept until the outputs are written, a plotted case's once more as its plots draw it,
    /// and one case's CSV text at a time (at most 24 bytes a number).
    pub(super) fn trace_memory(&mut self, study: &Study) {
        let rows = study.end / study.step + 1.0;
        let row_bytes = 8.0 * (study.channels.len() as f64 + 1.0);
        let plotted = |c: usize| study.plots.iter().any(|p| p.cases.contains(&c));
        let copies: f64 = (0..study.cases.len()).map(|c| if plotted(c) { 2.0 } else { 1.0 }).sum();
        let bytes = rows * row_bytes * (copies + 3.0);
        if bytes <= self.limits.trace_bytes {
            return;
        }
        self.err(
            Diag::error(
                "freqstudy::too_large",
                format!("the traces of study `{}` would take {:.1} GB", study.name, bytes / 1e9),
            )
            .label(
                study.span,
                format!(
                    "{} case{} × {rows:.0} steps × {} channels",
                    study.cases.len(),
                    if study.cases.len() == 1 { "" } else { "s" },
                    study.channels.len()
                ),
            )
            .help(format!(
                "at most {:.2} GB of traces per study run; record fewer channels, lengthen the step, shorten the run or split the cases over studies{}",
                self.limits.trace_bytes / 1e9,
                self.limits.trace_way_out()
            )),
        );
    }

    fn one<'a, T: HasSpan>(&mut self, items: &[&'a T], s: &ast::StudyDecl, what: &str, example: &str) -> Option<&'a T> {
        if items.is_empty() {
            self.err(
                Diag::error(
                    "freqstudy::missing_statement",
                    format!("study `{}` has no `{what}` statement", s.name.node),
                )
                .label(s.name.span, format!("needs `{what}`"))
                .help(format!("add a line such as `{example}`")),
            );
            return None;
        }
        for extra in items.iter().skip(1) {
            self.err(
                Diag::error("freqstudy::duplicate_name", format!("study `{}` has more than one `{what}`", s.name.node))
                    .label(extra.span(), "second one here")
                    .label(items[0].span(), "first one here")
                    .help("keep one; differences between runs belong in `case` blocks"),
            );
        }
        Some(items[0])
    }

    fn find_generator<'g>(&mut self, name: &ast::Ident, gens: &'g [Generator]) -> Option<&'g Generator> {
        self.find_generator_index(name, gens).map(|i| &gens[i])
    }

    /// The position of a generator by name, or an `unknown_name` diagnostic.
    fn find_generator_index(&mut self, name: &ast::Ident, gens: &[Generator]) -> Option<usize> {
        if let Some(i) = self.generator_position(gens, &name.node) {
            return Some(i);
        }
        if self.broken.contains(&name.node) {
            return None; // declared, but its own errors kept it out
        }
        let names = gens.iter().map(|g| g.name.as_str());
        let accepted = if gens.is_empty() {
            "no generator is declared; add `generator NAME { … }`".to_string()
        } else {
            format!("declared generators: {}", names_list(names.clone()))
        };
        let help = unknown_help(&name.node, names, accepted);
        self.err(
            Diag::error("freqstudy::unknown_name", format!("unknown generator `{}`", name.node))
                .label(name.span, "not declared")
                .help(help),
        );
        None
    }

    /// The position of a generator by name, without a diagnostic.
    fn generator_position(&mut self, gens: &[Generator], name: &str) -> Option<usize> {
        self.generator_index.position(gens, |g| g.name.as_str(), name)
    }

    /// The unit, and whether all its parameters are valid. A unit whose generator exists but
    /// whose parameters are wrong still comes back (invalid values as NaN), so that the rest
    /// of the study can be checked in the same pass.
    fn isolated(&mut self, i: &ast::IsolatedDecl, gens: &[Generator], f0_hz: f64) -> Option<(IsolatedUnit, bool)> {
        let generator = self.find_generator(&i.unit, gens)?.clone();
        let owner = format!("isolated unit {}", generator.name);
        let (vals, written) =
            self.block_written(&i.params, catalog::ISOLATED_PARAMS, Some(generator.rating_mva), &owner);
        let tm = if written[0] || written[1] {
            if vals[0].is_some() || vals[1].is_some() { self.inertia(vals[0], vals[1], i, &owner) } else { None }
        } else {
            self.inertia(None, None, i, &owner)
        };
        let kd =
            if written[2] { vals[2] } else { self.require(None, "KD", "load damping", i.unit.span, &owner, "1 pu") };
        let load = if written[3] {
            vals[3]
        } else {
            self.require(None, "load", "initial load", i.unit.span, &owner, "0.7 pu")
        };
        let ok = tm.is_some() && kd.is_some() && load.is_some();
        let nan = Value { v: f64::NAN, span: i.span };
        let unit = IsolatedUnit {
            generator,
            tm: tm.unwrap_or(nan),
            kd: kd.unwrap_or(nan),
            load: load.unwrap_or(nan),
            f0_hz,
            span: i.span,
        };
        Some((unit, ok))
    }

    /// TM, or H (TM = 2H); exactly one of the two.
    fn inertia(&mut self, tm: Option<Value>, h: Option<Value>, i: &ast::IsolatedDecl, owner: &str) -> Option<Value> {
        match (tm, h) {
            (Some(t), Some(h)) => {
                self.err(
                    Diag::error("freqstudy::conflicting_parameters", format!("{owner} sets both TM and H"))
                        .label(t.span, "TM here")
                        .label(h.span, "H here")
                        .help("TM = 2H; write one of them"),
                );
                None
            }
            (Some(t), None) => Some(t),
            (None, Some(h)) => Some(Value { v: 2.0 * h.v, span: h.span }),
            (None, None) => self.require(None, "TM", "mechanical starting time, or H", i.unit.span, owner, "2.87 s"),
        }
    }

    /// The end time and the step. The end time comes back alone when only the step is wrong,
    /// so that events can still be checked against it.
    fn simulate(&mut self, d: &ast::SimulateDecl) -> (Option<f64>, Option<f64>) {
        let end = self.time(&d.end, "the end time", Bound::Positive);
        let step = self.time(&d.step, "the step", Bound::Positive);
        let (Some(end), Some(step)) = (end, step) else { return (end, None) };
        if step > end {
            self.err(
                Diag::error("freqstudy::out_of_range", "the step is longer than the run")
                    .label(d.step.span, format!("step {step} s"))
                    .label(d.end.span, format!("run {end} s"))
                    .help("the step is typically 5 or 10 ms"),
            );
            return (Some(end), None);
        }
        let n = end / step;
        if n > self.limits.steps {
            self.err(
                Diag::error("freqstudy::too_large", format!("the run would take {n:.0} steps"))
                    .label(d.span, "too many steps")
                    .help(format!(
                        "at most {:.0} steps per run; lengthen the step or shorten the run{}",
                        self.limits.steps,
                        self.limits.way_out()
                    )),
            );
            return (Some(end), None);
        }
        (Some(end), Some(step))
    }

    fn time(&mut self, q: &ast::Quantity, what: &str, bound: Bound) -> Option<f64> {
        let v = match units::convert(q, Dim::Time, None, what) {
            Ok(v) => v,
            Err(d) => {
                self.err(d);
                return None;
            }
        };
        if !bound.admits(v) {
            self.err(
                Diag::error("freqstudy::out_of_range", format!("{what} must be {} s", bound.describe()))
                    .label(q.span, format!("{v} s"))
                    .help(format!(
                        "write {what} as a {} time in s or ms",
                        if bound == Bound::Positive { "positive" } else { "non-negative" }
                    )),
            );
            return None;
        }
        Some(v)
    }

    fn event(&mut self, e: &ast::EventDecl, unit: &IsolatedUnit, end: f64) -> Option<Event> {
        let t = self.time(&e.at, "the event time", Bound::NonNegative);
        let action = match &e.action {
            ast::Action::LoadStep { load: Some(l), .. } => {
                self.err(network_only(l.span, "a load step of a named load"));
                None
            }
            ast::Action::Fault { bus, .. } | ast::Action::ClearFault { bus } => {
                self.err(network_only(bus.span, "a fault"));
                None
            }
            ast::Action::Trip { name, .. } => {
                self.err(network_only(name.span, "a trip"));
                None
            }
            ast::Action::LoadStep { load: None, delta } => {
                let spec = ParamSpec { name: "the load step", bound: Bound::Any, ..catalog::ISOLATED_PARAMS[3] };
                self.value(delta, &spec, Some(unit.generator.rating_mva), "load step")
                    .map(|v| EventAction::LoadStep { load: None, delta: v.v })
            }
            ast::Action::Set { path, value } => self.set_action(path, value, unit),
        };
        self.timed(e, t, action, end)
    }

    /// An event at time `t` (both lowered), refused when it falls after the end of the run.
    pub(super) fn timed(
        &mut self,
        e: &ast::EventDecl,
        t: Option<f64>,
        action: Option<EventAction>,
        end: f64,
    ) -> Option<Event> {
        let t = t?;
        if self.after_end(t, e.at.span, end) {
            return None;
        }
        Some(Event { t, action: action?, span: e.span })
    }

    /// True, with the error reported, when an event time falls after the end of the run.
    pub(super) fn after_end(&mut self, t: f64, at: Span, end: f64) -> bool {
        if t > end {
            self.err(
                Diag::error("freqstudy::event_after_end", format!("event at {t} s is after the end of the run"))
                    .label(at, "after the end")
                    .help(format!("the run ends at {end} s (`simulate`); move the event or lengthen the run")),
            );
        }
        t > end
    }

    fn set_action(&mut self, path: &[ast::Ident], value: &ast::Quantity, unit: &IsolatedUnit) -> Option<EventAction> {
        let gen_name = path.first()?;
        if gen_name.node != unit.generator.name {
            let d =
                Diag::error("freqstudy::unknown_name", format!("`{}` is not the unit of this study", gen_name.node))
                    .label(gen_name.span, "not in this study")
                    .help(unknown_help(
                        &gen_name.node,
                        [unit.generator.name.as_str()],
                        format!("this study's unit is `{}`", unit.generator.name),
                    ));
            self.err(d);
            return None;
        }
        let what = path.get(1);
        let param = path.get(2);
        let whole = path.first().map(|a| a.span.to(path[path.len() - 1].span))?;
        let (Some(what), Some(param), 3) = (what, param, path.len()) else {
            self.err(bad_path(whole, &unit.generator.name));
            return None;
        };
        match what.node.as_str() {
            "governor" => self.set_governor(param, value, &unit.generator),
            "unit" => self.set_unit(param, value, unit),
            _ => {
                let help = unknown_help(
                    &what.node,
                    ["governor", "unit"],
                    format!("paths are `{0}.governor.PARAM` or `{0}.unit.PARAM`", unit.generator.name),
                );
                self.err(
                    Diag::error(
                        "freqstudy::unknown_name",
                        format!("`{}` has no part `{}`", unit.generator.name, what.node),
                    )
                    .label(what.span, "unknown part")
                    .help(help),
                );
                None
            }
        }
    }

    /// `G.governor.PARAM = V`, of the isolated unit or of a network generator.
    pub(super) fn set_governor(
        &mut self,
        param: &ast::Ident,
        value: &ast::Quantity,
        unit: &Generator,
    ) -> Option<EventAction> {
        let Some(gov) = &unit.governor else {
            if self.broken.contains(&unit.name) {
                return None;
            }
            self.err(
                Diag::error("freqstudy::unknown_name", format!("`{}` has no governor", unit.name))
                    .label(param.span, "nothing to set")
                    .help("add a `governor` block to the generator"),
            );
            return None;
        };
        let target = |param: Option<usize>, name: &str| SetTarget::Governor {
            unit: unit.name.clone(),
            param,
            name: name.to_string(),
        };
        if param.node == "nref" {
            let spec = ParamSpec {
                name: "nref",
                aliases: &[],
                dim: Dim::PerUnit,
                bound: Bound::Any,
                meaning: "speed reference",
            };
            let v = self.value(value, &spec, None, "the governor")?;
            return Some(EventAction::Set { target: target(None, "nref"), value: v.v });
        }
        let specs = catalog::model_params(gov.params.model).unwrap_or(&[]);
        let Some(i) = specs.iter().position(|s| s.is_called(&param.node)) else {
            let names = specs.iter().map(|s| s.name).chain(["nref"]);
            let list = names.clone().collect::<Vec<_>>().join(", ");
            let help = unknown_help(&param.node, names, format!("a governor event sets one of {list}"));
            self.err(
                Diag::error(
                    "freqstudy::unknown_parameter",
                    format!("governor {} has no parameter `{}`", gov.params.model, param.node),
                )
                .label(param.span, "unknown parameter")
                .help(help),
            );
            return None;
        };
        let v = self.value(value, &specs[i], Some(unit.rating_mva), "the governor")?;
        self.set_keeps_limits(gov, specs[i].name, v.v, value.span)?;
        Some(EventAction::Set { target: target(Some(i), specs[i].name), value: v.v })
    }

    /// `set G.exciter.PARAM = V` or `set G.exciter.Vref = V` (a network generator's exciter).
    pub(super) fn set_exciter(
        &mut self,
        param: &ast::Ident,
        value: &ast::Quantity,
        unit: &Generator,
    ) -> Option<EventAction> {
        let Some(exc) = &unit.exciter else {
            if self.broken.contains(&unit.name) {
                return None;
            }
            self.err(
                Diag::error("freqstudy::unknown_name", format!("`{}` has no exciter", unit.name))
                    .label(param.span, "nothing to set")
                    .help("add an `exciter` block to the generator"),
            );
            return None;
        };
        let target = |param: Option<usize>, name: &str| SetTarget::Exciter {
            unit: unit.name.clone(),
            param,
            name: name.to_string(),
        };
        if param.node == "Vref" {
            let spec = ParamSpec {
                name: "Vref",
                aliases: &[],
                dim: Dim::PerUnit,
                bound: Bound::Any,
                meaning: "voltage reference",
            };
            let v = self.value(value, &spec, None, "the exciter")?;
            return Some(EventAction::Set { target: target(None, "Vref"), value: v.v });
        }
        let specs = catalog::model_params(exc.params.model).unwrap_or(&[]);
        let Some(i) = specs.iter().position(|s| s.is_called(&param.node)) else {
            let names = specs.iter().map(|s| s.name).chain(["Vref"]);
            let list = names.clone().collect::<Vec<_>>().join(", ");
            let help = unknown_help(&param.node, names, format!("an exciter event sets one of {list}"));
            self.err(
                Diag::error(
                    "freqstudy::unknown_parameter",
                    format!("exciter {} has no parameter `{}`", exc.params.model, param.node),
                )
                .label(param.span, "unknown parameter")
                .help(help),
            );
            return None;
        };
        let v = self.value(value, &specs[i], Some(unit.rating_mva), "the exciter")?;
        self.set_keeps_limits(exc, specs[i].name, v.v, value.span)?;
        Some(EventAction::Set { target: target(Some(i), specs[i].name), value: v.v })
    }

    /// A `set` of a limit must keep the model's ordering with its pair (`Gmin < Gmax`, as the
    /// block is checked: [`Self::check_block`]), against the pair's value in the block.
    fn set_keeps_limits(&mut self, gov: &ModelBlock, name: &str, v: f64, span: Span) -> Option<()> {
        let spec = catalog::model_spec(gov.params.model)?;
        for lim in spec.limits {
            let (lo, hi, other) = match name {
                n if n == lim.lo => (Some(v), gov.params.get(lim.hi).map(|p| p.v), lim.hi),
                n if n == lim.hi => (gov.params.get(lim.lo).map(|p| p.v), Some(v), lim.lo),
                _ => continue,
            };
            let (Some(lo), Some(hi)) = (lo, hi) else { continue };
            if lim.out_of_order(lo, hi) {
                self.err(
                    Diag::error("freqstudy::out_of_range", format!("{} must be below {}", lim.lo, lim.hi))
                        .label(
                            span,
                            format!(
                                "{name} = {v}, with {other} = {} in the block",
                                if other == lim.hi { hi } else { lo }
                            ),
                        )
                        .help(format!(
                            "the {} limits need {} < {}; set a value that keeps them apart",
                            spec.name.to_uppercase(),
                            lim.lo,
                            lim.hi
                        )),
                );
                return None;
            }
        }
        Some(())
    }

    fn set_unit(&mut self, param: &ast::Ident, value: &ast::Quantity, unit: &IsolatedUnit) -> Option<EventAction> {
        let which = match param.node.as_str() {
            "TM" | "Tm" => Some((UnitParam::Tm, 0)),
            "KD" | "Kd" => Some((UnitParam::Kd, 2)),
            "load" => Some((UnitParam::Load, 3)),
            _ => None,
        };
        let Some((p, i)) = which else {
            let help = unknown_help(&param.node, ["TM", "KD", "load"], "the unit has TM, KD and load");
            self.err(
                Diag::error(
                    "freqstudy::unknown_parameter",
                    format!("the isolated unit has no settable `{}`", param.node),
                )
                .label(param.span, "unknown parameter")
                .help(help),
            );
            return None;
        };
        let v = self.value(value, &catalog::ISOLATED_PARAMS[i], Some(unit.generator.rating_mva), "the unit")?;
        Some(EventAction::Set { target: SetTarget::Unit { unit: unit.generator.name.clone(), param: p }, value: v.v })
    }

    fn records(&mut self, records: &[&ast::RecordDecl], s: &ast::StudyDecl, unit: &IsolatedUnit) -> Vec<Channel> {
        if records.is_empty() {
            self.err(
                Diag::error("freqstudy::missing_statement", format!("study `{}` records nothing", s.name.node))
                    .label(s.name.span, "no `record` statement")
                    .help(format!("add `record speed({0}) pm({0})`", unit.generator.name)),
            );
        }
        let mut out: Vec<(Channel, Span)> = Vec::new();
        for c in records.iter().flat_map(|r| &r.channels) {
            for ch in self.channel(c, unit) {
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

    /// Expands one written channel (its target may be a pattern) against the study's devices.
    fn channel(&mut self, c: &ast::ChannelRef, unit: &IsolatedUnit) -> Vec<Channel> {
        let Some(kind) = self.channel_kind(&c.kind) else { return Vec::new() };
        let model = unit.generator.governor.as_ref().map(|g| g.params.model);
        let offers = |channel: &str| model.and_then(catalog::model_spec).is_some_and(|m| m.channel(channel).is_some());
        let available = match kind {
            ChannelKind::Speed | ChannelKind::Pm => true,
            ChannelKind::Gate => offers("gate"),
            ChannelKind::Flow => offers("flow"),
            _ => false,
        };
        if !available && !self.broken.contains(&unit.generator.name) {
            let has = model.map_or_else(|| "has no governor".to_string(), |m| format!("has a {m} governor"));
            let with = |channel: &str| {
                catalog::models()
                    .filter(|m| m.channel(channel).is_some())
                    .map(|m| m.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            self.err(
                Diag::error("freqstudy::not_available", format!("`{}` is not available for this unit", c.kind.node))
                    .label(c.span, format!("{} {has}", unit.generator.name))
                    .help(format!(
                        "gate needs a hydro governor ({}), flow {}; record speed or pm",
                        with("gate"),
                        with("flow")
                    )),
            );
            return Vec::new();
        }
        let devices = [unit.generator.name.as_str()];
        let matched: Vec<&str> = devices.iter().copied().filter(|d| glob_match(&c.target.node, d)).collect();
        if matched.is_empty() {
            let help = unknown_help(&c.target.node, devices, format!("this study's unit is `{}`", unit.generator.name));
            self.err(
                Diag::error("freqstudy::unknown_name", format!("no device of this study matches `{}`", c.target.node))
                    .label(c.target.span, "matches nothing")
                    .help(help),
            );
        }
        matched
            .into_iter()
            .map(|d| Channel { name: format!("{}({d})", kind.keyword()), kind, device: d.to_string() })
            .collect()
    }

    fn channel_kind(&mut self, k: &ast::Ident) -> Option<ChannelKind> {
        if let Some(kind) = ChannelKind::ISOLATED.iter().find(|c| c.keyword() == k.node) {
            return Some(*kind);
        }
        let network = ["frequency", "voltage", "angle", "pe", "qe", "efd", "shed"];
        if network.contains(&k.node.as_str()) {
            self.err(
                Diag::error("freqstudy::not_implemented", format!("channel `{}` needs a network", k.node))
                    .label(k.span, "not available for an isolated unit")
                    .help("an isolated-unit study has no buses; record speed, pm, gate or flow"),
            );
            return None;
        }
        let names = ChannelKind::ISOLATED.iter().map(|c| c.keyword());
        let help = unknown_help(&k.node, names, "channels are speed, pm, gate, flow");
        self.err(
            Diag::error("freqstudy::unknown_name", format!("unknown channel `{}`", k.node))
                .label(k.span, "no such channel")
                .help(help),
        );
        None
    }

    fn cases(
        &mut self,
        decls: &[&ast::CaseDecl],
        s: &ast::StudyDecl,
        unit: &IsolatedUnit,
        base_events: &[Event],
        gens: &[Generator],
        end: f64,
    ) -> Vec<Case> {
        if decls.is_empty() {
            let mut unit = unit.clone();
            if !self.evaluate_formulas(&mut unit, BASE_CASE) {
                return Vec::new();
            }
            return vec![Case {
                name: BASE_CASE.into(),
                label: BASE_CASE.into(),
                style: super::style::CaseStyle::default(),
                config: Config::Isolated(Box::new(unit)),
                events: sorted(base_events.to_vec()),
                span: s.span,
            }];
        }
        let mut seen = Vec::new();
        let mut out = Vec::new();
        for c in decls {
            if seen.contains(&c.name.node) {
                continue;
            }
            seen.push(c.name.node.clone());
            if let Some(case) = self.case(c, unit, base_events, gens, end) {
                out.push(case);
            }
        }
        out
    }

    /// A case's `colour` and `dashed`; the default style, and a diagnostic, for a bad colour.
    pub(super) fn case_style(&mut self, c: &ast::CaseDecl) -> super::style::CaseStyle {
        super::style::case_style(c).unwrap_or_else(|d| {
            self.err(d);
            super::style::CaseStyle::default()
        })
    }

    fn case(
        &mut self,
        c: &ast::CaseDecl,
        base: &IsolatedUnit,
        base_events: &[Event],
        gens: &[Generator],
        end: f64,
    ) -> Option<Case> {
        let mut unit = base.clone();
        let mut events = base_events.to_vec();
        let errors_before = self.error_count();
        let style = self.case_style(c);
        for st in &c.stmts {
            match st {
                ast::CaseStmt::Governor { component, pattern, params, .. } => {
                    if component.node == "governor" {
                        self.override_governor(&mut unit, pattern, params, gens);
                    } else {
                        self.err(
                            Diag::error(
                                "freqstudy::conflicting_parameters",
                                format!("an isolated unit has no {}", component.node),
                            )
                            .label(component.span, "only its governor can be overridden")
                            .help("override the governor, or the unit with `isolated unit NAME { … }`"),
                        );
                    }
                }
                ast::CaseStmt::Isolated(i) => self.override_unit(&mut unit, i),
                ast::CaseStmt::Off(off) => self.err(isolated_switch(off)),
                ast::CaseStmt::Event(e) => events.extend(self.event(e, &unit, end)),
            }
        }
        self.evaluate_formulas(&mut unit, &c.name.node);
        if let (Some(g), Some(b)) = (&unit.generator.governor, &base.generator.governor)
            && g.params != b.params
        {
            self.check_block(g, &format!(" in case `{}`", c.name.node));
        }
        if self.error_count() > errors_before {
            return None;
        }
        Some(Case {
            name: c.name.node.clone(),
            label: c.label.as_ref().map_or_else(|| c.name.node.clone(), |l| l.node.clone()),
            style,
            config: Config::Isolated(Box::new(unit)),
            events: sorted(events),
            span: c.span,
        })
    }

    fn error_count(&self) -> usize {
        self.diags.iter().filter(|d| d.is_error()).count()
    }

    fn override_governor(
        &mut self,
        unit: &mut IsolatedUnit,
        pattern: &Spanned<String>,
        params: &[ast::Param],
        gens: &[Generator],
    ) {
        let matches: Vec<&str> =
            gens.iter().map(|g| g.name.as_str()).filter(|n| glob_match(&pattern.node, n)).collect();
        if !matches.contains(&unit.generator.name.as_str()) {
            let (message, help) = if matches.is_empty() {
                let help = unknown_help(
                    &pattern.node,
                    gens.iter().map(|g| g.name.as_str()),
                    format!("this study's unit is `{}`", unit.generator.name),
                );
                (format!("no generator matches `{}`", pattern.node), help)
            } else {
                (
                    format!("`{}` matches only generators outside this study", pattern.node),
                    format!(
                        "it matches {}; this study's unit is `{}`",
                        names_list(matches.iter().copied()),
                        unit.generator.name
                    ),
                )
            };
            self.err(
                Diag::error("freqstudy::unknown_name", message).label(pattern.span, "overrides nothing").help(help),
            );
            return;
        }
        let rating = unit.generator.rating_mva;
        let name = unit.generator.name.clone();
        let Some(gov) = &mut unit.generator.governor else {
            if self.broken.contains(&name) {
                return;
            }
            self.err(
                Diag::error("freqstudy::unknown_name", format!("`{name}` has no governor to override"))
                    .label(pattern.span, "no governor")
                    .help("add a `governor` block to the generator"),
            );
            return;
        };
        let specs = catalog::model_params(gov.params.model).unwrap_or(&[]);
        let owner = format!("governor {}", gov.params.model);
        let b = self.block_full(params, specs, Some(rating), &owner, true);
        for (i, v) in b.values.into_iter().enumerate() {
            if v.is_some() {
                // A number replaces the base's value or function.
                gov.params.values[i] = v;
                gov.formulas.retain(|f| f.param != i);
            }
        }
        for f in b.formulas {
            gov.formulas.retain(|g| g.param != f.param);
            gov.formulas.push(f);
        }
    }

    fn override_unit(&mut self, unit: &mut IsolatedUnit, i: &ast::IsolatedDecl) {
        if i.unit.node != unit.generator.name {
            self.err(
                Diag::error("freqstudy::unknown_name", format!("`{}` is not the unit of this study", i.unit.node))
                    .label(i.unit.span, "not this study's unit")
                    .help(unknown_help(
                        &i.unit.node,
                        [unit.generator.name.as_str()],
                        format!(
                            "a case overrides the base unit `{}`; the unit itself cannot change",
                            unit.generator.name
                        ),
                    )),
            );
            return;
        }
        let owner = format!("isolated unit {}", unit.generator.name);
        let vals = self.block(&i.params, catalog::ISOLATED_PARAMS, Some(unit.generator.rating_mva), &owner);
        match (vals[0], vals[1]) {
            (Some(_), Some(_)) => {
                self.inertia(vals[0], vals[1], i, &owner);
            }
            (Some(t), None) => unit.tm = t,
            (None, Some(h)) => unit.tm = Value { v: 2.0 * h.v, span: h.span },
            (None, None) => {}
        }
        if let Some(v) = vals[2] {
            unit.kd = v;
        }
        if let Some(v) = vals[3] {
            unit.load = v;
        }
    }

    fn plots(&mut self, decls: &[&ast::PlotDecl], channels: &[Channel], cases: &[Case], end: f64) -> Vec<Plot> {
        self.unique_names(decls.iter().map(|p| &p.name), "plot");
        let mut out: Vec<Plot> = Vec::new();
        for p in decls {
            if out.iter().any(|o| o.name == p.name.node) {
                continue;
            }
            if let Some(plot) = self.plot(p, channels, cases, end) {
                out.push(plot);
            }
        }
        out
    }

    fn plot(&mut self, p: &ast::PlotDecl, channels: &[Channel], cases: &[Case], end: f64) -> Option<Plot> {
        let mut idx = Vec::new();
        for c in &p.channels {
            let kind = c.kind.node.as_str();
            let found: Vec<usize> = channels
                .iter()
                .enumerate()
                .filter(|(_, ch)| ch.kind.keyword() == kind && glob_match(&c.target.node, &ch.device))
                .map(|(i, _)| i)
                .collect();
            if found.is_empty() {
                let written = format!("{kind}({})", c.target.node);
                let help = unknown_help(
                    &written,
                    channels.iter().map(|c| c.name.as_str()),
                    "plots draw recorded channels; add it to `record`",
                );
                self.err(
                    Diag::error("freqstudy::unknown_name", format!("`{written}` is not recorded"))
                        .label(c.span, "not a recorded channel")
                        .help(help),
                );
            }
            idx.extend(found);
        }
        let case_idx = match &p.cases {
            None => (0..cases.len()).collect(),
            Some(names) => names.iter().filter_map(|n| self.find_case(n, cases)).collect(),
        };
        let range = match &p.range {
            None => None,
            Some((a, b)) => {
                let a = self.time(a, "the plot's start", Bound::NonNegative);
                let b = self.time(b, "the plot's end", Bound::Positive);
                match (a, b) {
                    (Some(a), Some(b)) if a < b && b <= end => Some((a, b)),
                    (Some(_), Some(_)) => {
                        self.err(
                            Diag::error("freqstudy::out_of_range", "the plot's time range is empty or past the end")
                                .label(p.span, "here")
                                .help(format!("write `from T0 to T1` with 0 <= T0 < T1 <= {end} s")),
                        );
                        return None;
                    }
                    _ => return None,
                }
            }
        };
        let y_range = match &p.y {
            None => None,
            Some(y) => Some(self.plot_y(y, &idx, channels)?),
        };
        Some(Plot {
            name: p.name.node.clone(),
            title: p.title.node.clone(),
            channels: idx,
            cases: case_idx,
            range,
            y_range,
        })
    }

    /// `y LO to HI`: LO < HI, both finite, in the unit every plotted channel records.
    fn plot_y(
        &mut self,
        (lo, hi): &(ast::Quantity, ast::Quantity),
        idx: &[usize],
        channels: &[Channel],
    ) -> Option<(f64, f64)> {
        let span = lo.span.to(hi.span);
        // Without a channel found, its error is already reported.
        let first = &channels[*idx.first()?];
        let unit = first.kind.unit();
        if let Some(other) = idx.iter().map(|&i| &channels[i]).find(|c| c.kind.unit() != unit) {
            self.err(
                Diag::error(
                    "freqstudy::wrong_unit",
                    format!(
                        "a y range is for channels of one unit: `{}` is in {unit}, `{}` in {}",
                        first.name,
                        other.name,
                        other.kind.unit()
                    ),
                )
                .label(span, "one y axis for two units")
                .help("plot the channels of each unit in a plot of their own, or leave out `y … to …`"),
            );
            return None;
        }
        let (dim, scale) = channel_dim(first.kind);
        let mut bound = |q| units::convert(q, dim, MW_BASE, "the y range").map_err(|d| self.err(d)).ok();
        let (a, b) = (bound(lo), bound(hi));
        let (a, b) = (a? * scale, b? * scale);
        if !(a.is_finite() && b.is_finite() && a < b) {
            self.err(
                Diag::error("freqstudy::out_of_range", "the plot's y range is empty or not finite")
                    .label(span, format!("from {a} {unit} to {b} {unit}"))
                    .help(format!("write `y LO to HI` with LO below HI, in {unit} like the plotted channels")),
            );
            return None;
        }
        Some((a, b))
    }

    fn find_case(&mut self, n: &ast::Ident, cases: &[Case]) -> Option<usize> {
        if let Some(i) = cases.iter().position(|c| c.name == n.node) {
            return Some(i);
        }
        let names = cases.iter().map(|c| c.name.as_str());
        let help = unknown_help(&n.node, names.clone(), format!("cases: {}", names_list(names)));
        self.err(
            Diag::error("freqstudy::unknown_name", format!("unknown case `{}`", n.node))
                .label(n.span, "no such case")
                .help(help),
        );
        None
    }
}

/// A resolved parameter block.
struct Block {
    /// One slot per table entry: the value, when written as a valid number.
    values: Vec<Option<Value>>,
    /// Which entries were written (valid or not, misspellings included).
    written: Vec<bool>,
    /// Entries set by a function.
    formulas: Vec<Formula>,
}

fn builtin_list() -> String {
    builtins::BUILTINS
        .iter()
        .map(|b| format!("{}({})", b.name, b.args.iter().map(|a| a.0).collect::<Vec<_>>().join(", ")))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Study {
    /// A study from its lowered parts, isolated or network; its checks come after
    /// ([`Lowerer::with_checks`]).
    fn lowered(
        s: &ast::StudyDecl,
        in_root: bool,
        (end, step): (f64, f64),
        (channels, cases, plots): (Vec<Channel>, Vec<Case>, Vec<Plot>),
    ) -> Study {
        Study {
            name: s.name.node.clone(),
            end,
            step,
            channels,
            cases,
            plots,
            expects: Vec::new(),
            tolerances: Vec::new(),
            span: s.span,
            in_root,
        }
    }
}

trait HasSpan {
    fn span(&self) -> Span;
}

impl HasSpan for ast::IsolatedDecl {
    fn span(&self) -> Span {
        self.span
    }
}

impl HasSpan for ast::SimulateDecl {
    fn span(&self) -> Span {
        self.span
    }
}

fn sorted(mut events: Vec<Event>) -> Vec<Event> {
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    events
}

fn names_list<'a>(names: impl Iterator<Item = &'a str>) -> String {
    names.map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
}

fn implemented_help(kind: ComponentKind) -> String {
    let have: Vec<&str> = catalog::models().filter(|m| m.kind == catalog::kind(kind)).map(|m| m.name).collect();
    if have.is_empty() {
        format!("no {} model is implemented in this version; the isolated-unit form needs none", kind.keyword())
    } else {
        format!("{} models implemented: {}", kind.keyword(), have.join(", "))
    }
}

/// The X''d a machine's source reactance must equal, for a machine that has one.
fn source_x2(m: &ModelBlock) -> Option<Value> {
    catalog::model_spec(m.params.model).and_then(|s| s.source_reactance).and_then(|x| m.params.get(x))
}

/// True when the machine has no source reactance to match, or `xs` equals it.
fn source_reactance_ok(m: &ModelBlock, xs: f64) -> bool {
    source_x2(m).is_none_or(|x2| (xs - x2.v).abs() <= 1e-9 * x2.v.abs().max(1.0))
}

/// `NAME must be RANGE UNIT` (a switch has no unit).
fn must_be(spec: &ParamSpec) -> String {
    let unit = spec.dim.ir_unit();
    let gap = if unit.is_empty() { "" } else { " " };
    format!("{} must be {}{gap}{unit}", spec.name, spec.bound.describe())
}

fn out_of_range(q: &ast::Quantity, spec: &ParamSpec, owner: &str) -> Diag {
    let why = match spec.bound {
        Bound::Positive if spec.dim == Dim::Time => {
            "; PSS/E's \"0 = bypass\" is not accepted for this model's time constants"
        }
        Bound::Positive => "; the model divides by it",
        _ => "",
    };
    Diag::error("freqstudy::out_of_range", must_be(spec))
        .label(q.span, format!("{} = {}", spec.name, q.text))
        .help(format!("{} is the {} of {owner}{why}", spec.name, spec.meaning))
}

/// `… off` in an isolated-unit study: it has no relays, and its governor is what it studies.
fn isolated_switch(off: &ast::SwitchOff) -> Diag {
    Diag::error("freqstudy::not_available", format!("`{} off` needs a network study", off.what.node))
        .label(off.span, "in an isolated-unit study")
        .help("an isolated unit has no relays, and its governor is what the study is about: compare cases by their governor parameters instead")
}

fn network_only(span: Span, what: &str) -> Diag {
    Diag::error("freqstudy::not_available", format!("{what} needs a network study"))
        .label(span, "in an isolated-unit study")
        .help("an isolated unit has one load and no buses or branches: use `load step ±ΔP` or `set`")
}

fn bad_path(span: Span, unit: &str) -> Diag {
    Diag::error("freqstudy::unknown_name", "a `set` path has three parts")
        .label(span, "not a parameter path")
        .help(format!("write `{unit}.governor.PARAM`, `{unit}.governor.nref` or `{unit}.unit.load`"))
}

/// Whether a name is a pattern for [`glob_match`] (names themselves hold neither `*` nor `?`).
pub fn is_pattern(name: &str) -> bool {
    name.contains(['*', '?'])
}

/// Glob match with `*` (any run) and `?` (one character), in O(pattern × name) steps at worst:
/// the classic two-pointer match that, on a mismatch, goes back to the last `*` and lets it
/// take one more character (a later `*` supersedes the earlier one, so no other backtrack is
/// ever needed).
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    let (mut i, mut j) = (0, 0);
    // The position after the last `*` seen, and where in the name it started matching.
    let mut star: Option<(usize, usize)> = None;
    while j < n.len() {
        match p.get(i) {
            Some('*') => {
                i += 1;
                star = Some((i, j));
            }
            Some(&c) if c == '?' || c == n[j] => {
                i += 1;
                j += 1;
            }
            _ => match star {
                Some((si, sj)) => {
                    i = si;
                    j = sj + 1;
                    star = Some((si, sj + 1));
                }
                None => return false,
            },
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

/// A voltage compensator replaces the voltage an exciter regulates: without an exciter it has
/// nothing to feed.
fn compensator_without_exciter(generator: &str, block: &ModelBlock) -> Diag {
    Diag::error(
        "freqstudy::conflicting_parameters",
        format!("generator `{generator}` has a voltage compensator but no exciter"),
    )
    .label(block.span, "a compensator's output is the voltage the exciter regulates")
    .help("add an exciter to the generator (`exciter sexs { … }`), or remove the compensator")
}

#[cfg(test)]
mod tests {
    use super::glob_match;

    #[test]
    fn globs() {
        assert!(glob_match("CHRF_*", "CHRF_G1"));
        assert!(glob_match("CHRF_G?", "CHRF_G1"));
        assert!(!glob_match("CHRF_G?", "CHRF_G10"));
        assert!(glob_match("*", "X"));
        assert!(!glob_match("CTCL_*", "CHRF_G1"));
        assert!(glob_match("", ""));
        assert!(!glob_match("", "X"));
        assert!(glob_match("**", ""));
        assert!(glob_match("a*b*c", "aXbYc"));
        assert!(!glob_match("a*b*c", "aXbY"));
    }

    /// The exponential definition the matcher replaced: the reference.
    fn naive(p: &[char], n: &[char]) -> bool {
        match (p.first(), n.first()) {
            (None, None) => true,
            (Some('*'), _) => naive(&p[1..], n) || (!n.is_empty() && naive(p, &n[1..])),
            (Some('?'), Some(_)) => naive(&p[1..], &n[1..]),
            (Some(a), Some(b)) if a == b => naive(&p[1..], &n[1..]),
            _ => false,
        }
    }

    proptest::proptest! {
        #[test]
        fn glob_match_agrees_with_the_naive_definition(p in "[ab*?é]{0,8}", n in "[abé]{0,10}") {
            let (pc, nc): (Vec<char>, Vec<char>) = (p.chars().collect(), n.chars().collect());
            proptest::prop_assert_eq!(glob_match(&p, &n), naive(&pc, &nc), "pattern {:?} name {:?}", p, n);
        }
    }

    #[test]
    fn many_stars_against_a_long_name_take_no_time() {
        let name = format!("G{}", "a".repeat(40));
        let t = std::time::Instant::now();
        assert!(!glob_match("G*a*a*a*a*a*a*a*a*a*a*a*a*b", &name));
        assert!(glob_match("G*a*a*a*a*a*a*a*a*a*a*a*a", &name));
        assert!(t.elapsed().as_secs_f64() < 1.0, "{:?}", t.elapsed());
    }
}
