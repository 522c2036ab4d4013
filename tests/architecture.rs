//! The module graph of the library keeps its shape (docs/architecture.md, "Layers").
//!
//! The graph is read from the text of `src/` at test time: every `crate::<module>` in a file of
//! top-level module `m` (its first path component: `src/m.rs` or `src/m/…`; test code and
//! comments included, `use crate::{a, b::c}` naming `a` and `b`) is an arrow `m → module`. An
//! exported macro called as `crate::name!` is an arrow to the module whose file defines
//! `macro_rules! name`. `super::` and `self::` stay inside the module they are written in, so
//! they add no arrow; `lib.rs` and `main.rs` (the command line, on top of everything) are not
//! modules.
//!
//! Two rules: no circle among the top-level modules, and every arrow goes from a module to one
//! in a strictly lower layer of [`LAYERS`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The layer of every top-level module; an arrow must go to a strictly lower layer. A new
/// module needs a line here (a test checks the table against `src/`).
const LAYERS: &[(&str, u32)] = &[
    // Foundations and plain numerics: they import nothing of the crate.
    ("source", 0),
    ("linalg", 0),
    ("optimize", 0),
    ("diagnostic", 1),
    ("limits", 2),
    // The language, and the models (which know nothing of the language or the IR).
    ("syntax", 3),
    ("models", 3),
    // The IR reads the syntax and the models' declarations; the DAE is built of models.
    ("ir", 4),
    ("dae", 4),
    // What works on the IR or the DAE: power flow, integration, linearisation, PSS/E import.
    ("network", 5),
    ("solver", 5),
    ("linear", 5),
    ("import", 5),
    ("export", 5),
    // IR → DAE.
    ("compile", 6),
    // Synthetic grids: drawn, written by the importers' writer, their power flow solved.
    ("generate", 6),
    // What the drivers produce and the reports write.
    ("results", 7),
    ("report", 8),
    // The drivers.
    ("study", 9),
];

/// One `crate::<to>` written in a file of module `from`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Arrow {
    from: String,
    to: String,
    /// The file, relative to `src/`, and the line.
    at: (String, usize),
}

