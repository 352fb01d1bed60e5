//! Atomic file writing: write to a temporary sibling, fsync, then rename over the target.
//!
//! Readers of `path` see either the old contents or the complete new contents, never a
//! half-written file.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes concurrent temp files created by threads of the same process.
static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Atomically replaces the file at `path` with `bytes`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Atomically replaces the file at `path` with whatever `f` writes.
///
/// `f` writes through a `BufWriter` into a temporary file `.{filename}.tmp-{pid}-{n}` in the
/// same directory. On success the temp file is synced and renamed over `path` (then the
/// directory is fsynced, best effort); on any error the temp file is removed and `path` is
/// left untouched.
pub fn write_atomic_with(
    path: &Path,
    f: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let file_name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("write_atomic: path has no file name: {}", path.display()),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = TMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".tmp-{}-{n}", std::process::id()));
    let tmp = dir.join(tmp_name);

    let file = File::create(&tmp)?;
    let result = write_sync(file, f).and_then(|()| fs::rename(&tmp, path));
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    sync_dir(&dir);
    Ok(())
}

/// Removes the temporary files that a writer killed mid-write left in `dir` (names
/// `.{filename}.tmp-{pid}-{n}`); the files they were to replace are intact. Returns how
/// many were removed.
pub fn remove_stale_temps(dir: &Path) -> io::Result<usize> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Ok(0);
    };
    let mut removed = 0;
    for e in entries {
        let e = e?;
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with('.') && name.contains(".tmp-") && e.file_type()?.is_file() {
            fs::remove_file(e.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Streams `f` into `file` through a buffer, then flushes and fsyncs.
fn write_sync(file: File, f: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> io::Result<()> {
    let mut w = Quota(BufWriter::new(file));
    f(&mut w)?;
    let file = w.0.into_inner().map_err(io::IntoInnerError::into_error)?;
    file.sync_all()
}

/// Bytes this process has written through [`write_atomic_with`].
static WRITTEN: AtomicU64 = AtomicU64::new(0);

/// The test hook `SPLAT_DISK_LIMIT` (bytes): once this process has written that many bytes
/// through atomic writes, further writes fail as on a full disk (ENOSPC). Unset: no limit.
fn disk_limit() -> Option<u64> {
    static LIMIT: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
    *LIMIT.get_or_init(|| std::env::var("SPLAT_DISK_LIMIT").ok()?.parse().ok())
}

/// A writer that fails with ENOSPC beyond [`disk_limit`].
struct Quota<W>(W);

impl<W: Write> Write for Quota<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if let Some(limit) = disk_limit() {
            let before = WRITTEN.fetch_add(buf.len() as u64, Ordering::Relaxed);
            if before + buf.len() as u64 > limit {
                return Err(io::Error::from_raw_os_error(libc::ENOSPC));
            }
        }
        self.0.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.0.flush()
    }
}

/// Best-effort fsync of a directory so the rename itself is durable.
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("splat-atomic-unit-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn stale_temps_are_removed_and_targets_kept() {
        let d = scratch("stale");
        write_atomic(&d.join("a.csv"), b"kept").unwrap();
        fs::write(d.join(".a.csv.tmp-1-0"), b"half").unwrap();
        fs::write(d.join("b.tmp-1-0"), b"not ours").unwrap();
        assert_eq!(remove_stale_temps(&d).unwrap(), 1);
        assert_eq!(fs::read(d.join("a.csv")).unwrap(), b"kept");
        assert!(d.join("b.tmp-1-0").exists());
        assert_eq!(remove_stale_temps(&d.join("missing")).unwrap(), 0);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn replaces_and_leaves_no_temp() {
        let d = scratch("replace");
        let p = d.join("out.txt");
        write_atomic(&p, b"old").unwrap();
        write_atomic(&p, b"new contents").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"new contents");
        assert_eq!(fs::read_dir(&d).unwrap().count(), 1);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn failing_writer_keeps_old_file() {
        let d = scratch("fail");
        let p = d.join("out.txt");
        write_atomic(&p, b"old").unwrap();
        let err = write_atomic_with(&p, |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "boom");
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert_eq!(fs::read_dir(&d).unwrap().count(), 1);
        fs::remove_dir_all(&d).unwrap();
    }
}
