//! The study's table: rows to Apache Parquet (through Arrow) and CSV, and Parquet back to rows. Every
//! file is written whole or not at all ([`lsms_model::files::write_whole`]).

use crate::run::{col, value_columns, RunRow};
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// Key of the study description in a Parquet file's key-value metadata.
pub const META_KEY: &str = "lsms.montecarlo";

/// Version of the table's layout (a change of columns changes it).
pub const FORMAT: &str = "lsms-montecarlo/3";

/// What a table holds: the study it belongs to and, for a part, which shard.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyMeta {
    /// [`FORMAT`].
    pub format: String,
    /// The study's seed.
    pub seed: u64,
    /// Runs in the whole study.
    pub runs: u64,
    /// What every run flies (`all`, `shoulder@0.5`, `file:NAME`).
    pub reference: String,
    /// The cable geometry the controller believes in (`point`, `sheave`).
    pub model: String,
    /// The crane's name and a hash of its URDF model.
    pub crane: String,
    /// The dispersions, as JSON.
    pub dispersions: serde_json::Value,
    /// The control law every run flies (`paper`, `l1`, `integral`).
    #[serde(default = "paper")]
    pub law: String,
    /// That law with its parameters, as the reports print it (`l1 (a_s 5 1/s, C(s) 0.1 Hz,
    /// motor-limited)`).
    #[serde(default = "paper")]
    pub law_parameters: String,
    /// The estimator every run's law acts through (`none`, `ukf`, `hybrid`, with its options).
    #[serde(default = "none")]
    pub estimator: String,
    /// `[I, N]` for part I of N; absent for a whole study.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<[u64; 2]>,
    /// The command that computes a shard, with `{I}` where the shard index goes (merge prints it
    /// for missing shards); absent for a whole study.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard_command: Option<String>,
}

/// 64-bit FNV-1a of bytes (the `fnv` crate's hasher): the crane's identity in a study's metadata.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    use std::hash::Hasher;
    let mut h = fnv::FnvHasher::default();
    h.write(bytes);
    h.finish()
}

impl StudyMeta {
    /// The metadata of the whole `study` (no shard), whose nominal crane was read from the URDF
    /// text `urdf`: the command line's and the Python package's studies describe themselves alike.
    pub fn of(study: &crate::Study, urdf: &str) -> StudyMeta {
        let (law, estimation) = study.loop_kind();
        StudyMeta {
            format: FORMAT.into(),
            seed: study.seed,
            runs: study.runs,
            reference: study.reference.key(),
            model: study.cables().key().into(),
            crane: format!(
                "{} urdf-fnv1a:{:016x}",
                study.crane.name,
                fnv1a(urdf.as_bytes())
            ),
            dispersions: serde_json::to_value(study.dispersions)
                .expect("the dispersions serialize (plain numbers and strings)"),
            law: law.key().into(),
            law_parameters: study.law_description(),
            estimator: estimation.describe(),
            shard: None,
            shard_command: None,
        }
    }
}

fn paper() -> String {
    "paper".into()
}

fn none() -> String {
    "none".into()
}

impl StudyMeta {
    /// The same study without its shard fields (what parts must agree on).
    pub fn whole(&self) -> StudyMeta {
        StudyMeta {
            shard: None,
            shard_command: None,
            ..self.clone()
        }
    }
}

/// Why a table could not be written or read.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct TableError {
    /// The file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

fn err(path: &Path, m: impl std::fmt::Display) -> TableError {
    TableError {
        path: path.display().to_string(),
        message: m.to_string(),
    }
}

/// The fixed columns before the f64 ones: name, meaning.
pub const FIXED_COLUMNS: [(&str, &str); 7] = [
    (
        "run",
        "run id k (the run depends on the study seed and k only)",
    ),
    (
        "twin_seed",
        "drawn: seed of the twin's sensor noise and speed-error phases",
    ),
    ("error", "why the run failed; empty when it flew to the end"),
    ("slack_steps", "result: physics steps with a slack cable"),
    (
        "theorem1_met",
        "result: Theorem 1's conditions (Eq. 37) hold",
    ),
    (
        "theorem2_met",
        "result: Theorem 2's conditions (Eq. 39, 40) hold",
    ),
    (
        "inside_bound",
        "result: the run flew and max |e0|, max ‖(e1, e2)‖ are within both bounds",
    ),
];

