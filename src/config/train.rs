//! The `[train]` section: TactX training, its objective (the paper's Appendix C) and its
//! networks' shapes (Appendix B).

use anyhow::{Result, bail};
use sensor_models::observation::{FLEXITAC_COLS, FLEXITAC_ROWS};
use serde::{Deserialize, Serialize};

use dataset::PairDataset;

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
    /// At most this many training trajectories per pair dataset, evenly spaced over the
    /// manifest's order so that every mounting and object stays represented (default: all);
    /// the data axis of the scaling curves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train_trajectories: Option<usize>,
    /// Steps per epoch (default: one pass over the largest selected pair dataset); the
    /// compute axis of the scaling curves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps_per_epoch: Option<usize>,
    /// At most this many frames per sensor and split for the per-epoch latent diagnostics
    /// ([`diagnose`]); the training ones are a fixed, evenly spaced subset.
    #[serde(default = "diagnostic_frames")]
    pub diagnostic_frames: usize,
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
fn diagnostic_frames() -> usize {
    512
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
        if self.train_trajectories == Some(0) || self.steps_per_epoch == Some(0) {
            bail!(
                "fields `train.train_trajectories`, `train.steps_per_epoch`: expected at least 1"
            );
        }
        if self.diagnostic_frames < 2 {
            bail!("field `train.diagnostic_frames`: expected at least 2");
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

/// Which objective trains the model (the paper's comparison of Section 4).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum Objective {
    /// Full TactX: reconstruction + alpha(t) NT-Xent + beta(t) KL.
    Tactx,
    /// Reconstruction and KL only (no alignment term).
    ReconOnly,
    /// The NT-Xent term alone, at full weight from the first epoch (there is no reconstruction
    /// to go first), with neither decoders nor KL.
    ContrastiveOnly,
    /// As TactX with NT-Xent replaced by a direct L2 pull between paired means.
    L2Align,
}

impl Objective {
    /// Name as written in configs and reports.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Tactx => "tactx",
            Objective::ReconOnly => "recon_only",
            Objective::ContrastiveOnly => "contrastive_only",
            Objective::L2Align => "l2_align",
        }
    }
}

/// Weights and schedules of the objective (the paper's Appendix C).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LossConfig {
    /// Which objective.
    #[serde(default = "default_objective")]
    pub objective: Objective,
    /// lambda_recon.
    #[serde(default = "one")]
    pub lambda_recon: f64,
    /// beta_max of the KL warm-up.
    #[serde(default = "beta_max")]
    pub beta_max: f64,
    /// How the KL term is reduced over the latent dimensions (see [`KlReduction`]).
    #[serde(default)]
    pub kl_reduction: KlReduction,
    /// Epochs over which beta rises linearly from 0 to `beta_max`.
    #[serde(default = "thirty")]
    pub beta_warmup_epochs: f64,
    /// Final alignment weight.
    #[serde(default = "one")]
    pub alpha_max: f64,
    /// Alignment weight at epoch 0 (the paper's "start 0").
    #[serde(default)]
    pub alpha_start: f64,
    /// Epochs over which alpha rises linearly from `alpha_start` to `alpha_max` (the
    /// reconstruction-first curriculum; the paper gives no length, 30 matches beta's); 0 gives
    /// `alpha_max` from the start.
    #[serde(default = "thirty")]
    pub alpha_warmup_epochs: f64,
    /// NT-Xent temperature tau (paper 0.01; its variant 0.03).
    #[serde(default = "tau")]
    pub temperature: f64,
}

fn default_objective() -> Objective {
    Objective::Tactx
}
fn one() -> f64 {
    1.0
}
fn beta_max() -> f64 {
    0.1
}
fn thirty() -> f64 {
    30.0
}
fn tau() -> f64 {
    0.01
}

impl Default for LossConfig {
    fn default() -> Self {
        toml::from_str("").expect("every field has a default")
    }
}

/// The three weights of one epoch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// On L_recon.
    pub recon: f64,
    /// On L_align.
    pub align: f64,
    /// On L_KL.
    pub kl: f64,
}

fn ramp(start: f64, end: f64, epochs: f64, progress: f64) -> f64 {
    if epochs <= 0.0 {
        return end;
    }
    start + (end - start) * (progress / epochs).clamp(0.0, 1.0)
}

impl LossConfig {
    /// Checks the values; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        let finite_nonneg = [
            ("lambda_recon", self.lambda_recon),
            ("beta_max", self.beta_max),
            ("beta_warmup_epochs", self.beta_warmup_epochs),
            ("alpha_max", self.alpha_max),
            ("alpha_start", self.alpha_start),
            ("alpha_warmup_epochs", self.alpha_warmup_epochs),
        ];
        for (name, v) in finite_nonneg {
            if !v.is_finite() || v < 0.0 {
                return Err(format!("`{name}` must be finite and >= 0, got {v}"));
            }
        }
        if !(self.temperature.is_finite() && self.temperature > 0.0) {
            return Err(format!(
                "`temperature` must be > 0, got {}",
                self.temperature
            ));
        }
        Ok(())
    }

    /// lambda, alpha(t), beta(t) at the start of `epoch` (0-based).
    pub fn weights(&self, epoch: usize) -> Weights {
        self.weights_at(epoch as f64)
    }

    /// lambda, alpha(t), beta(t) after `progress` epochs of training (fractional), for the
    /// chosen objective. The trainer takes them at the start of each epoch.
    pub fn weights_at(&self, progress: f64) -> Weights {
        let epoch = progress;
        let alpha = ramp(
            self.alpha_start,
            self.alpha_max,
            self.alpha_warmup_epochs,
            epoch,
        );
        let beta = ramp(0.0, self.beta_max, self.beta_warmup_epochs, epoch);
        match self.objective {
            Objective::Tactx | Objective::L2Align => Weights {
                recon: self.lambda_recon,
                align: alpha,
                kl: beta,
            },
            Objective::ReconOnly => Weights {
                recon: self.lambda_recon,
                align: 0.0,
                kl: beta,
            },
            Objective::ContrastiveOnly => Weights {
                recon: 0.0,
                align: self.alpha_max,
                kl: 0.0,
            },
        }
    }

    /// Whether the decoders take part (reconstruction has a weight).
    pub fn reconstructs(&self) -> bool {
        self.objective != Objective::ContrastiveOnly
    }
}

