//! Tests of the PSS/E importer. Inputs and expected outputs are in `tests/import/`: for a case
//! `X`, `X.raw` (and `X.dyr`) give `X.study` and `X.diagnostics.txt` (the rendered warnings or
//! errors). Run with `FREQSTUDY_BLESS=1` to rewrite the expected files after a deliberate
//! change, and read the diff.

use super::convert::{self, WindingIn, XfmrIn};
use super::*;
use crate::diagnostic::{Severity, render_all};
use std::path::{Path, PathBuf};

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/import")
}

fn read(name: &str) -> String {
    std::fs::read_to_string(data_dir().join(name)).unwrap_or_else(|e| panic!("tests/import/{name}: {e}"))
}

fn run_texts(
    raw_name: &str,
    raw: &str,
    dyr: Option<(&str, &str)>,
    opts: ImportOptions,
) -> (SourceMap, Result<Imported, Vec<Diag>>) {
    let mut sources = SourceMap::new();
    let r = sources.add(raw_name, raw_name, raw);
    let d = dyr.map(|(n, t)| sources.add(n, n, t));
    let result = import_psse(&sources, r, d, &opts);
    (sources, result)
}

fn run_case(case: &str, with_dyr: bool, opts: ImportOptions) -> (SourceMap, Result<Imported, Vec<Diag>>) {
    let raw_name = format!("{case}.raw");
    let raw = read(&raw_name);
    let dyr_name = format!("{case}.dyr");
    let dyr = with_dyr.then(|| read(&dyr_name));
    run_texts(&raw_name, &raw, dyr.as_deref().map(|t| (dyr_name.as_str(), t)), opts)
}

/// Compares with (or, with FREQSTUDY_BLESS set, writes) an expected file.
fn expect_file(name: &str, actual: &str) {
    let path = data_dir().join(name);
    if std::env::var_os("FREQSTUDY_BLESS").is_some() {
        std::fs::write(&path, actual).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap_or_default();
    if expected != actual {
        let diff: Vec<String> = expected
            .lines()
            .zip(actual.lines())
            .enumerate()
            .filter(|(_, (e, a))| e != a)
            .take(5)
            .map(|(i, (e, a))| format!("line {}:\n  expected: {e}\n  actual:   {a}", i + 1))
            .collect();
        panic!(
            "tests/import/{name} differs ({} expected lines, {} actual):\n{}\n--- actual ---\n{actual}",
            expected.lines().count(),
            actual.lines().count(),
            diff.join("\n")
        );
    }
}

fn codes(diags: &[Diag]) -> Vec<&'static str> {
    diags.iter().map(|d| d.code).collect()
}

fn golden(case: &str, with_dyr: bool, opts: ImportOptions) -> Imported {
    let (sources, result) = run_case(case, with_dyr, opts);
    expect_imported(case, &sources, result)
}

/// Compares an import of `case` with `case.study` and `case.diagnostics.txt`.
fn expect_imported(case: &str, sources: &SourceMap, result: Result<Imported, Vec<Diag>>) -> Imported {
    match result {
        Ok(imported) => {
            expect_file(&format!("{case}.study"), &imported.study);
            expect_file(&format!("{case}.diagnostics.txt"), &render_all(&imported.warnings, sources));
            imported
        }
        Err(diags) => panic!("{case} did not import:\n{}", render_all(&diags, sources)),
    }
}

#[test]
fn v33_case_with_every_converted_section() {
    let opts = ImportOptions { skip_unsupported: true, ..Default::default() };
    let imported = golden("v33_case", true, opts);
    let w = codes(&imported.warnings);
    // Areas, zones, owners are skipped with a warning each; CIM5BL becomes a comment, IEEEST
    // the generator's stabiliser.
    assert_eq!(w.iter().filter(|c| **c == "freqstudy::import_skipped_section").count(), 3);
    assert_eq!(w.iter().filter(|c| **c == "freqstudy::import_dyr_unsupported_model").count(), 1);
    assert!(imported.study.contains("    stabiliser ieeest {"));
    assert!(imported.study.contains("#     201 'CIM5BL' 1"));
    // Out of service and isolated elements are comments.
    assert!(imported.study.contains("# line  L201_202_2  B201  --  B202"));
    assert!(imported.study.contains("# bus  B401"));
    assert!(imported.study.contains("# generator G102_2 at B102 {"));
    // The three windings and their star bus.
    assert!(imported.study.contains("bus  B201_301_302_1_STAR  1 kV"));
    for w in ["T201_301_302_1_W1", "T201_301_302_1_W2", "T201_301_302_1_W3"] {
        assert!(imported.study.contains(w), "{w}");
    }
    assert!(
        imported.summary.starts_with(
            "7 buses, 1 line, 5 transformers (2 two-winding, 1 three-winding as 3 windings), 4 shunts, 2 loads, \
             2 generators, 7 dynamic blocks; the buses include 1 star bus"
        ),
        "{}",
        imported.summary
    );
}

#[test]
fn v33_unsupported_model_is_an_error_without_the_option() {
    let (sources, result) = run_case("v33_case", true, ImportOptions::default());
    let diags = result.expect_err("CIM5BL is not supported (IEEEST is)");
    let errors: Vec<&Diag> = diags.iter().filter(|d| d.is_error()).collect();
    assert_eq!(errors.len(), 1, "{}", render_all(&diags, &sources));
    assert!(errors.iter().all(|d| d.code == "freqstudy::import_dyr_unsupported_model"));
    assert!(errors[0].message.contains("CIM5BL") && errors[0].message.contains("line 11"), "{}", errors[0].message);
}

#[test]
fn v33_constant_impedance_loads() {
    let opts = ImportOptions { skip_unsupported: true, loads: LoadConversion::ConstantImpedance };
    let (_, result) = run_case("v33_case", true, opts);
    let study = result.unwrap().study;
    // Bus 201 at 1.01 pu: PL 100, IP 10, YP 20 → yp = 20 + 10/1.01 + 100/1.01²;
    // QL 30, IQ 5, YQ −8 (PSS/E: negative is inductive) → yq = 8 + 5/1.01 + 30/1.01².
    let v: f64 = 1.01;
    let yp = 20.0 + 10.0 / v + 100.0 / (v * v);
    let yq = 8.0 + 5.0 / v + 30.0 / (v * v);
    let line = study.lines().find(|l| l.starts_with("load") && l.contains("LD201_1")).unwrap();
    assert!(line.contains(&format!("yp {} MW", write::num(yp))), "{line}");
    assert!(line.contains(&format!("yq {} Mvar", write::num(yq))), "{line}");
    assert!(!line.contains(" p "), "{line}");
}

#[test]
fn v34_case_system_wide_data_names_and_switching_device() {
    let imported = golden("v34_case", true, ImportOptions::default());
    assert!(imported.study.contains("L2_3__1"), "switching device ckt '@1' → _1");
    assert!(imported.study.contains("'NORTH-SOUTH 1'"));
    assert!(imported.study.contains("shunt  SW2"));
    assert!(imported.study.contains("frequency  50 Hz"));
    // The diesel governor's leading integer M selects its feedback: a parameter, not a comment.
    let block = imported.study.split("governor ").find(|b| b.contains("DROOP 0.07")).expect("the diesel governor");
    let body = block.split_once('{').map_or("", |(_, b)| b);
    assert!(body.trim_start().starts_with("M 1  T1 0.1905 s") && !body.contains("# M"), "{block}");
    assert!(body.contains("TE 0.05 s"), "{block}");
}

#[test]
fn v35_case_headers_nreg_baslod_and_three_winding_status() {
    let imported = golden("v35_case", true, ImportOptions::default());
    let s = &imported.study;
    // STAT = 3: winding 3 out of service, the two others in.
    assert!(s.contains("# transformer  T20_30_40_T1_W3"), "{s}");
    assert!(s.lines().any(|l| l.starts_with("transformer  T20_30_40_T1_W1")));
    // v35 generator fields after IREG moved by NREG: MBASE 120, ZX 0.22.
    assert!(s.contains("rating  120 MVA"));
    assert!(s.contains("xs    0.22 pu"));
    assert!(s.contains("shunt  SW40_S1"));
    // IEEEG1's JBUS and M are kept in a comment.
    assert!(s.contains("governor ieeeg1 {") && s.contains("# JBUS 0  M 0"), "{s}");
}

