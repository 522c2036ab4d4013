//! Tests that fail if the physics or the numerics are wrong (issue: the spine, item 8).
//! Each compares against a result derived by hand, not against a stored output.

mod common;

use common::*;
use freqstudy::compile;
use freqstudy::results::metrics;
use freqstudy::study;

const VELM: f64 = 0.0333;

/// Asserts that the first case of the study's text starts at rest (every residual below 1e-14)
/// and that a run without events stays within 1e-12 of it; returns the compiled case.
fn assert_at_rest(text: &str) -> compile::Compiled {
    let ir = ir_of(text);
    let st = &ir.studies[0];
    let c = compile::compile(st, &st.cases[0]).expect("compiles");
    let mut dae = c.dae.clone();
    let mut f = vec![f64::NAN; dae.len()];
    dae.residual(&c.z0, &mut f);
    let worst = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(worst < 1e-14, "max |dx/dt|, |g| at t = 0: {worst:e}");
    // With no event the run must stay exactly where it started.
    let (out, names) = run_all_vars(st, 0);
    for (j, name) in names.iter().enumerate() {
        let col = out.trace.column(j);
        let drift = col.iter().fold(0.0f64, |m, v| m.max((v - col[0]).abs()));
        assert!(drift < 1e-12, "{name} drifted by {drift:e}");
    }
    c
}

#[test]
fn initialisation_gives_zero_derivatives_and_a_flat_run() {
    assert_at_rest(&unit_study(20.0, 10.0, ""));
}

#[test]
fn final_state_equals_the_analytic_droop_solution() {
    let ir = ir_of(&unit_study(150.0, 10.0, "at 1 s load step +0.1 pu"));
    let (out, names) = run_all_vars(&ir.studies[0], 0);
    let (dw, c) = droop_steady_state(0.7, 0.8, 0.05, 0.86, 0.07, 2.0, 1.0);
    let last = |n: &str| *var(&out.trace, &names, n).last().expect("non-empty");
    assert!((last("G.rotor.dw") - dw).abs() < 1e-9, "Δω {} vs {dw}", last("G.rotor.dw"));
    for state in ["G.hygov.c", "G.hygov.g", "G.hygov.q"] {
        assert!((last(state) - c).abs() < 1e-9, "{state} {} vs {c}", last(state));
    }
    // Power balance: Pm = PL + KD·Δω(1 + Δω).
    assert!((last("G.hygov.Pm") - (0.8 + dw * (1.0 + dw))).abs() < 1e-9);
    // Droop: Δω = −R·Δc, about −0.0050 pu for this unit.
    assert!((dw - (-0.05 * (c - (0.7 / 0.86 + 0.07)))).abs() < 1e-15);
    assert!((-0.0051..-0.0048).contains(&dw), "{dw}");
}

/// |Δc| over every recorded step, divided by the step.
fn max_rate(t: &[f64], c: &[f64]) -> f64 {
    (1..t.len()).filter(|&i| t[i] > t[i - 1]).map(|i| ((c[i] - c[i - 1]) / (t[i] - t[i - 1])).abs()).fold(0.0, f64::max)
}

#[test]
fn rate_limit_is_never_exceeded_and_is_reached() {
    let ir = ir_of(&unit_study(40.0, 10.0, "at 1 s load step +0.1 pu"));
    let (out, names) = run_all_vars(&ir.studies[0], 0);
    let c = var(&out.trace, &names, "G.hygov.c");
    let g = var(&out.trace, &names, "G.hygov.g");
    let rate = max_rate(&out.trace.t, &c);
    assert!(rate <= VELM * (1.0 + 1e-9), "dc/dt reached {rate} > VELM");
    assert!(rate >= VELM * (1.0 - 1e-9), "the test must drive c onto the rate limit (max {rate})");
    assert!(max_rate(&out.trace.t, &g) <= VELM, "the gate follows c through a lag");
    assert!(out.log.iter().any(|l| l.text.contains("opening at +VELM")));
}

#[test]
fn tiny_velm_holds_the_gate_command_on_its_rate_exactly() {
    let body = "at 1 s load step +0.1 pu\n case slow { governor G { VELM 0.002 pu/s } }";
    let ir = ir_of(&unit_study(40.0, 10.0, body));
    let (out, names) = run_all_vars(&ir.studies[0], 0);
    let t = &out.trace.t;
    let c = var(&out.trace, &names, "G.hygov.c");
    let switch = out.log.iter().find(|l| l.text.contains("opening at +VELM")).expect("rate limit engaged").t;
    // From the switch on, c is a straight line of slope 0.002 pu/s until the limit releases.
    let release = out.log.iter().find(|l| l.text.contains("→ free")).map_or(40.0, |l| l.t);
    assert!(release - switch > 20.0, "the slow gate stays rate-limited for most of the run");
    let i0 = t.iter().position(|x| *x > switch).expect("samples after the switch");
    for i in i0..t.len() {
        if t[i] < release {
            let c_line = c[i0] + 0.002 * (t[i] - t[i0]);
            assert!((c[i] - c_line).abs() < 1e-12, "t {}: c {} vs line {}", t[i], c[i], c_line);
        }
    }
}

