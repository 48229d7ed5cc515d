//! The ACT policy network (`DETRVAE` of tonyzhaozh/act `detr/models/detr_vae.py`) with the
//! tactile inputs of this project.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamGroup, ParamId};
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::Distribution;

use crate::config::{ActConfig, TactileConfig};
use crate::cvae::CvaeEncoder;
use crate::layers::{Decoder, Encoder, LayerDims};
use crate::position::sine_2d_tensor;
use crate::resnet::ResNet;
use crate::tactile::TactileMlp;

/// The tactile signal of a batch, matching the model's [`TactileConfig`].
#[derive(Debug, Clone)]
pub enum TactileInput {
    /// `[b, fingers, 3, h, w]` RGB composites, normalized as the camera images.
    Images(Tensor<5>),
    /// `[b, fingers, dim]` signal vectors.
    Vectors(Tensor<3>),
}

/// One batch of observations.
#[derive(Debug, Clone)]
pub struct ActInput {
    /// `[b, cameras, 3, h, w]`, already normalized (ACT: ImageNet mean and std).
    pub images: Tensor<5>,
    /// `[b, >= state_dim]` normalized proprioceptive state; the model reads the first
    /// `state_dim` columns (the data pads to 128).
    pub state: Tensor<2>,
    /// The tactile signal; `None` exactly when the model is [`TactileConfig::None`].
    pub tactile: Option<TactileInput>,
}

/// The demonstrated action chunk of a batch (training only).
#[derive(Debug, Clone)]
pub struct ActTarget {
    /// `[b, >= chunk, >= action_dim]` normalized actions; the model reads the first `chunk`
    /// steps (as the original's `actions[:, :num_queries]`) and `action_dim` columns.
    pub actions: Tensor<3>,
    /// `[b, >= chunk]`: 1.0 at valid steps, 0.0 at steps padded past the episode's end.
    pub valid: Tensor<2>,
}

/// The network's prediction.
#[derive(Debug, Clone)]
pub struct ActOutput {
    /// `[b, chunk, action_dim]` predicted normalized actions.
    pub actions: Tensor<3>,
    /// `[b, latent]` posterior mean; `None` without a target (z = 0, the prior mean).
    pub mu: Option<Tensor<2>>,
    /// `[b, latent]` posterior log variance; `None` without a target.
    pub log_var: Option<Tensor<2>>,
}

/// The transformer encoder's input for one batch.
#[derive(Debug, Clone)]
pub struct ObservationTokens {
    /// `[b, n, hidden]`: latent, state, tactile-vector tokens, camera tokens, tactile-image
    /// tokens, in that order.
    pub src: Tensor<3>,
    /// `[b, n, hidden]`: learned embeddings for the non-image tokens, 2-D sine for the others.
    pub pos: Tensor<3>,
    /// Latent, state and tactile-vector tokens.
    pub non_image: usize,
    /// Camera tokens (`cameras * h' * w'`).
    pub camera: usize,
    /// Tactile tokens: `fingers` for vectors, `fingers * h' * w'` for images, 0 without.
    pub tactile: usize,
}

/// ACT: CVAE encoder, camera (and tactile) backbones, transformer encoder-decoder, action head.
/// Parameter names follow the original where it has the same parameter.
#[derive(Module, Debug)]
pub struct Act {
    /// The ResNet shared by every camera (the original runs `self.backbones[0]` on every
    /// camera: one backbone, see `docs/act.md`).
    pub camera_backbone: ResNet,
    /// 1x1 convolution from the camera feature map to the hidden width (shared by cameras).
    pub input_proj: Conv2d,
    /// The tactile-image ResNet (shared by the fingers), for [`TactileConfig::Image`]. A
    /// separate field so a trainer can give it its own learning rate
    /// ([`Act::tactile_backbone_group`]).
    pub tactile_backbone: Option<ResNet>,
    /// 1x1 projection of the tactile feature map, for [`TactileConfig::Image`].
    pub tactile_input_proj: Option<Conv2d>,
    /// The tactile-vector MLP, for [`TactileConfig::Vector`].
    pub tactile_mlp: Option<TactileMlp>,
    /// The CVAE encoder.
    pub cvae: CvaeEncoder,
    /// Transformer encoder over the observation tokens.
    pub encoder: Encoder,
    /// Transformer decoder over the action queries.
    pub decoder: Decoder,
    /// State -> hidden, the state token.
    pub input_proj_robot_state: Linear,
    /// z -> hidden, the latent token.
    pub latent_out_proj: Linear,
    /// Learned position embeddings of the non-image tokens (latent, state, one per finger
    /// for tactile vectors).
    pub additional_pos_embed: Embedding,
    /// The chunk's learned queries (the decoder's query position embedding).
    pub query_embed: Embedding,
    /// hidden -> action.
    pub action_head: Linear,
    #[module(skip)]
    config: ActConfig,
}

