//! Network models against PSS/E: each `scenarios/validation/psse_*.study` is run and its
//! channels compared with the PSS/E trace of the same case (tests/reference/psse). The
//! tolerances are those the reference's README states for a second tool against these
//! traces: 1e-3 pu on voltage and speed, 1e-2 rad on rotor angle for the governor cases and
//! 1e-1 rad for the machine cases. The worst errors measured are in docs/validation.md.

use freqstudy::compile;
use freqstudy::diagnostic::render_all;
use freqstudy::solver;
use freqstudy::study;
use std::path::Path;

/// One compared column: reference CSV column, our channel, tolerance in the channel's unit.
struct Column {
    reference: usize,
    channel: &'static str,
    tol: f64,
    /// Subtracted from the reference (1 for a speed given as ω in pu, against our Δω).
    offset: f64,
}

/// Rotor-angle tolerances, degrees.
const ANGLE_MACHINE: f64 = 0.1 * 180.0 / std::f64::consts::PI;
const ANGLE_GOVERNOR: f64 = 0.01 * 180.0 / std::f64::consts::PI;
const PU: f64 = 1e-3;
/// Field voltage, pu: PSS/E's own figure is not stated; 1e-2 pu is 0.5 % of the reference Efd0.
const EFD: f64 = 1e-2;

fn col(reference: usize, channel: &'static str, tol: f64) -> Column {
    Column { reference, channel, tol, offset: 0.0 }
}

/// `(t, row)` of a PSS/E CSV, keeping the first of each repeated time (t⁻ at an event).
fn reference(path: &str) -> Vec<(f64, Vec<f64>)> {
    let text = std::fs::read_to_string(Path::new("tests/reference/psse").join(path)).expect("reference trace");
    let mut rows: Vec<(f64, Vec<f64>)> = Vec::new();
    // A header row (RENA's angle trace has one) starts with a letter.
    for line in text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with(|c: char| c.is_ascii_alphabetic())) {
        let v: Vec<f64> = line.split(',').map(|x| x.trim().parse().expect("number")).collect();
        if rows.last().is_some_and(|(t, _)| (v[0] - t).abs() < 1e-9) {
            continue;
        }
        rows.push((v[0], v[1..].to_vec()));
    }
    rows
}

/// Linear interpolation of `(t, y)` at `t`; after an event (two rows at one time) the later.
fn at(ts: &[f64], ys: &[f64], t: f64) -> f64 {
    let i = ts.partition_point(|&x| x <= t);
    match i {
        0 => ys[0],
        i if i >= ts.len() => ys[ts.len() - 1],
        i => {
            let (t0, t1) = (ts[i - 1], ts[i]);
            if t1 - t0 < 1e-12 { ys[i] } else { ys[i - 1] + (t - t0) / (t1 - t0) * (ys[i] - ys[i - 1]) }
        }
    }
}

/// Runs case `case` of the file's study and returns the worst error of each column.
fn worst_errors(file: &str, case: &str, trace: &str, columns: &[Column]) -> Vec<f64> {
    let c = study::check(Path::new("scenarios/validation").join(file).as_path());
    let Some(ir) = c.ir else { panic!("{file} does not check:\n{}", render_all(&c.diags, &c.sources)) };
    worst_errors_of(&ir, file, case, trace, columns)
}

/// [`worst_errors`] for a checked study.
fn worst_errors_of(ir: &freqstudy::ir::Ir, file: &str, case: &str, trace: &str, columns: &[Column]) -> Vec<f64> {
    let st = &ir.studies[0];
    let k = st.cases.iter().position(|c| c.name == case).expect("case");
    let compiled = compile::compile(st, &st.cases[k]).expect("compiles");
    let mut dae = compiled.dae;
    let out = solver::simulate(&mut dae, &compiled.z0, &compiled.schedule, &compiled.channels, compiled.options)
        .unwrap_or_else(|f| panic!("{file} {case}: {:?} at t = {}", f.kind, f.t));
    let reference = reference(trace);
    columns
        .iter()
        .map(|c| {
            let j = st.channels.iter().position(|ch| ch.name == c.channel).expect("channel recorded");
            let ys = out.trace.column(j);
            reference
                .iter()
                .map(|(t, row)| (at(&out.trace.t, &ys, *t) - (row[c.reference - 1] - c.offset)).abs())
                .fold(0.0, f64::max)
        })
        .collect()
}

fn assert_within(file: &str, case: &str, trace: &str, columns: &[Column]) {
    let worst = worst_errors(file, case, trace, columns);
    for (c, w) in columns.iter().zip(&worst) {
        eprintln!("{file} {case} {}: worst error {w:.3e} (tolerance {:.1e})", c.channel, c.tol);
    }
    for (c, w) in columns.iter().zip(&worst) {
        assert!(*w <= c.tol, "{file} {case} {}: worst error {w:.4e} > {:.1e}", c.channel, c.tol);
    }
}

#[test]
fn test01_gencls_against_an_infinite_bus() {
    assert_within("psse_test01.study", "base", "Test01/Test01_delta.csv", &[col(1, "angle(G102_1)", ANGLE_MACHINE)]);
}

#[test]
fn genrou_at_three_saturation_levels() {
    for (case, trace) in [
        ("sat", "GENROU/TEST_GENROU.csv"),
        ("high_sat", "GENROU/TEST_GENROU_HIGH_SAT.csv"),
        ("no_sat", "GENROU/TEST_GENROU_NO_SAT.csv"),
    ] {
        assert_within("psse_genrou.study", case, trace, &[col(1, "angle(G102_1)", ANGLE_MACHINE)]);
    }
}

#[test]
fn gensal() {
    assert_within("psse_gensal.study", "base", "GENSAL/TEST_GENSAL.csv", &[col(1, "angle(G102_1)", ANGLE_MACHINE)]);
}

/// The rotor angle of every output time of case `case` of a checked study.
fn angle_trace(ir: &freqstudy::ir::Ir, case: &str) -> (Vec<f64>, Vec<f64>) {
    let st = &ir.studies[0];
    let k = st.cases.iter().position(|c| c.name == case).expect("case");
    let compiled = compile::compile(st, &st.cases[k]).expect("compiles");
    let mut dae = compiled.dae;
    let out = solver::simulate(&mut dae, &compiled.z0, &compiled.schedule, &compiled.channels, compiled.options)
        .unwrap_or_else(|f| panic!("{case}: {:?} at t = {}", f.kind, f.t));
    let j = st.channels.iter().position(|ch| ch.name == "angle(G102_1)").expect("channel recorded");
    (out.trace.t.clone(), out.trace.column(j))
}

/// `study_file` with its imported module `module` written inline, its machine `model` replaced
/// by `twin` (the same data, another machine model), checked.
fn twin_of(study_file: &str, module: &str, model: &str, twin: &str) -> freqstudy::ir::Ir {
    let dir = Path::new("scenarios/validation");
    let inline = std::fs::read_to_string(dir.join(module)).expect("module");
    let inline = inline.replace(&format!("machine {model} {{"), &format!("machine {twin} {{"));
    let text = std::fs::read_to_string(dir.join(study_file)).expect("study");
    let text = text.replace(&format!("use \"{module}\""), &inline);
    assert!(text.contains(&format!("machine {twin} {{")), "{study_file}: no {model} block");
    let c = study::check_str(study_file, &text, dir);
    c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)))
}

/// The machine with the exponential curve against its quadratic twin (`twin`, the same data):
/// without saturation (case `no_sat`) the two traces are the same to the last bit; with it
/// (`cases`, against their traces) the twin misses PSS/E's trace by far more than the model,
/// so the curve and where it acts are what the comparison tests.
fn against_its_quadratic_twin(study_file: &str, module: &str, (model, twin): (&str, &str), cases: &[(&str, &str)]) {
    let c = study::check(Path::new("scenarios/validation").join(study_file).as_path());
    let ir = c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)));
    let twin_ir = twin_of(study_file, module, model, twin);
    let (t, ours) = angle_trace(&ir, "no_sat");
    let (t_twin, theirs) = angle_trace(&twin_ir, "no_sat");
    assert_eq!(t, t_twin);
    assert!(ours.len() > 1000 && ours == theirs, "{study_file}: without saturation not {twin}'s trace");
    let angle = [col(1, "angle(G102_1)", ANGLE_MACHINE)];
    for (case, trace) in cases {
        let own = worst_errors_of(&ir, study_file, case, trace, &angle)[0];
        let other = worst_errors_of(&twin_ir, study_file, case, trace, &angle)[0];
        eprintln!("{study_file} {case}: angle error {own:.3e}°, as {twin} {other:.3e}°");
        assert!(other > 100.0 * own && other > 0.5, "{case}: {own:.3e}° / as {twin} {other:.3e}°");
    }
}

#[test]
fn genroe_at_two_saturation_levels() {
    let cases = [("sat", "GENROE/TEST_GENROE.csv"), ("high_sat", "GENROE/TEST_GENROE_HIGH_SAT.csv")];
    for (case, trace) in cases {
        assert_within("psse_genroe.study", case, trace, &[col(1, "angle(G102_1)", ANGLE_MACHINE)]);
    }
    against_its_quadratic_twin("psse_genroe.study", "psse/genroe.study", ("genroe", "genrou"), &cases);
}

#[test]
fn gensae() {
    let cases = [("base", "GENSAE/TEST_GENSAE.csv")];
    assert_within("psse_gensae.study", "base", cases[0].1, &[col(1, "angle(G102_1)", ANGLE_MACHINE)]);
    // GENSAL saturates E'q only: as GENSAL, the data miss the trace by 2°.
    against_its_quadratic_twin("psse_gensae.study", "psse/gensae.study", ("gensae", "gensal"), &cases);
}

#[test]
fn loads_constant_power_and_constant_current() {
    for (file, trace) in
        [("psse_load_power.study", "LOAD/constantpower.csv"), ("psse_load_current.study", "LOAD/constantcurrent.csv")]
    {
        let columns = [
            col(1, "voltage(B102)", PU),
            col(2, "angle(B102)", ANGLE_MACHINE),
            col(3, "voltage(B103)", PU),
            col(4, "angle(B103)", ANGLE_MACHINE),
        ];
        assert_within(file, "base", trace, &columns);
    }
}

#[test]
fn sexs_with_and_without_exciter_lag() {
    for (case, trace) in [("te1", "SEXS/SEXS_RESULTS.csv"), ("te0", "SEXS/SEXS_RESULTS_NoTE.csv")] {
        let columns = [col(1, "voltage(B102)", PU), col(6, "efd(G102_1)", EFD)];
        assert_within("psse_sexs.study", case, trace, &columns);
    }
}