#[test]
fn v32_is_read_as_v33_without_its_trailing_fields() {
    let raw = "0, 100.00, 32, 0, 1, 50.00 / v32\n\n\n\
        1,'A', 20.0,3, 1, 1, 1,1.00,0.0\n\
        2,'B', 20.0,1, 1, 1, 1,1.00,0.0\n\
        0 /End of Bus data, Begin Load data\n\
        2,'1 ',1, 1, 1, 50.0, 10.0, 0.0, 0.0, 0.0, 0.0, 1,1\n\
        0 /End of Load data, Begin Fixed shunt data\n\
        0 /End of Fixed shunt data, Begin Generator data\n\
        1,'1 ', 50.0, 10.0, 100.0,-100.0,1.0, 0, 100.0, 0.0, 0.3, 0.0, 0.0,1.0,1, 100.0, 100.0, 0.0, 1,1.0\n\
        0 /End of Generator data, Begin Branch data\n\
        1, 2,'1 ', 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,1,1, 0.0, 1,1.0\n\
        0 /End of Branch data, Begin Transformer data\n\
        0 /End of Transformer data, Begin Area interchange data\n\
        0 /End of Area interchange data, Begin Two-terminal dc line data\n\
        0\n0\n0\n0\n0\n0\n0\n0\n0\n0\n0\n\
        0 /End of GNE device data\nQ\n";
    let (sources, result) = run_texts("v32.raw", raw, None, ImportOptions::default());
    let imported = result.unwrap_or_else(|d| panic!("{}", render_all(&d, &sources)));
    assert!(imported.study.contains("line  L1_2_1  B1  --  B2  { r 0 pu  x 0.1 pu  b 0 pu }"), "{}", imported.study);
    assert!(imported.study.contains("load  LD2_1  at  B2  { p 50 MW  q 10 Mvar }"), "{}", imported.study);
    assert!(imported.warnings.is_empty(), "{}", render_all(&imported.warnings, &sources));
}

#[test]
fn other_revisions_are_refused() {
    for (header, code) in [
        ("0, 100.0, 31, 0, 0, 60.0\n", "freqstudy::import_unsupported_version"),
        ("0, 100.0, 36, 0, 0, 60.0\n", "freqstudy::import_unsupported_version"),
        ("0, 100.0\n", "freqstudy::import_bad_header"),
        ("", "freqstudy::import_bad_header"),
    ] {
        let (_, result) = run_texts("x.raw", header, None, ImportOptions::default());
        let diags = result.expect_err(header);
        assert_eq!(codes(&diags), [code], "{header:?}");
    }
    let (sources, result) = run_texts("x.raw", "0, 100.0, 31, 0, 0, 60.0\n", None, ImportOptions::default());
    let text = render_all(&result.unwrap_err(), &sources);
    assert!(text.contains("revision `31` is not supported"), "{text}");
    assert!(text.contains("32, 33, 34 and 35"), "{text}");
}

#[test]
fn malformed_raw_records_are_errors_with_spans() {
    let (sources, result) = run_case("errors", false, ImportOptions::default());
    let diags = result.expect_err("the file is malformed");
    expect_file("errors.raw.diagnostics.txt", &render_all(&diags, &sources));
    let c = codes(&diags);
    for code in [
        "freqstudy::import_bad_number",
        "freqstudy::import_short_record",
        "freqstudy::import_unknown_bus",
        "freqstudy::import_bad_transformer",
    ] {
        assert!(c.contains(&code), "{code} missing in {c:?}");
    }
    // The bad number is labelled at its field: `11O.0000` on line 5.
    let bad = diags.iter().find(|d| d.code == "freqstudy::import_bad_number").unwrap();
    let span = bad.labels[0].span;
    assert_eq!(&sources.file(span.file).text[span.start as usize..span.end as usize], "11O.0000");
    assert_eq!(c.iter().filter(|x| **x == "freqstudy::import_bad_transformer").count(), 3);
}

#[test]
fn malformed_dyr_records_are_errors_naming_the_line() {
    let raw = read("v33_case.raw");
    let dyr = read("errors.dyr");
    let (sources, result) = run_texts("v33_case.raw", &raw, Some(("errors.dyr", &dyr)), ImportOptions::default());
    let diags = result.expect_err("errors.dyr is malformed");
    expect_file("errors.dyr.diagnostics.txt", &render_all(&diags, &sources));
    let count = diags.iter().find(|d| d.code == "freqstudy::import_dyr_param_count").unwrap();
    assert_eq!(count.message, "GENROU record (line 1) has 13 values, the model has 14");
    let unknown = diags.iter().find(|d| d.code == "freqstudy::import_dyr_unknown_generator").unwrap();
    assert!(unknown.message.contains("bus 103"), "{}", unknown.message);
    assert!(diags.iter().any(|d| d.code == "freqstudy::import_bad_number" && d.message.contains("K of a SEXS")));
    assert!(diags.iter().any(|d| d.code == "freqstudy::import_dyr_not_a_record" && !d.is_error()));
    assert!(diags.iter().any(|d| d.code == "freqstudy::import_dyr_duplicate_block" && d.message.contains("line 6")));
    assert!(diags.iter().any(|d| d.code == "freqstudy::import_dyr_unsupported_model" && d.message.contains("WT3G1")));
}

/// The transformer arithmetic of v33_case.raw, by hand.
#[test]
fn transformer_conversion_by_hand() {
    let sbase = 100.0;
    // T102_202_1: CW = 2 (kV), CZ = 2 (pu on SBASE1-2 = 150 MVA), CM = 2 (W, exciting current).
    // Buses 13.8 kV and 138 kV; WINDV1 = 14.49 kV, NOMV1 = 13.8 kV, ANG1 = 30°; WINDV2 = 131.1 kV.
    //   t1 = 14.49 / 13.8 = 1.05,  t2 = 131.1 / 138 = 0.95,  tap = t1/t2 = 1.05/0.95 = 1.1052631…
    //   Z on the system base = (0.004 + j0.12)·100/150; referred to bus J: ·t2² = ·0.9025;
    //   on the rating (150 MVA): ·150/100, so r = 0.004·0.9025 = 0.00361, x = 0.12·0.9025 = 0.1083.
    //   No-load loss 150 kW: g = 0.15 MW / 100 MVA = 0.0015 pu (NOMV1 = bus base, no voltage factor);
    //   exciting current 0.01 pu on 150 MVA: |y| = 0.01·150/100 = 0.015, b = −√(0.015² − 0.0015²).
    let w = [
        WindingIn { windv: 14.49, nomv: 13.8, ang: 30.0, bus_kv: 13.8 },
        WindingIn { windv: 131.1, nomv: 138.0, ang: 0.0, bus_kv: 138.0 },
    ];
    let z = [(0.004, 0.12, 150.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)];
    let input = XfmrIn { cw: 2, cz: 2, cm: 2, mag1: 1.5e5, mag2: 0.01, z: &z, windings: &w, sbase };
    let (t, bad) = convert::two_winding(&input).unwrap();
    assert!(!bad);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    assert_eq!(t.rating, 150.0);
    assert!(close(t.tap, 1.05 / 0.95), "{}", t.tap);
    assert!(close(t.r, 0.00361), "{}", t.r);
    assert!(close(t.x, 0.1083), "{}", t.x);
    assert_eq!(t.shift, 30.0);
    assert!(close(t.gm, 0.0015), "{}", t.gm);
    assert!(close(t.bm, -(0.015f64 * 0.015 - 0.0015 * 0.0015).sqrt()), "{}", t.bm);
    // Printed as in v33_case.study.
    assert_eq!(write::num(t.tap), "1.10526315789474");
    assert_eq!(write::num(t.r), "0.00361");
    assert_eq!(write::num(t.x), "0.1083");

    // T201_301_302_1: CW = 3 (pu of NOMV), CZ = 3 (load loss W, |Z|), CM = 1.
    //   Ratios: t1 = 1.02·138/138 = 1.02; t2 = 1.0·33/34.5 = 0.9565217…; t3 = 0.98 (NOMV3 = 0: bus base).
    //   Pair 1-2 on 100 MVA: R = 300 kW → 0.3/100 = 0.003, X = √(0.1² − 0.003²); system base ·1.
    //   Pair 2-3 on 50 MVA:  R = 100 kW → 0.1/50 = 0.002, X = √(0.05² − 0.002²); system base ·2.
    //   Pair 3-1 on 50 MVA:  R = 125 kW → 0.125/50 = 0.0025, X = √(0.06² − 0.0025²); system base ·2.
    //   Star (system base): Z1 = (Z12 + Z31 − Z23)/2, Z2 = (Z12 + Z23 − Z31)/2, Z3 = (Z23 + Z31 − Z12)/2.
    //   Ratings: W1 = max(100, 50) = 100, W2 = max(100, 50) = 100, W3 = max(50, 50) = 50 MVA.
    let w3 = [
        WindingIn { windv: 1.02, nomv: 138.0, ang: 0.0, bus_kv: 138.0 },
        WindingIn { windv: 1.0, nomv: 33.0, ang: 0.0, bus_kv: 34.5 },
        WindingIn { windv: 0.98, nomv: 0.0, ang: -5.0, bus_kv: 13.8 },
    ];
    let z3 = [(3e5, 0.1, 100.0), (1e5, 0.05, 50.0), (1.25e5, 0.06, 50.0)];
    let input = XfmrIn { cw: 3, cz: 3, cm: 1, mag1: 0.0, mag2: -0.002, z: &z3, windings: &w3, sbase };
    let ([a, b, c], bad) = convert::three_winding(&input).unwrap();
    assert!(!bad);
    let (r12, x12) = (0.003, (0.01f64 - 0.003 * 0.003).sqrt());
    let (r23, x23) = (0.002 * 2.0, (0.0025f64 - 0.002 * 0.002).sqrt() * 2.0);
    let (r31, x31) = (0.0025 * 2.0, (0.0036f64 - 0.0025 * 0.0025).sqrt() * 2.0);
    assert!(close(a.r, (r12 + r31 - r23) / 2.0) && close(a.x, (x12 + x31 - x23) / 2.0));
    assert!(close(b.r, (r12 + r23 - r31) / 2.0) && close(b.x, (x12 + x23 - x31) / 2.0));
    assert!(close(c.r, (r23 + r31 - r12) / 2.0 * 0.5) && close(c.x, (x23 + x31 - x12) / 2.0 * 0.5));
    assert_eq!((a.rating, b.rating, c.rating), (100.0, 100.0, 50.0));
    assert!(close(a.r, 0.002) && close(b.r, 0.001) && close(c.r, 0.0015));
    assert!(close(a.tap, 1.02) && close(b.tap, 33.0 / 34.5) && close(c.tap, 0.98));
    assert_eq!((a.shift, b.shift, c.shift), (0.0, 0.0, -5.0));
    assert_eq!((a.gm, a.bm, b.bm, c.bm), (0.0, -0.002, 0.0, 0.0));
}

