//! Trajectory records as Parquet: the columns of the CSV log (`gracht_world::log::COLUMNS`) with
//! their natural types (f64, UInt32 vessel ids, UInt64 experiment ids, UTF-8 map names), Snappy
//! compressed. pandas and pyarrow read these files directly. Writing is deterministic: the same
//! records give the same bytes.

use crate::error::DatasetError;
use arrow_array::{
    Array, ArrayRef, Float32Array, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array,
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
///
/// Besides the types it writes, it takes what pandas and pyarrow write by default: any integer
/// type for `vessel_id` and `experiment_id` (non-negative, in range), `Float32` for the numbers,
/// `LargeUtf8` or `Utf8View` for `map`. `yaw_rate`, `goal_x` and `goal_y` may be left out (a
/// recorded track has no goal): a vessel's goal is then its last position in the file, and its
/// yaw rate the backward difference of its heading (the first row copying the second), as a
/// tracker would report it.
///
/// What it takes in is bounded: a regular file (not a FIFO or device) of at most
/// [`gracht_world::files::MAX_TRACK_FILE_BYTES`], at most
/// [`gracht_world::log::MAX_TRACK_ROWS`] rows, map names of at most
/// [`gracht_world::log::MAX_MAP_NAME_BYTES`]; the `map` column is read as a dictionary, so
/// that a small file of long repeated names is never expanded row by row.
pub fn read(path: &Path) -> Result<Vec<TrajectoryRecord>, DatasetError> {
    let reader = open_reader(path)?;
    let mut out = Vec::new();
    let (mut has_goal, mut has_yaw) = (true, true);
    for batch in reader {
        let batch = batch.map_err(|e| DatasetError::format(path, e.to_string()))?;
        let (goal, yaw) = append_batch(path, &batch, &mut out)?;
        has_goal &= goal;
        has_yaw &= yaw;
    }
    if !has_goal || !has_yaw {
        gracht_world::log::fill_track_columns(&mut out, !has_goal, !has_yaw);
    }
    Ok(out)
}

/// The file's batches, its size and rows checked and its `map` column read as a dictionary.
fn open_reader(
    path: &Path,
) -> Result<parquet::arrow::arrow_reader::ParquetRecordBatchReader, DatasetError> {
    use parquet::arrow::arrow_reader::{ArrowReaderMetadata, ArrowReaderOptions};
    let file = gracht_world::files::open_regular(path, gracht_world::files::MAX_TRACK_FILE_BYTES)?;
    let bad = |m: String| DatasetError::format(path, m);
    let meta = ArrowReaderMetadata::load(&file, ArrowReaderOptions::new())
        .map_err(|e| bad(format!("not a Parquet file: {e}")))?;
    let rows = meta.metadata().file_metadata().num_rows();
    if rows < 0 || rows as u64 > gracht_world::log::MAX_TRACK_ROWS as u64 {
        return Err(bad(format!(
            "{rows} rows, more than a track file may hold ({})",
            gracht_world::log::MAX_TRACK_ROWS
        )));
    }
    let fields: Vec<Field> = meta
        .schema()
        .fields()
        .iter()
        .map(|f| match f.data_type() {
            DataType::Utf8 | DataType::LargeUtf8 if f.name() == "map" => Field::new(
                f.name(),
                DataType::Dictionary(Box::new(DataType::Int32), Box::new(f.data_type().clone())),
                f.is_nullable(),
            ),
            _ => f.as_ref().clone(),
        })
        .collect();
    let meta = ArrowReaderMetadata::try_new(
        meta.metadata().clone(),
        ArrowReaderOptions::new().with_schema(Arc::new(Schema::new(fields))),
    )
    .map_err(|e| bad(format!("not a Parquet file: {e}")))?;
    let reader = ParquetRecordBatchReaderBuilder::new_with_metadata(file, meta)
        .build()
        .map_err(|e| bad(e.to_string()))?;
    Ok(reader)
}

/// Appends one batch's records to `out`; returns whether it has the goal and yaw-rate columns.
fn append_batch(
    path: &Path,
    batch: &RecordBatch,
    out: &mut Vec<TrajectoryRecord>,
) -> Result<(bool, bool), DatasetError> {
    let bad = |m: String| DatasetError::format(path, m);
    let row0 = out.len();
    let n = batch.num_rows();
    let col = |name: &str| -> Result<Option<&ArrayRef>, DatasetError> {
        let Some(c) = batch.column_by_name(name) else {
            return Ok(None);
        };
        if let Some(row) = (0..c.len()).find(|i| c.is_null(*i)) {
            return Err(bad(format!("column `{name}`, row {}: null", row0 + row)));
        }
        Ok(Some(c))
    };
    let need = |name: &str| -> Result<&ArrayRef, DatasetError> {
        col(name)?.ok_or_else(|| bad(format!("missing column `{name}`")))
    };
    let floats = |name: &str, c: &ArrayRef| -> Result<Vec<f64>, DatasetError> {
        let v: Vec<f64> = if let Some(a) = c.as_any().downcast_ref::<Float64Array>() {
            a.values().to_vec()
        } else if let Some(a) = c.as_any().downcast_ref::<Float32Array>() {
            a.values().iter().map(|v| *v as f64).collect()
        } else {
            return Err(bad(format!(
                "column `{name}` is {:?}, expected Float64 (or Float32)",
                c.data_type()
            )));
        };
        if let Some(row) = v.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!(
                "column `{name}`, row {}: non-finite value",
                row0 + row
            )));
        }
        Ok(v)
    };
    let f = |name: &str| floats(name, need(name)?);
    let opt = |name: &str| -> Result<Option<Vec<f64>>, DatasetError> {
        col(name)?.map(|c| floats(name, c)).transpose()
    };
    let ints = |name: &str, max: u64| -> Result<Vec<u64>, DatasetError> {
        let c = need(name)?;
        let v = integers(c).ok_or_else(|| {
            bad(format!(
                "column `{name}` is {:?}, expected an integer type",
                c.data_type()
            ))
        })?;
        if let Some(row) = v.iter().position(|x| *x < 0 || *x as u64 > max) {
            return Err(bad(format!(
                "column `{name}`, row {}: {} is not a valid id (0 to {max})",
                row0 + row,
                v[row]
            )));
        }
        Ok(v.into_iter().map(|x| x as u64).collect())
    };
    let (t, x, y, vx, vy, h) = (
        f("timestamp")?,
        f("x")?,
        f("y")?,
        f("vx")?,
        f("vy")?,
        f("heading")?,
    );
    let (r, gx, gy) = (opt("yaw_rate")?, opt("goal_x")?, opt("goal_y")?);
    if gx.is_some() != gy.is_some() {
        return Err(bad(
            "give both goal_x and goal_y, or neither (a goal is then each vessel's last position)"
                .into(),
        ));
    }
    let ids = ints("vessel_id", u32::MAX as u64)?;
    let exp = ints("experiment_id", i64::MAX as u64)?;
    let maps = strings(need("map")?).ok_or_else(|| {
        bad("column `map` is not a string column (Utf8, LargeUtf8 or Utf8View)".into())
    })?;
    if let Some(row) = (0..n).find(|i| maps.get(*i).len() > gracht_world::log::MAX_MAP_NAME_BYTES) {
        return Err(bad(format!(
            "column `map`, row {}: a map name of {} bytes (at most {})",
            row0 + row,
            maps.get(row).len(),
            gracht_world::log::MAX_MAP_NAME_BYTES
        )));
    }
    for i in 0..n {
        out.push(TrajectoryRecord {
            timestamp: t[i],
            vessel_id: ids[i] as u32,
            x: x[i],
            y: y[i],
            vx: vx[i],
            vy: vy[i],
            map: maps.get(i).to_string(),
            experiment_id: exp[i],
            heading: h[i],
            yaw_rate: r.as_ref().map_or(0.0, |r| r[i]),
            goal_x: gx.as_ref().map_or(0.0, |g| g[i]),
            goal_y: gy.as_ref().map_or(0.0, |g| g[i]),
        });
    }
    Ok((gx.is_some(), r.is_some()))
}