#[test]
fn hygov_on_a_genrou_with_sexs() {
    let columns = [col(1, "voltage(B102)", PU), col(2, "angle(G102_1)", ANGLE_GOVERNOR), col(3, "speed(G102_1)", PU)];
    assert_within("psse_hygov.study", "base", "HYGOV/HYGOV_RESULTS.csv", &columns);
}

#[test]
fn tgov1_and_gast_on_a_genrou_with_esac1a() {
    for (file, trace) in [("psse_tgov1.study", "TGOV1/TEST_TGOV1.csv"), ("psse_gast.study", "GAST/GAST_TEST.csv")] {
        let columns = [col(1, "angle(G102_1)", ANGLE_GOVERNOR), col(2, "efd(G102_1)", EFD)];
        assert_within(file, "base", trace, &columns);
    }
}

#[test]
fn esac1a_on_a_genrou_without_and_with_exciter_saturation() {
    // The reference's tolerances for these traces: 1e-2 rad on δ and 1e-2 pu on V102.
    let columns = [col(1, "angle(G102_1)", ANGLE_GOVERNOR), col(2, "voltage(B102)", 1e-2)];
    for (case, trace) in [("nosat", "AC1A/TEST_ESAC1A.csv"), ("sat", "AC1A/TEST_ESAC1A_SAT.csv")] {
        assert_within("psse_esac1a.study", case, trace, &columns);
    }
    // The saturation is what matches: the case without it misses the saturated trace by more.
    let with = worst_errors("psse_esac1a.study", "sat", "AC1A/TEST_ESAC1A_SAT.csv", &columns[..1])[0];
    let without = worst_errors("psse_esac1a.study", "nosat", "AC1A/TEST_ESAC1A_SAT.csv", &columns[..1])[0];
    eprintln!("ESAC1A saturated trace: δ error {with:.3e}°, without saturation {without:.3e}°");
    assert!(without > 10.0 * with, "{with:.3e} / {without:.3e}");
}

/// DEGOV's reference is a speed trace of another tool (tests/reference/README.md), 5 s long,
/// ω in pu. The governor moves the speed by only about 2e-4 pu in that time (the swing
/// against the infinite bus dominates), so the usual 1e-3 pu would not test it: the bound here
/// is 1e-4 pu, and the same case without its governor must miss the trace by far more.
const DEGOV_SPEED: f64 = 1e-4;

#[test]
fn degov_without_dead_time_on_a_gencls() {
    let trace = "DEGOV/degov_nodelay_speed_final.csv";
    let columns = [Column { reference: 1, channel: "speed(G102_1)", tol: DEGOV_SPEED, offset: 1.0 }];
    assert_within("psse_degov.study", "base", trace, &columns);
    // The same study with the governor taken out of the imported module.
    let module = std::fs::read_to_string("scenarios/validation/psse/degov.study").expect("module");
    let (before, rest) = module.split_once("    governor degov {").expect("a DEGOV block");
    let (_, after) = rest.split_once("    }\n").expect("its end");
    let study = std::fs::read_to_string("scenarios/validation/psse_degov.study").expect("study");
    let text = study.replace("use \"psse/degov.study\"", &format!("{before}{after}"));
    let c = study::check_str("no_governor.study", &text, Path::new("scenarios/validation"));
    let ir = c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)));
    let without = worst_errors_of(&ir, "no governor", "base", trace, &columns)[0];
    let with = worst_errors("psse_degov.study", "base", trace, &columns)[0];
    eprintln!("DEGOV speed error {with:.3e}, without the governor {without:.3e}");
    assert!(
        without > 3.0 * with && without > DEGOV_SPEED,
        "the governor is not what matches: {with:.3e} / {without:.3e}"
    );
}

#[test]
fn degov_with_a_dead_time_of_one_second() {
    let speed = [Column { reference: 1, channel: "speed(G102_1)", tol: DEGOV_SPEED, offset: 1.0 }];
    assert_within("psse_degov_delay.study", "base", "DEGOV/degov_delay_speed_final.csv", &speed);
    // The delay is what matches: the same run against the trace without the delay is far off.
    let with = worst_errors("psse_degov_delay.study", "base", "DEGOV/degov_delay_speed_final.csv", &speed)[0];
    let against_no_delay =
        worst_errors("psse_degov_delay.study", "base", "DEGOV/degov_nodelay_speed_final.csv", &speed)[0];
    eprintln!("DEGOV TD = 1 s: speed error {with:.3e}, against the trace without the delay {against_no_delay:.3e}");
    assert!(against_no_delay > 3.0 * with, "{with:.3e} / {against_no_delay:.3e}");
}

/// PowerSimulationsDynamics' eigenvalues of the DEGOV1 benchmark case (its
/// `test/results/results_eigenvalues.jl`, `test63_eigvals_Flag0` and `…_Flag1`;
/// tests/reference/README.md): GENROU's six modes and the governor's, without the infinite bus.
/// The digits are as that file prints them, so the two can be compared by eye.
#[allow(clippy::unreadable_literal)]
const PSID_DEGOV1_FLAG0: [(f64, f64); 10] = [
    (-39.22517856531171, -0.23706643304840616),
    (-39.22517856531171, 0.23706643304840616),
    (-13.403547886572664, 0.0),
    (-8.122746726423252, 0.0),
    (-5.391500486820183, -2.241842433737118),
    (-5.391500486820183, 2.241842433737118),
    (-0.6466138560537371, -8.624155441599354),
    (-0.6466138560537371, 8.624155441599354),
    (-0.20824914641735212, 0.0),
    (-0.05243031034640425, 0.0),
];
#[allow(clippy::unreadable_literal)]
const PSID_DEGOV1_FLAG1: [(f64, f64); 11] = [
    (-39.224926800052884, -0.23735163098908485),
    (-39.224926800052884, 0.23735163098908485),
    (-19.85028250949885, 0.0),
    (-13.323569303234533, 0.0),
    (-7.521736802553002, 0.0),
    (-5.905690613400367, -2.3710175079240416),
    (-5.905690613400367, 2.3710175079240416),
    (-0.5479840603712405, -8.276315089713018),
    (-0.5479840603712405, 8.276315089713018),
    (-0.2082414387220071, 0.0),
    (-0.05252688447358956, 0.0),
];

/// The DEGOV1 benchmark study, its length set to `end`.
fn degov1_study(end: &str) -> freqstudy::ir::Ir {
    let text = std::fs::read_to_string("scenarios/validation/psse_degov1.study").expect("study");
    let text = text.replace("simulate 20 s", &format!("simulate {end}"));
    let c = study::check_str("psse_degov1.study", &text, Path::new("scenarios/validation"));
    c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)))
}

#[test]
fn degov1_case_starts_at_rest_with_the_modes_of_another_tool() {
    // No trace is published: the imported case must start where PowerSimulationsDynamics
    // starts it (δ0 = 0.9615873 rad, Pm0 = 1) and linearise to its eigenvalues. Its
    // realisation differs (a second-order actuator with the integrator last, τe = Pe/ω fed
    // back for M = 1, which with PSS/E's stator, Te = Pe, is the same signal); its linear
    // response from u to y2 is the same.
    let ir = degov1_study("20 s");
    let st = &ir.studies[0];
    for (k, want) in [&PSID_DEGOV1_FLAG0[..], &PSID_DEGOV1_FLAG1[..]].into_iter().enumerate() {
        let c = compile::compile(st, &st.cases[k]).expect("compiles");
        let mut dae = c.dae.clone();
        let mut f = vec![f64::NAN; dae.len()];
        dae.residual(&c.z0, &mut f);
        let rest = f.iter().fold(0.0f64, |w, v| w.max(v.abs()));
        let channel =
            |name: &str| c.z0[c.channels[st.channels.iter().position(|ch| ch.name == name).expect("recorded")]];
        let delta = channel("angle(G102_1)").to_radians();
        assert!(
            rest < 1e-8 && (delta - 0.961_587_312_279_148_2).abs() < 1e-6,
            "{}: {rest:e}, δ0 {delta}",
            st.cases[k].name
        );
        assert!((channel("pm(G102_1)") - 1.0).abs() < 1e-9);
        let e = study::eig_case(st, k).expect("linearises");
        // The infinite bus's held angle and speed are two zero modes.
        let modes: Vec<(f64, f64)> = e.modes.iter().filter(|m| m.re.hypot(m.im) > 1e-9).map(|m| (m.re, m.im)).collect();
        assert_eq!(modes.len(), want.len(), "{}: {modes:?}", st.cases[k].name);
        let worst = want
            .iter()
            .map(|w| modes.iter().map(|m| (m.0 - w.0).hypot(m.1 - w.1)).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max);
        eprintln!("DEGOV1 {}: max |λ − λ_PSID| {worst:.2e}", st.cases[k].name);
        // Agreement to round-off of the eigen solvers (2e-11 measured): the same linear model.
        assert!(worst < 1e-8, "{}: {worst:e}", st.cases[k].name);
    }
}

#[test]
fn degov1_case_returns_to_its_operating_point_after_the_trip() {
    // Against the infinite bus the speed returns to nominal, so the droop asks for the initial
    // feedback again: M 0 brings the actuator, and with it Pm, back to Pm0 = 1; M 1 brings the
    // electrical power back to Pe0 = 1 (no stator resistance: Pe0 = Pm0). On the way the
    // governor acts (Pm moves against the speed) and the two feedbacks differ.
    let ir = degov1_study("200 s");
    let st = &ir.studies[0];
    let mut pms = Vec::new();
    for (k, case) in st.cases.iter().enumerate() {
        let out = study::run_case(st, case).expect("runs");
        let col = |name: &str| out.trace.column(st.channels.iter().position(|ch| ch.name == name).expect("recorded"));
        let (dw, pm, pe) = (col("speed(G102_1)"), col("pm(G102_1)"), col("pe(G102_1)"));
        let last = |v: &[f64]| v[v.len() - 1];
        eprintln!("DEGOV1 {}: Δω {:.2e}, Pm {:.8}, Pe {:.8} at 200 s", case.name, last(&dw), last(&pm), last(&pe));
        assert!(last(&dw).abs() < 1e-8, "{}: Δω {}", case.name, last(&dw));
        let settled = if k == 0 { last(&pm) } else { last(&pe) };
        assert!((settled - 1.0).abs() < 1e-6 && (last(&pm) - last(&pe)).abs() < 1e-6, "{}", case.name);
        let moved = pm.iter().fold(0.0f64, |w, p| w.max((p - 1.0).abs()));
        assert!(moved > 5e-4, "{}: the governor acts ({moved:e})", case.name);
        pms.push(pm);
    }
    let apart = pms[0].iter().zip(&pms[1]).fold(0.0f64, |w, (a, b)| w.max((a - b).abs()));
    assert!(apart > 1e-4, "the feedbacks give different responses ({apart:e})");
}

