//! Trajectory logs in the dataset format (`docs/trajectory-schema.md`): one row per vessel per frame at 10 Hz, CSV with
//! a header. Floats are written in Rust's shortest round-trip form, so reading a log back gives the
//! same bits.

use crate::error::WorldError;
use crate::sim::{AgentId, World};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One vessel at one instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryRecord {
    /// Time, s; unique across experiments in a dataset (each experiment gets its own offset).
    pub timestamp: f64,
    /// Vessel id; unique across experiments in a dataset.
    pub vessel_id: AgentId,
    /// East position, m.
    pub x: f64,
    /// North position, m.
    pub y: f64,
    /// East velocity (world frame), m/s.
    pub vx: f64,
    /// North velocity (world frame), m/s.
    pub vy: f64,
    /// Map name.
    pub map: String,
    pub experiment_id: u64,
    /// Heading, rad, counter-clockwise from east.
    pub heading: f64,
    /// Yaw rate, rad/s, counter-clockwise positive.
    pub yaw_rate: f64,
    pub goal_x: f64,
    pub goal_y: f64,
}

impl TrajectoryRecord {
    /// The vessel state this row records.
    pub fn state(&self) -> crate::vessel::VesselState {
        crate::vessel::VesselState {
            x: self.x,
            y: self.y,
            heading: self.heading,
            vx: self.vx,
            vy: self.vy,
            yaw_rate: self.yaw_rate,
        }
    }
}

/// The column names, in order.
pub const COLUMNS: [&str; 12] = [
    "timestamp",
    "vessel_id",
    "x",
    "y",
    "vx",
    "vy",
    "map",
    "experiment_id",
    "heading",
    "yaw_rate",
    "goal_x",
    "goal_y",
];

/// Writes records as CSV with a header, through a temporary file and a rename.
pub fn write_csv(path: &Path, records: &[TrajectoryRecord]) -> Result<(), WorldError> {
    crate::files::write_atomic_with(path, |out| {
        let mut w = csv::Writer::from_writer(out);
        for r in records {
            w.serialize(r).map_err(std::io::Error::other)?;
        }
        w.flush()
    })
}

/// The most rows a track file (CSV or Parquet) may hold: 30 million, three times the paper's
/// whole dataset (about 4 GB in memory).
pub const MAX_TRACK_ROWS: usize = 30_000_000;
/// The longest map name (or path) a track row may carry.
pub const MAX_MAP_NAME_BYTES: usize = 1024;

/// Reads a CSV log; a malformed row is an error naming the file and line. Bounded as every
/// reader of tracks: a regular file of at most [`crate::files::MAX_TRACK_FILE_BYTES`],
/// [`MAX_TRACK_ROWS`] rows and map names of [`MAX_MAP_NAME_BYTES`].
pub fn read_csv(path: &Path) -> Result<Vec<TrajectoryRecord>, WorldError> {
    let file = crate::files::open_regular(path, crate::files::MAX_TRACK_FILE_BYTES)?;
    let mut r = csv::Reader::from_reader(std::io::BufReader::new(file));
    let headers = r.headers().map_err(|e| csv_err(path, e))?.clone();
    let has = |c: &str| headers.iter().any(|h| h == c);
    let missing: Vec<&str> = COLUMNS
        .iter()
        .copied()
        .filter(|c| !OPTIONAL_COLUMNS.contains(c) && !has(c))
        .collect();
    if !missing.is_empty() {
        return Err(WorldError::Parse {
            origin: format!("{}: line 1", path.display()),
            message: format!(
                "missing column(s): {} (docs/trajectory-schema.md)",
                missing.join(", ")
            ),
        });
    }
    let (has_goal, has_yaw) = (has("goal_x") && has("goal_y"), has("yaw_rate"));
    if has("goal_x") != has("goal_y") {
        return Err(WorldError::Parse {
            origin: format!("{}: line 1", path.display()),
            message: "give both goal_x and goal_y, or neither (a goal is then each vessel's last position)".into(),
        });
    }
    let mut out = Vec::new();
    for row in r.deserialize::<CsvRow>() {
        let row = row.map_err(|e| csv_err(path, e))?;
        let rec = TrajectoryRecord {
            timestamp: row.timestamp,
            vessel_id: row.vessel_id,
            x: row.x,
            y: row.y,
            vx: row.vx,
            vy: row.vy,
            map: row.map,
            experiment_id: row.experiment_id,
            heading: row.heading,
            yaw_rate: row.yaw_rate.unwrap_or(0.0),
            goal_x: row.goal_x.unwrap_or(0.0),
            goal_y: row.goal_y.unwrap_or(0.0),
        };
        let finite = [
            rec.timestamp,
            rec.x,
            rec.y,
            rec.vx,
            rec.vy,
            rec.heading,
            rec.yaw_rate,
            rec.goal_x,
            rec.goal_y,
        ];
        if finite.iter().any(|v| !v.is_finite()) {
            return Err(WorldError::Parse {
                origin: format!("{}: line {}", path.display(), out.len() + 2),
                message: "non-finite number".into(),
            });
        }
        if rec.map.len() > MAX_MAP_NAME_BYTES {
            return Err(WorldError::Parse {
                origin: format!("{}: line {}", path.display(), out.len() + 2),
                message: format!(
                    "a map name of {} bytes (at most {MAX_MAP_NAME_BYTES})",
                    rec.map.len()
                ),
            });
        }
        if out.len() == MAX_TRACK_ROWS {
            return Err(WorldError::Parse {
                origin: format!("{}: line {}", path.display(), out.len() + 2),
                message: format!("more rows than a track file may hold ({MAX_TRACK_ROWS})"),
            });
        }
        out.push(rec);
    }
    if !has_goal || !has_yaw {
        fill_track_columns(&mut out, !has_goal, !has_yaw);
    }
    Ok(out)
}

