//! The São Miguel grid of `scenarios/sao-miguel/` (docs/sao-miguel.md): its element counts, the
//! power flows against the seed's Tables I and II, and physics that must hold on the grid
//! whatever the stored outputs are.

mod common;

use common::ir_of;
use freqstudy::ir::Ir;
use freqstudy::study;

const SP: &str = "scenarios/sao-miguel/summer_peak.study";
const WV: &str = "scenarios/sao-miguel/winter_valley.study";

fn module(path: &str, study: &str) -> Ir {
    ir_of(&format!("use \"{path}\"\n{study}"))
}

#[test]
fn the_grid_has_the_seeds_element_counts() {
    // What `freqstudy check --summary` prints, from the same function.
    let inv = freqstudy::ir::inventory::inventory(&module(SP, ""));
    let counts = (inv.buses, inv.lines, inv.transformers, inv.shunts, inv.loads);
    assert_eq!(counts, (48, 20, 45, 3, 22), "buses, lines, transformers, shunts, loads");
    assert_eq!((inv.generators, inv.motors, inv.relays, inv.relay_stages), (19, 4, 21, 105));
    assert_eq!(inv.machines.models, vec![("gensal", 10), ("genrou", 7), ("constant_power", 2)]);
    assert_eq!((inv.governors.models.clone(), inv.governors.none), (vec![("degov1", 8), ("hygov", 2)], 9));
    assert_eq!((inv.exciters.models.clone(), inv.exciters.none), (vec![("sexs", 17)], 2));
    let kv = |v: f64| inv.buses_by_kv.iter().find(|(k, _)| *k == v).map_or(0, |(_, n)| *n);
    assert_eq!((kv(60.0), kv(30.0)), (11, 14), "60 kV and 30 kV buses");
}

/// A plant's `(P MW, Q Mvar)` at the machine terminals: its generators, less its motors.
fn plant(ir: &Ir, flow: &freqstudy::network::powerflow::Flow, prefix: &str) -> (f64, f64) {
    let base = ir.system.base_mva;
    let gens = ir.generators.iter().enumerate().filter(|(_, g)| g.name.starts_with(prefix));
    let (p, q) = gens.fold((0.0, 0.0), |(p, q), (i, _)| (p + flow.gen_p[i] * base, q + flow.gen_q[i] * base));
    let motors = flow.motors.iter().filter(|m| ir.network.motors[m.motor].name.starts_with(prefix));
    motors.fold((p, q), |(p, q), m| (p - m.p * base, q - m.q * base))
}

/// The seed's Tables I and II: each plant's P and Q, the load and the losses, within 1 % (or
/// 0.01 where the seed's value is zero).
fn matches_table(path: &str, seed: &[(&str, f64, f64)], load: (f64, f64), losses: f64) {
    let ir = module(path, "");
    let flow = study::flow::solve_dispatch(&ir, 0).expect("the power flow solves");
    let close = |got: f64, want: f64, what: &str| {
        let tol = if want == 0.0 { 0.01 } else { 0.01 * want.abs() };
        assert!((got - want).abs() <= tol, "{path}: {what} is {got:.4}, the seed's {want} (±{tol:.4})");
    };
    let mut injected = 0.0;
    for &(prefix, p, q) in seed {
        let (fp, fq) = plant(&ir, &flow, prefix);
        close(fp, p, &format!("{prefix} P MW"));
        close(fq, q, &format!("{prefix} Q Mvar"));
        injected += fp;
    }
    let base = ir.system.base_mva;
    let scales = freqstudy::network::powerflow::load_scales(&ir.network, &ir.dispatches[0]);
    let (lp, lq) = ir
        .network
        .loads
        .iter()
        .zip(&scales)
        .fold((0.0, 0.0), |(p, q), (l, s)| (p + l.power.0 * s.0 * base, q + l.power.1 * s.1 * base));
    close(lp, load.0, "load P MW");
    close(lq, load.1, "load Q Mvar");
    close(injected - lp, losses, "losses MW");
}

