//! Sweeps over a network study (`tests/network/ufls.study`: a four-bus island, a hydro unit,
//! a second unit that trips at 1 s, three load-shedding relays). Each point of a sweep must be
//! the run of the case that writes its values, measured as `expect` measures it; the grid's
//! numbers must not depend on the thread count; and where the physics gives the answer, the
//! points follow it.

mod common;

use common::ir_of;
use freqstudy::ir::Ir;
use freqstudy::linear;
use freqstudy::report::sweep::sweep_csv;
use freqstudy::results::expect;
use freqstudy::results::sweep::SweepResult;
use freqstudy::study::{self, Selection};

/// The metrics every test computes, with a bound of the right unit for the `expect` that
/// measures them in a case (the verdict does not matter, only the value).
const METRICS: &[(&str, &str)] = &[
    ("nadir(frequency(B3))", "> 0 Hz"),
    ("final(frequency(B3))", "> 0 Hz"),
    ("rocof(frequency(B4))", "< 100 Hz/s"),
    ("mw_shed", ">= 0 MW"),
    ("stages_operated", ">= 0"),
    ("power_lost", ">= 0 MW"),
];

/// The test data with `(from, to)` replacements made in order.
fn edited(edits: &[(&str, &str)]) -> String {
    let mut t = std::fs::read_to_string("tests/network/ufls.study").expect("test data");
    for (from, to) in edits {
        assert!(t.contains(from), "test data lacks `{from}`");
        t = t.replace(from, to);
    }
    t
}

/// `text` with a sweep of case `case` appended: the `vary` lines, then [`METRICS`] and `extra`.
fn with_sweep(text: &str, case: &str, vary: &[&str], extra: &str) -> String {
    let metrics: Vec<&str> = METRICS.iter().map(|m| m.0).collect();
    let vary: String = vary.iter().map(|v| format!("    vary {v}")).collect::<Vec<_>>().join("\n");
    format!("{text}sweep s {{\n    study gen_trip case {case}\n{vary}\n    compute {}{extra}\n}}\n", metrics.join(", "))
}

fn run_sweep(ir: &Ir) -> SweepResult {
    let r = study::sweep::run_sweep(ir, 0, &|_| {});
    assert_eq!(r.failed.0, 0, "{:?}", r.failed);
    r
}

/// What `expect` measures of [`METRICS`] in case `case` of `text`, in that order.
fn expected(text: &str, case: &str) -> Vec<f64> {
    let lines: Vec<String> = METRICS.iter().map(|(m, rel)| format!("    expect {case} {m} {rel}")).collect();
    let text = text.replacen("    case with_shedding", &format!("{}\n    case with_shedding", lines.join("\n")), 1);
    let ir = ir_of(&text);
    let sel = Selection { study: None, case: Some(case.into()), shard: None };
    let runs = study::run(&ir, &sel, &|_| {}).expect("runs");
    expect::check(&ir.studies[0], &runs[0]).iter().map(|c| c.value).collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn each_point_of_a_governor_sweep_is_the_case_that_sets_its_value() {
    let sweep = with_sweep(&edited(&[]), "with_shedding", &["G1.governor.r in [0.3, 0.4, 0.55]"], "");
    let r = run_sweep(&ir_of(&sweep));
    for (point, values) in r.points.iter().zip(&r.values) {
        let case = format!("    case point \"r\" {{ governor G1 {{ r {} }} }}\n    case with_shedding", point[0]);
        let want = expected(&edited(&[("    case with_shedding", &case)]), "point");
        eprintln!("r = {}: {values:?}", point[0]);
        assert_eq!(bits(values), bits(&want), "r = {}: sweep {values:?}, case {want:?}", point[0]);
    }
    // A slower governor lets the frequency fall further.
    assert!(r.values[0][0] > r.values[1][0] && r.values[1][0] > r.values[2][0], "{:?}", r.values);
}

#[test]
fn a_two_parameter_sweep_of_a_relay_threshold_and_every_inertia_is_the_declaration_with_those_values() {
    // `G*.machine.H` sets both machines' H (GENROU's and GENCLS's); the threshold is UF3's
    // first stage. Each point is the module with the values written in the declarations.
    let vary = ["UF3.stage1.threshold in [49.0 Hz, 49.3 Hz]", "G*.machine.H in [3 s, 5 s]"];
    let sweep = with_sweep(&edited(&[]), "with_shedding", &vary, "");
    let r = run_sweep(&ir_of(&sweep));
    assert_eq!(r.points.len(), 4);
    for (point, values) in r.points.iter().zip(&r.values) {
        let (f, h) = (format!("stage {} Hz for 200 ms shed 10 %", point[0]), format!("H {} s", point[1]));
        let text = edited(&[("stage 49.2 Hz for 200 ms shed 10 %", &f), ("H 4 s", &h), ("H 3 s", &h)]);
        let want = expected(&text, "with_shedding");
        eprintln!("threshold {} Hz, H {} s: {values:?}", point[0], point[1]);
        assert_eq!(bits(values), bits(&want), "{point:?}: sweep {values:?}, declared {want:?}");
    }
    // More inertia, a higher nadir at either threshold.
    assert!(r.values[1][0] > r.values[0][0] && r.values[3][0] > r.values[2][0], "{:?}", r.values);
}

#[test]
fn with_the_governor_off_the_loads_frequency_sensitivity_alone_sets_the_final_frequency() {
    // Lossless network, G1's Pm held at Pm0 = 60 MW, G2 (10 MW) lost: the loads (70 MW,
    // constant power, kpf everywhere) draw P0·(1 + kpf·x) at a speed deviation x against the
    // PSS/E swing equation's Pm0/(1 + x) (docs/models.md): kpf·P0·x² + (1 + kpf)·P0·x + P0 −
    // Pm0 = 0 — to first order Δf = −ΔP/(kpf·P0 + Pm0)·f0 (tests/relays.rs has kpf 1.5).
    let long = edited(&[("simulate 20 s", "simulate 80 s")]);
    let sweep = with_sweep(&long, "no_governor", &["loads.kpf in [1, 2, 3]"], "");
    let r = run_sweep(&ir_of(&sweep));
    let (p0, pm0): (f64, f64) = (70.0, 60.0);
    for (point, values) in r.points.iter().zip(&r.values) {
        let kpf = point[0];
        let (a, b, c) = (kpf * p0, (1.0 + kpf) * p0, p0 - pm0);
        let x = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
        let predicted = 50.0 * (1.0 + x);
        let last = values[1];
        eprintln!(
            "kpf {kpf}: final {last:.6} Hz, predicted {predicted:.6} Hz, {:.1e} Hz apart",
            (last - predicted).abs()
        );
        // What is left of the transient at 80 s: 1.2e-7 Hz at kpf 1, the slowest.
        assert!((last - predicted).abs() < 1e-5, "kpf {kpf}: final {last} Hz, predicted {predicted} Hz");
        let want = expected(&long.replace("kpf 1.5", &format!("kpf {kpf}")), "no_governor");
        assert_eq!(bits(values), bits(&want), "kpf {kpf}: sweep {values:?}, declared {want:?}");
    }
}

#[test]
fn a_network_sweep_gives_the_same_csv_on_one_and_two_threads() {
    let vary = ["UF3.stage1.threshold from 49 Hz to 49.4 Hz step 0.2 Hz", "G1.governor.r in [0.3, 0.5]"];
    let ir = ir_of(&with_sweep(&edited(&[]), "with_shedding", &vary, ", min_damping"));
    let csv = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        sweep_csv(&ir.sweeps[0], &pool.install(|| run_sweep(&ir)))
    };
    let (one, two) = (csv(1), csv(2));
    assert_eq!(one.lines().count(), 1 + 3 * 2);
    assert_eq!(one, two);
}

