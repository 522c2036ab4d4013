//! Fast frequency response and synthetic inertia of a converter source (docs/models.md,
//! "Constant-power source"), on the two-bus island of `tests/network/ffr.study` and on the
//! shipped four-bus example: each test checks the physics against a closed form or a property
//! that holds whatever the stored outputs are.

mod common;

use common::{assert_jacobian_matches, edited, freqstudy, max_abs, residual_at_start};
use freqstudy::compile;
use freqstudy::dae::Dae;
use freqstudy::ir::Ir;
use freqstudy::solver::{self, LogEntry};

const F0: f64 = 50.0;

/// The test data's run, and an 80 s one with the linear swing (the droop lines are exact).
const SIMULATE: &str = "simulate 30 s step 5 ms";
const LONG: &str = "simulate 80 s step 5 ms\n    conventions andes";

fn text() -> String {
    std::fs::read_to_string("tests/network/ffr.study").expect("test data")
}

/// The park's block as the test data writes it.
const PARK: &str = "fdb 0.05 Hz  Tf 0.05 s  Tp 0.1 s  Pmax 0.75 pu  Pmin 0 pu";

/// The test data with the park's response parameters replaced by `park` in the base (so in
/// every case) and further `(from, to)` edits.
fn with_park(park: &str, edits: &[(&str, &str)]) -> Ir {
    let mut all = vec![(PARK, park)];
    all.extend_from_slice(edits);
    edited(text(), &all)
}

/// A run recording every variable, with the system left in its final modes.
struct Run {
    t: Vec<f64>,
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
    log: Vec<LogEntry>,
    dae: Dae,
    /// The study's channels by name, with their column.
    channels: Vec<(String, usize)>,
}

impl Run {
    fn of(ir: &Ir, case: &str) -> Run {
        let st = &ir.studies[0];
        let c = st.cases.iter().position(|c| c.name == case).unwrap_or_else(|| panic!("no case {case}"));
        let compiled = compile::compile(st, &st.cases[c]).expect("compiles");
        let mut dae = compiled.dae;
        let all: Vec<usize> = (0..dae.len()).collect();
        let out = solver::simulate(&mut dae, &compiled.z0, &compiled.schedule, &all, compiled.options)
            .unwrap_or_else(|f| panic!("case {case} fails: {f:?}"));
        let w = all.len();
        let rows = out.trace.values.chunks(w).map(<[f64]>::to_vec).collect();
        let channels = st.channels.iter().map(|c| c.name.clone()).zip(compiled.channels.iter().copied()).collect();
        Run { t: out.trace.t.clone(), names: dae.names.clone(), rows, log: out.log, dae, channels }
    }

    /// The trace of variable `name` (`WIND.constant_power.Pord`).
    fn var(&self, name: &str) -> Vec<f64> {
        let j = self.names.iter().position(|n| n == name).unwrap_or_else(|| panic!("no {name} in {:?}", self.names));
        self.rows.iter().map(|r| r[j]).collect()
    }

    /// The trace of a recorded channel (`frequency(coi)`).
    fn channel(&self, name: &str) -> Vec<f64> {
        let (_, j) = self.channels.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no channel {name}"));
        self.rows.iter().map(|r| r[*j]).collect()
    }

    fn last(&self, name: &str) -> f64 {
        *self.var(name).last().expect("rows")
    }

    /// The index of the first row at or after `t`.
    fn at(&self, t: f64) -> usize {
        self.t.iter().position(|x| *x >= t - 1e-12).expect("a row at t")
    }
}

/// The shipped four-bus example, its park's block replaced by `park`.
fn example(park: &str) -> Ir {
    let text = std::fs::read_to_string("scenarios/examples/island_4bus.study").expect("the example");
    edited(text, &[("machine constant_power { Vbrk 0.7  Imax 1.1 }", park)])
}