#[test]
fn ggov1_imports_starts_at_rest_and_returns_to_its_droop_point_after_the_trip() {
    // No trace exists (neither PSS/E's nor ANDES 2.0's, which has no GGOV1): the GAST case
    // with a GGOV1 record of typical data. It imports, starts at rest, and against the infinite
    // bus the speed returns to nominal, so the droop line err = Pref − Δω − R·fb = 0 asks for
    // the initial feedback again: Rselect 1 brings Pe back to Pe0 = 1, Rselect −2 the valve
    // and with it Pm back to Pm0 = 1 (no stator resistance: Pe0 = Pm0). Isochronous
    // (Rselect 0) only the speed is fixed: its power is left where the transient put it.
    let module = std::fs::read_to_string("scenarios/validation/psse/ggov1.study").expect("module");
    assert!(module.contains("(4 records converted, 0 not converted)"), "{}", module.lines().nth(2).unwrap_or(""));
    let text = std::fs::read_to_string("scenarios/validation/psse_ggov1.study").expect("study");
    let text = text.replace("simulate 20 s", "simulate 200 s");
    let c = study::check_str("psse_ggov1.study", &text, Path::new("scenarios/validation"));
    let ir = c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)));
    let st = &ir.studies[0];
    for (k, case) in st.cases.iter().enumerate() {
        let compiled = compile::compile(st, case).expect("compiles");
        let mut dae = compiled.dae.clone();
        let mut f = vec![f64::NAN; dae.len()];
        dae.residual(&compiled.z0, &mut f);
        let rest = f.iter().fold(0.0f64, |w, v| w.max(v.abs()));
        assert!(rest < 1e-8, "{}: residual {rest:e} at t = 0", case.name);
        let out = study::run_case(st, case).expect("runs");
        let col = |name: &str| out.trace.column(st.channels.iter().position(|ch| ch.name == name).expect("recorded"));
        let (dw, pm, pe) = (col("speed(G102_1)"), col("pm(G102_1)"), col("pe(G102_1)"));
        let last = |v: &[f64]| v[v.len() - 1];
        let moved = pm.iter().fold(0.0f64, |w, p| w.max((p - 1.0).abs()));
        let nadir = dw.iter().fold(0.0f64, |w, v| w.min(*v));
        eprintln!(
            "GGOV1 {}: residual {rest:.1e} at t = 0, nadir {nadir:.4e} pu, Pm moved {moved:.4e}; at 200 s Δω {:.2e}, Pm {:.9}, Pe {:.9}",
            case.name,
            last(&dw),
            last(&pm),
            last(&pe)
        );
        assert!(last(&dw).abs() < 1e-8, "{}: Δω {}", case.name, last(&dw));
        assert!(moved > 1e-3, "{}: the governor acts ({moved:e})", case.name);
        if k < 2 {
            assert!((last(&pe) - 1.0).abs() < 1e-6 && (last(&pm) - 1.0).abs() < 1e-6, "{}", case.name);
        }
    }
}

#[test]
fn hygov2_imports_starts_at_rest_and_settles_where_its_speed_pi_leaves_it_after_the_trip() {
    // No trace exists (neither PSS/E's nor ANDES 2.0's, which has no HYGOV2): the HYGOV case
    // with a HYGOV2 record of typical data, gate g0 = Pm0/PMAX = 0.8. Against the infinite bus
    // the speed returns to nominal and the governor's integrator rests at ε = 0:
    // Pref − xi − R·g = 0 with Pref = R·g0. Without KI (xi = 0) that is the initial gate again;
    // with KI, xi = KI·∫Δω dt = KI·(δ − δ0)/ωb (dδ/dt = ωb·Δω), so the gate settles at
    // g = g0 − KI·(δ − δ0)/(ωb·R): where the rotor angle the tripped network asks for leaves it.
    // At rest the shaft balances (Pm = Pe, no stator resistance) and Pm = PMAX·g. The slowest
    // mode (the washout's, τ ≈ 34 s) has decayed to below 1e-10 pu by 600 s.
    let module = std::fs::read_to_string("scenarios/validation/psse/hygov2.study").expect("module");
    assert!(module.contains("(4 records converted, 0 not converted)"), "{}", module.lines().nth(2).unwrap_or(""));
    let ir = edited("psse_hygov2.study", |t| t.replace("simulate 20 s", "simulate 600 s"));
    let st = &ir.studies[0];
    let (r, pmax, ki) = (0.05, 1.25, [0.1, 0.0]);
    let wb = 2.0 * std::f64::consts::PI * 60.0;
    for (k, case) in st.cases.iter().enumerate() {
        let (rest, v) = at_rest(&ir, k, &["gate(G102_1)", "pm(G102_1)", "angle(G102_1)"]);
        assert!(
            rest < 1e-8 && (v[0] - 0.8).abs() < 1e-9 && (v[1] - 1.0).abs() < 1e-9,
            "{}: {rest:e}, {v:?}",
            case.name
        );
        let out = study::run_case(st, case).expect("runs");
        let col = |name: &str| out.trace.column(st.channels.iter().position(|ch| ch.name == name).expect("recorded"));
        let (dw, pm, pe, delta, gate) =
            (col("speed(G102_1)"), col("pm(G102_1)"), col("pe(G102_1)"), col("angle(G102_1)"), col("gate(G102_1)"));
        let last = |v: &[f64]| v[v.len() - 1];
        let moved = pm.iter().fold(0.0f64, |w, p| w.max((p - 1.0).abs()));
        let nadir = dw.iter().fold(0.0f64, |w, v| w.min(*v));
        let shift = (last(&delta) - v[2]).to_radians();
        let want = 0.8 - ki[k] * shift / (wb * r);
        eprintln!(
            "HYGOV2 {}: residual {rest:.1e} at t = 0, nadir {nadir:.4e} pu, Pm moved {moved:.4e}; at 600 s Δω {:.2e}, \
             δ − δ0 {shift:.6} rad, gate {:.9} (− want {:.1e}), Pm − PMAX·g {:.1e}, Pm − Pe {:.1e}",
            case.name,
            last(&dw),
            last(&gate),
            last(&gate) - want,
            last(&pm) - pmax * last(&gate),
            last(&pm) - last(&pe)
        );
        assert!(last(&dw).abs() < 1e-8, "{}: Δω {}", case.name, last(&dw));
        assert!(moved > 1e-4, "{}: the governor acts ({moved:e})", case.name);
        assert!((last(&gate) - want).abs() < 1e-9, "{}: gate {} against {want}", case.name, last(&gate));
        assert!((last(&pm) - pmax * last(&gate)).abs() < 1e-9 && (last(&pm) - last(&pe)).abs() < 1e-9, "{}", case.name);
        if k == 0 {
            assert!(last(&gate) - 0.8 > 5e-4, "the speed PI's integral moves the gate ({})", last(&gate));
        }
    }
}

/// PowerSimulationsDynamics' eigenvalues of the PIDGOV benchmark case (its
/// `test/results/results_eigenvalues.jl`, `test58_eigvals_PowerFlag` and `…_GateFlag`): GENROU's
/// six modes, SEXS's two and the governor's seven, without the infinite bus.
#[allow(clippy::unreadable_literal)]
const PSID_PIDGOV_FLAG0: [(f64, f64); 15] = [
    (-99.99999037034084, 0.0),
    (-41.17481961789709, 0.0),
    (-38.789855128930164, 0.0),
    (-5.647427439841257, 0.0),
    (-3.8982943228132214, -1.5754284098308229),
    (-3.8982943228132214, 1.5754284098308229),
    (-2.000000000000001, 0.0),
    (-0.9492553729947647, 0.0),
    (-0.8686675700247483, -8.496111510550772),
    (-0.8686675700247483, 8.496111510550772),
    (-0.28282148961179976, -1.1097759323927108),
    (-0.28282148961179976, 1.1097759323927108),
    (-0.1975067616652887, -0.17956822187766),
    (-0.1975067616652887, 0.17956822187766),
    (-0.11697960134622151, 0.0),
];
#[allow(clippy::unreadable_literal)]
const PSID_PIDGOV_FLAG1: [(f64, f64); 15] = [
    (-100.00010646060846, 0.0),
    (-41.17482850153586, 0.0),
    (-38.789870976223455, 0.0),
    (-5.718238174509167, 0.0),
    (-3.7935658880265133, 0.0),
    (-2.0454156913133885, 0.0),
    (-1.9999999999999976, 0.0),
    (-1.2228555790477964, -0.7200047656459937),
    (-1.2228555790477964, 0.7200047656459937),
    (-0.9655206559688869, 0.0),
    (-0.9001334037955144, -8.447836359367825),
    (-0.9001334037955144, 8.447836359367825),
    (-0.19849913626541832, -0.17939599481963514),
    (-0.19849913626541832, 0.17939599481963514),
    (-0.04238523317744444, 0.0),
];

/// A validation study, its text changed by `edit`.
fn edited(file: &str, edit: impl Fn(String) -> String) -> freqstudy::ir::Ir {
    let text = edit(std::fs::read_to_string(Path::new("scenarios/validation").join(file)).expect("study"));
    let c = study::check_str(file, &text, Path::new("scenarios/validation"));
    c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)))
}

/// Case `k` of the study starts at rest: the largest residual at the initial point, and the
/// initial values of the channels named.
fn at_rest(ir: &freqstudy::ir::Ir, k: usize, channels: &[&str]) -> (f64, Vec<f64>) {
    let st = &ir.studies[0];
    let c = compile::compile(st, &st.cases[k]).expect("compiles");
    let mut dae = c.dae.clone();
    let mut f = vec![f64::NAN; dae.len()];
    dae.residual(&c.z0, &mut f);
    let rest = f.iter().fold(0.0f64, |w, v| w.max(v.abs()));
    let value = |name: &str| c.z0[c.channels[st.channels.iter().position(|ch| ch.name == name).expect("recorded")]];
    (rest, channels.iter().map(|n| value(n)).collect())
}

/// The largest distance from a mode of `want` to the nearest of case `k`'s modes (zero modes,
/// the infinite bus's, left out), after checking that there are as many.
fn modes_against(ir: &freqstudy::ir::Ir, k: usize, want: &[(f64, f64)]) -> f64 {
    let st = &ir.studies[0];
    let e = study::eig_case(st, k).expect("linearises");
    let modes: Vec<(f64, f64)> = e.modes.iter().filter(|m| m.re.hypot(m.im) > 1e-9).map(|m| (m.re, m.im)).collect();
    assert_eq!(modes.len(), want.len(), "{}: {modes:?}", st.cases[k].name);
    want.iter()
        .map(|w| modes.iter().map(|m| (m.0 - w.0).hypot(m.1 - w.1)).fold(f64::INFINITY, f64::min))
        .fold(0.0, f64::max)
}

