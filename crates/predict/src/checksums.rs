//! The SHA-256 of every file of a model folder, recorded in `SHA256SUMS` (the format of
//! `sha256sum`, so `sha256sum -c SHA256SUMS` checks a folder too) whenever gracht writes the
//! model, and verified when it is loaded: one flipped bit in the weights is an error naming the
//! file, not different forecasts.

use crate::error::{PredictError, write_atomic};
use crate::model_folder::{CONFIG_FILE, ENCODER_FILE, MODEL_FILE, NORMALISATION_FILE};
use sha2::{Digest, Sha256};
use std::path::Path;

/// The checksum file of a model folder.
pub const CHECKSUMS_FILE: &str = "SHA256SUMS";

/// The files a checksum file covers, in its order.
pub const MODEL_FILES: [&str; 4] = [CONFIG_FILE, NORMALISATION_FILE, ENCODER_FILE, MODEL_FILE];

/// SHA-256 of `bytes` as 64 lower-case hex digits.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The text of a checksum file for the model files' contents (in [`MODEL_FILES`]' order).
pub fn checksums_text(contents: [&[u8]; 4]) -> String {
    MODEL_FILES
        .iter()
        .zip(contents)
        .map(|(name, bytes)| format!("{}  {name}\n", sha256_hex(bytes)))
        .collect()
}

/// Writes `SHA256SUMS` for the model files in `dir` as they are now (after the model was
/// written; also `gracht predictor seal DIR` for a folder you trust that has none).
pub fn seal(dir: &Path) -> Result<(), PredictError> {
    let mut contents = Vec::with_capacity(4);
    for name in MODEL_FILES {
        contents.push(crate::error::read_bytes(&dir.join(name))?);
    }
    let text = checksums_text([&contents[0], &contents[1], &contents[2], &contents[3]]);
    write_atomic(&dir.join(CHECKSUMS_FILE), text.as_bytes())
}

/// Checks the contents of a model folder's files against its checksum file `sums` (the text of
/// `dir/SHA256SUMS`): every model file must be listed once with its hash.
pub fn verify(dir: &Path, sums: &str, contents: [&[u8]; 4]) -> Result<(), PredictError> {
    let path = dir.join(CHECKSUMS_FILE);
    let mut listed: Vec<(&str, &str)> = Vec::new();
    for (i, line) in sums.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let bad = || {
            PredictError::file(
                &path,
                format!(
                    "line {}: not `SHA-256  FILE` (the format of sha256sum)",
                    i + 1
                ),
            )
        };
        let (hash, name) = line.split_once("  ").ok_or_else(bad)?;
        if hash.len() != 64 || !hash.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(bad());
        }
        listed.push((name.trim_start_matches('*'), hash));
    }
    for (name, bytes) in MODEL_FILES.iter().zip(contents) {
        let mut entries = listed.iter().filter(|(n, _)| n == name);
        let (Some((_, hash)), None) = (entries.next(), entries.next()) else {
            return Err(PredictError::file(
                &path,
                format!("must list {name} exactly once"),
            ));
        };
        let actual = sha256_hex(bytes);
        if !hash.eq_ignore_ascii_case(&actual) {
            return Err(PredictError::file(
                &dir.join(name),
                format!(
                    "its SHA-256 {actual} is not the one {CHECKSUMS_FILE} records ({hash}): the file was changed or damaged since the model was written"
                ),
            ));
        }
    }
    Ok(())
}

/// Reads `dir/SHA256SUMS`; a folder without one is refused with what to do.
pub fn read(dir: &Path) -> Result<String, PredictError> {
    let path = dir.join(CHECKSUMS_FILE);
    if !path.exists() {
        return Err(PredictError::file(
            &path,
            "missing: gracht writes it with every model and checks the weights against it; a folder written before checksums (or by hand) that you trust gets one with `gracht predictor seal DIR`",
        ));
    }
    crate::error::read_text(&path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verify_names_the_changed_file_and_a_malformed_list() {
        let dir = Path::new("m");
        let files: [&[u8]; 4] = [b"{}", b"{}", b"enc", b"model"];
        let sums = checksums_text(files);
        assert!(verify(dir, &sums, files).is_ok());
        let flipped: [&[u8]; 4] = [b"{}", b"{}", b"enc", b"modem"];
        let e = verify(dir, &sums, flipped).unwrap_err().to_string();
        assert!(
            e.contains("model.safetensors") && e.contains("changed or damaged"),
            "{e}"
        );
        let e = verify(dir, "nonsense\n", files).unwrap_err().to_string();
        assert!(e.contains("SHA256SUMS") && e.contains("line 1"), "{e}");
        let short: String = sums.lines().take(3).map(|l| format!("{l}\n")).collect();
        let e = verify(dir, &short, files).unwrap_err().to_string();
        assert!(e.contains("model.safetensors exactly once"), "{e}");
    }
}
