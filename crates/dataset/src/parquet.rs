//! Trajectory records as Parquet: the columns of the CSV log (`gracht_world::log::COLUMNS`) with
//! their natural types (f64, UInt32 vessel ids, UInt64 experiment ids, UTF-8 map names), Snappy
//! compressed. pandas and pyarrow read these files directly. Writing is deterministic: the same
//! records give the same bytes.

use crate::error::DatasetError;
use arrow_array::{
    Array, ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use gracht_world::log::{COLUMNS, TrajectoryRecord};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use std::path::Path;
use std::sync::Arc;

fn data_type(column: &str) -> DataType {
    match column {
        "vessel_id" => DataType::UInt32,
        "experiment_id" => DataType::UInt64,
        "map" => DataType::Utf8,
        _ => DataType::Float64,
    }
}

/// The schema every dataset file has.
pub fn schema() -> Schema {
    Schema::new(
        COLUMNS
            .iter()
            .map(|c| Field::new(*c, data_type(c), false))
            .collect::<Vec<_>>(),
    )
}

fn batch(records: &[TrajectoryRecord]) -> Result<RecordBatch, arrow_schema::ArrowError> {
    let f64s = |f: fn(&TrajectoryRecord) -> f64| {
        Arc::new(Float64Array::from_iter_values(records.iter().map(f))) as ArrayRef
    };
    let columns: Vec<ArrayRef> = vec![
        f64s(|r| r.timestamp),
        Arc::new(UInt32Array::from_iter_values(
            records.iter().map(|r| r.vessel_id),
        )),
        f64s(|r| r.x),
        f64s(|r| r.y),
        f64s(|r| r.vx),
        f64s(|r| r.vy),
        Arc::new(StringArray::from_iter_values(
            records.iter().map(|r| r.map.as_str()),
        )),
        Arc::new(UInt64Array::from_iter_values(
            records.iter().map(|r| r.experiment_id),
        )),
        f64s(|r| r.heading),
        f64s(|r| r.yaw_rate),
        f64s(|r| r.goal_x),
        f64s(|r| r.goal_y),
    ];
    RecordBatch::try_new(Arc::new(schema()), columns)
}

/// Writes records batch by batch into one file, through a temporary file renamed at the end. A
/// writer that fails or is dropped before [`StreamWriter::finish`] removes its temporary file.
pub struct StreamWriter {
    path: std::path::PathBuf,
    tmp: std::path::PathBuf,
    writer: Option<ArrowWriter<std::fs::File>>,
}

impl Drop for StreamWriter {
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl std::fmt::Debug for StreamWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StreamWriter")
            .field("path", &self.path)
            .finish()
    }
}

impl StreamWriter {
    pub fn create(path: &Path) -> Result<Self, DatasetError> {
        let tmp = gracht_world::files::temporary_path(path);
        let file = std::fs::File::create(&tmp).map_err(|e| DatasetError::io(&tmp, e))?;
        if let Err(e) = gracht_world::files::injected_fault(path) {
            let _ = std::fs::remove_file(&tmp);
            return Err(DatasetError::io(path, e));
        }
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .build();
        let writer = match ArrowWriter::try_new(file, Arc::new(schema()), Some(props)) {
            Ok(w) => w,
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                return Err(DatasetError::format(
                    path,
                    format!("cannot write Parquet: {e}"),
                ));
            }
        };
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            writer: Some(writer),
        })
    }

    pub fn write(&mut self, records: &[TrajectoryRecord]) -> Result<(), DatasetError> {
        let err = |e: &dyn std::fmt::Display| {
            DatasetError::format(&self.path, format!("cannot write Parquet: {e}"))
        };
        let b = batch(records).map_err(|e| err(&e))?;
        match self.writer.as_mut() {
            Some(w) => w.write(&b).map_err(|e| err(&e)),
            None => Err(err(&"the writer is finished")),
        }
    }

    pub fn finish(mut self) -> Result<(), DatasetError> {
        let Some(w) = self.writer.take() else {
            return Err(DatasetError::format(&self.path, "the writer is finished"));
        };
        let done = w
            .close()
            .map_err(|e| DatasetError::format(&self.path, format!("cannot write Parquet: {e}")))
            .and_then(|_| {
                std::fs::rename(&self.tmp, &self.path).map_err(|e| DatasetError::io(&self.path, e))
            });
        if done.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        done
    }
}

/// Writes `records` to `path` (through a temporary file and a rename).
pub fn write(path: &Path, records: &[TrajectoryRecord]) -> Result<(), DatasetError> {
    let mut w = StreamWriter::create(path)?;
    w.write(records)?;
    w.finish()
}

