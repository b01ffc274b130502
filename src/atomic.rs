//! Atomic output: a set of files written so that each is either complete or absent, whatever
//! happens during the write (a full disk, a kill).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A temporary name unique to this process and call: `.NAME.PID.COUNTER.tmp` in `dir`.
pub(crate) fn temp_name(dir: &Path, name: &str) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// Write every `(name, content)` into `dir` so that a reader (or a kill at any moment) sees each
/// file either complete or absent: all contents go to unique temporary files, each fsynced,
/// and only then are they renamed into place (and the directory synced). On an error every
/// temporary file is removed and no file of the set has been replaced.
pub fn write_set_atomic(dir: &Path, files: &[(&str, &[u8])]) -> std::io::Result<Vec<PathBuf>> {
    let mut temps: Vec<PathBuf> = Vec::new();
    let written = (|| {
        for (name, content) in files {
            let tmp = temp_name(dir, name);
            temps.push(tmp.clone());
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp)?;
            f.write_all(content)?;
            f.sync_all()?;
        }
        Ok::<(), std::io::Error>(())
    })();
    if let Err(e) = written {
        for t in &temps {
            let _ = std::fs::remove_file(t);
        }
        return Err(e);
    }
    let mut out = Vec::new();
    for ((name, _), tmp) in files.iter().zip(&temps) {
        let dst = dir.join(name);
        if let Err(e) = std::fs::rename(tmp, &dst) {
            for t in &temps {
                let _ = std::fs::remove_file(t);
            }
            return Err(e);
        }
        out.push(dst);
    }
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(out)
}

/// An output directory replaced as one set: everything a run writes goes into a staging
/// directory beside `dir` ([`OutputSet::path`]), which [`OutputSet::commit`] swaps with `dir`
/// in one `renameat2(RENAME_EXCHANGE)` (Linux). A kill at any moment leaves `dir` holding the
/// complete previous set or the complete new one, never a mixture or a part.
///
/// Files in `dir` that the run does not write (`claims.toml` beside `REPORT.md`, say) are kept:
/// the staging directory starts as a hard-link copy of `dir`, entries created in `dir` during
/// the run are linked in before the swap, and any entry that changed in the instant between
/// that and the swap is moved back after it. The previous set is then removed.
///
/// Where the swap is not possible (not Linux, a file system without `RENAME_EXCHANGE`, `dir` the
/// working directory or one of its ancestors, or a special file in `dir`), the commit falls back
/// to renaming the files one by one: each is still complete or absent, but a kill during that
/// loop can leave a mixture of two sets.
pub struct OutputSet {
    /// The target as the caller named it (relative paths stay relative in reports).
    given: PathBuf,
    dir: PathBuf,
    stage: PathBuf,
    done: bool,
}

/// Marker in the staging directory names: `.NAME.qsr-staging.PID.N`.
const STAGING_TAG: &str = ".qsr-staging.";

impl OutputSet {
    /// Prepare the set for `dir` (created later, by the commit, if it does not exist). Staging
    /// directories left by killed runs (their process gone) are removed.
    pub fn begin(given: &Path) -> std::io::Result<Self> {
        let dir = absolute(given)?;
        let (parent, name) = split(&dir)?;
        std::fs::create_dir_all(&parent)?;
        remove_stale_stagings(&parent, &name);
        let stage = temp_name(
            &parent,
            &format!("{name}{}", STAGING_TAG.trim_end_matches('.')),
        );
        std::fs::create_dir(&stage)?;
        let set = OutputSet {
            given: given.to_path_buf(),
            dir,
            stage,
            done: false,
        };
        if set.dir.is_dir() {
            link_tree(&set.dir, &set.stage)?;
        }
        Ok(set)
    }

    /// Where the run writes its files (a directory beside the target, on the same file system).
    pub fn path(&self) -> &Path {
        &self.stage
    }

    /// Where a file written at `staged` (inside [`OutputSet::path`]) is after the commit; other
    /// paths are returned unchanged.
    pub fn final_path(&self, staged: &Path) -> PathBuf {
        match staged.strip_prefix(&self.stage) {
            Ok(rel) => self.given.join(rel),
            Err(_) => staged.to_path_buf(),
        }
    }

    /// Make the staged files the content of the target directory, atomically where possible.
    pub fn commit(mut self) -> std::io::Result<()> {
        sync_tree(&self.stage)?;
        let (parent, _) = split(&self.dir)?;
        if !self.dir.exists() {
            std::fs::rename(&self.stage, &self.dir)?;
        } else if self.exchange_possible() && link_new_entries(&self.dir, &self.stage).is_ok() {
            if let Ok(m) = std::fs::metadata(&self.dir) {
                let _ = std::fs::set_permissions(&self.stage, m.permissions());
            }
            if exchange(&self.stage, &self.dir).is_ok() {
                // `stage` now holds the previous set.
                restore_changed(&self.stage, &self.dir);
                let _ = std::fs::remove_dir_all(&self.stage);
            } else {
                move_files(&self.stage, &self.dir)?;
            }
        } else {
            move_files(&self.stage, &self.dir)?;
        }
        self.done = true;
        if let Ok(d) = std::fs::File::open(&parent) {
            let _ = d.sync_all();
        }
        Ok(())
    }

    /// Not the working directory or an ancestor of it (the swap would leave the shell of the
    /// user in the removed previous set), and no special file inside.
    fn exchange_possible(&self) -> bool {
        let cwd = std::env::current_dir().and_then(|c| c.canonicalize());
        let canon = self.dir.canonicalize();
        match (cwd, canon) {
            (Ok(c), Ok(d)) => !c.starts_with(&d) && cfg!(target_os = "linux"),
            _ => false,
        }
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.stage);
        }
    }
}

