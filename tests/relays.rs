//! Load-shedding relays and case switches on a four-bus island (`tests/network/ufls.study`):
//! a unit trips at 1 s; each test checks a property of the relay logic or of the physics that
//! holds whatever the stored outputs are.

mod common;

use common::{assert_jacobian_matches, ir_of};
use freqstudy::compile;
use freqstudy::ir::Ir;
use freqstudy::results::{CaseRun, Operation, mw_shed, stages_operated};
use freqstudy::study;

fn text() -> String {
    std::fs::read_to_string("tests/network/ufls.study").expect("test data")
}

/// The test data with `(from, to)` replacements made in order.
fn variant(edits: &[(&str, &str)]) -> Ir {
    let mut t = text();
    for (from, to) in edits {
        assert!(t.contains(from), "test data lacks `{from}`");
        t = t.replacen(from, to, 1);
    }
    ir_of(&t)
}

fn case(ir: &Ir, name: &str) -> CaseRun {
    let st = &ir.studies[0];
    let c = st.cases.iter().position(|c| c.name == name).expect("case");
    let run = study::simulate_case(st, c);
    assert!(run.result.is_ok(), "case {name} runs");
    run
}

/// The log's time of a relay's text (the first entry that contains it).
fn logged(run: &CaseRun, device: &str, text: &str) -> Option<f64> {
    let log = &run.result.as_ref().ok()?.log;
    log.iter().find(|e| e.device == device && e.text.contains(text)).map(|e| e.t)
}

/// Frequency of bus B3 (the first channel) and its times.
fn f_b3(run: &CaseRun) -> (Vec<f64>, Vec<f64>) {
    let o = run.result.as_ref().expect("ran");
    (o.trace.t.clone(), o.trace.column(0))
}

/// The first time after `after` at which `f` falls through `level`, interpolated.
fn crossing(t: &[f64], f: &[f64], level: f64, after: f64) -> f64 {
    (1..t.len())
        .find(|&i| t[i - 1] > after && f[i - 1] > level && f[i] <= level)
        .map(|i| t[i - 1] + (t[i] - t[i - 1]) * (f[i - 1] - level) / (f[i - 1] - f[i]))
        .expect("the frequency crosses the level")
}

fn of(ops: &[Operation], device: &str, stage: usize) -> Vec<Operation> {
    ops.iter().filter(|o| o.device == device && o.stage == stage).cloned().collect()
}

#[test]
fn a_stage_sheds_at_the_crossing_plus_pickup_plus_breaker_time_whatever_the_step() {
    let coarse = case(&ir_of(&text()), "with_shedding");
    let fine = case(&variant(&[("step 5 ms", "step 1 ms")]), "with_shedding");
    let (t, f) = f_b3(&coarse);
    // UF3 stage 1 (49.2 Hz, pickup 200 ms, breaker 80 ms); the trip's angle jump at 1 s makes
    // the meters spike for a few steps, so look after it.
    let cross = crossing(&t, &f, 49.2, 1.1);
    for run in [&coarse, &fine] {
        let op = of(&run.operations, "UF3", 1);
        assert_eq!(op.len(), 2, "one row per load");
        let started = logged(run, "UF3", "stage 1 picking up").expect("picks up");
        assert!((op[0].t - (started + 0.2 + 0.08)).abs() < 1e-6, "{} vs {started} + 0.28", op[0].t);
        // The pickup starts at the crossing, to within one step of the coarse trace.
        assert!((started - cross).abs() < 5e-3, "picked up at {started}, crossing at {cross}");
    }
    let (a, b) = (of(&coarse.operations, "UF3", 1)[0].t, of(&fine.operations, "UF3", 1)[0].t);
    eprintln!("UF3 stage 1 sheds at {a:.6} s (5 ms), {b:.6} s (1 ms); crossing {cross:.6} s");
    assert!((a - b).abs() < 1e-3, "the shed time moves with the step: {a} vs {b}");
}

#[test]
fn a_stage_sheds_its_fraction_of_the_initial_load_and_no_more() {
    let run = case(&ir_of(&text()), "with_shedding");
    // 10 % of LD3 (40 MW) and LD4 (30 MW); RC4 sheds 15 % of LD4.
    let uf = of(&run.operations, "UF3", 1);
    let mw: Vec<(String, f64)> = uf.iter().map(|o| (o.element.clone(), o.mw)).collect();
    assert_eq!(mw.len(), 2);
    assert!((mw[0].1 - 4.0).abs() < 1e-9 && mw[0].0 == "LD3", "{mw:?}");
    assert!((mw[1].1 - 3.0).abs() < 1e-9 && mw[1].0 == "LD4", "{mw:?}");
    let rc = of(&run.operations, "RC4", 1);
    assert_eq!(rc.len(), 1);
    assert!((rc[0].mw - 4.5).abs() < 1e-9);
    // Each stage operates once, and what it takes off shows in the frequency: after the
    // last operation the island settles above where it would without shedding.
    assert_eq!(stages_operated(&run.operations), 2, "{:?}", run.operations);
    assert!((mw_shed(&run.operations) - 11.5).abs() < 1e-9);
    let off = case(&ir_of(&text()), "no_shedding");
    let (fa, fb) = (f_b3(&run).1, f_b3(&off).1);
    assert!(fa.last() > fb.last(), "shedding raises the final frequency");
}

