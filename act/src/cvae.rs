//! ACT's CVAE encoder (`DETRVAE.forward`, the `is_training` branch): a transformer encoder over
//! `[CLS, state, a_1 .. a_chunk]` whose CLS output is projected to the posterior
//! `(mu, log_var)` of the style variable z.

use burn::module::Module;
use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig};
use burn::prelude::*;

use crate::layers::{Encoder, LayerDims};
use crate::position::sinusoid_table_tensor;

/// The CVAE encoder, its parameters named as the original's (`cls_embed`,
/// `encoder_joint_proj`, `encoder_action_proj`, `encoder`, `latent_proj`).
#[derive(Module, Debug)]
pub struct CvaeEncoder {
    /// The learned CLS token (`Embedding(1, hidden)`).
    pub cls_embed: Embedding,
    /// State -> hidden.
    pub encoder_joint_proj: Linear,
    /// Action -> hidden.
    pub encoder_action_proj: Linear,
    /// The transformer encoder (post-norm, no final norm).
    pub encoder: Encoder,
    /// CLS output -> `2 * latent` (`mu`, then `log_var`).
    pub latent_proj: Linear,
    latent_dim: usize,
}

impl CvaeEncoder {
    /// An encoder of `layers` layers over `state_dim` states and `action_dim` actions.
    pub fn new(
        layers: usize,
        dims: LayerDims,
        state_dim: usize,
        action_dim: usize,
        latent_dim: usize,
        device: &Device,
    ) -> Self {
        let h = dims.d_model;
        Self {
            cls_embed: EmbeddingConfig::new(1, h).init(device),
            encoder_joint_proj: LinearConfig::new(state_dim, h).init(device),
            encoder_action_proj: LinearConfig::new(action_dim, h).init(device),
            encoder: Encoder::new(layers, dims, device),
            latent_proj: LinearConfig::new(h, 2 * latent_dim).init(device),
            latent_dim,
        }
    }

    /// The encoder's input tokens `[b, 2 + chunk, hidden]`: CLS, the projected state, the
    /// projected actions.
    pub fn tokens(&self, state: Tensor<2>, actions: Tensor<3>) -> Tensor<3> {
        let [b, _] = state.dims();
        let action_embed = self.encoder_action_proj.forward(actions);
        let [_, _, h] = action_embed.dims();
        let state_embed = self.encoder_joint_proj.forward(state).unsqueeze_dim::<3>(1);
        let cls = self
            .cls_embed
            .weight
            .val()
            .unsqueeze_dim::<3>(0)
            .expand([b, 1, h]);
        Tensor::cat(vec![cls, state_embed, action_embed], 1)
    }

    /// Posterior `(mu, log_var)`, each `[b, latent]`, of `state` `[b, state_dim]` and
    /// `actions` `[b, chunk, action_dim]`; `pad` `[b, chunk]` is true at padded action steps,
    /// which no token attends to (CLS and the state are never masked).
    pub fn forward(
        &self,
        state: Tensor<2>,
        actions: Tensor<3>,
        pad: Tensor<2, Bool>,
    ) -> (Tensor<2>, Tensor<2>) {
        let x = self.tokens(state, actions);
        let [b, n, h] = x.dims();
        let device = x.device();
        let pos = sinusoid_table_tensor(n, h, &device)
            .unsqueeze_dim::<3>(0)
            .expand([b, n, h]);
        let never = Tensor::<2, Bool>::full([b, 2], false, &device);
        let mask = Tensor::cat(vec![never, pad], 1);
        let out = self.encoder.forward(x, &pos, Some(&mask));
        let cls = out.narrow(1, 0, 1).reshape([b, h]);
        let latent = self.latent_proj.forward(cls);
        let d = self.latent_dim;
        (latent.clone().narrow(1, 0, d), latent.narrow(1, d, d))
    }
}
