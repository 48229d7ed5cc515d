//! The architecture as data: [`ActConfig`] (the paper's "Shared ACT hyperparameters" table as
//! its [`ActConfig::paper`] preset), the tactile input variants ([`TactileConfig`]) and the
//! ResNet backbones ([`ResNetConfig`]).

use serde::{Deserialize, Serialize};

/// A ResNet of basic blocks in torchvision's layout: a 7x7/2 convolution stem with batch norm,
/// ReLU and a 3x3/2 max pool, then four stages (`layer1` .. `layer4`) of basic blocks, the
/// first stage at stride 1 and the others halving the resolution. The network ends at the
/// `layer4` feature map (no pooling, no `fc`), as DETR's and ACT's backbones do.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ResNetConfig {
    /// Output channels of `layer1` .. `layer4`; the stem has `widths[0]` channels, as in
    /// torchvision. ResNet-18: `[64, 128, 256, 512]`.
    pub widths: [usize; 4],
    /// Basic blocks per stage. ResNet-18: `[2, 2, 2, 2]` (ResNet-34: `[3, 4, 6, 3]`).
    pub blocks: [usize; 4],
    /// Batch norm with fixed statistics and affine parameters, as ACT's backbone
    /// (`FrozenBatchNorm2d` in `detr/models/backbone.py`): every batch-norm layer normalizes
    /// with its stored running statistics and its scale and shift are not trained. With
    /// `false` the layers are ordinary trainable batch norm using batch statistics in training.
    pub frozen_batch_norm: bool,
}

impl ResNetConfig {
    /// ResNet-18 with frozen batch norm, as ACT uses.
    pub fn resnet18() -> Self {
        Self {
            widths: [64, 128, 256, 512],
            blocks: [2, 2, 2, 2],
            frozen_batch_norm: true,
        }
    }

    /// A narrow ResNet-18 (same depth and strides, widths 4/8/8/16) for tests.
    pub fn tiny() -> Self {
        Self {
            widths: [4, 8, 8, 16],
            blocks: [2, 2, 2, 2],
            frozen_batch_norm: true,
        }
    }

    /// Channels of the `layer4` feature map.
    pub fn out_channels(&self) -> usize {
        self.widths[3]
    }

    /// Side of the `layer4` map for an input side of `n` pixels (stem /2, pool /2, three
    /// stride-2 stages), following the convolution arithmetic of each stride-2 step.
    pub fn output_side(&self, n: usize) -> usize {
        // conv 7x7/2 pad 3, max pool 3x3/2 pad 1, three 3x3/2 pad 1: each (n + 2p - k) / 2 + 1.
        let mut s = (n + 6 - 7) / 2 + 1;
        for _ in 0..4 {
            s = (s + 2 - 3) / 2 + 1;
        }
        s
    }
}

/// How the tactile signal of each finger enters the policy.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum TactileConfig {
    /// Vision-only ACT: no tactile tokens.
    None,
    /// Each finger's RGB composite through a second ResNet (one shared by the fingers, separate
    /// from the cameras'), a 1x1 projection to the hidden size, and its spatial tokens with 2-D
    /// sine position embeddings appended to the camera tokens.
    Image {
        /// The tactile backbone.
        backbone: ResNetConfig,
    },
    /// Each finger's vector (192-D FlexiTac, 15-D eFlesh, 16-D TactX latent, 1-D binary
    /// contact) through an MLP `dim -> hidden[0] -> ... -> hidden_dim` (ReLU between layers,
    /// weights shared by the fingers) to one token per finger, each finger with its own learned
    /// position embedding.
    Vector {
        /// Input width per finger.
        dim: usize,
        /// Hidden widths of the MLP (the paper: `[64, 128]`).
        hidden: Vec<usize>,
    },
}