#[test]
fn pidgov_case_starts_at_rest_with_the_modes_of_another_tool() {
    // No trace is published (PowerSimulationsDynamics' test has its comparison commented
    // out): the imported case must start where that tool starts it (δ0 = 0.9158416 rad, gate
    // 0.95, Pm0 = 0.7) and linearise to its eigenvalues, for both feedbacks. Its realisation
    // of the blocks is the same (a PI and a high-pass filter through Ta lags, a rate-limited
    // integrating gate servo), so the modes agree to the eigen solvers' round-off.
    let ir = edited("psse_pidgov.study", |t| t);
    for (k, want) in [&PSID_PIDGOV_FLAG0[..], &PSID_PIDGOV_FLAG1[..]].into_iter().enumerate() {
        let (rest, v) = at_rest(&ir, k, &["angle(G102_1)", "gate(G102_1)", "pm(G102_1)"]);
        let name = &ir.studies[0].cases[k].name;
        eprintln!("PIDGOV {name}: residual {rest:.1e}, δ0 {:.10} rad, gate {}, Pm {}", v[0].to_radians(), v[1], v[2]);
        assert!(rest < 1e-8 && (v[0].to_radians() - 0.915_841_602_073_749_4).abs() < 1e-6, "{name}: {rest:e}, {v:?}");
        assert!((v[1] - 0.95).abs() < 1e-9 && (v[2] - 0.7).abs() < 1e-9, "{name}: {v:?}");
        let worst = modes_against(&ir, k, want);
        // The governor is what matches: without its derivative gain the modes move by far more.
        let twin = edited("psse_pidgov.study", |t| {
            t.replace("feedback\"\n", "feedback\" { governor G102_1 { Kd 0 s } }\n")
                .replace("{ FLAG 1 }", "{ FLAG 1  Kd 0 s }")
        });
        let off = modes_against(&twin, k, want);
        eprintln!("PIDGOV {name}: max |λ − λ_PSID| {worst:.2e}, with Kd = 0 {off:.2e}");
        assert!(worst < 1e-8, "{name}: {worst:e}");
        assert!(off > 1e-2 && off > 1e6 * worst, "{name}: {worst:e} / {off:e}");
    }
}

#[test]
fn pidgov_case_returns_to_its_operating_point_after_the_trip() {
    // Against the infinite bus the speed returns to nominal, so the droop asks for the initial
    // feedback again: FLAG 0 the electrical power Pe0 = 0.7, FLAG 1 the gate 0.95 (and with
    // it Pm0 = 0.7). On the way the governor acts and the two feedbacks differ.
    let ir = edited("psse_pidgov.study", |t| t.replace("simulate 20 s", "simulate 200 s"));
    let st = &ir.studies[0];
    let mut pms = Vec::new();
    for case in &st.cases {
        let out = study::run_case(st, case).expect("runs");
        let col = |name: &str| out.trace.column(st.channels.iter().position(|ch| ch.name == name).expect("recorded"));
        let (dw, pm, pe, gate) = (col("speed(G102_1)"), col("pm(G102_1)"), col("pe(G102_1)"), col("gate(G102_1)"));
        let last = |v: &[f64]| v[v.len() - 1];
        eprintln!(
            "PIDGOV {}: Δω {:.2e}, Pm {:.8}, Pe {:.8}, gate {:.8} at 200 s",
            case.name,
            last(&dw),
            last(&pm),
            last(&pe),
            last(&gate)
        );
        assert!(last(&dw).abs() < 1e-7, "{}: Δω {}", case.name, last(&dw));
        assert!((last(&pm) - 0.7).abs() < 1e-5 && (last(&gate) - 0.95).abs() < 1e-5, "{}", case.name);
        let moved = pm.iter().fold(0.0f64, |w, p| w.max((p - 0.7).abs()));
        assert!(moved > 5e-4, "{}: the governor acts ({moved:e})", case.name);
        pms.push(pm);
    }
    let apart = pms[0].iter().zip(&pms[1]).fold(0.0f64, |w, (a, b)| w.max((a - b).abs()));
    assert!(apart > 1e-4, "the feedbacks give different responses ({apart:e})");
}

#[test]
fn wpidhy_case_starts_where_another_tool_starts_it() {
    // No trace is published. The case must start at rest where PowerSimulationsDynamics
    // starts it: δ0 = 0.9158416 rad, the gate 0.74174419 its table gives for Pm0 = 0.7
    // (its `x_g6`), the water column's state 3·Pm0 = 2.1 (its `x_g7`). Its modes are not
    // compared: that tool integrates the output of the gate servo's lag (its gate is the
    // integral of the filtered PID output), where PSS/E's drawing differentiates it, limits
    // the rate and integrates (docs/models.md, WPIDHY), a different linear model.
    let ir = edited("psse_wpidhy.study", |t| t);
    let (rest, v) = at_rest(&ir, 0, &["angle(G102_1)", "gate(G102_1)", "pm(G102_1)"]);
    eprintln!("WPIDHY: residual {rest:.1e}, δ0 {:.10} rad, gate {:.12}, Pm {}", v[0].to_radians(), v[1], v[2]);
    assert!(rest < 1e-8 && (v[0].to_radians() - 0.915_841_602_073_749_4).abs() < 1e-6, "{rest:e}, {v:?}");
    assert!((v[1] - 0.741_744_186_046_511_5).abs() < 1e-9 && (v[2] - 0.7).abs() < 1e-9, "{v:?}");
}

#[test]
fn ieeest_on_a_genrou_with_sexs_without_and_with_its_filter() {
    // The reference's own tolerance for these traces is 1e-2 on EFD and V102.
    for (case, trace) in
        [("nofilt", "IEEEST/IEEEST_SEXS_RESULTS_NOFILT.csv"), ("filt", "IEEEST/IEEEST_SEXS_RESULTS_FILT.csv")]
    {
        let columns = [col(1, "efd(G102_1)", EFD), col(2, "voltage(B102)", EFD)];
        assert_within("psse_ieeest.study", case, trace, &columns);
    }
    // The stabiliser is what matches: the same case with its gain near zero misses by more.
    let columns = [col(1, "efd(G102_1)", EFD)];
    let with = worst_errors("psse_ieeest.study", "nofilt", "IEEEST/IEEEST_SEXS_RESULTS_NOFILT.csv", &columns)[0];
    let text = std::fs::read_to_string("scenarios/validation/psse_ieeest.study").expect("study");
    let text = text
        .replace("    case nofilt \"IEEEST without filter\"", "    case nofilt { stabiliser G102_1 { KS 0.000001 } }");
    let c = study::check_str("psse_ieeest.study", &text, Path::new("scenarios/validation"));
    let ir = c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)));
    let without = worst_errors_of(&ir, "no stabiliser", "nofilt", "IEEEST/IEEEST_SEXS_RESULTS_NOFILT.csv", &columns)[0];
    eprintln!("IEEEST EFD error {with:.3e}, with KS ≈ 0 {without:.3e}");
    assert!(without > 10.0 * with, "{with:.3e} / {without:.3e}");
}

#[test]
fn stab1_on_a_genrou_with_sexs_after_a_voltage_reference_step() {
    // 1e-3 pu on V1 and Δω, the reference's tolerance. The module runs at 60 Hz, PSS/E's base
    // frequency for this trace (the RAW file's 50 Hz misses V1 by 1e-2; docs/validation.md).
    let columns = [col(1, "voltage(B1)", PU), col(2, "speed(G1_1)", PU)];
    assert_within("psse_stab1.study", "base", "STAB1/results_PSSe.csv", &columns);
}

/// The PSS2A/PSS2B/PSS2C traces' accuracy (reference README): P gen 5e-3 pu, V1 2e-3 pu and
/// ω 1e-4 pu (the trace's ω is 1 + Δω).
fn pss2_columns() -> [Column; 3] {
    [
        col(1, "pe(G1_1)", 5e-3),
        col(2, "voltage(B1)", 2e-3),
        Column { reference: 3, channel: "speed(G1_1)", tol: 1e-4, offset: 1.0 },
    ]
}

#[test]
fn pss2a_on_a_genrou_with_sexs_after_a_voltage_reference_step() {
    assert_within("psse_pss2a.study", "base", "PSS2A/results_PSSe.csv", &pss2_columns());
}

#[test]
fn pss2b_with_its_input_limits_after_a_voltage_reference_step() {
    // The limits on both inputs act (the power's band is 0.895 to 0.915 pu around 0.9): the
    // same run misses the PSS2A trace by 1.7e-2 pu on P (docs/validation.md).
    assert_within("psse_pss2b.study", "base", "PSS2B/results_PSSe.csv", &pss2_columns());
}

#[test]
fn pss2c_with_its_output_switched_by_the_power_after_a_voltage_reference_step() {
    assert_within("psse_pss2c.study", "base", "PSS2C/results_PSSe.csv", &pss2_columns());
    // The switch is what matches: the power falls below PSSOFF (0.885 pu) at 1.6 s and the
    // output is off until it is back above PSSON (0.895 pu). Kept on (thresholds far below any
    // power, PSS2C is then PSS2B: T12 = T13), the same case misses the trace by 1.2e-2 pu on P,
    // as the PSS2B trace does.
    let columns = pss2_columns();
    let with = worst_errors("psse_pss2c.study", "base", "PSS2C/results_PSSe.csv", &columns)[0];
    let text = std::fs::read_to_string("scenarios/validation/psse_pss2c.study").expect("study");
    let text = text.replace(
        "    simulate 20 s step 5 ms\n",
        "    simulate 20 s step 5 ms\n    case always_on { stabiliser G1_1 { PSSON -999  PSSOFF -1000 } }\n",
    );
    let c = study::check_str("psse_pss2c.study", &text, Path::new("scenarios/validation"));
    let ir = c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)));
    let on = worst_errors_of(&ir, "always on", "always_on", "PSS2C/results_PSSe.csv", &columns)[0];
    let pss2b = worst_errors("psse_pss2b.study", "base", "PSS2C/results_PSSe.csv", &columns)[0];
    eprintln!("PSS2C P error {with:.3e}; output always on {on:.3e}; PSS2B {pss2b:.3e}");
    assert!(on > 10.0 * with && (on - pss2b).abs() < 1e-6, "{with:.3e} / {on:.3e} / {pss2b:.3e}");
}

/// The accuracy the reference's README states for the RENA traces: the 2-norm of the error over
/// the trace's samples (t⁻ kept at the event), 1e-2 pu on P, Q, V and 1e-2 rad on θ103 − θ102.
const RENA_NORM: f64 = 1e-2;

/// A simulated case: its channels' names, the times and one column per channel.
struct Run {
    names: Vec<String>,
    t: Vec<f64>,
    columns: Vec<Vec<f64>>,
}

