//! The directory of one study, sweep or tune as one transaction (docs/reliability.md,
//! "Nothing lost"). A writer first takes the directory's lock (an advisory lock on the empty
//! file `DIR/.NAME.lock`, which the kernel drops when the process dies, so a killed run never
//! leaves it held), then
//! writes every file into a private staging directory beside it and swaps the staging
//! directory in with one atomic rename. A reader therefore sees the whole earlier run or the
//! whole new one, never a mix; what a killed writer leaves is hidden (`DIR/.NAME.staging-PID`)
//! and removed by the next writer, which holds the lock and so knows nobody else uses it.

use std::fs::{self, File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};

/// Files of the old directory the new one keeps: outputs of other commands about the same
/// study (`eig` writes `eig.csv` into it), and anything no command of freqstudy writes.
fn carried_over(name: &str) -> bool {
    let extension = Path::new(name).extension().and_then(|x| x.to_str());
    let made_by_a_run = matches!(extension, Some("csv" | "svg"))
        || name == super::html::SOURCE_FILE
        || name == "report.html"
        || name == "shard.json";
    let temporary = name.starts_with('.') && name.contains(".tmp-");
    name == "eig.csv" || !(made_by_a_run || temporary)
}

/// Why a directory could not be locked.
#[derive(Debug)]
pub enum LockError {
    /// Another process holds the lock of this directory.
    Busy(PathBuf),
    /// The lock file could not be made.
    Io(io::Error),
}

impl std::fmt::Display for LockError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LockError::Busy(dir) => write!(f, "another freqstudy command is writing `{}`", dir.display()),
            LockError::Io(e) => write!(f, "{e}"),
        }
    }
}

impl From<LockError> for io::Error {
    fn from(e: LockError) -> io::Error {
        match e {
            LockError::Io(e) => e,
            busy @ LockError::Busy(_) => io::Error::other(busy.to_string()),
        }
    }
}

/// The exclusive right to replace `dir/name`, held until dropped.
#[derive(Debug)]
pub struct DirLock {
    dir: PathBuf,
    name: String,
    _file: File,
}

/// Takes the lock of `dir/name` (creating `dir`), without waiting, and removes what an
/// earlier, killed writer left beside it.
pub fn lock(dir: &Path, name: &str) -> Result<DirLock, LockError> {
    fs::create_dir_all(dir).map_err(LockError::Io)?;
    // Empty and never removed: removing a lock file others may have opened would let two
    // writers hold locks on two files of one name; its bytes never change, so a directory of
    // outputs kept under version control sees no churn.
    let path = dir.join(format!(".{name}.lock"));
    let file =
        OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).map_err(LockError::Io)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(fs::TryLockError::WouldBlock) => return Err(LockError::Busy(dir.join(name))),
        Err(fs::TryLockError::Error(e)) => return Err(LockError::Io(e)),
    }
    let lock = DirLock { dir: dir.to_path_buf(), name: name.to_string(), _file: file };
    lock.remove_leftovers().map_err(LockError::Io)?;
    Ok(lock)
}

impl DirLock {
    /// The directory this lock guards.
    pub fn path(&self) -> PathBuf {
        self.dir.join(&self.name)
    }

    /// `DIR/.NAME.staging-PID`: what `write` writes into; it holds `NAME/` as the directory
    /// to be, so writers that make `dir/NAME/...` paths work unchanged.
    fn staging(&self) -> PathBuf {
        self.dir.join(format!(".{}.staging-{}", self.name, std::process::id()))
    }

    /// Staging directories of writers that were killed (any process id: whoever made them
    /// held this lock, which is now ours).
    fn remove_leftovers(&self) -> io::Result<()> {
        let prefix = format!(".{}.staging-", self.name);
        for entry in fs::read_dir(&self.dir)?.flatten() {
            if entry.file_name().to_string_lossy().starts_with(&prefix) {
                remove_dir_all_if_there(&entry.path())?;
            }
        }
        Ok(())
    }