impl ActConfig {
    /// Builds the model on `device` (give the autodiff device for training). Parameter
    /// identities are derived from their module paths (see [`stable_ids`]).
    ///
    /// # Panics
    ///
    /// If [`ActConfig::validate`] refuses the configuration.
    pub fn init(&self, device: &Device) -> Act {
        if let Err(e) = self.validate() {
            panic!("invalid ACT config: {e}");
        }
        let h = self.hidden_dim;
        let dims = LayerDims {
            d_model: h,
            n_heads: self.n_heads,
            ffn: self.ffn_dim,
            dropout: self.dropout,
        };
        let proj = |c: usize| Conv2dConfig::new([c, h], [1, 1]).init(device);
        let (tactile_backbone, tactile_input_proj, tactile_mlp) = match &self.tactile {
            TactileConfig::None => (None, None, None),
            TactileConfig::Image { backbone } => (
                Some(backbone.init(device)),
                Some(proj(backbone.out_channels())),
                None,
            ),
            TactileConfig::Vector { dim, hidden } => {
                (None, None, Some(TactileMlp::new(*dim, hidden, h, device)))
            }
        };
        stable_ids(Act {
            camera_backbone: self.camera_backbone.init(device),
            input_proj: proj(self.camera_backbone.out_channels()),
            tactile_backbone,
            tactile_input_proj,
            tactile_mlp,
            cvae: CvaeEncoder::new(
                self.cvae_enc_layers,
                dims,
                self.state_dim,
                self.action_dim,
                self.latent_dim,
                device,
            ),
            encoder: Encoder::new(self.enc_layers, dims, device),
            decoder: Decoder::new(self.dec_layers, dims, device),
            input_proj_robot_state: LinearConfig::new(self.state_dim, h).init(device),
            latent_out_proj: LinearConfig::new(self.latent_dim, h).init(device),
            additional_pos_embed: EmbeddingConfig::new(self.non_image_tokens(), h).init(device),
            query_embed: EmbeddingConfig::new(self.chunk, h).init(device),
            action_head: LinearConfig::new(h, self.action_dim).init(device),
            config: self.clone(),
        })
    }
}

/// Gives every parameter an identity derived from its module path (FNV-1a of the dotted path)
/// instead of burn's random one, so optimizer state saved by one process applies to a model
/// built by another.
///
/// It leaves burn's lazy initialization alone: a parameter not drawn yet is not drawn here, so
/// a model built only to load a file into never touches the device's random generator (where
/// it would shift the draws of a seeded initialization running on another thread).
pub fn stable_ids<M: Module>(module: M) -> M {
    struct Ids(Vec<String>);
    impl ModuleMapper for Ids {
        fn enter_module(&mut self, name: &str, _: &str) {
            self.0.push(name.to_string());
        }
        fn exit_module(&mut self, _: &str, _: &str) {
            self.0.pop();
        }
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let mut h: u64 = 0xcbf2_9ce4_8422_2325;
            for b in self.0.join(".").bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
            let mut param = param;
            param.id = ParamId::from(h);
            param
        }
    }
    module.map(&mut Ids(Vec::new()))
}

/// Every parameter value the model holds (burn's `num_params`): weights, biases, embeddings,
/// and the batch-norm scale, shift and running statistics.
pub fn parameter_count(act: &Act) -> usize {
    act.num_params()
}

/// The values [`parameter_count`] counts inside batch-norm layers (scale, shift, running mean
/// and variance). With frozen batch norm none of them is trained; the original's printed count
/// (`p.requires_grad` parameters, its `FrozenBatchNorm2d` holding buffers only) excludes them.
pub fn batch_norm_parameter_count(act: &Act) -> usize {
    #[derive(Default)]
    struct Bn {
        stack: Vec<bool>,
        count: usize,
    }
    impl ModuleVisitor for Bn {
        fn enter_module(&mut self, _: &str, container: &str) {
            self.stack.push(container == "Struct:BatchNorm");
        }
        fn exit_module(&mut self, _: &str, _: &str) {
            self.stack.pop();
        }
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if self.stack.iter().any(|b| *b) {
                self.count += param.lazy_shape().num_elements();
            }
        }
    }
    let mut v = Bn::default();
    act.visit(&mut v);
    v.count
}

fn expect_dims(what: &str, got: &[usize], want: &[Option<usize>]) {
    let ok =
        got.len() == want.len() && got.iter().zip(want).all(|(g, w)| w.is_none_or(|w| *g == w));
    assert!(
        ok,
        "ACT input `{what}`: shape {got:?}, expected {want:?} (None = any)"
    );
}

