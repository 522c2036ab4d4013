//! `freqstudy fmt`: the canonical layout (docs/language.md, "Layout") is idempotent, keeps the
//! meaning of every file (the IR, spans aside), keeps comments and blank lines, and every
//! shipped scenario is in it.
//!
//! proptest is not a dependency of the crate: the properties are checked over every shipped
//! scenario and every example of docs/language.md instead of generated inputs.

mod common;

use common::freqstudy;

use freqstudy::diagnostic::render_all;
use freqstudy::study;
use freqstudy::syntax::format::format;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scenarios() -> Vec<PathBuf> {
    let files = study::golden::scenario_files(&root().join("scenarios"));
    assert!(files.len() > 20, "scenarios found: {files:?}");
    files
}

/// The IR of `text` read as the file `name` of `dir`, spans stripped.
fn ir(name: &str, text: &str, dir: &Path) -> serde_json::Value {
    common::ir_without_spans(name, text, dir).unwrap_or_else(|| {
        let c = study::check_str(name, text, dir);
        panic!("{name} does not check:\n{}", render_all(&c.diags, &c.sources))
    })
}

fn fmt(text: &str) -> String {
    let once = format(text).unwrap_or_else(|d| panic!("format refused:\n{d:?}\n{text}"));
    let twice = format(&once).expect("formatted text parses");
    assert_eq!(twice, once, "not idempotent; first pass:\n{once}");
    once
}

/// `format` is idempotent and lowering its output gives the input's IR.
fn assert_keeps_meaning(name: &str, text: &str, dir: &Path) {
    let formatted = fmt(text);
    assert_eq!(ir(name, &formatted, dir), ir(name, text, dir), "{name}: the IR changed; formatted:\n{formatted}");
}

/// The shipped files with their layout scrambled: tokens spread over lines, spaces doubled.
fn scrambled(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let (code, comment) = match line.find('#') {
            Some(i) if !line[..i].contains('"') => (&line[..i], &line[i..]),
            _ => (line, ""),
        };
        // `{` ends its line, `}` starts one, indentation gone, runs of blank lines added.
        let code = code.trim().replace("  ", "   ");
        // (A comment after a `{` would move to a line of its own: such lines keep their braces.)
        let code = if comment.is_empty() { code.replace('{', "{\n").replace('}', "\n}") } else { code };
        out.push_str(&code);
        out.push_str(comment);
        out.push('\n');
        if line.trim().is_empty() {
            out.push_str("\n\n");
        }
    }
    out
}

#[test]
fn every_scenario_formats_idempotently_and_keeps_its_ir() {
    for f in scenarios() {
        let text = std::fs::read_to_string(&f).expect("scenario");
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let dir = f.parent().unwrap();
        assert_keeps_meaning(&name, &text, dir);
        let messy = scrambled(&text);
        assert_keeps_meaning(&name, &messy, dir);
        // The layout does not depend on how the file was laid out.
        assert_eq!(fmt(&messy), fmt(&text), "{}: scrambled layout formats differently", f.display());
    }
}

#[test]
fn every_language_example_formats_idempotently_and_keeps_its_ir() {
    let md = std::fs::read_to_string(root().join("docs/language.md")).expect("docs");
    let (mut n, mut block) = (0, None::<String>);
    for line in md.lines() {
        match (&mut block, line.strip_prefix("```")) {
            (None, Some(info)) if info.trim() == "study" => block = Some(String::new()),
            (Some(text), Some("")) => {
                // As tests/docs.rs resolves the examples' `use`.
                let unit = if text.contains("use \"kundur_unit.study\"") { "linear" } else { "hygov" };
                assert_keeps_meaning("example.study", text, &root().join("scenarios").join(unit));
                n += 1;
                block = None;
            }
            (Some(text), _) => {
                text.push_str(line);
                text.push('\n');
            }
            _ => {}
        }
    }
    assert!(n > 5, "{n} examples");
}

