//! Training windows from any trajectory dataset: records → per-vessel tracks on the 0.4 s grid →
//! per-step features (velocity, interaction vector, later the map embedding), computed once and
//! kept in memory for every epoch (the pre-processed cache) → windows of T_O observed steps, each
//! step with its own T_H future velocities as target.

use crate::error::PredictError;
use crate::features::{self, FeatureConfig, GridTrack, Neighbour, Rotation, VelocitySource};
use gracht_world::log::TrajectoryRecord;
use gracht_world::{Map, Vec2};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::sync::Arc;

/// Reads a trajectory file in the dataset format: Parquet (`.parquet`) or the CSV log (`.csv`).
pub fn read_records(path: &std::path::Path) -> Result<Vec<TrajectoryRecord>, PredictError> {
    if path.extension().is_some_and(|e| e == "csv") {
        Ok(gracht_world::log::read_csv(path)?)
    } else {
        Ok(gracht_dataset::parquet::read(path)?)
    }
}

/// A dataset folder's records and split.
pub fn read_dataset(
    dir: &std::path::Path,
) -> Result<(Vec<TrajectoryRecord>, gracht_dataset::Splits), PredictError> {
    use gracht_dataset::files;
    let data = dir.join(files::TRAJECTORIES);
    // The hash metadata.json records for the data, if it records one: a corrupted file is an
    // error, not training data.
    if let Some(h) = gracht_dataset::integrity::recorded_trajectories_hash(dir)? {
        gracht_dataset::integrity::verify(&data, &h)?;
    }
    let records = read_records(&data)?;
    let splits = gracht_dataset::Splits::read(&dir.join(files::SPLITS))?;
    Ok((records, splits))
}

/// The maps the records name (shipped names or map files), or the map `over` for every record
/// (its name written into them).
pub fn load_maps(
    records: &mut [TrajectoryRecord],
    over: Option<&str>,
) -> Result<BTreeMap<String, Arc<Map>>, PredictError> {
    let mut maps = BTreeMap::new();
    if let Some(m) = over {
        let mut map = gracht_world::resolve_map(m, None)?;
        // Records of one map keep its name (`amsterdam-real`, not the file's `map`), so that
        // tables name the data's map.
        if let Some(first) = records.first().map(|r| r.map.clone())
            && !first.is_empty()
            && records.iter().all(|r| r.map == first)
        {
            map.name = first;
        }
        for r in records.iter_mut() {
            r.map.clone_from(&map.name);
        }
        maps.insert(map.name.clone(), Arc::new(map));
        return Ok(maps);
    }
    for r in records.iter() {
        if !maps.contains_key(&r.map) {
            let map = gracht_world::resolve_map(&r.map, None).map_err(|e| {
                PredictError::Data(format!(
                    "the records name map `{}`: {e} (give another map to use instead)",
                    r.map
                ))
            })?;
            maps.insert(r.map.clone(), Arc::new(map));
        }
    }
    Ok(maps)
}

/// Scales stored with the weights (`normalisation.json`): velocities (inputs and targets, and
/// the neighbours' relative velocities) are divided by `velocity_scale_mps`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalisation {
    /// RMS of the velocity components over the training tracks, m/s.
    pub velocity_scale_mps: f64,
}

impl Normalisation {
    /// The range a boat's RMS velocity can have, m/s; anything else is a damaged file.
    pub const VELOCITY_SCALE_RANGE_MPS: (f64, f64) = (0.01, 100.0);

    /// Refuses a scale no boat has (`path` names the file).
    pub fn validate(&self, path: &std::path::Path) -> Result<(), PredictError> {
        let (lo, hi) = Self::VELOCITY_SCALE_RANGE_MPS;
        let v = self.velocity_scale_mps;
        if !(v.is_finite() && (lo..=hi).contains(&v)) {
            return Err(PredictError::file(
                path,
                format!("velocity_scale_mps must be between {lo} and {hi} m/s, got {v}"),
            ));
        }
        Ok(())
    }
}

/// A map patch: map name, patch cell (see [`features::patch_cell`]) and heading bin (0 in the
/// world frame).
pub type PatchKey = (String, (i64, i64), u16);