#[test]
fn summer_peak_reproduces_the_seeds_table_i() {
    let seed = [
        ("PEGR", 2.73, 0.0),
        ("CGRG", 13.00, 0.0),
        ("CGPV", 16.00, 0.0),
        ("CVE", 6.70, 0.0),
        ("CHRF", 11.42, 0.49),
        ("CTCL", 27.27, 27.43),
    ];
    matches_table(SP, &seed, (75.9, 27.6), 1.18);
}

#[test]
fn winter_valley_reproduces_the_seeds_table_ii() {
    let seed = [
        ("PEGR", 2.73, 0.0),
        ("CGRG", 13.00, 0.0),
        ("CGPV", 16.00, 0.0),
        ("CVE", 3.80, 0.0),
        ("CHRF", -10.00, 3.89),
        ("CTCL", 9.92, 6.99),
    ];
    matches_table(WV, &seed, (34.7, 10.9), 0.75);
}

fn study_text(dispatch: &str, body: &str) -> String {
    format!(
        "study s {{\n  dispatch {dispatch}\n  loads p constant current q constant impedance\n  simulate 50 s step 5 ms\n  {body}\n}}\n"
    )
}

/// The frequency at CTCL6 (the study's first channel) over the run of case `c`.
fn frequency(ir: &Ir, c: usize) -> (Vec<f64>, Vec<f64>) {
    let run = study::simulate_case(&ir.studies[0], c);
    let o = run.result.as_ref().expect("the case runs");
    (o.trace.t.clone(), o.trace.column(0))
}

#[test]
fn with_no_event_both_dispatches_stay_at_50_hz_for_50_s() {
    for (path, dispatch) in [(SP, "summer_peak"), (WV, "winter_valley")] {
        let ir = module(path, &study_text(dispatch, "record frequency(CTCL6) frequency(FORO3) frequency(NORD3)"));
        let run = study::simulate_case(&ir.studies[0], 0);
        let o = run.result.as_ref().expect("the flat run runs");
        for k in 0..3 {
            let worst = o.trace.column(k).iter().fold(0.0f64, |m, f| m.max((f - 50.0).abs()));
            println!("{dispatch}: largest deviation {worst:.2e} Hz");
            assert!(worst < 1e-6, "{dispatch}: a bus frequency strays {worst:.2e} Hz from 50 Hz");
        }
    }
}

