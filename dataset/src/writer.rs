//! The one writer of the paired-dataset format.
//!
//! Both producers, the simulator (`tactx generate`) and the devices (`tactx record`), go
//! through [`DatasetWriter`]: it names the shards, stamps the dataset's identity into each,
//! draws the episode-level split, fills the manifest's header (format, channel units,
//! rotation) and writes every file atomically, the manifest last, so a folder with a
//! manifest holds every shard it lists.

use std::path::{Path, PathBuf};

use sensor_models::seed::splitmix64;
use sha2::{Digest, Sha256};

use crate::DatasetError;
use crate::manifest::{FORMAT, LEGACY_IDENTITY, Manifest, Origin, Split, TrajectoryEntry};
use crate::pairing::Mounting;
use crate::parts::{PartRecord, PartSpec};
use crate::shard::{Shard, ShardData, write_shard};

/// The units and encodings of the stored channels (copied into every manifest).
pub const CHANNELS: [&str; 5] = [
    "daimon: depth (mm, positive into the gel), shear x, shear y (mm); stored as int8 with a per-frame, per-channel float32 scale (mm per step): x = q * scale, error <= 0.39 % of the frame's channel peak",
    "eflesh: baseline-subtracted magnetic flux density (uT), float32, ordered x0, y0, z0, ..., x4, y4, z4",
    "flexitac: processed pressure clip(raw - baseline - 25, 0, 100) / 100 in [0, 1], float32, 12 rows (pad y) x 16 columns (pad x); raw wire bytes as uint8",
    "daimon image rows run along pad y (row 0 at -12 mm), columns along pad x",
    "contact: 1 if Daimon |depth| mean > 0.003 mm or FlexiTac grid mean > 0.01 (the paper's gate), else 0",
];

/// How the load-time rotation works (copied into every manifest).
pub const ROTATION: &str = "shards store each finger's reading as recorded; at load time the right finger's sensor is turned by 180 degrees about the gripper's approach axis (pad y): columns mirrored (x -> -x), in-plane x components negated, eFlesh chips at mirrored positions swapped; normal components keep their sign";

/// Salt of the split draw, so it is independent of the trajectory's physics draws.
const SPLIT_SALT: u64 = 0x7370_6c69_745f_7631;

/// The episode-level split: each trajectory goes to validation with probability
/// `val_fraction`, from its own hash, so validation is spread across the recording order.
pub fn split_of(seed: u64, id: u64, val_fraction: f64) -> Split {
    let u = (splitmix64(seed ^ splitmix64(id ^ SPLIT_SALT)) >> 11) as f64 / (1u64 << 53) as f64;
    if u < val_fraction {
        Split::Val
    } else {
        Split::Train
    }
}

/// SHA-256 (lower-case hex) of `text`; of a dataset's resolved settings, its identity
/// ([`Origin::sha256`](crate::manifest::Origin::sha256)).
pub fn config_sha256(text: &str) -> String {
    sha256_hex(text.as_bytes())
}

/// SHA-256 (lower-case hex) of `bytes`: the one digest every file and identity hash of the
/// project is written with.
pub fn sha256_hex(bytes: &[u8]) -> String {
    format!("{:x}", Sha256::digest(bytes))
}

/// The shard file of trajectory `id`, relative to the dataset folder.
pub fn shard_file(id: u64) -> String {
    format!("shards/traj-{id:06}.safetensors")
}

/// What the manifest says of one trajectory besides its frames.
#[derive(Debug, Clone)]
pub struct TrajectoryMeta {
    /// Trajectory id (with the seed, it fixes every random draw).
    pub id: u64,
    /// Which sensor is on which finger.
    pub mounting: Mounting,
    /// Index of the object in the indentor catalogue.
    pub object_id: usize,
    /// Object name.
    pub object: String,
    /// Train or validation ([`split_of`]).
    pub split: Split,
}

/// A dataset folder open for writing.
#[derive(Debug)]
pub struct DatasetWriter {
    dir: PathBuf,
    manifest: Manifest,
}

