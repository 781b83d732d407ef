//! Atomic outputs and checks before work.
//!
//! Every file hillbatch writes (run results, chain results, Monte Carlo
//! statistics and states, plots, merges) goes through [`AtomicFile`]: the
//! bytes are written to a temporary name in the destination's directory
//! (`.<stem>.part-<pid>-<k>.<ext>`, hidden, same extension so format-picking
//! encoders still work), flushed and `fsync`ed, then renamed over the
//! destination. A run that is interrupted or killed leaves the old file or
//! none, never a partial file under the destination's name. Temporary files
//! of a process are registered, so a Ctrl-C handler can remove them
//! ([`remove_partial_files`]); an error or a panic removes them on drop.
//!
//! [`check_writable_file`] and [`check_writable_dir`] create the output's
//! directory and try a temporary file there before any simulation, so a bad
//! `--out` fails in milliseconds, not after the run.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

/// Temporary files of this process not yet renamed or removed.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Set (under `LIVE`'s lock) by [`remove_partial_files`]: the process is
/// exiting and makes no new temporary file.
static CLOSING: AtomicBool = AtomicBool::new(false);
static COUNTER: AtomicU64 = AtomicU64::new(0);

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

/// The temporary name used for `dest`: same directory, hidden, same extension.
fn temp_name(dest: &Path) -> PathBuf {
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    let stem = dest
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("output");
    let name = match dest.extension().and_then(|e| e.to_str()) {
        Some(ext) => format!(".{stem}.part-{}-{k}.{ext}", std::process::id()),
        None => format!(".{stem}.part-{}-{k}", std::process::id()),
    };
    dest.with_file_name(name)
}