/// Every `.rs` file under `dir`, as (path relative to `dir` with `/` separators, text), sorted.
fn rust_files(dir: &Path) -> Vec<(String, String)> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(String, String)>) {
        for entry in std::fs::read_dir(dir).expect("src/ readable").flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(root, &path, out);
            } else if path.extension().is_some_and(|x| x == "rs") {
                let rel = path.strip_prefix(root).expect("under src/");
                let rel = rel.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/");
                let text = std::fs::read_to_string(&path).expect("source readable");
                out.push((rel, text));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// The library's own sources.
fn library() -> Vec<(String, String)> {
    rust_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"))
}

/// The top-level module a file of `src/` belongs to (`None` for the crate root and the CLI).
fn top_module(rel: &str) -> Option<&str> {
    match rel.split_once('/') {
        Some(("bin", _)) => None,
        Some((dir, _)) => Some(dir),
        None if rel == "lib.rs" || rel == "main.rs" => None,
        None => rel.strip_suffix(".rs"),
    }
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The leading identifier of `s` (after blanks).
fn leading_ident(s: &str) -> &str {
    let s = s.trim_start();
    let end = s.find(|c: char| !is_ident(c)).unwrap_or(s.len());
    &s[..end]
}

/// The first-level names of a `{…}` group starting at `s[0] == '{'`: `{a, b::{c, d}, e}` gives
/// `a`, `b`, `e`.
fn group_names(s: &str) -> Vec<&str> {
    let mut names = Vec::new();
    let (mut depth, mut item_start) = (0usize, 1usize);
    for (i, c) in s.char_indices() {
        match c {
            '{' => depth += 1,
            '}' | ',' if depth == 1 => {
                names.push(leading_ident(&s[item_start..i]));
                item_start = i + 1;
                if c == '}' {
                    break;
                }
            }
            '}' => depth -= 1,
            _ => {}
        }
    }
    names.into_iter().filter(|n| !n.is_empty() && *n != "self").collect()
}

/// A name `crate::` refers to: a top-level module, or a macro exported at the crate root.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target<'a> {
    Module(&'a str),
    Macro(&'a str),
}

/// What `text` names through `crate::`, each with its line.
fn crate_references(text: &str) -> Vec<(usize, Target<'_>)> {
    let mut out = Vec::new();
    for (start, _) in text.match_indices("crate::") {
        // `$crate::` (macros) counts; `foocrate::` is another name.
        if text[..start].chars().next_back().is_some_and(is_ident) {
            continue;
        }
        let line = text[..start].matches('\n').count() + 1;
        let rest = &text[start + "crate::".len()..];
        if rest.trim_start().starts_with('{') {
            let group = rest.trim_start();
            out.extend(group_names(group).into_iter().map(|n| (line, Target::Module(n))));
        } else {
            let name = leading_ident(rest);
            if name.is_empty() {
                continue;
            }
            let after = rest.trim_start()[name.len()..].trim_start();
            out.push((line, if after.starts_with('!') { Target::Macro(name) } else { Target::Module(name) }));
        }
    }
    out
}

/// The module of the file that defines each `macro_rules!` in `files`.
fn macro_homes(files: &[(String, String)]) -> BTreeMap<&str, &str> {
    let mut homes = BTreeMap::new();
    for (rel, text) in files {
        let Some(module) = top_module(rel) else { continue };
        for (start, _) in text.match_indices("macro_rules!") {
            let name = leading_ident(&text[start + "macro_rules!".len()..]);
            if !name.is_empty() {
                homes.insert(name, module);
            }
        }
    }
    homes
}

/// Every arrow between two different top-level modules in `files` (paths relative to `src/`).
/// A macro defined nowhere in `files` is an arrow to `name!`, which has no layer.
fn arrows(files: &[(String, String)]) -> Vec<Arrow> {
    let homes = macro_homes(files);
    let mut out = Vec::new();
    for (rel, text) in files {
        let Some(from) = top_module(rel) else { continue };
        for (line, target) in crate_references(text) {
            let to = match target {
                Target::Module(m) => m.to_string(),
                Target::Macro(name) => homes.get(name).map_or_else(|| format!("{name}!"), |m| (*m).to_string()),
            };
            if to != from {
                out.push(Arrow { from: from.to_string(), to, at: (rel.clone(), line) });
            }
        }
    }
    out
}

/// The graph of the arrows, one edge per pair of modules.
fn graph(arrows: &[Arrow]) -> BTreeMap<&str, BTreeSet<&str>> {
    let mut g: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for a in arrows {
        g.entry(a.from.as_str()).or_default().insert(a.to.as_str());
        g.entry(a.to.as_str()).or_default();
    }
    g
}

/// A circle of the graph (`a → b → … → a`, the first module repeated at the end), if any.
fn find_cycle<'a>(g: &BTreeMap<&'a str, BTreeSet<&'a str>>) -> Option<Vec<&'a str>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        OnPath,
        Done,
    }
    fn visit<'a>(
        n: &'a str,
        g: &BTreeMap<&'a str, BTreeSet<&'a str>>,
        mark: &mut BTreeMap<&'a str, Mark>,
        path: &mut Vec<&'a str>,
    ) -> Option<Vec<&'a str>> {
        mark.insert(n, Mark::OnPath);
        path.push(n);
        for &m in g.get(n).into_iter().flatten() {
            match mark.get(m).copied().unwrap_or(Mark::New) {
                Mark::OnPath => {
                    let from = path.iter().position(|&p| p == m).unwrap_or(0);
                    let mut cycle = path[from..].to_vec();
                    cycle.push(m);
                    return Some(cycle);
                }
                Mark::New => {
                    if let Some(c) = visit(m, g, mark, path) {
                        return Some(c);
                    }
                }
                Mark::Done => {}
            }
        }
        path.pop();
        mark.insert(n, Mark::Done);
        None
    }
    let mut mark = BTreeMap::new();
    for &n in g.keys() {
        if mark.get(n).copied().unwrap_or(Mark::New) == Mark::New
            && let Some(c) = visit(n, g, &mut mark, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

/// Every arrow that does not go to a strictly lower layer, or that names a module without one,
/// in words, with the file and line that makes it.
fn layer_violations(arrows: &[Arrow], layers: &[(&str, u32)]) -> Vec<String> {
    let layer: BTreeMap<&str, u32> = layers.iter().copied().collect();
    arrows
        .iter()
        .filter_map(|a| match (layer.get(a.from.as_str()), layer.get(a.to.as_str())) {
            (Some(f), Some(t)) if f > t => None,
            (Some(f), Some(t)) => Some(format!(
                "{} (layer {f}) → {} (layer {t}) at src/{}:{}: arrows must go to a lower layer",
                a.from, a.to, a.at.0, a.at.1
            )),
            _ => {
                Some(format!("{} → {} at src/{}:{}: a module without a layer in LAYERS", a.from, a.to, a.at.0, a.at.1))
            }
        })
        .collect()
}

fn show(g: &BTreeMap<&str, BTreeSet<&str>>) -> String {
    g.iter()
        .map(|(n, to)| format!("  {n} → {}", to.iter().copied().collect::<Vec<_>>().join(", ")))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn every_top_level_module_has_a_layer() {
    let files = library();
    let mut found: BTreeSet<&str> = files.iter().filter_map(|(rel, _)| top_module(rel)).collect();
    // The modules `lib.rs` declares, whether or not they have a file of that name.
    let lib = files.iter().find(|(rel, _)| rel == "lib.rs").map(|(_, t)| t.as_str()).unwrap_or_default();
    found.extend(lib.lines().filter_map(|l| l.trim().strip_prefix("pub mod ")?.strip_suffix(';')));
    let table: BTreeSet<&str> = LAYERS.iter().map(|l| l.0).collect();
    assert_eq!(found, table, "the modules of src/ and the table LAYERS differ");
    let named: BTreeSet<String> = arrows(&files).into_iter().map(|a| a.to).collect();
    let unknown: Vec<&String> = named.iter().filter(|n| !table.contains(n.as_str())).collect();
    assert!(unknown.is_empty(), "`crate::` names that are not top-level modules: {unknown:?}");
}

#[test]
fn no_circle_among_top_level_modules() {
    let arrows = arrows(&library());
    let g = graph(&arrows);
    if let Some(cycle) = find_cycle(&g) {
        let witnesses: Vec<String> = cycle
            .windows(2)
            .filter_map(|w| arrows.iter().find(|a| a.from == w[0] && a.to == w[1]))
            .map(|a| format!("  {} → {} at src/{}:{}", a.from, a.to, a.at.0, a.at.1))
            .collect();
        panic!("import circle: {}\n{}\nthe graph:\n{}", cycle.join(" → "), witnesses.join("\n"), show(&g));
    }
}

#[test]
fn every_arrow_goes_to_a_lower_layer() {
    let v = layer_violations(&arrows(&library()), LAYERS);
    assert!(v.is_empty(), "{} arrows against the layers:\n{}", v.len(), v.join("\n"));
}

#[test]
fn references_are_read_as_written() {
    let text = "use crate::{ir::{self, Case}, models,\n    solver::Options};\nuse super::x;\nfn f() { crate::dae::X; }\n\
                // $crate::linear::A in a macro, notcrate::report\ncrate::params! { }\n";
    let refs = crate_references(text);
    let m = Target::Module;
    assert_eq!(
        refs,
        vec![
            (1, m("ir")),
            (1, m("models")),
            (1, m("solver")),
            (4, m("dae")),
            (5, m("linear")),
            (6, Target::Macro("params"))
        ]
    );
    let files = |spec: &str| {
        vec![
            ("models/gast.rs".to_string(), "crate::params! {}\n".to_string()),
            ("models/spec.rs".to_string(), format!("#[macro_export]\nmacro_rules! {spec} {{ () => {{}} }}\n")),
        ]
    };
    assert_eq!(arrows(&files("params")), vec![], "a macro of models called from models");
    let homeless = arrows(&files("other"));
    assert_eq!(homeless.iter().map(|a| a.to.as_str()).collect::<Vec<_>>(), ["params!"]);
    assert_eq!(top_module("compile/network/units.rs"), Some("compile"));
    assert_eq!(top_module("linalg.rs"), Some("linalg"));
    assert_eq!((top_module("lib.rs"), top_module("main.rs")), (None, None));
}

#[test]
fn a_planted_back_edge_is_caught() {
    let files = |report: &str| {
        vec![
            ("report/mod.rs".to_string(), format!("use crate::results::StudyRun;\n{report}\n")),
            ("results/mod.rs".to_string(), "use crate::solver::Outcome;\n".to_string()),
            ("study/golden.rs".to_string(), "use crate::report::golden;\n".to_string()),
        ]
    };
    let clean = arrows(&files(""));
    assert_eq!(find_cycle(&graph(&clean)), None);
    assert!(layer_violations(&clean, LAYERS).is_empty());
    let planted = arrows(&files("fn f() -> crate::study::Selection { todo!() }"));
    assert_eq!(find_cycle(&graph(&planted)), Some(vec!["report", "study", "report"]));
    assert_eq!(
        layer_violations(&planted, LAYERS),
        vec!["report (layer 8) → study (layer 9) at src/report/mod.rs:2: arrows must go to a lower layer"]
    );
}
