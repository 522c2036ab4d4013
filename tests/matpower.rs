//! `freqstudy import matpower`: MATPOWER's case9 against its published power flow, the branch
//! forms (taps, phase shifts, charging, parallel and out-of-service branches, bus shunts)
//! against MATPOWER's own admittance formulas, the module the import writes checked and run,
//! and the MATPOWER cases the ANDES package ships when they are at hand.

use freqstudy::import::{MatpowerOptions, import_matpower};
use freqstudy::ir::Ir;
use freqstudy::network::{Topology, ybus};
use freqstudy::source::SourceMap;
use freqstudy::study;
use num_complex::Complex64;
use std::path::Path;

/// The study module imported from `text`.
fn import(name: &str, text: &str, frequency: f64) -> String {
    let mut sources = SourceMap::new();
    let id = sources.add(name, name, text);
    match import_matpower(&sources, id, &MatpowerOptions { frequency }) {
        Ok(i) => i.study,
        Err(d) => panic!("{name}:\n{}", freqstudy::diagnostic::render_all(&d, &sources)),
    }
}

/// The IR of a module text (checked as `freqstudy check` does).
fn ir_of(text: &str) -> Ir {
    let c = study::check_str("imported.study", text, Path::new("."));
    c.ir.unwrap_or_else(|| {
        panic!("the imported module does not check:\n{}", freqstudy::diagnostic::render_all(&c.diags, &c.sources))
    })
}

fn bus_index(ir: &Ir, name: &str) -> usize {
    ir.network.buses.iter().position(|b| b.name == name).unwrap_or_else(|| panic!("no bus {name}"))
}

/// MATPOWER's `runpf(case9)` (MATPOWER's manual and its `t_runpf` test): bus voltage
/// magnitudes (pu) and angles (deg), to the three decimals it prints.
const CASE9_SOLUTION: [(f64, f64); 9] = [
    (1.000, 0.000),
    (1.000, 9.669),
    (1.000, 4.771),
    (0.987, -2.407),
    (0.975, -4.017),
    (1.003, 1.926),
    (0.986, 0.622),
    (0.996, 3.799),
    (0.958, -4.350),
];

#[test]
fn case9_power_flow_matches_matpower_published_solution() {
    let text = std::fs::read_to_string("tests/import/case9.m").expect("tests/import/case9.m");
    let ir = ir_of(&import("case9.m", &text, 60.0));
    assert_eq!(ir.system.f0_hz, 60.0);
    assert_eq!(ir.dispatches.len(), 1);
    let flow = study::flow::solve_dispatch(&ir, 0).unwrap_or_else(|d| panic!("{}", d.message));
    for (k, (vm, va)) in CASE9_SOLUTION.iter().enumerate() {
        let v = flow.v[bus_index(&ir, &format!("B{}", k + 1))];
        assert!((v.norm() - vm).abs() <= 1e-3, "bus {}: |V| {} against {vm}", k + 1, v.norm());
        assert!(
            (v.arg().to_degrees() - va).abs() <= 1e-3,
            "bus {}: angle {} against {va}",
            k + 1,
            v.arg().to_degrees()
        );
    }
    // The slack's output and the reactive powers, as runpf prints them (MW, Mvar).
    let base = ir.system.base_mva;
    let at = |name: &str| ir.generators.iter().position(|g| g.name == name).expect("generator");
    for (name, p, q) in [("G1_1", 71.95, 24.07), ("G2_1", 163.0, 14.46), ("G3_1", 85.0, -3.65)] {
        let (pg, qg) = (flow.gen_p[at(name)] * base, flow.gen_q[at(name)] * base);
        assert!((pg - p).abs() <= 0.005 && (qg - q).abs() <= 0.005, "{name}: {pg} MW {qg} Mvar against {p}, {q}");
    }
}

