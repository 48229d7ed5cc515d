//! Task demonstrations on disk: one safetensors file per episode and a `demos.json` manifest,
//! written like the paired dataset (atomic files, the identity's hash in every file, the
//! manifest last, an interrupted run resumed).
//!
//! Folder: `demos.json` and `episodes/ep-NNNNNN.safetensors`. Tensors of an episode of `T`
//! control steps (`S` is `left` or `right`; every sensor of [`DemoManifest::sensors`] is
//! present, since one simulated episode is observed by all of them at once):
//!
//! | name | dtype | shape | meaning |
//! |---|---|---|---|
//! | `time` | F64 | [T] | seconds since the episode's start, at each observation |
//! | `state` | F32 | [T, 128] | 7 joint positions (rad), gripper opening (m), zero padding |
//! | `action` | F32 | [T, 128] | 7 target joint positions (rad), gripper command (m), padding |
//! | `normal_force` | F64 | [T, 2] | left and right pad normal force (N) |
//! | `contact` | U8 | [T, 2] | 1 where a pad is touched (normal force above 1 mN) |
//! | `object_pose` | F64 | [T, 7] | the task object's world pose: x y z (m), qx qy qz qw |
//! | `S.daimon.*`, `S.eflesh.*`, `S.flexitac.*` | | | as in the paired dataset's shards |
//! | `images.NAME` | U8 | [T, H, W, 3] | each camera's RGB frame (sRGB) |
//! | `success` | U8 | [1] | 1 if the task succeeded |
//!
//! Step `k` holds the observation the policy saw and the action it then took. Readable from
//! Python with `safetensors.numpy` and `json` alone.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safetensors::tensor::Dtype;
use serde::{Deserialize, Serialize};

use sensor_models::{Observation, SensorKind};

use crate::DatasetError;
use crate::shard::{Column, Columns, SIDES, f32_bytes, observation_columns, serialize_columns};

/// `demos.json`'s `format`.
pub const DEMOS_FORMAT: &str = "tactx-demos/1";

/// The manifest's file name.
pub const DEMOS_MANIFEST: &str = "demos.json";

/// Length of the padded state and action vectors.
pub const PADDED: usize = 128;

/// One camera's frame size.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraEntry {
    /// `cam0` (wrist) or `cam1` (third person).
    pub name: String,
    /// Pixels.
    pub width: u32,
    /// Pixels.
    pub height: u32,
}

/// One episode in the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeEntry {
    /// Episode id (with the preset's seed it fixes every draw).
    pub id: u64,
    /// Its file, relative to the folder.
    pub file: String,
    /// Control steps.
    pub steps: usize,
    /// Whether the task succeeded. Failed demonstrations are kept and flagged.
    pub success: bool,
    /// File size (bytes).
    pub bytes: u64,
}

/// `demos.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoManifest {
    /// [`DEMOS_FORMAT`].
    pub format: String,
    /// The task's name.
    pub task: String,
    /// Which expert produced them (`expert` or `expert-no-touch`).
    pub policy: String,
    /// The preset's text ([`Origin::preset`](crate::manifest::Origin::preset)).
    pub config: String,
    /// The resolved settings ([`Origin::settings`](crate::manifest::Origin::settings));
    /// empty in manifests of older builds.
    #[serde(default)]
    pub settings: String,
    /// The identity: SHA-256 (hex) of `settings`; of `config` where `settings` is empty.
    pub config_sha256: String,
    /// Control rate (Hz).
    pub control_hz: f64,
    /// The sensors every episode is observed through.
    pub sensors: Vec<SensorKind>,
    /// The cameras.
    pub cameras: Vec<CameraEntry>,
    /// The episodes, by id.
    pub episodes: Vec<EpisodeEntry>,
}

impl DemoManifest {
    /// Reads `dir/demos.json`.
    pub fn read(dir: &Path) -> Result<Self, DatasetError> {
        let path = dir.join(DEMOS_MANIFEST);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| DatasetError::manifest(path.clone(), format!("cannot read: {e}")))?;
        let m: Self = serde_json::from_str(&text)
            .map_err(|e| DatasetError::manifest(path.clone(), format!("malformed: {e}")))?;
        if m.format != DEMOS_FORMAT {
            return Err(DatasetError::manifest(
                path,
                format!("format \"{}\", expected \"{DEMOS_FORMAT}\"", m.format),
            ));
        }
        Ok(m)
    }
}

