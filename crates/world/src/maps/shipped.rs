//! The five maps shipped with gracht (`maps/*.toml`), embedded in the binary so that it works from
//! any directory.

use crate::error::WorldError;
use crate::map::Map;
use std::path::Path;

/// A map shipped with gracht.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShippedMap {
    /// File stem and map name (`prinsengracht`).
    pub name: &'static str,
    /// The paper's short code (`PG`).
    pub code: &'static str,
    /// The TOML text of `maps/<name>.toml`.
    pub text: &'static str,
}

/// A map of `maps/` compiled in: its name, code and text.
macro_rules! shipped {
    ($name:literal, $code:literal) => {
        ShippedMap {
            name: $name,
            code: $code,
            text: include_str!(concat!("../../../../maps/", $name, ".toml")),
        }
    };
}

/// Every shipped map, in the paper's order (HG, PG, BG, OC, AM): the one place that order is
/// written down.
pub const SHIPPED_MAPS: [ShippedMap; 5] = [
    shipped!("herengracht", "HG"),
    shipped!("prinsengracht", "PG"),
    shipped!("bloemgracht", "BG"),
    shipped!("open-crossing", "OC"),
    shipped!("amstel", "AM"),
];

/// Names of the shipped maps (file stems), in the paper's order.
pub fn shipped_names() -> Vec<&'static str> {
    SHIPPED_MAPS.iter().map(|m| m.name).collect()
}

/// A shipped map's short code (HG, PG, …) by name, or the name itself for any other map.
pub fn map_code(name: &str) -> &str {
    SHIPPED_MAPS
        .iter()
        .find(|m| m.name == name)
        .map(|m| m.code)
        .unwrap_or(name)
}

/// The shipped map with this name or code (any case).
pub fn find_shipped(name_or_code: &str) -> Option<&'static ShippedMap> {
    SHIPPED_MAPS.iter().find(|m| {
        m.name.eq_ignore_ascii_case(name_or_code) || m.code.eq_ignore_ascii_case(name_or_code)
    })
}

/// Loads a shipped map by name (`prinsengracht`) or code (`PG`, any case).
pub fn load_shipped(name: &str, resolution_m: Option<f64>) -> Result<Map, WorldError> {
    match find_shipped(name) {
        Some(m) => Map::from_toml_str(m.text, &format!("maps/{}.toml", m.name), resolution_m),
        None => Err(WorldError::UnknownMap {
            name: name.to_string(),
            known: shipped_names().join(", "),
        }),
    }
}

/// A map named inside a file (a run's `summary.json`): a shipped name or code, or a map file
/// whose relative path is taken from `base` (the folder of the file that names it).
pub fn resolve_map_in(
    name_or_path: &str,
    base: &Path,
    resolution_m: Option<f64>,
) -> Result<Map, WorldError> {
    let p = Path::new(name_or_path);
    if find_shipped(name_or_path).is_none() && p.is_relative() && looks_like_file(name_or_path) {
        return Map::load_with_resolution(&base.join(p), resolution_m);
    }
    resolve_map(name_or_path, resolution_m)
}

fn looks_like_file(name_or_path: &str) -> bool {
    let p = Path::new(name_or_path);
    name_or_path.contains('/')
        || name_or_path.contains('\\')
        || p.extension()
            .is_some_and(|e| e == "toml" || e == "yaml" || e == "yml")
}

/// A shipped map by name or code, or a map file by path (`.toml` or map_server `.yaml`).
pub fn resolve_map(name_or_path: &str, resolution_m: Option<f64>) -> Result<Map, WorldError> {
    if looks_like_file(name_or_path) {
        Map::load_with_resolution(Path::new(name_or_path), resolution_m)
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
            assert_eq!(m.code, map_code(name));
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