#[test]
fn every_shipped_scenario_is_formatted() {
    let files: Vec<String> = scenarios().iter().map(|f| f.to_string_lossy().into_owned()).collect();
    let mut args = vec!["fmt", "--check"];
    args.extend(files.iter().map(String::as_str));
    let out = freqstudy(&args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "run `freqstudy fmt scenarios/**/*.study`:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn changing_one_number_changes_one_line() {
    let cases = [
        ("scenarios/hygov/table6.study", "Tr 1.1 s }", "Tr 1.125 s }"),
        ("scenarios/hygov/chrf_g1.study", "VELM 0.0333 pu/s", "VELM 0.04 pu/s"),
        ("scenarios/hygov/chrf_g1.study", "frequency 50 Hz", "frequency 60.0 Hz"),
        ("scenarios/validation/psse/gast.study", "Tqo' 0.4 s", "Tqo' 0.45 s"),
        ("scenarios/validation/psse/gast.study", "x 0.12 pu", "x 0.1 pu"),
        ("scenarios/hygov/fig13.study", "-0.032 pu", "-0.0325 pu"),
    ];
    for (file, from, to) in cases {
        let text = std::fs::read_to_string(root().join(file)).expect("scenario");
        assert_eq!(fmt(&text), text, "{file} is not formatted");
        assert!(text.contains(from), "{file} has no `{from}`");
        let changed = fmt(&text.replacen(from, to, 1));
        let (a, b): (Vec<&str>, Vec<&str>) = (text.lines().collect(), changed.lines().collect());
        assert_eq!(a.len(), b.len(), "{file}: `{from}` → `{to}` changed the number of lines");
        let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(differ, 1, "{file}: `{from}` → `{to}` changed {differ} lines");
    }
}

#[test]
fn check_prints_a_diff_and_fails_on_an_unformatted_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("messy.study");
    let messy = "generator G {\n  rating 100 MVA\n  governor hydro_linear { TW 2 s  TG 0.2 s  RP 0.05  RT 0.38  TR 5 s }\n}\n\n\n\nstudy s {\nisolated unit G { load 0.7 pu }\n  simulate 10 s step 10 ms\n  record   speed(G)\n}\n";
    std::fs::write(&path, messy).expect("write");
    let p = path.to_string_lossy().into_owned();

    let out = freqstudy(&["fmt", "--check", &p]);
    assert_eq!(out.status.code(), Some(1));
    let diff = String::from_utf8_lossy(&out.stdout);
    assert!(diff.starts_with(&format!("--- {p}\n+++ {p} (formatted)\n@@ ")), "{diff}");
    assert!(diff.contains("\n-  record   speed(G)\n") && diff.contains("\n+    record speed(G)\n"), "{diff}");
    assert!(diff.contains("\n-\n"), "the extra blank lines are removed:\n{diff}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), messy, "--check changed the file");

    let out = freqstudy(&["fmt", &p]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let formatted = std::fs::read_to_string(&path).unwrap();
    assert_eq!(formatted, format(messy).unwrap());
    let out = freqstudy(&["fmt", "--check", &p]);
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stdout.is_empty());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "a temporary file was left");
}

#[test]
fn a_file_that_does_not_parse_gets_diagnostics_and_is_not_touched() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("bad.study");
    let bad = "study s {\n    simulate 10 s step\n";
    std::fs::write(&path, bad).expect("write");
    let p = path.to_string_lossy().into_owned();
    for args in [vec!["fmt", &p], vec!["fmt", "--check", &p]] {
        let out = freqstudy(&args);
        assert_eq!(out.status.code(), Some(1));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("freqstudy::syntax"), "{stderr}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), bad);
    }
    assert!(format(bad).is_err());
}

// Tricky inputs -------------------------------------------------------------------------------