impl Run {
    fn of(ir: &freqstudy::ir::Ir, case: &str) -> Run {
        let st = &ir.studies[0];
        let k = st.cases.iter().position(|c| c.name == case).expect("case");
        let compiled = compile::compile(st, &st.cases[k]).expect("compiles");
        let mut dae = compiled.dae;
        let out = solver::simulate(&mut dae, &compiled.z0, &compiled.schedule, &compiled.channels, compiled.options)
            .unwrap_or_else(|f| panic!("{case}: {:?} at t = {}", f.kind, f.t));
        let columns = (0..st.channels.len()).map(|j| out.trace.column(j)).collect();
        Run { names: st.channels.iter().map(|c| c.name.clone()).collect(), t: out.trace.t.clone(), columns }
    }

    /// `Σ weight·channel` at time `t`.
    fn at(&self, combination: &[(&str, f64)], t: f64) -> f64 {
        combination
            .iter()
            .map(|(name, w)| {
                let j = self.names.iter().position(|n| n == name).expect("channel recorded");
                w * at(&self.t, &self.columns[j], t)
            })
            .sum()
    }

    /// The errors `scale·(ours − reference column)` at the reference's times.
    fn errors(&self, reference: &[(f64, Vec<f64>)], column: usize, ours: &[(&str, f64)], scale: f64) -> Vec<f64> {
        reference.iter().map(|(t, row)| scale * (self.at(ours, *t) - row[column - 1])).collect()
    }
}

fn two_norm(e: &[f64]) -> f64 {
    e.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn checked(file: &str, text: Option<&str>) -> freqstudy::ir::Ir {
    let c = match text {
        Some(text) => study::check_str(file, text, Path::new("scenarios/validation")),
        None => study::check(Path::new("scenarios/validation").join(file).as_path()),
    };
    c.ir.unwrap_or_else(|| panic!("{file} does not check:\n{}", render_all(&c.diags, &c.sources)))
}

/// RENA's compared columns: name, reference column, our channels (a combination), scale to
/// the tolerance's unit.
type Compared = (&'static str, usize, &'static [(&'static str, f64)], f64);

const RENA_PQV: [Compared; 3] = [
    ("P103", 1, &[("pe(G103_1)", 1.0)], 1.0),
    ("Q103", 2, &[("qe(G103_1)", 1.0)], 1.0),
    ("V103", 3, &[("voltage(B103)", 1.0)], 1.0),
];
const DEG: f64 = std::f64::consts::PI / 180.0;
const RENA_ANGLE_V: [Compared; 2] = [
    ("θ103 − θ102", 1, &[("angle(B103)", 1.0), ("angle(B102)", -1.0)], DEG),
    ("V103", 2, &[("voltage(B103)", 1.0)], 1.0),
];

/// The 2-norm of each compared column's error, printed with the largest error.
fn rena_norms(ir: &freqstudy::ir::Ir, label: &str, case: &str, trace: &str, compared: &[Compared]) -> Vec<f64> {
    let run = Run::of(ir, case);
    let reference = reference(trace);
    compared
        .iter()
        .map(|(name, column, ours, scale)| {
            let e = run.errors(&reference, *column, ours, *scale);
            let worst = e.iter().fold(0.0f64, |w, x| w.max(x.abs()));
            let norm = two_norm(&e);
            eprintln!("{label} {case} {name}: 2-norm {norm:.3e} (tolerance {RENA_NORM:.0e}), worst {worst:.3e}");
            norm
        })
        .collect()
}

fn assert_rena(file: &str, case: &str, trace: &str, compared: &[Compared]) -> Vec<f64> {
    let norms = rena_norms(&checked(file, None), file, case, trace, compared);
    for ((name, ..), n) in compared.iter().zip(&norms) {
        assert!(*n <= RENA_NORM, "{file} {case} {name}: 2-norm {n:.4e} > {RENA_NORM:.0e}");
    }
    norms
}

#[test]
fn rena_default_and_frequency_flags_on_an_ideal_source() {
    let default = assert_rena("psse_rena.study", "default", "RENA/TEST_RENA_DEFAULT_FLAGS.csv", &RENA_PQV);
    assert_rena("psse_rena.study", "freq", "RENA/TEST_RENA_FREQ_FLAG.csv", &RENA_PQV);
    // REPCA1's active power loop (FFLAG 1) pulls P back to its reference after the trip where
    // the default flags let it follow Pord/Vf: the difference of the two cases is the trace's.
    let ir = checked("psse_rena.study", None);
    let (with, without) = (Run::of(&ir, "freq"), Run::of(&ir, "default"));
    let (rf, rd) = (reference("RENA/TEST_RENA_FREQ_FLAG.csv"), reference("RENA/TEST_RENA_DEFAULT_FLAGS.csv"));
    let p = [("pe(G103_1)", 1.0)];
    let theirs: Vec<f64> = rf.iter().zip(&rd).map(|((_, f), (_, d))| f[0] - d[0]).collect();
    let mismatch: Vec<f64> =
        rf.iter().zip(&theirs).map(|((t, _), d)| with.at(&p, *t) - without.at(&p, *t) - d).collect();
    let (effect, miss) = (two_norm(&theirs), two_norm(&mismatch));
    eprintln!("RENA FFLAG effect on P: trace 2-norm {effect:.3e}, ours misses it by {miss:.3e}");
    assert!(effect > 1e-3 && miss < 0.25 * effect, "{effect:.3e} / {miss:.3e}");
    // The controls are what matches: without them (the converter's commands held) P misses by
    // far more than the models do.
    let text = std::fs::read_to_string("scenarios/validation/psse/rena.study").expect("module");
    let start = text.find("    electrical reecb1").expect("an electrical block");
    let end = text[start..].find("\n}").map(|k| start + k).expect("the generator's end");
    let held = format!("{}{}", &text[..start], &text[end + 1..]);
    let study = std::fs::read_to_string("scenarios/validation/psse_rena.study").expect("study");
    let study = study.replace("use \"psse/rena.study\"", "").replace(" { plant G103_1 { FFLAG 1 } }", "");
    let off = checked("psse_rena.study", Some(&format!("{held}\n{study}")));
    let off = rena_norms(&off, "held commands", "default", "RENA/TEST_RENA_DEFAULT_FLAGS.csv", &RENA_PQV);
    assert!(off[0] > 10.0 * default[0], "P: {:.3e} / {:.3e}", default[0], off[0]);
}

#[test]
fn rena_voltage_control_with_and_without_reecb1_vflag() {
    let mut with = Vec::new();
    for case in ["vflag1", "vflag0"] {
        with = assert_rena("psse_rena_ref.study", case, "RENA/TEST_RENA_NOFREQ_REF_FLAG.csv", &RENA_ANGLE_V);
    }
    // REPCA1's voltage control brings V103 back to 1.015 pu; in reactive power control
    // (REFFLAG 0) it stays up after the trip and misses the trace by far more.
    let text = std::fs::read_to_string("scenarios/validation/psse_rena_ref.study").expect("study");
    let text = text.replace("case vflag1 \"REECB1 VFLAG 1\"", "case vflag1 { plant G103_1 { REFFLAG 0 } }");
    let ir = checked("psse_rena_ref.study", Some(&text));
    let off = rena_norms(&ir, "REFFLAG 0", "vflag1", "RENA/TEST_RENA_NOFREQ_REF_FLAG.csv", &RENA_ANGLE_V);
    assert!(off[1] > 10.0 * with[1], "V: {:.3e} / {:.3e}", with[1], off[1]);
}

#[test]
fn dera1_on_an_ideal_source_with_frequency_flags_0_and_1() {
    // The reference's tolerances: 1e-1 pu on V102, 1e-1 rad on θ102. The two traces are the same
    // sample for sample: the ideal source holds the frequency inside the droop's deadband. The
    // whole response is 5e-3 pu and 0.05 rad, inside those tolerances, so the errors are also
    // held to 1e-3 pu and 1e-2 rad, the accuracy the reference's own tool reaches.
    let columns = [col(1, "voltage(B102)", 1e-1), col(2, "angle(B102)", ANGLE_MACHINE)];
    let mut own = Vec::new();
    for (case, trace) in [("flag0", "DERA/dera_freqflag0.csv"), ("flag1", "DERA/dera_freqflag1.csv")] {
        assert_within("psse_dera1.study", case, trace, &columns);
        let w = worst_errors("psse_dera1.study", case, trace, &columns);
        assert!(w[0] < 1e-3 && w[1] < 1e-2 / DEG, "{case}: {w:?}");
        own.push(w);
    }
    // The reactive path is what matches: with the voltage error's deadband closed (dbd1 = dbd2
    // = 0), the Kqv injection acts after the trip and V102 misses the trace by far more.
    let text = std::fs::read_to_string("scenarios/validation/psse_dera1.study").expect("study");
    let text = text.replace(
        "case flag1 \"FREQFLAG 1\" { machine G102_1 { FREQFLAG 1 } }",
        "case twin { machine G102_1 { dbd1 0  dbd2 0 } }",
    );
    let c = study::check_str("psse_dera1.study", &text, Path::new("scenarios/validation"));
    let ir = c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)));
    let twin = worst_errors_of(&ir, "Kqv active", "twin", "DERA/dera_freqflag0.csv", &columns);
    eprintln!("DERA1 V102: error {:.3e}, with the Kqv injection active {:.3e}", own[0][0], twin[0]);
    assert!(twin[0] > 10.0 * own[0][0], "{own:?} / {twin:?}");
}

#[test]
fn exst1_on_a_gensal_with_hygov_after_a_line_trip() {
    // The reference's tolerance: 1e-3 pu on V2, V3 and Δω. EFD carries no tolerance in the
    // source test of this trace; 5e-2 pu is its tolerance for the same system with ESST1A.
    let columns =
        [col(2, "voltage(B2)", PU), col(3, "voltage(B3)", PU), col(5, "speed(G2_1)", PU), col(6, "efd(G2_1)", 5e-2)];
    assert_within("psse_exst1.study", "base", "EXST1/results_PSSe.csv", &columns);
    // The exciter is what matches: the same data without its lead–lag (TC = TB = 0, the full
    // gain KA at once) misses the voltages and the speed by far more.
    let own = worst_errors("psse_exst1.study", "base", "EXST1/results_PSSe.csv", &columns[..3]);
    let text = std::fs::read_to_string("scenarios/validation/psse_exst1.study").expect("study");
    let text = text.replace("study exst1 {", "study exst1 {\n    case twin { exciter G2_1 { TC 0 s  TB 0 s } }");
    let c = study::check_str("psse_exst1.study", &text, Path::new("scenarios/validation"));
    let ir = c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)));
    let twin = worst_errors_of(&ir, "without lead–lag", "twin", "EXST1/results_PSSe.csv", &columns[..3]);
    for ((c, own), twin) in columns.iter().zip(&own).zip(&twin) {
        eprintln!("EXST1 {}: error {own:.3e}, without its lead–lag {twin:.3e}", c.channel);
    }
    assert!(twin[0] > 10.0 * own[0] && twin[2] > 10.0 * own[2], "{own:?} / {twin:?}");
}

