//! DETR's transformer layers (`detr/models/transformer.py`, as copied into tonyzhaozh/act), in
//! the post-norm form (`normalize_before=False`).
//!
//! burn's `TransformerEncoderLayer` / `TransformerDecoderLayer` build their attention input as
//! `MhaInput::self_attn(x)` (and `MhaInput::new(x, memory, memory)` for cross-attention): one
//! tensor serves as query, key and value, so a position embedding can only be added to all three
//! or none. DETR adds it to the queries and keys only:
//!
//! - encoder self-attention: `q = k = src + pos`, `v = src`;
//! - decoder self-attention: `q = k = tgt + query_pos`, `v = tgt`;
//! - decoder cross-attention: `q = tgt + query_pos`, `k = memory + pos`, `v = memory`.
//!
//! These layers are therefore written here from burn's `MultiHeadAttention` (with separate
//! query, key and value and a key padding mask), `Linear`, `LayerNorm` and `Dropout`.

use burn::module::Module;
use burn::nn::attention::{MhaInput, MultiHeadAttention, MultiHeadAttentionConfig};
use burn::nn::{
    Dropout, DropoutConfig, Initializer, LayerNorm, LayerNormConfig, Linear, LinearConfig,
};
use burn::prelude::*;
use burn::tensor::activation::relu;

/// Sizes shared by every layer of one stack.
#[derive(Debug, Clone, Copy)]
pub struct LayerDims {
    /// Model width.
    pub d_model: usize,
    /// Attention heads.
    pub n_heads: usize,
    /// Feed-forward inner width.
    pub ffn: usize,
    /// Dropout probability.
    pub dropout: f64,
}

// DETR's `Transformer._reset_parameters` applies `xavier_uniform_` to every matrix.
fn xavier() -> Initializer {
    Initializer::XavierUniform { gain: 1.0 }
}

fn attention(d: LayerDims, device: &Device) -> MultiHeadAttention {
    MultiHeadAttentionConfig::new(d.d_model, d.n_heads)
        .with_dropout(d.dropout)
        .with_initializer(xavier())
        .init(device)
}

fn linear(i: usize, o: usize, device: &Device) -> Linear {
    LinearConfig::new(i, o)
        .with_initializer(xavier())
        .init(device)
}

/// The position-wise feed-forward block `linear2(dropout(relu(linear1(x))))`.
#[derive(Module, Debug)]
pub struct FeedForward {
    /// `d_model -> ffn`.
    pub linear1: Linear,
    /// `ffn -> d_model`.
    pub linear2: Linear,
    /// Dropout between the two.
    pub dropout: Dropout,
}

impl FeedForward {
    fn new(d: LayerDims, device: &Device) -> Self {
        Self {
            linear1: linear(d.d_model, d.ffn, device),
            linear2: linear(d.ffn, d.d_model, device),
            dropout: DropoutConfig::new(d.dropout).init(),
        }
    }

    fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        self.linear2
            .forward(self.dropout.forward(relu(self.linear1.forward(x))))
    }
}

/// DETR `TransformerEncoderLayer.forward_post`.
#[derive(Module, Debug)]
pub struct EncoderLayer {
    /// Self-attention.
    pub self_attn: MultiHeadAttention,
    /// Feed-forward block.
    pub ffn: FeedForward,
    /// Norm after the attention residual.
    pub norm1: LayerNorm,
    /// Norm after the feed-forward residual.
    pub norm2: LayerNorm,
    /// Dropout on the attention output.
    pub dropout1: Dropout,
    /// Dropout on the feed-forward output.
    pub dropout2: Dropout,
}

impl EncoderLayer {
    fn new(d: LayerDims, device: &Device) -> Self {
        Self {
            self_attn: attention(d, device),
            ffn: FeedForward::new(d, device),
            norm1: LayerNormConfig::new(d.d_model).init(device),
            norm2: LayerNormConfig::new(d.d_model).init(device),
            dropout1: DropoutConfig::new(d.dropout).init(),
            dropout2: DropoutConfig::new(d.dropout).init(),
        }
    }

    /// `src`, `pos`: `[b, n, d]`; `pad`: `[b, n]`, true where a token is padding (never
    /// attended to as a key).
    pub fn forward(
        &self,
        src: Tensor<3>,
        pos: &Tensor<3>,
        pad: Option<&Tensor<2, Bool>>,
    ) -> Tensor<3> {
        let qk = src.clone() + pos.clone();
        let mut input = MhaInput::new(qk.clone(), qk, src.clone());
        if let Some(p) = pad {
            input = input.mask_pad(p.clone());
        }
        let attn = self.self_attn.forward(input).context;
        let src = self.norm1.forward(src + self.dropout1.forward(attn));
        let ff = self.ffn.forward(src.clone());
        self.norm2.forward(src + self.dropout2.forward(ff))
    }
}

