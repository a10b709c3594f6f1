//! Mixed traffic on the experiments' side: reading the recorded tracks a scenario file replays
//! (any trajectory file in the dataset schema: the dataset's Parquet or a run's CSV).

use gracht_world::WorldError;
use gracht_world::log::TrajectoryRecord;
use std::path::Path;

/// A track reader for [`gracht_world::ScenarioFile::scenario`]: `.parquet` (the dataset's
/// `trajectories.parquet`) or `.csv` (a run's `trajectory.csv`), relative to `base` (the scenario
/// file's folder) unless absolute.
pub fn track_reader(
    base: &Path,
) -> impl FnMut(&str) -> Result<Vec<TrajectoryRecord>, WorldError> + '_ {
    move |path: &str| {
        let p = base.join(path);
        match p.extension().and_then(|e| e.to_str()) {
            Some("parquet") => gracht_dataset::parquet::read(&p).map_err(|e| WorldError::Parse {
                origin: p.display().to_string(),
                message: e.to_string(),
            }),
            Some("csv") => gracht_world::log::read_csv(&p),
            _ => Err(WorldError::Parse {
                origin: p.display().to_string(),
                message:
                    "a track file is a trajectory file in the dataset schema: .parquet or .csv"
                        .into(),
            }),
        }
    }
}
