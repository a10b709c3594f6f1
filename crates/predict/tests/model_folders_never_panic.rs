//! Property tests over model folders: a small untrained model's `config.json`,
//! `normalisation.json`, `encoder.safetensors` or `model.safetensors` with bytes flipped, cut or
//! spliced — re-sealed (so that the contents, not only the checksums, are under test) or not —
//! loads or is an error naming a file, never a panic or an allocation of gigabytes; a model that
//! loads forecasts finite positions or reports none. Longer runs:
//! `PROPTEST_CASES=2000 cargo test --release -p gracht-predict --test model_folders_never_panic`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_predict::LbmPredictor;
use gracht_predict::checksums::{MODEL_FILES, seal};
use gracht_predict::config::TrainingConfig;
use gracht_world::predict::{AgentHistory, PredictionScene, Predictor};
use gracht_world::{VesselState, load_shipped};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

#[path = "../../world/tests/common/edits.rs"]
mod edits;
use edits::{apply, byte_edit};

fn config() -> ProptestConfig {
    edits::config(40)
}

/// A model folder with untrained smoke-sized weights (written once).
fn model() -> &'static (tempfile::TempDir, PathBuf) {
    static M: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    M.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("model");
        gracht_predict::bench::write_untrained(&dir, &TrainingConfig::smoke()).unwrap();
        assert!(LbmPredictor::load(&dir).is_ok());
        (tmp, dir)
    })
}

/// One forecast of a vessel sailing east on the open crossing.
fn forecast(p: &LbmPredictor) {
    let map = load_shipped("open-crossing", Some(1.0)).unwrap();
    let states: Vec<(f64, VesselState)> = (0..60)
        .map(|k| {
            let t = k as f64 * 0.1;
            (
                t,
                VesselState {
                    x: 20.0 + 0.8 * t,
                    y: 50.0,
                    vx: 0.8,
                    ..VesselState::default()
                },
            )
        })
        .collect();
    let agents = vec![AgentHistory { id: 1, states }];
    let scene = PredictionScene {
        map: &map,
        agents: &agents,
    };
    if let Ok(f) = p.predict(&scene, 0, 4.8) {
        assert!(
            f.positions
                .iter()
                .all(|q| q.x.is_finite() && q.y.is_finite()),
            "a model that loaded forecast a non-finite position"
        );
    }
}

fn try_load(which: usize, edits: &[edits::Edit], head: bool, reseal: bool) {
    let (_, good) = model();
    let dir = tempfile::tempdir().unwrap();
    let d: &Path = dir.path();
    for f in MODEL_FILES.iter().chain(["SHA256SUMS"].iter()) {
        std::fs::copy(good.join(f), d.join(f)).unwrap();
    }
    let f = MODEL_FILES[which % MODEL_FILES.len()];
    let bytes = std::fs::read(d.join(f)).unwrap();
    // Half of the cases edit only the first 300 bytes: the JSON texts and the safetensors
    // header, where a change is a structural one.
    let within = head.then_some(300);
    std::fs::write(d.join(f), apply(&bytes, edits, within)).unwrap();
    if reseal {
        seal(d).unwrap();
    }
    match LbmPredictor::load(d) {
        Ok(p) => forecast(&p),
        Err(e) => {
            let m = e.to_string();
            assert!(
                MODEL_FILES
                    .iter()
                    .chain(["SHA256SUMS"].iter())
                    .any(|f| m.contains(f)),
                "an error that names no file: {m}"
            );
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn edited_model_files(
        which in 0usize..4,
        edits in proptest::collection::vec(byte_edit(), 1..4),
        head in any::<bool>(),
        reseal in any::<bool>(),
    ) {
        try_load(which, &edits, head, reseal);
    }
}