#[test]
fn comments_stay_where_they_are() {
    let text = "# header\n#   second line\n\ngenerator G {   # trailing the opener\n  # before rating\n  rating 100 MVA # trailing\n  governor hydro_linear {\n    TW 2 s   # water\n    # inside a block\n    TG 0.2 s  RP 0.05  RT 0.38  TR 5 s\n    # before the closer\n  }  # after the closer\n  # last in the body\n}\n# at the end\n";
    let want = "# header\n#   second line\n\ngenerator G {  # trailing the opener\n    # before rating\n    rating 100 MVA  # trailing\n    governor hydro_linear {\n        TW 2 s  # water\n        # inside a block\n        TG 0.2 s\n        RP 0.05\n        RT 0.38\n        TR 5 s\n        # before the closer\n    }  # after the closer\n    # last in the body\n}\n# at the end\n";
    assert_eq!(fmt(text), want);
    // A `#` in a string is no comment.
    let s = "system \"grid #1\" { frequency 50 Hz }  # real\n";
    assert_eq!(fmt(s), s);
}

#[test]
fn two_comments_on_one_printed_line() {
    // The statement is printed on one line; the first comment goes before it.
    let text = "generator G { rating 1 MVA }\nstudy s {\n    isolated unit G { load 0.7 pu }\n    simulate 10 s step 10 ms\n    at 1 s  # when\n      load step +0.1 pu  # what\n}\n";
    let out = fmt(text);
    assert!(out.contains("    # when\n    at 1 s load step +0.1 pu  # what\n"), "{out}");
}

#[test]
fn blank_lines_are_kept_and_collapsed() {
    let text = "\n\ngenerator A { rating 1 MVA }\n\n\n\ngenerator B { rating 1 MVA }\ngenerator C {\n\n    rating 1 MVA\n\n\n    governor hydro_linear { TW 2 s }\n\n}\n\n\n";
    let want = "generator A {\n    rating 1 MVA\n}\n\ngenerator B {\n    rating 1 MVA\n}\ngenerator C {\n    rating 1 MVA\n\n    governor hydro_linear { TW 2 s }\n}\n";
    assert_eq!(fmt(text), want);
}

#[test]
fn short_blocks_on_one_line_long_blocks_broken() {
    let text = "generator G{governor hygov{r 0.85 Tr 1.1 s}}";
    assert_eq!(fmt(text), "generator G {\n    governor hygov { r 0.85  Tr 1.1 s }\n}\n");
    let long = "generator G { machine genrou { Tdo' 8 s  Tdo'' 0.03 s  Tqo' 0.4 s  Tqo'' 0.05 s  H 6.175 s  D 0.05  Xd 1.8  Xq 1.7  Xd' 0.3 } }";
    assert_eq!(
        fmt(long),
        "generator G {\n    machine genrou {\n        Tdo' 8 s\n        Tdo'' 0.03 s\n        Tqo' 0.4 s\n        Tqo'' 0.05 s\n        H 6.175 s\n        D 0.05\n        Xd 1.8\n        Xq 1.7\n        Xd' 0.3\n    }\n}\n"
    );
    // A block written over lines but short is put on one line.
    assert_eq!(fmt("system {\n  frequency 50 Hz\n  base 100 MVA\n}\n"), "system { frequency 50 Hz  base 100 MVA }\n");
    assert_eq!(fmt("system \"x\" {  }"), "system \"x\" {}\n");
    // Built-in calls and their arguments.
    assert_eq!(
        fmt("generator G { governor hygov { r kundur_rt( Tw ,TM )  Tr kundur_tr (Tw) } }"),
        "generator G {\n    governor hygov { r kundur_rt(Tw, TM)  Tr kundur_tr(Tw) }\n}\n"
    );
}

#[test]
fn numbers_and_units_are_spelled_canonically() {
    let text =
        "generator G { rating 7.10 MVA  governor hygov { VELM .0333 pu/s  Tr 1.10 s  Gmax 1.  R 5E-02  At 0.86e+00 } }";
    assert_eq!(
        fmt(text),
        "generator G {\n    rating 7.10 MVA\n    governor hygov { VELM 0.0333 pu/s  Tr 1.10 s  Gmax 1  R 5e-2  At 0.86e0 }\n}\n"
    );
}

const UNIT: &str =
    "generator G { rating 7.1375 MVA  governor hydro_linear { TW 2 s  TG 0.2 s  RP 0.05  RT 0.38  TR 5 s } }\n";
