//! Writing output files so that a reader (or a crash) never sees half of one: every output of
//! gracht goes through a temporary file beside the target and a rename.

use crate::error::WorldError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary file a write of `path` goes through: `NAME.tmp` in the same folder (a rename
/// within one file system is atomic).
pub fn temporary_path(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Fault injection for tests of every output: when the environment variable
/// `GRACHT_FAULT_WRITE` names this file (its file name, or `*` for every file), the write fails
/// as on a full disk, after its temporary file was created — so that tests can check that a
/// failed write leaves the earlier outputs intact and no temporary file behind. Unset, it costs
/// one environment lookup per file written.
pub fn injected_fault(path: &Path) -> std::io::Result<()> {
    let Some(target) = std::env::var_os("GRACHT_FAULT_WRITE") else {
        return Ok(());
    };
    let hit = target == "*"
        || path.file_name() == Some(target.as_os_str())
        || temporary_path(Path::new(&target)).file_name() == path.file_name();
    if hit {
        Err(std::io::Error::new(
            std::io::ErrorKind::StorageFull,
            "no space left on device (injected by GRACHT_FAULT_WRITE)",
        ))
    } else {
        Ok(())
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename. On failure the temporary file
/// is removed and `path` is left as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WorldError> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Like [`write_atomic`], with the content produced by `fill` into a buffered writer.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), WorldError> {
    let tmp = temporary_path(path);
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        injected_fault(path)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(WorldError::io(path, e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        WorldError::io(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_whole_files_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_failed_fill_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        write_atomic(&p, b"old").unwrap();
        let err = write_atomic_with(&p, |_| Err(std::io::Error::other("disk full"))).unwrap_err();
        assert!(err.to_string().contains("a.csv"), "{err}");
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert!(!temporary_path(&p).exists());
    }
}
