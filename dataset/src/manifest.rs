//! `manifest.json`: what a dataset holds, readable with Python's `json` alone.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use sensor_models::SensorKind;

use super::DatasetError;
use super::pairing::{Mounting, PairDataset, Rotation180};
use super::shard::Shard;

/// The format tag written into every manifest.
pub const FORMAT: &str = "tactx-paired-dataset/1";

/// What a dataset, or a folder of demonstrations, is made from.
///
/// `settings` is the identity: everything the stored bytes depend on besides the code,
/// resolved (every default filled in) and serialized canonically by the stage that writes
/// (its seed, its sections of the preset, the SHA-256 of each asset file it reads).
/// `config_sha256` is its SHA-256. So a changed default or an edited sensor file makes
/// another dataset, and an edited comment in the preset does not. The preset's text is kept
/// beside it for people. Manifests written before the identity covered the settings have
/// no `settings`, and their `config_sha256` is the hash of the preset's text alone: they
/// are read, never appended to ([`LEGACY_IDENTITY`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Origin {
    /// The preset's text as given, comments included.
    pub preset: String,
    /// The resolved settings, canonical JSON (or TOML for recordings).
    pub settings: String,
}

impl Origin {
    /// The origin of a stage whose settings are its preset's text, already resolved (a
    /// recording's `[record]` section as written back).
    pub fn resolved(text: String) -> Self {
        Self {
            preset: text.clone(),
            settings: text,
        }
    }

    /// The identity: SHA-256 (lower-case hex) of `settings`.
    pub fn sha256(&self) -> String {
        crate::writer::config_sha256(&self.settings)
    }
}

/// Why a folder written before [`Origin`]'s settings existed is not appended to.
pub const LEGACY_IDENTITY: &str = "was written by an older build, whose identity covered only the preset's text (not the defaults it left out, nor the asset files); it can be read, not extended: write into another folder";

/// Train or validation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Training split.
    Train,
    /// Validation split.
    Val,
}

/// One trajectory of the dataset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryEntry {
    /// Trajectory (episode) id; with the seed it fixes every random draw.
    pub id: u64,
    /// Shard file, relative to the dataset folder.
    pub shard: String,
    /// Size of the shard (bytes): a shorter file is truncated.
    pub bytes: u64,
    /// Mounting configuration, left then right (e.g. `DE`).
    pub mounting: String,
    /// Pair dataset (`D_DE`, `D_EF`, `D_FD`).
    pub pair: PairDataset,
    /// Sensor on the left finger.
    pub left: SensorKind,
    /// Sensor on the right finger.
    pub right: SensorKind,
    /// Object id (index in the indentor catalogue).
    pub object_id: usize,
    /// Object name.
    pub object: String,
    /// Train or validation (episode-level).
    pub split: Split,
    /// Frame timestamps (s).
    pub time: Vec<f64>,
    /// Contact-gate label per frame (1 contact, 0 none).
    pub contact: Vec<u8>,
}

/// The whole manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: String,
    /// The experiment preset that produced the dataset, as TOML text ([`Origin::preset`]).
    pub config: String,
    /// The resolved settings ([`Origin::settings`]); empty in manifests of older builds.
    #[serde(default)]
    pub settings: String,
    /// The identity: SHA-256 of `settings` ([`Origin::sha256`]); of `config` in manifests
    /// without `settings`.
    pub config_sha256: String,
    /// Positions of the eFlesh magnetometers (m), for the load-time rotation.
    pub eflesh_magnetometers: Vec<[f64; 2]>,
    /// Units and encodings of every stored channel, in words.
    pub channels: Vec<String>,
    /// How the load-time rotation is applied, in words.
    pub rotation: String,
    /// The trajectories, in id order.
    pub trajectories: Vec<TrajectoryEntry>,
}

impl Manifest {
    /// Writes it as `dir/manifest.json`, atomically (a dataset's last write: a folder with a
    /// manifest holds every shard it lists).
    pub fn write(&self, dir: &Path) -> Result<(), DatasetError> {
        let path = dir.join("manifest.json");
        let text = serde_json::to_string(self).expect("a manifest serializes");
        crate::atomic::write(&path, text.as_bytes())
            .map_err(|e| DatasetError::output(path, format!("cannot write: {e}")))
    }
}

/// A dataset folder opened for reading: the manifest checked, shards mapped on demand.
#[derive(Debug)]
pub struct Dataset {
    dir: PathBuf,
    /// The manifest.
    pub manifest: Manifest,
    rotation: Rotation180,
}

impl Dataset {
    /// Opens `dir` and checks its manifest; errors name the file and the field.
    pub fn open(dir: &Path) -> Result<Self, DatasetError> {
        let path = dir.join("manifest.json");
        let bad = |what: String| DatasetError::manifest(path.clone(), what);
        let text = std::fs::read_to_string(&path).map_err(|e| bad(format!("cannot read: {e}")))?;
        let de = &mut serde_json::Deserializer::from_str(&text);
        let manifest: Manifest = serde_path_to_error::deserialize(de)
            .map_err(|e| bad(format!("field `{}`: {}", e.path(), e.inner())))?;
        if manifest.format != FORMAT {
            return Err(bad(format!(
                "field `format`: expected \"{FORMAT}\", got \"{}\"",
                manifest.format
            )));
        }
        for (k, t) in manifest.trajectories.iter().enumerate() {
            let m = Mounting {
                left: t.left,
                right: t.right,
            };
            if t.left == t.right || m.pair() != t.pair || m.label() != t.mounting {
                return Err(bad(format!(
                    "trajectories[{k}]: mounting {} / pair {:?} / sensors {} {} disagree",
                    t.mounting, t.pair, t.left, t.right
                )));
            }
            if t.time.len() != t.contact.len() || t.time.is_empty() {
                return Err(bad(format!(
                    "trajectories[{k}]: `time` and `contact` must have the same, non-zero length"
                )));
            }
            if t.shard.contains("..") || Path::new(&t.shard).is_absolute() {
                return Err(bad(format!(
                    "trajectories[{k}]: field `shard` must be a path inside the dataset, got {}",
                    t.shard
                )));
            }
        }
        let rotation = Rotation180::new(&manifest.eflesh_magnetometers)
            .map_err(|e| bad(format!("field `eflesh_magnetometers`: {e}")))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest,
            rotation,
        })
    }

    /// Maps the shard of trajectory `k` (index into `manifest.trajectories`).
    pub fn shard(&self, k: usize) -> Result<Shard, DatasetError> {
        let t = &self.manifest.trajectories[k];
        Shard::open(
            &self.dir.join(&t.shard),
            t.time.len(),
            [t.left, t.right],
            t.bytes,
        )
    }

    /// Frame `frame` of a mapped shard as a training pair: the left finger's observation as
    /// recorded and the right finger's turned by the load-time rotation ([`Rotation180`]),
    /// so that both show the contact in the same place.
    pub fn aligned_pair(&self, shard: &Shard, frame: usize) -> [sensor_models::Observation; 2] {
        [
            shard.observation(0, frame),
            self.rotation.apply(&shard.observation(1, frame)),
        ]
    }

    /// The load-time rotation of the right finger's sensor.
    pub fn rotation(&self) -> &Rotation180 {
        &self.rotation
    }
}