#[test]
fn winding_ratio_codes() {
    assert_eq!(convert::winding_ratio(1, 1.025, 0.0, 0.0), Some(1.025));
    assert_eq!(convert::winding_ratio(2, 115.0, 0.0, 110.0), Some(115.0 / 110.0));
    assert_eq!(convert::winding_ratio(2, 115.0, 0.0, 0.0), None);
    assert_eq!(convert::winding_ratio(3, 1.0, 115.0, 110.0), Some(115.0 / 110.0));
    assert_eq!(convert::winding_ratio(3, 1.0, 0.0, 0.0), Some(1.0));
    // CM = 2 with NOMV1 ≠ bus base: the admittance scales with (bus kV / NOMV1)².
    let (g, b) = convert::magnetising(2, 1e5, 0.0, 100.0, 100.0, 110.0, 115.0);
    assert!((g - 0.001 * (115.0f64 / 110.0).powi(2)).abs() < 1e-15 && b == 0.0);
}

#[test]
fn numbers_print_short() {
    assert_eq!(write::num(0.1 * 3.0), "0.3");
    assert_eq!(write::num(-0.0), "0");
    assert_eq!(write::num(1.0e-5), "0.00001");
    assert_eq!(write::num(153.335), "153.335");
    assert_eq!(write::num(-9999.0), "-9999");
}

/// Garbage, truncations and byte flips of the test files: an import may fail, never panic.
#[test]
fn never_panics_on_damaged_input() {
    let raw = read("v33_case.raw");
    let dyr = read("v33_case.dyr");
    let opts = ImportOptions { skip_unsupported: true, ..Default::default() };
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let noise = b"0,/'\" \n-1.0E+99Q@!abc9";
    for k in 0..400 {
        let mut r = raw.clone().into_bytes();
        let mut d = dyr.clone().into_bytes();
        if k % 3 == 0 {
            r.truncate((next() as usize) % (r.len() + 1));
        }
        if k % 5 == 0 {
            d.truncate((next() as usize) % (d.len() + 1));
        }
        for _ in 0..(k % 7) {
            let i = (next() as usize) % r.len().max(1);
            if i < r.len() {
                r[i] = noise[(next() as usize) % noise.len()];
            }
            let j = (next() as usize) % d.len().max(1);
            if j < d.len() {
                d[j] = noise[(next() as usize) % noise.len()];
            }
        }
        let r = String::from_utf8_lossy(&r).into_owned();
        let d = String::from_utf8_lossy(&d).into_owned();
        let _ = run_texts("f.raw", &r, Some(("f.dyr", &d)), opts);
    }
    for text in ["", "\n\n\n", "Q", "0,100,33\nQ", "0,100,33\n\n\n0\n0\n0\n0\n0\n1,2,0,'1'\n", "0 , , 35 ,\n@!\n"] {
        let _ = run_texts("g.raw", text, Some(("g.dyr", "1 'GENROU' /\n'x' 2 /\n 7")), opts);
    }
}

/// Every PSID reference case (RAW with each DYR beside it); skipped where the data is absent.
#[test]
fn psid_reference_cases() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference-data/psid-benchmarks/psse");
    let root = if root.is_dir() { root } else { PathBuf::from("/work/shared/reference-data/psid-benchmarks/psse") };
    let Ok(dirs) = std::fs::read_dir(&root) else {
        eprintln!("skipped: {} does not exist", root.display());
        return;
    };
    let opts = ImportOptions { skip_unsupported: true, ..Default::default() };
    let mut cases = 0;
    let mut dirs: Vec<PathBuf> = dirs.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_dir()).collect();
    dirs.sort();
    for dir in dirs {
        let mut files: Vec<PathBuf> =
            std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        let ext = |p: &PathBuf, e: &str| p.extension().is_some_and(|x| x.eq_ignore_ascii_case(e));
        for raw in files.iter().filter(|p| ext(p, "raw")) {
            let raw_text = std::fs::read_to_string(raw).unwrap();
            for dyr in files.iter().filter(|p| ext(p, "dyr")) {
                let dyr_text = std::fs::read_to_string(dyr).unwrap();
                let (rn, dn) = (raw.display().to_string(), dyr.display().to_string());
                let (sources, result) = run_texts(&rn, &raw_text, Some((&dn, &dyr_text)), opts);
                let imported = result.unwrap_or_else(|d| panic!("{dn}:\n{}", render_all(&d, &sources)));
                assert!(imported.study.contains("dispatch raw {\n    slack "), "{dn}");
                assert!(imported.summary.contains("dynamic block"), "{dn}");
                cases += 1;
            }
        }
    }
    assert!(cases > 0);
}

