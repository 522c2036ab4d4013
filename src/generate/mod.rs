//! `freqstudy generate grid`: a synthetic meshed grid of any size as a study module, for scale
//! tests and benchmarks (docs/language.md, "Synthetic grids").
//!
//! The grid is drawn by `layout` (buses on a lattice, lines, loads, units) and `units` (each
//! unit's machine, exciter and governor), from one seed; the same seed gives the same bytes.
//! It is written through the importers' writer (`import::write`), so it reads like an imported
//! case, with a dispatch and one study: the largest unit other than the slack trips at 1 s,
//! 20 s at 10 ms.
//!
//! The dispatch solves by construction. Each unit carries the load of its region, so flows
//! stay local, and the losses, which the slack alone would otherwise have to carry (a few
//! percent of the whole load: on a large grid many times its own output, more than the
//! power flow can bring to one bus), are shared out before the text is final. The module is
//! lowered once, then its power flow solved again and again with other powers:
//!
//! 1. in islands of tiles of the lattice (`layout::Islands`, each with its own slack),
//!    each island's units scaled by what its slack took beyond its own share, until every
//!    island's slack is within [`SLACK_TOLERANCE_MW`] of it;
//! 2. whole, every unit scaled by what the grid's slack took beyond its share, likewise.
//!
//! The text is then written with those powers, and checked once more: lowered and solved, its
//! slack where the passes left it.

mod layout;
mod units;

pub use layout::{BUSES_PER_UNIT, CHORD_EVERY, EXTRA_EDGE, LINE_KM, LOAD_MW, MIN_UNITS, TILE, VOLTAGE};

use crate::import::dyr::{self, Dynamics};
use crate::import::plural;
use crate::import::raw::{Branch, Bus, CaseId, Generator, Load, RawCase};
use crate::import::write::{self, OtherOrigin};
use crate::network::Topology;
use crate::network::powerflow::{self, FlowOptions};
use crate::source::{FileId, SourceMap, Span};
use layout::{Plan, round};
use std::fmt::Write as _;
use std::path::Path;

/// The fewest buses a grid has: three units and a load.
pub const MIN_BUSES: usize = 5;
/// The most: the module is then some 30 MB, over the default input limit (`--allow-large`).
pub const MAX_BUSES: usize = 100_000;
/// Nominal voltage of every bus, kV.
pub const KV: f64 = 230.0;
/// System frequency, Hz.
pub const FREQUENCY: f64 = 50.0;
/// System base, MVA.
pub const BASE_MVA: f64 = 100.0;
/// A 230 kV overhead line (ACSR about 400 mm², one conductor a phase): resistance, reactance
/// and charging per km, pu on 100 MVA (0.05 Ω, 0.49 Ω and 3.37 µS a km on Z = 529 Ω).
pub const LINE_PER_KM: (f64, f64, f64) = (0.05 / 529.0, 0.49 / 529.0, 3.37e-6 * 529.0);
/// A line's rating, MVA.
pub const LINE_RATING: f64 = 400.0;
/// How close the slack ends to its own share, MW.
pub const SLACK_TOLERANCE_MW: f64 = 0.5;
/// The study's name.
pub const STUDY: &str = "gen_trip";

/// What to generate.
#[derive(Debug, Clone, Copy)]
pub struct GridOptions {
    /// Buses, [`MIN_BUSES`] to [`MAX_BUSES`].
    pub buses: usize,
    /// The seed of the generator.
    pub seed: u64,
}

/// A generated module.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The `.study` text: the grid, its dispatch and the study.
    pub text: String,
    /// One line: what it holds.
    pub summary: String,
    /// Counts, for tests and reports.
    pub counts: Counts,
}

/// What a generated grid holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    pub buses: usize,
    pub lines: usize,
    pub loads: usize,
    pub units: usize,
}

