//! DYR export (`freqstudy export dyr`): the inverse of the DYR half of `import psse`. Every
//! RAW/DYR pair of the PSS/E reference folders, imported, exported and imported again with the
//! exported DYR, gives the same study text but for the header line that names the DYR file.

mod common;

use common::freqstudy;
use freqstudy::import::{ImportOptions, LoadConversion, import_psse};
use freqstudy::source::SourceMap;
use std::path::{Path, PathBuf};

fn imported(raw: &Path, dyr_name: &str, dyr_text: &str) -> Result<String, String> {
    let mut sources = SourceMap::new();
    let raw_text = String::from_utf8_lossy(&std::fs::read(raw).map_err(|e| e.to_string())?).into_owned();
    let raw_id = sources.add(raw.display().to_string(), raw, raw_text);
    let dyr_id = sources.add(dyr_name.to_string(), Path::new(dyr_name), dyr_text.to_string());
    let opts = ImportOptions { skip_unsupported: false, loads: LoadConversion::AsWritten };
    import_psse(&sources, raw_id, Some(dyr_id), &opts)
        .map(|i| i.study)
        .map_err(|d| freqstudy::diagnostic::render_all(&d, &sources))
}

/// The study text without its header line naming the DYR file.
fn without_dyr_name(study: &str) -> String {
    study.lines().filter(|l| !l.starts_with("# DYR file:")).collect::<Vec<_>>().join("\n")
}

fn pairs() -> Vec<(PathBuf, PathBuf)> {
    let mut out = Vec::new();
    let mut dirs: Vec<PathBuf> =
        std::fs::read_dir("tests/reference/psse").expect("reference folders").flatten().map(|e| e.path()).collect();
    dirs.sort();
    for dir in dirs {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir).expect("folder").flatten().map(|e| e.path()).collect();
        files.sort();
        let ext = |p: &PathBuf, e: &str| p.extension().is_some_and(|x| x.eq_ignore_ascii_case(e));
        let raws: Vec<&PathBuf> = files.iter().filter(|p| ext(p, "raw")).collect();
        if let [raw] = raws[..] {
            out.extend(files.iter().filter(|p| ext(p, "dyr")).map(|d| (raw.clone(), d.clone())));
        }
    }
    // GGOV1 has no benchmark: the GAST case with its governor record replaced (docs/validation.md).
    out.push(("tests/reference/psse/GAST/ThreeBusMulti.raw".into(), "tests/import/ggov1/ThreeBus_GGOV1.dyr".into()));
    // Nor has HYGOV2: the HYGOV case with its governor record replaced.
    out.push(("tests/reference/psse/HYGOV/ThreeBusMulti.raw".into(), "tests/import/hygov2/ThreeBus_HYGOV2.dyr".into()));
    out
}

#[test]
fn every_reference_case_survives_import_export_import() {
    let mut round_trips = 0;
    for (raw, dyr) in pairs() {
        let text = String::from_utf8_lossy(&std::fs::read(&dyr).expect("dyr")).into_owned();
        // A DYR file with a model freqstudy does not convert is the importer's business.
        let Ok(first) = imported(&raw, &dyr.display().to_string(), &text) else { continue };
        let checked = freqstudy::study::check_str("imported.study", &first, Path::new("."));
        let ir = checked.ir.unwrap_or_else(|| {
            panic!("{}: {}", dyr.display(), freqstudy::diagnostic::render_all(&checked.diags, &checked.sources))
        });
        let exported = freqstudy::export::dyr(&ir);
        assert!(exported.warnings.is_empty(), "{}: every imported block is a PSS/E model", dyr.display());
        let second = imported(&raw, "exported.dyr", &exported.text)
            .unwrap_or_else(|e| panic!("{}: the exported DYR does not import:\n{e}\n{}", dyr.display(), exported.text));
        assert_eq!(without_dyr_name(&first), without_dyr_name(&second), "{}", dyr.display());
        round_trips += 1;
    }
    eprintln!("{round_trips} DYR files round-tripped");
    assert!(round_trips >= 25, "only {round_trips} reference DYR files imported");
}

