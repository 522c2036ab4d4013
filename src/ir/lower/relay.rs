//! Lowering of load-shedding relays and of the case switches (`shedding off`, `governor G
//! off`, `relay R off`, `motor M off`) (docs/language.md, "Relays" and "Switches").

use super::network::Context;
use super::{Bound, Diag, Dim, Lowerer, Network, NetworkCase, ParamSpec, Span, ast, glob_match, unknown_help};
use crate::ir::{EventAction, Relay, RelaySetting, RelaySignal, RelayStage, SetTarget, System};
use crate::models::pickup::MAX_STAGES;

const BREAKER: ParamSpec = ParamSpec {
    name: "breaker",
    aliases: &[],
    dim: Dim::Time,
    bound: Bound::NonNegative,
    meaning: "breaker time, from pickup to the load being shed",
};
const FILTER: ParamSpec = ParamSpec {
    name: "filter",
    aliases: &[],
    dim: Dim::Time,
    bound: Bound::Positive,
    meaning: "time constant of the washout that measures df/dt",
};
const PICKUP: ParamSpec = ParamSpec {
    name: "the pickup time",
    aliases: &[],
    dim: Dim::Time,
    bound: Bound::NonNegative,
    meaning: "time the condition must hold",
};
const FRACTION: ParamSpec = ParamSpec {
    name: "the fraction shed",
    aliases: &[],
    dim: Dim::PerUnit,
    bound: Bound::Positive,
    meaning: "fraction of the initial load shed by the stage",
};
const FREQUENCY: ParamSpec = ParamSpec {
    name: "the frequency threshold",
    aliases: &[],
    dim: Dim::Frequency,
    bound: Bound::Positive,
    meaning: "frequency below which the stage picks up",
};
const RATE: ParamSpec = ParamSpec {
    name: "the df/dt threshold",
    aliases: &[],
    dim: Dim::FrequencyRate,
    bound: Bound::Any,
    meaning: "rate of change of frequency below which the stage picks up",
};
const KINDS: [&str; 2] = ["underfrequency", "rocof"];

impl Lowerer {
    /// Every relay of the module, with its loads resolved and its settings checked; a load
    /// never loses more than its initial power over all relays.
    pub(super) fn relays(&mut self, decls: &[&ast::RelayDecl], net: &Network, system: &System) -> Vec<Relay> {
        self.unique_names(decls.iter().map(|r| &r.name), "relay");
        let mut out: Vec<Relay> = Vec::new();
        for d in decls {
            if out.iter().any(|r| r.name == d.name.node) {
                continue;
            }
            if let Some(r) = self.relay(d, net, system) {
                self.check_total_shed(&r, &out, net, "");
                out.push(r);
            }
        }
        out
    }

    fn relay(&mut self, d: &ast::RelayDecl, net: &Network, system: &System) -> Option<Relay> {
        let owner = format!("relay {}", d.name.node);
        let bus = self.find_bus(&d.bus, &net.buses);
        let kind = self.relay_kind(&d.kind)?;
        let specs: &[ParamSpec] = if kind == "rocof" { &[BREAKER, FILTER] } else { &[BREAKER] };
        let v = self.block(&d.params, specs, None, &owner);
        // Every setting is checked before giving up, so one pass reports all the errors.
        let breaker = self.require(v[0], "breaker", BREAKER.meaning, d.name.span, &owner, "80 ms");
        let filter = if kind == "rocof" {
            let f = v.get(1).copied().flatten();
            self.require(f, "filter", FILTER.meaning, d.name.span, &owner, "100 ms").map(|f| Some(f.v))
        } else {
            Some(None)
        };
        let signal = match filter {
            Some(Some(filter)) => RelaySignal::Rocof { filter },
            // A df/dt relay without its filter still has its stages checked as df/dt stages.
            None => RelaySignal::Rocof { filter: f64::NAN },
            Some(None) => RelaySignal::UnderFrequency,
        };
        let stages = self.stages(d, signal, system, &owner);
        let loads = self.shed_loads(d, net);
        let (bus, breaker, _, stages, loads) = (bus?, breaker?, filter?, stages?, loads?);
        Some(Relay { name: d.name.node.clone(), signal, bus, loads, breaker: breaker.v, stages, span: d.span })
    }