/// Every column (name, meaning), fixed then f64, in table order.
pub fn columns() -> Vec<(String, String)> {
    FIXED_COLUMNS
        .iter()
        .map(|(n, d)| (n.to_string(), d.to_string()))
        .chain(value_columns())
        .collect()
}

fn schema() -> Arc<Schema> {
    let mut fields = vec![
        Field::new("run", DataType::UInt64, false),
        Field::new("twin_seed", DataType::UInt64, false),
        Field::new("error", DataType::Utf8, false),
        Field::new("slack_steps", DataType::UInt64, false),
        Field::new("theorem1_met", DataType::Boolean, false),
        Field::new("theorem2_met", DataType::Boolean, false),
        Field::new("inside_bound", DataType::Boolean, false),
    ];
    for (name, _) in value_columns() {
        fields.push(Field::new(name, DataType::Float64, false));
    }
    Arc::new(Schema::new(fields))
}

fn batch(rows: &[RunRow]) -> Result<RecordBatch, String> {
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.run))),
        Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|r| r.twin_seed),
        )),
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.error.as_str()),
        )),
        Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|r| r.slack_steps),
        )),
        Arc::new(BooleanArray::from_iter(
            rows.iter().map(|r| Some(r.theorem1_met)),
        )),
        Arc::new(BooleanArray::from_iter(
            rows.iter().map(|r| Some(r.theorem2_met)),
        )),
        Arc::new(BooleanArray::from_iter(
            rows.iter().map(|r| Some(r.inside_bound)),
        )),
    ];
    for i in 0..col::N {
        cols.push(Arc::new(Float64Array::from_iter_values(
            rows.iter().map(|r| r.values[i]),
        )));
    }
    RecordBatch::try_new(schema(), cols).map_err(|e| e.to_string())
}

/// The rows as Parquet bytes, with `meta` in the file's key-value metadata (uncompressed: the table
/// is small, and every reader opens it).
pub fn parquet_bytes(rows: &[RunRow], meta: &StudyMeta) -> Result<Vec<u8>, String> {
    let props = WriterProperties::builder()
        .set_key_value_metadata(Some(vec![KeyValue::new(
            META_KEY.to_string(),
            serde_json::to_string(meta).map_err(|e| e.to_string())?,
        )]))
        .build();
    let mut buf = Vec::new();
    let mut w = ArrowWriter::try_new(&mut buf, schema(), Some(props)).map_err(|e| e.to_string())?;
    w.write(&batch(rows)?).map_err(|e| e.to_string())?;
    w.close().map_err(|e| e.to_string())?;
    Ok(buf)
}

/// Write the rows to a Parquet file, whole or not at all.
pub fn write_parquet(path: &Path, rows: &[RunRow], meta: &StudyMeta) -> Result<(), TableError> {
    let bytes = parquet_bytes(rows, meta).map_err(|m| err(path, m))?;
    lsms_model::files::write_whole(path, &bytes).map_err(|e| err(path, e))
}

/// Read a table written by [`write_parquet`]: its study description and rows. A truncated or foreign
/// file is an error naming it.
pub fn read_parquet(path: &Path) -> Result<(StudyMeta, Vec<RunRow>), TableError> {
    let file = std::fs::File::open(path).map_err(|e| err(path, e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| err(path, format!("not a complete Parquet file ({e})")))?;
    let meta = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|k| k.key == META_KEY))
        .and_then(|k| k.value.clone())
        .ok_or_else(|| err(path, "not a table of lsms montecarlo (no study metadata)"))?;
    let meta: StudyMeta =
        serde_json::from_str(&meta).map_err(|e| err(path, format!("study metadata: {e}")))?;
    if meta.format != FORMAT {
        return Err(err(
            path,
            format!("table format '{}', expected '{FORMAT}'", meta.format),
        ));
    }
    let same = |a: &Schema, b: &Schema| {
        a.fields().len() == b.fields().len()
            && a.fields()
                .iter()
                .zip(b.fields().iter())
                .all(|(x, y)| x.name() == y.name() && x.data_type() == y.data_type())
    };
    if !same(builder.schema(), &schema()) {
        return Err(err(path, "its columns are not those of this version"));
    }
    let reader = builder.build().map_err(|e| err(path, e))?;
    let mut rows = Vec::new();
    for b in reader {
        let b = b.map_err(|e| err(path, format!("truncated or corrupt ({e})")))?;
        rows.extend(rows_of(&b).map_err(|m| err(path, m))?);
    }
    Ok((meta, rows))
}