/// One episode's data, as recorded.
#[derive(Debug, Clone, Default)]
pub struct EpisodeData {
    /// Seconds since the start, per step.
    pub time: Vec<f64>,
    /// Padded state, per step.
    pub state: Vec<[f32; PADDED]>,
    /// Padded action, per step.
    pub action: Vec<[f32; PADDED]>,
    /// Left and right pad normal force (N), per step.
    pub normal_force: Vec<[f64; 2]>,
    /// The task object's pose, x y z qx qy qz qw, per step.
    pub object_pose: Vec<[f64; 7]>,
    /// Per sensor, each finger's observations (left, right), per step.
    pub obs: Vec<(SensorKind, [Vec<Observation>; 2])>,
    /// Per camera: name, width, height and the frames (RGB bytes), per step.
    pub images: Vec<(String, u32, u32, Vec<Vec<u8>>)>,
}

fn f64_bytes<'a>(v: impl IntoIterator<Item = &'a f64>) -> Vec<u8> {
    v.into_iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Serializes an episode with its outcome, and the identity `config_sha256` as its
/// metadata.
pub fn serialize_episode(
    d: &EpisodeData,
    config_sha256: &str,
    success: bool,
) -> Result<Vec<u8>, String> {
    let n = d.time.len();
    let mut cols: Vec<Column> = vec![
        ("time".into(), Dtype::F64, vec![n], f64_bytes(&d.time)),
        (
            "state".into(),
            Dtype::F32,
            vec![n, PADDED],
            f32_bytes(d.state.iter().flatten()),
        ),
        (
            "action".into(),
            Dtype::F32,
            vec![n, PADDED],
            f32_bytes(d.action.iter().flatten()),
        ),
        (
            "normal_force".into(),
            Dtype::F64,
            vec![n, 2],
            f64_bytes(d.normal_force.iter().flatten()),
        ),
        (
            "contact".into(),
            Dtype::U8,
            vec![n, 2],
            d.normal_force
                .iter()
                .flatten()
                .map(|&f| u8::from(f > 1e-3))
                .collect(),
        ),
        (
            "object_pose".into(),
            Dtype::F64,
            vec![n, 7],
            f64_bytes(d.object_pose.iter().flatten()),
        ),
    ];
    let lens = [
        d.state.len(),
        d.action.len(),
        d.normal_force.len(),
        d.object_pose.len(),
    ];
    if lens.iter().any(|&l| l != n) {
        return Err(format!("columns of unequal length: {n} steps, {lens:?}"));
    }
    for (kind, sides) in &d.obs {
        for (side, obs) in ["left", "right"].iter().zip(sides) {
            if obs.len() != n || obs.iter().any(|o| o.kind() != *kind) {
                return Err(format!(
                    "{side} {kind:?}: not {n} observations of that sensor"
                ));
            }
            cols.extend(observation_columns(side, *kind, obs));
        }
    }
    for (name, w, h, frames) in &d.images {
        let size = (*w as usize) * (*h as usize) * 3;
        if frames.len() != n || frames.iter().any(|f| f.len() != size) {
            return Err(format!("images.{name}: not {n} frames of {w} x {h} x 3"));
        }
        cols.push((
            format!("images.{name}"),
            Dtype::U8,
            vec![n, *h as usize, *w as usize, 3],
            frames.concat(),
        ));
    }
    cols.push((
        "success".into(),
        Dtype::U8,
        vec![1],
        vec![u8::from(success)],
    ));
    // One metadata key: the serialization of several would follow the map's random order.
    let meta = HashMap::from([("config_sha256".to_string(), config_sha256.to_string())]);
    serialize_columns(&cols, meta).map_err(|e| e.to_string())
}

/// The file of episode `id`, relative to the folder.
pub fn episode_file(id: u64) -> String {
    format!("episodes/ep-{id:06}.safetensors")
}

/// A demonstrations folder open for writing.
#[derive(Debug)]
pub struct DemoWriter {
    dir: PathBuf,
    manifest: DemoManifest,
}

impl DemoWriter {
    /// Opens `dir` for the episodes of `header` (its `episodes` are ignored), creating
    /// `dir/episodes/` and removing what interrupted writes left there. A manifest already
    /// in `dir` must be of the same identity, task and expert; its episodes are kept.
    pub fn open(dir: &Path, header: DemoManifest) -> Result<Self, DatasetError> {
        let out_err = |what: String| DatasetError::output(dir.to_path_buf(), what);
        let manifest = if dir.join(DEMOS_MANIFEST).exists() {
            let m = DemoManifest::read(dir)?;
            if m.settings.is_empty() {
                return Err(out_err(crate::manifest::LEGACY_IDENTITY.into()));
            }
            if m.config_sha256 != header.config_sha256 || m.task != header.task {
                return Err(out_err(format!(
                    "holds demonstrations of task {} of other settings (identity {}); \
                     choose another --out",
                    m.task,
                    crate::parts::short(&m.config_sha256)
                )));
            }
            if m.policy != header.policy {
                return Err(out_err(format!(
                    "holds demonstrations of the {} expert, not {}",
                    m.policy, header.policy
                )));
            }
            m
        } else {
            DemoManifest {
                episodes: Vec::new(),
                ..header
            }
        };
        crate::atomic::prepare_dir(&dir.join("episodes")).map_err(out_err)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest,
        })
    }

    /// The entry of episode `id` if its file is already there, complete and of this preset
    /// (a resumed run keeps it; the manifest is written only at the end).
    pub fn existing(&self, id: u64) -> Option<EpisodeEntry> {
        let file = episode_file(id);
        let f = std::fs::File::open(self.dir.join(&file)).ok()?;
        // SAFETY: the file is only read; a concurrent writer replaces it by rename, never in
        // place.
        let map = unsafe { memmap2::Mmap::map(&f) }.ok()?;
        let (len, meta) = safetensors::SafeTensors::read_metadata(&map).ok()?;
        if 8 + len + meta.data_len() != map.len() {
            return None;
        }
        let m = meta.metadata().as_ref()?;
        if m.get("config_sha256")? != &self.manifest.config_sha256 {
            return None;
        }
        let steps = meta.info("time")?.shape.first().copied()?;
        let st = safetensors::SafeTensors::deserialize(&map).ok()?;
        let success = st.tensor("success").ok()?.data().first().copied()? == 1;
        Some(EpisodeEntry {
            id,
            file,
            steps,
            success,
            bytes: map.len() as u64,
        })
    }

    /// Writes episode `id` atomically; returns its entry.
    pub fn write(
        &self,
        id: u64,
        data: &EpisodeData,
        success: bool,
    ) -> Result<EpisodeEntry, DatasetError> {
        let file = episode_file(id);
        let path = self.dir.join(&file);
        let out = |what: String| DatasetError::output(path.clone(), what);
        let bytes = serialize_episode(data, &self.manifest.config_sha256, success)
            .map_err(|e| out(format!("cannot serialize: {e}")))?;
        crate::atomic::write(&path, &bytes).map_err(|e| out(format!("cannot write: {e}")))?;
        Ok(EpisodeEntry {
            id,
            file,
            steps: data.time.len(),
            success,
            bytes: bytes.len() as u64,
        })
    }

    /// Writes the manifest with `entries` (sorted by id), last.
    pub fn finish(mut self, mut entries: Vec<EpisodeEntry>) -> Result<DemoManifest, DatasetError> {
        entries.sort_by_key(|e| e.id);
        entries.dedup_by_key(|e| e.id);
        self.manifest.episodes = entries;
        let path = self.dir.join(DEMOS_MANIFEST);
        let text = serde_json::to_string_pretty(&self.manifest)
            .map_err(|e| DatasetError::output(path.clone(), e.to_string()))?;
        crate::atomic::write(&path, text.as_bytes())
            .map_err(|e| DatasetError::output(path.clone(), format!("cannot write: {e}")))?;
        Ok(self.manifest)
    }
}