#[test]
fn position_limit_holds_when_forced_and_releases() {
    // +0.25 pu needs c = 0.95/0.86 + 0.07 ≈ 1.17 > Gmax: the gate must stop at Gmax and the
    // speed settle where the power at full gate balances the load. At 100 s the load drops
    // back; c must leave the limit and return to the droop solution.
    let body = "at 1 s load step +0.25 pu\n at 100 s load step -0.25 pu";
    let ir = ir_of(&unit_study(220.0, 10.0, body));
    let (out, names) = run_all_vars(&ir.studies[0], 0);
    let t = &out.trace.t;
    let c = var(&out.trace, &names, "G.hygov.c");
    let g = var(&out.trace, &names, "G.hygov.g");
    let dw = var(&out.trace, &names, "G.rotor.dw");
    let cmax = c.iter().fold(f64::MIN, |m, v| m.max(*v));
    assert!(cmax <= 1.0 + 1e-12, "c exceeded Gmax: {cmax}");
    assert!(g.iter().all(|v| *v <= 1.0 + 1e-12), "g exceeded Gmax");
    let at_99 = t.iter().position(|x| (*x - 99.0).abs() < 1e-9).expect("sample at 99 s");
    assert_eq!(c[at_99], 1.0, "c sits exactly on Gmax");
    let dw_lim = limited_steady_state(0.95, 1.0, 0.86, 0.07, 2.0, 1.0);
    assert!((dw[at_99] - dw_lim).abs() < 1e-7, "Δω at Gmax {} vs analytic {dw_lim}", dw[at_99]);
    assert!(out.log.iter().any(|l| l.text.contains("→ at Gmax")));
    assert!(out.log.iter().any(|l| l.text.contains("at Gmax → free")), "the limit releases");
    // Back at the initial load, the droop brings everything back to the start.
    let end = *dw.last().expect("non-empty");
    assert!(end.abs() < 1e-7, "Δω returns to 0, got {end}");
    assert!((c.last().expect("non-empty") - (0.7 / 0.86 + 0.07)).abs() < 1e-7);
}

fn speed_nadir(step_ms: f64) -> (f64, f64) {
    let ir = ir_of(&unit_study(40.0, step_ms, "at 1 s load step +0.1 pu"));
    let st = &ir.studies[0];
    let out = study::run_case(st, &st.cases[0]).expect("runs");
    let s = metrics::summarize(&out.trace.t, &out.trace.column(0), 1.0).expect("non-empty");
    (s.nadir, s.t_nadir)
}

#[test]
fn halving_the_step_moves_the_nadir_by_less_than_1e_5_pu() {
    let (n10, _) = speed_nadir(10.0);
    let (n5, _) = speed_nadir(5.0);
    let (n2, _) = speed_nadir(2.5);
    assert!((n10 - n5).abs() < 1e-5, "10 ms {n10} vs 5 ms {n5}");
    // Second order: the change shrinks about fourfold with each halving.
    let ratio = (n10 - n5).abs() / (n5 - n2).abs().max(1e-300);
    assert!(ratio > 2.5, "convergence ratio {ratio}");
}

fn switch_times(step_ms: f64) -> Vec<f64> {
    let ir = ir_of(&unit_study(10.0, step_ms, "at 1 s load step +0.1 pu"));
    let st = &ir.studies[0];
    let out = study::run_case(st, &st.cases[0]).expect("runs");
    out.log.iter().filter(|l| !l.device.is_empty()).map(|l| l.t).collect()
}

#[test]
fn limit_crossings_are_located_inside_the_step() {
    // Switches taken on step boundaries would sit on the step grid, and halving the step
    // would move them by up to a step, not converge. Located crossings are off the grid and
    // converge at the integrator's second order: each halving divides the change by ≈ 4.
    let runs: Vec<Vec<f64>> = [10.0, 5.0, 2.5, 1.25].iter().map(|h| switch_times(*h)).collect();
    assert_eq!(runs[0].len(), 2, "opening at +VELM, then free again: {:?}", runs[0]);
    for k in 0..2 {
        let t: Vec<f64> = runs.iter().map(|r| r[k]).collect();
        let (d1, d2, d3) = ((t[0] - t[1]).abs(), (t[1] - t[2]).abs(), (t[2] - t[3]).abs());
        assert!(d1 < 1e-3, "switch {k}: 10 ms vs 5 ms differ by {d1} s (a tenth of a step allowed)");
        assert!(d1 / d2 > 3.0 && d2 / d3 > 3.0, "switch {k}: not second order: {t:?}");
        let off_grid = (t[0] * 100.0 - (t[0] * 100.0).round()).abs();
        assert!(off_grid > 1e-3, "switch time {} sits on the 10 ms grid", t[0]);
    }
}

#[test]
fn events_off_the_grid_are_hit_exactly_with_rows_before_and_after() {
    let ir = ir_of(&unit_study(3.0, 10.0, "at 1.003 s load step +0.1 pu"));
    let st = &ir.studies[0];
    let out = study::run_case(st, &st.cases[0]).expect("runs");
    let rows: Vec<usize> = (0..out.trace.len()).filter(|&i| out.trace.t[i] == 1.003).collect();
    assert_eq!(rows.len(), 2, "one row before and one after the event");
    // The grid resumes: 1.01 s is recorded.
    assert!(out.trace.t.iter().any(|t| (t - 1.01).abs() < 1e-12));
    assert_eq!(out.trace.t.last().copied(), Some(3.0));
}

#[test]
fn dae_jacobian_matches_finite_differences() {
    let ir = ir_of(&unit_study(10.0, 10.0, ""));
    let st = &ir.studies[0];
    let c = compile::compile(st, &st.cases[0]).expect("compiles");
    let mut dae = c.dae;
    // A point away from equilibrium.
    let z: Vec<f64> =
        c.z0.iter()
            .enumerate()
            .map(|(i, v)| v + 0.01 * (i as f64 + 1.0) * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
    assert_jacobian_matches(&mut dae, &z, 1e-6);
}

#[test]
fn same_input_same_numbers_on_one_and_two_threads() {
    let text = std::fs::read_to_string("scenarios/hygov/fig13.study").expect("scenario");
    let c = study::check_str("fig13.study", &text, std::path::Path::new("scenarios/hygov"));
    let ir = c.ir.expect("checks");
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| study::run(&ir, &study::Selection::default(), &|_| {}).expect("runs"))
    };
    let (one, two) = (run(1), run(2));
    for (a, b) in one[0].cases.iter().zip(&two[0].cases) {
        let (Ok(a), Ok(b)) = (&a.result, &b.result) else { panic!("a case failed") };
        assert_eq!(a.trace, b.trace);
    }
}

