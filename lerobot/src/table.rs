//! The arrow columns and parquet and JSON files of an export.
//!
//! Arrow types are those `datasets` gives LeRobot's features
//! (`get_hf_features_from_features` in `lerobot/datasets/feature_utils.py`): a scalar is a
//! plain value, a vector a fixed-size list (`Sequence(length=n)`), a map of 2 or 3 axes
//! nested variable lists (the storage of `Array2D`, `Array3D`), an image
//! `struct<bytes: binary, path: string>` (`datasets.Image`). List items are named `item`,
//! as pyarrow names them.

use std::path::Path;
use std::sync::Arc;

use arrow::array::{
    ArrayRef, BinaryArray, BooleanArray, FixedSizeListArray, Float32Array, Float64Array,
    Int64Array, ListArray, StringArray, StructArray,
};
use arrow::buffer::OffsetBuffer;
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use image::ImageEncoder;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use serde_json::{Value, json};

use dataset::Demos;

use crate::read::{Column, Feature, Layout};
use crate::stats::{self, FeatureStats};
use crate::{CODEBASE_VERSION, ExportError, ExportSummary, ROBOT_TYPE};

/// LeRobot's defaults (`lerobot/datasets/utils.py`).
const CHUNKS_SIZE: u64 = 1000;
const DATA_FILES_SIZE_IN_MB: u64 = 100;
const VIDEO_FILES_SIZE_IN_MB: u64 = 200;
const DATA_PATH: &str = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet";
const DATA_FILE: &str = "data/chunk-000/file-000.parquet";
const EPISODES_FILE: &str = "meta/episodes/chunk-000/file-000.parquet";

fn item(dt: DataType) -> Arc<Field> {
    Arc::new(Field::new("item", dt, true))
}

/// `values` (`rows x prod(dims)`) as `rows` nested variable lists of `dims`.
fn nested(values: ArrayRef, dims: &[usize]) -> ArrayRef {
    let mut a = values;
    for &d in dims.iter().rev() {
        let rows = a.len() / d.max(1);
        let offsets = OffsetBuffer::from_lengths(std::iter::repeat_n(d, rows));
        a = Arc::new(ListArray::new(
            item(a.data_type().clone()),
            offsets,
            a,
            None,
        ));
    }
    a
}

/// The arrow array of one episode's column of `f`.
fn to_arrow(f: &Feature, col: &Column) -> Result<ArrayRef, String> {
    Ok(match col {
        Column::I64(v) => Arc::new(Int64Array::from(v.clone())),
        Column::F32(v) => {
            let values: ArrayRef = Arc::new(Float32Array::from(v.clone()));
            match f.shape[..] {
                [1] => values,
                [n] => Arc::new(FixedSizeListArray::new(
                    item(DataType::Float32),
                    n as i32,
                    values,
                    None,
                )),
                _ => nested(values, &f.shape),
            }
        }
        Column::Image(frames) => {
            let (h, w) = (f.shape[0] as u32, f.shape[1] as u32);
            let mut pngs = Vec::with_capacity(frames.len());
            for rgb in frames {
                let mut png = Vec::new();
                image::codecs::png::PngEncoder::new(&mut png)
                    .write_image(rgb, w, h, image::ExtendedColorType::Rgb8)
                    .map_err(|e| format!("{}: cannot encode a PNG: {e}", f.key))?;
                pngs.push(png);
            }
            let paths: Vec<String> = (0..frames.len())
                .map(|k| format!("frame-{k:06}.png"))
                .collect();
            let bytes: ArrayRef = Arc::new(BinaryArray::from_iter_values(pngs));
            let paths: ArrayRef = Arc::new(StringArray::from(paths));
            Arc::new(StructArray::from(vec![
                (Arc::new(Field::new("bytes", DataType::Binary, true)), bytes),
                (Arc::new(Field::new("path", DataType::Utf8, true)), paths),
            ]))
        }
    })
}

/// A batch of named columns.
fn batch(cols: Vec<(String, ArrayRef)>, meta: Option<(&str, String)>) -> RecordBatch {
    let fields: Vec<Field> = cols
        .iter()
        .map(|(k, a)| Field::new(k, a.data_type().clone(), true))
        .collect();
    let mut schema = Schema::new(fields);
    if let Some((k, v)) = meta {
        schema = schema.with_metadata([(k.to_string(), v)].into());
    }
    let arrays = cols.into_iter().map(|(_, a)| a).collect();
    RecordBatch::try_new(Arc::new(schema), arrays).expect("columns of one length")
}