/// One vessel's track on the grid with its per-step features.
#[derive(Clone, Debug)]
pub struct TrackData {
    pub experiment_id: u64,
    pub vessel_id: u32,
    pub map: String,
    pub track: GridTrack,
    /// `[len, 2]` scaled backward-difference velocities (step 0 has none: zero), world frame.
    pub vel: Vec<f32>,
    /// `[len, 5N]` interaction vectors, world frame.
    pub inter: Vec<f32>,
    /// Per step, the heading of the observed velocity (`None` when slower than
    /// `heading_min_speed_mps`), rad.
    pub heading: Vec<Option<f64>>,
    /// The recorded velocity at each grid step (`vx`, `vy` interpolated like the positions;
    /// aligned with `track.positions`), world frame, m/s.
    pub recorded: Vec<Vec2>,
    /// `[len, 2]` scaled observed velocities when they are not `vel` (`features.velocity =
    /// "recorded"`), world frame; empty otherwise.
    pub obs_vel: Vec<f32>,
}

impl TrackData {
    /// The observed velocity at global grid index `k`: recorded or backward difference
    /// (needs `k − 1`) as `cfg.velocity` says.
    pub fn observed_velocity(&self, k: i64, cfg: &FeatureConfig) -> Option<Vec2> {
        match cfg.velocity {
            VelocitySource::Difference => self.track.velocity(k, cfg.dt_s),
            VelocitySource::Recorded => {
                let j = k - self.track.k0;
                (j >= 0).then(|| self.recorded.get(j as usize).copied())?
            }
        }
    }
}

/// Tracks of a dataset, grouped by experiment and vessel, resampled onto the grid, with the
/// map embeddings their windows need.
#[derive(Clone, Debug, Default)]
pub struct Tracks {
    pub tracks: Vec<TrackData>,
    /// `[keys, E]` map embeddings (filled by [`Tracks::embed`]).
    pub emb_table: Vec<f32>,
    /// The row of `emb_table` of each patch.
    pub emb_index: HashMap<PatchKey, u32>,
}

/// Groups records by (experiment, vessel), sorts them by time and resamples each onto the grid.
/// Tracks too short for one window are dropped later, by [`Tracks::windows`]; only records of
/// the given experiments are used (`None`: all).
pub fn tracks_from_records(
    records: &[TrajectoryRecord],
    cfg: &FeatureConfig,
    experiments: Option<&[u64]>,
) -> Result<Tracks, PredictError> {
    let mut groups: BTreeMap<(u64, u32), Vec<&TrajectoryRecord>> = BTreeMap::new();
    for r in records {
        if experiments.is_some_and(|ids| !ids.contains(&r.experiment_id)) {
            continue;
        }
        if !(r.timestamp.is_finite() && r.x.is_finite() && r.y.is_finite()) {
            return Err(PredictError::Data(format!(
                "vessel {} of experiment {}: non-finite time or position at t = {}",
                r.vessel_id, r.experiment_id, r.timestamp
            )));
        }
        groups
            .entry((r.experiment_id, r.vessel_id))
            .or_default()
            .push(r);
    }
    let mut tracks = Vec::new();
    for ((experiment_id, vessel_id), mut rows) in groups {
        rows.sort_by(|a, b| a.timestamp.total_cmp(&b.timestamp));
        rows.dedup_by(|b, a| a.timestamp == b.timestamp);
        if let Some(r) = rows.iter().find(|r| r.map != rows[0].map) {
            return Err(PredictError::Data(format!(
                "vessel {vessel_id} of experiment {experiment_id} is on two maps ({} and {})",
                rows[0].map, r.map
            )));
        }
        if cfg.velocity == VelocitySource::Recorded
            && let Some(r) = rows
                .iter()
                .find(|r| !(r.vx.is_finite() && r.vy.is_finite()))
        {
            return Err(PredictError::Data(format!(
                "vessel {vessel_id} of experiment {experiment_id}: non-finite velocity (vx, vy) at t = {} (the model's features.velocity is `recorded`)",
                r.timestamp
            )));
        }
        let times: Vec<f64> = rows.iter().map(|r| r.timestamp).collect();
        let pos: Vec<Vec2> = rows.iter().map(|r| Vec2::new(r.x, r.y)).collect();
        let vel: Vec<Vec2> = rows
            .iter()
            .map(|r| Vec2::new(r.vx, r.vy))
            .map(|v| {
                if v.is_finite() {
                    v
                } else {
                    Vec2::new(0.0, 0.0)
                }
            })
            .collect();
        // The same timestamps give the same segments and grid steps.
        let recorded = features::resample(&times, &vel, cfg.dt_s, cfg.max_gap_s);
        let positions = features::resample(&times, &pos, cfg.dt_s, cfg.max_gap_s);
        for (track, rec) in positions.into_iter().zip(recorded) {
            debug_assert!(rec.k0 == track.k0 && rec.len() == track.len());
            tracks.push(TrackData {
                experiment_id,
                vessel_id,
                map: rows[0].map.clone(),
                track,
                vel: Vec::new(),
                inter: Vec::new(),
                heading: Vec::new(),
                recorded: rec.positions,
                obs_vel: Vec::new(),
            });
        }
    }
    Ok(Tracks {
        tracks,
        ..Default::default()
    })
}