impl DatasetWriter {
    /// Opens `dir` for a dataset of `origin` (its settings' hash identifies it), creating
    /// `dir/shards/` and removing what interrupted writes left there. A manifest already in
    /// `dir` must have the same identity and magnetometer layout (otherwise `other_preset`
    /// gives the line that says so; [`LEGACY_IDENTITY`] for one of an older build); its
    /// trajectories are kept. `extra_channels` follow [`CHANNELS`] in a new manifest's
    /// channel notes.
    pub fn open(
        dir: &Path,
        origin: Origin,
        eflesh_magnetometers: Vec<[f64; 2]>,
        extra_channels: &[&str],
        other_preset: impl FnOnce(&Manifest) -> String,
    ) -> Result<Self, DatasetError> {
        let config_sha256 = origin.sha256();
        let out_err = |what: String| DatasetError::output(dir.to_path_buf(), what);
        let manifest = if dir.join("manifest.json").exists() {
            let ds = crate::manifest::Dataset::open(dir)?;
            if ds.manifest.settings.is_empty() {
                return Err(out_err(LEGACY_IDENTITY.into()));
            }
            if ds.manifest.config_sha256 != config_sha256 {
                return Err(out_err(other_preset(&ds.manifest)));
            }
            if ds.manifest.eflesh_magnetometers != eflesh_magnetometers {
                return Err(out_err(
                    "was written with another eFlesh magnetometer layout".into(),
                ));
            }
            ds.manifest
        } else if dir.join(crate::parts::PART_FILE).exists() {
            let part = crate::parts::PartRecord::read(dir)?;
            if part.manifest.settings.is_empty() {
                return Err(out_err(LEGACY_IDENTITY.into()));
            }
            if part.manifest.config_sha256 != config_sha256 {
                return Err(out_err(other_preset(&part.manifest)));
            }
            Manifest {
                trajectories: Vec::new(),
                ..part.manifest
            }
        } else {
            Manifest {
                format: FORMAT.into(),
                config: origin.preset,
                settings: origin.settings,
                config_sha256,
                eflesh_magnetometers,
                channels: CHANNELS
                    .iter()
                    .chain(extra_channels)
                    .map(|s| s.to_string())
                    .collect(),
                rotation: ROTATION.into(),
                trajectories: Vec::new(),
            }
        };
        crate::atomic::prepare_dir(&dir.join("shards")).map_err(out_err)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest,
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The manifest as last written (or as it will be started).
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// The id after the largest one in the manifest (0 for an empty dataset).
    pub fn next_id(&self) -> u64 {
        self.manifest
            .trajectories
            .iter()
            .map(|t| t.id + 1)
            .max()
            .unwrap_or(0)
    }

    fn entry(
        meta: &TrajectoryMeta,
        bytes: u64,
        time: Vec<f64>,
        contact: &[bool],
    ) -> TrajectoryEntry {
        TrajectoryEntry {
            id: meta.id,
            shard: shard_file(meta.id),
            bytes,
            mounting: meta.mounting.label(),
            pair: meta.mounting.pair(),
            left: meta.mounting.left,
            right: meta.mounting.right,
            object_id: meta.object_id,
            object: meta.object.clone(),
            split: meta.split,
            time,
            contact: contact.iter().map(|&c| u8::from(c)).collect(),
        }
    }

    /// The entry of trajectory `meta.id` if its shard is already on disk whole (it was
    /// renamed into place), maps, has `frames` frames and came from this preset: what a
    /// resumed run keeps.
    pub fn existing(&self, meta: &TrajectoryMeta, frames: usize) -> Option<TrajectoryEntry> {
        let path = self.dir.join(shard_file(meta.id));
        let len = std::fs::metadata(&path).ok()?.len();
        let sides = [meta.mounting.left, meta.mounting.right];
        let shard = Shard::open(&path, frames, sides, len).ok()?;
        (shard.config_sha256() == Some(self.manifest.config_sha256.as_str()))
            .then(|| Self::entry(meta, len, shard.time(), &shard.contact()))
    }

    /// Writes one trajectory's shard (stamped with this preset's hash) atomically and returns
    /// its manifest entry; the manifest itself is not touched, so shards can be written from
    /// many threads. `data.sensors` must be the mounting's.
    pub fn write_shard(
        &self,
        meta: &TrajectoryMeta,
        mut data: ShardData,
    ) -> Result<TrajectoryEntry, DatasetError> {
        let path = self.dir.join(shard_file(meta.id));
        if data.sensors != [meta.mounting.left, meta.mounting.right] {
            return Err(DatasetError::output(
                path,
                format!(
                    "observations of {:?} for mounting {}",
                    data.sensors,
                    meta.mounting.label()
                ),
            ));
        }
        data.config_sha256 = self.manifest.config_sha256.clone();
        let bytes = write_shard(&path, &data)?;
        Ok(Self::entry(meta, bytes, data.time, &data.contact))
    }

    /// Appends `entry` to the manifest and writes the manifest.
    pub fn append(&mut self, entry: TrajectoryEntry) -> Result<&TrajectoryEntry, DatasetError> {
        self.manifest.trajectories.push(entry);
        self.manifest.write(&self.dir)?;
        Ok(self.manifest.trajectories.last().expect("just pushed"))
    }

    /// Makes `entries` (in id order) part `part` of a dataset of `total` trajectories and
    /// writes its `part.json` ([`crate::parts`]); the whole dataset when `part` is
    /// [`PartSpec::WHOLE`], which writes the manifest as [`Self::finish`] does.
    pub fn finish_part(
        self,
        entries: Vec<TrajectoryEntry>,
        part: PartSpec,
        total: u64,
    ) -> Result<Manifest, DatasetError> {
        if part == PartSpec::WHOLE {
            return self.finish(entries);
        }
        let mut manifest = self.manifest;
        manifest.trajectories = entries;
        let record = PartRecord {
            format: crate::parts::PART_FORMAT.into(),
            part,
            total,
            manifest,
        };
        record.write(&self.dir)?;
        Ok(record.manifest)
    }

    /// Makes `entries` (in id order) the whole dataset and writes the manifest.
    pub fn finish(mut self, entries: Vec<TrajectoryEntry>) -> Result<Manifest, DatasetError> {
        self.manifest.trajectories = entries;
        self.manifest.write(&self.dir)?;
        Ok(self.manifest)
    }
}
