//! Writing output files so that a reader (or a crash) never sees half of one: every output of
//! gracht goes through a temporary file beside the target and a rename; reading a user's files
//! within bounds; locking a folder against a second writer. Its submodules are the files gracht
//! writes: the trajectory log (`log`) and the run folder (`run_folder`), re-exported at the crate
//! root.

pub mod log;
pub mod run_folder;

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

/// The largest track file (CSV or Parquet) a reader takes in: 2 GiB.
pub const MAX_TRACK_FILE_BYTES: u64 = 2 << 30;
/// The largest configuration, map, scenario, JSON or model file a reader takes in: 256 MiB.
pub const MAX_TEXT_FILE_BYTES: u64 = 256 << 20;

/// Opens a user's file for reading, refusing what could block or exhaust memory: anything but a
/// regular file (after links: a FIFO, a device such as `/dev/zero`, a folder) and a file larger
/// than `max_bytes`. The error names the file and says which.
pub fn open_regular(path: &Path, max_bytes: u64) -> Result<std::fs::File, WorldError> {
    let meta = std::fs::metadata(path).map_err(|e| WorldError::io(path, e))?;
    let refuse = |message: String| WorldError::Parse {
        origin: path.display().to_string(),
        message,
    };
    if !meta.is_file() {
        let kind = {
            use std::os::unix::fs::FileTypeExt;
            let t = meta.file_type();
            if t.is_dir() {
                "a folder"
            } else if t.is_fifo() {
                "a FIFO"
            } else if t.is_char_device() || t.is_block_device() {
                "a device"
            } else if t.is_socket() {
                "a socket"
            } else {
                "not a file"
            }
        };
        return Err(refuse(format!("{kind}, not a regular file")));
    }
    if meta.len() > max_bytes {
        return Err(refuse(format!(
            "{} bytes, larger than this file may be ({max_bytes} bytes)",
            meta.len()
        )));
    }
    std::fs::File::open(path).map_err(|e| WorldError::io(path, e))
}

/// Reads a user's file as bytes through [`open_regular`] (at most `max_bytes`, also if it grows
/// while being read).
pub fn read_bytes(path: &Path, max_bytes: u64) -> Result<Vec<u8>, WorldError> {
    use std::io::Read;
    let file = open_regular(path, max_bytes)?;
    let mut out = Vec::new();
    file.take(max_bytes + 1)
        .read_to_end(&mut out)
        .map_err(|e| WorldError::io(path, e))?;
    if out.len() as u64 > max_bytes {
        return Err(WorldError::Parse {
            origin: path.display().to_string(),
            message: format!("grew beyond {max_bytes} bytes while being read"),
        });
    }
    Ok(out)
}

/// Reads a user's text file (UTF-8) through [`open_regular`], at most [`MAX_TEXT_FILE_BYTES`].
pub fn read_text(path: &Path) -> Result<String, WorldError> {
    let bytes = read_bytes(path, MAX_TEXT_FILE_BYTES)?;
    String::from_utf8(bytes).map_err(|e| {
        WorldError::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidData, e.utf8_error()),
        )
    })
}

/// How a [`FileLock`] is held.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LockKind {
    /// One process at a time.
    Exclusive,
    /// Any number of processes at once, none while another holds it exclusively.
    Shared,
}

/// An advisory lock on a lock file (`flock`), held while this value lives and released with it
/// (also when the process dies). gracht takes one before writing a folder that another process
/// could be writing too, so that two writers refuse each other instead of mixing their files.
/// The lock file is left in place: removing it could let a third process lock a new file while
/// the old one is still held.
#[derive(Debug)]
pub struct FileLock {
    path: PathBuf,
    _file: std::fs::File,
}

impl FileLock {
    /// Takes the lock on `path` (created when missing) without waiting: `Ok(None)` when another
    /// process holds a conflicting one.
    pub fn try_acquire(path: &Path, kind: LockKind) -> Result<Option<Self>, WorldError> {
        let file = Self::open(path)?;
        let got = match kind {
            LockKind::Exclusive => file.try_lock(),
            LockKind::Shared => file.try_lock_shared(),
        };
        match got {
            Ok(()) => Ok(Some(Self {
                path: path.to_path_buf(),
                _file: file,
            })),
            Err(std::fs::TryLockError::WouldBlock) => Ok(None),
            Err(std::fs::TryLockError::Error(e)) => Err(WorldError::io(path, e)),
        }
    }

    /// Takes the lock on `path` exclusively, waiting for other holders (for short critical
    /// sections only, such as writing a folder's configuration).
    pub fn wait_exclusive(path: &Path) -> Result<Self, WorldError> {
        let file = Self::open(path)?;
        file.lock().map_err(|e| WorldError::io(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            _file: file,
        })
    }

    fn open(path: &Path) -> Result<std::fs::File, WorldError> {
        std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(path)
            .map_err(|e| WorldError::io(path, e))
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the lock file's path still names the file this lock holds (for a caller that
    /// removes its lock file when done: a process that opened the old file before it was
    /// removed holds a lock on a file no longer there).
    pub fn holds_path(&self) -> bool {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(&self.path), self._file.metadata()) {
            (Ok(a), Ok(b)) => a.ino() == b.ino() && a.dev() == b.dev(),
            _ => false,
        }
    }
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

    #[test]
    fn locks_refuse_conflicting_holders_and_release_on_drop() {
        let dir = std::env::temp_dir().join(format!("gracht-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(".lock");
        let a = FileLock::try_acquire(&p, LockKind::Exclusive).unwrap();
        assert!(a.is_some());
        assert!(
            FileLock::try_acquire(&p, LockKind::Exclusive)
                .unwrap()
                .is_none()
        );
        assert!(
            FileLock::try_acquire(&p, LockKind::Shared)
                .unwrap()
                .is_none()
        );
        drop(a);
        let s1 = FileLock::try_acquire(&p, LockKind::Shared).unwrap();
        let s2 = FileLock::try_acquire(&p, LockKind::Shared).unwrap();
        assert!(s1.is_some() && s2.is_some());
        assert!(
            FileLock::try_acquire(&p, LockKind::Exclusive)
                .unwrap()
                .is_none()
        );
        drop((s1, s2));
        assert!(
            FileLock::try_acquire(&p, LockKind::Exclusive)
                .unwrap()
                .is_some()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