fn rows_of(b: &RecordBatch) -> Result<Vec<RunRow>, String> {
    fn get<T: 'static>(b: &RecordBatch, i: usize) -> Result<&T, String> {
        b.column(i)
            .as_any()
            .downcast_ref::<T>()
            .ok_or_else(|| format!("column {i} has the wrong type"))
    }
    let run = get::<UInt64Array>(b, 0)?;
    let seed = get::<UInt64Array>(b, 1)?;
    let error = get::<StringArray>(b, 2)?;
    let slack = get::<UInt64Array>(b, 3)?;
    let t1 = get::<BooleanArray>(b, 4)?;
    let t2 = get::<BooleanArray>(b, 5)?;
    let inside = get::<BooleanArray>(b, 6)?;
    let mut vals = Vec::with_capacity(col::N);
    for i in 0..col::N {
        vals.push(get::<Float64Array>(b, FIXED_COLUMNS.len() + i)?);
    }
    let nulls = (0..b.num_columns()).any(|i| b.column(i).null_count() > 0);
    if nulls {
        return Err("a column holds nulls".into());
    }
    Ok((0..b.num_rows())
        .map(|r| RunRow {
            run: run.value(r),
            twin_seed: seed.value(r),
            error: error.value(r).to_string(),
            slack_steps: slack.value(r),
            theorem1_met: t1.value(r),
            theorem2_met: t2.value(r),
            inside_bound: inside.value(r),
            values: std::array::from_fn(|i| vals[i].value(r)),
        })
        .collect())
}

/// The rows as CSV (the `csv` crate) with a header of the column names; floats in their shortest
/// round-trip form (a value read back is the same f64), an error quoted when it holds a comma or a
/// quote.
pub fn csv(rows: &[RunRow]) -> String {
    lsms_model::table::csv_text(
        columns().into_iter().map(|(n, _)| n),
        rows.iter().map(|r| {
            (
                r.run,
                r.twin_seed,
                &r.error,
                r.slack_steps,
                r.theorem1_met,
                r.theorem2_met,
                r.inside_bound,
                r.values.as_slice(),
            )
        }),
    )
}

impl RunRow {
    /// Every column of the row with its name ([`columns`]), in the table's order, as
    /// the table prints it (`null` for a value the run has not).
    pub fn named_values(&self) -> Vec<(String, serde_json::Value)> {
        let fixed = [
            serde_json::Value::from(self.run),
            self.twin_seed.into(),
            self.error.clone().into(),
            self.slack_steps.into(),
            self.theorem1_met.into(),
            self.theorem2_met.into(),
            self.inside_bound.into(),
        ];
        let values =
            fixed.into_iter().chain(self.values.iter().map(|&v| {
                serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, Into::into)
            }));
        columns().into_iter().map(|c| c.0).zip(values).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::fnv1a;
    use crate::run::{col, RunRow};

    #[test]
    fn a_row_reads_back_from_its_json_and_refuses_a_foreign_one() {
        let mut row = RunRow::failed(7, "the run, \"quoted\"".into());
        row.twin_seed = 42;
        row.slack_steps = 3;
        row.theorem2_met = true;
        for (i, v) in row.values.iter_mut().enumerate() {
            // Every third column a value the run has not (null in JSON).
            *v = if i % 3 == 0 {
                f64::NAN
            } else {
                0.1 * i as f64 - 2.5
            };
        }
        let text = serde_json::to_string(&row).unwrap();
        let obj: serde_json::Value = serde_json::from_str(&text).unwrap();
        let keys: Vec<&String> = obj.as_object().unwrap().keys().collect();
        let names = super::columns();
        assert_eq!(keys.len(), names.len());
        assert_eq!(obj["run"], 7);
        assert!(obj[names[super::FIXED_COLUMNS.len()].0.as_str()].is_null());
        let back: RunRow = serde_json::from_str(&text).unwrap();
        assert_eq!(back, row);
        assert!(back.values[col::WALL_S].to_bits() == row.values[col::WALL_S].to_bits());
        let mut missing = obj.clone();
        missing.as_object_mut().unwrap().remove("epsilon");
        let e = serde_json::from_value::<RunRow>(missing)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no column 'epsilon'"), "{e}");
        let mut extra = obj;
        extra["bogus"] = 1.0.into();
        let e = serde_json::from_value::<RunRow>(extra)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown column 'bogus'"), "{e}");
    }

    #[test]
    fn fnv1a_gives_the_reference_values() {
        // The 64-bit FNV-1a offset basis, and the published values of "a" and "foobar".
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
