//! Checkpoint files of long runs.
//!
//! `DIR/checkpoints/checkpoint-NNNNNN.bin`: the magic `SPLATCKP`, a format version (u32 LE),
//! the postcard payload, then its length and FNV-1a checksum (u64 LE each). Each file is
//! written atomically (temp file, fsync, rename) and the older of the two kept is removed
//! only after the new one is complete, so a kill at any moment leaves at least one
//! complete checkpoint once the first has been written.

use crate::io::atomic::write_atomic_with;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"SPLATCKP";
/// Bumped whenever the payload's layout changes.
pub const VERSION: u32 = 4;
/// Checkpoints kept (the newest and the one before it).
const KEEP: usize = 2;

/// FNV-1a, 64 bit.
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// Hash of `bytes` (used for checksums and for the case's stamp).
pub fn fnv(bytes: &[u8]) -> u64 {
    let mut h = Fnv::new();
    h.update(bytes);
    h.0
}

/// A writer that counts and hashes what passes through, keeping the first I/O error (the
/// serialiser reports only that writing failed).
struct Hashing<'a> {
    inner: &'a mut dyn Write,
    hash: Fnv,
    len: u64,
    error: Option<io::Error>,
}

impl Write for Hashing<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = match self.inner.write(buf) {
            Ok(n) => n,
            Err(e) => {
                let copy = io::Error::new(e.kind(), e.to_string());
                self.error.get_or_insert(e);
                return Err(copy);
            }
        };
        self.hash.update(&buf[..n]);
        self.len += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

/// The checkpoint files in `dir` as (sequence number, path), newest first.
pub fn list(dir: &Path) -> Vec<(u64, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut found: Vec<(u64, PathBuf)> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let seq = name
                .strip_prefix("checkpoint-")?
                .strip_suffix(".bin")?
                .parse()
                .ok()?;
            Some((seq, e.path()))
        })
        .collect();
    found.sort_by_key(|f| std::cmp::Reverse(f.0));
    found
}

/// Writes `value` as the next checkpoint in `dir` (created if needed) and removes all but
/// the newest two; returns the new file.
pub fn write(dir: &Path, value: &impl Serialize) -> io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let existing = list(dir);
    let seq = existing.first().map_or(1, |(s, _)| s + 1);
    let path = dir.join(format!("checkpoint-{seq:06}.bin"));
    let named = |e: io::Error| io::Error::new(e.kind(), format!("{}: {e}", path.display()));
    write_atomic_with(&path, |w| {
        w.write_all(MAGIC)?;
        w.write_all(&VERSION.to_le_bytes())?;
        let mut h = Hashing {
            inner: w,
            hash: Fnv::new(),
            len: 0,
            error: None,
        };
        if let Err(e) = postcard::to_io(value, &mut h) {
            return Err(h.error.take().unwrap_or_else(|| io::Error::other(e)));
        }
        let (len, sum) = (h.len, h.hash.0);
        w.write_all(&len.to_le_bytes())?;
        w.write_all(&sum.to_le_bytes())
    })
    .map_err(named)?;
    for (_, old) in existing.iter().skip(KEEP - 1) {
        let _ = std::fs::remove_file(old);
    }
    Ok(path)
}

/// Reads and verifies one checkpoint file; Err says what is wrong with it.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<T, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let head = MAGIC.len() + 4;
    if bytes.len() < head + 16 {
        return Err(format!("truncated ({} bytes)", bytes.len()));
    }
    if &bytes[..MAGIC.len()] != MAGIC {
        return Err("wrong magic (not a splat checkpoint)".into());
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != VERSION {
        return Err(format!(
            "format version {version}, this splat reads version {VERSION}"
        ));
    }
    let tail = bytes.len() - 16;
    let len = u64::from_le_bytes(bytes[tail..tail + 8].try_into().expect("8 bytes"));
    let sum = u64::from_le_bytes(bytes[tail + 8..].try_into().expect("8 bytes"));
    let payload = &bytes[head..tail];
    if len != payload.len() as u64 {
        return Err(format!(
            "length {} does not match the recorded {len} (truncated or appended to)",
            payload.len()
        ));
    }
    if fnv(payload) != sum {
        return Err("checksum mismatch (corrupt)".into());
    }
    postcard::from_bytes(payload).map_err(|e| format!("unreadable payload: {e}"))
}

/// The newest checkpoint in `dir` that reads and verifies; each one skipped is reported on
/// stderr with its reason. Err lists every reason when none is usable.
pub fn read_newest<T: DeserializeOwned>(dir: &Path) -> Result<(PathBuf, T), String> {
    let files = list(dir);
    if files.is_empty() {
        return Err(format!("{}: no checkpoint to resume from", dir.display()));
    }
    let mut reasons = Vec::new();
    for (_, path) in files {
        match read(&path) {
            Ok(v) => return Ok((path, v)),
            Err(why) => {
                eprintln!("warning: {}: {why}; trying the one before", path.display());
                reasons.push(format!("{}: {why}", path.display()));
            }
        }
    }
    Err(format!("no usable checkpoint: {}", reasons.join("; ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("splat-ckpt-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn round_trips_and_keeps_two() {
        let d = scratch("keep");
        for k in 0..4u32 {
            write(&d, &(k, vec![1.5f64; 10])).unwrap();
        }
        let files = list(&d);
        assert_eq!(files.iter().map(|f| f.0).collect::<Vec<_>>(), [4, 3]);
        let (p, v): (PathBuf, (u32, Vec<f64>)) = read_newest(&d).unwrap();
        assert_eq!(p, files[0].1);
        assert_eq!(v, (3, vec![1.5; 10]));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn each_kind_of_damage_is_named_and_the_older_one_used() {
        let d = scratch("damage");
        write(&d, &7u64).unwrap();
        write(&d, &8u64).unwrap();
        let newest = list(&d)[0].1.clone();
        let good = std::fs::read(&newest).unwrap();
        let cases: [(&str, Vec<u8>); 4] = [
            ("wrong magic", [b"XPLATCKP".as_slice(), &good[8..]].concat()),
            ("format version", {
                let mut b = good.clone();
                b[8] = 99;
                b
            }),
            ("length", {
                let mut b = good.clone();
                b.insert(12, 0);
                b
            }),
            ("checksum", {
                let mut b = good.clone();
                b[12] ^= 1;
                b
            }),
        ];
        for (what, bytes) in cases {
            std::fs::write(&newest, &bytes).unwrap();
            let err = read::<u64>(&newest).unwrap_err();
            assert!(err.contains(what), "{what}: {err}");
            let (p, v): (PathBuf, u64) = read_newest(&d).unwrap();
            assert_eq!((p != newest, v), (true, 7), "{what}");
        }
        std::fs::write(&newest, &good[..good.len() / 2]).unwrap();
        assert!(read::<u64>(&newest).is_err());
        std::fs::remove_dir_all(&d).unwrap();
    }
}
