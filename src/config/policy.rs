//! `[policy]`: ACT policies trained on the demonstrations (`tactx policy train`), their
//! closed-loop evaluation (`tactx policy eval`) and the transfer study of `tactx reproduce`.
//! Defaults are the paper's Appendix D tables ("Shared ACT hyperparameters",
//! "Tactile-specific ACT settings").

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

/// `[policy]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PolicyConfig {
    /// Training steps (the paper: 50,000).
    pub steps: usize,
    /// Batch size (the paper: 8).
    pub batch_size: usize,
    /// AdamW learning rate of everything but a raw-Daimon tactile backbone (the paper: 1e-5).
    pub learning_rate: f64,
    /// AdamW learning rate of the raw-Daimon tactile backbone (the paper: 1e-4).
    pub tactile_backbone_learning_rate: f64,
    /// AdamW weight decay (ACT's 1e-4).
    pub weight_decay: f64,
    /// Gradient clipping by global norm (ACT's 10).
    pub grad_clip_norm: f64,
    /// lambda_KL of vision-only and raw-tactile policies (the paper: 10, ACT's default).
    pub kl_weight_raw: f64,
    /// lambda_KL of TactX-latent and binary-contact policies (the paper: 1).
    pub kl_weight_latent: f64,
    /// Floor of the state and action standard deviations (ACT's 1e-2).
    pub std_floor: f64,
    /// Checkpoint every this many steps (the last step always is).
    pub checkpoint_every: usize,
    /// Train on failed demonstrations too (default: successful ones only).
    pub include_failed: bool,
    /// Raw-Daimon input: the composite visualization resized to `[height, width]` (the
    /// paper: its 240 x 320).
    pub daimon_composite: [usize; 2],
    /// Execution at deployment: temporal ensembling (query every step, weights
    /// exp(-k i), i = 0 the oldest prediction) or open-loop chunks.
    pub temporal_ensemble: bool,
    /// k of the ensembling weights (ACT's 0.01).
    pub ensemble_k: f64,
    /// A local torchvision ResNet checkpoint (safetensors, torchvision's names, e.g. an
    /// ImageNet ResNet-18 converted once with `safetensors.torch.save_file(m.state_dict())`)
    /// the camera backbone starts from, as the paper's ImageNet-pretrained one; absent: from
    /// scratch. Nothing is downloaded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera_backbone_init: Option<std::path::PathBuf>,
    /// The ACT architecture.
    pub model: ActArch,
    /// The transfer study of `tactx reproduce` (absent: the policy stage is skipped).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub study: Option<PolicyStudy>,
}

impl Default for PolicyConfig {
    fn default() -> Self {
        Self {
            steps: 50_000,
            batch_size: 8,
            learning_rate: 1e-5,
            tactile_backbone_learning_rate: 1e-4,
            weight_decay: 1e-4,
            grad_clip_norm: 10.0,
            kl_weight_raw: 10.0,
            kl_weight_latent: 1.0,
            std_floor: 1e-2,
            checkpoint_every: 5_000,
            include_failed: false,
            daimon_composite: [240, 320],
            temporal_ensemble: true,
            ensemble_k: 0.01,
            camera_backbone_init: None,
            model: ActArch::default(),
            study: None,
        }
    }
}

/// `[policy.model]`: ACT's architecture. The tactile input (none, a second image backbone,
/// or one token per finger through an MLP) follows from the variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActArch {
    /// Transformer width (512).
    pub hidden: usize,
    /// Attention heads (8).
    pub heads: usize,
    /// Transformer encoder layers (4).
    pub encoder_layers: usize,
    /// Transformer decoder layers (7).
    pub decoder_layers: usize,
    /// CVAE encoder layers (ACT's 4).
    pub cvae_layers: usize,
    /// Feed-forward width (3200).
    pub ffn: usize,
    /// Dropout (0.1).
    pub dropout: f64,
    /// CVAE latent (32).
    pub latent_dim: usize,
    /// Action chunk, and learned queries (64).
    pub chunk: usize,
    /// Stage widths of the camera backbone and of the raw-Daimon backbone, whose stem is as
    /// wide as the first stage (ResNet-18: 64, 128, 256, 512).
    pub backbone_widths: [usize; 4],
    /// Their basic blocks per stage (ResNet-18: 2, 2, 2, 2).
    pub backbone_blocks: [usize; 4],
    /// Batch norm frozen at its stored statistics, as ACT's ImageNet-pretrained backbone
    /// (`FrozenBatchNorm2d`). Off by default: the backbones here train from scratch (nothing
    /// is downloaded), and a frozen batch norm of a fresh network is the identity.
    pub frozen_batch_norm: bool,
    /// Hidden widths of the per-finger tactile MLP (64, 128).
    pub tactile_hidden: Vec<usize>,
    /// Reproduce the original ACT implementation's defect of reading the first decoder
    /// layer's output instead of the last's (off).
    pub first_decoder_layer_only: bool,
}