#[test]
fn esst1a_on_a_gensal_with_hygov_after_a_line_trip() {
    // The reference's tolerances: 1e-3 pu on V2, V3 and ω (1 + Δω), 5e-2 pu on EFD.
    let speed = Column { reference: 3, channel: "speed(G2_1)", tol: PU, offset: 1.0 };
    let columns = [col(1, "voltage(B2)", PU), col(2, "voltage(B3)", PU), speed, col(4, "efd(G2_1)", 5e-2)];
    assert_within("psse_esst1a.study", "base", "ESST1A/results_PSSe.csv", &columns);
    // The exciter is what matches: the same data without its second lead–lag (TC1 = TB1 = 0)
    // misses the voltages by far more.
    let own = worst_errors("psse_esst1a.study", "base", "ESST1A/results_PSSe.csv", &columns);
    let text = std::fs::read_to_string("scenarios/validation/psse_esst1a.study").expect("study");
    let text = text.replace("study esst1a {", "study esst1a {\n    case twin { exciter G2_1 { TC1 0 s  TB1 0 s } }");
    let c = study::check_str("psse_esst1a.study", &text, Path::new("scenarios/validation"));
    let ir = c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)));
    let twin = worst_errors_of(&ir, "one lead–lag", "twin", "ESST1A/results_PSSe.csv", &columns);
    for ((c, own), twin) in columns.iter().zip(&own).zip(&twin) {
        eprintln!("ESST1A {}: error {own:.3e}, without its second lead–lag {twin:.3e}", c.channel);
    }
    assert!(twin[0] > 10.0 * own[0] && twin[3] > 10.0 * own[3], "{own:?} / {twin:?}");
}

/// `(t, row)` of an ANDES trace of validation/andes/exciters.py (a header, then t and the
/// channels), without the rows inside ANDES's event step (t⁻ at 0.9999 s, the event at 1 s and
/// its 0.1 ms step after it: our trace has the event's two rows at 1 s instead).
fn andes_reference(path: &str) -> Vec<(f64, Vec<f64>)> {
    let text = std::fs::read_to_string(Path::new("tests/reference/andes").join(path)).expect("reference trace");
    text.lines()
        .skip(1)
        .map(|line| line.split(',').map(|x| x.trim().parse().expect("number")).collect::<Vec<f64>>())
        .filter(|v| !(0.9999 - 1e-9..1.001).contains(&v[0]))
        .map(|v| (v[0], v[1..].to_vec()))
        .collect()
}

/// The worst error of each of Δω, Efd and V102 of case `ir` against an ANDES trace.
fn andes_errors(ir: &freqstudy::ir::Ir, trace: &str) -> [f64; 3] {
    let st = &ir.studies[0];
    let compiled = compile::compile(st, &st.cases[0]).expect("compiles");
    let mut dae = compiled.dae;
    let out = solver::simulate(&mut dae, &compiled.z0, &compiled.schedule, &compiled.channels, compiled.options)
        .unwrap_or_else(|f| panic!("{trace}: {:?} at t = {}", f.kind, f.t));
    let reference = andes_reference(trace);
    ["speed(G102_1)", "efd(G102_1)", "voltage(B102)"].map(|name| {
        let j = st.channels.iter().position(|ch| ch.name == name).expect("channel recorded");
        let k = ["speed(G102_1)", "efd(G102_1)", "voltage(B102)"].iter().position(|n| *n == name).expect("column");
        let ys = out.trace.column(j);
        reference.iter().map(|(t, row)| (at(&out.trace.t, &ys, *t) - row[k]).abs()).fold(0.0, f64::max)
    })
}

#[test]
fn esst3a_with_st2cut_and_esdc2a_against_andes_after_a_line_trip() {
    // No PSS/E trace of these models is at hand: ANDES 2.0 is the peer (docs/validation.md).
    // Tolerances: the reference README's 1e-3 pu on speed and voltage, 1e-2 pu on EFD.
    let tol = [PU, EFD, PU];
    let mut errors = Vec::new();
    for (file, trace) in
        [("andes_esst3a_st2cut.study", "exciters_esst3a_st2cut.csv"), ("andes_esdc2a.study", "exciters_esdc2a.csv")]
    {
        let e = andes_errors(&checked(file, None), trace);
        eprintln!("{file}: Δω {:.3e}, Efd {:.3e}, V102 {:.3e} pu against ANDES", e[0], e[1], e[2]);
        for k in 0..3 {
            assert!(e[k] <= tol[k], "{file}: column {k} error {:.4e} > {:.1e}", e[k], tol[k]);
        }
        errors.push(e);
    }
    // The stabiliser is what matches: with its gain near zero the field voltage misses by more.
    let text = std::fs::read_to_string("scenarios/validation/andes_esst3a_st2cut.study").expect("study");
    let inline = std::fs::read_to_string("scenarios/validation/andes/esst3a_st2cut.study").expect("module");
    let text = text.replace("use \"andes/esst3a_st2cut.study\"", &inline.replace("K1 10\n", "K1 0.00001\n"));
    assert!(text.contains("K1 0.00001\n"), "the module's ST2CUT gain");
    let without = andes_errors(&checked("andes_esst3a_st2cut.study", Some(&text)), "exciters_esst3a_st2cut.csv");
    eprintln!("ESST3A with ST2CUT's K1 ≈ 0: Efd {:.3e}, Δω {:.3e}", without[1], without[0]);
    assert!(without[1] > 10.0 * errors[0][1], "{:?} / {without:?}", errors[0]);
}

#[test]
fn scrx_solid_fed_against_andes_after_a_line_trip() {
    // ANDES reads SCRX as its SEXS, which is SCRX solid fed (CSWITCH 1) without the discharge
    // resistor (rc/rfd 0), the benchmark's ThreeBus_SCRX.dyr data (docs/validation.md, SCRX).
    let tol = [PU, EFD, PU];
    let e = andes_errors(&checked("andes_scrx.study", None), "exciters_scrx.csv");
    eprintln!("andes_scrx.study: Δω {:.3e}, Efd {:.3e}, V102 {:.3e} pu against ANDES", e[0], e[1], e[2]);
    for k in 0..3 {
        assert!(e[k] <= tol[k], "column {k} error {:.4e} > {:.1e}", e[k], tol[k]);
    }
    // The supply is what matches: the same exciter bus fed (its output times vt) misses by more.
    let text = std::fs::read_to_string("scenarios/validation/andes_scrx.study").expect("study");
    let inline = std::fs::read_to_string("scenarios/validation/andes/scrx.study").expect("module");
    let twin = inline.replace("CSWITCH 1 ", "CSWITCH 0 ");
    assert_ne!(twin, inline, "the module's CSWITCH");
    let text = text.replace("use \"andes/scrx.study\"", &twin);
    let wrong = andes_errors(&checked("andes_scrx.study", Some(&text)), "exciters_scrx.csv");
    eprintln!("SCRX bus fed instead: Δω {:.3e}, Efd {:.3e}, V102 {:.3e}", wrong[0], wrong[1], wrong[2]);
    assert!(wrong[1] > 10.0 * e[1], "{e:?} / {wrong:?}");
}

#[test]
fn exac1_against_andes_after_a_line_trip() {
    // The PSS/E benchmark folder of EXAC1 has case data but no trace: ANDES 2.0 is the peer, on
    // the three-bus system with the benchmark's EXAC1 data (docs/validation.md).
    let tol = [PU, EFD, PU];
    let e = andes_errors(&checked("andes_exac1.study", None), "exciters_exac1.csv");
    eprintln!("andes_exac1.study: Δω {:.3e}, Efd {:.3e}, V102 {:.3e} pu against ANDES", e[0], e[1], e[2]);
    for k in 0..3 {
        assert!(e[k] <= tol[k], "column {k} error {:.4e} > {:.1e}", e[k], tol[k]);
    }
    // The rectifier is what matches: the same exciter without its commutation (KC 0) misses.
    let text = std::fs::read_to_string("scenarios/validation/andes_exac1.study").expect("study");
    let inline = std::fs::read_to_string("scenarios/validation/andes/exac1.study").expect("module");
    let twin = inline.replace("KC 1\n", "KC 0\n");
    assert_ne!(twin, inline, "the module's KC");
    let text = text.replace("use \"andes/exac1.study\"", &twin);
    let wrong = andes_errors(&checked("andes_exac1.study", Some(&text)), "exciters_exac1.csv");
    eprintln!("EXAC1 with KC 0: Δω {:.3e}, Efd {:.3e}, V102 {:.3e}", wrong[0], wrong[1], wrong[2]);
    assert!(wrong[1] > 10.0 * e[1], "{e:?} / {wrong:?}");
}

#[test]
fn esst4b_against_andes_after_a_line_trip() {
    // No PSS/E trace of ESST4B is at hand: ANDES 2.0 is the peer, on the three-bus system with
    // the PSS/E manual's example data (docs/validation.md).
    let tol = [PU, EFD, PU];
    let e = andes_errors(&checked("andes_esst4b.study", None), "exciters_esst4b.csv");
    eprintln!("andes_esst4b.study: Δω {:.3e}, Efd {:.3e}, V102 {:.3e} pu against ANDES", e[0], e[1], e[2]);
    for k in 0..3 {
        assert!(e[k] <= tol[k], "column {k} error {:.4e} > {:.1e}", e[k], tol[k]);
    }
    // The inner field-current regulator is what matches: the same exciter with its integral
    // gain ten times smaller misses.
    let text = std::fs::read_to_string("scenarios/validation/andes_esst4b.study").expect("study");
    let inline = std::fs::read_to_string("scenarios/validation/andes/esst4b.study").expect("module");
    let twin = inline.replace("KIM 0.2\n", "KIM 0.02\n");
    assert_ne!(twin, inline, "the module's KIM");
    let text = text.replace("use \"andes/esst4b.study\"", &twin);
    let wrong = andes_errors(&checked("andes_esst4b.study", Some(&text)), "exciters_esst4b.csv");
    eprintln!("ESST4B with KIM 0.02: Δω {:.3e}, Efd {:.3e}, V102 {:.3e}", wrong[0], wrong[1], wrong[2]);
    assert!(wrong[1] > 10.0 * e[1], "{e:?} / {wrong:?}");
}