/// A generator body is always broken, one statement a line.
const UNIT_FORMATTED: &str = "generator G {\n    rating 7.1375 MVA\n    governor hydro_linear { TW 2 s  TG 0.2 s  RP 0.05  RT 0.38  TR 5 s }\n}\n";

#[test]
fn cases_with_and_without_braces() {
    let text = format!(
        "{UNIT}study s {{ isolated unit G {{ TM 6 s  KD 1  load 0.7 pu }} simulate 10 s step 10 ms record speed(G)\n\
         case a \"no braces\"   case b\n case c \"one statement\" {{ governor G {{ TW 3 s }} }}\n\
         case d {{ governor G {{ TW 3 s }} at 2 s load step +0.05 pu }}\n\
         case e \"a long title that makes the one-statement case too long for one line\" {{ governor G {{ TW 3 s }} }}\n\
         case f {{}} }}"
    );
    let want = format!(
        "{UNIT_FORMATTED}study s {{\n    isolated unit G {{ TM 6 s  KD 1  load 0.7 pu }}\n    simulate 10 s step 10 ms\n    record speed(G)\n    \
         case a \"no braces\"\n    case b\n    case c \"one statement\" {{ governor G {{ TW 3 s }} }}\n    case d {{\n        \
         governor G {{ TW 3 s }}\n        at 2 s load step +0.05 pu\n    }}\n    \
         case e \"a long title that makes the one-statement case too long for one line\" {{\n        governor G {{ TW 3 s }}\n    }}\n    \
         case f {{}}\n}}\n"
    );
    assert_eq!(fmt(&text), want);
    assert_keeps_meaning("t.study", &text, Path::new("."));
}

#[test]
fn expect_tolerance_plot_and_set() {
    let text = format!(
        "{UNIT}study s {{\n  isolated unit G {{ TM 6 s  KD 1  load 0.7 pu }}\n  simulate 40 s step 10 ms\n  at 1 s load step +0.1 pu\n  at 2 s set G . governor . TW = 2.5 s\n  record speed( G ) pm(G)\n  case a case b\n\
         expect  *   final( speed(G) )  ==  -0.005 pu  within  0.001 pu\n  expect a nadir(speed(G)) > nadir(speed(G)) of b\n  expect a settling_time(speed(G)) <= 30 s\n\
         tolerance speed(*) {{ abs 1e-7  rel 1E-5 }}\n\
         plot p \"a title long enough that the plot statement does not fit on one line of a hundred\" speed(G) cases a b from 0 s to 20 s\n\
         plot q \"short\" pm(G)\n}}\n"
    );
    let want = format!(
        "{UNIT_FORMATTED}study s {{\n    isolated unit G {{ TM 6 s  KD 1  load 0.7 pu }}\n    simulate 40 s step 10 ms\n    at 1 s load step +0.1 pu\n    at 2 s set G.governor.TW = 2.5 s\n    record speed(G) pm(G)\n    case a\n    case b\n    \
         expect * final(speed(G)) == -0.005 pu within 0.001 pu\n    expect a nadir(speed(G)) > nadir(speed(G)) of b\n    expect a settling_time(speed(G)) <= 30 s\n    \
         tolerance speed(*) {{ abs 1e-7  rel 1e-5 }}\n    \
         plot p \"a title long enough that the plot statement does not fit on one line of a hundred\" speed(G)\n        cases a b\n        from 0 s to 20 s\n    \
         plot q \"short\" pm(G)\n}}\n"
    );
    assert_eq!(fmt(&text), want);
    assert_keeps_meaning("t.study", &text, Path::new("."));
}

