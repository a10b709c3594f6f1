//! The five maps shipped with gracht (`maps/*.toml`), embedded in the binary so that it works from
//! any directory.

use crate::error::WorldError;
use crate::map::Map;
use std::path::Path;

/// `(file name, TOML text)` of every shipped map.
pub const SHIPPED_MAPS: [(&str, &str); 5] = [
    (
        "herengracht.toml",
        include_str!("../../../maps/herengracht.toml"),
    ),
    (
        "prinsengracht.toml",
        include_str!("../../../maps/prinsengracht.toml"),
    ),
    (
        "bloemgracht.toml",
        include_str!("../../../maps/bloemgracht.toml"),
    ),
    (
        "open-crossing.toml",
        include_str!("../../../maps/open-crossing.toml"),
    ),
    ("amstel.toml", include_str!("../../../maps/amstel.toml")),
];

/// Names of the shipped maps (file stems), in the paper's order.
pub fn shipped_names() -> Vec<&'static str> {
    SHIPPED_MAPS
        .iter()
        .map(|(f, _)| f.trim_end_matches(".toml"))
        .collect()
}

/// Loads a shipped map by name (`prinsengracht`) or code (`PG`, any case).
pub fn load_shipped(name: &str, resolution_m: Option<f64>) -> Result<Map, WorldError> {
    let want = name.to_ascii_lowercase();
    for (file, text) in SHIPPED_MAPS {
        let stem = file.trim_end_matches(".toml");
        let code = text
            .lines()
            .find_map(|l| l.trim().strip_prefix("code = "))
            .map(|c| c.trim().trim_matches('"').to_ascii_lowercase());
        if stem == want || code.as_deref() == Some(want.as_str()) {
            return Map::from_toml_str(text, &format!("maps/{file}"), resolution_m);
        }
    }
    Err(WorldError::UnknownMap {
        name: name.to_string(),
        known: shipped_names().join(", "),
    })
}

/// A shipped map by name or code, or a map file by path (`.toml` or map_server `.yaml`).
pub fn resolve_map(name_or_path: &str, resolution_m: Option<f64>) -> Result<Map, WorldError> {
    let p = Path::new(name_or_path);
    let looks_like_file = name_or_path.contains('/')
        || name_or_path.contains('\\')
        || p.extension()
            .is_some_and(|e| e == "toml" || e == "yaml" || e == "yml");
    if looks_like_file {
        Map::load_with_resolution(p, resolution_m)
    } else {
        load_shipped(name_or_path, resolution_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::RegionTag;

    #[test]
    fn every_shipped_map_loads_with_regions() {
        for name in shipped_names() {
            let m = load_shipped(name, Some(0.25)).unwrap();
            assert_eq!(m.name, name);
            assert!(
                m.description.to_lowercase().contains("approximate"),
                "{name}"
            );
            assert!(m.region_count(RegionTag::Low) >= 4, "{name}");
            assert!(m.region_count(RegionTag::Dataset) >= 4, "{name}");
            if ["herengracht", "prinsengracht", "bloemgracht"].contains(&name) {
                assert_eq!(m.region_count(RegionTag::High), 4, "{name}");
            }
        }
        assert_eq!(load_shipped("pg", Some(0.5)).unwrap().name, "prinsengracht");
        let e = load_shipped("keizersgracht", None).unwrap_err().to_string();
        assert!(e.contains("keizersgracht") && e.contains("amstel"), "{e}");
    }
}