#[test]
fn csvgn1_holds_its_bus_voltage_after_a_load_step() {
    // The reference's tolerance: 1e-3 pu on V1, V2 and V3.
    let columns = [col(1, "voltage(B1)", PU), col(2, "voltage(B2)", PU), col(3, "voltage(B3)", PU)];
    assert_within("psse_csvgn1.study", "base", "CSVGN1/results_PSSe.csv", &columns);
    // The regulator is what matches: with a gain of 0.01 instead of 20 the susceptance hardly
    // moves, and V3 misses the trace by far more.
    let own = worst_errors("psse_csvgn1.study", "base", "CSVGN1/results_PSSe.csv", &columns);
    let module = std::fs::read_to_string("scenarios/validation/psse/csvgn1.study").expect("module");
    let study = std::fs::read_to_string("scenarios/validation/psse_csvgn1.study").expect("study");
    let text = format!(
        "{}\n{}",
        module.replacen("        K 20\n", "        K 0.01\n", 1),
        study.replace("use \"psse/csvgn1.study\"", "")
    );
    let held = worst_errors_of(
        &checked("psse_csvgn1.study", Some(&text)),
        "held",
        "base",
        "CSVGN1/results_PSSe.csv",
        &columns,
    );
    eprintln!("CSVGN1 V3: error {:.3e}, with K 0.01 {:.3e}", own[2], held[2]);
    assert!(held[2] > 10.0 * own[2], "{own:?} / {held:?}");
}

#[test]
fn multigen_imports_every_record_and_settles_on_the_droop_of_its_gas_turbines() {
    // No trace is published for this case. Every DYR record converts; after the 664 MW plant
    // SW trips, each GAST unit (R 0.33 on its rating, no load limit reached) takes
    // S·|Δω|/R of the loss within 1 % by 20 s, and generation meets the 4700 MW load (lossless
    // lines) to the power flow's accuracy.
    let module = std::fs::read_to_string("scenarios/validation/psse/multigen.study").expect("module");
    assert!(module.contains("(26 records converted, 0 not converted)"), "{}", module.lines().nth(2).unwrap_or(""));
    let c = study::check(Path::new("scenarios/validation/psse_multigen.study"));
    let Some(ir) = c.ir else { panic!("{}", render_all(&c.diags, &c.sources)) };
    let run = Run::of(&ir, "base");
    let end = *run.t.last().expect("a trace");
    let ratings = [
        ("G101_1", 100.0),
        ("G102_EG", 2292.0),
        ("G102_RG", 5451.0),
        ("G102_SG", 4110.0),
        ("G102_WG", 5817.0),
        ("G102_ND", 100.0),
        ("G102_SH", 1460.0),
        ("G102_S", 1146.0),
        ("G102_SW", 3210.0),
    ];
    let pe_mw = |t: f64| ratings.iter().map(|(g, s)| run.at(&[(&format!("pe({g})"), *s)], t)).sum::<f64>();
    let (before, after) = (pe_mw(0.0), pe_mw(end));
    eprintln!("MultiGen: generation {before:.6} MW before, {after:.6} MW at {end} s");
    assert!((before - 4700.0).abs() < 1e-3 && (after - 4700.0).abs() < 1e-3, "{before} / {after}");
    let dw = run.at(&[("speed(G102_EG)", 1.0)], end);
    assert!(dw < -0.01 && dw > -0.0125, "Δω {dw}: between the GAST units' droop alone and with HYGOV at full speed");
    for g in ["G102_EG", "G102_RG", "G102_SG", "G102_WG"] {
        let pm = format!("pm({g})");
        let rise = run.at(&[(&pm, 1.0)], end) - run.at(&[(&pm, 1.0)], 0.0);
        let droop = -dw / 0.33;
        eprintln!("MultiGen {g}: ΔPm {rise:.6} pu, |Δω|/R {droop:.6} pu");
        assert!((rise / droop - 1.0).abs() < 1e-2, "{g}: {rise} vs {droop}");
    }
}

/// PowerSimulationsDynamics' eigenvalues of the ST6B benchmark case (its
/// `test/results/results_eigenvalues.jl`, `test59_eigvals`): GENROU's six modes and the
/// exciter's three (`Vm`, `xI`, `VG`; with `KDA = 0` the derivative channel is no state).
#[allow(clippy::unreadable_literal)]
const PSID_ST6B: [(f64, f64); 9] = [
    (-99.69916689593907, 0.0),
    (-84.05122388240402, 0.0),
    (-39.79684261365684, 0.0),
    (-38.3444969887499, 0.0),
    (-8.550153616541023, 0.0),
    (-0.6772738854081002, -8.637736379730404),
    (-0.6772738854081002, 8.637736379730404),
    (-0.36823401395037775, -0.5649228138733879),
    (-0.36823401395037775, 0.5649228138733879),
];

/// The largest distance from one of `want` to the nearest of `modes`, each of `modes` used
/// once at most (the conjugate pairs are matched pair by pair).
fn worst_mode_distance(modes: &[(f64, f64)], want: &[(f64, f64)]) -> f64 {
    let mut free: Vec<(f64, f64)> = modes.to_vec();
    let mut worst = 0.0f64;
    for w in want {
        let Some((k, d)) =
            free.iter().map(|m| (m.0 - w.0).hypot(m.1 - w.1)).enumerate().min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return f64::INFINITY;
        };
        free.swap_remove(k);
        worst = worst.max(d);
    }
    worst
}

/// The modes of case 0 of `ir`'s first study (the infinite bus's two zero modes left out),
/// optionally with the Jacobian edited first: `edit(names, row, column, value)` returns the
/// column an entry moves to. The elimination is `linear::state_matrix`'s, `A = f_x −
/// f_y·g_y⁻¹·g_x`.
fn modes_of(ir: &freqstudy::ir::Ir, edit: impl Fn(&[String], usize, usize) -> usize) -> Vec<(f64, f64)> {
    let st = &ir.studies[0];
    let c = compile::compile(st, &st.cases[0]).expect("compiles");
    let mut dae = c.dae.clone();
    let (n, nx) = (dae.len(), dae.n_states);
    let mut values = vec![0.0; dae.pattern.len()];
    dae.jacobian(&c.z0, &mut values);
    let mut j = faer::Mat::<f64>::zeros(n, n);
    for (&(r, col), v) in dae.pattern.iter().zip(&values) {
        j[(r, edit(&dae.names, r, col))] += v;
    }
    let ny = n - nx;
    let gy = j.submatrix(nx, nx, ny, ny).to_owned();
    let x = faer::linalg::solvers::Solve::solve(&gy.partial_piv_lu(), j.submatrix(nx, 0, ny, nx));
    let a = &j.submatrix(0, 0, nx, nx).to_owned() - j.submatrix(0, nx, nx, ny) * &x;
    let m = freqstudy::linear::StateMatrix {
        a: (0..nx).flat_map(|r| (0..nx).map(move |k| (r, k))).map(|(r, k)| a[(r, k)]).collect(),
        states: dae.names[..nx].to_vec(),
    };
    let eig = freqstudy::linear::eigenvalues(&m).expect("eigenvalues");
    eig.into_iter().filter(|m| m.0.hypot(m.1) > 1e-9).collect()
}

/// The ST6B or ST8C benchmark study with its swing equation `2H·dΔω/dt = Pm − D·Δω − Te`
/// (`conventions andes`): linearised, a constant mechanical torque, as PowerSimulationsDynamics'
/// machine without a governor (`TGFixed`: `τm = P_ref`) has.
fn with_constant_torque(file: &str) -> freqstudy::ir::Ir {
    edited(file, |t| {
        t.replace("    loads constant impedance\n", "    loads constant impedance\n    conventions andes\n")
    })
}

#[test]
fn st6b_modes_are_another_tools_with_its_two_definitions() {
    // PowerSimulationsDynamics differs from PSS/E in two definitions here (docs/validation.md,
    // ST6B): its machine without a governor holds the mechanical torque, not the power (PSS/E's
    // swing equation (Pm − D·Δω)/(1 + Δω) − Te gives −Pm0·Δω more), and its bridge is fed
    // from the transducer's Vm, not from vt (Efd = Vm·VR). With both taken as that tool's,
    // the nine modes are its to round-off; with either alone they are not.
    let own = |ir: &freqstudy::ir::Ir| modes_of(ir, |_, _, c| c);
    // Efd = vt·VR linearised is VR0·Δvt + vt0·ΔVR; fed from Vm it is VR0·ΔVm + vt0·ΔVR (Vm0
    // = vt0): the row's vt entry moves to Vm's column.
    let from_vm = |ir: &freqstudy::ir::Ir| {
        modes_of(ir, |names, r, c| {
            if names[r] == "G102_1.st6b.Efd" && names[c] == "G102_1.genrou.vt" {
                names.iter().position(|n| n == "G102_1.st6b.Vm").expect("the transducer")
            } else {
                c
            }
        })
    };
    let psse = edited("psse_st6b.study", |t| t);
    let torque = with_constant_torque("psse_st6b.study");
    let e = [
        worst_mode_distance(&own(&psse), &PSID_ST6B),
        worst_mode_distance(&own(&torque), &PSID_ST6B),
        worst_mode_distance(&from_vm(&psse), &PSID_ST6B),
        worst_mode_distance(&from_vm(&torque), &PSID_ST6B),
    ];
    eprintln!(
        "ST6B |λ − λ_PSID| worst: as is {:.3e}, constant torque {:.3e}, bridge from Vm {:.3e}, both {:.3e}",
        e[0], e[1], e[2], e[3]
    );
    let study = study::eig_case(&psse.studies[0], 0).expect("linearises");
    let direct: Vec<(f64, f64)> =
        study.modes.iter().filter(|m| m.re.hypot(m.im) > 1e-9).map(|m| (m.re, m.im)).collect();
    assert!(worst_mode_distance(&direct, &own(&psse)) < 1e-9, "the elimination is the study's");
    assert!(e[3] < 1e-9, "{e:?}");
    assert!(e[0] > 1e-2 && e[1] > 1e-2 && e[2] > 1e-2, "each definition matters: {e:?}");
}

