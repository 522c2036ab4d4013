//! "Did you mean" for every unknown name, one test per context: a study that works, with one
//! name misspelt, must be refused with a help line that starts with the name meant (the help
//! line of every unknown name is built by `diagnostic::suggest`).

use freqstudy::diagnostic::{Diag, render_all};
use freqstudy::study::{self, Checked, Selection};
use std::path::Path;

/// An isolated-unit study with two cases, a metric check and a plot.
const ISOLATED: &str = r#"
generator CHRF_G1 {
    rating 7.1375 MVA
    governor hygov {
        R 0.05  r 0.85  Tr 1.1 s  Tf 0.05 s  Tg 0.2 s  VELM 0.0333 pu/s
        Gmax 1.0  Gmin 0.07  Tw 0.89 s  At 0.86  Dturb 2.0  qNL 0.07
    }
}

study hygov_step {
    isolated unit CHRF_G1 { H 1.435 s  KD 1  load 0.7 pu }
    simulate 20 s step 10 ms
    at 1 s load step +0.1 pu
    record speed(CHRF_G1) pm(CHRF_G1)
    case slow "Tr 2 s" { governor CHRF_G1 { Tr 2 s } }
    case later "a later step" { at 2 s set CHRF_G1.governor.Gmax = 0.9 }
    expect slow nadir(speed(CHRF_G1)) > 0.5 pu
    plot speed "Speed" speed(CHRF_G1) cases slow later
}

sweep tr {
    study hygov_step case slow
    vary governor.Tr in [1 s, 2 s]
    compute min_damping
}
"#;

fn network() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/examples/island_4bus.study");
    std::fs::read_to_string(path).expect("the example study")
}

