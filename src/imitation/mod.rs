//! ACT policies on the demonstrations (the paper's Section 4.4 and Appendix D): the tactile
//! variants ([`variant`]), the binary-contact detector ([`contact`]), what a policy reads
//! ([`data`]), policy files ([`checkpoint`]), training ([`trainer`]), deployment through
//! the rollout harness with any sensor ([`deploy`], [`eval`]) and the transfer study of
//! `tactx reproduce` ([`study`]; its tables beside the paper's numbers, [`paper`], in
//! [`tables`]).
//!
//! The network itself is the workspace's `act` crate; this module feeds it the project's
//! demonstrations and observations.

pub mod checkpoint;
pub mod contact;
pub mod data;
pub mod deploy;
pub mod eval;
pub mod paper;
pub mod study;
pub mod tables;
pub mod trainer;
pub mod variant;

use act::{ActConfig, ActInput, ActTarget, ResNetConfig, TactileConfig, TactileInput};
use burn::prelude::*;
use sensor_models::SensorKind;

use crate::config::policy::ActArch;
use data::{ARM_DIM, HostBatch};
pub use variant::Variant;

/// What a policy takes from its demonstrations' preset (stored in the policy file): the
/// seed, the task sections, the cameras and the `[policy]` section.
#[derive(Debug, Clone)]
pub struct PresetView {
    /// The preset's seed.
    pub seed: u64,
    /// `[tasks]`.
    pub tasks: sim::task::TasksConfig,
    /// `[demos].cameras`.
    pub cameras: sim::task::Cameras,
    /// `[policy]`.
    pub policy: crate::config::PolicyConfig,
}

impl PresetView {
    /// Parses the preset `text` (from `path`, which errors name).
    pub fn of(text: &str, path: &std::path::Path) -> anyhow::Result<Self> {
        let exp = crate::config::Experiment::from_text(text, path)?;
        Ok(Self {
            seed: exp.seed,
            tasks: exp.tasks.unwrap_or_default(),
            cameras: exp.demos.unwrap_or_default().cameras,
            policy: exp.policy.unwrap_or_default(),
        })
    }
}

/// The ACT architecture of a policy of `variant` with `sensor` from the preset's
/// `[policy.model]`, for `cameras` camera streams and TactX latents of `latent_dim`.
pub fn act_config(
    arch: &ActArch,
    variant: Variant,
    sensor: SensorKind,
    cameras: usize,
    latent_dim: usize,
) -> ActConfig {
    let backbone = ResNetConfig {
        widths: arch.backbone_widths,
        blocks: arch.backbone_blocks,
        frozen_batch_norm: arch.frozen_batch_norm,
    };
    let tactile = match (variant, variant.vector_dim(sensor, latent_dim)) {
        (Variant::Vision, _) => TactileConfig::None,
        (_, Some(dim)) => TactileConfig::Vector {
            dim,
            hidden: arch.tactile_hidden.clone(),
        },
        (_, None) => TactileConfig::Image {
            backbone: backbone.clone(),
        },
    };
    ActConfig {
        hidden_dim: arch.hidden,
        n_heads: arch.heads,
        enc_layers: arch.encoder_layers,
        dec_layers: arch.decoder_layers,
        cvae_enc_layers: arch.cvae_layers,
        ffn_dim: arch.ffn,
        dropout: arch.dropout,
        latent_dim: arch.latent_dim,
        chunk: arch.chunk,
        state_dim: ARM_DIM,
        action_dim: ARM_DIM,
        cameras,
        fingers: 2,
        camera_backbone: backbone,
        tactile,
        first_decoder_layer_only: arch.first_decoder_layer_only,
    }
}

/// A host batch as the network's input and target, on `device`. `cameras` gives each
/// stream's (height, width); `tactile_size` the raw-Daimon composite's.
pub fn to_tensors(
    b: &HostBatch,
    cfg: &ActConfig,
    camera_hw: [usize; 2],
    tactile_hw: [usize; 2],
    device: &Device,
) -> (ActInput, ActTarget) {
    let n = b.len;
    let [h, w] = camera_hw;
    let images = Tensor::<5>::from_data(
        TensorData::new(b.images.clone(), [n, cfg.cameras, 3, h, w]),
        device,
    );
    let state = Tensor::<2>::from_data(TensorData::new(b.state.clone(), [n, ARM_DIM]), device);
    let tactile = match &cfg.tactile {
        TactileConfig::None => None,
        TactileConfig::Vector { dim, .. } => Some(TactileInput::Vectors(Tensor::<3>::from_data(
            TensorData::new(b.tactile.clone(), [n, cfg.fingers, *dim]),
            device,
        ))),
        TactileConfig::Image { .. } => {
            let [th, tw] = tactile_hw;
            Some(TactileInput::Images(Tensor::<5>::from_data(
                TensorData::new(b.tactile_images.clone(), [n, cfg.fingers, 3, th, tw]),
                device,
            )))
        }
    };
    let target = ActTarget {
        actions: Tensor::<3>::from_data(
            TensorData::new(b.actions.clone(), [n, cfg.chunk, ARM_DIM]),
            device,
        ),
        valid: Tensor::<2>::from_data(TensorData::new(b.valid.clone(), [n, cfg.chunk]), device),
    };
    (
        ActInput {
            images,
            state,
            tactile,
        },
        target,
    )
}