#[test]
fn without_a_response_a_study_runs_bit_for_bit_as_before() {
    // The example's park (no response) against the same park with time constants and limits
    // but no gain: the same system, the same numbers to the last bit.
    let plain = Run::of(&example("machine constant_power { Vbrk 0.7  Imax 1.1 }"), "A");
    let written =
        "machine constant_power { Vbrk 0.7  Imax 1.1  fdb 0.1 Hz  Tf 0.05 s  Tp 0.1 s  Pmax 1 pu  Pmin 0 pu }";
    let same = Run::of(&example(written), "A");
    assert_eq!(plain.names, same.names);
    assert_eq!((&plain.t, &plain.rows), (&same.t, &same.rows), "bit for bit");
    // With the response built but held inside a deadband wider than the excursion, the park's
    // order stays exactly at its dispatch, and the rest of the system moves as without it.
    let held = "machine constant_power { Vbrk 0.7  Imax 1.1  Dup 20  fdb 5 Hz  Tf 0.05 s  Tp 0.1 s }";
    let held = Run::of(&example(held), "A");
    let p0 = 2.73 / 9.0;
    assert!(held.var("WIND.constant_power.Pord").iter().all(|p| (p - p0).abs() < 1e-15), "the order holds");
    assert_eq!(plain.t, held.t);
    let mut worst: f64 = 0.0;
    for name in plain.names.iter().filter(|n| !n.starts_with("WIND.")) {
        let (a, b) = (plain.var(name), held.var(name));
        worst = worst.max(a.iter().zip(&b).map(|(x, y)| (x - y).abs() / (1.0 + x.abs())).fold(0.0, f64::max));
    }
    eprintln!("with the response held: largest change of any other variable {worst:e}");
    assert!(worst < 1e-8, "{worst:e}");
}

#[test]
fn every_case_starts_at_rest_at_the_power_flow_point() {
    let ir = with_park(&format!("{PARK}  Hsyn 4 s  Dup 20  Ddn 10"), &[]);
    // The power flow converges to 1e-8 pu; the park's own equations are exact at its start.
    let worst = residual_at_start(&ir.studies[0]);
    eprintln!("max residual at t = 0: {worst:e}");
    assert!(worst < 1e-8, "max |dx/dt|, |g| at t = 0: {worst:e}");
    let flat =
        Run::of(&with_park(&format!("{PARK}  Hsyn 4 s  Dup 20"), &[("    at 1 s load step LD2 +6 MW\n", "")]), "none");
    for name in ["B2.frequency.f", "WIND.constant_power.xf", "WIND.constant_power.Pord", "G1.gencls.dw"] {
        let v = flat.var(name);
        assert!(max_abs(&v.iter().map(|x| x - v[0]).collect::<Vec<_>>()) < 1e-9, "{name} drifts without an event");
    }
}

#[test]
fn network_jacobian_matches_finite_differences_with_limits_free_and_active() {
    let ir = with_park(&format!("{PARK}  Hsyn 4 s  Dup 20  Ddn 10"), &[]);
    let st = &ir.studies[0];
    let c = compile::compile(st, &st.cases[0]).expect("compiles");
    let mut dae = c.dae;
    let z: Vec<f64> = c.z0.iter().enumerate().map(|(i, v)| v * (1.0 + 0.003 * ((i % 7) as f64 - 3.0))).collect();
    assert_jacobian_matches(&mut dae, &z, 1e-5);
    // Little headroom (Pmax 0.6 pu, 1 MW above the dispatch): the command ends on its ceiling,
    // the frequency below the deadband; the Jacobian in those modes.
    let tight = with_park("fdb 0.05 Hz  Tf 0.05 s  Tp 0.1 s  Pmax 0.6 pu  Pmin 0 pu  Hsyn 4 s  Dup 20  Ddn 10", &[]);
    let mut run = Run::of(&tight, "none");
    let park = run.dae.slots.iter().find(|s| s.name == "WIND" && s.device.n_guards() == 4).expect("the park");
    assert_eq!(park.device.mode(), "at Pmax");
    let z = run.rows.last().expect("rows").clone();
    assert_jacobian_matches(&mut run.dae, &z, 1e-5);
}