/// `text` with its first `from` replaced by `to` (which must be there).
fn edited(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` is not in the study");
    text.replacen(from, to, 1)
}

fn check(text: &str) -> Checked {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/examples");
    study::check_str("misspelt.study", text, &dir)
}

/// The first diagnostic with `code`; fails with all of them rendered when there is none.
fn diag<'c>(c: &'c Checked, code: &str) -> &'c Diag {
    match c.diags.iter().find(|d| d.code == code) {
        Some(d) => d,
        None => panic!("no {code} among:\n{}", render_all(&c.diags, &c.sources)),
    }
}

/// The study is refused with `code`, whose help line suggests `meant` first.
fn suggests(text: &str, code: &str, meant: &str) -> Checked {
    let c = check(text);
    assert!(c.ir.is_none(), "the misspelt study was accepted");
    let d = diag(&c, code);
    let help = d.help.as_deref().unwrap_or_default();
    let want = format!("did you mean `{meant}`?");
    assert!(help.starts_with(&want), "{code}: help `{help}` does not start with `{want}`");
    assert!(help.len() > want.len(), "{code}: the help line says only `{help}`, not what is accepted");
    c
}

#[test]
fn the_unedited_studies_are_accepted() {
    for text in [ISOLATED.to_string(), network()] {
        let c = check(&text);
        assert!(c.ir.is_some(), "{}", render_all(&c.diags, &c.sources));
    }
}

#[test]
fn governor_parameter_and_no_second_error_for_it() {
    let c = suggests(&edited(ISOLATED, "Dturb 2.0", "Dtrub 2.0"), "freqstudy::unknown_parameter", "Dturb");
    // The parameter meant is not reported again as missing.
    assert_eq!(c.diags.len(), 1, "{}", render_all(&c.diags, &c.sources));
}

#[test]
fn a_wrong_case_counts_half() {
    suggests(&edited(ISOLATED, "VELM", "velm"), "freqstudy::unknown_parameter", "VELM");
}

#[test]
fn isolated_unit_parameter() {
    let c = suggests(&edited(ISOLATED, "load 0.7 pu", "laod 0.7 pu"), "freqstudy::unknown_parameter", "load");
    assert!(!c.diags.iter().any(|d| d.code == "freqstudy::missing_parameter"));
}

#[test]
fn machine_parameter() {
    suggests(&edited(&network(), "S12 0.4", "S21 0.4"), "freqstudy::unknown_parameter", "S12");
}

#[test]
fn exciter_parameter() {
    suggests(&edited(&network(), "EMAX 4", "EMXA 4"), "freqstudy::unknown_parameter", "EMAX");
}

#[test]
fn motor_parameter() {
    suggests(&edited(&network(), "Xm 3.5", "Xmm 3.5"), "freqstudy::unknown_parameter", "Xm");
}

#[test]
fn load_parameter() {
    suggests(&edited(&network(), "kpf 1.5", "kfp 1.5"), "freqstudy::unknown_parameter", "kpf");
}

#[test]
fn case_override_parameter() {
    suggests(&edited(ISOLATED, "{ Tr 2 s }", "{ Trr 2 s }"), "freqstudy::unknown_parameter", "Tr");
}

#[test]
fn set_target_parameter() {
    suggests(&edited(ISOLATED, "governor.Gmax = 0.9", "governor.Gmxa = 0.9"), "freqstudy::unknown_parameter", "Gmax");
}

#[test]
fn set_target_part() {
    suggests(&edited(ISOLATED, "governor.Gmax = 0.9", "govenor.Gmax = 0.9"), "freqstudy::unknown_name", "governor");
}

#[test]
fn set_target_unit() {
    suggests(&edited(ISOLATED, "set CHRF_G1.", "set CHRF_G2."), "freqstudy::unknown_name", "CHRF_G1");
}

#[test]
fn vary_parameter() {
    suggests(&edited(ISOLATED, "vary governor.Tr", "vary governor.Trr"), "freqstudy::unknown_parameter", "Tr");
}

#[test]
fn channel_kind() {
    suggests(&edited(ISOLATED, "record speed(", "record sped("), "freqstudy::unknown_name", "speed");
}

#[test]
fn network_channel_kind() {
    suggests(
        &edited(&network(), "record frequency(GRID)", "record frequnecy(GRID)"),
        "freqstudy::unknown_name",
        "frequency",
    );
}

#[test]
fn channel_device() {
    suggests(&edited(ISOLATED, "pm(CHRF_G1)", "pm(CHRF_GI)"), "freqstudy::unknown_name", "CHRF_G1");
}

#[test]
fn recorded_channel_in_a_plot() {
    suggests(
        &edited(ISOLATED, "\"Speed\" speed(CHRF_G1)", "\"Speed\" speed(CHRF_G)"),
        "freqstudy::unknown_name",
        "speed(CHRF_G1)",
    );
}

#[test]
fn recorded_channel_in_a_metric() {
    suggests(&edited(ISOLATED, "nadir(speed(CHRF_G1))", "nadir(pm(CHRF_G))"), "freqstudy::unknown_name", "pm(CHRF_G1)");
}

#[test]
fn model_name() {
    suggests(&edited(ISOLATED, "governor hygov", "governor hygvo"), "freqstudy::unknown_name", "hygov");
}

#[test]
fn case_in_an_expect() {
    suggests(&edited(ISOLATED, "expect slow", "expect slwo"), "freqstudy::unknown_name", "slow");
}

#[test]
fn case_in_a_plot() {
    suggests(&edited(ISOLATED, "cases slow later", "cases slow latre"), "freqstudy::unknown_name", "later");
}

#[test]
fn colour_of_a_case() {
    let text = edited(ISOLATED, r#"case slow "Tr 2 s" {"#, r#"case slow "Tr 2 s" colour ornage {"#);
    suggests(&text, "freqstudy::unknown_name", "orange");
}

#[test]
fn case_on_the_command_line() {
    let c = check(ISOLATED);
    let ir = c.ir.expect("the study is accepted");
    let sel = Selection { case: Some("slwo".into()), ..Selection::default() };
    let Err(d) = study::run(&ir, &sel, &|_| {}) else { panic!("`--case slwo` was accepted") };
    assert_eq!(d.code, "freqstudy::unknown_name");
    assert!(d.help.as_deref().unwrap_or_default().starts_with("did you mean `slow`?"), "{:?}", d.help);
}

#[test]
fn study_on_the_command_line() {
    let c = check(ISOLATED);
    let ir = c.ir.expect("the study is accepted");
    let sel = Selection { study: Some("hygov_stpe".into()), ..Selection::default() };
    let Err(d) = study::run(&ir, &sel, &|_| {}) else { panic!("`--study hygov_stpe` was accepted") };
    assert_eq!(d.code, "freqstudy::unknown_name");
    assert!(d.help.as_deref().unwrap_or_default().starts_with("did you mean `hygov_step`?"), "{:?}", d.help);
}

#[test]
fn study_of_a_sweep() {
    suggests(
        &edited(ISOLATED, "study hygov_step case", "study hygov_stpe case"),
        "freqstudy::unknown_name",
        "hygov_step",
    );
}

#[test]
fn metric() {
    suggests(&edited(ISOLATED, "expect slow nadir(", "expect slow nadri("), "freqstudy::unknown_name", "nadir");
}

#[test]
fn metric_of_a_sweep() {
    suggests(&edited(ISOLATED, "compute min_damping", "compute min_dampign"), "freqstudy::unknown_name", "min_damping");
}

#[test]
fn generator() {
    suggests(
        &edited(&network(), "trip generator DIESEL2", "trip generator DEISEL2"),
        "freqstudy::unknown_name",
        "DIESEL2",
    );
}

#[test]
fn isolated_unit_generator() {
    suggests(&edited(ISOLATED, "isolated unit CHRF_G1", "isolated unit CHFR_G1"), "freqstudy::unknown_name", "CHRF_G1");
}

#[test]
fn bus() {
    suggests(&edited(&network(), "load TOWN at GRID", "load TOWN at GIRD"), "freqstudy::unknown_bus", "GRID");
}

#[test]
fn load() {
    suggests(&edited(&network(), "loads TOWN", "loads TWON"), "freqstudy::unknown_name", "TOWN");
}

#[test]
fn branch() {
    let text = edited(&network(), "at 1 s trip generator DIESEL2", "at 1 s trip transformer T_HDY");
    suggests(&text, "freqstudy::unknown_name", "T_HYD");
}

#[test]
fn dispatch() {
    suggests(
        &edited(&network(), "dispatch winter_valley\n    simulate", "dispatch winter_valey\n    simulate"),
        "freqstudy::unknown_name",
        "winter_valley",
    );
}

#[test]
fn relay_kind() {
    suggests(
        &edited(&network(), "UFLS underfrequency", "UFLS underfreqeuncy"),
        "freqstudy::unknown_name",
        "underfrequency",
    );
}

#[test]
fn relay_setting() {
    let text = edited(
        &network(),
        "at 1 s trip generator DIESEL2",
        "at 1 s trip generator DIESEL2\n    at 2 s set UFLS.stage1.treshold = 48 Hz",
    );
    suggests(&text, "freqstudy::unknown_parameter", "stage1.threshold");
}

#[test]
fn generator_in_a_switch() {
    suggests(
        &edited(&network(), "{ governor HYDRO off }", "{ governor HYDOR off }"),
        "freqstudy::unknown_name",
        "HYDRO",
    );
}

#[test]
fn relay_in_a_switch() {
    suggests(&edited(&network(), "{ shedding off }", "{ relay UFSL off }"), "freqstudy::unknown_name", "UFLS");
}

#[test]
fn network_channel_device() {
    suggests(&edited(&network(), "pm(HYDRO) pm(DIESEL1)", "pm(HYDOR) pm(DIESEL1)"), "freqstudy::unknown_name", "HYDRO");
}

#[test]
fn function() {
    suggests(&edited(ISOLATED, "Tr 1.1 s", "Tr kundr_tr(Tw)"), "freqstudy::unknown_name", "kundur_tr");
}

#[test]
fn conventions() {
    suggests(
        &edited(
            &network(),
            "    dispatch winter_valley\n    simulate",
            "    dispatch winter_valley\n    conventions pssee\n    simulate",
        ),
        "freqstudy::unknown_name",
        "psse",
    );
}

#[test]
fn unit() {
    suggests(&edited(ISOLATED, "step 10 ms", "step 10 mss"), "freqstudy::unknown_unit", "ms");
}

#[test]
fn keyword_of_a_statement() {
    suggests(&edited(ISOLATED, "simulate 20 s", "simulat 20 s"), "freqstudy::syntax", "simulate");
}

#[test]
fn keyword_of_an_event() {
    suggests(&edited(ISOLATED, "at 1 s load step", "at 1 s laod step"), "freqstudy::syntax", "load");
}

#[test]
fn keyword_of_an_item() {
    suggests(&edited(ISOLATED, "generator CHRF_G1 {", "generater CHRF_G1 {"), "freqstudy::syntax", "generator");
}