/// The ACT architecture. Every size the model has comes from here.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ActConfig {
    /// Transformer width (`hidden_dim`).
    pub hidden_dim: usize,
    /// Attention heads in every attention layer.
    pub n_heads: usize,
    /// Layers of the transformer encoder over the observation tokens.
    pub enc_layers: usize,
    /// Layers of the transformer decoder over the action queries.
    pub dec_layers: usize,
    /// Layers of the CVAE encoder (same layer form as the transformer encoder).
    pub cvae_enc_layers: usize,
    /// Inner width of every feed-forward block (`dim_feedforward`).
    pub ffn_dim: usize,
    /// Dropout in every attention and feed-forward block.
    pub dropout: f64,
    /// Size of the CVAE latent z.
    pub latent_dim: usize,
    /// Actions per predicted chunk (`num_queries`).
    pub chunk: usize,
    /// Proprioceptive state width the model reads.
    pub state_dim: usize,
    /// Action width the model predicts.
    pub action_dim: usize,
    /// Camera streams; all go through the one camera backbone.
    pub cameras: usize,
    /// Fingers with a tactile signal (ignored for [`TactileConfig::None`]).
    pub fingers: usize,
    /// The camera backbone.
    pub camera_backbone: ResNetConfig,
    /// The tactile input.
    pub tactile: TactileConfig,
    /// Read the action head from the FIRST decoder layer's output (after the final layer
    /// norm), as the original implementation effectively does, instead of the last layer's.
    ///
    /// In tonyzhaozh/act, `build_transformer` sets `return_intermediate_dec=True`, so the
    /// decoder returns the stack of every layer's normalized output, and `DETRVAE.forward`
    /// takes `self.transformer(...)[0]`: index 0 of that stack, the first layer. The other
    /// decoder layers are computed but do not reach the loss. `false` (the default) reads the
    /// last layer, as the paper describes.
    #[serde(default)]
    pub first_decoder_layer_only: bool,
}

/// A configuration that cannot build a model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ActConfigError {
    /// A size that must be positive is zero.
    #[error("`{0}` must be positive")]
    Zero(&'static str),
    /// The heads do not divide the width.
    #[error("hidden_dim {hidden_dim} is not a multiple of n_heads {n_heads}")]
    Heads {
        /// The width.
        hidden_dim: usize,
        /// The heads.
        n_heads: usize,
    },
    /// The 2-D sine embedding splits the width in two halves of sin/cos pairs.
    #[error("hidden_dim {0} must be a multiple of 4 (2-D sine position embedding)")]
    SineWidth(usize),
    /// Dropout outside `[0, 1)`.
    #[error("dropout {0} is not in [0, 1)")]
    Dropout(f64),
}

impl ActConfig {
    /// The paper's "Shared ACT hyperparameters": width 512, 8 heads, 4 encoder and 7 decoder
    /// layers, feed-forward 3200, dropout 0.1, CVAE encoder of 4 layers, latent 32, chunk 64,
    /// state and action width 8, two cameras through a ResNet-18, vision only.
    pub fn paper() -> Self {
        Self {
            hidden_dim: 512,
            n_heads: 8,
            enc_layers: 4,
            dec_layers: 7,
            cvae_enc_layers: 4,
            ffn_dim: 3200,
            dropout: 0.1,
            latent_dim: 32,
            chunk: 64,
            state_dim: 8,
            action_dim: 8,
            cameras: 2,
            fingers: 2,
            camera_backbone: ResNetConfig::resnet18(),
            tactile: TactileConfig::None,
            first_decoder_layer_only: false,
        }
    }

    /// A small model of the same structure for tests: width 32, 4 heads, 2 layers everywhere
    /// (3 decoder layers), chunk 8, latent 4, two cameras through [`ResNetConfig::tiny`].
    pub fn tiny() -> Self {
        Self {
            hidden_dim: 32,
            n_heads: 4,
            enc_layers: 2,
            dec_layers: 3,
            cvae_enc_layers: 2,
            ffn_dim: 64,
            dropout: 0.1,
            latent_dim: 4,
            chunk: 8,
            state_dim: 8,
            action_dim: 8,
            cameras: 2,
            fingers: 2,
            camera_backbone: ResNetConfig::tiny(),
            tactile: TactileConfig::None,
            first_decoder_layer_only: false,
        }
    }

    /// Tokens the transformer encoder sees besides the image ones: the latent, the state and,
    /// for [`TactileConfig::Vector`], one per finger. These carry learned position embeddings.
    pub fn non_image_tokens(&self) -> usize {
        2 + match self.tactile {
            TactileConfig::Vector { .. } => self.fingers,
            _ => 0,
        }
    }