/// The ANDES cases, when `FREQSTUDY_ANDES_CASES` names ANDES's `cases/` folder (they are not in
/// the repository): prints each summary and the models not converted.
#[test]
fn andes_cases_when_available() {
    let Some(root) = std::env::var_os("FREQSTUDY_ANDES_CASES") else {
        return;
    };
    let root = PathBuf::from(root);
    let opts = ImportOptions { skip_unsupported: true, ..Default::default() };
    for (raw, dyr) in [
        ("kundur/kundur.raw", "kundur/kundur_full.dyr"),
        ("npcc/npcc.raw", "npcc/npcc_full.dyr"),
        ("nordic44/N44_BC.raw", "nordic44/N44_BC.dyr"),
        ("wecc/wecc.raw", "wecc/wecc_full.dyr"),
        ("ieee14/ieee14.raw", "ieee14/ieee14.dyr"),
        ("ieee39/ieee39.raw", ""),
        ("wscc9/wscc9_3wxfr.raw", ""),
    ] {
        let raw_text = std::fs::read_to_string(root.join(raw)).unwrap();
        let dyr_text = (!dyr.is_empty()).then(|| std::fs::read_to_string(root.join(dyr)).unwrap());
        let (sources, result) = run_texts(raw, &raw_text, dyr_text.as_deref().map(|t| (dyr, t)), opts);
        match result {
            Ok(imported) => {
                println!("== {raw} {dyr}\n{}", imported.summary);
                for w in &imported.warnings {
                    println!("   {}: {}", w.code, w.message);
                }
                if let Some(out) = std::env::var_os("FREQSTUDY_ANDES_OUT") {
                    let name = Path::new(raw).file_stem().unwrap().to_string_lossy().to_string();
                    std::fs::write(Path::new(&out).join(format!("{name}.study")), &imported.study).unwrap();
                }
            }
            Err(d) => panic!("{raw}:\n{}", render_all(&d, &sources)),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// One test per warning or error the conversion makes, each on a small inline case.

/// A v33 case: B1 (swing, G1) and B2 (a load) joined by one line. Lines 4 and 5 are the buses,
/// 7 the load, 10 the generator, 12 the line; the tests change one record each.
const SMALL: &str = "0, 100.00, 33, 0, 0, 60.00 / small case\n\
    TITLE ONE\n\
    TITLE TWO\n\
    1,'A', 20.0,3, 1, 1, 1,1.00,0.0\n\
    2,'B', 20.0,1, 1, 1, 1,1.00,0.0\n\
    0 / END OF BUS DATA, BEGIN LOAD DATA\n\
    2,'1 ',1, 1, 1, 50.0, 10.0, 0.0, 0.0, 0.0, 0.0, 1,1\n\
    0 / END OF LOAD DATA, BEGIN FIXED SHUNT DATA\n\
    0 / END OF FIXED SHUNT DATA, BEGIN GENERATOR DATA\n\
    1,'1 ', 50.0, 10.0, 100.0,-100.0,1.0, 0, 100.0, 0.0, 0.3, 0.0, 0.0,1.0,1, 100.0, 100.0, 0.0, 1,1.0\n\
    0 / END OF GENERATOR DATA, BEGIN BRANCH DATA\n\
    1, 2,'1 ', 0.01, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,1,1, 0.0, 1,1.0\n\
    0 / END OF BRANCH DATA, BEGIN TRANSFORMER DATA\n\
    0 / END OF TRANSFORMER DATA\n\
    Q\n";

/// `SMALL` with each `(old, new)` replaced; `old` must occur exactly once.
fn small_with(edits: &[(&str, &str)]) -> String {
    let mut text = SMALL.to_string();
    for (old, new) in edits {
        assert_eq!(text.matches(old).count(), 1, "{old:?} is not once in the case");
        text = text.replacen(old, new, 1);
    }
    text
}

/// Imports a RAW text (and a DYR text); every diagnostic, whether the import succeeded or not.
fn import_all(raw: &str, dyr: Option<&str>) -> (SourceMap, Result<Imported, Vec<Diag>>, Vec<Diag>) {
    let (sources, result) = run_texts("t.raw", raw, dyr.map(|d| ("t.dyr", d)), ImportOptions::default());
    let diags = match &result {
        Ok(imported) => imported.warnings.clone(),
        Err(diags) => diags.clone(),
    };
    (sources, result, diags)
}

/// The one diagnostic with `code`; checks its severity and that it has a help line.
fn the<'a>(diags: &'a [Diag], code: &str, severity: Severity, sources: &SourceMap) -> &'a Diag {
    let found: Vec<&Diag> = diags.iter().filter(|d| d.code == code).collect();
    assert_eq!(found.len(), 1, "one {code} expected:\n{}", render_all(diags, sources));
    assert_eq!(found[0].severity, severity, "{code}");
    assert!(found[0].help.is_some(), "{code} has no help");
    found[0]
}

/// Where label `k` of `d` points: (1-based line, 1-based column, the text it covers).
fn at<'a>(d: &Diag, k: usize, sources: &'a SourceMap) -> (usize, usize, &'a str) {
    let span = d.labels.get(k).unwrap_or_else(|| panic!("{} has no label {k}", d.code)).span;
    let text = &sources.file(span.file).text;
    let (start, end) = (span.start as usize, span.end as usize);
    let line = text[..start].matches('\n').count() + 1;
    let column = start - text[..start].rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column, &text[start..end])
}

/// The text of line `n` (1-based) of `text`.
fn line_text(text: &str, n: usize) -> &str {
    text.lines().nth(n - 1).unwrap().trim()
}

#[test]
fn small_case_imports_without_warnings() {
    let (sources, result, diags) = import_all(SMALL, None);
    assert!(result.is_ok() && diags.is_empty(), "{}", render_all(&diags, &sources));
}

#[test]
fn import_change_case_on_ic_1() {
    let raw = small_with(&[("0, 100.00, 33", "1, 100.00, 33")]);
    let (sources, result, diags) = import_all(&raw, None);
    assert!(result.is_ok());
    let d = the(&diags, "freqstudy::import_change_case", Severity::Warning, &sources);
    assert!(d.message.contains("IC = 1"), "{}", d.message);
    assert_eq!(at(d, 0, &sources), (1, 1, "1"));
}

#[test]
fn import_cross_compound_on_ieeeg1_with_a_jbus() {
    // IEEEG1's leading ICONs: JBUS 2 (a low-pressure machine elsewhere), M 0.
    let dyr = "1 'GENCLS' 1  5.0 0.0 /\n\
               1 'IEEEG1' 1  2 0  20.0 0.0 0.0 0.1 0.5 -0.5 1.0 0.0 0.3 0.3 0.0 7.0 0.4 0.0 0.6 0.3 0.0 0.0 0.0 0.0 /\n";
    let (sources, result, diags) = import_all(SMALL, Some(dyr));
    let study = result.unwrap().study;
    let d = the(&diags, "freqstudy::import_cross_compound", Severity::Warning, &sources);
    assert!(d.message.contains("line 2") && d.message.contains("JBUS 2"), "{}", d.message);
    assert_eq!(at(d, 0, &sources), (2, 15, "2"), "the JBUS field");
    assert!(study.contains("governor ieeeg1 {") && study.contains("# JBUS 2  M 0"), "{study}");
    // JBUS = 0: one machine, no warning.
    let (_, _, diags) = import_all(SMALL, Some(&dyr.replace("1  2 0  20.0", "1  0 0  20.0")));
    assert!(diags.is_empty());
}

#[test]
fn import_duplicate_bus_is_an_error_at_both_records() {
    let raw = small_with(&[("0 / END OF BUS DATA", "2,'B AGAIN', 20.0,1, 1, 1, 1,1.00,0.0\n0 / END OF BUS DATA")]);
    let (sources, result, diags) = import_all(&raw, None);
    assert!(result.is_err());
    let d = the(&diags, "freqstudy::import_duplicate_bus", Severity::Error, &sources);
    assert_eq!(d.message, "bus 2 is defined twice");
    assert_eq!(at(d, 0, &sources), (6, 1, "2,'B AGAIN', 20.0,1, 1, 1, 1,1.00,0.0"));
    assert_eq!(at(d, 1, &sources), (5, 1, "2,'B', 20.0,1, 1, 1, 1,1.00,0.0"));
    assert_eq!(d.labels[0].text, "second definition");
}

#[test]
fn import_dyr_unterminated_on_a_last_record_without_slash() {
    let dyr = "1 'GENCLS' 1  5.0 0.0 /\n\
               1 'TGOV1'  1  0.05 0.5 1.05\n  0.3 1.0 5.0 0.0\n";
    let (sources, result, diags) = import_all(SMALL, Some(dyr));
    let study = result.unwrap().study;
    let d = the(&diags, "freqstudy::import_dyr_unterminated", Severity::Warning, &sources);
    let (line, column, text) = at(d, 0, &sources);
    assert_eq!((line, column), (2, 1));
    assert_eq!(text, "1 'TGOV1'  1  0.05 0.5 1.05\n  0.3 1.0 5.0 0.0", "the record, up to its last value");
    // The record is still read.
    assert!(study.contains("governor tgov1 {"), "{study}");
}