/// DETR `TransformerEncoder` with `norm=None` (post-norm has no final norm).
#[derive(Module, Debug)]
pub struct Encoder {
    /// The layers, applied in order.
    pub layers: Vec<EncoderLayer>,
}

impl Encoder {
    /// `n_layers` layers of width `d`.
    pub fn new(n_layers: usize, d: LayerDims, device: &Device) -> Self {
        Self {
            layers: (0..n_layers)
                .map(|_| EncoderLayer::new(d, device))
                .collect(),
        }
    }

    /// See [`EncoderLayer::forward`]; `pos` is added to queries and keys of every layer.
    pub fn forward(
        &self,
        mut x: Tensor<3>,
        pos: &Tensor<3>,
        pad: Option<&Tensor<2, Bool>>,
    ) -> Tensor<3> {
        for layer in &self.layers {
            x = layer.forward(x, pos, pad);
        }
        x
    }
}

/// DETR `TransformerDecoderLayer.forward_post`.
#[derive(Module, Debug)]
pub struct DecoderLayer {
    /// Self-attention over the queries.
    pub self_attn: MultiHeadAttention,
    /// Cross-attention from the queries to the encoder memory (DETR `multihead_attn`).
    pub cross_attn: MultiHeadAttention,
    /// Feed-forward block.
    pub ffn: FeedForward,
    /// Norm after self-attention.
    pub norm1: LayerNorm,
    /// Norm after cross-attention.
    pub norm2: LayerNorm,
    /// Norm after the feed-forward block.
    pub norm3: LayerNorm,
    /// Dropout on the self-attention output.
    pub dropout1: Dropout,
    /// Dropout on the cross-attention output.
    pub dropout2: Dropout,
    /// Dropout on the feed-forward output.
    pub dropout3: Dropout,
}

impl DecoderLayer {
    fn new(d: LayerDims, device: &Device) -> Self {
        Self {
            self_attn: attention(d, device),
            cross_attn: attention(d, device),
            ffn: FeedForward::new(d, device),
            norm1: LayerNormConfig::new(d.d_model).init(device),
            norm2: LayerNormConfig::new(d.d_model).init(device),
            norm3: LayerNormConfig::new(d.d_model).init(device),
            dropout1: DropoutConfig::new(d.dropout).init(),
            dropout2: DropoutConfig::new(d.dropout).init(),
            dropout3: DropoutConfig::new(d.dropout).init(),
        }
    }

    /// `tgt`, `query_pos`: `[b, q, d]`; `memory`, `pos`: `[b, n, d]`.
    pub fn forward(
        &self,
        tgt: Tensor<3>,
        memory: &Tensor<3>,
        pos: &Tensor<3>,
        query_pos: &Tensor<3>,
    ) -> Tensor<3> {
        let qk = tgt.clone() + query_pos.clone();
        let attn = self
            .self_attn
            .forward(MhaInput::new(qk.clone(), qk, tgt.clone()))
            .context;
        let tgt = self.norm1.forward(tgt + self.dropout1.forward(attn));
        let attn = self
            .cross_attn
            .forward(MhaInput::new(
                tgt.clone() + query_pos.clone(),
                memory.clone() + pos.clone(),
                memory.clone(),
            ))
            .context;
        let tgt = self.norm2.forward(tgt + self.dropout2.forward(attn));
        let ff = self.ffn.forward(tgt.clone());
        self.norm3.forward(tgt + self.dropout3.forward(ff))
    }
}

/// DETR `TransformerDecoder` with its final `LayerNorm`.
#[derive(Module, Debug)]
pub struct Decoder {
    /// The layers, applied in order.
    pub layers: Vec<DecoderLayer>,
    /// Final norm (DETR `decoder_norm`), applied to the output that is read.
    pub norm: LayerNorm,
}

impl Decoder {
    /// `n_layers` layers of width `d`.
    pub fn new(n_layers: usize, d: LayerDims, device: &Device) -> Self {
        Self {
            layers: (0..n_layers)
                .map(|_| DecoderLayer::new(d, device))
                .collect(),
            norm: LayerNormConfig::new(d.d_model).init(device),
        }
    }

    /// The normalized output of the last layer, or with `first_layer_only` of the first layer
    /// (what ACT's `hs[0]` of the stacked intermediate outputs is: `norm(layer_0(tgt))`; the
    /// layers after the first cannot affect it, so they are not run).
    pub fn forward(
        &self,
        mut tgt: Tensor<3>,
        memory: &Tensor<3>,
        pos: &Tensor<3>,
        query_pos: &Tensor<3>,
        first_layer_only: bool,
    ) -> Tensor<3> {
        let n = if first_layer_only {
            1
        } else {
            self.layers.len()
        };
        for layer in &self.layers[..n] {
            tgt = layer.forward(tgt, memory, pos, query_pos);
        }
        self.norm.forward(tgt)
    }
}
