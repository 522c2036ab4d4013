//! Snapshots of the middle stages (`freqstudy emit ast|ir|dae`) of shipped studies: one
//! isolated unit (scenarios/linear/fig9.study, Kundur's linear hydro unit) and one network
//! (scenarios/validation/psse_test01.study, a GENCLS machine against an infinite bus), plus
//! the DAE of a HYGOV case and of a network unit with machine, exciter and governor. A change
//! to the parser, the lowering or the compiler that moves any of them shows here as a diff to
//! review (`cargo insta review`, or `INSTA_UPDATE=always cargo test --test emit` and `git diff`).

use freqstudy::limits::Limits;
use freqstudy::source::SourceMap;
use freqstudy::study::Selection;
use freqstudy::study::emit::{Stage, emit};
use std::path::Path;

fn emitted(file: &str, stage: Stage, case: Option<&str>) -> String {
    let sel = Selection { study: None, case: case.map(str::to_string), shard: None };
    emit(Path::new(file), stage, &sel, &Limits::default()).unwrap_or_else(|(diags, sources): (_, SourceMap)| {
        panic!("{file}: {}", freqstudy::diagnostic::render_all(&diags, &sources))
    })
}

#[test]
fn isolated_unit_stages() {
    let file = "scenarios/linear/fig9.study";
    insta::assert_snapshot!("fig9_ast", emitted(file, Stage::Ast, None));
    insta::assert_snapshot!("fig9_ir", emitted(file, Stage::Ir, None));
    insta::assert_snapshot!("fig9_dae", emitted(file, Stage::Dae, None));
}

#[test]
fn network_stages() {
    let file = "scenarios/validation/psse_test01.study";
    insta::assert_snapshot!("psse_test01_ast", emitted(file, Stage::Ast, None));
    insta::assert_snapshot!("psse_test01_ir", emitted(file, Stage::Ir, None));
    insta::assert_snapshot!("psse_test01_dae", emitted(file, Stage::Dae, None));
}

#[test]
fn dae_of_a_hygov_case_and_of_a_network_unit() {
    insta::assert_snapshot!(
        "fig13_rt085_tr11_dae",
        emitted("scenarios/hygov/fig13.study", Stage::Dae, Some("rt085_tr11"))
    );
    insta::assert_snapshot!("psse_tgov1_dae", emitted("scenarios/validation/psse_tgov1.study", Stage::Dae, None));
}

#[test]
fn every_emit_is_the_same_bytes_every_time() {
    for stage in [Stage::Ast, Stage::Ir, Stage::Dae] {
        let a = emitted("scenarios/validation/psse_sexs.study", stage, None);
        let b = emitted("scenarios/validation/psse_sexs.study", stage, None);
        assert_eq!(a, b, "{stage:?}: two emits differ");
    }
}