/// Removes the temporaries of `dest` that a process no longer alive left
/// (a SIGKILL, a power cut: no handler ran): `.<stem>.part-<pid>-<k>[.ext]`
/// beside `dest` whose `<pid>` has no `/proc/<pid>` (Linux; elsewhere
/// nothing is removed). A live process's temporaries are never touched.
fn sweep_stale(dest: &Path) {
    if !cfg!(target_os = "linux") {
        return;
    }
    let Some(stem) = dest.file_stem().and_then(|s| s.to_str()) else {
        return;
    };
    let dir = match dest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let prefix = format!(".{stem}.part-");
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let me = std::process::id();
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != me && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

fn unregister(p: &Path) {
    if let Ok(mut v) = LIVE.lock() {
        v.retain(|x| x != p);
    }
}

/// Removes every temporary file this process has open (for a Ctrl-C
/// handler that then exits); returns how many were removed. From then on
/// [`AtomicFile::create`] fails, so that no writer on another thread leaves
/// a temporary file made after this call.
pub fn remove_partial_files() -> usize {
    let v = {
        let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
        CLOSING.store(true, Ordering::SeqCst);
        std::mem::take(&mut *live)
    };
    v.iter().filter(|p| std::fs::remove_file(p).is_ok()).count()
}

/// A file written under a temporary name and renamed onto its destination
/// by [`AtomicFile::commit`]; dropped without commit, it is removed.
#[derive(Debug)]
pub struct AtomicFile {
    dest: PathBuf,
    tmp: PathBuf,
    file: Option<File>,
    done: bool,
}

impl AtomicFile {
    /// Creates the temporary file for `dest` (its directory must exist).
    pub fn create(dest: impl AsRef<Path>) -> Result<AtomicFile> {
        let dest = dest.as_ref().to_path_buf();
        if dest.is_dir() {
            return Err(Error::setting(
                "--out",
                format!("`{}` is a directory, not a file name", dest.display()),
            ));
        }
        sweep_stale(&dest);
        let tmp = temp_name(&dest);
        // made and registered under the lock: remove_partial_files sees
        // every temporary file there is, and none is made after it
        let file = {
            let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
            if CLOSING.load(Ordering::SeqCst) {
                return Err(io_err(&dest)(std::io::Error::new(
                    std::io::ErrorKind::Interrupted,
                    "interrupted: no new output files",
                )));
            }
            let file = File::create(&tmp).map_err(io_err(&dest))?;
            live.push(tmp.clone());
            file
        };
        Ok(AtomicFile {
            dest,
            tmp,
            file: Some(file),
            done: false,
        })
    }
    /// The destination.
    pub fn dest(&self) -> &Path {
        &self.dest
    }
    /// The temporary file's path (for encoders that open a path themselves).
    pub fn tmp_path(&self) -> &Path {
        &self.tmp
    }
    /// A buffered writer on the temporary file (a second handle to it).
    pub fn writer(&self) -> Result<BufWriter<File>> {
        let f = match &self.file {
            Some(f) => f.try_clone().map_err(io_err(&self.dest))?,
            None => File::create(&self.tmp).map_err(io_err(&self.dest))?,
        };
        Ok(BufWriter::new(f))
    }
    /// Flushes the data to disk and renames the file onto its destination.
    pub fn commit(mut self) -> Result<PathBuf> {
        test_hold_before_commit(&self.tmp);
        let e = io_err(&self.dest);
        // re-open: an encoder may have replaced the file at tmp_path
        drop(self.file.take());
        let f = File::options().write(true).open(&self.tmp).map_err(&e)?;
        f.sync_all().map_err(&e)?;
        drop(f);
        std::fs::rename(&self.tmp, &self.dest).map_err(&e)?;
        self.done = true;
        unregister(&self.tmp);
        if let Some(dir) = self.dest.parent() {
            let dir = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            };
            // make the rename itself durable (best effort: not on every fs)
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(self.dest.clone())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.done {
            drop(self.file.take());
            let _ = std::fs::remove_file(&self.tmp);
            unregister(&self.tmp);
        }
    }
}

/// Writes `dest` atomically with `f` writing into a buffered writer.
pub fn write_with(
    dest: &Path,
    f: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<PathBuf> {
    let af = AtomicFile::create(dest)?;
    let mut w = af.writer()?;
    f(&mut w).and_then(|()| w.flush()).map_err(io_err(dest))?;
    drop(w);
    af.commit()
}

/// Writes `bytes` to `dest` atomically.
pub fn write_bytes(dest: &Path, bytes: &[u8]) -> Result<PathBuf> {
    write_with(dest, |w| w.write_all(bytes))
}

/// Creates `dir` (and its parents) and checks that a file can be written in
/// it, before any work; the error names `field` (e.g. `--out`).
pub fn check_writable_dir(field: &str, dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::setting(
            field,
            format!(
                "`{}` exists and is not a directory (give a directory for the outputs)",
                dir.display()
            ),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        Error::setting(
            field,
            format!("cannot create the directory `{}`: {e}", dir.display()),
        )
    })?;
    let probe = temp_name(&dir.join("write-test"));
    match File::create(&probe) {
        Ok(f) => {
            drop(f);
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(Error::setting(
            field,
            format!("cannot write in `{}`: {e}", dir.display()),
        )),
    }
}

/// Checks before any work that the file `path` can be written: creates its
/// directory, refuses a directory in its place, and tries a temporary file
/// next to it; the error names `field`.
pub fn check_writable_file(field: &str, path: &Path) -> Result<()> {
    if path.as_os_str().is_empty() || path.file_name().is_none() {
        return Err(Error::setting(field, "give a file name"));
    }
    if path.is_dir() {
        return Err(Error::setting(
            field,
            format!("`{}` is a directory, not a file name", path.display()),
        ));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    check_writable_dir(field, dir)
}

/// Name of the lock file [`lock_dir`] keeps in an output directory.
pub const LOCK_FILE: &str = ".hillbatch.lock";

/// An exclusive lock on an output directory, held until dropped (and
/// released by the kernel if the process dies): two studies writing one
/// `--out` at once cannot mix their files. The lock file stays (removing it
/// would let a third process lock a new file while a second holds the old).
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    /// The lock file.
    pub path: PathBuf,
}

/// Locks `dir` (created if missing) for this process, or fails at once,
/// naming `field`, the lock file and the process that holds it.
pub fn lock_dir(field: &str, dir: &Path) -> Result<DirLock> {
    check_writable_dir(field, dir)?;
    let path = dir.join(LOCK_FILE);
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| {
            Error::setting(
                field,
                format!("cannot open the lock file `{}`: {e}", path.display()),
            )
        })?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let holder = std::fs::read_to_string(&path).unwrap_or_default();
            let holder = holder.trim();
            return Err(Error::setting(
                field,
                format!(
                    "`{}` is in use by another study (its lock `{}` is held{}): wait for it to finish, or give another --out",
                    dir.display(),
                    path.display(),
                    if holder.is_empty() {
                        String::new()
                    } else {
                        format!(" by {holder}")
                    }
                ),
            ));
        }
        Err(std::fs::TryLockError::Error(e)) => {
            return Err(Error::setting(
                field,
                format!("cannot lock `{}`: {e}", path.display()),
            ))
        }
    }
    // who holds it, for the other's message
    let _ = file.set_len(0);
    let _ = (&file).write_all(format!("process {}\n", std::process::id()).as_bytes());
    Ok(DirLock { _file: file, path })
}