/// Any integer column's values (`None` for another type).
fn integers(c: &ArrayRef) -> Option<Vec<i128>> {
    use arrow_array::PrimitiveArray;
    use arrow_array::types::*;
    fn get<T: arrow_array::ArrowPrimitiveType>(c: &ArrayRef) -> Option<Vec<i128>>
    where
        T::Native: Into<i128>,
    {
        c.as_any()
            .downcast_ref::<PrimitiveArray<T>>()
            .map(|a| a.values().iter().map(|v| (*v).into()).collect())
    }
    get::<UInt32Type>(c)
        .or_else(|| get::<UInt64Type>(c))
        .or_else(|| get::<Int64Type>(c))
        .or_else(|| get::<Int32Type>(c))
        .or_else(|| get::<Int16Type>(c))
        .or_else(|| get::<Int8Type>(c))
        .or_else(|| get::<UInt16Type>(c))
        .or_else(|| get::<UInt8Type>(c))
}

/// A string column's values, without copying them.
enum Strings<'a> {
    Plain(&'a arrow_array::StringArray),
    Large(&'a arrow_array::LargeStringArray),
    View(&'a arrow_array::StringViewArray),
    /// Dictionary-encoded: each row's key into the values.
    Dict(Vec<usize>, Box<Strings<'a>>),
}

impl Strings<'_> {
    fn get(&self, i: usize) -> &str {
        match self {
            Strings::Plain(a) => a.value(i),
            Strings::Large(a) => a.value(i),
            Strings::View(a) => a.value(i),
            Strings::Dict(keys, values) => values.get(keys[i]),
        }
    }
}

/// Any string column's values (`None` for another type); a dictionary's keys are checked.
fn strings(c: &ArrayRef) -> Option<Strings<'_>> {
    use arrow_array::{DictionaryArray, LargeStringArray, StringViewArray, types::Int32Type};
    let any = c.as_any();
    if let Some(a) = any.downcast_ref::<StringArray>() {
        return Some(Strings::Plain(a));
    }
    if let Some(a) = any.downcast_ref::<LargeStringArray>() {
        return Some(Strings::Large(a));
    }
    if let Some(a) = any.downcast_ref::<StringViewArray>() {
        return Some(Strings::View(a));
    }
    let d = any.downcast_ref::<DictionaryArray<Int32Type>>()?;
    let values = strings(d.values())?;
    let len = d.values().len();
    let keys: Vec<usize> = d.keys().values().iter().map(|k| *k as usize).collect();
    if keys.iter().any(|k| *k >= len) {
        return None;
    }
    Some(Strings::Dict(keys, Box::new(values)))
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

    /// What pandas writes by default: Int64 ids, LargeUtf8 strings, Float32 where the frame had
    /// float32; a recorded track with no goal and no yaw rate.
    #[test]
    fn pandas_types_and_a_track_without_goal_or_yaw_rate_are_read() {
        use arrow_array::{Float32Array, Int64Array, LargeStringArray};
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("pandas.parquet");
        let write_batch = |cols: Vec<(&str, ArrayRef)>| {
            let fields: Vec<Field> = cols
                .iter()
                .map(|(n, a)| Field::new(*n, a.data_type().clone(), true))
                .collect();
            let batch = RecordBatch::try_new(
                Arc::new(Schema::new(fields)),
                cols.into_iter().map(|(_, a)| a).collect(),
            )
            .unwrap();
            let file = std::fs::File::create(&p).unwrap();
            let mut w = ArrowWriter::try_new(file, batch.schema(), None).unwrap();
            w.write(&batch).unwrap();
            w.close().unwrap();
        };
        // Vessel 3: three rows 1 s apart, turning 0.1 rad/s; vessel 4: one row.
        let f64s = |v: &[f64]| Arc::new(Float64Array::from(v.to_vec())) as ArrayRef;
        let base = |ids: ArrayRef| -> Vec<(&'static str, ArrayRef)> {
            vec![
                ("timestamp", f64s(&[0.0, 1.0, 2.0, 5.0])),
                ("vessel_id", ids),
                (
                    "x",
                    Arc::new(Float32Array::from(vec![0.0f32, 1.0, 2.0, 9.0])) as ArrayRef,
                ),
                ("y", f64s(&[0.0, 0.0, 0.5, 9.0])),
                ("vx", f64s(&[1.0, 1.0, 1.0, 0.0])),
                ("vy", f64s(&[0.0, 0.0, 0.5, 0.0])),
                (
                    "map",
                    Arc::new(LargeStringArray::from(vec!["real"; 4])) as ArrayRef,
                ),
                (
                    "experiment_id",
                    Arc::new(Int64Array::from(vec![0i64; 4])) as ArrayRef,
                ),
                ("heading", f64s(&[0.0, 0.1, 0.2, 1.0])),
            ]
        };
        write_batch(base(Arc::new(Int64Array::from(vec![3i64, 3, 3, 4]))));
        let r = read(&p).unwrap();
        assert_eq!(r.len(), 4);
        assert_eq!(r[0].vessel_id, 3);
        assert_eq!(r[3].vessel_id, 4);
        assert_eq!(r[1].x, 1.0);
        assert_eq!(r[0].map, "real");
        // The goal: each vessel's last position; the yaw rate: the heading's difference.
        assert_eq!((r[0].goal_x, r[0].goal_y), (2.0, 0.5));
        assert_eq!((r[3].goal_x, r[3].goal_y), (9.0, 9.0));
        for row in &r[..3] {
            assert!((row.yaw_rate - 0.1).abs() < 1e-12, "{row:?}");
        }
        // A negative id, or one goal column without the other, is named.
        write_batch(base(Arc::new(Int64Array::from(vec![3i64, -1, 3, 4]))));
        let e = read(&p).unwrap_err().to_string();
        assert!(e.contains("vessel_id") && e.contains("row 1"), "{e}");
        let mut cols = base(Arc::new(Int64Array::from(vec![3i64, 3, 3, 4])));
        cols.push(("goal_x", f64s(&[1.0; 4])));
        write_batch(cols);
        let e = read(&p).unwrap_err().to_string();
        assert!(e.contains("goal_x and goal_y"), "{e}");
    }

    /// A small file whose `map` column repeats one 50 kB name 200 000 times (10 GB expanded) is
    /// refused naming the row, without expanding it; so is a file that does not say it is
    /// dictionary-encoded (as pandas writes it).
    #[test]
    fn long_repeated_map_names_are_refused_without_expanding_them() {
        use arrow_array::{DictionaryArray, types::Int32Type};
        use parquet::arrow::arrow_writer::ArrowWriterOptions;
        let dir = tempfile::tempdir().unwrap();
        let n = 200_000;
        let name = "m".repeat(50_000);
        for skip_arrow_schema in [false, true] {
            let keys = arrow_array::Int32Array::from(vec![0; n]);
            let values = Arc::new(StringArray::from(vec![name.as_str()]));
            let map: ArrayRef =
                Arc::new(DictionaryArray::<Int32Type>::try_new(keys, values).unwrap());
            let f = |v: f64| Arc::new(Float64Array::from(vec![v; n])) as ArrayRef;
            let fields: Vec<Field> = COLUMNS
                .iter()
                .map(|c| {
                    let t = if *c == "map" {
                        DataType::Dictionary(Box::new(DataType::Int32), Box::new(DataType::Utf8))
                    } else {
                        data_type(c)
                    };
                    Field::new(*c, t, false)
                })
                .collect();
            let columns: Vec<ArrayRef> = COLUMNS
                .iter()
                .map(|c| match *c {
                    "map" => map.clone(),
                    "vessel_id" => Arc::new(UInt32Array::from(vec![1; n])) as ArrayRef,
                    "experiment_id" => Arc::new(UInt64Array::from(vec![1; n])) as ArrayRef,
                    _ => f(0.5),
                })
                .collect();
            let batch = RecordBatch::try_new(Arc::new(Schema::new(fields)), columns).unwrap();
            let path = dir.path().join(format!("long-{skip_arrow_schema}.parquet"));
            let file = std::fs::File::create(&path).unwrap();
            let options = ArrowWriterOptions::new().with_skip_arrow_metadata(skip_arrow_schema);
            let mut w = ArrowWriter::try_new_with_options(file, batch.schema(), options).unwrap();
            w.write(&batch).unwrap();
            w.close().unwrap();
            assert!(std::fs::metadata(&path).unwrap().len() < 2_000_000);
            let e = read(&path).unwrap_err().to_string();
            assert!(
                e.contains("column `map`, row 0: a map name of 50000 bytes"),
                "{skip_arrow_schema}: {e}"
            );
        }
    }
}