/// The columns a trajectory file may leave out (a recorded track has no goal): filled per track
/// by [`fill_track_columns`].
pub const OPTIONAL_COLUMNS: [&str; 3] = ["yaw_rate", "goal_x", "goal_y"];

/// One CSV row, the optional columns optional.
#[derive(Deserialize)]
struct CsvRow {
    timestamp: f64,
    vessel_id: AgentId,
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    map: String,
    experiment_id: u64,
    heading: f64,
    #[serde(default)]
    yaw_rate: Option<f64>,
    #[serde(default)]
    goal_x: Option<f64>,
    #[serde(default)]
    goal_y: Option<f64>,
}

/// Fills the columns a file left out, per vessel track (experiment and vessel, in time order):
/// the goal as the track's last position, the yaw rate as the heading's backward difference
/// (wrapped; the first row copies the second).
pub fn fill_track_columns(records: &mut [TrajectoryRecord], goal: bool, yaw: bool) {
    let mut tracks: std::collections::BTreeMap<(u64, u32), Vec<usize>> = Default::default();
    for (i, r) in records.iter().enumerate() {
        tracks
            .entry((r.experiment_id, r.vessel_id))
            .or_default()
            .push(i);
    }
    for rows in tracks.values_mut() {
        rows.sort_by(|a, b| records[*a].timestamp.total_cmp(&records[*b].timestamp));
        if goal && let Some(&last) = rows.last() {
            let (gx, gy) = (records[last].x, records[last].y);
            for &i in rows.iter() {
                records[i].goal_x = gx;
                records[i].goal_y = gy;
            }
        }
        if yaw {
            for k in 1..rows.len() {
                let (a, b) = (&records[rows[k - 1]], &records[rows[k]]);
                let dt = b.timestamp - a.timestamp;
                let dh = crate::geometry::wrap_angle(b.heading - a.heading);
                records[rows[k]].yaw_rate = if dt > 0.0 { dh / dt } else { 0.0 };
            }
            if rows.len() > 1 {
                records[rows[0]].yaw_rate = records[rows[1]].yaw_rate;
            }
        }
    }
}

fn csv_err(path: &Path, e: csv::Error) -> WorldError {
    let line = e
        .position()
        .map(|p| format!(": line {}", p.line()))
        .unwrap_or_default();
    WorldError::Parse {
        origin: format!("{}{line}", path.display()),
        message: e.to_string(),
    }
}

/// Records every active vessel at every frame (including the initial one and
/// the one in which it arrives).
#[derive(Clone, Debug, Default)]
pub struct TrajectoryRecorder {
    pub experiment_id: u64,
    /// Added to the simulation time, s (to make timestamps unique across experiments).
    pub time_offset_s: f64,
    /// Added to the vessel ids.
    pub id_offset: AgentId,
    pub records: Vec<TrajectoryRecord>,
}

