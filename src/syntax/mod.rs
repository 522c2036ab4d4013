//! Syntax: `.study` text to AST, and the loader that follows `use` includes.
//!
//! [`parse`] is the parser's only public surface; pest stays inside `parser.rs`, so the parser
//! can be replaced without touching later stages. [`load`] reads a file and everything it
//! `use`s (paths relative to the using file), each file once, refusing cycles.

pub mod ast;
pub mod format;
mod parser;

use crate::diagnostic::Diag;
use crate::limits::{Limits, ReadError, read_file};
use crate::source::{FileId, SourceFile, SourceMap, Span};
use std::path::{Path, PathBuf};

pub use parser::{keywords, parse};

/// A root file and its includes, parsed, in load order (includes before the file using them).
#[derive(Debug, Clone)]
pub struct Module {
    /// Parsed files.
    pub files: Vec<(FileId, ast::File)>,
    /// The file named on the command line.
    pub root: FileId,
}

/// Reads and parses `path` and all its includes.
pub fn load(path: &Path, sources: &mut SourceMap) -> Result<Module, Vec<Diag>> {
    load_within(path, sources, &Limits::default())
}

/// [`load`], refusing files larger than `limits` allow.
pub fn load_within(path: &Path, sources: &mut SourceMap, limits: &Limits) -> Result<Module, Vec<Diag>> {
    let mut loader = Loader::new(sources, &Disk, *limits);
    // Includes resolve from where the file is (a link on the command line is followed).
    let file = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    loader.tree = Some(Tree::of(file.parent().unwrap_or(Path::new(""))));
    let root = loader.load_root(path);
    loader.finish(root)
}

/// Parses text that is not on disk (tests, documentation examples). Includes resolve relative
/// to `dir`.
pub fn load_str(name: &str, text: &str, dir: &Path, sources: &mut SourceMap) -> Result<Module, Vec<Diag>> {
    let mut loader = Loader::new(sources, &Disk, Limits::default());
    loader.tree = Some(Tree::of(dir));
    let id = loader.sources.add(name, dir.join(name), text);
    loader.parse_file(id);
    loader.finish(Some(id))
}

/// Loads again the files of an earlier load, from their copies instead of the disk (`merge`
/// re-reads the study its shards ran): `files[0]` is the root, and an include resolves to the
/// copy whose path is the using file's directory joined with the written path (`.` and `..`
/// resolved). The files, their names and their order come out as the first load made them.
pub fn load_copies(files: &[SourceFile], sources: &mut SourceMap) -> Result<Module, Vec<Diag>> {
    let copies = Copies(files);
    // The copies were read under the first load's rule: no tree to keep them in.
    let mut loader = Loader::new(sources, &copies, Limits::large().anywhere());
    let root = files.first().map(|f| {
        let id = loader.sources.add(f.name.clone(), &f.path, f.text.clone());
        loader.stack.push((f.path.clone(), None));
        loader.parse_file(id);
        loader.stack.pop();
        id
    });
    loader.finish(root)
}

/// How many files deep a chain of `use` may go below the file on the command line: far more
/// than any layout needs, and the loader's recursion stays shallow.
pub const MAX_INCLUDE_DEPTH: usize = 100;

/// Where the loader finds the files a `use` names.
trait Files {
    /// The path an include is known by (canonical on disk), or why it cannot be found.
    fn resolve(&self, written: &Path) -> Option<PathBuf>;
    /// The text of a resolved path.
    fn read(&self, path: &Path, limits: &Limits) -> Result<String, ReadError>;
}

/// The file system.
struct Disk;

impl Files for Disk {
    fn resolve(&self, written: &Path) -> Option<PathBuf> {
        written.canonicalize().ok()
    }

    fn read(&self, path: &Path, limits: &Limits) -> Result<String, ReadError> {
        read_text(path, limits)
    }
}

/// Copies of files loaded before.
struct Copies<'a>(&'a [SourceFile]);

impl Files for Copies<'_> {
    fn resolve(&self, written: &Path) -> Option<PathBuf> {
        let p = normalized(written);
        self.0.iter().any(|f| f.path == p).then_some(p)
    }

    fn read(&self, path: &Path, _: &Limits) -> Result<String, ReadError> {
        let f = self.0.iter().find(|f| f.path == path).ok_or_else(|| ReadError::Io("not among the copies".into()))?;
        Ok(f.text.to_string())
    }
}