#[test]
fn the_droop_settles_on_its_line_outside_the_deadband() {
    // Droop only, 80 s so that the governor has settled. Lossless network, constant-power load,
    // the linear swing (`conventions andes`: PSS/E's `Pm/(1 + Δω)` would leave `Pm·Δω` at the
    // shaft): the 6 MW step is shared by the unit's droop (40 MVA / R 0.05) and the park's
    // (Dup·60 MVA) beyond its deadband b = fdb/f0: −Δf·(S1/R + Dup·Sp) = ΔPL + Dup·Sp·b.
    let ir = with_park(&format!("{PARK}  Dup 20  Ddn 10"), &[(SIMULATE, LONG)]);
    let run = Run::of(&ir, "none");
    let b = 0.05 / F0;
    let df = run.last("B2.frequency.f") / F0 - 1.0;
    let p0 = 35.0 / 60.0;
    let dp = run.last("WIND.constant_power.Pord") - p0;
    // The park's change is what the final frequency dictates: −Dup·(Δf + b).
    eprintln!("final Δf {df:e} pu, park ΔP {dp:e} pu, −Dup·(Δf + b) = {:e}", -20.0 * (df + b));
    assert!((dp + 20.0 * (df + b)).abs() < 1e-9, "ΔP {dp} against −Dup·(Δf + b) {}", -20.0 * (df + b));
    assert!((run.last("WIND.constant_power.Pe") - p0 - dp).abs() < 1e-12, "the park delivers its order");
    let want = -(6.0 + 20.0 * 60.0 * b) / (40.0 / 0.05 + 20.0 * 60.0);
    eprintln!("final Δf {df:e} pu against the droop lines' {want:e}");
    assert!((df - want).abs() < 1e-7, "Δf {df} against {want}");
}

/// The RoCoF of the centre-of-inertia frequency (the unit's speed) over `[t1, t2]`, Hz/s.
fn rocof(run: &Run, t1: f64, t2: f64) -> f64 {
    let f = run.channel("frequency(coi)");
    let (i, j) = (run.at(t1), run.at(t2));
    (f[j] - f[i]) / (run.t[j] - run.t[i])
}

#[test]
fn synthetic_inertia_adds_to_the_units_inertia() {
    // No governor, no droop, no deadband, the linear swing: an isolated 2H·S system, the park
    // tied stiffly to the unit (xs and the line a tenth of the test data's). With the park on
    // the same footing as H·S, the RoCoF is ΔP·f0/(2(H·S1 + Hsyn·Sp)) once the lags (the bus
    // meter's 20 ms, Tf, Tp) have passed, and closer to it the smaller Tf and Tp are.
    let free = |park: &str| {
        with_park(
            park,
            &[
                ("xs 0.2 pu", "xs 0.02 pu"),
                ("x 0.05 pu", "x 0.005 pu"),
                ("    governor tgov1 { R 0.05  T1 0.5 s  VMAX 1.0  VMIN 0  T2 2.1 s  T3 7 s  Dt 0 }\n", ""),
                (SIMULATE, "simulate 2 s step 1 ms\n    conventions andes"),
            ],
        )
    };
    let h_only = -6.0 * F0 / (2.0 * 3.0 * 40.0);
    let r0 = rocof(&Run::of(&free("Tf 50 ms  Tp 100 ms"), "none"), 1.5, 2.0);
    eprintln!("RoCoF of the unit alone: {r0} Hz/s against {h_only}");
    assert!((r0 - h_only).abs() < 1e-6 * h_only.abs(), "{r0} against {h_only}");
    let with_hsyn = -6.0 * F0 / (2.0 * (3.0 * 40.0 + 4.0 * 60.0));
    let mut last = f64::INFINITY;
    for (tf, tp, tol) in [("50 ms", "100 ms", 5e-3), ("10 ms", "10 ms", 1e-4), ("2 ms", "2 ms", 1e-4)] {
        let r = rocof(&Run::of(&free(&format!("Tf {tf}  Tp {tp}  Hsyn 4 s")), "none"), 1.5, 2.0);
        let error = ((r - with_hsyn) / with_hsyn).abs();
        eprintln!("Tf {tf}, Tp {tp}: RoCoF {r} Hz/s against {with_hsyn}: relative error {error:e}");
        assert!(error < tol && error < last, "Tf {tf}: {r} against {with_hsyn}");
        last = error;
    }
}

