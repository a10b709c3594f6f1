//! Content hashes of a dataset's data files (SHA-256, hex): recorded when a file is written
//! (`metadata.json` for `trajectories.parquet`, each part's summary for its Parquet part) and
//! verified by every reader that trusts the file — `dataset check`, `stats`, `merge`, the
//! finalising step and the predictor's training — so that a flipped byte is an error, not data.

use crate::DatasetError;
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::Path;

/// SHA-256 of the file at `path`, as 64 lower-case hex digits.
pub fn sha256_file(path: &Path) -> Result<String, DatasetError> {
    let mut f = gracht_world::files::open_regular(path, gracht_world::files::MAX_TRACK_FILE_BYTES)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf).map_err(|e| DatasetError::io(path, e))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// Checks that the file at `path` has the recorded hash `expected`.
pub fn verify(path: &Path, expected: &str) -> Result<(), DatasetError> {
    let found = sha256_file(path)?;
    if found == expected {
        Ok(())
    } else {
        Err(DatasetError::format(
            path,
            format!(
                "content hash mismatch: the file changed after it was written (recorded sha256 {expected}, found {found}); regenerate it"
            ),
        ))
    }
}

/// The hash `metadata.json` records for `trajectories.parquet` (`"trajectories_sha256"`), if any
/// (datasets written before hashes existed have none). Read without the generator's types, so
/// that the predictor can verify a dataset too.
pub fn recorded_trajectories_hash(dir: &Path) -> Result<Option<String>, DatasetError> {
    let path = dir.join(crate::files::METADATA);
    if !path.exists() {
        return Ok(None);
    }
    let text = gracht_world::files::read_text(&path)?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| DatasetError::format(&path, format!("invalid JSON: {e}")))?;
    Ok(v.get("trajectories_sha256")
        .and_then(|h| h.as_str())
        .map(str::to_string))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_flipped_byte_is_a_mismatch() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.bin");
        std::fs::write(&p, b"abc").unwrap();
        let h = sha256_file(&p).unwrap();
        assert_eq!(
            h,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        verify(&p, &h).unwrap();
        std::fs::write(&p, b"abd").unwrap();
        let e = verify(&p, &h).unwrap_err().to_string();
        assert!(e.contains("x.bin") && e.contains("mismatch"), "{e}");
        assert!(recorded_trajectories_hash(dir.path()).unwrap().is_none());
    }
}