/// Speed of fig13's (1.00, 1.2 s) case at 10, 12, …, 30 s, with step `h_ms` and the state
/// rows' Newton tolerance `deriv_tol` (pu/s; `None` for the default).
fn tail_speed(h_ms: f64, deriv_tol: Option<f64>) -> Vec<f64> {
    let body = "at 1 s load step +0.1 pu\n case c { governor G { r 1.0  Tr 1.2 s } }";
    let ir = ir_of(&unit_study(30.0, h_ms, body));
    let st = &ir.studies[0];
    let c = compile::compile(st, &st.cases[0]).expect("compiles");
    let mut opts = c.options;
    if let Some(d) = deriv_tol {
        opts.deriv_tol = d;
        opts.tol = 1e-13;
    }
    let mut dae = c.dae;
    let out = freqstudy::solver::simulate(&mut dae, &c.z0, &c.schedule, &c.channels, opts).expect("runs");
    let speed = out.trace.column(0);
    (5..=15)
        .map(|k| {
            let t = 2.0 * f64::from(k);
            let i = out.trace.t.iter().position(|x| (x - t).abs() < 1e-9).expect("sample");
            speed[i]
        })
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn newton_tolerance_does_not_set_an_error_floor_at_small_steps() {
    // In the slow tail of the response (10–30 s) a 1 ms run must be closer to the converged
    // answer than a 10 ms run. With an absolute Newton tolerance on the state rows (1e-10,
    // whatever the step) it is not: the iterations leave a derivative error of tol/h that
    // outweighs the smaller truncation error. The test shows both.
    let reference = tail_speed(0.5, Some(1e-13));
    let e10 = max_diff(&tail_speed(10.0, None), &reference);
    let e1 = max_diff(&tail_speed(1.0, None), &reference);
    eprintln!("tail errors: 10 ms {e10:e}, 1 ms {e1:e}");
    assert!(e1 < e10, "1 ms tail error {e1:e} not below 10 ms {e10:e}");
    // The control: an absolute tolerance leaves a larger error. (With the quadratic predictor
    // of docs/solver.md most steps end well inside the tolerance, so the floor of 1e-10 — what
    // the solver once used — now raises the 1 ms error 2.3× rather than above the 10 ms one.)
    let e1_absolute = max_diff(&tail_speed(1.0, Some(1e-10 / 1e-3)), &reference);
    eprintln!("1 ms with an absolute tolerance: {e1_absolute:e}");
    assert!(e1_absolute > e1, "the absolute tolerance should show its floor ({e1_absolute:e} vs {e1:e})");
}

/// An isolated diesel unit with DEGOV (no dead time, a control box bypassed as in the public
/// test data of models.md §3.1; gains chosen for a stable isolated unit): the study text.
fn diesel_study(end: f64, step_ms: f64, events: &str) -> String {
    format!(
        r"generator DIESEL {{
    rating 10 MVA
    governor degov {{ T1 0 s  T2 0 s  T3 0 s  K 3  T4 3 s  T5 1 s  T6 0.1 s  TD 0 s  TMAX 2  TMIN -0.1 }}
}}
study diesel {{
    isolated unit DIESEL {{ H 4 s  KD 1  load 0.7 pu }}
    simulate {end} s step {step_ms} ms
    {events}
    record speed(DIESEL) pm(DIESEL)
}}
"
    )
}

#[test]
fn an_isochronous_diesel_governor_brings_the_frequency_back_to_nominal() {
    // No droop: after +0.1 pu of load the speed returns to exactly nominal and the engine
    // carries the new load, PMECH = 0.8 pu (load damping KD·Δω is zero at nominal speed).
    let ir = ir_of(&diesel_study(120.0, 10.0, "at 1 s load step +0.1 pu"));
    let st = &ir.studies[0];
    let out = study::run_case(st, &st.cases[0]).expect("runs");
    let (dw, pm) = (out.trace.column(0), out.trace.column(1));
    let s = metrics::summarize(&out.trace.t, &dw, 1.0).expect("non-empty");
    assert!(s.nadir < -1e-3, "the step is felt: nadir {}", s.nadir);
    let end = *dw.last().expect("rows");
    assert!(end.abs() < 1e-7, "Δω returns to 0, got {end}");
    assert!((pm.last().expect("rows") - 0.8).abs() < 1e-7, "PMECH {}", pm.last().expect("rows"));
    // Halving the step moves the nadir by less than 1e-5 pu.
    let ir = ir_of(&diesel_study(20.0, 5.0, "at 1 s load step +0.1 pu"));
    let fine = study::run_case(&ir.studies[0], &ir.studies[0].cases[0]).expect("runs");
    let s5 = metrics::summarize(&fine.trace.t, &fine.trace.column(0), 1.0).expect("non-empty");
    assert!((s.nadir - s5.nadir).abs() < 1e-5, "10 ms {} vs 5 ms {}", s.nadir, s5.nadir);
    // The same with the output lag bypassed (T6 = 0): still back to nominal.
    let ir = ir_of(&diesel_study(120.0, 10.0, "at 1 s load step +0.1 pu").replace("T6 0.1 s", "T6 0 s"));
    let out = study::run_case(&ir.studies[0], &ir.studies[0].cases[0]).expect("runs");
    assert!(out.trace.column(0).last().expect("rows").abs() < 1e-7);
    assert!((out.trace.column(1).last().expect("rows") - 0.8).abs() < 1e-7);
}