    /// Replaces `dir/name` by what `write` writes. `write` is given a directory `D` and
    /// writes `D/name/...`; once it returns, the files of the old directory that are kept
    /// ([`carried_over`]) are linked into the new one and the new one is swapped in. When
    /// `write` fails, nothing is swapped and the old directory stays as it was.
    pub fn replace<T>(&self, write: impl FnOnce(&Path) -> io::Result<T>) -> io::Result<T> {
        let staging = self.staging();
        remove_dir_all_if_there(&staging)?;
        let new = staging.join(&self.name);
        fs::create_dir_all(&new)?;
        let result = write(&staging).and_then(|value| {
            let old = self.path();
            if old.exists() {
                carry_over(&old, &new)?;
            }
            swap_in(&new, &old)?;
            Ok(value)
        });
        let cleaned = remove_dir_all_if_there(&staging);
        let value = result?;
        cleaned?;
        Ok(value)
    }

    /// [`Self::replace`] for a writer that returns the paths it wrote: they come back as
    /// where the files lie once swapped in.
    pub fn replace_files(&self, write: impl FnOnce(&Path) -> io::Result<Vec<PathBuf>>) -> io::Result<Vec<PathBuf>> {
        let staged = self.replace(write)?;
        Ok(staged.iter().map(|p| self.final_path(p)).collect())
    }

    /// Where a path written under the staging directory lies once swapped in.
    pub fn final_path(&self, staged: &Path) -> PathBuf {
        match staged.strip_prefix(self.staging()) {
            Ok(rel) => self.dir.join(rel),
            Err(_) => staged.to_path_buf(),
        }
    }
}

fn remove_dir_all_if_there(path: &Path) -> io::Result<()> {
    match fs::remove_dir_all(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// Links (or, across devices, copies) into `new` the entries of `old` that the new directory
/// keeps; subdirectories are carried whole, recursively.
fn carry_over(old: &Path, new: &Path) -> io::Result<()> {
    for entry in fs::read_dir(old)?.flatten() {
        let name = entry.file_name();
        let (from, to) = (entry.path(), new.join(&name));
        if to.exists() {
            continue;
        }
        let kind = entry.file_type()?;
        if kind.is_dir() {
            fs::create_dir(&to)?;
            copy_tree(&from, &to)?;
        } else if carried_over(&name.to_string_lossy()) {
            link_or_copy(&from, &to)?;
        }
    }
    Ok(())
}

fn copy_tree(from: &Path, to: &Path) -> io::Result<()> {
    for entry in fs::read_dir(from)?.flatten() {
        let target = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            fs::create_dir(&target)?;
            copy_tree(&entry.path(), &target)?;
        } else {
            link_or_copy(&entry.path(), &target)?;
        }
    }
    Ok(())
}

fn link_or_copy(from: &Path, to: &Path) -> io::Result<()> {
    if fs::symlink_metadata(from)?.file_type().is_symlink() {
        return copy_link(from, to);
    }
    fs::hard_link(from, to).or_else(|_| fs::copy(from, to).map(|_| ()))
}

#[cfg(unix)]
fn copy_link(from: &Path, to: &Path) -> io::Result<()> {
    std::os::unix::fs::symlink(fs::read_link(from)?, to)
}

#[cfg(not(unix))]
fn copy_link(from: &Path, to: &Path) -> io::Result<()> {
    fs::copy(from, to).map(|_| ())
}

/// Puts the directory `new` at `target`: one atomic exchange where the system has it (the
/// old directory then lies at `new`, inside the staging directory, and goes with it), else
/// the old one moved aside first. `target` must be a directory or absent.
fn swap_in(new: &Path, target: &Path) -> io::Result<()> {
    match fs::symlink_metadata(target) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return fs::rename(new, target),
        Err(e) => return Err(e),
        Ok(m) if !m.is_dir() => {
            return Err(io::Error::other(format!(
                "`{}` exists and is not a directory; move it away or write elsewhere with -o",
                target.display()
            )));
        }
        Ok(_) => {}
    }
    if exchange(new, target).is_ok() {
        return Ok(());
    }
    let aside = new.with_extension("old");
    fs::rename(target, &aside)?;
    fs::rename(new, target)
}

