//! Any bytes as a ROS map_server YAML naming a small PGM beside it: a map or an error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("gracht-fuzz-ms-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let mut pgm = b"P5\n8 4\n255\n".to_vec();
    pgm.extend_from_slice(&[0u8, 255, 128, 7, 200, 255, 0, 9].repeat(4));
    let _ = std::fs::write(dir.join("m.pgm"), &pgm);
    let yaml = dir.join("m.yaml");
    if std::fs::write(&yaml, data).is_ok() {
        let _ = gracht_world::Map::load(&yaml);
    }
});
