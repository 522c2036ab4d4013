//! The TextMate grammar for editors (editors/study.tmLanguage.json) cannot drift from the
//! language: its keyword lists hold exactly the keywords of grammar/study.pest, read here as
//! text at test time, and its units exactly the units the lowering knows.

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

fn read(relative: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn textmate() -> Value {
    serde_json::from_str(&read("editors/study.tmLanguage.json")).expect("editors/study.tmLanguage.json is JSON")
}

// ---- the pest grammar, as text -------------------------------------------------------------

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Ident(String),
    /// A string or character literal, unescaped.
    Literal(String),
    Punct(char),
}

/// pest's tokens: identifiers, literals, single punctuation characters; `//` comments dropped.
fn tokens(src: &str) -> Vec<Token> {
    let mut out = Vec::new();
    let mut chars = src.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            c if c.is_whitespace() => {}
            '/' if chars.peek() == Some(&'/') => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        break;
                    }
                }
            }
            '"' | '\'' => {
                let mut text = String::new();
                loop {
                    match chars.next() {
                        Some('\\') => text.extend(chars.next()),
                        Some(q) if q == c => break,
                        Some(ch) => text.push(ch),
                        None => panic!("grammar/study.pest: unterminated literal {c}{text}"),
                    }
                }
                out.push(Token::Literal(text));
            }
            c if c.is_ascii_alphanumeric() || c == '_' => {
                let mut ident = c.to_string();
                while let Some(&n) = chars.peek().filter(|n| n.is_ascii_alphanumeric() || **n == '_') {
                    ident.push(n);
                    chars.next();
                }
                out.push(Token::Ident(ident));
            }
            c => out.push(Token::Punct(c)),
        }
    }
    out
}

/// Every rule `NAME = MODIFIER? { BODY }` of the grammar, with the tokens of its body.
fn rules(src: &str) -> BTreeMap<String, Vec<Token>> {
    let toks = tokens(src);
    let mut out = BTreeMap::new();
    let mut i = 0;
    while i + 2 < toks.len() {
        let (Token::Ident(name), Token::Punct('=')) = (&toks[i], &toks[i + 1]) else {
            i += 1;
            continue;
        };
        let mut j = i + 2;
        if matches!(&toks[j], Token::Punct('@' | '$' | '!')) || toks[j] == Token::Ident("_".into()) {
            j += 1;
        }
        assert_eq!(toks.get(j), Some(&Token::Punct('{')), "grammar/study.pest: rule `{name}` has no body");
        let mut depth = 0;
        let mut end = j;
        for (k, t) in toks.iter().enumerate().skip(j) {
            match t {
                Token::Punct('{') => depth += 1,
                Token::Punct('}') => depth -= 1,
                _ => {}
            }
            if depth == 0 {
                end = k;
                break;
            }
        }
        assert!(end > j, "grammar/study.pest: rule `{name}` is not closed");
        out.insert(name.clone(), toks[j + 1..end].to_vec());
        i = end + 1;
    }
    out
}

/// The tokens of a rule body before its first top-level `~`.
fn first_term(body: &[Token]) -> &[Token] {
    let mut depth = 0i32;
    for (k, t) in body.iter().enumerate() {
        match t {
            Token::Punct('(' | '[') => depth += 1,
            Token::Punct(')' | ']') => depth -= 1,
            Token::Punct('~') if depth == 0 => return &body[..k],
            _ => {}
        }
    }
    body
}

fn literals(toks: &[Token]) -> Vec<String> {
    toks.iter()
        .filter_map(|t| match t {
            Token::Literal(s) => Some(s.clone()),
            _ => None,
        })
        .collect()
}