impl Act {
    /// The configuration the model was built from.
    pub fn config(&self) -> &ActConfig {
        &self.config
    }

    /// The tactile backbone's parameters as a burn [`ParamGroup`] (`None` unless
    /// [`TactileConfig::Image`]), for a per-group learning rate: burn 0.22's
    /// `ModuleLrScheduler::new(lr).with_group(group, backbone_lr)` and
    /// `ModuleOptimizer::step(scheduler.step(), ...)`.
    pub fn tactile_backbone_group(&self) -> Option<ParamGroup> {
        self.tactile_backbone
            .as_ref()
            .map(|b| ParamGroup::ids_from_module(b.clone()))
    }

    /// The camera backbone's parameters as a [`ParamGroup`] (ACT trains it at `lr_backbone`).
    pub fn camera_backbone_group(&self) -> ParamGroup {
        ParamGroup::ids_from_module(self.camera_backbone.clone())
    }

    /// Posterior `(mu, log_var)` of the CVAE encoder for `state` and the target chunk.
    pub fn posterior(&self, state: Tensor<2>, target: &ActTarget) -> (Tensor<2>, Tensor<2>) {
        let c = &self.config;
        let state = self.state(state);
        let [b, _] = state.dims();
        let a = target.actions.dims();
        expect_dims("target.actions", &a, &[Some(b), None, None]);
        assert!(
            a[1] >= c.chunk && a[2] >= c.action_dim,
            "ACT target actions {a:?}: need >= {} steps and >= {} columns",
            c.chunk,
            c.action_dim
        );
        let v = target.valid.dims();
        expect_dims("target.valid", &v, &[Some(b), None]);
        assert!(
            v[1] >= c.chunk,
            "ACT target valid {v:?}: need >= {} steps",
            c.chunk
        );
        let actions = target
            .actions
            .clone()
            .narrow(1, 0, c.chunk)
            .narrow(2, 0, c.action_dim);
        let pad = target.valid.clone().narrow(1, 0, c.chunk).lower_elem(0.5);
        self.cvae.forward(state, actions, pad)
    }

    fn state(&self, state: Tensor<2>) -> Tensor<2> {
        let d = state.dims();
        assert!(
            d[1] >= self.config.state_dim,
            "ACT input `state`: shape {d:?}, need >= {} columns",
            self.config.state_dim
        );
        state.narrow(1, 0, self.config.state_dim)
    }

    /// Feature-map tokens of `[b, streams, 3, h, w]` images through `backbone` and the 1x1
    /// `proj`: `[b, streams * h' * w', hidden]` and their sine embeddings `[streams * h' * w',
    /// hidden]`. Each stream's map is flattened on its own with its own embedding (see
    /// `docs/act.md` for why this equals the original's concatenation along width).
    fn map_tokens(&self, backbone: &ResNet, proj: &Conv2d, x: Tensor<5>) -> (Tensor<3>, Tensor<2>) {
        let [b, s, c, h, w] = x.dims();
        let hidden = self.config.hidden_dim;
        let feats: Vec<Tensor<4>> = if backbone.is_batch_norm_frozen() {
            // Frozen batch norm treats samples independently: one pass over all streams.
            vec![proj.forward(backbone.forward(x.reshape([b * s, c, h, w])))]
        } else {
            // Batch statistics would mix streams: one pass per stream, as the original.
            (0..s)
                .map(|i| {
                    proj.forward(backbone.forward(x.clone().narrow(1, i, 1).reshape([b, c, h, w])))
                })
                .collect()
        };
        let [_, _, fh, fw] = feats[0].dims();
        let maps: Vec<Tensor<4>> = feats
            .into_iter()
            .map(|f| {
                let [n, d, _, _] = f.dims();
                f.reshape([b, n / b, d, fh * fw])
            })
            .collect();
        let tokens = Tensor::cat(maps, 1)
            .swap_dims(2, 3)
            .reshape([b, s * fh * fw, hidden]);
        let pos = sine_2d_tensor(fh, fw, hidden, &tokens.device()).repeat_dim(0, s);
        (tokens, pos)
    }