/// The summary rows of the first study of `text`, run.
fn summary_of(text: &str) -> Vec<metrics::SummaryRow> {
    let ir = ir_of(text);
    let runs = study::run(&ir, &study::Selection::default(), &|_| {}).expect("runs");
    metrics::summary_rows(&ir.studies[0], &runs[0])
}

#[test]
fn the_bal003_frequency_response_of_a_droop_unit_is_its_steady_state_droop() {
    // After +0.1 pu of load the speed settles at the droop solution Δω (docs/validation.md):
    // Value A is the steady start, 0; Value B that Δω but for what is left of the transient in
    // its window, which decays from its start 20 s after the event, so is at most its value
    // there; and the response is the MW lost, 0.1 × 7.1375 MVA, over 10 × 50 Hz × Δω, in
    // MW/0.1 Hz — negative, as BAL-003 writes it.
    let text = unit_study(60.0, 10.0, "at 1 s load step +0.1 pu");
    let rows = summary_of(&text);
    let f = rows[0].frequency.clone().expect("speed is a frequency channel");
    let (dw, _) = droop_steady_state(0.7, 0.8, 0.05, 0.86, 0.07, 2.0, 1.0);
    let left = left_at_value_b(&text, dw);
    assert!(left < 1e-6, "settled to {left:e} pu 20 s after the step");
    assert_eq!(f.value_a, Ok(0.0));
    let b = f.value_b.expect("a 59 s run after the event");
    assert!((b - dw).abs() < left, "Value B {b} vs Δω {dw}");
    let want = 0.1 * 7.1375 / (10.0 * 50.0 * dw);
    let fr = f.frequency_response.expect("the unit has droop");
    assert!((fr - want).abs() < want.abs() * left / dw.abs(), "FR {fr} vs {want} MW/0.1 Hz");
    assert!((-0.29..-0.28).contains(&fr), "{fr}");
    // The case's numbers: the MW lost (the step on the rating), nothing shed, no stage operated.
    assert_eq!(rows[0].case_values, vec![Ok(0.1 * 7.1375), Ok(0.0), Ok(0.0)], "the MW lost: the step on the rating");
    // Point C is the nadir of the whole run (it falls within the first 12 s).
    assert_eq!(f.point_c, Ok(rows[0].shape.nadir));
    assert_eq!(f.t_point_c, Ok(rows[0].shape.t_nadir));
}

/// How far the speed of the first case of `text` is from `dw` where Value B's window starts,
/// 20 s after the step at 1 s: a decaying transient, so a bound on Value B's distance to `dw`.
fn left_at_value_b(text: &str, dw: f64) -> f64 {
    let ir = ir_of(text);
    let out = study::run_case(&ir.studies[0], &ir.studies[0].cases[0]).expect("runs");
    let at_21 = out.trace.t.iter().position(|t| (t - 21.0).abs() < 1e-9).expect("a row at 21 s");
    (out.trace.column(0)[at_21] - dw).abs()
}

#[test]
fn a_sweep_of_the_droop_gives_each_droop_solutions_frequency_response() {
    // The same response computed per point of a sweep of R: the MW lost over 10 × 50 Hz × the
    // droop solution of each R, to the transient left in Value B's window.
    let base = unit_study(60.0, 10.0, "at 1 s load step +0.1 pu");
    let text = format!(
        "{base}sweep sw {{\n  study s\n  vary governor.R in [0.03, 0.05, 0.08]\n  \
         compute frequency_response(speed(G)), power_lost\n}}\n"
    );
    let ir = ir_of(&text);
    let r = study::sweep::run_sweep(&ir, 0, &|_| {});
    assert_eq!(r.failed.0, 0);
    for (point, values) in r.points.iter().zip(&r.values) {
        let droop = point[0];
        let (dw, _) = droop_steady_state(0.7, 0.8, droop, 0.86, 0.07, 2.0, 1.0);
        let left = left_at_value_b(&base.replacen("R 0.05  r", &format!("R {droop}  r"), 1), dw);
        assert!(left < 1e-6, "R {droop}: settled to {left:e} pu 20 s after the step");
        let want = 0.1 * 7.1375 / (10.0 * 50.0 * dw);
        assert!((values[0] - want).abs() < want.abs() * left / dw.abs(), "R {droop}: {} vs {want}", values[0]);
        assert!((values[1] - 0.71375).abs() < 1e-12, "MW lost {}", values[1]);
    }
    // Less droop, a stronger (more negative) response.
    assert!(r.values[0][0] < r.values[1][0] && r.values[1][0] < r.values[2][0]);
}

#[test]
fn an_isochronous_unit_has_no_bal003_frequency_response() {
    // The diesel governor has no droop: Value B is back near nominal, within the 2 % band of
    // the dip, and the response per 0.1 Hz is unbounded (docs/metrics.md), so not a number.
    let rows = summary_of(&diesel_study(60.0, 10.0, "at 1 s load step +0.1 pu"));
    let f = rows[0].frequency.clone().expect("speed is a frequency channel");
    let (b, c) = (f.value_b.expect("long enough"), f.point_c.expect("long enough"));
    assert!(b.abs() < 0.02 * c.abs() && c < -1e-3, "B {b}, C {c}");
    assert!(f.frequency_response.is_err_and(|why| why.contains("came back")));
}

