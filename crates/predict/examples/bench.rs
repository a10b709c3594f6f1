//! `cargo run --release -p gracht-predict --example bench [-- THREADS]`: ms per training step at
//! the default widths (batch 16) and ms per forecast, on one core by default.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use gracht_predict::bench;
use gracht_predict::config::TrainingConfig;

fn main() {
    let threads: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let map = gracht_world::load_shipped("open-crossing", None).unwrap();
        let paper = TrainingConfig {
            model: gracht_predict::model::ModelConfig::paper(),
            ..TrainingConfig::default()
        };
        for (name, cfg) in [("paper widths", paper), ("default (compact)", TrainingConfig::default()), ("smoke", TrainingConfig::smoke())] {
            for b in [1, 3] {
                println!("{name}: {:.2} ms per forward pass of {b} window(s)", bench::forward_ms(&cfg, b, 50));
            }
            let ae = bench::autoencoder_step_ms(&cfg, 5);
            println!("{name}: {ae:.1} ms per autoencoder step (batch {})", cfg.autoencoder_training.batch_size);
            let ms = bench::train_step_ms(&cfg, 3, 20);
            println!("{name}: {ms:.1} ms per training step (batch {}), {threads} thread(s)", cfg.batch_size);
            let dir = tempfile::tempdir().unwrap();
            bench::write_untrained(dir.path(), &cfg).unwrap();
            let p = gracht_predict::LbmPredictor::load(dir.path()).unwrap();
            let t = bench::forecast_ms(&p, &map, 20, 100).unwrap();
            println!(
                "{name}: {:.2} ms per ego forecast of 3 neighbours (batched; inputs {:.2}, network {:.2}), {:.2} ms per single-vessel forecast",
                t.batched_3_ms, t.inputs_ms, t.network_ms, t.single_ms
            );
        }
    });
}