#[test]
fn import_extra_data_after_the_last_section() {
    // A v33 file's last section is the induction machine data, the 13th after the transformer
    // data; two stray records follow it.
    let ends = format!("0 / END OF TRANSFORMER DATA\n{}0 / END OF INDUCTION MACHINE DATA\n", "0\n".repeat(12));
    let raw = small_with(&[("0 / END OF TRANSFORMER DATA\n", &format!("{ends}7, 'X', 1.0\n8, 'Y', 2.0\n"))]);
    let (sources, result, diags) = import_all(&raw, None);
    assert!(result.is_ok());
    let d = the(&diags, "freqstudy::import_extra_data", Severity::Warning, &sources);
    assert_eq!(at(d, 0, &sources), (28, 1, "7, 'X', 1.0"), "the first stray record only");
    assert!(d.help.as_deref().unwrap().contains("revision 33"));
}

#[test]
fn import_impedance_magnitude_on_cz_3_with_z_below_r() {
    // CZ = 3: R1-2 is the load loss, 5 MW on 100 MVA = 0.05 pu, above |Z| = 0.01 pu.
    let raw = small_with(&[(
        "0 / END OF TRANSFORMER DATA\n",
        "1, 2, 0,'T ',1,3,1, 0.0, 0.0,2,'CZ3',1\n\
         5.0E+6, 0.01, 100.0\n\
         1.0, 0.0, 0.0\n\
         1.0, 0.0\n\
         0 / END OF TRANSFORMER DATA\n",
    )]);
    let (sources, result, diags) = import_all(&raw, None);
    let study = result.unwrap().study;
    let d = the(&diags, "freqstudy::import_impedance_magnitude", Severity::Warning, &sources);
    assert_eq!(at(d, 0, &sources), (15, 1, "5.0E+6, 0.01, 100.0"), "the impedance line");
    assert!(study.contains("r 0.05 pu  x 0 pu"), "{study}");
}

#[test]
fn import_missing_sections_when_q_is_missing() {
    let raw = small_with(&[("0 / END OF TRANSFORMER DATA\nQ\n", "")]);
    let (sources, result, diags) = import_all(&raw, None);
    assert!(result.is_ok());
    let d = the(&diags, "freqstudy::import_missing_sections", Severity::Warning, &sources);
    assert!(d.message.contains("transformer data"), "{}", d.message);
    // The last line of the file (an empty span at its very end would not be shown).
    let last = "0 / END OF BRANCH DATA, BEGIN TRANSFORMER DATA";
    assert_eq!(at(d, 0, &sources), (13, 1, last));
    assert!(render_all(&diags, &sources).contains("the file ends after this line"));
}

#[test]
fn import_no_slack_for_a_swing_bus_without_generator() {
    // G1 out of service (STAT 0): swing bus B1 has no generator.
    // `check` refuses the dispatch without a slack, so the import's warning is an error.
    let raw = small_with(&[("0.0,1.0,1, 100.0", "0.0,1.0,0, 100.0")]);
    let (sources, result, diags) = import_all(&raw, None);
    assert!(result.is_err());
    let d = the(&diags, "freqstudy::import_no_slack", Severity::Error, &sources);
    assert!(!diags.iter().any(|d| d.code == "freqstudy::import_refused_by_check"), "said once");
    assert_eq!(d.message, "swing bus B1 has no generator in service");
    assert_eq!(at(d, 0, &sources), (4, 1, "1,'A', 20.0,3, 1, 1, 1,1.00,0.0"));
}

#[test]
fn import_no_slack_without_a_swing_bus() {
    let raw = small_with(&[("1,'A', 20.0,3,", "1,'A', 20.0,2,")]);
    let (sources, result, diags) = import_all(&raw, None);
    assert!(result.is_err());
    let d = the(&diags, "freqstudy::import_no_slack", Severity::Error, &sources);
    assert!(d.message.contains("no swing bus (type 3)"), "{}", d.message);
    assert_eq!(at(d, 0, &sources), (4, 1, "1,'A', 20.0,2, 1, 1, 1,1.00,0.0"), "the first bus");
}

#[test]
fn import_remote_regulation_on_ireg_of_another_bus() {
    let raw = small_with(&[("1.0, 0, 100.0", "1.0, 2, 100.0")]);
    let (sources, result, diags) = import_all(&raw, None);
    assert!(result.is_ok());
    let d = the(&diags, "freqstudy::import_remote_regulation", Severity::Warning, &sources);
    assert!(d.message.starts_with("1 generator(s) regulate a remote bus"), "{}", d.message);
    let (line, column, text) = at(d, 0, &sources);
    assert_eq!((line, column, text), (10, 1, line_text(&raw, 10)), "the generator record");
    // IREG naming the generator's own bus is local regulation.
    let raw = small_with(&[("1.0, 0, 100.0", "1.0, 1, 100.0")]);
    assert!(import_all(&raw, None).2.is_empty());
}

#[test]
fn import_renamed_when_two_ids_map_to_one_name() {
    // Load ids `A-` and `A+` both become `A_`: LD2_A_ twice.
    let raw = small_with(&[("2,'1 ',1, 1, 1, 50.0", "2,'A-',1, 1, 1, 20.0, 0.0\n2,'A+',1, 1, 1, 50.0")]);
    let (sources, result, diags) = import_all(&raw, None);
    let study = result.unwrap().study;
    let d = the(&diags, "freqstudy::import_renamed", Severity::Warning, &sources);
    assert_eq!(d.message, "two elements would be named LD2_A_; this one is LD2_A__2");
    let (line, column, text) = at(d, 0, &sources);
    assert_eq!((line, column), (8, 1), "the second load");
    assert!(text.starts_with("2,'A+'"), "{text}");
    assert!(study.contains("load  LD2_A_    at") && study.contains("load  LD2_A__2  at"), "{study}");
}

#[test]
fn import_stepup_ignored_on_generator_transformer_data() {
    // XT = 0.1 (field 13).
    let raw = small_with(&[("0.3, 0.0, 0.0,1.0", "0.3, 0.0, 0.1,1.0")]);
    let (sources, result, diags) = import_all(&raw, None);
    assert!(result.is_ok());
    let d = the(&diags, "freqstudy::import_stepup_ignored", Severity::Warning, &sources);
    assert!(d.message.starts_with("1 generator record(s) carry step-up"), "{}", d.message);
    let (line, column, text) = at(d, 0, &sources);
    assert_eq!((line, column, text), (10, 1, line_text(&raw, 10)));
    // GTAP ≠ 1 as well.
    let raw = small_with(&[("0.3, 0.0, 0.0,1.0", "0.3, 0.0, 0.0,1.05")]);
    let (_, _, diags) = import_all(&raw, None);
    assert_eq!(codes(&diags), ["freqstudy::import_stepup_ignored"]);
}

#[test]
fn import_zero_impedance_on_a_line() {
    let raw = small_with(&[("1, 2,'1 ', 0.01, 0.1,", "1, 2,'1 ', 0.0, 0.0,")]);
    let (sources, result, diags) = import_all(&raw, None);
    let study = result.unwrap().study;
    let d = the(&diags, "freqstudy::import_zero_impedance", Severity::Warning, &sources);
    assert!(d.message.starts_with("L1_2_1 has R = X = 0"), "{}", d.message);
    assert_eq!(at(d, 0, &sources), (12, 17, "0.0"), "the X field");
    assert!(study.contains("line  L1_2_1  B1  --  B2  { r 0 pu  x 0.0001 pu  b 0 pu }"), "{study}");
}

#[test]
fn import_zero_impedance_on_a_transformer() {
    let raw = small_with(&[(
        "0 / END OF TRANSFORMER DATA\n",
        "1, 2, 0,'T ',1,1,1, 0.0, 0.0,2,'NO Z',1\n\
         0.0, 0.0, 50.0\n\
         1.0, 0.0, 0.0\n\
         1.0, 0.0\n\
         0 / END OF TRANSFORMER DATA\n",
    )]);
    let (sources, result, diags) = import_all(&raw, None);
    let study = result.unwrap().study;
    let d = the(&diags, "freqstudy::import_zero_impedance", Severity::Warning, &sources);
    assert!(d.message.starts_with("T1_2_T has R = X = 0"), "{}", d.message);
    assert_eq!(at(d, 0, &sources), (15, 1, "0.0, 0.0, 50.0"), "the impedance line");
    // 0.0001 pu on the 100 MVA system base is 0.00005 pu on the 50 MVA rating.
    assert!(study.contains("rating 50 MVA  r 0 pu  x 0.00005 pu"), "{study}");
}