/// Whether `a` and `b` name the same file (either may not exist yet: then
/// its directory is resolved and its name compared).
pub fn same_file(a: &Path, b: &Path) -> bool {
    fn resolve(p: &Path) -> Option<PathBuf> {
        if let Ok(c) = p.canonicalize() {
            return Some(c);
        }
        let name = p.file_name()?;
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        Some(dir.canonicalize().ok()?.join(name))
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
    }
    matches!((resolve(a), resolve(b)), (Some(x), Some(y)) if x == y)
}

/// Refuses an output `out` (named by `field`) that is one of `inputs`, so
/// that results never overwrite what they were computed from.
pub fn refuse_input(field: &str, out: &Path, inputs: &[&Path]) -> Result<()> {
    if let Some(i) = inputs.iter().find(|i| same_file(out, i)) {
        return Err(Error::setting(
            field,
            format!(
                "`{}` is an input of this command (`{}`): writing the results there would overwrite it; give another output",
                out.display(),
                i.display()
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commit_renames_and_drop_removes() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.csv");
        write_bytes(&p, b"x,y\n").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"x,y\n");
        {
            let af = AtomicFile::create(&p).unwrap();
            let mut w = af.writer().unwrap();
            w.write_all(b"partial").unwrap();
            w.flush().unwrap();
            assert!(af.tmp_path().exists());
        }
        // the old file is untouched, no temporary is left
        assert_eq!(std::fs::read(&p).unwrap(), b"x,y\n");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn bad_dirs_are_named() {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("file");
        std::fs::write(&f, "x").unwrap();
        let e = check_writable_dir("--out", &f).unwrap_err().to_string();
        assert!(e.contains("--out") && e.contains("not a directory"), "{e}");
        let e = check_writable_file("--out", d.path())
            .unwrap_err()
            .to_string();
        assert!(e.contains("is a directory"), "{e}");
        check_writable_file("--out", &d.path().join("new/sub/x.csv")).unwrap();
        assert!(d.path().join("new/sub").is_dir());
    }
}

/// Test hook (tests/all/robust.rs): with `HILLBATCH_TEST_HOLD_COMMIT=1` in
/// the environment, a commit first says so on stderr
/// (`hillbatch test hook: holding before commit of <temporary>`) and then
/// waits, without end, for the signal the test sends: the test interrupts
/// or kills the process at a known point, while a temporary file exists,
/// with no timing involved. Not for use outside tests.
fn test_hold_before_commit(tmp: &Path) {
    if std::env::var("HILLBATCH_TEST_HOLD_COMMIT").as_deref() != Ok("1") {
        return;
    }
    eprintln!(
        "hillbatch test hook: holding before commit of {}",
        tmp.display()
    );
    loop {
        std::thread::park_timeout(std::time::Duration::from_millis(50));
    }
}
