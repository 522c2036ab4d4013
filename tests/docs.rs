//! The language reference cannot rot: every `study` block of docs/language.md is a complete
//! file that must check (and run, when it holds a study), every `study-error` block must be
//! refused. Includes resolve in scenarios/hygov/.

use freqstudy::diagnostic::render_all;
use freqstudy::study;
use std::path::Path;

/// `(kind, line, text)` of each fenced block whose info string starts with `study`.
fn blocks(md: &str) -> Vec<(String, usize, String)> {
    let mut out = Vec::new();
    let mut current: Option<(String, usize, String)> = None;
    for (i, line) in md.lines().enumerate() {
        match (&mut current, line.strip_prefix("```")) {
            (None, Some(info)) if info.starts_with("study") => {
                current = Some((info.trim().to_string(), i + 1, String::new()))
            }
            (Some(_), Some("")) => out.extend(current.take()),
            (Some((_, _, text)), _) => {
                text.push_str(line);
                text.push('\n');
            }
            _ => {}
        }
    }
    out
}

#[test]
fn every_example_in_the_language_reference_checks() {
    let md = std::fs::read_to_string("docs/language.md").expect("reference");
    let dir = Path::new("scenarios/hygov");
    let found = blocks(&md);
    assert!(found.len() >= 6, "found only {} examples", found.len());
    for (kind, line, text) in found {
        let c = study::check_str("example.study", &text, dir);
        match kind.as_str() {
            "study" => {
                let Some(ir) = c.ir else {
                    panic!("docs/language.md:{line} does not check:\n{}", render_all(&c.diags, &c.sources));
                };
                let runs = study::run(&ir, &Default::default(), &|_| {}).expect("runs");
                for r in runs {
                    assert!(r.cases.iter().all(|c| c.result.is_ok()), "docs/language.md:{line}: a case failed");
                }
            }
            "study-error" => assert!(c.ir.is_none(), "docs/language.md:{line} should be refused"),
            other => panic!("docs/language.md:{line}: unknown block kind `{other}`"),
        }
    }
}
