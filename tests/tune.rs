//! The tune driver end to end: its optimum is feasible, re-evaluates to the value it reports,
//! beats every point the search tried, and does not depend on the thread count. (The
//! optimiser's accuracy on functions with known minima is tested in src/optimize.rs.)

mod common;

use common::{HYGOV_SEED, ir_of};
use freqstudy::study::{evaluate, tune};

fn tune_ir() -> freqstudy::ir::Ir {
    ir_of(&format!(
        "generator G {{ rating 7.1375 MVA  governor hygov {{ {HYGOV_SEED} }} }}\n\
         study s {{ isolated unit G {{ TM 2.87 s  KD 1  load 0.7 pu }}  simulate 25 s step 20 ms\n\
           at 1 s load step +0.1 pu  record speed(G) }}\n\
         tune t {{ study s  vary governor.r from 0.2 to 1.5  vary governor.Tr from 0.5 s to 4 s\n\
           minimize itae(speed(G))  subject_to relative_overshoot(speed(G)) <= 1 % }}\n"
    ))
}

#[test]
fn the_optimum_is_feasible_reproducible_and_the_best_point_tried() {
    let ir = tune_ir();
    let t = &ir.tunes[0];
    let results = tune::run_tune(&ir, 0, &tune::settings(), &|_| {});
    let r = &results[0];
    let o = &r.optimum;
    assert!(o.value.is_finite());
    assert!(o.evaluations <= tune::settings().max_evaluations);
    // Inside the bounds.
    assert!((0.2..=1.5).contains(&o.x[0]) && (0.5..=4.0).contains(&o.x[1]), "{:?}", o.x);
    // Re-evaluating the optimum gives the reported objective and meets the constraint.
    let study = &ir.studies[0];
    let targets: Vec<_> = t.vars.iter().map(|v| &v.target).collect();
    let (values, why) = evaluate::evaluate(
        study,
        &evaluate::variant(&study.cases[0], &targets, &o.x),
        &freqstudy::results::tune::tune_metrics(t),
    );
    assert!(why.is_none());
    assert_eq!(values[0], o.value);
    assert!(values[1] <= 0.01, "overshoot {} above the limit", values[1]);
    assert_eq!(r.optimum_values, values);
    // No point of the search was better, and the start (the seed's r 0.85, Tr 1.1 s) is worse.
    assert!(o.history.iter().all(|e| e.value.is_nan() || e.value >= o.value));
    assert!(r.start_values[0] > o.value);
}

#[test]
fn a_tune_gives_the_same_optimum_on_one_and_two_threads() {
    let ir = tune_ir();
    let run = |n: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().expect("pool");
        pool.install(|| tune::run_tune(&ir, 0, &tune::settings(), &|_| {}))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a[0].optimum, b[0].optimum);
}