#[test]
fn a_relay_does_not_operate_above_its_threshold_or_when_the_frequency_recovers_before_pickup() {
    let run = case(&ir_of(&text()), "with_shedding");
    let (t, f) = f_b3(&run);
    let nadir = f.iter().copied().fold(f64::INFINITY, f64::min);
    // UF3's stage 3 (47 Hz) sits below the nadir: it never picks up.
    assert!(nadir > 47.0, "nadir {nadir}");
    assert!(of(&run.operations, "UF3", 3).is_empty() && logged(&run, "UF3", "stage 3").is_none());
    // SLOW3 (49.5 Hz for 4 s): the frequency dips below and comes back within 4 s.
    let below = crossing(&t, &f, 49.5, 1.1);
    let started = logged(&run, "SLOW3", "stage 1 picking up").expect("picks up");
    let reset = logged(&run, "SLOW3", "stage 1 reset").expect("resets");
    assert!((started - below).abs() < 5e-3);
    assert!(reset - started < 4.0, "recovered after {} s", reset - started);
    assert!(of(&run.operations, "SLOW3", 1).is_empty(), "{:?}", run.operations);
}

#[test]
fn shedding_off_sheds_nothing() {
    let ir = ir_of(&text());
    for name in ["no_shedding", "no_governor"] {
        let run = case(&ir, name);
        assert!(run.operations.is_empty(), "{name}: {:?}", run.operations);
        assert!(run.result.as_ref().expect("ran").log.iter().all(|e| e.device != "UF3" && e.device != "RC4"));
    }
    // `relay R off` switches one relay off and leaves the others in service.
    let one = variant(&[("{ shedding off }", "{ relay UF3 off }")]);
    let run = case(&one, "no_shedding");
    assert!(of(&run.operations, "UF3", 1).is_empty());
    assert_eq!(of(&run.operations, "RC4", 1).len(), 1);
}

#[test]
fn with_every_governor_and_shedding_off_the_load_damping_alone_sets_the_final_frequency() {
    let ir = variant(&[("simulate 20 s", "simulate 80 s")]);
    let run = case(&ir, "no_governor");
    let f = f_b3(&run).1;
    // Lossless network: G1 keeps Pm0 = 60 MW; the loads (70 MW, constant power, kpf 1.5) take
    // P0·(1 + kpf·x) at speed deviation x, and the PSS/E swing equation balances Pm0/(1 + x)
    // against it (docs/models.md, swing equation): kpf·P0·x² + (1 + kpf)·P0·x + P0 − Pm0 = 0.
    let (p0, pm0, kpf): (f64, f64, f64) = (70.0, 60.0, 1.5);
    let (a, b, c) = (kpf * p0, (1.0 + kpf) * p0, p0 - pm0);
    let x = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    let predicted = 50.0 * (1.0 + x);
    let last = *f.last().expect("samples");
    eprintln!("final {last:.6} Hz, predicted {predicted:.6} Hz");
    assert!((last - predicted).abs() < 1e-3, "final {last} Hz, predicted {predicted} Hz");
}

#[test]
fn the_relays_start_at_rest_and_their_jacobian_is_exact() {
    let ir = ir_of(&text());
    let st = &ir.studies[0];
    let c = compile::compile(st, &st.cases[0]).expect("compiles");
    let mut dae = c.dae.clone();
    let mut f = vec![f64::NAN; dae.len()];
    dae.residual(&c.z0, &mut f);
    assert!(f.iter().all(|x| x.abs() < 1e-8), "max residual {:e}", f.iter().fold(0.0f64, |m, x| m.max(x.abs())));
    assert_jacobian_matches(&mut dae, &c.z0, 1e-6);
}

