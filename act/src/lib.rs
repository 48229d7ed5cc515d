//! ACT (Action Chunking with Transformers; Zhao, Kumar, Levine, Finn, "Learning Fine-Grained
//! Bimanual Manipulation with Low-Cost Hardware", RSS 2023) in burn, as the TactX paper's
//! baseline policy with its "Shared ACT hyperparameters" ([`ActConfig::paper`]).
//!
//! The behaviour followed is the reference implementation, github.com/tonyzhaozh/act
//! (`detr/models/detr_vae.py`, `detr/models/transformer.py`, `detr/models/backbone.py`,
//! `detr/models/position_encoding.py`, `policy.py`, `imitate_episodes.py`), itself built on
//! DETR, github.com/facebookresearch/detr:
//!
//! - a CVAE encoder over `[CLS, state, actions]` gives the posterior of a style variable z
//!   ([`cvae`]); at inference z = 0;
//! - a ResNet backbone per image stream ([`resnet`]) gives feature-map tokens with 2-D sine
//!   position embeddings ([`position`]);
//! - a post-norm DETR transformer ([`layers`]) encodes `[z, state, tactile, images]` and
//!   decodes `chunk` learned queries into an action chunk ([`model`]);
//! - the loss is L1 over valid steps plus a weighted KL ([`loss`]);
//! - at deployment, overlapping chunks are averaged by temporal ensembling ([`ensemble`]).
//!
//! Where this crate departs from the reference (the L1 normalization, the decoder layer that
//! is read, the ensemble bookkeeping) the item's docs and `docs/act.md` say so.
//!
//! Model code never names a backend: tensors live on a runtime [`burn::prelude::Device`]
//! (`Device::flex()`, or `.autodiff()` of one for training).

#![warn(missing_docs)]

pub mod config;
pub mod cvae;
pub mod ensemble;
pub mod layers;
pub mod loss;
pub mod model;
pub mod position;
pub mod resnet;
pub mod tactile;

pub use config::{ActConfig, ActConfigError, ResNetConfig, TactileConfig};
pub use ensemble::TemporalEnsemble;
pub use loss::{ActLosses, act_loss, kl_standard_normal};
pub use model::{
    Act, ActInput, ActOutput, ActTarget, ObservationTokens, TactileInput,
    batch_norm_parameter_count, parameter_count, stable_ids,
};
pub use resnet::{ResNet, TorchvisionLoad, TorchvisionLoadError};
