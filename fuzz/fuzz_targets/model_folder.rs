//! Any bytes as one file of a model folder: the first byte picks which of `config.json`,
//! `normalisation.json`, `encoder.safetensors`, `model.safetensors` (the others from a small
//! untrained model) and whether the folder is re-sealed (so the contents are reached past the
//! checksums); a model that loads makes one forecast, whose positions must be finite.
#![no_main]
use gracht_predict::LbmPredictor;
use gracht_predict::checksums::{MODEL_FILES, seal};
use gracht_world::predict::{AgentHistory, PredictionScene, Predictor};
use gracht_world::{Map, VesselState};
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

fn fixture() -> &'static (PathBuf, Map) {
    static F: OnceLock<(PathBuf, Map)> = OnceLock::new();
    F.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("gracht-fuzz-model-{}", std::process::id()));
        gracht_predict::bench::write_untrained(
            &dir,
            &gracht_predict::config::TrainingConfig::smoke(),
        )
        .expect("a model folder");
        let map = gracht_world::load_shipped("open-crossing", Some(1.0)).expect("a shipped map");
        (dir, map)
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let (good, map) = fixture();
    let dir = good.with_extension("case");
    let _ = std::fs::create_dir_all(&dir);
    for f in MODEL_FILES.iter().chain(["SHA256SUMS"].iter()) {
        if std::fs::copy(good.join(f), dir.join(f)).is_err() {
            return;
        }
    }
    let f = MODEL_FILES[(which % 4) as usize];
    if std::fs::write(dir.join(f), rest).is_err() {
        return;
    }
    if which & 4 != 0 && seal(&dir).is_err() {
        return;
    }
    let Ok(p) = LbmPredictor::load(&dir) else {
        return;
    };
    let states: Vec<(f64, VesselState)> = (0..60)
        .map(|k| {
            let t = k as f64 * 0.1;
            let s = VesselState {
                x: 20.0 + 0.8 * t,
                y: 50.0,
                vx: 0.8,
                ..VesselState::default()
            };
            (t, s)
        })
        .collect();
    let agents = vec![AgentHistory { id: 1, states }];
    let scene = PredictionScene {
        map,
        agents: &agents,
    };
    if let Ok(fc) = p.predict(&scene, 0, 4.8) {
        assert!(
            fc.positions
                .iter()
                .all(|q| q.x.is_finite() && q.y.is_finite())
        );
    }
});
