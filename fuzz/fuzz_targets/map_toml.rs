//! Any bytes as a TOML map (at the default and a coarse resolution): `Ok` or an error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = gracht_world::Map::from_toml_str(text, "fuzz.toml", Some(0.5));
        let _ = gracht_world::Map::from_toml_str(text, "fuzz.toml", None);
    }
});
