//! Task demonstrations as a LeRobot v3.0 dataset, so that LeRobot's own policies (ACT first)
//! train on them unchanged.
//!
//! Input: a demonstrations folder of the `dataset` crate ([`dataset::episodes`]). Output, the
//! layout LeRobot v3.0 reads (`lerobot/datasets/utils.py`, `io_utils.py`,
//! `dataset_metadata.py`, `dataset_reader.py`):
//!
//! | file | what |
//! |---|---|
//! | `data/chunk-000/file-000.parquet` | every frame, one row group per episode |
//! | `meta/episodes/chunk-000/file-000.parquet` | one row per episode: its range of rows, task, per-episode stats |
//! | `meta/tasks.parquet` | the task string (the pandas index) and its `task_index` |
//! | `meta/stats.json` | per feature min, max, mean, std, count and q01..q99 |
//! | `meta/info.json` | `codebase_version` "v3.0", fps, counts, path templates, features |
//!
//! Columns of a frame (the feature keys LeRobot's policy factory maps by prefix):
//!
//! | key | dtype | shape | meaning |
//! |---|---|---|---|
//! | `observation.state` | float32 | [8] | 7 joint positions (rad), gripper opening (m) |
//! | `action` | float32 | [8] | 7 target joint positions (rad), gripper command (m) |
//! | `observation.images.NAME` | image | [H, W, 3] | each camera's frame, a PNG in the parquet |
//! | `observation.tactile.left`, `.right` | float32 | by sensor, below | the chosen sensor on each finger |
//! | `timestamp` | float32 | [1] | seconds since the episode's start |
//! | `frame_index`, `episode_index`, `index`, `task_index` | int64 | [1] | as LeRobot numbers them |
//!
//! Choices, and why:
//! - **State and action carry their true 8 dimensions**, not the 128 of the demonstrations'
//!   padding: LeRobot features describe the real signal, ACT sizes its input projection from
//!   the feature's shape, and the policies that need a fixed width (pi0, SmolVLA) pad to
//!   their own `max_state_dim` themselves. Padding is a model concern, not a dataset one.
//! - **Images are `image` features**, not videos: a struct of PNG `bytes` and a `path`
//!   (`frame-NNNNNN.png`, the basename LeRobot's `embed_images` leaves), which is the
//!   storage of `datasets.Image` that LeRobot's reader casts the column to.
//! - **Tactile** is one float32 feature per finger in the sensor's native units and layout:
//!   eFlesh [15] field (uT, x0 y0 z0 ... x4 y4 z4), FlexiTac [12, 16] processed pressure in
//!   [0, 1], Daimon [R, R, 3] depth, shear x, shear y (mm) decoded from the stored bytes
//!   (`q * scale`). R is [`ExportOptions::daimon_resolution`]: 224 by default (what the
//!   paper's Daimon encoder reads), or an integer divisor of it for an area-averaged map
//!   (1.2 MB per frame for both fingers at 224, 75 kB at 56). LeRobot's stock ACT reads
//!   `observation.state` and the cameras only; the tactile features are there for policies
//!   that use them (and are normalized with the rest).
//! - **Stats** follow LeRobot's `compute_stats.py`: computed per episode (stored in the
//!   episodes file as `stats/KEY/STAT`, as LeRobot stores them) and aggregated with its
//!   `aggregate_feature_stats` (count-weighted mean, pooled population variance, min of the
//!   lower and max of the upper quantiles). Like LeRobot, a feature of more than one
//!   dimension is reduced over all but its last axis (FlexiTac: per column [16]; Daimon: per
//!   channel [3]), images per channel ([3, 1, 1], in [0, 1]) and scalars to [1]. Unlike it,
//!   every frame and pixel is used (LeRobot samples and subsamples images) and per-episode
//!   quantiles are exact (LeRobot's are histogram estimates).
//!
//! Failed demonstrations are exported too unless [`ExportOptions::only_successful`]; the
//! episodes file flags each (`success`) with its id in the demonstrations (`tactx_episode_id`).

mod read;
mod stats;
mod table;

use std::path::{Path, PathBuf};