#[test]
fn the_inertial_command_is_the_derivative_of_the_filtered_frequency() {
    // Synthetic inertia alone: after the step the park's command moves by −2·Hsyn·dxf/dt, the
    // derivative of its filtered measurement. The recorded xf is integrated by the trapezoid,
    // so (xf[i+1] − xf[i])/h is the mean of its derivative at both ends: read the command
    // against it.
    let ir = with_park("Tf 50 ms  Tp 100 ms  Hsyn 4 s", &[(SIMULATE, "simulate 2 s step 1 ms")]);
    let run = Run::of(&ir, "none");
    let (xf, pcmd, pord) =
        (run.var("WIND.constant_power.xf"), run.var("WIND.constant_power.Pcmd"), run.var("WIND.constant_power.Pord"));
    let p0 = 35.0 / 60.0;
    let start = run.at(1.0) + 1;
    let (mut worst, mut largest): (f64, f64) = (0.0, 0.0);
    for i in start..start + 300 {
        let h = run.t[i + 1] - run.t[i];
        let slope = (xf[i + 1] - xf[i]) / h;
        let inertial = -0.5 * (pcmd[i] + pcmd[i + 1] - 2.0 * p0) / (2.0 * 4.0);
        worst = worst.max((slope - inertial).abs());
        largest = largest.max(slope.abs());
    }
    eprintln!("|dxf/dt + ΔPcmd/(2·Hsyn)| over the first 300 ms: {worst:e} pu/s (|dxf/dt| up to {largest:e})");
    assert!(worst < 1e-7 * largest, "{worst:e}");
    eprintln!("ΔPcmd 50, 100, 300, 500 ms after the step: {:?}", [50, 100, 300, 500].map(|k| pcmd[start + k] - p0));
    assert!(pcmd[start + 500] - p0 > 0.02, "the park responds to the falling frequency");
    // Its power follows the command through Tp: Tp·(Pord[i+1] − Pord[i])/h = mean of Pcmd − Pord.
    let i = start + 100;
    let lag = 0.1 * (pord[i + 1] - pord[i]) / (run.t[i + 1] - run.t[i]);
    let mean = 0.5 * (pcmd[i] - pord[i] + pcmd[i + 1] - pord[i + 1]);
    assert!((lag - mean).abs() < 1e-9, "Tp lag: {lag} against {mean}");
}