#[test]
fn st6b_case_starts_at_rest_and_its_integral_action_restores_the_voltage() {
    // No trace is published. The case starts at rest at the power flow's 1.02 pu, with V_ref
    // = vt0 (the PID's integrator takes VA0, models.md ST6B). After the trip the integrator
    // removes the error: at rest again e = V_ref − vt = 0, so V102 returns to 1.02 pu. Without
    // it (KIA = 0, V_ref = vt0 + VA0/KPA) the error left is the change of VA the new field
    // voltage needs, over KPA: vt − vt0 = −(VA − VA0)/KPA, VA = (Efd/vt + KM·KG·Efd)/(KFF + KM).
    let ir = edited("psse_st6b.study", |t| t.replace("simulate 20 s", "simulate 60 s"));
    // PowerSimulationsDynamics starts it at δ0 = 0.9615873123 rad and VG0 = KG·Efd0 =
    // 2.1531155313 (its test59_x0_init).
    let (rest, v) = at_rest(&ir, 0, &["voltage(B102)", "efd(G102_1)", "angle(G102_1)"]);
    eprintln!("ST6B: residual {rest:.1e}, V102 {:.10}, Efd0 {:.10}, δ0 {:.10} rad", v[0], v[1], v[2].to_radians());
    assert!(rest < 1e-8 && (v[0] - 1.02).abs() < 1e-9, "{rest:e}, {v:?}");
    assert!((v[1] - 2.153_115_531_256_307).abs() < 1e-6 && (v[2].to_radians() - 0.961_587_312_279_148_3).abs() < 1e-6);
    let (vt0, efd0) = (v[0], v[1]);
    let va = |efd: f64, vt: f64| f64::midpoint(efd / vt, efd); // KFF = KM = KG = 1
    let run = Run::of(&ir, "base");
    let end = *run.t.last().expect("a trace");
    let (vt, efd) = (run.at(&[("voltage(B102)", 1.0)], end), run.at(&[("efd(G102_1)", 1.0)], end));
    let offset = (va(efd, vt) - va(efd0, vt0)) / 50.038;
    eprintln!(
        "ST6B at {end} s: V102 − V_ref {:.3e}, Efd {efd:.6} (from {efd0:.6}); KPA alone would leave {offset:.3e}",
        vt - vt0
    );
    assert!(offset.abs() > 1e-3, "the trip moves the field: {offset:e}");
    assert!((vt - vt0).abs() < 1e-6, "{:e}", vt - vt0);
    // The proportional twin keeps exactly that offset.
    let ir = edited("psse_st6b.study", |t| {
        t.replace("simulate 20 s", "simulate 60 s").replace(
            "case base \"ILR raised to 10·ifd0 (the limiter idle)\" { exciter G102_1 { ILR 21.531 } }",
            "case twin { exciter G102_1 { ILR 21.531  KIA 0 } }",
        )
    });
    let (_, v) = at_rest(&ir, 0, &["voltage(B102)", "efd(G102_1)"]);
    let run = Run::of(&ir, "twin");
    let (vt, efd) = (run.at(&[("voltage(B102)", 1.0)], end), run.at(&[("efd(G102_1)", 1.0)], end));
    let want = -(va(efd, vt) - va(v[1], v[0])) / 50.038;
    eprintln!("ST6B KIA = 0 at {end} s: V102 − vt0 {:.6e}, −ΔVA/KPA {want:.6e}", vt - v[0]);
    assert!((vt - v[0] - want).abs() < 1e-6 && (vt - v[0]).abs() > 1e-3, "{} vs {want}", vt - v[0]);
}

/// PowerSimulationsDynamics' eigenvalues of the ST8C benchmark case (its
/// `test/results/results_eigenvalues.jl`, `test61_eigvals`): GENROU's six modes and the
/// exciter's five, without the infinite bus.
#[allow(clippy::unreadable_literal)]
const PSID_ST8C: [(f64, f64); 11] = [
    (-351.6684302703973, 0.0),
    (-163.4858530295313, 0.0),
    (-98.32270507099068, 0.0),
    (-49.907783868123786, 0.0),
    (-39.63477584570041, 0.0),
    (-10.878948461924733, 0.0),
    (-2.752172823341148, -8.057381046225618),
    (-2.752172823341148, 8.057381046225618),
    (-1.5898057550991769, 0.0),
    (-0.3644442941887857, 0.0),
    (-0.025119358661025975, 0.0),
];

#[test]
fn st8c_case_starts_where_another_tool_does_and_its_integral_action_restores_the_voltage() {
    // No trace is published. The case starts at rest at the power flow's 1.02 pu, where
    // PowerSimulationsDynamics starts it: δ0 = 0.8631405314 rad, Efd0 = ifd0 = x_a4/KF =
    // 1.5882529455 (its test61_x0_init; models.md ST8C checks the exciter's states).
    let ir = edited("psse_st8c.study", |t| t.replace("simulate 20 s step 5 ms", "simulate 400 s step 10 ms"));
    let (rest, v) = at_rest(&ir, 0, &["voltage(B102)", "efd(G102_1)", "angle(G102_1)"]);
    eprintln!("ST8C: residual {rest:.1e}, V102 {:.10}, Efd0 {:.10}, δ0 {:.10} rad", v[0], v[1], v[2].to_radians());
    assert!(rest < 1e-8 && (v[0] - 1.02).abs() < 1e-9, "{rest:e}, {v:?}");
    assert!(
        (v[1] - 1.588_252_945_527_362_2).abs() < 1e-6 && (v[2].to_radians() - 0.863_140_531_416_056_5).abs() < 1e-6
    );
    // The modes: the two the exciter's own states carry (the bridge VR, the field current
    // integrator xA) agree with that tool's to round-off; the nine coupled to the machine's
    // swing differ by up to a few 10⁻².
    let st = &ir.studies[0];
    let e = study::eig_case(st, 0).expect("linearises");
    let modes: Vec<(f64, f64)> = e.modes.iter().filter(|m| m.re.hypot(m.im) > 1e-9).map(|m| (m.re, m.im)).collect();
    assert_eq!(modes.len(), PSID_ST8C.len(), "{modes:?}");
    let nearest = |w: &(f64, f64)| modes.iter().map(|m| (m.0 - w.0).hypot(m.1 - w.1)).fold(f64::INFINITY, f64::min);
    let worst = PSID_ST8C.iter().map(nearest).fold(0.0, f64::max);
    let (bridge, field) = (nearest(&PSID_ST8C[0]), nearest(&PSID_ST8C[10]));
    eprintln!("ST8C: |λ − λ_PSID| bridge {bridge:.1e}, field current integrator {field:.1e}, worst {worst:.2e}");
    assert!(bridge < 1e-6 && field < 1e-8, "{bridge:e}, {field:e}");
    // The nine others differ because that tool's machine without a governor holds the
    // mechanical torque, not the power (docs/validation.md, ST8C): with that swing equation
    // every mode is its to round-off.
    let torque = worst_mode_distance(&modes_of(&with_constant_torque("psse_st8c.study"), |_, _, c| c), &PSID_ST8C);
    eprintln!("ST8C: with a constant mechanical torque, worst |λ − λ_PSID| {torque:.2e}");
    assert!(torque < 1e-9 && worst > 1e-2, "{torque:e}, {worst:e}");
    // After the trip the voltage regulator's integrator removes the error: at rest again e =
    // V_ref − vt = 0, so V102 returns to 1.02 pu (the slowest mode, xA's, has τ = 40 s).
    let (vt0, efd0) = (v[0], v[1]);
    let run = Run::of(&ir, "base");
    let end = *run.t.last().expect("a trace");
    let (vt, efd) = (run.at(&[("voltage(B102)", 1.0)], end), run.at(&[("efd(G102_1)", 1.0)], end));
    // Without it (KIR = 0) the field current regulator still holds IFDREF = KF·ifd, and
    // IFDREF = KPR·e: the error left is KF·ifd/KPR, so vt − vt0 = −KF(ifd − ifd0)/KPR, with
    // ifd = Efd at rest (GENROU).
    let offset = -0.5 * (efd - efd0) / 5.0;
    eprintln!(
        "ST8C at {end} s: V102 − V_ref {:.3e}, Efd {efd:.6} (from {efd0:.6}); KPR alone would leave {offset:.3e}",
        vt - vt0
    );
    assert!(offset.abs() > 1e-2, "the trip moves the field: {offset:e}");
    assert!((vt - vt0).abs() < 1e-6, "{:e}", vt - vt0);
    // The proportional twin keeps exactly that offset.
    let ir = edited("psse_st8c.study", |t| {
        t.replace("simulate 20 s step 5 ms", "simulate 400 s step 10 ms")
            .replace("case base \"the benchmark record\"", "case twin { exciter G102_1 { KIR 0 } }")
    });
    let (_, v) = at_rest(&ir, 0, &["voltage(B102)", "efd(G102_1)"]);
    let run = Run::of(&ir, "twin");
    let (vt, efd) = (run.at(&[("voltage(B102)", 1.0)], end), run.at(&[("efd(G102_1)", 1.0)], end));
    let want = -0.5 * (efd - v[1]) / 5.0;
    eprintln!("ST8C KIR = 0 at {end} s: V102 − vt0 {:.6e}, −KF·Δifd/KPR {want:.6e}", vt - v[0]);
    assert!((vt - v[0] - want).abs() < 1e-6 && (vt - v[0]).abs() > 1e-2, "{} vs {want}", vt - v[0]);
}

#[test]
fn st6b_regulates_a_compensators_voltage_when_it_has_one() {
    // With `compensator ieeevc { RC 0  XC 0.06 }` the transducer reads VC = |vt + j·XC·I|,
    // I = (Pe − jQe)/vt (models.md, IEEEVC), the bridge still vt: the case starts at rest, and
    // after the trip the integral action brings VC back to its initial value, not vt.
    let module = std::fs::read_to_string("scenarios/validation/psse/st6b.study").expect("module");
    let module =
        module.replacen("    exciter st6b {", "    compensator ieeevc { RC 0  XC 0.06 }\n    exciter st6b {", 1);
    assert!(module.contains("compensator ieeevc"), "the module has its ST6B");
    let ir = edited("psse_st6b.study", |t| {
        t.replace("use \"psse/st6b.study\"", &module).replace("simulate 20 s", "simulate 60 s")
    });
    let (rest, _) = at_rest(&ir, 0, &["voltage(B102)"]);
    assert!(rest < 1e-8, "{rest:e}");
    let run = Run::of(&ir, "base");
    let vc = |t: f64| {
        let (vt, pe, qe) = (
            run.at(&[("voltage(B102)", 1.0)], t),
            run.at(&[("pe(G102_1)", 1.0)], t),
            run.at(&[("qe(G102_1)", 1.0)], t),
        );
        (vt + 0.06 * qe / vt).hypot(0.06 * pe / vt)
    };
    let end = *run.t.last().expect("a trace");
    let moved = run.at(&[("voltage(B102)", 1.0)], end) - run.at(&[("voltage(B102)", 1.0)], 0.0);
    eprintln!(
        "ST6B + IEEEVC: residual {rest:.1e}, VC − VC0 {:.3e} at {end} s, vt − vt0 {moved:.3e}",
        vc(end) - vc(0.0)
    );
    assert!((vc(end) - vc(0.0)).abs() < 1e-6 && moved.abs() > 1e-4, "{} / {moved}", vc(end) - vc(0.0));
}