#[test]
fn import_zero_impedance_on_a_three_winding_star_branch() {
    // X1-2 = X3-1 = 0.1, X2-3 = 0.2: winding 1's star impedance (X12 + X31 − X23)/2 is 0.
    let raw = small_with(&[
        ("2,'B', 20.0,1, 1, 1, 1,1.00,0.0\n", "2,'B', 20.0,1, 1, 1, 1,1.00,0.0\n3,'C', 20.0,1, 1, 1, 1,1.00,0.0\n"),
        (
            "0 / END OF TRANSFORMER DATA\n",
            "1, 2, 3,'T ',1,1,1, 0.0, 0.0,2,'STAR',1\n\
             0.0, 0.1, 100.0, 0.0, 0.2, 100.0, 0.0, 0.1, 100.0, 1.0, 0.0\n\
             1.0, 0.0, 0.0\n\
             1.0, 0.0, 0.0\n\
             1.0, 0.0, 0.0\n\
             0 / END OF TRANSFORMER DATA\n",
        ),
    ]);
    let (sources, result, diags) = import_all(&raw, None);
    let study = result.unwrap().study;
    let d = the(&diags, "freqstudy::import_zero_impedance", Severity::Warning, &sources);
    assert!(d.message.starts_with("T1_2_3_T_W1 has R = X = 0"), "{}", d.message);
    assert_eq!(at(d, 0, &sources), (16, 1, line_text(&raw, 16)), "the impedance line");
    let w1 = study.lines().find(|l| l.starts_with("transformer  T1_2_3_T_W1")).unwrap();
    assert!(w1.contains("r 0 pu  x 0.0001 pu"), "{w1}");
}

#[test]
fn import_zsorce_adjusted_when_zx_is_not_xdpp() {
    // ZX = 0.3 in the RAW file, X''d = 0.25 in GENROU.
    let dyr = "1 'GENROU' 1   6.5 0.05 0.6 0.05 4.0 0.0 1.8 1.7 0.3 0.55 0.25 0.2 0.1 0.3 /\n";
    let (sources, result, diags) = import_all(SMALL, Some(dyr));
    let study = result.unwrap().study;
    let d = the(&diags, "freqstudy::import_zsorce_adjusted", Severity::Warning, &sources);
    assert!(d.message.starts_with("1 generator(s) have a source reactance ZX"), "{}", d.message);
    let (line, column, text) = at(d, 0, &sources);
    assert_eq!((line, column, text), (10, 1, line_text(SMALL, 10)), "the generator record");
    assert_eq!(d.labels[0].text, "G1_1: ZX = 0.3");
    assert_eq!(at(d, 1, &sources), (1, 59, "0.25"), "X''d in the GENROU record");
    assert_eq!(d.labels[1].text, "X''d = 0.25");
    assert!(d.help.as_deref().unwrap().contains("G1_1 (ZX 0.3, X''d 0.25)"));
    assert!(study.contains("xs    0.25 pu"), "{study}");
}

#[test]
fn import_dyr_orphan_stabiliser_when_its_exciter_is_skipped() {
    let dyr = "1 'GENROU' 1   6.5 0.05 0.6 0.05 4.0 0.0 1.8 1.7 0.3 0.55 0.25 0.2 0.1 0.3 /\n\
               1 'EXPIC1' 1   0.02 1.0 0.0 1.0 -0.87 1.0 0.0 1.0 -0.87 1.0 0.0 0.0 1.0 0.0 1.0 /\n\
               1 'STAB1' 1   10.0 2.0 1.0 0.05 1.0 0.05 0.1 /\n";
    let opts = ImportOptions { skip_unsupported: true, ..Default::default() };
    let (sources, result) = run_texts("t.raw", SMALL, Some(("t.dyr", dyr)), opts);
    let imported = result.expect("imports with the records skipped");
    let d = the(&imported.warnings, "freqstudy::import_dyr_orphan_stabiliser", Severity::Warning, &sources);
    assert!(d.message.contains("line 3") && d.message.contains("EXPIC1 at line 2"), "{}", d.message);
    assert_eq!(at(d, 0, &sources).0, 3, "the stabiliser's record");
    assert!(!imported.study.contains("stabiliser stab1"), "{}", imported.study);
    assert!(imported.study.contains("# STAB1 (DYR line 3), not converted:"), "kept as a comment: {}", imported.study);
    // No exciter record at all: the same, without the option.
    let alone = "1 'GENROU' 1   6.5 0.05 0.6 0.05 4.0 0.0 1.8 1.7 0.3 0.55 0.25 0.2 0.1 0.3 /\n\
                 1 'STAB1' 1   10.0 2.0 1.0 0.05 1.0 0.05 0.1 /\n";
    let (sources, result, diags) = import_all(SMALL, Some(alone));
    assert!(result.is_ok(), "{}", render_all(&diags, &sources));
    let d = the(&diags, "freqstudy::import_dyr_orphan_stabiliser", Severity::Warning, &sources);
    assert!(d.message.contains("has no exciter record"), "{}", d.message);
}

/// The errors of importing `raw` (and `dyr`), with their sources.
fn errors_of(raw: &str, dyr: Option<&str>) -> (SourceMap, Vec<Diag>) {
    let (sources, _, diags) = import_all(raw, dyr);
    (sources, diags.into_iter().filter(Diag::is_error).collect())
}

/// The one error of importing `raw` (and `dyr`); its message and label texts.
fn one_error(raw: &str, dyr: Option<&str>, code: &str) -> (String, Vec<String>) {
    let (sources, errors) = errors_of(raw, dyr);
    assert_eq!(codes(&errors), [code], "{}", render_all(&errors, &sources));
    (errors[0].message.clone(), errors[0].labels.iter().map(|l| l.text.clone()).collect())
}

const BRANCH: &str = "1, 2,'1 ', 0.01, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,1,1, 0.0, 1,1.0";
const XF_LINE1: &str = "1, 2, 0,'T ',1,1,1, 0.0, 0.0,2,'T',1\n";

#[test]
fn counts_in_messages_agree_in_number() {
    let (_, labels) = one_error(&small_with(&[(BRANCH, "1")]), None, "freqstudy::import_short_record");
    assert_eq!(labels[1], "this branch record has 1 field");
    let (_, labels) = one_error(&small_with(&[(BRANCH, "1, 2,'1 ', 0.01")]), None, "freqstudy::import_short_record");
    assert_eq!(labels[1], "this branch record has 4 fields");

    let end = "0 / END OF TRANSFORMER DATA\n";
    let one_missing = format!("{XF_LINE1}0.0, 0.1, 100.0\n1.0, 0.0, 0.0\n{end}");
    let (message, _) = one_error(&small_with(&[(end, &one_missing)]), None, "freqstudy::import_bad_transformer");
    assert!(message.ends_with("1 of its 4 lines is missing"), "{message}");
    let two_missing = format!("{XF_LINE1}0.0, 0.1, 100.0\n{end}");
    let (message, _) = one_error(&small_with(&[(end, &two_missing)]), None, "freqstudy::import_bad_transformer");
    assert!(message.ends_with("2 of its 4 lines are missing"), "{message}");

    let (message, labels) = one_error(SMALL, Some("1 'GENCLS' 1  5.0 /\n"), "freqstudy::import_dyr_param_count");
    assert_eq!(
        (message.as_str(), labels[0].as_str()),
        ("GENCLS record (line 1) has 1 value, the model has 2", "1 value after the machine id")
    );
    let (message, _) = one_error(SMALL, Some("1 'GENCLS' 1  5.0 0.0 0.0 /\n"), "freqstudy::import_dyr_param_count");
    assert_eq!(message, "GENCLS record (line 1) has 3 values, the model has 2");
}

#[test]
fn records_at_a_refused_bus_are_not_reported_again() {
    // Bus 2's BASKV is not a number: its load and the line 1-2 are left out without an error.
    let raw = small_with(&[("2,'B', 20.0,1,", "2,'B', 2O.0,1,")]);
    let (message, _) = one_error(&raw, None, "freqstudy::import_bad_number");
    assert_eq!(message, "BASKV of a bus record is not a number");
}