/// A demonstrations folder open for reading: the manifest, and each episode's file checked
/// (present, of its size, a safetensors file of this preset with the columns the format
/// promises).
#[derive(Debug)]
pub struct Demos {
    /// The folder.
    pub dir: PathBuf,
    /// Its manifest.
    pub manifest: DemoManifest,
}

impl Demos {
    /// Opens `dir`.
    pub fn open(dir: &Path) -> Result<Self, DatasetError> {
        let manifest = DemoManifest::read(dir)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest,
        })
    }

    /// Maps episode `k` of the manifest and checks it: of its size, written by this preset,
    /// with every column the format promises for the manifest's sensors and cameras.
    pub fn episode(&self, k: usize) -> Result<EpisodeFile, DatasetError> {
        let e = &self.manifest.episodes[k];
        let path = self.dir.join(&e.file);
        let bad = |what: String| DatasetError::shard(path.clone(), what);
        let inside = Path::new(&e.file)
            .components()
            .all(|c| matches!(c, std::path::Component::Normal(_)));
        if !inside {
            return Err(bad("is not a path inside the demonstrations folder".into()));
        }
        let columns = Columns::open(&path, e.bytes)?;
        if columns.config_sha256() != Some(self.manifest.config_sha256.as_str()) {
            return Err(bad("was written with other settings".into()));
        }
        let n = e.steps;
        columns.expect("time", Dtype::F64, &[n])?;
        columns.expect("state", Dtype::F32, &[n, PADDED])?;
        columns.expect("action", Dtype::F32, &[n, PADDED])?;
        columns.expect("normal_force", Dtype::F64, &[n, 2])?;
        columns.expect("contact", Dtype::U8, &[n, 2])?;
        for &kind in &self.manifest.sensors {
            for side in SIDES {
                columns.expect_observations(side, kind, n)?;
            }
        }
        for c in &self.manifest.cameras {
            columns.expect(
                &format!("images.{}", c.name),
                Dtype::U8,
                &[n, c.height as usize, c.width as usize, 3],
            )?;
        }
        Ok(EpisodeFile {
            steps: n,
            state: columns.f32s("state", 0, n * PADDED),
            action: columns.f32s("action", 0, n * PADDED),
            success: e.success,
            columns,
        })
    }
}