#[test]
fn a_plot_y_range_on_the_line_or_on_a_continuation_of_its_own() {
    let text = format!(
        "{UNIT}study s {{\n  isolated unit G {{ TM 6 s  KD 1  load 0.7 pu }}\n  simulate 40 s step 10 ms\n  record speed(G) pm(G)\n  case a case y\n\
         plot p \"a title long enough that the plot statement does not fit on one line of a hundred\" speed(G) cases a y from 0 s to 20 s  y  -3 %   to 0.5 %\n\
         plot q \"short\" pm(G)   y 0.6 pu to\n 0.9 pu\n}}\n"
    );
    let want = format!(
        "{UNIT_FORMATTED}study s {{\n    isolated unit G {{ TM 6 s  KD 1  load 0.7 pu }}\n    simulate 40 s step 10 ms\n    record speed(G) pm(G)\n    case a\n    case y\n    \
         plot p \"a title long enough that the plot statement does not fit on one line of a hundred\" speed(G)\n        cases a y\n        from 0 s to 20 s\n        y -3 % to 0.5 %\n    \
         plot q \"short\" pm(G) y 0.6 pu to 0.9 pu\n}}\n"
    );
    assert_eq!(fmt(&text), want);
    assert_keeps_meaning("t.study", &text, Path::new("."));
}

#[test]
fn a_metric_with_a_window_and_the_bal003_units() {
    let text = format!(
        "{UNIT}study s {{\n  isolated unit G {{ TM 6 s  KD 1  load 0.7 pu }}\n  simulate 60 s step 10 ms\n  at 1 s load step +0.1 pu\n  record speed(G)\n\
         expect * rocof( speed( G ) ,500   ms ) > -0.02 pu/s\n  expect * rocof(speed(G),.25 s)>-0.02 pu/s\n\
         expect * frequency_response(speed(G)) < -1 MW/0.1Hz\n  expect * power_lost == 10 MW within 1e-9 MW\n}}\n"
    );
    let want = format!(
        "{UNIT_FORMATTED}study s {{\n    isolated unit G {{ TM 6 s  KD 1  load 0.7 pu }}\n    simulate 60 s step 10 ms\n    at 1 s load step +0.1 pu\n    record speed(G)\n    \
         expect * rocof(speed(G), 500 ms) > -0.02 pu/s\n    expect * rocof(speed(G), 0.25 s) > -0.02 pu/s\n    \
         expect * frequency_response(speed(G)) < -1 MW/0.1Hz\n    expect * power_lost == 10 MW within 1e-9 MW\n}}\n"
    );
    assert_eq!(fmt(&text), want);
    assert_keeps_meaning("t.study", &text, Path::new("."));
}

#[test]
fn network_elements_dispatch_events_and_includes() {
    let text = "use   \"kundur_unit.study\"\nbus  B1  138 kV   bus B2 138 kV\nline  L1  B1--B2 { r 0.01 pu  x 0.12 pu }\n\
                transformer T1 B1->B2 { x 0.1 pu  rating 100 MVA }\nshunt S1 at B2 { q 10 Mvar }\nload LD1 at B2 { p 50 MW  q 5 Mvar }\n\
                dispatch d { slack HYDRO  HYDRO { p 50 MW  v 1.0 pu }  scale loads { p 1.1 } }\n\
                study s { dispatch d  loads constant impedance  conventions andes  simulate 10 s step 5 ms\n\
                at 1 s fault bus B2 { r 0.001 pu }  at 1.1 s clear fault B2  at 2 s trip line L1  at 3 s load step LD1 -2 MW  record speed(HYDRO) }\n\
                sweep w { study s  vary governor.TR in [ 1 s , 2 s,3 s ]  compute min_damping , least_damped_frequency }\n\
                tune t { study s case c  vary governor.RT from 0.1 to 1 step 0.1  minimize itae(speed(HYDRO))  subject_to min_damping >= 0.05 }\n";
    let want = "use \"kundur_unit.study\"\nbus B1 138 kV\nbus B2 138 kV\nline L1 B1 -- B2 { r 0.01 pu  x 0.12 pu }\n\
                transformer T1 B1 -> B2 { x 0.1 pu  rating 100 MVA }\nshunt S1 at B2 { q 10 Mvar }\nload LD1 at B2 { p 50 MW  q 5 Mvar }\n\
                dispatch d {\n    slack HYDRO\n    HYDRO { p 50 MW  v 1.0 pu }\n    scale loads { p 1.1 }\n}\n\
                study s {\n    dispatch d\n    loads constant impedance\n    conventions andes\n    simulate 10 s step 5 ms\n    \
                at 1 s fault bus B2 { r 0.001 pu }\n    at 1.1 s clear fault B2\n    at 2 s trip line L1\n    at 3 s load step LD1 -2 MW\n    record speed(HYDRO)\n}\n\
                sweep w {\n    study s\n    vary governor.TR in [1 s, 2 s, 3 s]\n    compute min_damping, least_damped_frequency\n}\n\
                tune t {\n    study s case c\n    vary governor.RT from 0.1 to 1 step 0.1\n    minimize itae(speed(HYDRO))\n    subject_to min_damping >= 0.05\n}\n";
    // Layout only: this text need not lower (the generator is not at a bus).
    assert_eq!(fmt(text), want);
}

