//! `gracht suite merge`: shard folders (`--shard i/n`) joined into the folder an unsharded run
//! would have written.

use super::rows::read_shard;
use super::*;
use crate::error::ExperimentError;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// The keys (dotted paths) where two configurations differ, with both values.
fn differences(a: &SuiteConfig, b: &SuiteConfig) -> Vec<String> {
    fn flatten(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    flatten(&key, v, out);
                }
            }
            other => {
                out.insert(prefix.to_string(), other.to_string());
            }
        }
    }
    let flat = |c: &SuiteConfig| {
        let mut out = BTreeMap::new();
        if let Ok(v) = toml::Value::try_from(c) {
            flatten("", &v, &mut out);
        }
        out
    };
    let (fa, fb) = (flat(a), flat(b));
    let keys: BTreeSet<&String> = fa.keys().chain(fb.keys()).collect();
    let none = "(absent)".to_string();
    keys.into_iter()
        .filter(|k| fa.get(*k) != fb.get(*k))
        .map(|k| {
            format!(
                "{k} = {} against {}",
                fa.get(k).unwrap_or(&none),
                fb.get(k).unwrap_or(&none)
            )
        })
        .collect()
}

/// Copies `from` to `to` through a temporary file and a rename.
fn copy_atomic(from: &Path, to: &Path) -> Result<(), ExperimentError> {
    let bytes = std::fs::read(from).map_err(|e| ExperimentError::io(from, e))?;
    Ok(write_atomic(to, &bytes)?)
}

/// Joins the suite shard folders `shards` into `out`: their configurations must be identical
/// (the refusal names the folder and the keys that differ) and their shards of the same count,
/// and together they must hold every episode of the suite (the refusal names the missing
/// episodes and the shards they belong to). Nothing is written into `out` unless all of that
/// holds. Writes the rows, trajectories, `config.toml`, `runs.csv`, `timings.csv` and
/// `table.md`; returns the configuration and the rows (in plan order).
pub fn merge(
    out: &Path,
    shards: &[PathBuf],
) -> Result<(SuiteConfig, Vec<RunRow>), ExperimentError> {
    let first = shards
        .first()
        .ok_or_else(|| ExperimentError::Invalid("merge needs at least one shard folder".into()))?;
    let cfg = read_config(first)?;
    let mut count = None;
    let mut given: BTreeMap<usize, &PathBuf> = BTreeMap::new();
    for dir in shards {
        let c = read_config(dir)?;
        if c != cfg {
            return Err(ExperimentError::dataset(
                &dir.join("config.toml"),
                format!(
                    "differs from {}: shards must come from the same suite, seed, methods and configuration ({})",
                    first.join("config.toml").display(),
                    differences(&cfg, &c).join("; ")
                ),
            ));
        }
        let s = read_shard(dir)?;
        match count {
            None => count = Some(s.count),
            Some(n) if n != s.count => {
                return Err(ExperimentError::dataset(
                    &dir.join("shard.json"),
                    format!(
                        "shard {s} does not belong with shards of {n} (from {})",
                        first.display()
                    ),
                ));
            }
            Some(_) => {}
        }
        if let Some(other) = given.insert(s.index, dir) {
            return Err(ExperimentError::Invalid(format!(
                "{} and {} are both shard {s}",
                other.display(),
                dir.display()
            )));
        }
    }
    let count = count.unwrap_or(1);
    let plan = cfg.plan();
    let mut sources = Vec::new();
    let mut missing = Vec::new();
    let mut k = 0u64;
    for e in &plan {
        for m in &cfg.methods {
            let shard = Shard {
                index: (k % count as u64) as usize,
                count,
            };
            match given.get(&shard.index) {
                Some(dir) if row_path(dir, e, m).exists() => sources.push((*dir, e, m)),
                Some(dir) => missing.push(format!(
                    "{}.{m} (shard {shard}, {}: not finished)",
                    e.key(),
                    dir.display()
                )),
                None => missing.push(format!("{}.{m} (shard {shard}: not given)", e.key())),
            }
            k += 1;
        }
    }
    if !missing.is_empty() {
        let absent: Vec<String> = (0..count)
            .filter(|i| !given.contains_key(i))
            .map(|i| format!("{i}/{count}"))
            .collect();
        return Err(ExperimentError::Invalid(format!(
            "the shards hold {} of {} episodes{}; missing: {}{}",
            sources.len(),
            sources.len() + missing.len(),
            if absent.is_empty() {
                String::new()
            } else {
                format!(" (shards {} not given)", absent.join(", "))
            },
            missing
                .iter()
                .take(10)
                .cloned()
                .collect::<Vec<_>>()
                .join(", "),
            if missing.len() > 10 {
                format!(" and {} more", missing.len() - 10)
            } else {
                String::new()
            }
        )));
    }
    // Every row must also be one of this configuration (a row's hash is checked on reading).
    for dir in given.values() {
        load_rows(dir, &cfg)?;
    }
    let _lock = claim(out, &cfg)?;
    if read_shard(out)? != Shard::ALL {
        return Err(ExperimentError::dataset(
            &out.join("shard.json"),
            "the merged folder is a shard folder; merge into a new folder",
        ));
    }
    for (dir, e, m) in sources {
        copy_atomic(&row_path(dir, e, m), &row_path(out, e, m))?;
        copy_atomic(&trajectory_path(dir, e, m), &trajectory_path(out, e, m))?;
    }
    let rows = load_rows(out, &cfg)?;
    write_csv(out, &rows)?;
    write_atomic(
        &out.join("table.md"),
        table_markdown(&cfg, &rows).as_bytes(),
    )?;
    Ok((cfg, rows))
}
