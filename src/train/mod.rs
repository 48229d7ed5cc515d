//! TactX representation learning (the paper's Section 3 and Appendices B and C) in burn:
//! the per-sensor encoders and decoders ([`model`]), the exact objective ([`loss`]), the
//! training data read from a `tactx generate` folder ([`data`]), pairwise joint training with
//! resumable checkpoints ([`trainer`]), and per-sensor deployment of the trained encoders
//! ([`checkpoint`], [`encode`]).
//!
//! The model code never names a backend: tensors live on a runtime [`burn::tensor::Device`].
//! The default is burn's pure-Rust CPU backend (flex), which burn 0.22 recommends over the
//! deprecated ndarray backend; `--backend ndarray` (cargo feature `ndarray`) selects the
//! latter for comparison, and a GPU backend is one more feature and one more match arm in
//! [`Backend::device`].

pub mod checkpoint;
pub mod data;
pub mod encode;
pub mod loss;
pub mod model;
pub mod trainer;

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::dataset::pairing::PairDataset;
use loss::LossConfig;
use model::ModelConfig;

/// The `[train]` section of an experiment preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Passes over the largest selected pair dataset (paper: 300).
    pub epochs: usize,
    /// Pairs per batch, drawn from every selected pair dataset each step (paper: 64).
    #[serde(default = "batch")]
    pub batch_size: usize,
    /// Adam learning rate (paper: 1e-4).
    #[serde(default = "lr")]
    pub learning_rate: f64,
    /// Adam weight decay, added to the gradient as in torch's `Adam` (paper: 1e-4).
    #[serde(default = "lr")]
    pub weight_decay: f64,
    /// Seed of the initialization, the batch order and the reparameterization noise
    /// (default: the experiment's seed; paper: 42).
    #[serde(default)]
    pub seed: Option<u64>,
    /// Pair datasets to train on (default all three; `["D_DE", "D_EF"]` is the paper's
    /// transitive-alignment test, which never shows D and F together).
    #[serde(default = "all_pairs")]
    pub pairs: Vec<PairDataset>,
    /// Save a checkpoint every this many epochs (and after the last).
    #[serde(default = "ten")]
    pub checkpoint_every: usize,
    /// Checkpoints kept on disk (older ones are deleted).
    #[serde(default = "three")]
    pub keep_checkpoints: usize,
    /// At most this many training frames per sensor for the normalization statistics.
    #[serde(default = "norm_frames")]
    pub norm_frames: usize,
    /// The objective, its weights and schedules.
    #[serde(default)]
    pub loss: LossConfig,
    /// The networks (defaults: the paper's).
    #[serde(default)]
    pub model: ModelConfig,
}

fn batch() -> usize {
    64
}
fn lr() -> f64 {
    1e-4
}
fn all_pairs() -> Vec<PairDataset> {
    PairDataset::ALL.to_vec()
}
fn ten() -> usize {
    10
}
fn three() -> usize {
    3
}
fn norm_frames() -> usize {
    4096
}

impl TrainConfig {
    /// Checks every field; the message names it.
    pub fn validate(&self) -> Result<()> {
        if self.epochs == 0 {
            bail!("field `train.epochs`: expected at least 1");
        }
        if self.batch_size < 2 {
            bail!(
                "field `train.batch_size`: NT-Xent needs at least 2 pairs per batch, got {}",
                self.batch_size
            );
        }
        for (name, v) in [
            ("learning_rate", self.learning_rate),
            ("weight_decay", self.weight_decay),
        ] {
            if !v.is_finite() || v < 0.0 {
                bail!("field `train.{name}`: expected a finite value >= 0, got {v}");
            }
        }
        if self.pairs.is_empty() {
            bail!("field `train.pairs`: expected at least one of D_DE, D_EF, D_FD");
        }
        let mut seen = self.pairs.clone();
        seen.sort();
        seen.dedup();
        if seen.len() != self.pairs.len() {
            bail!("field `train.pairs`: a pair dataset is listed twice");
        }
        if self.checkpoint_every == 0 || self.keep_checkpoints == 0 || self.norm_frames == 0 {
            bail!(
                "fields `train.checkpoint_every`, `train.keep_checkpoints`, `train.norm_frames`: \
                 expected at least 1"
            );
        }
        self.loss
            .validate()
            .map_err(|e| anyhow::anyhow!("field `train.loss`: {e}"))?;
        self.model
            .validate()
            .map_err(|e| anyhow::anyhow!("field `train.model`: {e}"))?;
        Ok(())
    }
}

/// The burn backend that runs the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// burn's pure-Rust CPU backend (the default).
    Flex,
    /// burn's ndarray CPU backend (deprecated in burn 0.22; cargo feature `ndarray`).
    Ndarray,
}

impl Backend {
    /// The inference device of this backend (`.autodiff()` gives the training one).
    pub fn device(self) -> Result<burn::tensor::Device> {
        match self {
            Backend::Flex => Ok(burn::tensor::Device::flex()),
            // Deprecated by burn 0.22; kept selectable so the two CPU backends can be compared.
            #[cfg(feature = "ndarray")]
            #[allow(deprecated)]
            Backend::Ndarray => Ok(burn::tensor::Device::ndarray()),
            #[cfg(not(feature = "ndarray"))]
            Backend::Ndarray => {
                bail!("the ndarray backend is not in this build; rebuild with `--features ndarray`")
            }
        }
    }
}

/// Writes `v` as pretty JSON, atomically.
pub(crate) fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(v)?;
    crate::dataset::shard::write_atomic(path, text.as_bytes())
        .with_context(|| format!("{}: cannot write", path.display()))
}

/// Reads a JSON file; a bad field is named with its path.
pub(crate) fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de)
        .map_err(|e| anyhow::anyhow!("{}: field `{}`: {}", path.display(), e.path(), e.inner()))
}