/// The keywords of grammar/study.pest: the words of `keyword = @{ ( "a" | "b" … ) ~ … }` and
/// the word of every `kw_xxx = @{ "word" ~ … }`.
fn pest_keywords() -> BTreeSet<String> {
    let rules = rules(&read("grammar/study.pest"));
    let mut out = BTreeSet::new();
    let keyword = rules.get("keyword").expect("grammar/study.pest has a rule `keyword`");
    let listed = literals(first_term(keyword));
    assert!(listed.len() >= 10, "rule `keyword`: expected `( \"a\" | \"b\" … ) ~ …`, found {listed:?}");
    out.extend(listed);
    let mut kw_rules = 0;
    for (name, body) in rules.iter().filter(|(name, _)| name.starts_with("kw_")) {
        match first_term(body) {
            [Token::Literal(word)] => {
                out.insert(word.clone());
                kw_rules += 1;
            }
            other => panic!("rule `{name}`: expected `\"word\" ~ …`, found {other:?}"),
        }
    }
    assert!(kw_rules >= 10, "found only {kw_rules} `kw_*` rules in grammar/study.pest");
    for word in &out {
        assert!(
            !word.is_empty() && word.chars().all(|c| c.is_ascii_lowercase() || c == '_'),
            "grammar/study.pest: keyword {word:?} is not a lower-case word"
        );
    }
    out
}

// ---- the TextMate grammar -------------------------------------------------------------------

/// Every object of the JSON tree, depth first.
fn objects<'a>(v: &'a Value, out: &mut Vec<&'a serde_json::Map<String, Value>>) {
    match v {
        Value::Object(map) => {
            out.push(map);
            map.values().for_each(|v| objects(v, out));
        }
        Value::Array(items) => items.iter().for_each(|v| objects(v, out)),
        _ => {}
    }
}

/// The keyword lists: `(scope, words)` of every pattern whose `name` starts with `keyword` and
/// whose `match` holds letters, which must read `\b(?:word|word|…)\b`. Keyword-scoped patterns
/// without letters are operators (`--`, `->`, `<=`) and are left out.
fn textmate_keyword_lists(tm: &Value) -> Vec<(String, Vec<String>)> {
    let mut all = Vec::new();
    objects(tm, &mut all);
    let mut out = Vec::new();
    for map in all {
        let (Some(Value::String(name)), Some(Value::String(re))) = (map.get("name"), map.get("match")) else {
            continue;
        };
        if !name.starts_with("keyword") {
            continue;
        }
        // Letters outside escapes (`\b`, `\s`) mean words.
        let mut letters = false;
        let mut chars = re.chars();
        while let Some(c) = chars.next() {
            if c == '\\' {
                chars.next();
            } else if c.is_ascii_alphabetic() {
                letters = true;
            }
        }
        if !letters {
            continue;
        }
        let Some(inner) = re.strip_prefix(r"\b(?:").and_then(|r| r.strip_suffix(r")\b")) else {
            panic!("keyword pattern `{name}`: expected `\\b(?:word|…)\\b`, found `{re}`");
        };
        let words: Vec<String> = inner.split('|').map(str::to_string).collect();
        for w in &words {
            assert!(
                !w.is_empty() && w.chars().all(|c| c.is_ascii_lowercase() || c == '_'),
                "keyword pattern `{name}`: `{w}` is not a plain word (in `{re}`)"
            );
        }
        out.push((name.clone(), words));
    }
    out
}

#[test]
fn every_pest_keyword_is_highlighted_and_every_highlighted_keyword_is_a_pest_keyword() {
    let pest = pest_keywords();
    for expected in ["generator", "governor", "study", "case", "cases", "subject_to", "trip"] {
        assert!(pest.contains(expected), "reading grammar/study.pest lost `{expected}`: {pest:?}");
    }
    let lists = textmate_keyword_lists(&textmate());
    assert!(!lists.is_empty(), "editors/study.tmLanguage.json has no keyword list");

    let mut seen: BTreeMap<&str, &str> = BTreeMap::new();
    for (scope, words) in &lists {
        for w in words {
            if let Some(first) = seen.insert(w, scope) {
                panic!("keyword `{w}` is in two keyword lists of editors/study.tmLanguage.json: {first}, {scope}");
            }
        }
    }
    let highlighted: BTreeSet<String> = seen.keys().map(std::string::ToString::to_string).collect();

    let missing: Vec<_> = pest.difference(&highlighted).collect();
    assert!(
        missing.is_empty(),
        "keywords of grammar/study.pest missing from the keyword lists of editors/study.tmLanguage.json \
         (#keyword; and the statement or declaration rules if they take a name): {missing:?}"
    );
    let extra: Vec<_> = highlighted.difference(&pest).collect();
    assert!(
        extra.is_empty(),
        "editors/study.tmLanguage.json highlights words that are not keywords of grammar/study.pest: {extra:?}"
    );
}