/// One episode, read back: its state and action in memory, every other column mapped.
#[derive(Debug)]
pub struct EpisodeFile {
    /// Control steps.
    pub steps: usize,
    /// `steps x 128` padded states.
    pub state: Vec<f32>,
    /// `steps x 128` padded actions.
    pub action: Vec<f32>,
    /// Whether the episode succeeded.
    pub success: bool,
    columns: Columns,
}

impl EpisodeFile {
    /// The `kind` observation of finger `side` (0 left, 1 right) at `step`. The kind must be
    /// one of the manifest's sensors (checked when the episode was opened).
    pub fn observation(&self, kind: SensorKind, side: usize, step: usize) -> Observation {
        self.columns.observation(SIDES[side], kind, step)
    }

    /// Camera `name`'s RGB frame at `step` (height x width x 3 bytes), if it was recorded.
    /// `None` too for a camera stored in another layout than [T, H, W, 3] or a step past
    /// its end (the manifest's cameras are checked when the episode is opened).
    pub fn image(&self, name: &str, step: usize) -> Option<&[u8]> {
        let key = format!("images.{name}");
        let &[n, h, w, 3] = self.columns.shape(&key)? else {
            return None;
        };
        let size = h * w * 3;
        (step < n).then(|| &self.columns.bytes(&key)[step * size..(step + 1) * size])
    }

    /// Whether the left and right pads were touched, per step (the `contact` column).
    pub fn contact(&self) -> Vec<[bool; 2]> {
        self.columns
            .bytes("contact")
            .chunks_exact(2)
            .map(|c| [c[0] != 0, c[1] != 0])
            .collect()
    }

    /// Left and right pad normal force (N), per step.
    pub fn normal_force(&self) -> Vec<[f64; 2]> {
        self.columns
            .f64s("normal_force")
            .chunks_exact(2)
            .map(|c| [c[0], c[1]])
            .collect()
    }
}