/// Reads a dataset file. A missing column, a column of the wrong type, a null or a non-finite
/// number is an error naming the file, the column and the row (0-based, over the whole file).
pub fn read(path: &Path) -> Result<Vec<TrajectoryRecord>, DatasetError> {
    let file = std::fs::File::open(path).map_err(|e| DatasetError::io(path, e))?;
    let bad = |m: String| DatasetError::format(path, m);
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| bad(format!("not a Parquet file: {e}")))?
        .build()
        .map_err(|e| bad(e.to_string()))?;
    let mut out = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| bad(e.to_string()))?;
        let row0 = out.len();
        let col = |name: &str| -> Result<&ArrayRef, DatasetError> {
            let c = batch
                .column_by_name(name)
                .ok_or_else(|| bad(format!("missing column `{name}`")))?;
            if c.data_type() != &data_type(name) {
                return Err(bad(format!(
                    "column `{name}` is {:?}, expected {:?}",
                    c.data_type(),
                    data_type(name)
                )));
            }
            if let Some(row) = (0..c.len()).find(|i| c.is_null(*i)) {
                return Err(bad(format!("column `{name}`, row {}: null", row0 + row)));
            }
            Ok(c)
        };
        let f = |name: &str| -> Result<Float64Array, DatasetError> {
            let a = col(name)?
                .as_any()
                .downcast_ref::<Float64Array>()
                .cloned()
                .ok_or_else(|| bad(format!("column `{name}` is not f64")))?;
            if let Some(row) = a.values().iter().position(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "column `{name}`, row {}: non-finite value",
                    row0 + row
                )));
            }
            Ok(a)
        };
        let (t, x, y, vx, vy, h, r, gx, gy) = (
            f("timestamp")?,
            f("x")?,
            f("y")?,
            f("vx")?,
            f("vy")?,
            f("heading")?,
            f("yaw_rate")?,
            f("goal_x")?,
            f("goal_y")?,
        );
        let ids = col("vessel_id")?
            .as_any()
            .downcast_ref::<UInt32Array>()
            .cloned()
            .ok_or_else(|| bad("vessel_id is not u32".into()))?;
        let exp = col("experiment_id")?
            .as_any()
            .downcast_ref::<UInt64Array>()
            .cloned()
            .ok_or_else(|| bad("experiment_id is not u64".into()))?;
        let maps = col("map")?
            .as_any()
            .downcast_ref::<StringArray>()
            .cloned()
            .ok_or_else(|| bad("map is not a string".into()))?;
        for i in 0..batch.num_rows() {
            out.push(TrajectoryRecord {
                timestamp: t.value(i),
                vessel_id: ids.value(i),
                x: x.value(i),
                y: y.value(i),
                vx: vx.value(i),
                vy: vy.value(i),
                map: maps.value(i).to_string(),
                experiment_id: exp.value(i),
                heading: h.value(i),
                yaw_rate: r.value(i),
                goal_x: gx.value(i),
                goal_y: gy.value(i),
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(i: u32) -> TrajectoryRecord {
        TrajectoryRecord {
            timestamp: 10_000.0 + i as f64 * 0.1,
            vessel_id: 7 + i % 2,
            x: 1.0 / (i as f64 + 3.0),
            y: -2.5,
            vx: 0.1,
            vy: 1e-300,
            map: "prinsengracht".into(),
            experiment_id: 1,
            heading: 3.0,
            yaw_rate: -0.01,
            goal_x: 4.0,
            goal_y: 5.0,
        }
    }

    #[test]
    fn round_trip_is_lossless_and_deterministic() {
        let dir = tempfile::tempdir().unwrap();
        let recs: Vec<_> = (0..100).map(rec).collect();
        let (a, b) = (dir.path().join("a.parquet"), dir.path().join("b.parquet"));
        write(&a, &recs).unwrap();
        write(&b, &recs).unwrap();
        assert_eq!(read(&a).unwrap(), recs);
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    }

    #[test]
    fn malformed_files_name_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.parquet");
        std::fs::write(&p, b"not parquet").unwrap();
        let e = read(&p).unwrap_err().to_string();
        assert!(e.contains("bad.parquet") && e.contains("Parquet"), "{e}");
        let mut recs: Vec<_> = (0..10).map(rec).collect();
        recs[6].x = f64::NAN;
        write(&p, &recs).unwrap();
        let e = read(&p).unwrap_err().to_string();
        assert!(e.contains("column `x`, row 6"), "{e}");
    }
}
