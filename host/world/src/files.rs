//! Files written whole or not at all: the model files, a run's checkpoint, summary and log,
//! the reproduction's tables. A reader, or the disk after a crash or a power cut, sees the
//! old file or the new one, never half of either.
use std::io::Write;
use std::path::Path;

use anyhow::Context;

/// What [`write_atomic`] does when `path` already exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Replace it (atomically: a rename).
    Replace,
    /// Keep it and fail (atomically: a hard link fails if the name exists).
    Keep,
}

/// Writes `bytes` to a temporary file beside `path`, syncs it to the disk, then moves it
/// into place. The temporary file is removed on every error. With [`Existing::Keep`] and an
/// existing `path`, the error's root cause is an `io::Error` of kind `AlreadyExists`.
pub fn write_atomic(path: &Path, bytes: &[u8], existing: Existing) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".myogrip-")
        .tempfile_in(dir)
        .with_context(|| format!("creating a temporary file in {}", dir.display()))?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .with_context(|| format!("writing {}", tmp.path().display()))?;
    match existing {
        Existing::Replace => tmp.persist(path).map(drop).map_err(|e| e.error),
        Existing::Keep => tmp.persist_noclobber(path).map(drop).map_err(|e| e.error),
    }
    .with_context(|| format!("moving {} into place", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir() -> tempfile::TempDir {
        tempfile::tempdir().unwrap()
    }

    #[test]
    fn a_new_file_is_written_and_nothing_else_is_left() {
        let d = dir();
        let path = d.path().join("model.myogrip");
        write_atomic(&path, b"abc", Existing::Keep).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"abc");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn replace_overwrites_and_keep_refuses_leaving_the_old_bytes() {
        let d = dir();
        let path = d.path().join("summary.json");
        write_atomic(&path, b"old", Existing::Replace).unwrap();
        write_atomic(&path, b"new", Existing::Replace).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        let err = write_atomic(&path, b"other", Existing::Keep).unwrap_err();
        let io = err.root_cause().downcast_ref::<std::io::Error>().unwrap();
        assert_eq!(io.kind(), std::io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_missing_folder_is_an_error_that_names_it() {
        let d = dir();
        let path = d.path().join("no/such/dir/f.bin");
        let err = write_atomic(&path, b"x", Existing::Replace).unwrap_err();
        assert!(format!("{err:#}").contains("no/such/dir"), "{err:#}");
    }
}
