//! Every file under `tests/diagnostics/` is bad input. Each must be refused with the
//! diagnostics its first line names (`# expect: CODE…`), rendered with source line, caret and
//! help (the rendering is snapshot-tested), and without a panic.

use freqstudy::diagnostic::render_all;
use freqstudy::study;

fn expected_codes(text: &str) -> Vec<String> {
    let first = text.lines().next().unwrap_or_default();
    first.strip_prefix("# expect:").map(|l| l.split_whitespace().map(str::to_string).collect()).unwrap_or_default()
}

#[test]
fn every_bad_input_is_refused_with_its_diagnostic() {
    insta::glob!("diagnostics/*.study", |path| {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let rel = path.strip_prefix(root).unwrap_or(path);
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let want = expected_codes(&text);
        assert!(!want.is_empty(), "{} has no `# expect:` line", rel.display());
        let c = study::check(rel);
        assert!(c.ir.is_none(), "{} was accepted", rel.display());
        for code in &want {
            assert!(
                c.diags.iter().any(|d| d.code == code),
                "{}: no {code} among {:?}",
                rel.display(),
                c.diags.iter().map(|d| d.code).collect::<Vec<_>>()
            );
        }
        for d in &c.diags {
            assert!(
                !d.labels.is_empty() || d.code == "freqstudy::file_unreadable",
                "{}: {} has no span",
                rel.display(),
                d.code
            );
            assert!(d.help.is_some(), "{}: {} has no help line", rel.display(), d.code);
        }
        insta::assert_snapshot!(render_all(&c.diags, &c.sources));
    });
}