/// How the KL term is reduced over the latent's dimensions before beta weighs it.
///
/// The paper writes that each reconstruction term "is mean-reduced over its target" and does
/// not state the KL's reduction. Both readings are common in VAE code: the sum over the
/// latent (the exact KL of the diagonal posterior, as in Kingma and Welling's ELBO) and the
/// mean over its elements (`F.kl_div`-style `mean` reduction, or a `.mean()` over the whole
/// `[batch, d]` tensor). Against an L1 mean-reduced over thousands of target elements, the
/// sum at beta 0.1 makes every nat the latent carries cost 0.1, `d` times what the mean
/// reading charges; see README's "Does the latent carry the contact?" for what each gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KlReduction {
    /// Summed over the latent dimensions, averaged over the batch.
    #[default]
    Sum,
    /// Averaged over the latent dimensions and the batch (the sum divided by `d`).
    Mean,
}

/// Shapes of every network. The defaults are the paper's architecture exactly; smaller
/// presets keep the structure and shrink the knobs named here.
///
/// A plain serde struct that implements burn's [`burn::config::Config`] (JSON save/load)
/// rather than `#[derive(Config)]`: the derive's deserializer neither fills a default for a
/// field a TOML preset leaves out nor rejects a misspelled one, and presets need both.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelConfig {
    /// Shared latent dimension d (paper: 16).
    pub latent_dim: usize,
    /// Width of every backbone's output feature and of the projection head's hidden layer
    /// (paper: 512).
    pub feature_dim: usize,
    /// Side of the Daimon input (px): the 224 x 224 frames are area-averaged by an integer
    /// factor to this size (paper: 224, none).
    pub daimon_resolution: usize,
    /// Daimon ResNet stem channels (ResNet-18: 64).
    pub daimon_stem: usize,
    /// Daimon ResNet stage widths (ResNet-18: 64, 128, 256, 512); a last width other than
    /// `feature_dim` is followed by a linear map to it.
    pub daimon_widths: Vec<usize>,
    /// Basic blocks per stage (ResNet-18: 2 each).
    pub daimon_blocks: Vec<usize>,
    /// Channels of the Daimon decoder's transposed-convolution stages, each doubling the
    /// resolution; the first stage starts at `daimon_resolution / 2^len` (paper preset: 7).
    pub daimon_decoder: Vec<usize>,
    /// eFlesh MLP hidden widths (paper: 64, 128, 256), then `feature_dim`.
    pub eflesh_hidden: Vec<usize>,
    /// FlexiTac residual CNN stage widths; stages after the first halve the resolution.
    pub flexitac_widths: Vec<usize>,
}

impl Default for ModelConfig {
    fn default() -> Self {
        Self {
            latent_dim: 16,
            feature_dim: 512,
            daimon_resolution: 224,
            daimon_stem: 64,
            daimon_widths: vec![64, 128, 256, 512],
            daimon_blocks: vec![2, 2, 2, 2],
            daimon_decoder: vec![256, 128, 64, 32, 16],
            eflesh_hidden: vec![64, 128, 256],
            flexitac_widths: vec![32, 64, 128],
        }
    }
}

impl ModelConfig {
    /// Checks the shapes; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        let nonzero = |name: &str, v: &[usize]| {
            if v.is_empty() || v.contains(&0) {
                Err(format!(
                    "`{name}` must be a non-empty list of positive sizes"
                ))
            } else {
                Ok(())
            }
        };
        if self.latent_dim == 0 || self.feature_dim == 0 || self.daimon_stem == 0 {
            return Err("`latent_dim`, `feature_dim` and `daimon_stem` must be positive".into());
        }
        nonzero("daimon_widths", &self.daimon_widths)?;
        nonzero("daimon_blocks", &self.daimon_blocks)?;
        nonzero("daimon_decoder", &self.daimon_decoder)?;
        nonzero("eflesh_hidden", &self.eflesh_hidden)?;
        nonzero("flexitac_widths", &self.flexitac_widths)?;
        if self.daimon_widths.len() != self.daimon_blocks.len() {
            return Err("`daimon_widths` and `daimon_blocks` must have the same length".into());
        }
        let r = self.daimon_resolution;
        if r == 0 || !sensor_models::observation::DAIMON_SIZE.is_multiple_of(r) {
            return Err(format!(
                "`daimon_resolution` must divide {}, got {r}",
                sensor_models::observation::DAIMON_SIZE
            ));
        }
        let up = 1usize << self.daimon_decoder.len();
        if !r.is_multiple_of(up) {
            return Err(format!(
                "`daimon_resolution` {r} must be divisible by 2^{} (one doubling per \
                 `daimon_decoder` stage)",
                self.daimon_decoder.len()
            ));
        }
        let stages = self.flexitac_widths.len() - 1;
        if !FLEXITAC_ROWS.is_multiple_of(1 << stages) || !FLEXITAC_COLS.is_multiple_of(1 << stages)
        {
            return Err(format!(
                "`flexitac_widths` has {stages} down-sampling stages; the {FLEXITAC_ROWS} x \
                 {FLEXITAC_COLS} grid allows at most 2"
            ));
        }
        Ok(())
    }
}