/// A parquet file written atomically from `batches` (one row group each), snappy as LeRobot.
fn write_parquet(
    path: &Path,
    batches: impl IntoIterator<Item = Result<RecordBatch, ExportError>>,
) -> Result<(), ExportError> {
    let out = |e: String| ExportError::output(path, e);
    let mut tmp =
        dataset::atomic::temp_beside(path).map_err(|e| out(format!("cannot create: {e}")))?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .build();
    let mut batches = batches.into_iter();
    let first = batches.next().expect("at least one batch")?;
    let mut w = ArrowWriter::try_new(&mut tmp, first.schema(), Some(props))
        .map_err(|e| out(e.to_string()))?;
    for b in std::iter::once(Ok(first)).chain(batches) {
        w.write(&b?)
            .map_err(|e| out(format!("cannot write: {e}")))?;
        // Ends the row group: one per batch, i.e. per episode in the data file.
        w.flush().map_err(|e| out(format!("cannot write: {e}")))?;
    }
    w.close().map_err(|e| out(format!("cannot write: {e}")))?;
    dataset::atomic::persist(tmp, path).map_err(|e| out(format!("cannot rename into place: {e}")))
}

fn write_json(path: &Path, v: &Value) -> Result<(), ExportError> {
    let text = serde_json::to_string_pretty(v).expect("JSON values serialize");
    dataset::atomic::write(path, text.as_bytes())
        .map_err(|e| ExportError::output(path, format!("cannot write: {e}")))
}

/// Writes the export of episodes `chosen` (positions in the manifest) of `demos` to `out`.
pub fn write_dataset(
    demos: &Demos,
    layout: &Layout,
    chosen: &[usize],
    fps: u32,
    out: &Path,
) -> Result<ExportSummary, ExportError> {
    let m = &demos.manifest;
    let manifest_path = demos.dir.join(dataset::episodes::DEMOS_MANIFEST);
    if chosen.is_empty() {
        return Err(ExportError::input(manifest_path, "no episodes to export"));
    }
    for dir in ["data/chunk-000", "meta/episodes/chunk-000"] {
        let d = out.join(dir);
        std::fs::create_dir_all(&d)
            .map_err(|e| ExportError::output(&d, format!("cannot create: {e}")))?;
    }
    let feats = &layout.features;
    let mut ep_stats: Vec<Vec<FeatureStats>> = Vec::new();
    let mut lengths = Vec::new();
    let mut frames = 0usize;
    let data_path = out.join(DATA_FILE);
    let batches = chosen.iter().enumerate().map(|(e, &k)| {
        let entry = &m.episodes[k];
        let path = demos.dir.join(&entry.file);
        if entry.steps == 0 {
            return Err(ExportError::input(path, "has no steps"));
        }
        let mut cols = layout.read_episode(&demos.dir, entry, &m.config_sha256)?;
        let t = entry.steps as i64;
        let from = frames as i64;
        cols.push(Column::I64((0..t).collect()));
        cols.push(Column::I64(vec![e as i64; t as usize]));
        cols.push(Column::I64((from..from + t).collect()));
        cols.push(Column::I64(vec![0; t as usize]));
        ep_stats.push(
            feats
                .iter()
                .zip(&cols)
                .map(|(f, c)| stats::episode_stats(f, c))
                .collect(),
        );
        let mut named = Vec::with_capacity(cols.len());
        for (f, c) in feats.iter().zip(&cols) {
            named.push((
                f.key.clone(),
                to_arrow(f, c).map_err(|w| ExportError::input(&path, w))?,
            ));
        }
        lengths.push(entry.steps);
        frames += entry.steps;
        Ok(batch(named, None))
    });
    write_parquet(&data_path, batches)?;

    write_parquet(
        &out.join(EPISODES_FILE),
        [Ok(episodes_batch(
            demos, chosen, &lengths, &ep_stats, feats,
        ))],
    )?;
    write_parquet(&out.join("meta/tasks.parquet"), [Ok(tasks_batch(&m.task))])?;

    let mut st = serde_json::Map::new();
    for (i, f) in feats.iter().enumerate() {
        let per: Vec<FeatureStats> = ep_stats.iter().map(|s| s[i].clone()).collect();
        st.insert(f.key.clone(), stats::aggregate(&per).to_json());
    }
    write_json(&out.join("meta/stats.json"), &Value::Object(st))?;

    let features: serde_json::Map<String, Value> =
        feats.iter().map(|f| (f.key.clone(), f.to_json())).collect();
    let info = json!({
        "codebase_version": CODEBASE_VERSION,
        "fps": fps,
        "features": features,
        "total_episodes": chosen.len(),
        "total_frames": frames,
        "total_tasks": 1,
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": DATA_FILES_SIZE_IN_MB,
        "video_files_size_in_mb": VIDEO_FILES_SIZE_IN_MB,
        "data_path": DATA_PATH,
        "video_path": Value::Null,
        "robot_type": ROBOT_TYPE,
        "splits": {"train": format!("0:{}", chosen.len())},
    });
    write_json(&out.join("meta/info.json"), &info)?;
    Ok(ExportSummary {
        episodes: chosen.len(),
        frames,
        skipped_failed: m.episodes.len() - chosen.len(),
        fps,
        features: feats.iter().map(|f| f.key.clone()).collect(),
        data_file: data_path,
    })
}

