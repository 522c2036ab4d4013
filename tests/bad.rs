//! Every file under `tests/bad/` is bad input: study files, and under `psse/` RAW and DYR
//! files with one malformed record each (a DYR file is read with `tests/import/v33_case.raw`),
//! under `matpower/` MATPOWER case files. Each must be refused with the diagnostics its first
//! line names (`# expect: CODE…` in a study, `/ expect: CODE…` in the RAW header's comment or a
//! DYR comment line, `% expect: CODE…` in a MATPOWER case), rendered with
//! source line, caret and help (the rendering is snapshot-tested), and without a panic.

use freqstudy::diagnostic::{Diag, render_all};
use freqstudy::import::{ImportOptions, MatpowerOptions, import_matpower, import_psse};
use freqstudy::limits::Limits;
use freqstudy::source::SourceMap;
use freqstudy::study;
use std::path::Path;

fn expected_codes(text: &str) -> Vec<String> {
    let first = text.lines().next().unwrap_or_default();
    let list = first
        .strip_prefix("# expect:")
        .or_else(|| first.strip_prefix("% expect:"))
        .or_else(|| first.split_once("/ expect:").map(|(_, l)| l));
    list.map(|l| l.split_whitespace().map(str::to_string).collect()).unwrap_or_default()
}

/// The path relative to the crate, as diagnostics and snapshots show it.
fn relative(path: &Path) -> &Path {
    path.strip_prefix(env!("CARGO_MANIFEST_DIR")).unwrap_or(path)
}

#[test]
fn every_bad_input_is_refused_with_its_diagnostic() {
    insta::glob!("bad/*.study", |path| {
        let rel = relative(path);
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let want = expected_codes(&text);
        assert!(!want.is_empty(), "{} has no `# expect:` line", rel.display());
        // Some use the shipped scenarios' modules (`../../scenarios/…`), outside tests/bad/.
        let c = study::check_within(rel, &Limits::default().anywhere());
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

/// Imports a bad RAW file, or the reference RAW file with a bad DYR file; the errors found.
fn import_errors(path: &Path, text: &str) -> (SourceMap, Vec<Diag>) {
    let mut sources = SourceMap::new();
    let name = relative(path).display().to_string();
    let (raw, dyr) = if path.extension().is_some_and(|e| e == "dyr") {
        let raw_path = "tests/import/v33_case.raw";
        let raw_text = std::fs::read_to_string(raw_path).unwrap_or_default();
        let raw = sources.add(raw_path, raw_path, raw_text);
        (raw, Some(sources.add(&name, &name, text)))
    } else {
        (sources.add(&name, &name, text), None)
    };
    let diags = match import_psse(&sources, raw, dyr, &ImportOptions::default()) {
        Ok(imported) => panic!("{name} was imported:\n{}", imported.study),
        Err(diags) => diags.into_iter().filter(Diag::is_error).collect(),
    };
    (sources, diags)
}

/// The errors of an import of bad file `rel` include every code `want`s, and each has a span
/// and a help line.
fn assert_refused(rel: &Path, want: &[String], errors: &[Diag]) {
    let found: Vec<&str> = errors.iter().map(|d| d.code).collect();
    for code in want {
        assert!(found.contains(&code.as_str()), "{}: no {code} among {found:?}", rel.display());
    }
    for d in errors {
        assert!(!d.labels.is_empty(), "{}: {} has no span", rel.display(), d.code);
        assert!(d.help.is_some(), "{}: {} has no help line", rel.display(), d.code);
    }
}

#[test]
fn every_bad_psse_file_is_refused_with_its_diagnostic() {
    let mut seen = 0;
    insta::glob!("bad/psse/*.{raw,dyr}", |path| {
        seen += 1;
        let rel = relative(path);
        let text = String::from_utf8_lossy(&std::fs::read(path).unwrap_or_default()).into_owned();
        let want = expected_codes(&text);
        assert!(!want.is_empty(), "{} has no `/ expect:` on its first line", rel.display());
        let (sources, errors) = import_errors(path, &text);
        assert_refused(rel, &want, &errors);
        insta::assert_snapshot!(render_all(&errors, &sources));
    });
    assert!(seen >= 20, "the RAW/DYR corpus has {seen} files");
}

#[test]
fn every_bad_matpower_case_is_refused_with_its_diagnostic() {
    let mut seen = 0;
    insta::glob!("bad/matpower/*.m", |path| {
        seen += 1;
        let rel = relative(path);
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let want = expected_codes(&text);
        assert!(!want.is_empty(), "{} has no `% expect:` on its first line", rel.display());
        let mut sources = SourceMap::new();
        let name = rel.display().to_string();
        let id = sources.add(&name, &name, text);
        let errors: Vec<Diag> = match import_matpower(&sources, id, &MatpowerOptions::default()) {
            Ok(imported) => panic!("{name} was imported:\n{}", imported.study),
            Err(diags) => diags.into_iter().filter(Diag::is_error).collect(),
        };
        assert_refused(rel, &want, &errors);
        insta::assert_snapshot!(render_all(&errors, &sources));
    });
    assert!(seen >= 10, "the MATPOWER corpus has {seen} files");
}