    /// The transformer encoder's tokens and position embeddings for `input` and the latent
    /// `z` `[b, latent]`.
    pub fn observation_tokens(&self, input: ActInput, z: Tensor<2>) -> ObservationTokens {
        let c = &self.config;
        let state = self.state(input.state);
        let [b, _] = state.dims();
        expect_dims(
            "images",
            &input.images.dims(),
            &[Some(b), Some(c.cameras), Some(3), None, None],
        );
        let latent = self.latent_out_proj.forward(z).unsqueeze_dim::<3>(1);
        let proprio = self
            .input_proj_robot_state
            .forward(state)
            .unsqueeze_dim::<3>(1);
        let mut non_image = vec![latent, proprio];
        let (cam, cam_pos) = self.map_tokens(&self.camera_backbone, &self.input_proj, input.images);
        let camera = cam.dims()[1];
        let mut src_images = vec![cam];
        let mut pos_images = vec![cam_pos];
        let mut tactile = 0;
        match (&c.tactile, input.tactile) {
            (TactileConfig::None, None) => {}
            (TactileConfig::Vector { dim, .. }, Some(TactileInput::Vectors(v))) => {
                expect_dims(
                    "tactile vectors",
                    &v.dims(),
                    &[Some(b), Some(c.fingers), Some(*dim)],
                );
                let mlp = self
                    .tactile_mlp
                    .as_ref()
                    .expect("vector tactile model has an MLP");
                non_image.push(mlp.forward(v));
                tactile = c.fingers;
            }
            (TactileConfig::Image { .. }, Some(TactileInput::Images(x))) => {
                expect_dims(
                    "tactile images",
                    &x.dims(),
                    &[Some(b), Some(c.fingers), Some(3), None, None],
                );
                let backbone = self.tactile_backbone.as_ref().expect("tactile backbone");
                let proj = self
                    .tactile_input_proj
                    .as_ref()
                    .expect("tactile projection");
                let (t, p) = self.map_tokens(backbone, proj, x);
                tactile = t.dims()[1];
                src_images.push(t);
                pos_images.push(p);
            }
            (cfg, got) => panic!(
                "ACT tactile input does not match the model: config {cfg:?}, input {}",
                match got {
                    None => "none",
                    Some(TactileInput::Images(_)) => "images",
                    Some(TactileInput::Vectors(_)) => "vectors",
                }
            ),
        }
        let non_image_src = Tensor::cat(non_image, 1);
        let n0 = non_image_src.dims()[1];
        let mut pos = vec![self.additional_pos_embed.weight.val()];
        pos.extend(pos_images);
        let src = Tensor::cat(vec![non_image_src, Tensor::cat(src_images, 1)], 1);
        let [_, n, h] = src.dims();
        let pos = Tensor::cat(pos, 0).unsqueeze_dim::<3>(0).expand([b, n, h]);
        ObservationTokens {
            src,
            pos,
            non_image: n0,
            camera,
            tactile,
        }
    }

    /// The network with the reparameterization noise given: with a target,
    /// `z = mu + exp(log_var / 2) * eps` (`eps` `[b, latent]`, standard normal for training);
    /// without one, z = 0 and `eps` is unused. [`Act::forward`] draws `eps` itself; this entry
    /// lets a trainer derive it from its own seeded generator.
    pub fn forward_with_noise(
        &self,
        input: ActInput,
        target: Option<&ActTarget>,
        eps: Option<Tensor<2>>,
    ) -> ActOutput {
        let c = &self.config;
        let [b, _] = input.state.dims();
        let device = input.state.device();
        let (z, mu, log_var) = match target {
            Some(t) => {
                let (mu, log_var) = self.posterior(input.state.clone(), t);
                let eps = eps.unwrap_or_else(|| {
                    Tensor::random([b, c.latent_dim], Distribution::Normal(0.0, 1.0), &device)
                });
                let z = mu.clone() + log_var.clone().div_scalar(2.0).exp() * eps;
                (z, Some(mu), Some(log_var))
            }
            None => (Tensor::zeros([b, c.latent_dim], &device), None, None),
        };
        let tokens = self.observation_tokens(input, z);
        let memory = self.encoder.forward(tokens.src, &tokens.pos, None);
        let h = c.hidden_dim;
        let query_pos = self
            .query_embed
            .weight
            .val()
            .unsqueeze_dim::<3>(0)
            .expand([b, c.chunk, h]);
        let tgt = Tensor::zeros([b, c.chunk, h], &device);
        let hs = self.decoder.forward(
            tgt,
            &memory,
            &tokens.pos,
            &query_pos,
            c.first_decoder_layer_only,
        );
        ActOutput {
            actions: self.action_head.forward(hs),
            mu,
            log_var,
        }
    }

    /// The network. With a target (training): the CVAE posterior of the target chunk and a
    /// reparameterized sample z with fresh standard-normal noise. Without (inference): z = 0.
    ///
    /// Dropout is active on an autodiff device; for deterministic inference call it on
    /// `act.valid()` (burn's `Module::valid`: the model on the inner device, training flags off).
    pub fn forward(&self, input: ActInput, target: Option<&ActTarget>) -> ActOutput {
        self.forward_with_noise(input, target, None)
    }
}
