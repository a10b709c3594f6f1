//! The bytes of a safetensors weights file: written canonically (the same weights give the same
//! bytes — burn's metadata comes out of a hash map in any order) and scanned for values that are
//! not finite before a model is trusted.
//!
//! A safetensors file is an 8-byte little-endian header length, a JSON header (tensor name →
//! dtype, shape, byte range in the data; `__metadata__` → strings), padding spaces, then the
//! data.

use serde_json::{Map, Value};

/// `value` with the keys of every object in sorted order.
fn sorted(value: Value) -> Value {
    match value {
        Value::Object(m) => {
            let mut entries: Vec<(String, Value)> = m.into_iter().collect();
            entries.sort_by(|a, b| a.0.cmp(&b.0));
            Value::Object(
                entries
                    .into_iter()
                    .map(|(k, v)| (k, sorted(v)))
                    .collect::<Map<_, _>>(),
            )
        }
        Value::Array(a) => Value::Array(a.into_iter().map(sorted).collect()),
        v => v,
    }
}

/// The header and the data of a safetensors file.
fn split(bytes: &[u8]) -> Result<(Map<String, Value>, &[u8]), String> {
    let len = bytes
        .get(..8)
        .and_then(|b| <[u8; 8]>::try_from(b).ok())
        .map(u64::from_le_bytes)
        .ok_or("shorter than a safetensors header")?;
    let end = usize::try_from(len)
        .ok()
        .and_then(|l| l.checked_add(8))
        .filter(|e| *e <= bytes.len())
        .ok_or("its header runs past the end of the file")?;
    let header: Value = serde_json::from_slice(&bytes[8..end])
        .map_err(|e| format!("its header is not JSON: {e}"))?;
    match header {
        Value::Object(m) => Ok((m, &bytes[end..])),
        _ => Err("its header is not a JSON object".into()),
    }
}

/// The file with its header's keys sorted (and padded to 8 bytes, as the format recommends), so
/// that equal weights are equal files.
pub fn canonical(bytes: &[u8]) -> Result<Vec<u8>, String> {
    let (header, data) = split(bytes)?;
    let mut json = serde_json::to_vec(&sorted(Value::Object(header)))
        .map_err(|e| format!("cannot write the header: {e}"))?;
    while json.len() % 8 != 0 {
        json.push(b' ');
    }
    let mut out = Vec::with_capacity(8 + json.len() + data.len());
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(data);
    Ok(out)
}

/// The first tensor (in name order) holding a value that is not finite (NaN or ±∞), if any;
/// tensors of types other than F32 and F64 are not looked into.
pub fn first_non_finite(bytes: &[u8]) -> Result<Option<String>, String> {
    let (header, data) = split(bytes)?;
    let mut names: Vec<&String> = header.keys().filter(|k| *k != "__metadata__").collect();
    names.sort();
    for name in names {
        let info = &header[name];
        let range = info["data_offsets"]
            .as_array()
            .and_then(|o| Some((o.first()?.as_u64()?, o.get(1)?.as_u64()?)))
            .and_then(|(a, b)| Some((usize::try_from(a).ok()?, usize::try_from(b).ok()?)))
            .filter(|(a, b)| a <= b && *b <= data.len())
            .ok_or_else(|| format!("tensor `{name}` has no valid data_offsets"))?;
        let raw = &data[range.0..range.1];
        let finite = match info["dtype"].as_str() {
            Some("F32") => raw
                .chunks_exact(4)
                .all(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]).is_finite()),
            Some("F64") => raw.chunks_exact(8).all(|c| {
                f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]).is_finite()
            }),
            _ => true,
        };
        if !finite {
            return Ok(Some(name.clone()));
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(header: &str, data: &[u8]) -> Vec<u8> {
        let mut out = (header.len() as u64).to_le_bytes().to_vec();
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn key_order_does_not_change_the_canonical_bytes() {
        let data: Vec<u8> = [1.0f32, 2.0].iter().flat_map(|v| v.to_le_bytes()).collect();
        let a = file(
            r#"{"__metadata__":{"producer":"burn","format":"safetensors"},"w":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}}"#,
            &data,
        );
        let b = file(
            r#"{"w":{"shape":[2],"dtype":"F32","data_offsets":[0,8]},"__metadata__":{"format":"safetensors","producer":"burn"}}"#,
            &data,
        );
        assert_ne!(a, b);
        let (ca, cb) = (canonical(&a).unwrap(), canonical(&b).unwrap());
        assert_eq!(ca, cb);
        assert_eq!(canonical(&ca).unwrap(), ca);
        assert_eq!(ca.len() % 8, data.len() % 8);
        assert!(ca.ends_with(&data));
    }

    #[test]
    fn a_nan_or_infinite_weight_is_found_by_name() {
        let h = r#"{"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}}"#;
        let data = |b: f32| -> Vec<u8> {
            [1.0f32, 2.0, b]
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect()
        };
        assert_eq!(first_non_finite(&file(h, &data(3.0))).unwrap(), None);
        assert_eq!(
            first_non_finite(&file(h, &data(f32::NAN)))
                .unwrap()
                .as_deref(),
            Some("b")
        );
        assert_eq!(
            first_non_finite(&file(h, &data(f32::INFINITY)))
                .unwrap()
                .as_deref(),
            Some("b")
        );
        assert!(first_non_finite(b"short").is_err());
        assert!(
            first_non_finite(&file(
                r#"{"a":{"dtype":"F32","data_offsets":[0,99]}}"#,
                &[0; 4]
            ))
            .is_err()
        );
    }
}