/// `meta/episodes/chunk-000/file-000.parquet`: the columns `_save_episode_metadata` in
/// `lerobot/datasets/dataset_metadata.py` writes (no video columns: images live in the
/// data), the per-episode stats as `stats/KEY/STAT`, and our own `success` and
/// `tactx_episode_id`.
fn episodes_batch(
    demos: &Demos,
    chosen: &[usize],
    lengths: &[usize],
    ep_stats: &[Vec<FeatureStats>],
    feats: &[Feature],
) -> RecordBatch {
    let m = &demos.manifest;
    let n = chosen.len();
    let ints = |v: Vec<i64>| -> ArrayRef { Arc::new(Int64Array::from(v)) };
    let mut to = Vec::with_capacity(n);
    let mut acc = 0i64;
    for &l in lengths {
        acc += l as i64;
        to.push(acc);
    }
    let from: Vec<i64> = to.iter().zip(lengths).map(|(t, &l)| t - l as i64).collect();
    let tasks = nested(Arc::new(StringArray::from(vec![m.task.as_str(); n])), &[1]);
    let mut cols: Vec<(String, ArrayRef)> = vec![
        ("episode_index".into(), ints((0..n as i64).collect())),
        ("tasks".into(), tasks),
        (
            "length".into(),
            ints(lengths.iter().map(|&l| l as i64).collect()),
        ),
        ("data/chunk_index".into(), ints(vec![0; n])),
        ("data/file_index".into(), ints(vec![0; n])),
        ("dataset_from_index".into(), ints(from)),
        ("dataset_to_index".into(), ints(to)),
    ];
    for (i, f) in feats.iter().enumerate() {
        let shape = &ep_stats[0][i].shape;
        for (s, (name, _)) in ep_stats[0][i].named().into_iter().enumerate() {
            let v: Vec<f64> = ep_stats
                .iter()
                .flat_map(|e| e[i].named()[s].1.to_vec())
                .collect();
            cols.push((
                format!("stats/{}/{name}", f.key),
                nested(Arc::new(Float64Array::from(v)), shape),
            ));
        }
        let counts = ep_stats.iter().map(|e| e[i].count as i64).collect();
        cols.push((format!("stats/{}/count", f.key), nested(ints(counts), &[1])));
    }
    cols.push(("meta/episodes/chunk_index".into(), ints(vec![0; n])));
    cols.push(("meta/episodes/file_index".into(), ints(vec![0; n])));
    let success: Vec<bool> = chosen.iter().map(|&k| m.episodes[k].success).collect();
    cols.push(("success".into(), Arc::new(BooleanArray::from(success))));
    let ids = chosen.iter().map(|&k| m.episodes[k].id as i64).collect();
    cols.push(("tactx_episode_id".into(), ints(ids)));
    batch(cols, None)
}

/// `meta/tasks.parquet` as pandas writes LeRobot's tasks frame (`write_tasks` in
/// `io_utils.py`): a `task_index` column and the task string as the frame's index, which
/// the `pandas` schema metadata marks, so that `tasks.iloc[i].name` is the string.
fn tasks_batch(task: &str) -> RecordBatch {
    let pandas = json!({
        "index_columns": ["task"],
        "column_indexes": [{"name": null, "field_name": null, "pandas_type": "unicode",
            "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
                "numpy_type": "int64", "metadata": null},
            {"name": "task", "field_name": "task", "pandas_type": "unicode",
                "numpy_type": "object", "metadata": null},
        ],
        "creator": {"library": "tactx-lerobot", "version": env!("CARGO_PKG_VERSION")},
        "pandas_version": "2.2.0",
    });
    batch(
        vec![
            (
                "task_index".into(),
                Arc::new(Int64Array::from(vec![0i64])) as ArrayRef,
            ),
            ("task".into(), Arc::new(StringArray::from(vec![task]))),
        ],
        Some(("pandas", pandas.to_string())),
    )
}
