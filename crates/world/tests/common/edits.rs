//! What the property tests over user files share: the case count, and the edits they make to a
//! valid file (bytes flipped, a range cut, text spliced in) and the extreme numbers they put in.
//! Included by `#[path]` from the property tests of the world and predict crates.
#![allow(dead_code)]

use proptest::prelude::*;

/// `default` cases, or `PROPTEST_CASES` from the environment.
pub fn config(default: u32) -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A change to a valid file.
#[derive(Clone, Debug)]
pub enum Edit {
    Flip(usize, u8),
    Cut(usize, usize),
    Splice(usize, Vec<u8>),
}

/// Flips, cuts of up to 200 bytes, and splices of up to 40 printable characters.
pub fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), 0usize..200).prop_map(|(i, n)| Edit::Cut(i, n)),
        (any::<usize>(), "\\PC{0,40}").prop_map(|(i, s)| Edit::Splice(i, s.into_bytes())),
    ]
}

/// [`edit`] with splices of any bytes (for binary files).
pub fn byte_edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), 0usize..64).prop_map(|(i, n)| Edit::Cut(i, n)),
        (
            any::<usize>(),
            proptest::collection::vec(any::<u8>(), 0..16)
        )
            .prop_map(|(i, s)| Edit::Splice(i, s)),
    ]
}

/// `bytes` with `edits` applied, each at a position within the first `within` bytes (all of
/// them when `None`).
pub fn apply(bytes: &[u8], edits: &[Edit], within: Option<usize>) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for e in edits {
        let n = within.map_or(b.len(), |w| b.len().min(w)).max(1);
        match e {
            Edit::Flip(i, x) => {
                if !b.is_empty() {
                    b[i % n] ^= x;
                }
            }
            Edit::Cut(i, len) => {
                let s = i % n;
                let t = (s + len).min(b.len());
                if s < t {
                    b.drain(s..t);
                }
            }
            Edit::Splice(i, s) => {
                let at = (i % n).min(b.len());
                b.splice(at..at, s.iter().copied());
            }
        }
    }
    b
}

/// Numbers a hostile file might hold.
pub fn extreme() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("5e-324".to_string()),
        Just("-1.0".to_string()),
        Just("0.0".to_string()),
        any::<f64>().prop_map(|v| format!("{v:?}")),
    ]
}