/// A window: track index and the local index of its last observed step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WindowRef {
    pub track: u32,
    pub end: u32,
}

/// A batch in plain arrays (row-major), ready to become tensors.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    pub batch: usize,
    /// `[B, T_O, 2]`
    pub vel: Vec<f32>,
    /// `[B, T_O, E]`
    pub emb: Vec<f32>,
    /// `[B, T_O, 5N]`
    pub inter: Vec<f32>,
    /// `[B, T_O, T_H, 2]`: for each observed step, its next T_H scaled velocities.
    pub target: Vec<f32>,
    /// Each window's rotation (world → the window's frame; every vector above is in it).
    pub rotations: Vec<Rotation>,
}

impl Tracks {
    /// The RMS velocity component over all tracks (the normalisation of the training split).
    pub fn normalisation(&self, cfg: &FeatureConfig) -> Result<Normalisation, PredictError> {
        let (mut s, mut n) = (0.0f64, 0usize);
        for t in &self.tracks {
            for k in t.track.k0 + 1..t.track.k0 + t.track.len() as i64 {
                if let Some(v) = t.track.velocity(k, cfg.dt_s) {
                    s += v.x * v.x + v.y * v.y;
                    n += 2;
                }
            }
        }
        if n == 0 {
            return Err(PredictError::Data(
                "no velocities in the training tracks (every track shorter than two grid steps)"
                    .into(),
            ));
        }
        let rms = (s / n as f64).sqrt();
        Ok(Normalisation {
            velocity_scale_mps: if rms > 1e-3 { rms } else { 1.0 },
        })
    }

    /// Computes every track's velocities and interaction vectors (neighbours: the other
    /// vessels of the same experiment at the same grid instant).
    pub fn compute_features(&mut self, cfg: &FeatureConfig, norm: &Normalisation) {
        let dt = cfg.dt_s;
        let v = norm.velocity_scale_mps;
        let mut by_exp: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
        for (i, t) in self.tracks.iter().enumerate() {
            by_exp.entry(t.experiment_id).or_default().push(i);
        }
        let dim = cfg.interaction_dim();
        let mut buf = Vec::new();
        let mut others = Vec::new();
        for idx in by_exp.values() {
            for &i in idx {
                let t = &self.tracks[i];
                let len = t.track.len();
                let recorded = cfg.velocity == VelocitySource::Recorded;
                let mut vel = vec![0.0f32; len * 2];
                let mut obs_vel = vec![0.0f32; if recorded { len * 2 } else { 0 }];
                let mut inter = vec![0.0f32; len * dim];
                let mut heading = vec![None; len];
                for j in 0..len {
                    let k = t.track.k0 + j as i64;
                    let p = t.track.positions[j];
                    let diff_v = t.track.velocity(k, dt).unwrap_or(Vec2::new(0.0, 0.0));
                    vel[2 * j] = (diff_v.x / v) as f32;
                    vel[2 * j + 1] = (diff_v.y / v) as f32;
                    let ego_v = t.observed_velocity(k, cfg).unwrap_or(Vec2::new(0.0, 0.0));
                    if recorded {
                        obs_vel[2 * j] = (ego_v.x / v) as f32;
                        obs_vel[2 * j + 1] = (ego_v.y / v) as f32;
                    }
                    heading[j] = cfg.heading_of(ego_v);
                    others.clear();
                    for &o in idx {
                        let ot = &self.tracks[o];
                        if o == i || ot.vessel_id == t.vessel_id || ot.map != t.map {
                            continue;
                        }
                        if let (Some(op), Some(ov)) = (ot.track.at(k), ot.observed_velocity(k, cfg))
                        {
                            others.push(Neighbour {
                                id: ot.vessel_id as u64,
                                position: op,
                                velocity: ov,
                            });
                        }
                    }
                    features::interaction(cfg, v, p, ego_v, &mut others, &mut buf);
                    inter[j * dim..(j + 1) * dim].copy_from_slice(&buf);
                }
                let t = &mut self.tracks[i];
                t.vel = vel;
                t.obs_vel = obs_vel;
                t.inter = inter;
                t.heading = heading;
            }
        }
    }