#[test]
fn the_ceiling_clamps_the_park_and_releases_it() {
    // Pmax 0.6 pu is 1 MW above the dispatch: the inertial and droop demand pass it at once.
    let ir = with_park("fdb 0.05 Hz  Tf 0.05 s  Tp 0.1 s  Pmax 0.6 pu  Pmin 0 pu  Hsyn 4 s  Dup 20  Ddn 10", &[]);
    let run = Run::of(&ir, "none");
    let pcmd = run.var("WIND.constant_power.Pcmd");
    let pord = run.var("WIND.constant_power.Pord");
    assert!(pord.iter().all(|p| *p <= 0.6), "never above Pmax");
    assert!(pcmd.iter().any(|p| *p > 0.7), "the command asks for more");
    let clamped =
        run.log.iter().find(|e| e.device == "WIND" && e.text == "power order free → at Pmax").expect("clamps");
    assert!(clamped.t >= 1.0 && clamped.t < 1.1, "at {}", clamped.t);
    assert!((run.last("WIND.constant_power.Pord") - 0.6).abs() < 1e-9, "held at its ceiling");
    // A second step gives the load back: the order leaves its ceiling and returns to the dispatch.
    let back = with_park(
        "fdb 0.05 Hz  Tf 0.05 s  Tp 0.1 s  Pmax 0.6 pu  Pmin 0 pu  Hsyn 4 s  Dup 20  Ddn 10",
        &[
            ("    at 1 s load step LD2 +6 MW\n", "    at 1 s load step LD2 +6 MW\n    at 10 s load step LD2 -6 MW\n"),
            (SIMULATE, LONG),
        ],
    );
    let run = Run::of(&back, "none");
    let order: Vec<&LogEntry> =
        run.log.iter().filter(|e| e.device == "WIND" && e.text.starts_with("power order")).collect();
    let before = order.iter().rfind(|e| e.t < 10.0).expect("on its ceiling before 10 s");
    assert_eq!(before.text, "power order free → at Pmax", "the first step's kick and rebound, then held");
    let released = order.iter().find(|e| e.t >= 10.0).expect("releases");
    assert_eq!(released.text, "power order at Pmax → free");
    let p0 = 35.0 / 60.0;
    assert!((run.last("WIND.constant_power.Pord") - p0).abs() < 1e-6, "back at the dispatch");
    // The 5 MW left fall on the unit's droop: Δf = −(6 − 1) MW / (40 MVA / 0.05).
    let lines = with_park(
        "fdb 0.05 Hz  Tf 0.05 s  Tp 0.1 s  Pmax 0.6 pu  Pmin 0 pu  Hsyn 4 s  Dup 20  Ddn 10",
        &[(SIMULATE, LONG)],
    );
    let df = Run::of(&lines, "none").last("B2.frequency.f") / F0 - 1.0;
    assert!((df + 5.0 / 800.0).abs() < 1e-7, "Δf {df}");
}

#[test]
fn halving_the_step_moves_the_frequency_by_less_than_5e_3_hz_and_2e_5_hz_after_50_ms() {
    // The load step jumps the bus angle: the meter's 20 ms filter and the derivative take it in
    // the first 50 ms, where the step matters most (Hz for the frequency, pu for the order);
    // after them the traces agree closely.
    let park = format!("{PARK}  Hsyn 4 s  Dup 20  Ddn 10");
    let coarse = Run::of(&with_park(&park, &[(SIMULATE, "simulate 10 s step 5 ms")]), "none");
    let fine = Run::of(&with_park(&park, &[(SIMULATE, "simulate 10 s step 2.5 ms")]), "none");
    for (name, tol, tol_late) in [("B2.frequency.f", 5e-3, 2e-5), ("WIND.constant_power.Pord", 5e-3, 2e-5)] {
        let (a, b) = (coarse.var(name), fine.var(name));
        let (mut worst, mut late): (f64, f64) = (0.0, 0.0);
        for (i, t) in coarse.t.iter().enumerate() {
            // The n-th row at a time in one trace is the n-th at it in the other (an event
            // has a row before and one after it).
            let nth = coarse.t[..i].iter().filter(|u| (*u - t).abs() < 1e-9).count();
            let Some(k) = fine.t.iter().enumerate().filter(|(_, u)| (*u - t).abs() < 1e-9).nth(nth).map(|(k, _)| k)
            else {
                continue;
            };
            let d = (a[i] - b[k]).abs();
            worst = worst.max(d);
            if *t > 1.05 {
                late = late.max(d);
            }
        }
        eprintln!("{name}: 5 ms against 2.5 ms: {worst:e}, after 1.05 s {late:e}");
        assert!(worst < tol && late < tol_late, "{name}: 5 ms against 2.5 ms: {worst:e}, after 1.05 s {late:e}");
    }
}

#[test]
fn the_example_study_shows_the_nadir_rise_with_inertia_and_droop() {
    // Its `expect` statements: below the first shedding stage without a response, above it
    // with synthetic inertia or droop, higher still with both.
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().to_string_lossy().into_owned();
    let r = freqstudy(&["run", "tests/network/ffr.study", "-o", &out]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(stdout.matches("  pass").count(), 8, "{stdout}");
}
