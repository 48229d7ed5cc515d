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
//! hash, the split, the manifest's header, atomic writes ([`atomic`]), manifest last.
//!
//! This crate knows the format only: no physics, no learning, no logging. Start at
//! [`manifest::Manifest`].

pub mod atomic;
pub mod format;
pub mod manifest;
pub mod pairing;
pub mod shard;
pub mod writer;

use std::path::PathBuf;

pub use manifest::{Dataset, Manifest, Split, TrajectoryEntry};
pub use pairing::{Mounting, PairDataset};
pub use shard::{Shard, ShardData};
pub use writer::DatasetWriter;

/// What can be wrong with a dataset on disk: one line naming the file and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// The manifest cannot be read or parsed.
    #[error("{path}: {what}")]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// What is wrong, naming the field.
        what: String,
    },
    /// A shard is missing, truncated or corrupted.
    #[error("{path}: {what}")]
    Shard {
        /// The shard file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// The output folder cannot be used.
    #[error("{path}: {what}")]
    Output {
        /// The folder or file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
}