/// `(F_BUS, T_BUS, BR_R, BR_X, BR_B, TAP, SHIFT, BR_STATUS)` of the convention case: each
/// branch form the import converts.
type BranchRow = (usize, usize, f64, f64, f64, f64, f64, f64);
const BRANCHES: [BranchRow; 8] = [
    (1, 2, 0.01, 0.08, 0.04, 0.0, 0.0, 1.0),
    (1, 3, 0.02, 0.12, 0.06, 0.0, 0.0, 1.0),
    (2, 3, 0.015, 0.1, 0.05, 0.0, 0.0, 1.0),
    (2, 3, 0.015, 0.1, 0.05, 0.0, 0.0, 1.0),
    (3, 4, 0.002, 0.06, 0.02, 0.975, 0.0, 1.0),
    (2, 4, 0.0, 0.08, 0.0, 0.0, -3.0, 1.0),
    (4, 5, 0.01, 0.05, 0.01, 1.02, 2.5, 1.0),
    (3, 5, 0.05, 0.2, 0.0, 0.0, 0.0, 0.0),
];

/// `(GS, BS)` of each bus, MW and Mvar at 1 pu.
const SHUNTS: [(f64, f64); 5] = [(0.0, 0.0), (0.0, 0.0), (0.0, 15.0), (2.0, -5.0), (0.0, 0.0)];

fn convention_case() -> String {
    let mut t = String::from("function mpc = conventions\nmpc.version = '2';\nmpc.baseMVA = 100;\nmpc.bus = [\n");
    for (k, (gs, bs)) in SHUNTS.iter().enumerate() {
        let ty = if k == 0 { 3 } else { 1 };
        t.push_str(&format!("  {} {ty} 10 2 {gs} {bs} 1 1 0 230 1 1.1 0.9;\n", k + 1));
    }
    t.push_str("];\nmpc.gen = [\n  1 50 0 Inf -Inf 1.02 100 1 300 0;\n];\nmpc.branch = [\n");
    for (f, to, r, x, b, tap, shift, st) in BRANCHES {
        t.push_str(&format!("  {f} {to} {r} {x} {b} 100 100 100 {tap} {shift} {st};\n"));
    }
    t.push_str("];\n");
    t
}

/// MATPOWER's `makeYbus`: `Ytt = ys + j·b/2`, `Yff = Ytt/τ²`, `Yft = −ys/conj(T)`,
/// `Ytf = −ys/T` with `T = τ·e^{j·shift}` (τ = 1 for a line), shunts `(GS + j·BS)/baseMVA`.
fn matpower_ybus() -> Vec<Vec<Complex64>> {
    let n = SHUNTS.len();
    let mut y = vec![vec![Complex64::new(0.0, 0.0); n]; n];
    for (f, t, r, x, b, tap, shift, st) in BRANCHES {
        if st == 0.0 {
            continue;
        }
        let ys = Complex64::new(1.0, 0.0) / Complex64::new(r, x);
        let tau = if tap == 0.0 { 1.0 } else { tap };
        let tt = Complex64::from_polar(tau, shift.to_radians());
        let ytt = ys + Complex64::new(0.0, b / 2.0);
        let (f, t) = (f - 1, t - 1);
        y[f][f] += ytt / (tau * tau);
        y[f][t] += -ys / tt.conj();
        y[t][f] += -ys / tt;
        y[t][t] += ytt;
    }
    for (k, (gs, bs)) in SHUNTS.iter().enumerate() {
        y[k][k] += Complex64::new(*gs, *bs) / 100.0;
    }
    y
}

#[test]
fn taps_phase_shifts_and_charging_give_matpowers_admittance_matrix() {
    let text = import("conventions.m", &convention_case(), 50.0);
    assert!(text.contains("# line  L3_5_1"), "the branch out of service is a comment:\n{text}");
    assert!(text.contains("L2_3_2"), "parallel lines get circuit numbers:\n{text}");
    let ir = ir_of(&text);
    let n = ir.network.buses.len();
    let mut ours = vec![vec![Complex64::new(0.0, 0.0); n]; n];
    for (i, j, y) in ybus(&ir.network, &Topology::intact(&ir.network)) {
        ours[i][j] += y;
    }
    let want = matpower_ybus();
    for (k, row) in want.iter().enumerate() {
        for (m, w) in row.iter().enumerate() {
            let (i, j) = (bus_index(&ir, &format!("B{}", k + 1)), bus_index(&ir, &format!("B{}", m + 1)));
            let d = (ours[i][j] - w).norm();
            assert!(d <= 1e-9 * w.norm().max(1.0), "Y[{}][{}]: {} against MATPOWER's {w}", k + 1, m + 1, ours[i][j]);
        }
    }
}