/// Generates the grid. The error is a sentence: a size out of range, or a grid whose power
/// flow does not solve (which the layout is made to prevent).
pub fn grid(opts: &GridOptions) -> Result<Generated, String> {
    if !(MIN_BUSES..=MAX_BUSES).contains(&opts.buses) {
        return Err(format!("--buses {} is outside {MIN_BUSES}..={MAX_BUSES}", opts.buses));
    }
    let plan = layout::plan(opts.buses, opts.seed);
    let planned: Vec<f64> = plan.units.iter().map(|u| u.p).collect();
    let flows = Flows::new(&module(&plan, opts, &planned, 1.0)?, plan.units.len())?;
    // The grid in tiles, each its own island with its own slack: each island's units share
    // out what its slack takes beyond its own share, until no slack takes more.
    let cut = &plan.islands;
    let mut own = planned.clone();
    let mut settled = false;
    for _ in 0..MAX_PASSES {
        let out = flows.solve(&own, Some(cut))?;
        let mut island_total = vec![(0.0, 0usize); cut.slack.len()];
        for (k, p) in own.iter().enumerate() {
            let t = &mut island_total[cut.island[k]];
            *t = (t.0 + p, t.1 + 1);
        }
        let excess: Vec<f64> = cut.slack.iter().map(|&s| out[s] - own[s]).collect();
        for (k, p) in own.iter_mut().enumerate() {
            let c = cut.island[k];
            // In proportion to the units' powers; evenly in an island whose units carry none.
            let (total, count) = island_total[c];
            *p = if total > 1e-6 { *p * (1.0 + excess[c] / total) } else { *p + excess[c] / count as f64 };
        }
        if excess.iter().all(|e| e.abs() <= SLACK_TOLERANCE_MW) {
            settled = true;
            break;
        }
    }
    // The whole grid: every unit shares out what the slack takes beyond its own share.
    for _ in 0..MAX_PASSES {
        if !settled {
            break;
        }
        let out = flows.solve(&own, None)?;
        let excess = out[plan.slack] - own[plan.slack];
        if excess.abs() <= SLACK_TOLERANCE_MW {
            own[plan.slack] = out[plan.slack];
            let loading = own[plan.slack] / plan.units[plan.slack].rating;
            if loading > 0.9 {
                return Err(format!("the slack ends loaded to {:.0} % of its rating", 100.0 * loading));
            }
            let scale = own.iter().sum::<f64>() / planned.iter().sum::<f64>();
            let text = module(&plan, opts, &own, scale)?;
            // What is written is what was solved: its slack is where the passes left it.
            let check = Flows::new(&text, plan.units.len())?.solve(&own, None)?;
            if (check[plan.slack] - own[plan.slack]).abs() > 2.0 * SLACK_TOLERANCE_MW {
                return Err("the module written does not solve as its passes did".into());
            }
            let text = text + &study(&plan, own[plan.trip]);
            let counts =
                Counts { buses: plan.buses, lines: plan.lines.len(), loads: plan.loads.len(), units: plan.units.len() };
            let summary = format!(
                "{}, {}, {}, {}; {} trips in study {STUDY}",
                plural(counts.buses, "bus", "buses"),
                plural(counts.lines, "line", "lines"),
                plural(counts.loads, "load", "loads"),
                plural(counts.units, "unit", "units"),
                gen_name(&plan, plan.trip)
            );
            return Ok(Generated { text, summary, counts });
        }
        let total: f64 = own.iter().sum();
        for p in &mut own {
            *p *= 1.0 + excess / total;
        }
    }
    Err("the losses could not be shared out: the slack's output does not settle".into())
}

/// Passes of the power flow at most, in tiles and then whole.
const MAX_PASSES: usize = 8;

/// The lowered module, to solve its dispatch at other powers and in islands.
struct Flows {
    ir: crate::ir::Ir,
}

impl Flows {
    fn new(text: &str, units: usize) -> Result<Self, String> {
        let mut sources = SourceMap::new();
        let module = crate::syntax::load_str("generated.study", text, Path::new("."), &mut sources)
            .map_err(|d| invalid(&d, &sources))?;
        let (ir, diags) = crate::ir::lower(&module);
        let ir = ir.ok_or_else(|| invalid(&diags, &sources))?;
        if ir.generators.len() != units || ir.dispatches.len() != 1 {
            return Err("the generated module does not hold its units".into());
        }
        Ok(Flows { ir })
    }