#[test]
fn bad_relays_are_diagnosed() {
    let cases = [
        ("stage 49.2 Hz for 200 ms shed 10 %", "stage 51 Hz for 200 ms shed 10 %", "not below 50 Hz"),
        ("stage 48.8 Hz for 200 ms shed 10 %", "stage 48.8 Hz for 200 ms shed 80 %", "sheds 110 %"),
        ("loads LD3 LD4\n", "loads LD3 LD5\n", "unknown load `LD5`"),
        ("filter 100 ms  breaker 80 ms", "breaker 80 ms", "missing filter"),
        ("stage -0.5 Hz/s", "stage 0.5 Hz/s", "not a fall"),
        ("relay SLOW3 underfrequency", "relay SLOW3 underfrequncy", "did you mean `underfrequency`"),
    ];
    for (from, to, want) in cases {
        let t = text().replacen(from, to, 1);
        let d = common::diagnostics_of(&t);
        assert!(d.iter().any(|m| m.contains(want)), "`{to}`: expected `{want}` in {d:?}");
    }
    let d = common::diagnostics_of(&text().replacen("{ shedding off }", "{ governor G9 off }", 1));
    assert!(d.iter().any(|m| m.contains("no generator matches `G9`")), "{d:?}");
}

#[test]
fn a_set_event_before_the_trip_moves_a_stage_threshold_and_fraction() {
    // UF3's stage 3 (47 Hz) sits below the nadir and never picks up; raised to 49.4 Hz and
    // cut to 5 % before the trip it picks up where the frequency falls through 49.4 Hz and
    // sheds 5 % of LD3 (40 MW) and LD4 (30 MW). The cases without shedding would refuse a
    // set on a relay they switch off.
    let set =
        "at 0.5 s set UF3.stage3.threshold = 49.4 Hz\n    at 0.5 s set UF3.stage3.fraction = 5 %\n    at 1 s trip";
    let before = case(&ir_of(&text()), "with_shedding");
    assert!(of(&before.operations, "UF3", 3).is_empty());
    let only_shedding = [
        ("at 1 s trip", set),
        ("case no_shedding \"shedding off\" { shedding off }", ""),
        ("case no_governor \"governor and shedding off\" { shedding off  governor G1 off }", ""),
    ];
    let run = case(&variant(&only_shedding), "with_shedding");
    let (t, f) = f_b3(&run);
    let cross = crossing(&t, &f, 49.4, 1.1);
    let started = logged(&run, "UF3", "stage 3 picking up").expect("picks up");
    assert!((started - cross).abs() < 5e-3, "picked up at {started}, crossing at {cross}");
    let op = of(&run.operations, "UF3", 3);
    let mw: Vec<f64> = op.iter().map(|o| o.mw).collect();
    eprintln!("UF3 stage 3 at 49.4 Hz: picks up at {started:.4} s (crossing {cross:.4} s), sheds {mw:?} MW");
    assert_eq!(mw.len(), 2, "{:?}", run.operations);
    assert!((mw[0] - 2.0).abs() < 1e-9 && (mw[1] - 1.5).abs() < 1e-9, "{mw:?}");
    assert!((op[0].t - (started + 0.2 + 0.08)).abs() < 1e-6, "sheds after pickup and breaker: {}", op[0].t);
}

#[test]
fn each_study_runs_on_its_dispatch_one_of_them_from_another_file() {
    // `use "dispatches/summer_peak.study"` brings a dispatch in; each study names its own.
    let c = study::check(std::path::Path::new("tests/network/seasons.study"));
    let ir = c.ir.expect("checks");
    for (name, g1_mw) in [("winter", 60.0), ("summer", 64.0)] {
        let st = ir.studies.iter().find(|s| s.name == name).expect("study");
        let o = study::run_case(st, &st.cases[0]).unwrap_or_else(|_| panic!("{name} runs"));
        // pm(G1) starts at the dispatch's power on G1's 80 MVA rating.
        let pm0 = o.trace.column(1)[0];
        assert!((pm0 - g1_mw / 80.0).abs() < 1e-6, "{name}: pm0 {pm0}");
    }
}

#[test]
fn a_relay_on_a_bus_left_without_a_source_is_blocked_and_sheds_nothing() {
    // tests/network/dead_island.study: line L23 opens at 1 s and bus B3 with its 20 MW load
    // is lost. Its meter then reads 0 Hz; a relay there must not "shed" the lost load.
    let text = std::fs::read_to_string("tests/network/dead_island.study").expect("test data");
    let relay = "relay UF3 underfrequency at B3 {\n    loads LD3\n    breaker 50 ms\n    \
                 stage 49.5 Hz for 100 ms shed 10 %\n}\n";
    let ir = ir_of(&text.replacen("dispatch base", &format!("{relay}dispatch base"), 1));
    let st = &ir.studies[0];
    let run = study::simulate_case(st, 0);
    assert!(run.result.is_ok(), "the case runs");
    assert!(run.operations.is_empty(), "no stage operates: {:?}", run.operations);
    assert_eq!(mw_shed(&run.operations), 0.0);
}