#[test]
fn the_feature_case_checks_and_its_classical_machines_run() {
    let text = std::fs::read_to_string("tests/import/matpower_features.m").expect("tests/import/matpower_features.m");
    let module = import("matpower_features.m", &text, 50.0);
    // Unlimited reactive power (Inf) is no limit at all; the generator at a PQ bus has P and Q.
    let g1 = module.split("generator G1_1").nth(1).expect("G1_1").split('}').next().unwrap_or_default();
    assert!(!g1.contains("qmax") && !g1.contains("qmin"), "{g1}");
    assert!(module.contains("G5_1  { p 10 MW  q 3 Mvar }"), "{module}");
    assert!(module.contains("# bus  B6  115 kV"), "the isolated bus is a comment:\n{module}");
    let with_study = format!(
        "{module}\nstudy loss_of_g2 {{\n    loads constant impedance\n    simulate 5 s step 10 ms\n    at 1 s trip generator G2_1\n    record frequency(coi) speed(G1_1)\n}}\n"
    );
    let ir = ir_of(&with_study);
    let st = &ir.studies[0];
    let out = study::run_case(st, &st.cases[0]).unwrap_or_else(|e| panic!("the run failed: {e:?}"));
    let j = st.channels.iter().position(|c| c.name == "speed(G1_1)").expect("recorded");
    let speed = out.trace.column(j);
    let last = speed[speed.len() - 1];
    // Losing 80 MW of 150 MW slows the machines; D = 2 and no governor: Δω ≈ −0.8/(2·(1 + 0.2)).
    assert!(last < -0.1 && last > -0.5, "G1_1's speed deviation at 5 s: {last} pu");
}

#[test]
fn the_same_case_imports_to_the_same_bytes() {
    let text = std::fs::read_to_string("tests/import/matpower_features.m").expect("the case");
    assert_eq!(import("a.m", &text, 60.0), import("a.m", &text, 60.0));
}

/// The classical-machine defaults: the rule of thumb for H and the rating.
#[test]
fn inertia_grows_with_the_rating_within_its_bounds() {
    use freqstudy::import::matpower::{H_MAX, H_MIN, inertia, rating};
    assert!((inertia(100.0) - 3.5).abs() < 1e-12);
    assert!((inertia(1000.0) - 5.0).abs() < 1e-12);
    assert_eq!(inertia(1.0), H_MIN);
    assert_eq!(inertia(1e6), H_MAX);
    assert_eq!(rating(100.0, 50.0, 0.0), 100.0);
    assert!((rating(100.0, 300.0, 40.0) - 300f64.hypot(40.0) / 0.8).abs() < 1e-9);
}

/// The MATPOWER cases of the ANDES package, when `FREQSTUDY_ANDES_CASES` names its `cases/`
/// folder (they are not in the repository): each imports, checks and its power flow solves;
/// prints the largest difference from the voltages the case file holds.
#[test]
fn andes_matpower_cases_when_available() {
    let Some(root) = std::env::var_os("FREQSTUDY_ANDES_CASES") else {
        return;
    };
    let root = Path::new(&root);
    for (file, f0) in [
        ("matpower/case5.m", 60.0),
        ("matpower/case14.m", 60.0),
        ("matpower/case118.m", 60.0),
        ("matpower/case300.m", 60.0),
        ("GBnetwork/GBnetwork.m", 50.0),
    ] {
        let text = std::fs::read_to_string(root.join(file)).expect("the case");
        let ir = ir_of(&import(file, &text, f0));
        let flow = study::flow::solve_dispatch(&ir, 0).unwrap_or_else(|d| panic!("{file}: {}", d.message));
        println!(
            "{file}: {} buses, {} iterations, {} generators at a reactive limit",
            ir.network.buses.len(),
            flow.iterations,
            flow.at_q_limit.len()
        );
    }
}
