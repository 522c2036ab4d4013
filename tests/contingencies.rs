//! `contingencies { trip KIND PATTERN … }`: one case per element in service, named after it,
//! tripping it at the statement's time (1 s by default) on top of the study's own events; a
//! generator's contingency trips that generator.

use freqstudy::diagnostic::render_all;
use freqstudy::ir::{Element, EventAction, Ir, Study};
use freqstudy::results::expect::of_run;
use freqstudy::study;
use std::path::Path;

/// The seven-generator grid of `tests/network/all_models.study` (lines L17 … L87 join each
/// generator's bus to B7), with `body` as a study on it.
fn grid_study(body: &str) -> Ir {
    let text = format!("use \"all_models.study\"\n\nstudy n1 {{\n{body}\n}}\n");
    let c = study::check_str("n1.study", &text, Path::new("tests/network"));
    c.ir.unwrap_or_else(|| panic!("{}\n{text}", render_all(&c.diags, &c.sources)))
}

fn n1(ir: &Ir) -> &Study {
    ir.studies.iter().find(|s| s.name == "n1").expect("study n1")
}

fn names(st: &Study) -> Vec<&str> {
    st.cases.iter().map(|c| c.name.as_str()).collect()
}

/// The trips a case makes: (time, element).
fn trips(st: &Study, case: &str) -> Vec<(f64, Element)> {
    let c = st.cases.iter().find(|c| c.name == case).expect("case");
    c.events
        .iter()
        .filter_map(|e| match e.action {
            EventAction::Trip(el) => Some((e.t, el)),
            _ => None,
        })
        .collect()
}

#[test]
fn each_entry_expands_to_one_case_per_element_in_service_named_after_it() {
    let ir = grid_study(
        "    simulate 5 s step 10 ms
    record frequency(coi)
    at 3 s load step LD7 +5 MW
    case base \"no contingency\"
    contingencies {
        trip generator *
        trip line L?7
    }",
    );
    let st = n1(&ir);
    let gens: Vec<String> = (1..=7).map(|i| format!("trip_G{i}")).collect();
    let lines: Vec<String> =
        ["L17", "L27", "L37", "L47", "L57", "L67", "L87"].iter().map(|l| format!("trip_{l}")).collect();
    let mut want: Vec<&str> = vec!["base"];
    want.extend(gens.iter().map(String::as_str));
    want.extend(lines.iter().map(String::as_str));
    assert_eq!(names(st), want, "cases in the order written, elements in the order declared");

    let g3 = ir.generators.iter().position(|g| g.name == "G3").expect("G3");
    assert_eq!(trips(st, "trip_G3"), vec![(1.0, Element::Generator(g3))], "the default time is 1 s");
    let l57 = ir.network.branches.iter().position(|b| b.name == "L57").expect("L57");
    assert_eq!(trips(st, "trip_L57"), vec![(1.0, Element::Line(l57))]);
    assert!(trips(st, "base").is_empty());
    let case = |n: &str| st.cases.iter().find(|c| c.name == n).expect("case");
    assert_eq!(case("trip_G3").label, "trip generator G3");
    // Combined with the study's own events: the load step is in every case.
    for c in &st.cases {
        assert!(c.events.iter().any(|e| e.t == 3.0 && matches!(e.action, EventAction::LoadStep { .. })), "{}", c.name);
    }
}

#[test]
fn a_statement_may_give_the_time_and_patterns_leave_out_what_is_out_of_service() {
    let text = std::fs::read_to_string("tests/network/all_models.study").expect("grid");
    // The same grid with G7 (and its line) out of service in a dispatch of its own.
    let off =
        text.replace("    G7 { p 50 MW  v 1.02 pu }\n", "    G7 L87 off\n").replace("dispatch raw", "dispatch no_g7");
    let tmp = tempfile::tempdir().expect("tempdir");
    std::fs::write(tmp.path().join("grid.study"), off).expect("grid");
    let study = "use \"grid.study\"\n\nstudy n1 {\n    simulate 5 s step 10 ms\n    record frequency(coi)\n    \
                 contingencies at 2.5 s {\n        trip generator G*\n        trip line *\n    }\n}\n";
    let c = study::check_str("n1.study", study, tmp.path());
    let ir = c.ir.unwrap_or_else(|| panic!("{}", render_all(&c.diags, &c.sources)));
    let st = n1(&ir);
    assert_eq!(st.cases.len(), 6 + 6, "{:?}", names(st));
    assert!(!names(st).contains(&"trip_G7") && !names(st).contains(&"trip_L87"), "{:?}", names(st));
    assert!(st.cases.iter().all(|c| c.events.iter().all(|e| e.t == 2.5)));
}