#[test]
fn a_network_sweep_with_a_pattern_a_prime_and_a_relay_setting() {
    let net = std::fs::read_to_string(root().join("tests/network/ufls.study")).expect("test data");
    let text = format!(
        "{net}sweep w {{ study gen_trip case with_shedding  vary G*.machine.H in [ 3 s,5 s ]  \
         vary UF3.stage1.threshold from 49 Hz to 49.4 Hz step 0.2 Hz  compute mw_shed , nadir(frequency(B3)) }}\n\
         sweep v {{ study gen_trip case with_shedding  vary G1.machine.Tdo''  in [0.03 s, 0.04 s]  vary loads.kpf in [1,2]  compute min_damping }}\n"
    );
    let formatted = fmt(&text);
    let want = "sweep w {\n    study gen_trip case with_shedding\n    vary G*.machine.H in [3 s, 5 s]\n    \
                vary UF3.stage1.threshold from 49 Hz to 49.4 Hz step 0.2 Hz\n    compute mw_shed, nadir(frequency(B3))\n}\n\
                sweep v {\n    study gen_trip case with_shedding\n    vary G1.machine.Tdo'' in [0.03 s, 0.04 s]\n    \
                vary loads.kpf in [1, 2]\n    compute min_damping\n}\n";
    assert!(formatted.ends_with(want), "{formatted}");
    assert_eq!(fmt(&formatted), formatted);
    assert_keeps_meaning("t.study", &text, Path::new("."));
}

#[test]
fn an_empty_file_stays_empty() {
    assert_eq!(fmt(""), "");
    assert_eq!(fmt("\n\n  \n"), "");
    assert_eq!(fmt("# only a comment"), "# only a comment\n");
}

#[cfg(unix)]
#[test]
fn fmt_writes_through_a_symbolic_link_and_keeps_the_mode_and_the_hard_links() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt, symlink};
    let dir = tempfile::tempdir().expect("tempdir");
    let messy = "study s {\nisolated unit G { load 0.7 pu }\n  simulate 10 s step 10 ms\n  record   speed(G)\n}\n";
    let (target, hard, link) = (dir.path().join("t.study"), dir.path().join("h.study"), dir.path().join("l.study"));
    std::fs::write(&target, messy).expect("write");
    std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    std::fs::hard_link(&target, &hard).expect("hard link");
    symlink(&target, &link).expect("symlink");

    let out = freqstudy(&["fmt", &link.to_string_lossy()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link is still a link");
    let formatted = format(messy).unwrap();
    for p in [&target, &hard, &link] {
        assert_eq!(std::fs::read_to_string(p).unwrap(), formatted, "{}", p.display());
    }
    let meta = std::fs::metadata(&target).unwrap();
    assert_eq!(meta.permissions().mode() & 0o777, 0o755, "the mode is kept");
    assert_eq!(meta.nlink(), 2, "the hard link is kept");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3, "no backup or temporary left");

    // A file with one link is replaced atomically, and keeps its mode too.
    let single = dir.path().join("s.study");
    std::fs::write(&single, messy).expect("write");
    std::fs::set_permissions(&single, std::fs::Permissions::from_mode(0o600)).expect("chmod");
    assert_eq!(freqstudy(&["fmt", &single.to_string_lossy()]).status.code(), Some(0));
    assert_eq!(std::fs::read_to_string(&single).unwrap(), formatted);
    assert_eq!(std::fs::metadata(&single).unwrap().permissions().mode() & 0o777, 0o600);
}