#[test]
fn the_units_highlighted_are_the_units_the_language_knows() {
    let tm = textmate();
    let re = tm["repository"]["quantity"]["match"].as_str().expect("#quantity has a match");
    // The unit group: `\s*(%/s|%|pu/s|…)` right after the number.
    let start = re.find(r"\s*(").expect("#quantity: `\\s*(UNIT|…)` after the number") + r"\s*(".len();
    let end = start + re[start..].find(')').expect("#quantity: unit group closed");
    let highlighted: BTreeSet<&str> = re[start..end].split('|').collect();
    let known: BTreeSet<&str> = freqstudy::ir::units::KNOWN_UNITS.iter().copied().collect();
    assert_eq!(highlighted, known, "#quantity units vs src/ir/units.rs KNOWN_UNITS");
    // Longer units first, or `pu` would win over `pu/s`.
    let order: Vec<&str> = re[start..end].split('|').collect();
    for (i, a) in order.iter().enumerate() {
        for b in &order[i + 1..] {
            assert!(!b.starts_with(a), "#quantity: unit `{b}` must come before `{a}`");
        }
    }
}

#[test]
fn the_grammar_is_well_formed() {
    let tm = textmate();
    assert_eq!(tm["scopeName"], "source.study");
    assert_eq!(tm["fileTypes"], serde_json::json!(["study"]));
    let repository = tm["repository"].as_object().expect("a repository");
    assert!(tm["patterns"].as_array().is_some_and(|p| !p.is_empty()), "top-level patterns");

    let mut all = Vec::new();
    objects(&tm, &mut all);
    let mut regexes = 0;
    for map in all {
        if let Some(Value::String(target)) = map.get("include") {
            let known = target == "$self"
                || target == "$base"
                || target.strip_prefix('#').is_some_and(|key| repository.contains_key(key));
            assert!(known, "include `{target}` names no repository entry");
        }
        for key in ["match", "begin", "end"] {
            if let Some(Value::String(re)) = map.get(key) {
                regexes += 1;
                // No `regex` crate among the dependencies, so the regexes are not compiled
                // here; they are Oniguruma, and kept to constructs every TextMate engine has.
                assert!(!re.contains("(?<=") && !re.contains("(?<!"), "lookbehind in `{re}`");
                let (mut depth, mut escaped, mut class) = (0i32, false, false);
                for c in re.chars() {
                    match c {
                        _ if escaped => escaped = false,
                        '\\' => escaped = true,
                        '[' => class = true,
                        ']' => class = false,
                        '(' if !class => depth += 1,
                        ')' if !class => depth -= 1,
                        _ => {}
                    }
                    assert!(depth >= 0, "unbalanced `)` in `{re}`");
                }
                assert_eq!(depth, 0, "unbalanced `(` in `{re}`");
            }
        }
    }
    assert!(regexes > 20, "found only {regexes} regexes");
}

#[test]
fn the_model_names_are_the_registrys() {
    let grammar = textmate();
    let pattern = grammar["repository"]["component"]["match"].as_str().expect("the component rule has a match");
    let start = pattern.find("|(").expect("a group of model names") + 2;
    let end = start + pattern[start..].find(')').expect("the group closes");
    let in_grammar: BTreeSet<&str> = pattern[start..end].split('|').collect();
    let in_registry: BTreeSet<&str> = freqstudy::models::MODELS.iter().map(|m| m.name).collect();
    if std::env::var_os("FREQSTUDY_BLESS").is_some() && in_grammar != in_registry {
        // Regenerate the list in place: the registry's names, in registry order.
        let names: Vec<&str> = freqstudy::models::MODELS.iter().map(|m| m.name).collect();
        let file = read("editors/study.tmLanguage.json");
        let old = format!("|({})\\\\b", &pattern[start..end]);
        let new = format!("|({})\\\\b", names.join("|"));
        assert!(file.contains(&old), "the model group as written in the file: {old}");
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("editors/study.tmLanguage.json");
        std::fs::write(path, file.replace(&old, &new)).expect("editors/study.tmLanguage.json is writable");
        return;
    }
    assert_eq!(
        in_grammar, in_registry,
        "editors/study.tmLanguage.json's model names against src/models/mod.rs (FREQSTUDY_BLESS=1 rewrites them)"
    );
}