#[test]
fn a_transformer_with_a_bad_first_line_is_read_to_its_end() {
    // A two-winding record with a bad I, then a three-winding one with an unreadable K: its
    // impedance line with three pairs tells that 5 lines are its own.
    let bus3 =
        ("2,'B', 20.0,1, 1, 1, 1,1.00,0.0\n", "2,'B', 20.0,1, 1, 1, 1,1.00,0.0\n3,'C', 20.0,1, 1, 1, 1,1.00,0.0\n");
    let records = "1O, 2, 0,'T ',1,1,1, 0.0, 0.0,2,'BAD I',1\n0.0, 0.1, 100.0\n1.0, 0.0, 0.0\n1.0, 0.0\n\
                   1, 2, 3O,'T ',1,1,1, 0.0, 0.0,2,'BAD K',1\n\
                   0.0, 0.1, 100.0, 0.0, 0.1, 100.0, 0.0, 0.1, 100.0, 1.0, 0.0\n\
                   1.0, 0.0, 0.0\n1.0, 0.0, 0.0\n1.0, 0.0, 0.0\n0 / END OF TRANSFORMER DATA\n";
    let raw = small_with(&[bus3, ("0 / END OF TRANSFORMER DATA\n", records)]);
    let (sources, errors) = errors_of(&raw, None);
    assert_eq!(codes(&errors), ["freqstudy::import_bad_number"; 2], "{}", render_all(&errors, &sources));
    assert_eq!(at(&errors[0], 0, &sources).2, "1O");
    assert_eq!(at(&errors[1], 0, &sources).2, "3O");
}

#[test]
fn an_unclosed_quote_in_a_transformer_is_reported_once() {
    let end = "0 / END OF TRANSFORMER DATA\n";
    let records = format!("1, 2, 0,'T ',1,1,1, 0.0, 0.0,2,'NO END,1\n0.0, 0.1, 100.0\n1.0, 0.0, 0.0\n1.0, 0.0\n{end}");
    let (message, labels) = one_error(&small_with(&[(end, &records)]), None, "freqstudy::import_unclosed_quote");
    assert_eq!(message, "a string of a transformer record has no closing quote");
    assert_eq!(labels, ["this string runs to the end of the line"]);
}

#[test]
fn sections_are_read_by_position_and_a_contradicting_comment_is_an_error() {
    // The load data follows the bus data in revision 33, whatever the comment says; the file is
    // then read as the comments say, so the next end record is not reported too.
    let raw = small_with(&[("END OF BUS DATA, BEGIN LOAD DATA", "END OF BUS DATA, BEGIN FIXED SHUNT DATA")]);
    let (sources, errors) = errors_of(&raw, None);
    assert_eq!(codes(&errors), ["freqstudy::import_section_mismatch"], "{}", render_all(&errors, &sources));
    let d = &errors[0];
    assert_eq!(
        d.message,
        "the end record's comment begins the fixed shunt data, but in revision 33 the load data follows the bus data"
    );
    assert_eq!(at(d, 0, &sources), (6, 1, "0 / END OF BUS DATA, BEGIN FIXED SHUNT DATA"));
    // A comment that names no section is not read.
    let raw = small_with(&[("END OF BUS DATA, BEGIN LOAD DATA", "END OF THE BUSES")]);
    assert!(import_all(&raw, None).1.is_ok());
}

#[test]
fn dyr_lines_of_other_tools_are_skipped_and_mistyped_records_are_errors() {
    // ANDES's own record: not a PSS/E record, a warning.
    let dyr = "1 'GENCLS' 1  5.0 0.0 /\n   Line 'Toggler' Line_8     2.0  /\n";
    let (sources, result, diags) = import_all(SMALL, Some(dyr));
    assert!(result.is_ok());
    let d = the(&diags, "freqstudy::import_dyr_not_a_record", Severity::Warning, &sources);
    assert_eq!(at(d, 0, &sources).0, 2);
    // A mistyped bus number before a model the importer converts: the record is an error.
    let (message, _) = one_error(SMALL, Some("1O 'GENCLS' 1  5.0 0.0 /\n"), "freqstudy::import_bad_number");
    assert_eq!(message, "the bus number of a DYR record is not an integer");
}

// ---------------------------------------------------------------------------------------------
// MATPOWER cases (`tests/import/X.m` gives `X.study` and `X.diagnostics.txt`).

fn matpower_golden(case: &str) -> Imported {
    let name = format!("{case}.m");
    let mut sources = SourceMap::new();
    let id = sources.add(&name, &name, read(&name));
    let result = import_matpower(&sources, id, &MatpowerOptions::default());
    expect_imported(case, &sources, result)
}

#[test]
fn matpower_case9_and_the_feature_case() {
    let nine = matpower_golden("case9");
    assert!(nine.warnings.is_empty(), "{:?}", codes(&nine.warnings));
    assert!(nine.summary.starts_with("9 buses, 9 lines, 0 transformers"), "{}", nine.summary);
    assert!(nine.study.contains("# Not converted: mpc.gencost"), "{}", nine.study);
    let features = matpower_golden("matpower_features");
    assert!(features.summary.contains("3 elements out of service"), "{}", features.summary);
}

/// Garbage, truncations and byte flips of the MATPOWER test files: an import may fail, never
/// panic.
#[test]
fn matpower_never_panics_on_damaged_input() {
    let texts = [read("case9.m"), read("matpower_features.m")];
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let noise = b"[];,%.'\" \n-Inf1e9x...={}";
    let import = |text: &str| {
        let mut sources = SourceMap::new();
        let id = sources.add("f.m", "f.m", text.to_string());
        let _ = import_matpower(&sources, id, &MatpowerOptions::default());
    };
    for k in 0..400 {
        let mut t = texts[k % 2].clone().into_bytes();
        if k % 3 == 0 {
            t.truncate((next() as usize) % (t.len() + 1));
        }
        for _ in 0..(k % 9) {
            let i = (next() as usize) % t.len().max(1);
            if i < t.len() {
                t[i] = noise[(next() as usize) % noise.len()];
            }
        }
        import(&String::from_utf8_lossy(&t));
    }
    for text in
        ["", "]", "[", "mpc.bus = [", "mpc.bus = [1 2;", "mpc.baseMVA = ;", "mpc.gen = [-", "x = '", "...", "-.", "+I"]
    {
        import(text);
    }
}

#[test]
fn import_takes_60_hz_with_a_warning_when_basfrq_is_left_out() {
    // PSS/E's default; the study language's own default is 50 Hz, so the value is written.
    for header in ["0, 100.00, 33, 0, 0 / small case\n", "0, 100.00, 33, 0, 0,  / small case\n"] {
        let raw = small_with(&[("0, 100.00, 33, 0, 0, 60.00 / small case\n", header)]);
        let (sources, result, diags) = import_all(&raw, None);
        let study = result.expect("imported").study;
        assert!(study.contains("frequency  60 Hz"), "{study}");
        let d = the(&diags, "freqstudy::import_default_frequency", Severity::Warning, &sources);
        assert!(d.message.contains("no BASFRQ: 60 Hz, PSS/E's default"), "{}", d.message);
        assert_eq!(at(d, 0, &sources).0, 1, "on the case identification record");
    }
}

#[test]
fn import_refuses_a_basfrq_that_is_not_positive() {
    for (value, shown) in [("0.0", "0"), ("-60.0", "-60")] {
        let raw = small_with(&[("0, 0, 60.00 / small", &format!("0, 0, {value} / small"))]);
        let (sources, result, diags) = import_all(&raw, None);
        assert!(result.is_err(), "BASFRQ {value} imported");
        let d = the(&diags, "freqstudy::import_out_of_range", Severity::Error, &sources);
        assert_eq!(d.message, format!("the base frequency BASFRQ must be positive, not {shown}"));
        assert_eq!(at(d, 0, &sources), (1, 22, value));
    }
}

/// The v33 test case with `raw_edit` and `dyr_edit` made (each `(old, new)` once), unsupported
/// DYR models skipped.
fn v33_with(
    raw_edit: Option<(&str, &str)>,
    dyr_edit: Option<(&str, &str)>,
) -> (SourceMap, Result<Imported, Vec<Diag>>) {
    let edit = |mut text: String, e: Option<(&str, &str)>| {
        if let Some((old, new)) = e {
            assert_eq!(text.matches(old).count(), 1, "{old:?} is not once in the case");
            text = text.replacen(old, new, 1);
        }
        text
    };
    let raw = edit(read("v33_case.raw"), raw_edit);
    let dyr = edit(read("v33_case.dyr"), dyr_edit);
    let opts = ImportOptions { skip_unsupported: true, ..ImportOptions::default() };
    run_texts("v33_case.raw", &raw, Some(("v33_case.dyr", &dyr)), opts)
}