#[test]
fn the_diesel_units_modes_are_the_roots_of_its_characteristic_polynomial() {
    // Linearised: (TM·s + KD − Pm0)·s·(1 + T5·s)(1 + T6·s) + K·(1 + T4·s) = 0, with TM = 2H,
    // the −Pm0 from PMECH = τ·(1 + Δω) and from the rotor's division by speed cancelling to it
    // (models.md §3.1, isolated unit). Degree 4: the rotor and DEGOV's xi, xl, y2.
    let ir = ir_of(&diesel_study(20.0, 10.0, ""));
    let e = study::eig_case(&ir.studies[0], 0).expect("linearises");
    assert_eq!(e.modes.len(), 4);
    let (tm, kd, pm0, k, t4, t5, t6) = (8.0, 1.0, 0.7, 3.0, 3.0, 1.0, 0.1);
    for m in &e.modes {
        let s = num_complex::Complex64::new(m.re, m.im);
        let one = num_complex::Complex64::new(1.0, 0.0);
        let p = (s * tm + kd - pm0) * s * (one + s * t5) * (one + s * t6) + (one + s * t4) * k;
        // Relative to the size of the polynomial's terms at s.
        let scale = (s.norm() * tm + 1.0) * s.norm() * (1.0 + s.norm() * t5) * (1.0 + s.norm() * t6)
            + k * (1.0 + t4 * s.norm());
        assert!(p.norm() < 1e-9 * scale, "λ = {s}: p(λ) = {p}");
    }
    assert!(
        e.modes.iter().all(|m| m.re < -0.2),
        "stable: {:?}",
        e.modes.iter().map(|m| (m.re, m.im)).collect::<Vec<_>>()
    );
}

#[test]
fn a_dead_time_holds_the_engine_torque_for_exactly_td_after_the_step() {
    // τ = PMECH/(1 + Δω) is the actuator output TD earlier: after the load step at 1 s it stays
    // at its initial value until 1 s + TD, then moves; the unit still returns to nominal speed.
    let text = diesel_study(120.0, 10.0, "at 1 s load step +0.1 pu").replace("TD 0 s", "TD 0.1 s");
    let ir = ir_of(&text);
    let st = &ir.studies[0];
    let out = study::run_case(st, &st.cases[0]).expect("runs");
    let (t, dw, pm) = (&out.trace.t, out.trace.column(0), out.trace.column(1));
    let tau: Vec<f64> = pm.iter().zip(&dw).map(|(p, w)| p / (1.0 + w)).collect();
    for (i, &ti) in t.iter().enumerate() {
        if ti <= 1.1 - 1e-9 {
            assert!((tau[i] - 0.7).abs() < 1e-12, "τ moved at t = {ti}: {}", tau[i]);
        }
    }
    let after = t.iter().position(|&ti| ti > 1.15).expect("rows after the dead time");
    assert!(tau[after] > 0.7 + 1e-6, "τ moves after the dead time: {}", tau[after]);
    assert!(dw.last().expect("rows").abs() < 1e-7 && (pm.last().expect("rows") - 0.8).abs() < 1e-7);
    // Halving the step moves the nadir by less than 1e-5 pu.
    let nadir = |text: &str| {
        let ir = ir_of(text);
        let out = study::run_case(&ir.studies[0], &ir.studies[0].cases[0]).expect("runs");
        metrics::summarize(&out.trace.t, &out.trace.column(0), 1.0).expect("non-empty").nadir
    };
    let (n10, n5) = (nadir(&text), nadir(&text.replace("step 10 ms", "step 5 ms")));
    assert!((n10 - n5).abs() < 1e-5, "10 ms {n10} vs 5 ms {n5}");
    // The linear analysis cannot hold a dead time: it says so.
    let e = study::eig_case(st, 0).expect_err("refused");
    assert!(e.message.contains("dead time"), "{}", e.message);
}

#[test]
fn ieeeg2_isolated_unit_settles_on_the_droop_line() {
    // The whole pipeline on IEEEG2's declaration alone (models/ieeeg2.rs): a unit on its own
    // load, a load step of +0.05 pu at 1 s. The rotor's steady state (Pm − PL)/(1 + Δω) =
    // KD·Δω with the droop line Pm = P0 − K·Δω gives KD·Δω² + (K + KD)·Δω + ΔPL = 0. A 20 % droop and a short water
    // column (T4 0.5 s on TM 8 s) are stable without transient droop.
    let text = "generator G { rating 100 MVA  governor ieeeg2 { K 5  T1 0.5 s  T2 0 s  T3 0.1 s  \
                PMAX 1  PMIN 0  T4 0.5 s } }\n\
                study s {\n  isolated unit G { TM 8 s  KD 1  load 0.6 pu }\n  simulate 60 s step 10 ms\n  \
                at 1 s load step +0.05 pu\n  record speed(G) pm(G) gate(G)\n}\n";
    let checked = study::check_str("ieeeg2.study", text, std::path::Path::new("."));
    let ir = checked.ir.expect("the study checks");
    let st = &ir.studies[0];
    let out = study::run_case(st, &st.cases[0]).expect("runs");
    let n = out.trace.vars.len();
    let last = &out.trace.values[out.trace.values.len() - n..];
    let (dw, pm) = (last[0], last[1]);
    let (k, kd, dpl) = (5.0_f64, 1.0, 0.05);
    let want = (-(k + kd) + ((k + kd).powi(2) - 4.0 * kd * dpl).sqrt()) / (2.0 * kd);
    assert!((dw - want).abs() < 1e-7, "Δω {dw} against {want}");
    assert!((pm - (0.6 - k * want)).abs() < 1e-6, "Pm {pm} against {}", 0.6 - k * want);
}

/// The diesel unit of [`diesel_study`] with DEGOV1 (droop 5 %, feedback `m`, power transducer
/// `TE 0.5 s`): the study text.
fn droop_study(m: u8, end: f64, step_ms: f64, events: &str) -> String {
    let degov1 = format!(
        "degov1 {{ M {m}  T1 0 s  T2 0 s  T3 0 s  K 3  T4 3 s  T5 1 s  T6 0.1 s  TD 0 s  TMAX 2  TMIN -0.1  \
         DROOP 0.05  TE 0.5 s }}"
    );
    diesel_study(end, step_ms, events)
        .replace("degov { T1 0 s  T2 0 s  T3 0 s  K 3  T4 3 s  T5 1 s  T6 0.1 s  TD 0 s  TMAX 2  TMIN -0.1 }", &degov1)
}