impl Default for ActArch {
    fn default() -> Self {
        Self {
            hidden: 512,
            heads: 8,
            encoder_layers: 4,
            decoder_layers: 7,
            cvae_layers: 4,
            ffn: 3200,
            dropout: 0.1,
            latent_dim: 32,
            chunk: 64,
            backbone_widths: [64, 128, 256, 512],
            backbone_blocks: [2, 2, 2, 2],
            frozen_batch_norm: false,
            tactile_hidden: vec![64, 128],
            first_decoder_layer_only: false,
        }
    }
}

/// `[policy.study]`: the in-domain and cross-sensor study of the paper's Section 4.4.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PolicyStudy {
    /// Task settings (`pick_and_place`, `pick_and_place_ood`, `insertion`, `wiping`,
    /// `reorientation`); an OOD setting is evaluated with the policies of its base task.
    pub tasks: Vec<String>,
    /// Sensors policies are trained with and deployed on.
    pub sensors: Vec<sensor_models::SensorKind>,
    /// Variants (`vision`, `raw`, `tactx`, `contact`).
    pub variants: Vec<String>,
    /// Training runs per (variant, task, source sensor), each with its own seed (the
    /// paper: 3).
    pub runs: usize,
    /// Closed-loop rollouts per deployment (the paper: 10).
    pub rollouts: u64,
}

impl Default for PolicyStudy {
    fn default() -> Self {
        Self {
            tasks: [
                "pick_and_place",
                "pick_and_place_ood",
                "insertion",
                "wiping",
                "reorientation",
            ]
            .map(String::from)
            .to_vec(),
            sensors: sensor_models::SensorKind::ALL.to_vec(),
            variants: ["vision", "raw", "tactx", "contact"]
                .map(String::from)
                .to_vec(),
            runs: 3,
            rollouts: 10,
        }
    }
}

impl PolicyConfig {
    /// Checks every field; the message names it.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("steps", self.steps),
            ("batch_size", self.batch_size),
            ("checkpoint_every", self.checkpoint_every),
            ("model.hidden", self.model.hidden),
            ("model.heads", self.model.heads),
            ("model.encoder_layers", self.model.encoder_layers),
            ("model.decoder_layers", self.model.decoder_layers),
            ("model.cvae_layers", self.model.cvae_layers),
            ("model.ffn", self.model.ffn),
            ("model.latent_dim", self.model.latent_dim),
            ("model.chunk", self.model.chunk),
            ("daimon_composite[0]", self.daimon_composite[0]),
            ("daimon_composite[1]", self.daimon_composite[1]),
        ];
        for (name, v) in positive {
            if v == 0 {
                bail!("field `policy.{name}`: must be at least 1");
            }
        }
        if !self.model.hidden.is_multiple_of(self.model.heads)
            || !self.model.hidden.is_multiple_of(4)
        {
            bail!(
                "field `policy.model.hidden`: {} must be a multiple of 4 (the 2-D sine position \
                 embedding) and of the {} heads",
                self.model.hidden,
                self.model.heads
            );
        }
        let m = &self.model;
        if m.backbone_widths.contains(&0) || m.backbone_blocks.contains(&0) {
            bail!(
                "field `policy.model.backbone_widths`/`backbone_blocks`: positive widths and \
                 block counts, got {:?} and {:?}",
                m.backbone_widths,
                m.backbone_blocks
            );
        }
        let rates = [
            ("learning_rate", self.learning_rate),
            (
                "tactile_backbone_learning_rate",
                self.tactile_backbone_learning_rate,
            ),
            ("grad_clip_norm", self.grad_clip_norm),
            ("std_floor", self.std_floor),
        ];
        for (name, v) in rates {
            if !(v.is_finite() && v > 0.0) {
                bail!("field `policy.{name}`: expected a positive number, got {v}");
            }
        }
        let weights = [
            ("weight_decay", self.weight_decay),
            ("kl_weight_raw", self.kl_weight_raw),
            ("kl_weight_latent", self.kl_weight_latent),
            ("ensemble_k", self.ensemble_k),
        ];
        for (name, v) in weights {
            if !(v.is_finite() && v >= 0.0) {
                bail!("field `policy.{name}`: expected a number >= 0, got {v}");
            }
        }
        if !(0.0..1.0).contains(&m.dropout) {
            bail!(
                "field `policy.model.dropout`: expected 0 <= p < 1, got {}",
                m.dropout
            );
        }
        if let Some(s) = &self.study {
            if s.runs == 0 || s.rollouts == 0 || s.tasks.is_empty() || s.sensors.is_empty() {
                bail!("field `policy.study`: runs, rollouts, tasks and sensors must be non-empty");
            }
            if s.variants.is_empty() {
                bail!("field `policy.study.variants`: expected at least one");
            }
        }
        Ok(())
    }
}