/// `.` and `..` of a path resolved without the file system.
fn normalized(p: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// The directory tree a `use` may reach: the directory of the file on the command line and
/// below (docs/language.md, "Files: `use`"), as written (made absolute, `.` and `..` resolved)
/// and as the file system resolves it (links followed).
struct Tree {
    written: PathBuf,
    resolved: Option<PathBuf>,
}

impl Tree {
    fn of(dir: &Path) -> Self {
        let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
        let written = normalized(&std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf()));
        Tree { written, resolved: dir.canonicalize().ok() }
    }

    /// Whether `path` lies in the tree: by its written form (before the file system is asked
    /// anything about it), or once resolved.
    fn holds_written(&self, path: &Path) -> bool {
        let p = normalized(&std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()));
        p.starts_with(&self.written) || self.resolved.as_ref().is_some_and(|r| p.starts_with(r))
    }

    fn holds_resolved(&self, canonical: &Path) -> bool {
        self.resolved.as_ref().is_some_and(|r| canonical.starts_with(r)) || canonical.starts_with(&self.written)
    }

    fn shown(&self) -> String {
        self.resolved.as_ref().unwrap_or(&self.written).display().to_string()
    }
}

struct Loader<'a> {
    sources: &'a mut SourceMap,
    from: &'a dyn Files,
    /// Where includes may come from; `None` reads anywhere (copies of an earlier load).
    tree: Option<Tree>,
    files: Vec<(FileId, ast::File)>,
    /// Files being loaded, outermost first, with the `use` span that brought each in.
    stack: Vec<(PathBuf, Option<Span>)>,
    diags: Vec<Diag>,
    limits: Limits,
}

impl<'a> Loader<'a> {
    fn new(sources: &'a mut SourceMap, from: &'a dyn Files, limits: Limits) -> Self {
        Loader { sources, from, tree: None, files: Vec::new(), stack: Vec::new(), diags: Vec::new(), limits }
    }

    fn finish(self, root: Option<FileId>) -> Result<Module, Vec<Diag>> {
        match root {
            Some(root) if self.diags.is_empty() => Ok(Module { files: self.files, root }),
            _ => Err(self.diags),
        }
    }

    fn load_root(&mut self, path: &Path) -> Option<FileId> {
        let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        let text = match read_text(path, &self.limits) {
            Ok(t) => t,
            Err(ReadError::TooLarge(d)) => {
                self.diags.push(*d);
                return None;
            }
            Err(ReadError::Io(why)) => {
                self.diags.push(
                    Diag::error("freqstudy::file_unreadable", format!("cannot read `{}`: {why}", path.display()))
                        .help("check the path; study files are plain UTF-8 text"),
                );
                return None;
            }
        };
        let id = self.sources.add(path.display().to_string(), &canonical, text);
        self.stack.push((canonical, None));
        self.parse_file(id);
        self.stack.pop();
        Some(id)
    }

    fn parse_file(&mut self, id: FileId) {
        let text = self.sources.file(id).text.clone();
        let file = match parse(id, &text) {
            Ok(f) => f,
            Err(d) => {
                self.diags.push(d);
                return;
            }
        };
        let dir = self.sources.file(id).path.parent().map(Path::to_path_buf).unwrap_or_default();
        // Names shown in diagnostics stay relative to what the user typed.
        let shown_dir = Path::new(&self.sources.file(id).name).parent().map(Path::to_path_buf).unwrap_or_default();
        for item in &file.items {
            if let ast::Item::Use(u) = item {
                self.include(&dir, &shown_dir, u);
            }
        }
        self.files.push((id, file));
    }