    /// Every window (stride `stride` over end steps): the end `e` needs `e − T_O + 1 ≥ 1`
    /// (a velocity at the first observed step) and `e + T_H ≤ len − 1`.
    pub fn windows(&self, cfg: &FeatureConfig, stride: usize) -> Vec<WindowRef> {
        let mut out = Vec::new();
        for (ti, t) in self.tracks.iter().enumerate() {
            let len = t.track.len();
            if len < cfg.obs_steps + cfg.pred_steps + 1 {
                continue;
            }
            let mut e = cfg.obs_steps;
            while e + cfg.pred_steps < len {
                out.push(WindowRef {
                    track: ti as u32,
                    end: e as u32,
                });
                e += stride.max(1);
            }
        }
        out
    }

    /// Positions `(track, local step)` of every step that can appear in a window, for
    /// embedding: `(track, step, position)`.
    pub fn steps(&self) -> impl Iterator<Item = (usize, usize, Vec2)> + '_ {
        self.tracks.iter().enumerate().flat_map(|(ti, t)| {
            t.track
                .positions
                .iter()
                .enumerate()
                .map(move |(j, p)| (ti, j, *p))
        })
    }

    /// The maps every track refers to, from `maps`; an unknown map is an error naming it.
    pub fn check_maps(&self, maps: &BTreeMap<String, Arc<Map>>) -> Result<(), PredictError> {
        for t in &self.tracks {
            if !maps.contains_key(&t.map) {
                return Err(PredictError::Data(format!(
                    "vessel {} of experiment {} is on map `{}`, which is not loaded (loaded: {})",
                    t.vessel_id,
                    t.experiment_id,
                    t.map,
                    maps.keys().cloned().collect::<Vec<_>>().join(", ")
                )));
            }
        }
        Ok(())
    }

    /// The rotation of a window (see [`FeatureConfig::rotation`]; features must be computed).
    pub fn rotation(&self, cfg: &FeatureConfig, w: &WindowRef) -> Rotation {
        let t = &self.tracks[w.track as usize];
        let first = w.end as usize + 1 - cfg.obs_steps;
        cfg.rotation(t.heading[first..=w.end as usize].iter().copied())
    }

    /// The patch of step `s` of track `track` in a window of rotation `rot`.
    fn patch_key(&self, cfg: &FeatureConfig, track: usize, s: usize, rot: &Rotation) -> PatchKey {
        let t = &self.tracks[track];
        (
            t.map.clone(),
            features::patch_cell(t.track.positions[s], cfg),
            rot.bin,
        )
    }

    /// Assembles the batch of `windows`, each in its own frame (features and the windows'
    /// embeddings must be computed).
    pub fn batch(
        &self,
        cfg: &FeatureConfig,
        emb_dim: usize,
        windows: &[WindowRef],
    ) -> Result<Batch, PredictError> {
        let (to, th, id) = (cfg.obs_steps, cfg.pred_steps, cfg.interaction_dim());
        let b = windows.len();
        let mut out = Batch {
            batch: b,
            vel: Vec::with_capacity(b * to * 2),
            emb: Vec::with_capacity(b * to * emb_dim),
            inter: Vec::with_capacity(b * to * id),
            target: Vec::with_capacity(b * to * th * 2),
            rotations: Vec::with_capacity(b),
        };
        for w in windows {
            let ti = w.track as usize;
            let t = &self.tracks[ti];
            let rot = self.rotation(cfg, w);
            out.rotations.push(rot);
            let first = w.end as usize + 1 - to;
            for s in first..=w.end as usize {
                let at = out.vel.len();
                let obs = if t.obs_vel.is_empty() {
                    &t.vel
                } else {
                    &t.obs_vel
                };
                out.vel.extend_from_slice(&obs[2 * s..2 * s + 2]);
                rot.pairs_to_local(&mut out.vel[at..]);
                if emb_dim > 0 {
                    let key = self.patch_key(cfg, ti, s, &rot);
                    let row = *self.emb_index.get(&key).ok_or_else(|| {
                        PredictError::Data(format!(
                            "no map embedding for step {s} of vessel {} of experiment {} (the windows were not embedded)",
                            t.vessel_id, t.experiment_id
                        ))
                    })? as usize;
                    out.emb
                        .extend_from_slice(&self.emb_table[row * emb_dim..(row + 1) * emb_dim]);
                }
                let at = out.inter.len();
                out.inter.extend_from_slice(&t.inter[s * id..(s + 1) * id]);
                cfg.rotate_interaction(&rot, &mut out.inter[at..]);
                let at = out.target.len();
                out.target
                    .extend_from_slice(&t.vel[2 * (s + 1)..2 * (s + th + 1)]);
                rot.pairs_to_local(&mut out.target[at..]);
            }
        }
        Ok(out)
    }
}

