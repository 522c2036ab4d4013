//! Properties over generated input (proptest): `fmt` on generated studies is idempotent and
//! keeps their IR; `check` on random mutations of the shipped scenarios never panics.

mod common;

use common::ir_without_spans;
use freqstudy::study;
use freqstudy::syntax::format::format;
use proptest::prelude::*;
use std::path::Path;

/// A number as a user might write it: the value with some spelling (`0.85`, `0.850`, `.85`).
fn spelled(v: f64) -> impl Strategy<Value = String> {
    prop_oneof![
        Just(format!("{v}")),
        Just(format!("{v:.3}")),
        Just(if v > 0.0 && v < 1.0 { format!("{v}").trim_start_matches('0').to_string() } else { format!("{v}") }),
    ]
}

/// Whitespace between tokens: a space, several, a newline with indentation.
fn gap() -> impl Strategy<Value = &'static str> {
    prop_oneof![Just(" "), Just("  "), Just("\n        "), Just("\t")]
}

/// A generated isolated-unit study: HYGOV data in the valid ranges, a load step, a few cases
/// overriding `r` and `Tr`, optional comments and expects.
fn study_text() -> impl Strategy<Value = String> {
    (
        (0.03f64..0.08, 0.3f64..1.2, 0.5f64..3.0, 0.5f64..1.5),
        prop::collection::vec((0.3f64..1.2, 0.5f64..3.0), 0..4),
        (gap(), gap(), any::<bool>(), any::<bool>()),
    )
        .prop_flat_map(|((rp, r, tr, tw), cases, (g1, g2, comment, expect))| {
            (spelled((rp * 1000.0).round() / 1000.0), spelled((r * 100.0).round() / 100.0), spelled((tr * 10.0).round() / 10.0))
                .prop_map(move |(rp, r, tr)| {
                    let mut t = String::new();
                    if comment {
                        t.push_str("# a generated study\n\n");
                    }
                    t.push_str(&format!(
                        "generator G {{ rating 7.1375 MVA governor hygov {{ R {rp}{g1}r {r}  Tr {tr} s Tf 0.05 s{g2}Tg 0.2 s \
                         VELM 0.0333 pu/s Gmax 1.0 Gmin 0.07 Tw {tw:.2} s At 0.86 Dturb 2.0 qNL 0.07 }} }}\n"
                    ));
                    t.push_str("study s {\n  isolated unit G { TM 2.87 s  KD 1  load 0.7 pu }\n  simulate 20 s step 10 ms\n");
                    t.push_str("  at 1 s load step +0.1 pu\n  record speed(G) pm(G)\n");
                    for (k, (r, tr)) in cases.iter().enumerate() {
                        let end = if comment && k == 0 { "  # the first case" } else { "" };
                        t.push_str(&format!("  case c{k} {{ governor G {{ r {r:.2}  Tr {tr:.1} s }} }}{end}\n"));
                    }
                    if expect {
                        t.push_str("  expect * nadir(speed(G)) > -1 pu\n");
                    }
                    t.push_str("}\n");
                    t
                })
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn fmt_is_idempotent_and_keeps_the_ir_of_generated_studies(text in study_text()) {
        let dir = Path::new(".");
        let before = ir_without_spans("generated.study", &text, dir);
        prop_assert!(before.is_some(), "the generator wrote a study that does not check:\n{text}");
        let once = format(&text).map_err(|d| TestCaseError::fail(format!("{d:?}")))?;
        let twice = format(&once).map_err(|d| TestCaseError::fail(format!("{d:?}")))?;
        prop_assert_eq!(&twice, &once);
        prop_assert_eq!(ir_without_spans("generated.study", &once, dir), before);
    }
}

/// A random edit of a text: delete a range, duplicate a line, insert a token, or swap two
/// characters (at char boundaries, so the result stays UTF-8).
fn mutate(text: &str, pick: (usize, usize, u8, usize)) -> String {
    const TOKENS: [&str; 12] = ["{", "}", "(", ")", "#", "\"", "-1e999", "0", "pu", "case", "at 1e9 s", "\n"];
    let chars: Vec<char> = text.chars().collect();
    let (a, b, op, t) = pick;
    let n = chars.len().max(1);
    let (i, j) = (a % n, (a % n + b % 40).min(chars.len()));
    let mut c = chars.clone();
    match op % 4 {
        0 => {
            c.drain(i..j.max(i));
        }
        1 => {
            let line_start = chars[..i].iter().rposition(|&x| x == '\n').map_or(0, |p| p + 1);
            let line_end = chars[i..].iter().position(|&x| x == '\n').map_or(chars.len(), |p| i + p);
            let line: Vec<char> = chars[line_start..line_end].to_vec();
            c.splice(line_end..line_end, std::iter::once('\n').chain(line));
        }
        2 => {
            c.splice(i..i, TOKENS[t % TOKENS.len()].chars());
        }
        _ => {
            if j > i && j < c.len() {
                c.swap(i, j);
            }
        }
    }
    c.into_iter().collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn check_never_panics_on_mutated_scenarios(
        file in 0usize..64,
        edits in prop::collection::vec((any::<usize>(), any::<usize>(), any::<u8>(), any::<usize>()), 1..4),
    ) {
        let files = study::golden::scenario_files(Path::new("scenarios"));
        let path = &files[file % files.len()];
        let mut text = std::fs::read_to_string(path).expect("scenario");
        for e in edits {
            text = mutate(&text, e);
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        // Whatever it says, it must say it as diagnostics, not as a panic; and fmt the same.
        let c = study::check_str("mutated.study", &text, dir);
        prop_assert!(c.ir.is_some() || !c.diags.is_empty());
        let _ = format(&text);
    }
}