/// Steady state of the droop unit after its load has moved from `pl0` by `dp` (docs/models.md,
/// DEGOV1): the rotor gives `Pm = PL + KD·Δω(1 + Δω)`, the integrator `Δω = −DROOP·(fb − fb0)`.
/// With `M = 1`, `fb = Pe = Pm`: `D·KD·Δω² + (1 + D·KD)·Δω + D·ΔP = 0`. With `M = 0`,
/// `fb = y2 = Pm/(1 + Δω)`: `(1 + D·KD)·Δω² + (1 + D·KD − D·PL0)·Δω + D·ΔP = 0`.
fn droop_speed(m: u8, droop: f64, kd: f64, pl0: f64, dp: f64) -> f64 {
    let dkd = droop * kd;
    if m == 1 {
        small_root(dkd, 1.0 + dkd, droop * dp)
    } else {
        small_root(1.0 + dkd, 1.0 + dkd - droop * pl0, droop * dp)
    }
}

#[test]
fn degov1_starts_at_rest_and_its_jacobian_is_the_derivative() {
    for m in [0, 1] {
        let c = assert_at_rest(&droop_study(m, 20.0, 10.0, ""));
        let mut dae = c.dae;
        // Off the initial point, so that every coupling (Pe of the rotor with M = 1) is exercised.
        let z: Vec<f64> = c.z0.iter().enumerate().map(|(i, v)| v + 0.01 * ((i % 5) as f64 - 2.0)).collect();
        assert_jacobian_matches(&mut dae, &z, 1e-6);
    }
}

#[test]
fn degov1_settles_on_its_droop_line_with_the_load_damping() {
    for m in [0, 1] {
        let ir = ir_of(&droop_study(m, 200.0, 10.0, "at 1 s load step +0.1 pu"));
        let (out, names) = run_all_vars(&ir.studies[0], 0);
        let last = |n: &str| *var(&out.trace, &names, n).last().expect("rows");
        let want = droop_speed(m, 0.05, 1.0, 0.7, 0.1);
        let dw = last("DIESEL.rotor.dw");
        eprintln!("M {m}: Δω {dw:.9} against {want:.9} (DROOP·ΔP alone: {:.9})", -0.05 * 0.1);
        assert!((dw - want).abs() < 1e-9, "M {m}: Δω {dw} against {want}");
        // The power balance and the droop line at the end.
        let pm = last("DIESEL.degov1.Pm");
        assert!((pm - (0.8 + dw * (1.0 + dw))).abs() < 1e-9, "M {m}: Pm {pm}");
        let fb = last("DIESEL.degov1.fb");
        let fb_want = if m == 1 { pm } else { pm / (1.0 + dw) };
        assert!((fb - fb_want).abs() < 1e-9 && (dw + 0.05 * (fb - 0.7)).abs() < 1e-9, "M {m}: fb {fb}");
        assert!(dw < -4e-3, "a droop, not isochronous: {dw}");
    }
}

#[test]
fn degov1_without_droop_is_degov() {
    let degov = ir_of(&diesel_study(30.0, 10.0, "at 1 s load step +0.1 pu"));
    let reference = study::run_case(&degov.studies[0], &degov.studies[0].cases[0]).expect("runs");
    for m in [0, 1] {
        let text = droop_study(m, 30.0, 10.0, "at 1 s load step +0.1 pu").replace("DROOP 0.05", "DROOP 0");
        let ir = ir_of(&text);
        let out = study::run_case(&ir.studies[0], &ir.studies[0].cases[0]).expect("runs");
        assert_eq!(out.trace.t, reference.trace.t);
        let worst = out.trace.values.iter().zip(&reference.trace.values).fold(0.0f64, |w, (a, b)| w.max((a - b).abs()));
        eprintln!("M {m}, DROOP 0 against DEGOV: {worst:e}");
        // M = 0 adds one algebraic row, fb = y2, that nothing reads: the same iterates, bit
        // for bit. M = 1 adds the state fb and the rotor's Pe, which change the Newton matrix
        // and so where the iterations stop: within the solver's tolerance (1e-10 on each row).
        let tol = if m == 0 { 0.0 } else { 1e-9 };
        assert!(worst <= tol, "M {m}: speed and Pm differ from DEGOV's by {worst:e}");
    }
}

#[test]
fn degov1_converges_in_the_step() {
    for m in [0, 1] {
        let summary = |step_ms: f64| {
            let ir = ir_of(&droop_study(m, 30.0, step_ms, "at 1 s load step +0.1 pu"));
            let out = study::run_case(&ir.studies[0], &ir.studies[0].cases[0]).expect("runs");
            metrics::summarize(&out.trace.t, &out.trace.column(0), 1.0).expect("non-empty")
        };
        let (s10, s5) = (summary(10.0), summary(5.0));
        let (dn, df) = ((s10.nadir - s5.nadir).abs(), (s10.final_value - s5.final_value).abs());
        eprintln!("M {m}: nadir {:.6e}, 10 ms against 5 ms {dn:.1e}; final {df:.1e}", s5.nadir);
        assert!(dn < 1e-5 && df < 1e-6, "M {m}: nadir moves {dn:e}, final value {df:e}");
    }
}