#[test]
fn a_generator_contingency_trips_that_generator() {
    let ir = grid_study(
        "    loads constant impedance
    simulate 3 s step 10 ms
    record pe(G3) pe(G4) frequency(coi)
    contingencies {
        trip generator G3
        trip generator G4
    }",
    );
    let st = n1(&ir);
    let si = ir.studies.iter().position(|s| s.name == "n1").expect("n1");
    for (k, (unit, mw)) in [("G3", 70.0), ("G4", 60.0)].iter().enumerate() {
        let run = study::simulate_case(&ir.studies[si], k);
        let out = run.result.as_ref().unwrap_or_else(|_| panic!("trip_{unit} failed"));
        let pe = out.trace.column(k);
        let before = out.trace.t.iter().zip(&pe).rfind(|(t, _)| **t < 1.0).map(|(_, p)| *p).expect("before");
        let after = out.trace.t.iter().zip(&pe).filter(|(t, _)| **t > 1.0).map(|(_, p)| p.abs()).fold(0.0, f64::max);
        // pe is on the unit's rating (100 MVA): its dispatched power before, nothing after.
        assert!((before * 100.0 - mw).abs() < 0.5, "{unit}: pe {before} pu before the trip");
        assert!(after < 1e-9, "{unit} still delivers {after} pu after its trip");
        // The other unit keeps running, and the loss is the tripped unit's power.
        let other = out.trace.column(1 - k);
        assert!(other.last().is_some_and(|p| p.abs() > 0.3), "the other unit stopped");
        let d = run.disturbance.as_ref().expect("disturbance");
        let lost = of_run(
            st,
            &st.cases[k],
            &out.trace,
            d,
            &run.operations,
            &freqstudy::ir::Metric::Case(freqstudy::ir::CaseMetric::PowerLost),
        );
        assert!(lost.clone().is_some_and(|v| v.is_ok_and(|v| (v - mw).abs() < 0.5)), "{unit}: power lost {lost:?}");
    }
}

#[test]
fn bad_entries_are_refused_once_at_the_statement_with_a_span() {
    let text = "use \"all_models.study\"\n\nstudy n1 {\n    simulate 5 s step 10 ms\n    record frequency(coi)\n    \
                contingencies {\n        trip generatr *\n        trip line Q*\n        trip line L17\n        trip line *\n    }\n}\n";
    let c = study::check_str("n1.study", text, Path::new("tests/network"));
    assert!(c.ir.is_none());
    let at = |d: &freqstudy::diagnostic::Diag| &text[d.labels[0].span.start as usize..d.labels[0].span.end as usize];
    let messages: Vec<(&str, &str, &str)> = c.diags.iter().map(|d| (d.code, d.message.as_str(), at(d))).collect();
    assert!(
        messages.contains(&("freqstudy::unknown_name", "unknown element kind `generatr`", "generatr")),
        "{messages:?}"
    );
    let kind = c.diags.iter().find(|d| d.message.contains("generatr")).expect("kind");
    assert!(kind.help.as_deref().is_some_and(|h| h.contains("did you mean `generator`")), "{:?}", kind.help);
    assert!(messages.contains(&("freqstudy::unknown_name", "no line matches `Q*`", "Q*")), "{messages:?}");
    // `L17` written out and matched by `*` again: two cases of one name.
    assert!(messages.iter().any(|m| m.0 == "freqstudy::duplicate_name" && m.1.contains("trip_L17")), "{messages:?}");
    assert_eq!(c.diags.len(), 3, "{}", render_all(&c.diags, &c.sources));
}