    fn include(&mut self, dir: &Path, shown_dir: &Path, u: &ast::Use) {
        let written = dir.join(&u.path.node);
        // Outside the tree, nothing is asked of the file system and nothing is read.
        if self.outside(&written, None, u) {
            return;
        }
        let Some(canonical) = self.from.resolve(&written) else {
            self.diags.push(
                Diag::error("freqstudy::include_missing", format!("included file `{}` not found", u.path.node))
                    .label(u.path.span, format!("looked for {}", shown_dir.join(&u.path.node).display()))
                    .help("paths in `use` are relative to the file that contains the `use`"),
            );
            return;
        };
        if let Some(pos) = self.stack.iter().position(|(p, _)| *p == canonical) {
            let chain: Vec<String> = self.stack[pos..]
                .iter()
                .map(|(p, _)| file_name(p))
                .chain(std::iter::once(file_name(&canonical)))
                .collect();
            self.diags.push(
                Diag::error("freqstudy::include_cycle", "include cycle")
                    .label(u.span, format!("this `use` closes the cycle {}", chain.join(" → ")))
                    .help("a file may not include itself, directly or through others; move the shared part into a third file"),
            );
            return;
        }
        if self.outside(&written, Some(&canonical), u) {
            return; // a link out of the tree
        }
        if self.sources.find(&canonical).is_some() {
            return; // already loaded through another path: included once
        }
        if self.stack.len() > MAX_INCLUDE_DEPTH {
            self.diags.push(
                Diag::error("freqstudy::include_too_deep", format!("includes nested more than {MAX_INCLUDE_DEPTH} deep"))
                    .label(u.span, format!("this `use` goes {} files below the file on the command line", self.stack.len()))
                    .help(format!(
                        "a chain of `use` from the file on the command line may be {MAX_INCLUDE_DEPTH} files deep; include the shared files from one file side by side instead of each from the one before"
                    )),
            );
            return;
        }
        let text = match self.from.read(&canonical, &self.limits) {
            Ok(t) => t,
            Err(ReadError::TooLarge(d)) => {
                self.diags.push((*d).label(u.path.span, "included here"));
                return;
            }
            Err(ReadError::Io(why)) => {
                self.diags.push(
                    Diag::error("freqstudy::include_missing", format!("cannot read included file `{}`", u.path.node))
                        .label(u.path.span, why)
                        .help("check the path and that the file is UTF-8 text"),
                );
                return;
            }
        };
        let shown = shown_dir.join(&u.path.node).display().to_string();
        let id = self.sources.add(shown, &canonical, text);
        self.stack.push((canonical, Some(u.span)));
        self.parse_file(id);
        self.stack.pop();
    }
}

impl Loader<'_> {
    /// True, with the error reported, when an include lies outside the tree a `use` may reach
    /// (by its written path, or by `canonical` once links are followed) and `--allow-outside`
    /// was not given. The message names the path as written, never anything the file holds.
    fn outside(&mut self, written: &Path, canonical: Option<&Path>, u: &ast::Use) -> bool {
        let Some(tree) = self.tree.as_ref().filter(|_| !self.limits.allow_outside) else { return false };
        let inside = match canonical {
            None => tree.holds_written(written),
            Some(c) => tree.holds_resolved(c),
        };
        if inside {
            return false;
        }
        let how = if canonical.is_some() { "it leads there through a link" } else { "it names a path there" };
        self.diags.push(
            Diag::error(
                "freqstudy::include_outside",
                format!("included file `{}` is outside the study's directory", u.path.node),
            )
            .label(u.path.span, format!("outside {}: {how}", tree.shown()))
            .help("a `use` reads files in the directory of the file on the command line and below; move the file there, or pass `--allow-outside` to include files from anywhere"),
        );
        true
    }
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
}

fn read_text(path: &Path, limits: &Limits) -> Result<String, ReadError> {
    let bytes = read_file(path, limits)?;
    let text = String::from_utf8(bytes).map_err(|_| ReadError::Io("the file is not UTF-8 text".into()))?;
    // A byte-order mark (some Windows editors write one) is no part of the text.
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of `n` files, each using the next; the path of the first.
    fn chain(dir: &Path, n: usize) -> PathBuf {
        for i in 0..n {
            let text =
                if i + 1 < n { format!("use \"f{}.study\"\n", i + 1) } else { "generator G { rating 1 MVA }\n".into() };
            std::fs::write(dir.join(format!("f{i}.study")), text).expect("write");
        }
        dir.join("f0.study")
    }

    #[test]
    fn includes_nested_past_the_limit_are_refused_by_their_depth() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut sources = SourceMap::new();
        // 10 000 deep, as found: refused at the limit, with a message that says so.
        let diags = load(&chain(dir.path(), 10_000), &mut sources).expect_err("too deep");
        assert_eq!(diags.len(), 1, "{diags:?}");
        assert_eq!(diags[0].code, "freqstudy::include_too_deep");
        assert_eq!(diags[0].message, format!("includes nested more than {MAX_INCLUDE_DEPTH} deep"));
        assert!(sources.len() <= MAX_INCLUDE_DEPTH + 1, "files past the limit were read");
        // Exactly at the limit, a chain loads.
        let at_limit = tempfile::tempdir().expect("tempdir");
        assert!(load(&chain(at_limit.path(), MAX_INCLUDE_DEPTH + 1), &mut SourceMap::new()).is_ok());
    }
}