#[test]
fn with_every_governor_and_relay_off_the_frequency_falls_as_the_loads_sensitivity_says() {
    // Summer Peak has no running motor; every unit at constant Pm, no shedding: after the
    // 16 MW of Pico Vermelho the balance is restored by the loads, P = P(V)·(1 + kpf·Δf), and
    // by PSS/E's swing equation, whose rotor sees Pm/ω: a unit at constant Pm settles at
    // Pe = Pm/ω (docs/models.md, "Conventions"). So ΔP = −Σ kpf·P·Δf + Σ Pm·(1/(1 + Δf) − 1),
    // solved for Δf (pu). The voltages move a little (the AVRs hold the terminals, not the
    // loads), which the tolerance states: 3 % of Δf.
    let body = "at 1 s trip generator CGPV_G1\n  at 1 s trip generator CGPV_G2\n  \
                record frequency(CTCL6)\n  shedding off\n  governor * off";
    let ir = module(SP, &study_text("summer_peak", body));
    let (_, f) = frequency(&ir, 0);
    let flow = study::flow::solve_dispatch(&ir, 0).expect("flow");
    let base = ir.system.base_mva;
    let lost_units = [unit(&ir, "CGPV_G1"), unit(&ir, "CGPV_G2")];
    let lost: f64 = lost_units.iter().map(|&g| flow.gen_p[g] * base).sum();
    let scales = freqstudy::network::powerflow::load_scales(&ir.network, &ir.dispatches[0]);
    let sensitivity: f64 = ir.network.loads.iter().zip(&scales).map(|(l, s)| l.kf.0 * l.power.0 * s.0 * base).sum();
    // The rotating units left: every machine but the converter-coupled wind park.
    let rotating: f64 = ir
        .generators
        .iter()
        .enumerate()
        .filter(|(g, u)| {
            !lost_units.contains(g) && u.machine.as_ref().is_some_and(|m| m.params.model != "constant_power")
        })
        .map(|(g, _)| flow.gen_p[g] * base)
        .sum();
    let imbalance = |df: f64| -sensitivity * df + rotating * (1.0 / (1.0 + df) - 1.0) - lost;
    let (mut lo, mut hi) = (-0.5, 0.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if imbalance(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let want = -50.0 * 0.5 * (lo + hi);
    let got = 50.0 - f[f.len() - 1];
    println!("frequency drop {got:.4} Hz, predicted {want:.4} Hz");
    assert!((got - want).abs() < 0.03 * want, "Δf {got:.4} Hz against the prediction's {want:.4} Hz");
}

fn unit(ir: &Ir, name: &str) -> usize {
    ir.generators.iter().position(|g| g.name == name).expect("generator")
}

/// Checks a section V file with every bus's voltage and angle and every unit's electrical power
/// recorded: at the end of each case, the generation equals the loads (their power-flow power
/// at the final voltage and frequency, less what the relays shed), the running pumps and the
/// branch losses (from the final voltages), within 0.1 MW.
fn energy_balance(file: &str, running_pumps: bool) {
    let text = std::fs::read_to_string(format!("scenarios/sao-miguel/{file}")).expect("study file");
    let grid = module(if running_pumps { WV } else { SP }, "");
    let buses: Vec<String> = grid.network.buses.iter().map(|b| b.name.clone()).collect();
    // The units the dispatch runs (a tripped one records pe = 0 once its breaker opens).
    let units: Vec<String> =
        grid.dispatches[0].setpoints.iter().map(|s| grid.generators[s.generator].name.clone()).collect();
    let line = text.lines().find(|l| l.trim_start().starts_with("record ")).expect("a record line");
    // The file's own channels (its plots and expects read them), then the balance's.
    let mut record = line.trim_start().to_string();
    for b in &buses {
        record.push_str(&format!(" voltage({b}) angle({b})"));
    }
    for u in &units {
        record.push_str(&format!(" pe({u})"));
    }
    if running_pumps {
        record.push_str(" p(CHRF_M*)");
    }
    let text = text.replacen(line.trim_start(), &record, 1);
    let checked = study::check_str(file, &text, std::path::Path::new("scenarios/sao-miguel"));
    let ir = checked.ir.expect("the study checks");
    let st = &ir.studies[0];
    let flow = study::flow::solve_dispatch(&ir, 0).expect("flow");
    let base = ir.system.base_mva;
    let scales = freqstudy::network::powerflow::load_scales(&ir.network, &ir.dispatches[0]);
    let column = |name: &str| st.channels.iter().position(|c| c.name == name).expect("channel");
    for (c, case) in st.cases.iter().enumerate() {
        let run = study::simulate_case(st, c);
        let o = run.result.as_ref().expect("the case runs");
        let last = |name: &str| *o.trace.column(column(name)).last().expect("samples");
        let df = last("frequency(CTCL6)") / 50.0 - 1.0;
        let v: Vec<num_complex::Complex64> = buses
            .iter()
            .map(|b| {
                num_complex::Complex64::from_polar(
                    last(&format!("voltage({b})")),
                    last(&format!("angle({b})")).to_radians(),
                )
            })
            .collect();
        let generation: f64 = units
            .iter()
            .map(|u| {
                last(&format!("pe({u})")) * ir.generators.iter().find(|g| &g.name == u).map_or(0.0, |g| g.rating_mva)
            })
            .sum();
        let mut loads = 0.0;
        for (l, s) in ir.network.loads.iter().zip(&scales) {
            let p0 = l.power.0 * s.0 * base;
            let shed: f64 = run.operations.iter().filter(|op| op.element == l.name).map(|op| op.mw).sum::<f64>() / p0;
            // P converted to constant current at the flow's voltage (docs/sao-miguel.md §4).
            loads += p0 * (1.0 - shed) * v[l.bus].norm() / flow.v[l.bus].norm() * (1.0 + l.kf.0 * df);
        }
        let pumps: f64 = if running_pumps { (1..=4).map(|k| last(&format!("p(CHRF_M{k})"))).sum() } else { 0.0 };
        let open: Vec<usize> = case
            .events
            .iter()
            .filter_map(|e| match e.action {
                freqstudy::ir::EventAction::Trip(
                    freqstudy::ir::Element::Line(b) | freqstudy::ir::Element::Transformer(b),
                ) => Some(b),
                _ => None,
            })
            .chain(ir.dispatches[0].off.branches.iter().copied())
            .collect();
        let losses: f64 = ir
            .network
            .branches
            .iter()
            .enumerate()
            .filter(|(b, _)| !open.contains(b))
            .map(|(_, b)| {
                let (ff, ft, tf, tt) = freqstudy::network::branch_stamps(b);
                let (vf, vt) = (v[b.from], v[b.to]);
                (vf * (ff * vf + ft * vt).conj() + vt * (tf * vf + tt * vt).conj()).re * base
            })
            .sum();
        let residual = generation - loads - pumps - losses;
        println!(
            "{file} {}: generation {generation:.3} MW, loads {loads:.3}, pumps {pumps:.3}, losses {losses:.3}: {residual:+.1e} MW",
            case.name
        );
        assert!(residual.abs() < 0.1, "{file} case {}: the balance is off by {residual:.4} MW", case.name);
    }
}

#[test]
fn every_section_v_case_ends_with_generation_equal_to_load_losses_and_shed() {
    for (file, pumps) in [
        ("v_a.study", true),
        ("v_b1.study", false),
        ("v_b2.study", true),
        ("v_c.study", true),
        ("v_d.study", false),
        ("v_e.study", false),
    ] {
        energy_balance(file, pumps);
    }
}

#[test]
fn a_pattern_records_the_units_the_dispatch_runs() {
    // Winter Valley runs Caldeirão unit 5 alone: the seven others are out of service.
    let body = "record speed(CTCL_*) pm(C*_G1)";
    let ir = module(WV, &study_text("winter_valley", body));
    let names: Vec<&str> = ir.studies[0].channels.iter().map(|c| c.name.as_str()).collect();
    // CTCL_G1 matches `C*_G1` but is out of service.
    assert_eq!(names, ["speed(CTCL_G5)", "pm(CGRG_G1)", "pm(CGPV_G1)", "pm(CVE_G1)", "pm(CHRF_G1)"]);
}

#[test]
fn the_mw_lost_are_those_of_the_clearing_trips() {
    // The fault at 0.1 s takes nothing; at 0.2 s V.B1 loses Pico Vermelho's 16 MW and V.A the
    // 2.43 MW of LD14 with its bus (a loss of load: negative). docs/metrics.md, "The MW lost".
    for (file, want) in [("v_b1.study", 16.0), ("v_a.study", -2.43)] {
        let text = std::fs::read_to_string(format!("scenarios/sao-miguel/{file}")).expect("study file");
        let checked = study::check_str(file, &text, std::path::Path::new("scenarios/sao-miguel"));
        let ir = checked.ir.expect("the study checks");
        let st = &ir.studies[0];
        let compiled = freqstudy::compile::compile(st, &st.cases[0]).expect("compiles");
        let d = compiled.disturbance;
        let lost = d.p_lost_mw.expect("MW lost");
        println!("{file}: first event at {:?} s, {lost:.6} MW lost", d.t);
        assert_eq!(d.t, Some(0.1), "{file}: the fault is the first event");
        assert!((lost - want).abs() < 1e-3, "{file}: {lost} MW lost, the dispatch's {want}");
    }
}
