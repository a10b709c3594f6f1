//! Any bytes as a dataset Parquet file: records or an error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("gracht-fuzz-pq-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let p = dir.join("t.parquet");
    if std::fs::write(&p, data).is_ok() {
        let _ = gracht_dataset::parquet::read(&p);
    }
});