#[cfg(any(target_os = "linux", target_os = "android"))]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use rustix::fs::{CWD, RenameFlags, renameat_with};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).map_err(io::Error::from)
}

#[cfg(not(any(target_os = "linux", target_os = "android")))]
fn exchange(_: &Path, _: &Path) -> io::Result<()> {
    Err(io::Error::from(io::ErrorKind::Unsupported))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn a_replacement_keeps_only_the_new_run_and_the_files_of_other_commands() {
        let tmp = tempfile::tempdir().unwrap();
        let old = tmp.path().join("s");
        fs::create_dir_all(old.join("notes")).unwrap();
        for f in ["a.csv", "b.csv", "summary.csv", "eig.csv", "plot.svg", "README", ".a.csv.tmp-12"] {
            fs::write(old.join(f), "old").unwrap();
        }
        fs::write(old.join("notes/n.txt"), "mine").unwrap();
        let lock = lock(tmp.path(), "s").unwrap();
        let written = lock
            .replace(|d| {
                fs::write(d.join("s/a.csv"), "new")?;
                fs::write(d.join("s/summary.csv"), "new")?;
                Ok(d.join("s/a.csv"))
            })
            .unwrap();
        assert_eq!(lock.final_path(&written), old.join("a.csv"));
        assert_eq!(files(&old), ["README", "a.csv", "eig.csv", "notes", "summary.csv"]);
        assert_eq!(fs::read_to_string(old.join("a.csv")).unwrap(), "new");
        assert_eq!(fs::read_to_string(old.join("eig.csv")).unwrap(), "old");
        assert_eq!(fs::read_to_string(old.join("notes/n.txt")).unwrap(), "mine");
        assert_eq!(files(tmp.path()), [".s.lock", "s"], "no staging directory left");
    }

    #[test]
    fn a_failed_write_leaves_the_old_directory_as_it_was() {
        let tmp = tempfile::tempdir().unwrap();
        let old = tmp.path().join("s");
        fs::create_dir_all(&old).unwrap();
        fs::write(old.join("a.csv"), "old").unwrap();
        let lock = lock(tmp.path(), "s").unwrap();
        let r: io::Result<()> = lock.replace(|d| {
            fs::write(d.join("s/a.csv"), "new")?;
            Err(io::Error::other("disk full"))
        });
        assert!(r.is_err());
        assert_eq!(fs::read_to_string(old.join("a.csv")).unwrap(), "old");
        assert_eq!(files(tmp.path()), [".s.lock", "s"]);
    }

    #[test]
    fn a_second_writer_is_refused_while_the_first_holds_the_lock_and_a_killed_writers_staging_goes() {
        let tmp = tempfile::tempdir().unwrap();
        fs::create_dir_all(tmp.path().join(".s.staging-999999/s")).unwrap();
        let first = lock(tmp.path(), "s").unwrap();
        assert!(!tmp.path().join(".s.staging-999999").exists(), "a killed writer's staging is removed");
        match lock(tmp.path(), "s") {
            Err(LockError::Busy(dir)) => assert_eq!(dir, tmp.path().join("s")),
            other => panic!("expected a busy lock, got {other:?}"),
        }
        assert!(lock(tmp.path(), "t").is_ok(), "another study's directory is not locked");
        drop(first);
        assert!(lock(tmp.path(), "s").is_ok());
    }

    #[test]
    fn a_file_in_the_place_of_the_directory_is_not_replaced() {
        let tmp = tempfile::tempdir().unwrap();
        fs::write(tmp.path().join("s"), "a file").unwrap();
        let lock = lock(tmp.path(), "s").unwrap();
        assert!(lock.replace(|_| Ok(())).is_err());
        assert_eq!(fs::read_to_string(tmp.path().join("s")).unwrap(), "a file");
    }
}
