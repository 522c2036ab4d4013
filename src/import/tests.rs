//! Tests of the PSS/E importer (inputs and expected outputs in tests/import/).

use super::*;

fn run(raw: &str, dyr: Option<&str>, opts: &ImportOptions) -> (SourceMap, Result<Imported, Vec<Diag>>) {
    let mut sources = SourceMap::new();
    let r = sources.add("case.raw", "case.raw", raw);
    let d = dyr.map(|t| sources.add("case.dyr", "case.dyr", t));
    let result = import_psse(&sources, r, d, opts);
    (sources, result)
}

#[test]
fn smoke() {
    let (_, r) = run("0, 100, 33, 0, 0, 60\n\n\n1,'A',138,3\n0\n0\n0\n1,'1',10,0\n0\nQ\n", None, &ImportOptions::default());
    let r = r.unwrap();
    println!("{}", r.study);
}