use sensor_models::SensorKind;

pub use stats::FeatureStats;

/// The format version LeRobot checks (`CODEBASE_VERSION` in `dataset_metadata.py`).
pub const CODEBASE_VERSION: &str = "v3.0";

/// `info.json`'s `robot_type`.
pub const ROBOT_TYPE: &str = "franka";

/// Values of the exported state and action (7 joints and the gripper).
pub const STATE_DIM: usize = 8;

/// How to export.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportOptions {
    /// Side of the exported Daimon map (px): 224 keeps every pixel; a divisor of 224 averages
    /// square blocks (as `train.daimon_resolution` does).
    pub daimon_resolution: usize,
    /// Leave out the episodes whose task failed.
    pub only_successful: bool,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            daimon_resolution: sensor_models::observation::DAIMON_SIZE,
            only_successful: false,
        }
    }
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSummary {
    /// Episodes exported.
    pub episodes: usize,
    /// Frames (rows of the data file).
    pub frames: usize,
    /// Demonstrations left out because they failed.
    pub skipped_failed: usize,
    /// Frames per second (the demonstrations' control rate).
    pub fps: u32,
    /// Feature keys, in column order.
    pub features: Vec<String>,
    /// The data file.
    pub data_file: PathBuf,
}

/// What can go wrong: one line naming the file and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The demonstrations' manifest cannot be read.
    #[error(transparent)]
    Demos(#[from] dataset::DatasetError),
    /// A demonstrations file is missing, truncated or not what its manifest says.
    #[error("{}: {what}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        what: String,
    },
    /// An output file cannot be written.
    #[error("{}: {what}", path.display())]
    Output {
        /// The file or folder.
        path: PathBuf,
        /// What failed.
        what: String,
    },
}

impl ExportError {
    pub(crate) fn input(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        Self::Input {
            path: path.into(),
            what: what.into(),
        }
    }
    pub(crate) fn output(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        Self::Output {
            path: path.into(),
            what: what.into(),
        }
    }
}

/// Exports the demonstrations in `demos`, seen through `sensor` on both fingers, as a LeRobot
/// v3.0 dataset in `out` with the default [`ExportOptions`].
pub fn export(demos: &Path, sensor: SensorKind, out: &Path) -> Result<ExportSummary, ExportError> {
    export_with(demos, sensor, out, &ExportOptions::default())
}

/// [`export`] with options. Every file is written atomically, `meta/info.json` last, so a
/// folder with an `info.json` is complete.
pub fn export_with(
    demos: &Path,
    sensor: SensorKind,
    out: &Path,
    opts: &ExportOptions,
) -> Result<ExportSummary, ExportError> {
    let demos = dataset::Demos::open(demos)?;
    let m = &demos.manifest;
    let manifest_path = demos.dir.join(dataset::episodes::DEMOS_MANIFEST);
    if !m.sensors.contains(&sensor) {
        let have: Vec<_> = m.sensors.iter().map(|s| s.name()).collect();
        return Err(ExportError::input(
            manifest_path,
            format!(
                "holds no {} observations (sensors: {})",
                sensor.name(),
                have.join(", ")
            ),
        ));
    }
    let fps = m.control_hz.round();
    if !(fps >= 1.0 && (m.control_hz - fps).abs() < 1e-9) {
        return Err(ExportError::input(
            manifest_path,
            format!(
                "control rate {} Hz is not a whole number of frames per second",
                m.control_hz
            ),
        ));
    }
    let r = opts.daimon_resolution;
    let full = sensor_models::observation::DAIMON_SIZE;
    if sensor == SensorKind::Daimon && (r == 0 || !full.is_multiple_of(r)) {
        return Err(ExportError::input(
            manifest_path,
            format!("Daimon resolution {r} does not divide {full}"),
        ));
    }
    let layout = read::Layout::new(sensor, &m.cameras, r);
    let chosen: Vec<usize> = (0..m.episodes.len())
        .filter(|&k| m.episodes[k].success || !opts.only_successful)
        .collect();
    table::write_dataset(&demos, &layout, &chosen, fps as u32, out)
}