    /// Every unit's output (MW) with unit `k` dispatched at `mw[k]`; with `cut`, in its islands.
    fn solve(&self, mw: &[f64], cut: Option<&layout::Islands>) -> Result<Vec<f64>, String> {
        let ir = &self.ir;
        let base = ir.system.base_mva;
        let mut d = ir.dispatches[0].clone();
        for sp in &mut d.setpoints {
            sp.p = mw[sp.generator] / base;
        }
        let mut top = Topology::of_dispatch(&ir.network, &d.off);
        if let Some(c) = cut {
            top.branch_in.clone_from(&c.line_on);
            d.slack.clone_from(&c.slack);
        }
        let flow = powerflow::solve(&ir.network, &ir.generators, &d, &top, base, &FlowOptions::default())
            .map_err(|e| crate::network::flow::flow_diag(&ir.network, &d, &e).message)?;
        Ok(flow.gen_p.iter().map(|p| p * base).collect())
    }
}

fn gen_name(plan: &Plan, unit: usize) -> String {
    format!("G{}_1", plan.units[unit].bus + 1)
}

fn no_span() -> Span {
    Span::new(FileId(0), 0, 0)
}

/// The module without its study, unit `k` dispatched at `dispatch[k]` MW (`scale`: the
/// dispatch's total over the load's, for the header).
fn module(plan: &Plan, opts: &GridOptions, dispatch: &[f64], scale: f64) -> Result<String, String> {
    let (buses, branches, loads) = network(plan);
    let (generators, dynamics, notes) = units_of(plan, dispatch);
    let mut case = RawCase::new(CaseId {
        sbase: BASE_MVA,
        version: 0,
        frequency: Some(FREQUENCY),
        titles: [String::new(), String::new()],
    });
    (case.buses, case.branches, case.loads) = (buses, branches, loads);
    case.generators = generators;
    let header = header(plan, opts, scale);
    let origin = OtherOrigin {
        header,
        source: "the generated grid",
        title: format!("Synthetic grid, {} buses, seed {}", opts.buses, opts.seed),
        dispatch: ("base", "The dispatch"),
        generator_notes: notes,
    };
    let mut diags = Vec::new();
    let text = write::write_other(&case, &dynamics, origin, &mut diags).text;
    if let Some(d) = diags.first() {
        return Err(format!("the generated grid is not valid: {}", d.message));
    }
    Ok(text)
}

/// The buses, lines and loads, as the writer's records.
fn network(plan: &Plan) -> (Vec<Bus>, Vec<Branch>, Vec<Load>) {
    let (r_km, x_km, b_km) = LINE_PER_KM;
    let unit_at: std::collections::HashMap<usize, usize> =
        plan.units.iter().enumerate().map(|(k, u)| (u.bus, k)).collect();
    let buses = (0..plan.buses)
        .map(|i| Bus {
            number: i as i64 + 1,
            name: String::new(),
            base_kv: KV,
            ide: match unit_at.get(&i) {
                Some(&k) if k == plan.slack => 3,
                Some(_) => 2,
                None => 1,
            },
            vm: 1.0,
            span: no_span(),
        })
        .collect();
    let branches = plan
        .lines
        .iter()
        .map(|l| {
            let rxb = (round(r_km * l.km, 6), round(x_km * l.km, 6), round(b_km * l.km, 6));
            Branch::line(l.from as i64 + 1, l.to as i64 + 1, "1".into(), rxb, LINE_RATING, true, (no_span(), no_span()))
        })
        .collect();
    let loads = plan.loads.iter().map(|l| Load::power(l.bus as i64 + 1, "1", (l.p, l.q), no_span())).collect();
    (buses, branches, loads)
}

