//! The run configuration: `configs/default.toml` (built in), overridden by `--config FILE`.

use anyhow::{Context, Result};
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::SimConfig;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Everything a run is configured by. Every section and key is optional in a user's file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Vessel preset; empty = the map's default.
    pub vessel: String,
    pub sim: SimConfig,
    pub planner: PlannerConfig,
    pub cost: CostConfig,
}

impl RunConfig {
    /// An episode of `scenario` on `map` with this configuration's simulator, planner and costs.
    pub fn episode<'a>(
        &'a self,
        map: &std::sync::Arc<gracht_world::Map>,
        params: &'a gracht_world::VesselParams,
        scenario: &'a gracht_world::Scenario,
    ) -> gracht_experiments::EpisodeSetup<'a> {
        gracht_experiments::EpisodeSetup {
            map: map.clone(),
            params,
            sim: &self.sim,
            planner: &self.planner,
            cost: &self.cost,
            scenario,
        }
    }
}

/// The planner options `run` and `suite` share on the command line.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct PlannerArgs {
    /// Override planner.n_samples (K).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Override planner.n_steps (T).
    #[arg(long)]
    pub steps: Option<usize>,
}

impl PlannerArgs {
    /// Applies the given overrides to `planner`.
    pub fn apply(&self, planner: &mut PlannerConfig) {
        if let Some(k) = self.samples {
            planner.n_samples = k;
        }
        if let Some(t) = self.steps {
            planner.n_steps = t;
        }
    }
}

impl RunConfig {
    /// The defaults, or a user's file over them.
    pub fn load(path: Option<&Path>) -> Result<RunConfig> {
        let cfg: RunConfig = match path {
            None => RunConfig::default(),
            Some(p) => {
                let text = gracht_world::files::read_text(p)
                    .with_context(|| format!("cannot read config {}", p.display()))?;
                toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
            }
        };
        let origin = path
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "built-in defaults".into());
        cfg.sim.validate(&origin)?;
        cfg.planner.validate().with_context(|| origin.clone())?;
        cfg.cost.validate().with_context(|| origin.clone())?;
        Ok(cfg)
    }

    /// Whether the TOML file at `path` sets the key `path_keys` (e.g. `["planner", "seed"]`).
    pub fn file_sets(path: &Path, keys: &[&str]) -> Result<bool> {
        let text = gracht_world::files::read_text(path)
            .with_context(|| format!("cannot read config {}", path.display()))?;
        let mut v: toml::Value =
            toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        for k in keys {
            match v.get(k) {
                Some(next) => v = next.clone(),
                None => return Ok(false),
            }
        }
        Ok(true)
    }

    pub fn to_toml(&self) -> Result<String> {
        Ok(toml::to_string_pretty(self)?)
    }
}

/// A `--model` argument: a model folder, or `shipped` (the model of `models/lbm/`, compiled in;
/// the same as no `--model`) unless a folder of that name exists.
pub fn model_folder(model: Option<&std::path::Path>) -> Option<&std::path::Path> {
    model.filter(|m| m.as_os_str() != "shipped" || m.exists())
}

/// Which learned model the `-lbm` methods use: `--model DIR` (made absolute, so that a resumed
/// suite finds it from any folder) or the shipped one. `--model` without an `-lbm` method is a
/// mistake worth saying.
pub fn predictor_options(
    model: Option<&std::path::Path>,
    methods: &[&str],
) -> anyhow::Result<gracht_experiments::methods::PredictorOptions> {
    let uses_lbm = methods.iter().any(|m| m.ends_with("-lbm"));
    let Some(dir) = model_folder(model) else {
        return Ok(gracht_experiments::methods::PredictorOptions {
            lbm_model: None,
            lbm_weights: uses_lbm.then(gracht_predict::shipped::shipped_weights_id),
        });
    };
    if !methods.iter().any(|m| m.ends_with("-lbm")) {
        anyhow::bail!(
            "--model {}: only the -lbm methods use a model (methods: {})",
            dir.display(),
            methods.join(", ")
        );
    }
    let abs = std::fs::canonicalize(dir)
        .with_context(|| format!("--model {}: no such model folder", dir.display()))?;
    let id = gracht_predict::shipped::folder_weights_id(&abs)
        .with_context(|| format!("--model {}", dir.display()))?;
    Ok(gracht_experiments::methods::PredictorOptions {
        lbm_model: Some(abs),
        lbm_weights: Some(id),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_default_file_is_the_built_in_default() {
        let text = include_str!("../../../configs/default.toml");
        let cfg: RunConfig = toml::from_str(text).unwrap();
        assert_eq!(cfg, RunConfig::default());
        let tiny: RunConfig = toml::from_str(include_str!("../../../configs/tiny.toml")).unwrap();
        assert_eq!(tiny.planner.n_samples, 256);
    }

    #[test]
    fn bad_keys_and_values_name_file_and_key() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.toml");
        std::fs::write(&p, "[planner]\nn_sample = 3\n").unwrap();
        let e = format!("{:#}", RunConfig::load(Some(&p)).unwrap_err());
        assert!(e.contains("c.toml") && e.contains("n_sample"), "{e}");
        std::fs::write(&p, "[planner]\nlambda = -1.0\n").unwrap();
        let e = format!("{:#}", RunConfig::load(Some(&p)).unwrap_err());
        assert!(e.contains("c.toml") && e.contains("planner.lambda"), "{e}");
    }
}