#[test]
fn the_damping_of_a_network_sweep_point_is_that_of_its_modes_without_the_angle_reference() {
    // The island has no infinite bus: shifting every angle changes nothing, one eigenvalue
    // is at the origin (docs/metrics.md, "Eigenvalue metrics"), and the system metrics are
    // those of the other modes.
    let ir = ir_of(&with_sweep(&edited(&[]), "with_shedding", &["G1.governor.r in [0.4]"], ", min_damping, max_real"));
    let r = run_sweep(&ir);
    let eig = study::eig_case(&ir.studies[0], 0).expect("linearises");
    let at_origin = eig.modes.iter().filter(|m| m.re.hypot(m.im) <= linear::ORIGIN).count();
    assert_eq!(at_origin, 1, "{:?}", eig.modes.iter().map(|m| (m.re, m.im)).collect::<Vec<_>>());
    let dynamic: Vec<_> = eig.modes.iter().filter(|m| m.re.hypot(m.im) > linear::ORIGIN).collect();
    let zeta = dynamic.iter().map(|m| m.damping).fold(f64::INFINITY, f64::min);
    let max_real = dynamic.iter().map(|m| m.re).fold(f64::NEG_INFINITY, f64::max);
    let n = METRICS.len();
    eprintln!("min damping {} (modes: {zeta}), max real {} (modes: {max_real})", r.values[0][n], r.values[0][n + 1]);
    assert!((r.values[0][n] - zeta).abs() < 1e-9 && zeta > 0.0 && zeta < 0.1, "{} vs {zeta}", r.values[0][n]);
    assert!((r.values[0][n + 1] - max_real).abs() < 1e-9 && max_real < -0.1, "{} vs {max_real}", r.values[0][n + 1]);
}

#[test]
fn a_point_that_breaks_a_limit_order_is_refused_naming_the_first_such_point() {
    // HYGOV's Gmax is 1: Gmin = 1 and Gmin = 1.5 break Gmin < Gmax, as they would written in
    // the governor's block.
    let sweep = with_sweep(&edited(&[]), "with_shedding", &["G1.governor.Gmin in [0, 1, 1.5]"], "");
    let d = common::diagnostics_of(&sweep);
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(d[0].contains("Gmin must be below Gmax at point G1.governor.Gmin = 1 pu of sweep `s`"), "{d:?}");
    assert!(d[0].contains("2 of the 3 points fail this check"), "{d:?}");
}