    fn relay_kind<'a>(&mut self, kind: &'a ast::Ident) -> Option<&'a str> {
        if KINDS.contains(&kind.node.as_str()) {
            return Some(kind.node.as_str());
        }
        let help = unknown_help(
            &kind.node,
            KINDS.iter().copied(),
            "a relay measures `underfrequency` (stages in Hz) or `rocof` (stages in Hz/s)",
        );
        self.err(
            Diag::error("freqstudy::unknown_name", format!("unknown relay kind `{}`", kind.node))
                .label(kind.span, "not a relay kind")
                .help(help),
        );
        None
    }

    fn stages(
        &mut self,
        d: &ast::RelayDecl,
        signal: RelaySignal,
        system: &System,
        owner: &str,
    ) -> Option<Vec<RelayStage>> {
        if d.stages.is_empty() || d.stages.len() > MAX_STAGES {
            self.err(
                Diag::error("freqstudy::out_of_range", format!("{owner} has {} stages", d.stages.len()))
                    .label(d.name.span, format!("needs 1 to {MAX_STAGES} stages"))
                    .help("add `stage 49 Hz for 200 ms shed 10 %` (one line per stage)"),
            );
            return None;
        }
        let stages: Vec<Option<RelayStage>> = d.stages.iter().map(|s| self.stage(s, signal, system, owner)).collect();
        let stages: Vec<RelayStage> = stages.into_iter().collect::<Option<_>>()?;
        let total: f64 = stages.iter().map(|s| s.fraction).sum();
        if total > 1.0 + 1e-9 {
            self.err(
                Diag::error("freqstudy::out_of_range", format!("{owner} sheds {:.0} % of its loads", total * 100.0))
                    .label(d.name.span, "its stages add up to more than the whole load")
                    .help("the fractions are of the initial load: make them add up to at most 100 %"),
            );
            return None;
        }
        Some(stages)
    }

    fn stage(&mut self, s: &ast::StageDecl, signal: RelaySignal, system: &System, owner: &str) -> Option<RelayStage> {
        let rocof = matches!(signal, RelaySignal::Rocof { .. });
        let threshold = self.value(&s.threshold, if rocof { &RATE } else { &FREQUENCY }, None, owner);
        let pickup = self.value(&s.pickup, &PICKUP, None, owner);
        let fraction = self.value(&s.fraction, &FRACTION, None, owner);
        let supervision = match &s.below {
            Some(q) if !rocof => {
                self.err(
                    Diag::error("freqstudy::conflicting_parameters", "`below` supervises a df/dt stage")
                        .label(q.span, "on an under-frequency stage")
                        .help("an under-frequency stage's threshold is already a frequency; remove `below …`"),
                );
                return None;
            }
            Some(q) => Some(self.value(q, &FREQUENCY, None, owner)?.v),
            None => None,
        };
        let (threshold, pickup, fraction) = (threshold?.v, pickup?.v, fraction?.v);
        let f0 = system.f0_hz;
        let bad = |what: String, help: &str| {
            Diag::error("freqstudy::out_of_range", what).label(s.span, "this stage").help(help.to_string())
        };
        if !rocof && threshold >= f0 {
            self.err(bad(
                format!("an under-frequency stage at {threshold} Hz, not below {f0} Hz"),
                "write a threshold below the nominal frequency",
            ));
            return None;
        }
        if rocof && threshold >= 0.0 {
            self.err(bad(
                format!("a df/dt stage at {threshold:+} Hz/s, not a fall"),
                "a df/dt stage picks up when the frequency falls faster than its threshold: write it negative (`-0.5 Hz/s`)",
            ));
            return None;
        }
        if fraction > 1.0 {
            self.err(bad(
                format!("a stage shedding {:.0} % of the load", fraction * 100.0),
                "a stage sheds at most 100 %",
            ));
            return None;
        }
        Some(RelayStage { threshold, pickup, fraction, supervision, span: s.span })
    }

    /// `at T set R.breaker = V` or `R.stageK.threshold|pickup|fraction = V` (stages from 1),
    /// checked as in the relay's declaration.
    pub(super) fn set_relay(
        &mut self,
        r: usize,
        path: &[ast::Ident],
        value: &ast::Quantity,
        ctx: &Context,
    ) -> Option<EventAction> {
        let relay = &ctx.network.relays[r];
        let (setting, spec) = self.relay_setting(relay, path)?;
        let v = self.relay_value(value, relay, setting, spec, ctx.system.f0_hz)?;
        Some(EventAction::Set { target: SetTarget::Relay { relay: r, setting }, value: v })
    }

    /// A value of a relay's setting (a `set` event's, a sweep's), checked as in the relay's
    /// declaration: its range, a threshold below the nominal frequency `f0` (Hz), a df/dt
    /// threshold negative, a fraction at most 100 %.
    pub(super) fn relay_value(
        &mut self,
        value: &ast::Quantity,
        relay: &Relay,
        setting: RelaySetting,
        spec: &ParamSpec,
        f0: f64,
    ) -> Option<f64> {
        let owner = format!("relay {}", relay.name);
        let v = self.value(value, spec, None, &owner)?.v;
        let wrong = match setting {
            RelaySetting::Threshold(_) if relay.signal == RelaySignal::UnderFrequency && v >= f0 => {
                Some(format!("write a threshold below the nominal frequency, {f0} Hz"))
            }
            RelaySetting::Threshold(_) if relay.signal != RelaySignal::UnderFrequency && v >= 0.0 => {
                Some("a df/dt stage picks up on a fall: write it negative (`-0.5 Hz/s`)".into())
            }
            RelaySetting::Fraction(_) if v > 1.0 => Some("a stage sheds at most 100 %".into()),
            _ => None,
        };
        if let Some(help) = wrong {
            self.err(
                Diag::error("freqstudy::out_of_range", format!("{owner}: {} out of range", spec.name))
                    .label(value.span, "this value")
                    .help(help),
            );
            return None;
        }
        Some(v)
    }

    pub(super) fn relay_setting(
        &mut self,
        relay: &Relay,
        path: &[ast::Ident],
    ) -> Option<(RelaySetting, &'static ParamSpec)> {
        let rocof = relay.signal != RelaySignal::UnderFrequency;
        let stage = |name: &str| name.strip_prefix("stage").and_then(|k| k.parse::<usize>().ok());
        let found = match path {
            [p] if p.node == "breaker" => Some((RelaySetting::Breaker, &BREAKER)),
            [s, p] => match (stage(&s.node), p.node.as_str()) {
                (Some(k), _) if k == 0 || k > relay.stages.len() => {
                    self.err(
                        Diag::error("freqstudy::unknown_name", format!("relay {} has no {}", relay.name, s.node))
                            .label(s.span, "no such stage")
                            .help(match relay.stages.len() {
                                1 => "its only stage is stage1".to_string(),
                                n => format!("its stages are stage1 to stage{n}"),
                            }),
                    );
                    return None;
                }
                (Some(k), "threshold") => {
                    Some((RelaySetting::Threshold(k - 1), if rocof { &RATE } else { &FREQUENCY }))
                }
                (Some(k), "pickup") => Some((RelaySetting::Pickup(k - 1), &PICKUP)),
                (Some(k), "fraction") => Some((RelaySetting::Fraction(k - 1), &FRACTION)),
                _ => None,
            },
            _ => None,
        };
        if found.is_none() {
            let span = path.first().map_or(relay.span, |a| a.span.to(path[path.len() - 1].span));
            let written = path.iter().map(|p| p.node.as_str()).collect::<Vec<_>>().join(".");
            let settings: Vec<String> = std::iter::once("breaker".to_string())
                .chain(
                    (1..=relay.stages.len())
                        .flat_map(|k| ["threshold", "pickup", "fraction"].map(|s| format!("stage{k}.{s}"))),
                )
                .collect();
            let help = unknown_help(
                &written,
                settings.iter().map(String::as_str),
                format!(
                    "write `{0}.breaker` or `{0}.stageK.threshold`, `.pickup`, `.fraction` (K from 1 to {1})",
                    relay.name,
                    relay.stages.len()
                ),
            );
            self.err(
                Diag::error("freqstudy::unknown_parameter", format!("relay {} has no such setting", relay.name))
                    .label(span, "not a relay setting")
                    .help(help),
            );
        }
        found
    }

    /// The loads named, and every load of the buses named, each once.
    fn shed_loads(&mut self, d: &ast::RelayDecl, net: &Network) -> Option<Vec<usize>> {
        let mut loads = Vec::new();
        let mut ok = true;
        for n in &d.loads {
            if let Some(i) = net.loads.iter().position(|l| l.name == n.node) {
                loads.push(i);
                continue;
            }
            ok = false;
            let help = unknown_help(
                &n.node,
                net.loads.iter().map(|l| l.name.as_str()),
                "a relay sheds declared loads: `load NAME at BUS { … }`",
            );
            self.err(
                Diag::error("freqstudy::unknown_name", format!("unknown load `{}`", n.node))
                    .label(n.span, "not declared")
                    .help(help),
            );
        }
        for b in &d.buses {
            let Some(bus) = self.find_bus(b, &net.buses) else {
                ok = false;
                continue;
            };
            loads.extend((0..net.loads.len()).filter(|&i| net.loads[i].bus == bus));
        }
        loads.sort_unstable();
        loads.dedup();
        if ok && loads.is_empty() {
            self.err(
                Diag::error("freqstudy::missing_statement", format!("relay {} sheds no load", d.name.node))
                    .label(d.name.span, "covers no load")
                    .help("add `loads NAME …` or `buses NAME …` (a bus with loads)"),
            );
            return None;
        }
        ok.then_some(loads)
    }

    /// The relays' shed fractions with a sweep point's values (`varied` the `vary` that changes
    /// one): each relay's stages, and all the relays that cover one load, shed at most all of
    /// it, as in their declarations.
    pub(super) fn check_shed_totals(&mut self, net: &Network, varied: Span, at: &str) {
        let before = self.error_count();
        for (i, r) in net.relays.iter().enumerate() {
            let own: f64 = r.stages.iter().map(|s| s.fraction).sum();
            if own > 1.0 + 1e-9 {
                self.err(
                    Diag::error(
                        "freqstudy::out_of_range",
                        format!("relay {} sheds {:.0} % of its loads{at}", r.name, own * 100.0),
                    )
                    .label(varied, "this fraction")
                    .label(r.span, "its stages add up to more than the whole load")
                    .help("the fractions are of the initial load: make them add up to at most 100 %"),
                );
            } else {
                self.check_total_shed(r, &net.relays[..i], net, at);
            }
            if self.error_count() > before {
                return;
            }
        }
    }

    /// Relays may cover the same load, but together shed at most all of it.
    fn check_total_shed(&mut self, r: &Relay, earlier: &[Relay], net: &Network, at: &str) {
        let own: f64 = r.stages.iter().map(|s| s.fraction).sum();
        for &l in &r.loads {
            let others: Vec<&Relay> = earlier.iter().filter(|e| e.loads.contains(&l)).collect();
            let total = own + others.iter().flat_map(|e| &e.stages).map(|s| s.fraction).sum::<f64>();
            if total > 1.0 + 1e-9
                && let Some(first) = others.first()
            {
                self.err(
                    Diag::error(
                        "freqstudy::out_of_range",
                        format!("load {} would lose {:.0} % of its power{at}", net.loads[l].name, total * 100.0),
                    )
                    .label(r.span, format!("relay {} sheds it", r.name))
                    .label(first.span, format!("relay {} sheds it too", first.name))
                    .help("the relays' fractions of one load must add up to at most 100 %"),
                );
                return;
            }
        }
    }

    /// `shedding off`, `governor PATTERN off`, `relay PATTERN off`.
    pub(super) fn switch_off(&mut self, off: &ast::SwitchOff, config: &mut NetworkCase, net: &Network) {
        let pattern = off.pattern.as_ref();
        match (off.what.node.as_str(), pattern) {
            ("shedding", None) => config.off.shedding = true,
            ("shedding", Some(p)) => self.err(
                Diag::error("freqstudy::syntax", "`shedding off` takes no name")
                    .label(p.span, "switch one relay off with `relay NAME off`")
                    .help("write `shedding off` (every relay) or `relay NAME off`"),
            ),
            (what, None) => self.err(
                Diag::error("freqstudy::syntax", format!("`{what} off` needs a name"))
                    .label(off.span, "which one?")
                    .help(format!("write `{what} NAME off`; a pattern (`{what} G* off`) switches several")),
            ),
            ("relay", Some(p)) => {
                let names: Vec<&str> = net.relays.iter().map(|r| r.name.as_str()).collect();
                if let Some(hits) = self.matching(p, &names, "relay") {
                    config.off.relays.extend(hits);
                }
            }
            ("motor", Some(p)) => {
                let names: Vec<&str> = net.motors.iter().map(|m| m.name.as_str()).collect();
                if let Some(hits) = self.matching(p, &names, "motor") {
                    config.off.motors.extend(hits);
                }
            }
            (_, Some(p)) => {
                let names: Vec<&str> = config.generators.iter().map(|g| g.name.as_str()).collect();
                let Some(hits) = self.matching(p, &names, "generator") else { return };
                for g in hits {
                    if config.generators[g].governor.is_some() {
                        config.off.governors.push(g);
                    } else if !super::is_pattern(&p.node) {
                        self.err(
                            Diag::error("freqstudy::not_available", format!("generator {} has no governor", p.node))
                                .label(p.span, "nothing to switch off")
                                .help("its mechanical power is constant already; remove this statement"),
                        );
                    }
                }
            }
        }
    }

    /// Indices of the names a pattern matches; an error when it matches none.
    fn matching(&mut self, p: &ast::Ident, names: &[&str], what: &str) -> Option<Vec<usize>> {
        let hits: Vec<usize> = (0..names.len()).filter(|&i| glob_match(&p.node, names[i])).collect();
        if !hits.is_empty() {
            return Some(hits);
        }
        let help = unknown_help(&p.node, names.iter().copied(), format!("the name must match a declared {what}"));
        self.err(
            Diag::error("freqstudy::unknown_name", format!("no {what} matches `{}`", p.node))
                .label(p.span, "switches nothing off")
                .help(help),
        );
        None
    }
}