/// Embeds `n` patches (`[n, P·P]`, row-major) with the encoder, 256 at a time: `[n, E]`.
pub fn embed_patches(
    encoder: &crate::model::MapEncoder,
    patches: &[f32],
    cells: usize,
    device: &burn::tensor::Device,
) -> Vec<f32> {
    use burn::tensor::{Tensor, TensorData};
    let per = cells * cells;
    let n = patches.len() / per.max(1);
    let mut out = Vec::new();
    let mut start = 0;
    while start < n {
        let m = (n - start).min(256);
        let x = Tensor::<4>::from_data(
            TensorData::new(
                patches[start * per..(start + m) * per].to_vec(),
                [m, 1, cells, cells],
            ),
            device,
        );
        let e = encoder.forward(x).into_data();
        out.extend(e.iter::<f32>());
        start += m;
    }
    out
}

impl Tracks {
    /// The patches `windows` need, distinct, in first-seen order. In the world frame every
    /// position of every track (patches do not depend on the window); in a heading frame each
    /// observed step of each window in the window's heading bin.
    pub fn patch_keys(&self, cfg: &FeatureConfig, windows: &[WindowRef]) -> Vec<PatchKey> {
        let mut seen = HashSet::new();
        let mut out = Vec::new();
        match cfg.frame {
            features::Frame::World => {
                for (ti, t) in self.tracks.iter().enumerate() {
                    for s in 0..t.track.len() {
                        let key = self.patch_key(cfg, ti, s, &Rotation::IDENTITY);
                        if seen.insert(key.clone()) {
                            out.push(key);
                        }
                    }
                }
            }
            features::Frame::Heading => {
                for w in windows {
                    let rot = self.rotation(cfg, w);
                    let first = w.end as usize + 1 - cfg.obs_steps;
                    for s in first..=w.end as usize {
                        let key = self.patch_key(cfg, w.track as usize, s, &rot);
                        if seen.insert(key.clone()) {
                            out.push(key);
                        }
                    }
                }
            }
        }
        out
    }

    /// Embeds the patches `windows` need that are not embedded yet ([`Tracks::patch_keys`]),
    /// 1024 at a time.
    pub fn embed(
        &mut self,
        encoder: &crate::model::MapEncoder,
        maps: &BTreeMap<String, Arc<Map>>,
        cfg: &FeatureConfig,
        emb_dim: usize,
        windows: &[WindowRef],
        device: &burn::tensor::Device,
    ) -> Result<(), PredictError> {
        self.check_maps(maps)?;
        let missing: Vec<PatchKey> = self
            .patch_keys(cfg, windows)
            .into_iter()
            .filter(|k| !self.emb_index.contains_key(k))
            .collect();
        let mut buf = Vec::new();
        for part in missing.chunks(1024) {
            let mut patches = Vec::with_capacity(part.len() * cfg.patch_len());
            for key in part {
                patches.extend_from_slice(patch_of(maps, cfg, key, &mut buf)?);
            }
            let e = embed_patches(encoder, &patches, cfg.patch_cells, device);
            let base = self.emb_table.len() / emb_dim.max(1);
            self.emb_table.extend_from_slice(&e);
            for (i, key) in part.iter().enumerate() {
                self.emb_index.insert(key.clone(), (base + i) as u32);
            }
        }
        Ok(())
    }
}

/// The occupancy patch of a key (see [`features::patch`]), in `buf`.
pub fn patch_of<'a>(
    maps: &BTreeMap<String, Arc<Map>>,
    cfg: &FeatureConfig,
    key: &PatchKey,
    buf: &'a mut Vec<f32>,
) -> Result<&'a [f32], PredictError> {
    let (map, cell, bin) = key;
    let m = maps
        .get(map)
        .ok_or_else(|| PredictError::Data(format!("map `{map}` is not loaded")))?;
    let rot = Rotation::of_bin(*bin, cfg.heading_bins);
    features::patch(
        m,
        features::patch_centre(*cell, cfg),
        &rot,
        cfg.patch_cells,
        cfg.patch_size_m,
        buf,
    );
    Ok(buf)
}