impl TrajectoryRecorder {
    pub fn new(experiment_id: u64, time_offset_s: f64, id_offset: AgentId) -> Self {
        Self {
            experiment_id,
            time_offset_s,
            id_offset,
            records: Vec::new(),
        }
    }

    /// Records the active vessels of `world` now (call at the start and after every step).
    pub fn record(&mut self, world: &World) {
        // Active vessels, and those that arrived or collided at this very step: a vessel's last
        // row is the state in which it reached its goal (or touched).
        let now = world.time_s;
        let recorded = |v: &&crate::sim::SimVessel| match v.status {
            crate::sim::VesselStatus::Active => true,
            crate::sim::VesselStatus::Done { time_s } => (time_s - now).abs() < 1e-9,
            crate::sim::VesselStatus::Collided => world.is_over(),
        };
        for v in world.vessels.iter().filter(recorded) {
            self.records.push(TrajectoryRecord {
                timestamp: self.time_offset_s + world.time_s,
                vessel_id: self.id_offset + v.id,
                x: v.state.x,
                y: v.state.y,
                vx: v.state.vx,
                vy: v.state.vy,
                map: world.map.name.clone(),
                experiment_id: self.experiment_id,
                heading: v.state.heading,
                yaw_rate: v.state.yaw_rate,
                goal_x: v.goal.x,
                goal_y: v.goal.y,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_lossless() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("log.csv");
        let recs: Vec<TrajectoryRecord> = (0..50)
            .map(|i| {
                let f = i as f64;
                TrajectoryRecord {
                    timestamp: f * 0.1 + 1e-13,
                    vessel_id: i % 3,
                    x: (f * 1.234_567_891_234).sin() * 100.0,
                    y: 1.0 / (f + 3.0),
                    vx: -f * 1e-7,
                    vy: std::f64::consts::PI * f,
                    map: "prinsengracht".into(),
                    experiment_id: 7,
                    heading: -2.999_999_999_999,
                    yaw_rate: 1e-300,
                    goal_x: 12.5,
                    goal_y: f64::MIN_POSITIVE,
                }
            })
            .collect();
        write_csv(&p, &recs).unwrap();
        let back = read_csv(&p).unwrap();
        assert_eq!(back, recs);
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with(&COLUMNS.join(",")));
    }

    #[test]
    fn malformed_row_names_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.csv");
        let header = COLUMNS.join(",");
        std::fs::write(
            &p,
            format!("{header}\n0.0,1,0,0,0,0,m,0,0,0,1,1\n0.1,1,zero,0,0,0,m,0,0,0,1,1\n"),
        )
        .unwrap();
        let e = read_csv(&p).unwrap_err().to_string();
        assert!(e.contains("bad.csv") && e.contains("line 3"), "{e}");
        std::fs::write(&p, "timestamp,x\n0.0,1\n").unwrap();
        let e = read_csv(&p).unwrap_err().to_string();
        assert!(
            e.contains("missing column") && e.contains("vessel_id"),
            "{e}"
        );
    }

    #[test]
    fn a_track_without_yaw_rate_or_goal_columns_gets_them_per_track() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("track.csv");
        std::fs::write(
            &p,
            "timestamp,vessel_id,x,y,vx,vy,map,experiment_id,heading\n\
             0,1,0,0,1,0,m,0,0.0\n1,1,1,0,1,0,m,0,0.1\n2,1,2,0,1,0,m,0,0.3\n\
             0,2,5,5,0,0,m,0,1.0\n",
        )
        .unwrap();
        let r = read_csv(&p).unwrap();
        assert_eq!(r.len(), 4);
        // Goal: each track's last position; yaw rate: the heading's backward difference.
        assert_eq!((r[0].goal_x, r[0].goal_y), (2.0, 0.0));
        assert_eq!((r[3].goal_x, r[3].goal_y), (5.0, 5.0));
        assert!((r[2].yaw_rate - 0.2).abs() < 1e-12 && (r[0].yaw_rate - 0.1).abs() < 1e-12);
        // One goal column without the other is refused.
        std::fs::write(
            &p,
            "timestamp,vessel_id,x,y,vx,vy,map,experiment_id,heading,goal_x\n0,1,0,0,1,0,m,0,0,3\n",
        )
        .unwrap();
        let e = read_csv(&p).unwrap_err().to_string();
        assert!(e.contains("goal_x and goal_y"), "{e}");
    }
}