#[test]
fn degov1_engine_torque_is_the_actuator_output_td_earlier() {
    // Closed loop, a load step: τ = Pm/(1 + Δω) is y2 of the same run exactly TD = 0.3 s
    // earlier (30 steps: the history holds every step).
    let text = droop_study(1, 20.0, 10.0, "at 1 s load step +0.1 pu").replace("TD 0 s", "TD 0.3 s");
    let ir = ir_of(&text);
    let (out, names) = run_all_vars(&ir.studies[0], 0);
    let (t, y2) = (&out.trace.t, var(&out.trace, &names, "DIESEL.degov1.y2"));
    let (pm, dw) = (var(&out.trace, &names, "DIESEL.degov1.Pm"), var(&out.trace, &names, "DIESEL.rotor.dw"));
    let mut worst: f64 = 0.0;
    for i in 0..t.len() {
        // At the event the trace has two rows; the delayed time is a step, one row.
        let Some(k) = t.iter().rposition(|&s| (s - (t[i] - 0.3)).abs() < 1e-9) else { continue };
        worst = worst.max((pm[i] / (1.0 + dw[i]) - y2[k]).abs());
    }
    eprintln!("τ(t) against y2(t − TD): {worst:e}");
    // Exact but for Newton's stopping on the row 0 = Pm − τ·(1 + Δω) (|F_y| ≤ 1e-10).
    assert!(worst < 1e-10, "{worst:e}");
    assert!(pm.iter().zip(&dw).any(|(p, w)| (p / (1.0 + w) - 0.7).abs() > 1e-3), "the torque moves");
}

/// [`unit_study`] with HYGOV on an elastic water column of wave travel time `te` (s).
fn elastic_unit_study(te: f64, end_s: f64, step_ms: f64, body: &str) -> String {
    unit_study(end_s, step_ms, body).replace("governor hygov { ", &format!("governor hygov {{ Te {te} s  "))
}

#[test]
fn hygov_on_an_elastic_column_starts_at_rest_and_settles_on_the_droop_solution() {
    assert_at_rest(&elastic_unit_study(0.5, 20.0, 10.0, ""));
    // At rest the wave states carry nothing: the steady state after a load step is HYGOV's.
    let ir = ir_of(&elastic_unit_study(0.5, 150.0, 10.0, "at 1 s load step +0.1 pu"));
    let (out, names) = run_all_vars(&ir.studies[0], 0);
    let (dw, c) = droop_steady_state(0.7, 0.8, 0.05, 0.86, 0.07, 2.0, 1.0);
    let last = |n: &str| *var(&out.trace, &names, n).last().expect("non-empty");
    assert!((last("G.rotor.dw") - dw).abs() < 1e-9, "Δω {} vs {dw}", last("G.rotor.dw"));
    for state in ["G.hygov.c", "G.hygov.g", "G.hygov.q", "G.hygov.y1"] {
        assert!((last(state) - c).abs() < 1e-9, "{state} {} vs {c}", last(state));
    }
    assert!(last("G.hygov.y2").abs() < 1e-9);
}

#[test]
fn hygov_on_an_elastic_column_tends_to_the_rigid_one_as_the_wave_time_vanishes() {
    // The speed after a load step approaches the rigid column's as Te → 0, the gap falling
    // about as Te² (1 ms steps, so that the column's mode near π/Te is resolved).
    let body = "at 1 s load step +0.1 pu";
    let speed = |text: &str| {
        let ir = ir_of(text);
        let (out, names) = run_all_vars(&ir.studies[0], 0);
        var(&out.trace, &names, "G.rotor.dw")
    };
    let rigid = speed(&unit_study(10.0, 1.0, body));
    let dip = rigid.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut last = f64::INFINITY;
    for te in [0.2, 0.1, 0.05, 0.025] {
        let elastic = speed(&elastic_unit_study(te, 10.0, 1.0, body));
        assert_eq!(elastic.len(), rigid.len());
        let gap = elastic.iter().zip(&rigid).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        eprintln!("elastic HYGOV Te {te} s: max |Δω − Δω_hygov| {gap:.3e} pu (dip {dip:.4} pu)");
        assert!(gap < 0.4 * last, "Te {te}: {gap:e} after {last:e}");
        last = gap;
    }
    assert!(last < 1e-3 * dip, "{last:e}");
}

/// The diesel unit of [`diesel_study`] with a GGOV1 of typical gas-turbine data (droop 4 %,
/// feedback `rselect`, acceleration limiter off): the study text.
fn ggov1_study(rselect: i8, end: f64, events: &str) -> String {
    let ggov1 = format!(
        "ggov1 {{ Rselect {rselect}  Flag 0  R 0.04  Tpelec 1 s  maxerr 0.05  minerr -0.05  Kpgov 10  Kigov 2 /s  \
         Kdgov 0 s  Tdgov 1 s  Vmax 1  Vmin 0.15  Tact 0.5 s  Kturb 1.5  Wfnl 0.2  Tb 0.1 s  Tc 0 s  Teng 0 s  \
         Tfload 3 s  Kpload 2  Kiload 0.67 /s  Ldref 1  Dm 0  Ropen 0.1 pu/s  Rclose -0.1 pu/s  Kimw 0 /s  \
         Aset 0.1 pu/s  Ka 0  Ta 0.1 s  Trate 0 pu  db 0  Tsa 4 s  Tsb 5 s  Rup 99 pu/s  Rdown -99 pu/s }}"
    );
    diesel_study(end, 10.0, events)
        .replace("degov { T1 0 s  T2 0 s  T3 0 s  K 3  T4 3 s  T5 1 s  T6 0.1 s  TD 0 s  TMAX 2  TMIN -0.1 }", &ggov1)
}

#[test]
fn ggov1_starts_at_rest_and_its_jacobian_is_the_derivative() {
    for rselect in [1, 0, -1, -2] {
        let c = assert_at_rest(&ggov1_study(rselect, 20.0, ""));
        let mut dae = c.dae;
        let z: Vec<f64> = c.z0.iter().enumerate().map(|(i, v)| v + 0.001 * ((i % 5) as f64 - 2.0)).collect();
        assert_jacobian_matches(&mut dae, &z, 1e-6);
    }
}

