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
    let ir = module(SP, "");
    let net = &ir.network;
    let transformers = net.branches.iter().filter(|b| b.transformer).count();
    assert_eq!(net.buses.len(), 48);
    assert_eq!(net.branches.len() - transformers, 20, "lines");
    assert_eq!(transformers, 45);
    assert_eq!(net.shunts.len(), 3);
    assert_eq!(net.loads.len(), 22);
    assert_eq!(net.motors.len(), 4);
    assert_eq!(net.relays.len(), 21, "one relay per load but the station service");
    let model = |kind: &str| {
        ir.generators.iter().filter(|g| g.machine.as_ref().is_some_and(|m| m.params.model == kind)).count()
    };
    assert_eq!((model("gensal"), model("genrou"), model("constant_power")), (10, 7, 2));
    let governed = |kind: &str| {
        ir.generators.iter().filter(|g| g.governor.as_ref().is_some_and(|m| m.params.model == kind)).count()
    };
    assert_eq!((governed("degov1"), governed("hygov")), (8, 2));
    let kv = |v: f64| net.buses.iter().filter(|b| b.kv == v).count();
    assert_eq!((kv(60.0), kv(30.0)), (11, 14));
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