    /// Checks every constraint [`ActConfig::init`] relies on.
    pub fn validate(&self) -> Result<(), ActConfigError> {
        let positive = [
            ("hidden_dim", self.hidden_dim),
            ("n_heads", self.n_heads),
            ("enc_layers", self.enc_layers),
            ("dec_layers", self.dec_layers),
            ("cvae_enc_layers", self.cvae_enc_layers),
            ("ffn_dim", self.ffn_dim),
            ("latent_dim", self.latent_dim),
            ("chunk", self.chunk),
            ("state_dim", self.state_dim),
            ("action_dim", self.action_dim),
            ("cameras", self.cameras),
        ];
        for (name, v) in positive {
            if v == 0 {
                return Err(ActConfigError::Zero(name));
            }
        }
        let mut backbones = vec![&self.camera_backbone];
        match &self.tactile {
            TactileConfig::None => {}
            TactileConfig::Image { backbone } => backbones.push(backbone),
            TactileConfig::Vector { dim, hidden } => {
                if *dim == 0 {
                    return Err(ActConfigError::Zero("tactile.vector.dim"));
                }
                if hidden.contains(&0) {
                    return Err(ActConfigError::Zero("tactile.vector.hidden"));
                }
            }
        }
        if !matches!(self.tactile, TactileConfig::None) && self.fingers == 0 {
            return Err(ActConfigError::Zero("fingers"));
        }
        for b in backbones {
            if b.widths.contains(&0) {
                return Err(ActConfigError::Zero("backbone.widths"));
            }
            if b.blocks.contains(&0) {
                return Err(ActConfigError::Zero("backbone.blocks"));
            }
        }
        if !self.hidden_dim.is_multiple_of(self.n_heads) {
            return Err(ActConfigError::Heads {
                hidden_dim: self.hidden_dim,
                n_heads: self.n_heads,
            });
        }
        if !self.hidden_dim.is_multiple_of(4) {
            return Err(ActConfigError::SineWidth(self.hidden_dim));
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return Err(ActConfigError::Dropout(self.dropout));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_round_trip_through_json() {
        for c in [ActConfig::paper(), ActConfig::tiny()] {
            c.validate().unwrap();
            let text = serde_json::to_string(&c).unwrap();
            let back: ActConfig = serde_json::from_str(&text).unwrap();
            assert_eq!(back, c);
        }
        let mut v = ActConfig::tiny();
        v.tactile = TactileConfig::Vector {
            dim: 15,
            hidden: vec![64, 128],
        };
        let text = serde_json::to_string(&v).unwrap();
        assert!(text.contains("\"vector\""), "{text}");
        assert_eq!(serde_json::from_str::<ActConfig>(&text).unwrap(), v);
    }

    #[test]
    fn invalid_configs_are_refused() {
        let mut c = ActConfig::tiny();
        c.n_heads = 5;
        assert!(matches!(c.validate(), Err(ActConfigError::Heads { .. })));
        let mut c = ActConfig::tiny();
        c.hidden_dim = 30;
        c.n_heads = 6;
        assert_eq!(c.validate(), Err(ActConfigError::SineWidth(30)));
        let mut c = ActConfig::tiny();
        c.chunk = 0;
        assert_eq!(c.validate(), Err(ActConfigError::Zero("chunk")));
        let mut c = ActConfig::tiny();
        c.dropout = 1.0;
        assert_eq!(c.validate(), Err(ActConfigError::Dropout(1.0)));
    }

    #[test]
    fn output_side_follows_the_strides() {
        let r = ResNetConfig::resnet18();
        // 224 -> 112 -> 56 -> 28 -> 14 -> 7 (torchvision's ResNet-18 on ImageNet crops).
        assert_eq!(r.output_side(224), 7);
        assert_eq!(r.output_side(480), 15);
        assert_eq!(r.output_side(640), 20);
        assert_eq!(r.output_side(240), 8);
        assert_eq!(r.output_side(320), 10);
    }
}