#[test]
fn a_block_with_no_psse_model_is_left_out_with_a_warning_and_an_empty_export_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.dyr");
    let out = out.to_string_lossy();
    // The island example's units are PSS/E models but its loads' relays and motors are not
    // generator blocks; a study with hydro_linear is not a PSS/E model at all.
    let r = freqstudy(&["export", "dyr", "scenarios/examples/island_4bus.study", "-o", &out]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = std::fs::read_to_string(&*out).expect("written");
    assert!(text.contains("'HYGOV'") && text.contains("'DEGOV1'"), "{text}");
    let r = freqstudy(&["export", "dyr", "scenarios/linear/fig9.study", "-o", &out]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("export_dyr_empty"), "{stderr}");
}

#[test]
fn an_elastic_hygov_is_exported_as_the_rigid_one_with_a_warning() {
    // HYGOV's `Te` (the elastic water column) is no PSS/E CON: the record holds the twelve
    // CONs, the warning says what was left out, and the record imports back as the rigid unit.
    let dir = tempfile::tempdir().expect("tempdir");
    let raw = "tests/reference/psse/HYGOV/ThreeBusMulti.raw";
    let module = dir.path().join("hygov.study");
    let m = module.to_string_lossy();
    let r = freqstudy(&["import", "psse", raw, "tests/reference/psse/HYGOV/ThreeBus_HYGOV.dyr", "-o", &m]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let rigid = std::fs::read_to_string(&module).expect("written");
    std::fs::write(&module, rigid.replacen("governor hygov {", "governor hygov { Te 0.5 s ", 1)).expect("written");
    let out = dir.path().join("x.dyr");
    let o = out.to_string_lossy();
    let r = freqstudy(&["export", "dyr", &m, "-o", &o]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    assert!(stderr.contains("export_dyr_extension_dropped") && stderr.contains("sets Te"), "{stderr}");
    let again = dir.path().join("again.study");
    let r = freqstudy(&["import", "psse", raw, &o, "-o", &again.to_string_lossy()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let again = std::fs::read_to_string(&again).expect("written");
    assert_eq!(without_dyr_name(&again), without_dyr_name(&rigid));
    // A HYGOV record with a thirteenth value is refused, not read as `Te`.
    let dyr = std::fs::read_to_string(&*o).expect("written");
    let (before, hygov) = dyr.split_at(dyr.find("'HYGOV'").expect("a HYGOV record"));
    std::fs::write(&out, format!("{before}{}", hygov.replacen(" /", " 0.5 /", 1))).expect("written");
    let r = freqstudy(&["import", "psse", raw, &o, "-o", &dir.path().join("bad.study").to_string_lossy()]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success() && stderr.contains("HYGOV record") && stderr.contains("has 13 values"), "{stderr}");
}

#[test]
fn a_hygov2_record_round_trips_and_a_hygov2d_record_is_refused() {
    // HYGOV2's sixteen CONs come back in their order; HYGOV2D (HYGOV2 with a speed deadband
    // DBH, DBL and a turbine rating TRATE, nineteen values) is not converted.
    let raw = Path::new("tests/reference/psse/HYGOV/ThreeBusMulti.raw");
    let text = std::fs::read_to_string("tests/import/hygov2/ThreeBus_HYGOV2.dyr").expect("dyr");
    let study = imported(raw, "ThreeBus_HYGOV2.dyr", &text).expect("imports");
    let ir = freqstudy::study::check_str("imported.study", &study, Path::new(".")).ir.expect("checks");
    let exported = freqstudy::export::dyr(&ir).text;
    let record = &exported[exported.find("'HYGOV2'").expect("a HYGOV2 record")..];
    let record = &record[..record.find('/').expect("record end")];
    let cons: Vec<f64> = record.split_whitespace().skip(2).map(|v| v.parse().expect("a number")).collect();
    assert_eq!(cons, [1.0, 0.1, 1.0, 0.1, 0.05, 1.0, 0.1, 1.0, 0.5, 5.0, 0.3, 0.05, 0.2, 1.0, 0.0, 1.25], "{record}");
    let d = text.replace("'HYGOV2' 1", "'HYGOV2D' 1").replace("1.25   /", "1.25   0.0   0.0   0.0   /");
    let err = imported(raw, "ThreeBus_HYGOV2D.dyr", &d).expect_err("HYGOV2D is not converted");
    assert!(err.contains("import_dyr_unsupported_model") && err.contains("HYGOV2D"), "{err}");
}
