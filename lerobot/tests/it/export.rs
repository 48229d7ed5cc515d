//! An export read back with parquet's own reader: row counts, index continuity, values,
//! stats against a hand computation, the episodes and tasks files, and the errors.

use std::fs::File;
use std::path::Path;

use arrow::array::{Array, AsArray, FixedSizeListArray, Float32Array, ListArray, StructArray};
use arrow::datatypes::{Float32Type, Int64Type};
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use serde_json::Value;

use crate::common::{STEPS, TASK};
use lerobot::{ExportOptions, export, export_with};
use sensor_models::SensorKind;

/// Every row of a parquet file, and its row groups.
fn read(path: &Path) -> (RecordBatch, usize) {
    let b = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    let groups = b.metadata().num_row_groups();
    let schema = b.schema().clone();
    let batches: Vec<_> = b.build().unwrap().map(Result::unwrap).collect();
    (
        arrow::compute::concat_batches(&schema, &batches).unwrap(),
        groups,
    )
}

fn ints(b: &RecordBatch, col: &str) -> Vec<i64> {
    b.column_by_name(col)
        .unwrap_or_else(|| panic!("no column {col}"))
        .as_primitive::<Int64Type>()
        .values()
        .to_vec()
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn an_export_reads_back_with_continuous_indices_and_hand_checked_stats() {
    let tmp = tempfile::tempdir().unwrap();
    let (demos, out) = (tmp.path().join("demos"), tmp.path().join("lerobot"));
    crate::common::write_demos(&demos, false);
    let s = export(&demos, SensorKind::EFlesh, &out).unwrap();
    let n: usize = STEPS.iter().sum();
    assert_eq!(
        (s.episodes, s.frames, s.fps, s.skipped_failed),
        (2, n, 30, 0)
    );

    let (data, groups) = read(&out.join("data/chunk-000/file-000.parquet"));
    assert_eq!(data.num_rows(), n);
    assert_eq!(groups, 2, "one row group per episode");
    assert_eq!(ints(&data, "index"), (0..n as i64).collect::<Vec<_>>());
    assert_eq!(ints(&data, "frame_index"), vec![0, 1, 2, 0, 1, 2, 3]);
    assert_eq!(ints(&data, "episode_index"), vec![0, 0, 0, 1, 1, 1, 1]);
    assert_eq!(ints(&data, "task_index"), vec![0; n]);

    // State: the first 8 of the padded 128, per row.
    let st = data.column_by_name("observation.state").unwrap();
    let st = st.as_any().downcast_ref::<FixedSizeListArray>().unwrap();
    assert_eq!(st.value_length(), 8);
    let vals = st.values().as_primitive::<Float32Type>().values();
    let frames: Vec<(usize, usize)> = STEPS
        .iter()
        .enumerate()
        .flat_map(|(e, &t)| (0..t).map(move |k| (e, k)))
        .collect();
    for (row, &(e, k)) in frames.iter().enumerate() {
        for j in 0..8 {
            assert_eq!(
                vals[row * 8 + j],
                crate::common::state(e, k, j),
                "row {row} state {j}"
            );
        }
    }
    let ts = data.column_by_name("timestamp").unwrap();
    let ts = ts.as_any().downcast_ref::<Float32Array>().unwrap();
    assert!((ts.value(4) - 1.0 / 30.0).abs() < 1e-6);

    // Tactile: the right finger's eFlesh field.
    let tr = data.column_by_name("observation.tactile.right").unwrap();
    let tr = tr.as_any().downcast_ref::<FixedSizeListArray>().unwrap();
    assert_eq!(tr.value_length(), 15);
    let (e, k) = frames[5];
    let v = tr.value(5);
    assert_eq!(
        v.as_primitive::<Float32Type>().value(14),
        crate::common::field(e, k, 1, 14)
    );

    // Images: PNGs of the frames written.
    let cam = data.column_by_name("observation.images.cam1").unwrap();
    let cam = cam.as_any().downcast_ref::<StructArray>().unwrap();
    let png = cam
        .column_by_name("bytes")
        .unwrap()
        .as_binary::<i32>()
        .value(3);
    let img = image::load_from_memory(png).unwrap().to_rgb8();
    assert_eq!((img.width(), img.height()), (5, 2));
    assert_eq!(
        img.as_raw()[1],
        (37 + 5 + 3) as u8,
        "episode 1, step 0, cam1"
    );
    let paths = cam.column_by_name("path").unwrap().as_string::<i32>();
    assert_eq!(paths.value(3), "frame-000000.png");

    // Stats of observation.state by hand: dimension j over every frame.
    let stats = json(&out.join("meta/stats.json"));
    for j in [0usize, 7] {
        let xs: Vec<f64> = frames
            .iter()
            .map(|&(e, k)| crate::common::state(e, k, j) as f64)
            .collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let std = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        let f = &stats["observation.state"];
        let got = |k: &str| f[k][j].as_f64().unwrap();
        assert!(
            (got("mean") - mean).abs() < 1e-5,
            "mean {j}: {} vs {mean}",
            got("mean")
        );
        assert!(
            (got("std") - std).abs() < 1e-5,
            "std {j}: {} vs {std}",
            got("std")
        );
        assert_eq!(got("min"), xs.iter().cloned().fold(f64::INFINITY, f64::min));
        assert_eq!(
            got("max"),
            xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        );
        assert_eq!(f["count"], serde_json::json!([n]));
    }
    assert_eq!(
        stats["observation.images.cam0"]["mean"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    assert_eq!(stats["index"]["max"], serde_json::json!([(n - 1) as f64]));

    // Episodes: ranges of rows, task, success and our ids.
    let (eps, _) = read(&out.join("meta/episodes/chunk-000/file-000.parquet"));
    assert_eq!(eps.num_rows(), 2);
    assert_eq!(ints(&eps, "episode_index"), vec![0, 1]);
    assert_eq!(ints(&eps, "length"), vec![3, 4]);
    assert_eq!(ints(&eps, "dataset_from_index"), vec![0, 3]);
    assert_eq!(ints(&eps, "dataset_to_index"), vec![3, 7]);
    assert_eq!(ints(&eps, "tactx_episode_id"), vec![7, 9]);
    let tasks = eps.column_by_name("tasks").unwrap();
    let tasks = tasks.as_any().downcast_ref::<ListArray>().unwrap();
    assert_eq!(tasks.value(1).as_string::<i32>().value(0), TASK);
    let ep_count = eps.column_by_name("stats/observation.state/count").unwrap();
    let ep_count = ep_count.as_any().downcast_ref::<ListArray>().unwrap();
    assert_eq!(ep_count.value(1).as_primitive::<Int64Type>().value(0), 4);

    let (tasks, _) = read(&out.join("meta/tasks.parquet"));
    assert_eq!(
        tasks
            .column_by_name("task")
            .unwrap()
            .as_string::<i32>()
            .value(0),
        TASK
    );
    assert!(tasks.schema().metadata()["pandas"].contains("\"index_columns\":[\"task\"]"));

    let info = json(&out.join("meta/info.json"));
    assert_eq!(info["codebase_version"], "v3.0");
    assert_eq!(info["total_frames"], n);
    assert_eq!(
        info["features"]["observation.state"]["shape"],
        serde_json::json!([8])
    );
    assert_eq!(
        info["features"]["observation.images.cam0"]["dtype"],
        "image"
    );
    let cols: Vec<String> = data
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let keys: Vec<String> = info["features"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    let mut sorted = cols.clone();
    sorted.sort();
    assert_eq!(sorted, keys, "a feature per column");
}

#[test]
fn only_successful_leaves_failed_episodes_out() {
    let tmp = tempfile::tempdir().unwrap();
    let (demos, out) = (tmp.path().join("demos"), tmp.path().join("lerobot"));
    crate::common::write_demos(&demos, false);
    let opts = ExportOptions {
        only_successful: true,
        ..ExportOptions::default()
    };
    let s = export_with(&demos, SensorKind::FlexiTac, &out, &opts).unwrap();
    assert_eq!((s.episodes, s.frames, s.skipped_failed), (1, 3, 1));
    let info = json(&out.join("meta/info.json"));
    assert_eq!(
        info["features"]["observation.tactile.left"]["shape"],
        serde_json::json!([12, 16])
    );
    assert_eq!(
        json(&out.join("meta/stats.json"))["observation.tactile.left"]["mean"]
            .as_array()
            .unwrap()
            .len(),
        16,
        "LeRobot reduces a map over all but its last axis"
    );
}

#[test]
fn daimon_maps_are_decoded_and_averaged_to_the_chosen_resolution() {
    let tmp = tempfile::tempdir().unwrap();
    let (demos, out) = (tmp.path().join("demos"), tmp.path().join("lerobot"));
    crate::common::write_demos(&demos, true);
    let opts = ExportOptions {
        daimon_resolution: 56,
        ..ExportOptions::default()
    };
    export_with(&demos, SensorKind::Daimon, &out, &opts).unwrap();
    let (data, _) = read(&out.join("data/chunk-000/file-000.parquet"));
    let left = data.column_by_name("observation.tactile.left").unwrap();
    // [T] x 56 x 56 x 3 as nested lists.
    let row1 = left.as_list::<i32>().value(1);
    assert_eq!(row1.len(), 56);
    let y0 = row1.as_list::<i32>().value(0);
    let px0 = y0.as_list::<i32>().value(0);
    let px_right = y0.as_list::<i32>().value(55);
    let depth = |a: &dyn Array| a.as_primitive::<Float32Type>().value(0);
    // Step 1, left finger: 1.0 mm on the left half (decoded to a quantization step), 0 right.
    assert!(
        (depth(px0.as_ref()) - 1.0).abs() < 1e-6,
        "{}",
        depth(px0.as_ref())
    );
    assert_eq!(depth(px_right.as_ref()), 0.0);
    let stats = json(&out.join("meta/stats.json"));
    assert_eq!(
        stats["observation.tactile.left"]["max"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    let bad = ExportOptions {
        daimon_resolution: 50,
        ..ExportOptions::default()
    };
    let e = export_with(&demos, SensorKind::Daimon, &out, &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("does not divide 224"), "{e}");
}

#[test]
fn errors_name_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let (demos, out) = (tmp.path().join("demos"), tmp.path().join("lerobot"));
    let e = export(&demos, SensorKind::EFlesh, &out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("demos.json") && e.contains("cannot read"), "{e}");

    let m = crate::common::write_demos(&demos, false);
    let e = export(&demos, SensorKind::Daimon, &out)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("demos.json") && e.contains("no daimon observations"),
        "{e}"
    );

    let ep = demos.join(&m.episodes[1].file);
    let bytes = std::fs::read(&ep).unwrap();
    std::fs::write(&ep, &bytes[..bytes.len() / 2]).unwrap();
    let e = export(&demos, SensorKind::EFlesh, &out)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ep-000009.safetensors") && e.contains("truncated"),
        "{e}"
    );
    assert!(!e.contains('\n'), "one line: {e}");
    assert!(
        !out.join("meta/info.json").exists(),
        "no info.json after a failed export"
    );
}