#[test]
fn import_refuses_what_check_would_refuse_on_the_record_it_came_from() {
    // Each defect PSS/E's format lets through but the written module's `check` refuses:
    // (RAW edit, DYR edit, message, (file, line, column, text) of the first label).
    type Case<'a> = (Option<(&'a str, &'a str)>, Option<(&'a str, &'a str)>, &'a str, (&'a str, usize, usize, &'a str));
    let windv1 = "1.02500,   0.000,   0.000,   200.00";
    let cases: [Case; 6] = [
        (
            Some((windv1, "0.00000,   0.000,   0.000,   200.00")),
            None,
            "transformer T101_201_1: tap must be > 0 pu",
            (
                "v33_case.raw",
                26,
                4,
                "101,   201,     0,'1 ',1,1,1, 0.00000E+0, 0.00000E+0,2,'GSU 1       ',1,   1,1.0000,   0,1.0000,   0,1.0000,   0,1.0000,'YNd1        '",
            ),
        ),
        (
            Some(("   101,'GEN 1       ',  13.8000", "   101,'GEN 1       ',   0.0000")),
            None,
            "bus B101: the nominal voltage must be > 0 kV",
            (
                "v33_case.raw",
                4,
                4,
                "101,'GEN 1       ',   0.0000,3,   1,   1,   1,1.05000,   0.0000,1.10000,0.90000,1.10000,0.90000",
            ),
        ),
        (
            None,
            Some(("0.6 0.05 4.0 0.0", "0.6 0.05 -4.0 0.0")),
            "the machine of generator G101_1 (genrou): H must be > 0 s",
            ("v33_case.dyr", 2, 38, "-4.0"),
        ),
        (
            None,
            Some(("0.05 0.5 1.05 0.3 1.0", "0.05 0.5 0.3 1.05 1.0")),
            "the governor of generator G101_1 (tgov1): VMIN must be below VMAX",
            ("v33_case.dyr", 4, 33, "1.05"),
        ),
        (
            None,
            Some(("'TGOV1'  1   0.05 0.5", "'TGOV1'  1   0.0 0.5")),
            "the governor of generator G101_1 (tgov1): R must be > 0 pu",
            ("v33_case.dyr", 4, 20, "0.0"),
        ),
        (
            None,
            Some(("'TGOV1'  1   0.05 0.5", "'TGOV1'  1   0.05 0.0")),
            "the governor of generator G101_1 (tgov1): T1 must be > 0 s",
            ("v33_case.dyr", 4, 25, "0.0"),
        ),
    ];
    for (raw_edit, dyr_edit, message, (file, line, column, text)) in cases {
        let (sources, result) = v33_with(raw_edit, dyr_edit);
        let diags = result.expect_err(message);
        let d = the(&diags, "freqstudy::import_refused_by_check", Severity::Error, &sources);
        assert_eq!(d.message, message);
        let span = d.labels[0].span;
        assert_eq!(sources.file(span.file).name, file, "{message}");
        assert_eq!(at(d, 0, &sources), (line, column, text), "{message}");
        assert!(d.help.as_deref().is_some_and(|h| h.contains("nothing is written")), "{message}");
        assert!(!diags.iter().any(|d| d.code == "freqstudy::unknown_bus"), "no echo of a refused bus");
    }
    // The unedited case passes the same check.
    assert!(v33_with(None, None).1.is_ok());
}

#[test]
fn a_csvgn1_record_becomes_the_machine_of_its_generator() {
    // PSS/E holds a static var compensator as a generator record at P = 0 whose MBASE is the
    // reactor's rating; its CSVGN1 record becomes that generator's machine, RMIN and CBASE in
    // Mvar (docs/models.md, CSVGN1).
    let imported = golden("csvgn1", true, ImportOptions::default());
    assert!(imported.study.contains("    machine csvgn1 {"), "{}", imported.study);
    assert!(imported.study.contains("RMIN 0 Mvar  VMAX 1  VMIN 0  CBASE 60 Mvar"), "{}", imported.study);
    assert!(imported.summary.contains("2 dynamic blocks"), "{}", imported.summary);
}

#[test]
fn a_dera1_record_becomes_the_machine_of_its_generator() {
    // WECC DER_A as PSS/E's DERA1: six ICONs, then 41 CONs, all on the generator (docs/models.md,
    // DERA1). The trips it does not model are refused when the study runs, not at import.
    let imported = golden("dera1", true, ImportOptions::default());
    assert!(imported.study.contains("    machine dera1 {"), "{}", imported.study);
    assert!(
        imported.study.contains("PFFLAG 1  FREQFLAG 0  PQFLAG 0  GENFLAG 1  VTRIPFLAG 0  FTRIPFLAG 0"),
        "{}",
        imported.study
    );
    assert!(imported.study.contains("Vpr 0.8  Iqh1 1  Iql1 -1"), "{}", imported.study);
    assert!(imported.summary.contains("2 dynamic blocks"), "{}", imported.summary);
}

#[test]
fn renewable_records_become_the_machine_electrical_and_plant_blocks() {
    // PSS/E's RENA benchmark: REGCA1, REECB1 and REPCA1 records of one generator; REPCA1's
    // monitored branch circuit id is written quoted ('0 ').
    let imported = golden("rena", true, ImportOptions::default());
    for block in ["    machine regca1 {", "    electrical reecb1 {", "    plant repca1 {"] {
        assert!(imported.study.contains(block), "{block}");
    }
    assert!(imported.study.contains("CKT 0  VCFLAG 0  REFFLAG 1  FFLAG 0"), "{}", imported.study);
    assert!(imported.summary.contains("4 dynamic blocks"), "{}", imported.summary);
    // A circuit id that is not a number is refused, naming the field.
    let raw = read("rena.raw");
    let dyr = read("rena.dyr").replace("'0 '", "'A '");
    let (sources, result) = run_texts("rena.raw", &raw, Some(("rena.dyr", &dyr)), ImportOptions::default());
    let diags = result.expect_err("a letter circuit id");
    assert_eq!(codes(&diags), ["freqstudy::import_bad_number"], "{}", render_all(&diags, &sources));
    assert!(diags[0].message.contains("CKT of a REPCA1 record"), "{}", diags[0].message);
}

#[test]
fn import_dyr_order_not_public_for_pss2c() {
    // PSS2B's record with six more values, as a PSS2C record would be written: refused, not
    // read in a guessed order.
    let dyr = "1 'GENROU' 1  7 999 0.4 999 4 0 2.2 2.2 0.3 0.3 0.3 0.2 0 0 /\n\
               1 'SEXS' 1  1 1 120 0.4 -10 10 /\n\
               1 'PSS2C' 1  1 0 3 0 5 1  1.5 1.5 0 1.5 0 1.5 0.1875 1 0.5 0.1 2 0.59451 0.0447 0.59451 0.0447 \
               1 1 0.00035 -0.00055 0.915 0.895 0.1 -0.1 1 1 0.895 0.885 1 1 /\n";
    let (sources, errors) = errors_of(SMALL, Some(dyr));
    assert_eq!(codes(&errors), ["freqstudy::import_dyr_order_not_public"], "{}", render_all(&errors, &sources));
    assert!(errors[0].message.contains("PSS2C") && errors[0].message.contains("line 3"), "{}", errors[0].message);
    // With the option: a warning, the record a comment, the unit without a stabiliser.
    let opts = ImportOptions { skip_unsupported: true, ..Default::default() };
    let (sources, result) = run_texts("t.raw", SMALL, Some(("t.dyr", dyr)), opts);
    let imported = result.expect("imports with the record as a comment");
    the(&imported.warnings, "freqstudy::import_dyr_order_not_public", Severity::Warning, &sources);
    assert!(!imported.study.contains("stabiliser "), "{}", imported.study);
    assert!(imported.study.contains("# PSS2C (DYR line 3), not converted:"), "{}", imported.study);
}
