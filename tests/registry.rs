//! A model is one file and one registry line: outside its own file (`src/models/NAME.rs`) and
//! the registry (`src/models/mod.rs`), a model's name occurs as code in at most one other
//! source file — not in the lowering, the compile stage or the importer, which read the
//! declaration. Comments, prose inside longer messages and test code do not count; a string
//! literal that is exactly the name (`"genrou"`, `"IEEEG1"`), the module path (`genrou::`) or
//! the type (`Genrou`, `GenrouParams`) does.

use freqstudy::models::{DEVICES, MODELS};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).expect("src/ is readable").flatten().map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") && path.file_name().is_some_and(|n| n != "tests.rs") {
            out.push(path);
        }
    }
}

/// Drops `#[cfg(test)]` items (a module or a function: up to its matching closing brace).
fn without_tests(src: &str) -> String {
    let mut out = String::new();
    let mut rest = src;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let item = &rest[at..];
        let Some(open) = item.find(['{', ';']) else { break };
        if item.as_bytes()[open] == b';' {
            rest = &item[open + 1..];
            continue;
        }
        let mut depth = 0usize;
        let mut end = item.len();
        for (i, ch) in item[open..].char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + i + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

#[derive(Debug, PartialEq)]
enum Token {
    Ident(String),
    Str(String),
}

/// Identifiers and string literals, comments dropped (the lexing is rough, enough for this).
fn tokens(src: &str) -> Vec<Token> {
    let mut out = Vec::new();
    let mut chars = src.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => {
                for n in chars.by_ref() {
                    if n == '\n' {
                        break;
                    }
                }
            }
            '/' if chars.peek() == Some(&'*') => {
                let mut last = ' ';
                for n in chars.by_ref() {
                    if last == '*' && n == '/' {
                        break;
                    }
                    last = n;
                }
            }
            '"' => {
                let mut text = String::new();
                while let Some(n) = chars.next() {
                    match n {
                        '\\' => text.extend(chars.next()),
                        '"' => break,
                        _ => text.push(n),
                    }
                }
                out.push(Token::Str(text));
            }
            '\'' => {
                // A char literal or a lifetime: skip one char and a closing quote if present.
                chars.next();
                if chars.peek() == Some(&'\'') {
                    chars.next();
                }
            }
            c if c.is_alphanumeric() || c == '_' => {
                let mut ident = c.to_string();
                while let Some(&n) = chars.peek().filter(|n| n.is_alphanumeric() || **n == '_') {
                    ident.push(n);
                    chars.next();
                }
                out.push(Token::Ident(ident));
            }
            _ => {}
        }
    }
    out
}

fn camel(name: &str) -> String {
    name.split('_').map(|w| w[..1].to_uppercase() + &w[1..]).collect()
}

#[test]
fn each_model_is_named_in_at_most_one_other_source_file() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    sources(&root.join("src"), &mut files);
    let texts: Vec<(String, Vec<Token>)> = files
        .iter()
        .map(|p| {
            let rel = p.strip_prefix(root).expect("inside the crate").display().to_string();
            (rel, tokens(&without_tests(&std::fs::read_to_string(p).expect("readable"))))
        })
        .collect();
    let mut report = BTreeMap::new();
    for m in MODELS {
        let own = format!("src/models/{}.rs", m.name);
        assert!(root.join(&own).exists(), "{}: a model's file is named after it", m.name);
        let ty = camel(m.name);
        let named = |t: &Token| match t {
            Token::Str(s) => s.eq_ignore_ascii_case(m.name) || m.dyr.iter().any(|d| s == d),
            Token::Ident(i) => *i == m.name || *i == ty || *i == format!("{ty}Params"),
        };
        let elsewhere: Vec<&str> = texts
            .iter()
            .filter(|(rel, _)| *rel != own && rel != "src/models/mod.rs")
            .filter(|(_, toks)| toks.iter().any(named))
            .map(|(rel, _)| rel.as_str())
            .collect();
        report.insert(m.name, elsewhere);
    }
    for (model, files) in &report {
        eprintln!("{model}: {}", if files.is_empty() { "-".to_string() } else { files.join(", ") });
    }
    let over: Vec<_> = report.iter().filter(|(_, files)| files.len() > 1).collect();
    assert!(over.is_empty(), "models named in more than one other source file: {over:#?}");
}

#[test]
fn the_scan_sees_code_and_skips_comments_and_tests() {
    let src = "// hygov\nfn a() { let x = \"hygov\"; }\n#[cfg(test)]\nmod tests { fn b() { Hygov } }\n";
    let toks = tokens(&without_tests(src));
    assert!(toks.contains(&Token::Str("hygov".into())));
    assert!(!toks.contains(&Token::Ident("Hygov".into())));
    assert!(!toks.iter().any(|t| *t == Token::Ident("hygov".into())));
}

/// Code text of every source file outside test modules, comments dropped: `(path, text)`.
fn code_texts(root: &Path) -> Vec<(String, String)> {
    let mut files = Vec::new();
    sources(&root.join("src"), &mut files);
    files
        .iter()
        .map(|p| {
            let rel = p.strip_prefix(root).expect("inside the crate").display().to_string();
            let text = without_tests(&std::fs::read_to_string(p).expect("readable"));
            let code: Vec<&str> = text.lines().map(|l| l.split("//").next().unwrap_or("")).collect();
            (rel, code.join("\n"))
        })
        .collect()
}

/// `word` in `text` with no identifier character on either side.
fn has_word(text: &str, word: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    text.match_indices(word).any(|(at, _)| {
        let before = text[..at].chars().next_back().is_none_or(|c| !ident(c));
        let after = text[at + word.len()..].chars().next().is_none_or(|c| !ident(c) || word.ends_with("::"));
        before && after
    })
}

#[test]
fn each_device_the_compile_stage_adds_is_built_in_one_other_file() {
    // The devices without a declaration (buses, loads, meters, constants, the isolated rotor):
    // their module path (`zip_load::`) or type (`ZipLoad`) in at most one file besides their
    // own and the registry — the compile-stage file that builds them.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let texts = code_texts(root);
    let mut over = Vec::new();
    for (module, ty) in DEVICES.iter().filter(|(m, _)| MODELS.iter().all(|s| s.name != *m)) {
        let own = format!("src/models/{module}.rs");
        let path = format!("{module}::");
        let elsewhere: Vec<&str> = texts
            .iter()
            .filter(|(rel, _)| *rel != own && rel != "src/models/mod.rs")
            .filter(|(_, code)| has_word(code, &path) || has_word(code, ty))
            .map(|(rel, _)| rel.as_str())
            .collect();
        eprintln!("{module} ({ty}): {}", if elsewhere.is_empty() { "-".to_string() } else { elsewhere.join(", ") });
        if elsewhere.len() > 1 {
            over.push((module, elsewhere));
        }
    }
    assert!(over.is_empty(), "devices named in more than one other source file: {over:#?}");
}