/// The units as generators, their blocks and their comments.
fn units_of(plan: &Plan, dispatch: &[f64]) -> (Vec<Generator>, Dynamics, Vec<String>) {
    let mut generators = Vec::new();
    let mut dynamics = Dynamics::default();
    let mut notes = Vec::new();
    for (k, u) in plan.units.iter().enumerate() {
        generators.push(Generator {
            bus: u.bus as i64 + 1,
            id: "1".into(),
            pg: round(dispatch[k], 3),
            qg: 0.0,
            qt: round(0.5 * u.rating, 1),
            qb: round(-0.25 * u.rating, 1),
            vs: u.v,
            ireg: 0,
            mbase: u.rating,
            zr: 0.0,
            zx: u.blocks.xs,
            rt: 0.0,
            xt: 0.0,
            gtap: 1.0,
            status: true,
            pt: u.rating,
            pb: 0.0,
            span: no_span(),
        });
        let role = if k == plan.slack {
            ", the slack"
        } else if k == plan.trip {
            ", trips in the study"
        } else {
            ""
        };
        notes.push(format!("unit {}: {}{role}", k + 1, u.kind.describe()));
        for b in &u.blocks.blocks {
            dynamics.blocks.push(dyr::Block {
                generator: k,
                kind: b.kind,
                model: b.spec.name,
                params: b.spec.dyr_params(),
                values: b.values.clone(),
                icons: Vec::new(),
                value_spans: vec![no_span(); b.values.len()],
                span: no_span(),
                line: 0,
            });
        }
    }
    (generators, dynamics, notes)
}

/// The header's lines: what the grid is and how it was drawn.
fn header(plan: &Plan, opts: &GridOptions, scale: f64) -> Vec<String> {
    let (r_km, x_km, b_km) = LINE_PER_KM;
    let chords = plan.lines.iter().filter(|l| l.to - l.from != 1 && l.to - l.from != plan.width).count();
    vec![
        format!(
            "Synthetic grid written by `freqstudy generate grid --buses {} --seed {}`: not a real network \
             (docs/language.md, \"Synthetic grids\").",
            opts.buses, opts.seed
        ),
        format!(
            "{} at {} kV on a lattice {} wide: a random spanning tree of its edges, each other edge with \
             probability {}, and {} to buses up to two rows on; {} kV overhead lines {}–{} km long (a chord \
             the length of the lattice steps it spans), r {} x {} b {} pu per km on {} MVA.",
            plural(plan.buses, "bus", "buses"),
            write::num(KV),
            plan.width,
            write::num(EXTRA_EDGE),
            plural(chords, "chord", "chords"),
            write::num(KV),
            write::num(LINE_KM.0),
            write::num(LINE_KM.1),
            write::num(round(r_km, 6)),
            write::num(round(x_km, 6)),
            write::num(round(b_km, 6)),
            write::num(BASE_MVA)
        ),
        format!(
            "{}, one near the middle of each block of about {BUSES_PER_UNIT} consecutive buses ({}; voltage \
             set-point {} pu); loads of {}–{} MW at a power factor of 0.90–0.98 at the other buses, constant power \
             as declared.",
            plural(plan.units.len(), "unit", "units"),
            units::UnitKind::ALL.map(units::UnitKind::describe).join("; "),
            write::num(layout::VOLTAGE),
            write::num(LOAD_MW.0),
            write::num(LOAD_MW.1)
        ),
        format!(
            "Dispatch: each unit carries the load of its region (buses grown from every unit at once, one each \
             in turn), the losses shared out (times {}); the slack {}, the unit with the largest region, takes up \
             the rest.",
            write::num(round(scale, 6)),
            gen_name(plan, plan.slack)
        ),
    ]
}

fn invalid(diags: &[crate::diagnostic::Diag], sources: &SourceMap) -> String {
    format!("the generated grid does not check:\n{}", crate::diagnostic::render_all(diags, sources))
}

/// The study: the largest unit other than the slack trips at 1 s.
fn study(plan: &Plan, trip_mw: f64) -> String {
    let trip = gen_name(plan, plan.trip);
    let slack = gen_name(plan, plan.slack);
    let u = &plan.units[plan.trip];
    let mut out = String::new();
    let _ = write!(
        out,
        "\n# The loss of the largest unit but the slack, {trip} ({} MVA, {} MW of {} MW of load).\n\
         study {STUDY} {{\n    \
             loads constant impedance\n    \
             simulate 20 s step 10 ms\n    \
             at 1 s trip generator {trip}\n    \
             record frequency(coi) speed({slack}) pm({slack}) voltage(B{})\n\
         }}\n",
        write::num(u.rating),
        write::num(round(trip_mw, 1)),
        write::num(round(plan.loads.iter().map(|l| l.p).sum::<f64>(), 1)),
        plan.units[plan.slack].bus + 1
    );
    out
}
