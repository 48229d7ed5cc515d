//! The paired dataset: the one boundary between generation and training.
//!
//! On disk (a folder): `manifest.json` (the experiment, the sensors' channel units and
//! encodings, one entry per trajectory with its mounting, pair dataset, object, split and
//! per-frame timestamps and contact labels) and `shards/traj-NNNNNN.safetensors`, one per
//! trajectory, holding both fingers' observations as recorded (see [`format`]). Readable from
//! Python with `safetensors.numpy` and `json` alone; read here by memory-mapping
//! ([`manifest::Dataset`], [`shard::Shard`]).
//!
//! Pairing follows the paper's Appendix A ([`pairing`]): three pair datasets D_DE, D_EF, D_FD
//! over six mounting configurations, the one-time 180-degree rotation of one sensor of each
//! pair applied at load time, and the contact gate.
//!
//! Every producer (the simulator through `tactx generate`, the devices through `tactx
//! record`) writes through the one [`writer::DatasetWriter`]: shard naming, the preset's
//! hash, the split, the manifest's header, atomic writes ([`atomic`]), manifest last. A
//! dataset generated in parts on many machines is merged by [`parts::merge`].
//!
//! This crate knows the format only: no physics, no learning, no logging. Start at
//! [`manifest::Manifest`].

pub mod atomic;
pub mod episodes;
pub mod format;
pub mod manifest;
pub mod pairing;
pub mod parts;
pub mod shard;
pub mod writer;

use std::path::PathBuf;

pub use episodes::{DemoManifest, DemoWriter, Demos, EpisodeData};
pub use manifest::{Dataset, Manifest, Origin, Split, TrajectoryEntry};
pub use pairing::{Mounting, PairDataset};
pub use parts::{PartSpec, merge};
pub use shard::{Shard, ShardData};
pub use writer::DatasetWriter;

/// What can be wrong with a dataset on disk: one line naming the file and what was expected.
///
/// Opaque, as urdf-rs's error is: its kind is private, so a new kind of failure is not a
/// breaking change.
#[derive(Debug, thiserror::Error)]
#[error("{}: {what}", path.display())]
pub struct DatasetError {
    kind: Kind,
    path: PathBuf,
    what: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// The manifest cannot be read or parsed.
    Manifest,
    /// A shard is missing, truncated or corrupted.
    Shard,
    /// The output folder (or a file in it) cannot be used.
    Output,
}

impl DatasetError {
    pub(crate) fn manifest(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        Self::new(Kind::Manifest, path, what)
    }
    pub(crate) fn shard(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        Self::new(Kind::Shard, path, what)
    }
    pub(crate) fn output(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        Self::new(Kind::Output, path, what)
    }
    fn new(kind: Kind, path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        Self {
            kind,
            path: path.into(),
            what: what.into(),
        }
    }

    /// The file or folder it is about.
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }

    /// Whether a file that was to be read (the manifest or a shard) is missing, truncated
    /// or malformed, as opposed to an output that cannot be written.
    pub fn is_damaged_input(&self) -> bool {
        self.kind != Kind::Output
    }
}