fn absolute(dir: &Path) -> std::io::Result<PathBuf> {
    if dir.is_absolute() {
        Ok(dir.to_path_buf())
    } else {
        Ok(std::env::current_dir()?.join(dir))
    }
}

/// Parent and last component of a directory path (`.` and `..` resolved first).
fn split(dir: &Path) -> std::io::Result<(PathBuf, String)> {
    let invalid = || std::io::Error::new(std::io::ErrorKind::InvalidInput, "no directory name");
    let mut clean = PathBuf::new();
    for c in dir.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                clean.pop();
            }
            other => clean.push(other),
        }
    }
    let name = clean
        .file_name()
        .ok_or_else(invalid)?
        .to_string_lossy()
        .into_owned();
    let parent = clean.parent().ok_or_else(invalid)?.to_path_buf();
    Ok((parent, name))
}

/// Remove `.NAME.qsr-staging.PID.N.tmp` directories whose process no longer exists.
fn remove_stale_stagings(parent: &Path, name: &str) {
    let prefix = format!(".{name}{STAGING_TAG}");
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = file.strip_prefix(&prefix) else {
            continue;
        };
        let pid = rest.split('.').next().and_then(|p| p.parse::<u32>().ok());
        let alive = pid.is_some_and(|p| Path::new(&format!("/proc/{p}")).exists());
        if cfg!(target_os = "linux") && !alive {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// Recreate the tree `from` under `to` with hard links to its files (symlinks copied); a
/// special file (socket, FIFO, device) is an error.
fn link_tree(from: &Path, to: &Path) -> std::io::Result<()> {
    for e in std::fs::read_dir(from)? {
        let e = e?;
        let (src, dst) = (e.path(), to.join(e.file_name()));
        link_entry(&src, &dst)?;
    }
    Ok(())
}

fn link_entry(src: &Path, dst: &Path) -> std::io::Result<()> {
    let ty = std::fs::symlink_metadata(src)?.file_type();
    if ty.is_dir() {
        std::fs::create_dir(dst)?;
        link_tree(src, dst)
    } else if ty.is_symlink() {
        copy_symlink(src, dst)
    } else if ty.is_file() {
        std::fs::hard_link(src, dst)
    } else {
        Err(std::io::Error::other(format!(
            "{} is not a regular file, directory or symbolic link",
            src.display()
        )))
    }
}

#[cfg(unix)]
fn copy_symlink(src: &Path, dst: &Path) -> std::io::Result<()> {
    std::os::unix::fs::symlink(std::fs::read_link(src)?, dst)
}

#[cfg(not(unix))]
fn copy_symlink(src: &Path, _dst: &Path) -> std::io::Result<()> {
    Err(std::io::Error::other(format!(
        "symbolic link {}",
        src.display()
    )))
}

/// Entries of `dir` missing from `stage` (created during the run), linked in, recursively.
fn link_new_entries(dir: &Path, stage: &Path) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let (src, dst) = (e.path(), stage.join(e.file_name()));
        match std::fs::symlink_metadata(&dst) {
            Err(_) => link_entry(&src, &dst)?,
            Ok(m) if m.is_dir() && src.is_dir() => link_new_entries(&src, &dst)?,
            Ok(_) => {}
        }
    }
    Ok(())
}

/// After the swap: entries of the previous set (`old`) that are not in `dir`, or are another
/// file there, were created or replaced in the instant before the swap: move them back.
fn restore_changed(old: &Path, dir: &Path) {
    let Ok(entries) = std::fs::read_dir(old) else {
        return;
    };
    for e in entries.flatten() {
        let (src, dst) = (e.path(), dir.join(e.file_name()));
        let (Ok(ms), md) = (
            std::fs::symlink_metadata(&src),
            std::fs::symlink_metadata(&dst),
        ) else {
            continue;
        };
        match md {
            Err(_) => {
                let _ = std::fs::rename(&src, &dst);
            }
            Ok(md) if ms.is_dir() && md.is_dir() => restore_changed(&src, &dst),
            Ok(_) => {}
        }
    }
}

/// fsync every file and directory of the tree.
fn sync_tree(dir: &Path) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let ty = e.file_type()?;
        if ty.is_dir() {
            sync_tree(&e.path())?;
        } else if ty.is_file() {
            std::fs::File::open(e.path())?.sync_all()?;
        }
    }
    std::fs::File::open(dir)?.sync_all()
}

/// The fallback commit: every staged file renamed into `dir` (directories created), then the
/// staging directory removed.
fn move_files(stage: &Path, dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for e in std::fs::read_dir(stage)? {
        let e = e?;
        let (src, dst) = (e.path(), dir.join(e.file_name()));
        if e.file_type()?.is_dir() {
            move_files(&src, &dst)?;
        } else if !same_file(&src, &dst) {
            std::fs::rename(&src, &dst)?;
        }
    }
    let _ = std::fs::remove_dir_all(stage);
    Ok(())
}

#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::symlink_metadata(a), std::fs::symlink_metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_a: &Path, _b: &Path) -> bool {
    false
}

/// Swap two directories atomically (`renameat2` with `RENAME_EXCHANGE`).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let ca = CString::new(a.as_os_str().as_bytes())?;
    let cb = CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both paths are NUL-terminated C strings that live across the call; AT_FDCWD with
    // absolute paths; the call only reads them.
    let r = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<()> {
    Err(std::io::Error::other("RENAME_EXCHANGE is Linux only"))
}