#[test]
fn ggov1_settles_on_its_droop_line_with_the_load_damping() {
    // err = 0 at rest: Rselect 1, Δω = −R·(Pe − Pe0); Rselect −1, −2, Δω = −R·(va − va0) =
    // −(R/Kturb)·(Pm − Pm0) (Flag 0, Dm 0); Rselect 0, Δω = 0. On the isolated unit Pe = Pm =
    // PL + KD·Δω(1 + Δω), which gives DEGOV1's quadratic with the droop R or R/Kturb.
    for (rselect, droop) in [(1, 0.04), (-1, 0.04 / 1.5), (-2, 0.04 / 1.5), (0, 0.0)] {
        let ir = ir_of(&ggov1_study(rselect, 200.0, "at 1 s load step +0.1 pu"));
        let (out, names) = run_all_vars(&ir.studies[0], 0);
        let last = |n: &str| *var(&out.trace, &names, n).last().expect("rows");
        let want = if droop == 0.0 { 0.0 } else { droop_speed(1, droop, 1.0, 0.7, 0.1) };
        let dw = last("DIESEL.rotor.dw");
        eprintln!("GGOV1 Rselect {rselect}: Δω {dw:.10} against {want:.10}");
        assert!((dw - want).abs() < 1e-8, "Rselect {rselect}: Δω {dw} against {want}");
        let pm = last("DIESEL.ggov1.Pm");
        assert!((pm - (0.8 + dw * (1.0 + dw))).abs() < 1e-8, "Rselect {rselect}: Pm {pm}");
        let va = last("DIESEL.ggov1.va");
        assert!((va - (pm / 1.5 + 0.2)).abs() < 1e-8, "Rselect {rselect}: valve {va}");
    }
}

fn hygov2_study(ki: f64, end: f64, events: &str) -> String {
    let hygov2 = format!(
        "hygov2 {{ KP 1  KI {ki} /s  KA 10  T1 0.5 s  T2 0.05 s  T3 1 s  T4 0.1 s  T5 1 s  T6 0.5 s  TR 6 s  RTEMP 0.4  \
         R 0.05  VELM 0.2 pu/s  GMAX 1  GMIN 0  PMAX 1.25 }}"
    );
    diesel_study(end, 10.0, events)
        .replace("degov { T1 0 s  T2 0 s  T3 0 s  K 3  T4 3 s  T5 1 s  T6 0.1 s  TD 0 s  TMAX 2  TMIN -0.1 }", &hygov2)
}

#[test]
fn hygov2_settles_on_its_droop_line_or_isochronous() {
    // ε = 0 at rest: with KI = 0, KP·Δω = R·(g0 − g) and Pm = PMAX·g, a droop D = R/(KP·PMAX)
    // in power; on the isolated unit Pm = PL + KD·Δω(1 + Δω), DEGOV1's quadratic with that
    // droop. With KI > 0 the speed PI's integral brings the speed back to nominal and the unit
    // carries the new load, Pm = 0.8. KA 10, T1 0.5 s: with the validation case's KA 1,
    // T1 0.1 s the gate's inner loop T3·s² + KA(R + RTEMP)(1 + sT1) is barely damped (ζ ≈ 0.04)
    // and the isolated unit does not settle.
    for ki in [0.0, 0.1] {
        let c = assert_at_rest(&hygov2_study(ki, 20.0, ""));
        let mut dae = c.dae;
        let z: Vec<f64> = c.z0.iter().enumerate().map(|(i, v)| v + 0.001 * ((i % 5) as f64 - 2.0)).collect();
        assert_jacobian_matches(&mut dae, &z, 1e-6);
        let ir = ir_of(&hygov2_study(ki, 300.0, "at 1 s load step +0.1 pu"));
        let (out, names) = run_all_vars(&ir.studies[0], 0);
        let last = |n: &str| *var(&out.trace, &names, n).last().expect("rows");
        let want = if ki == 0.0 { droop_speed(1, 0.05 / 1.25, 1.0, 0.7, 0.1) } else { 0.0 };
        let (dw, pm, g) = (last("DIESEL.rotor.dw"), last("DIESEL.hygov2.Pm"), last("DIESEL.hygov2.g"));
        eprintln!("HYGOV2 KI {ki}: Δω {dw:.10} against {want:.10}, Pm {pm:.10}, gate {g:.10}");
        assert!((dw - want).abs() < 1e-8, "KI {ki}: Δω {dw} against {want}");
        assert!((pm - (0.8 + dw * (1.0 + dw))).abs() < 1e-8 && (pm - 1.25 * g).abs() < 1e-9, "KI {ki}: Pm {pm}");
    }
}

#[test]
fn ggov1_load_limiter_caps_the_power_at_ldref() {
    // A step beyond the load limit: 0.7 + 0.35 pu against Ldref = 1. The temperature lag
    // brings the load limiter into control; at rest Pm = Ldref and the speed sits below the
    // droop line, where the load and its damping meet Ldref: 1.05 + KD·Δω(1 + Δω) = 1.
    let ir = ir_of(&ggov1_study(1, 300.0, "at 1 s load step +0.35 pu"));
    let (out, names) = run_all_vars(&ir.studies[0], 0);
    let last = |n: &str| *var(&out.trace, &names, n).last().expect("rows");
    let (pm, dw) = (last("DIESEL.ggov1.Pm"), last("DIESEL.rotor.dw"));
    let want = small_root(1.0, 1.0, 0.05);
    eprintln!("GGOV1 on its load limit: Pm {pm:.10}, Δω {dw:.10} against {want:.10}");
    assert!((pm - 1.0).abs() < 1e-8 && (dw - want).abs() < 1e-8, "Pm {pm}, Δω {dw}");
    assert!(dw < droop_speed(1, 0.04, 1.0, 0.7, 0.35) - 1e-3, "below the droop line");
}
