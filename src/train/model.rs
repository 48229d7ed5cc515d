//! The TactX networks (the paper's Appendix B, table "Per-sensor encoder / decoder
//! architectures"), written against burn's backend-agnostic API.
//!
//! Every sensor has an encoder (signal-specific backbone to a 512-D feature, then the
//! shared-form projection head 512 -> 512 -> 2d giving (mu, log sigma^2)) and a decoder from
//! the d = 16 latent back to its native signal. Inputs and reconstructions live in the
//! normalized space of [`super::data::Normalization`].

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig, ConvTranspose2d, ConvTranspose2dConfig};
use burn::nn::pool::{AdaptiveAvgPool2d, AdaptiveAvgPool2dConfig, MaxPool2d, MaxPool2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, Linear, LinearConfig, PaddingConfig2d};
use burn::prelude::*;
use burn::tensor::activation::relu;
use sensor_models::SensorKind;
use sensor_models::observation::{EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};

pub use crate::config::train::ModelConfig;

// burn's JSON save/load of a config, for the one struct the presets define.
impl burn::config::Config for ModelConfig {}

impl ModelConfig {
    /// Shape of one input (and reconstruction) of `kind`, without the batch axis.
    pub fn input_shape(&self, kind: SensorKind) -> Vec<usize> {
        match kind {
            SensorKind::Daimon => vec![3, self.daimon_resolution, self.daimon_resolution],
            SensorKind::EFlesh => vec![EFLESH_CHANNELS],
            SensorKind::FlexiTac => vec![1, FLEXITAC_ROWS, FLEXITAC_COLS],
        }
    }

    /// Builds one sensor's encoder.
    pub fn init_encoder(&self, kind: SensorKind, device: &Device) -> SensorEncoder {
        let backbone = match kind {
            SensorKind::Daimon => Backbone::Daimon(ResNet::new(self, device)),
            SensorKind::EFlesh => Backbone::EFlesh(Mlp::new(
                EFLESH_CHANNELS,
                &self.eflesh_hidden,
                self.feature_dim,
                device,
            )),
            SensorKind::FlexiTac => Backbone::FlexiTac(ResidualCnn::new(self, device)),
        };
        SensorEncoder {
            backbone,
            head: Head {
                fc1: LinearConfig::new(self.feature_dim, self.feature_dim).init(device),
                fc2: LinearConfig::new(self.feature_dim, 2 * self.latent_dim).init(device),
                latent_dim: self.latent_dim,
            },
        }
    }

    /// Builds one sensor's decoder.
    pub fn init_decoder(&self, kind: SensorKind, device: &Device) -> SensorDecoder {
        match kind {
            SensorKind::Daimon => SensorDecoder::Daimon(DaimonDecoder::new(self, device)),
            SensorKind::EFlesh => {
                let rev: Vec<usize> = self.eflesh_hidden.iter().rev().copied().collect();
                SensorDecoder::EFlesh(Mlp::new(self.latent_dim, &rev, EFLESH_CHANNELS, device))
            }
            SensorKind::FlexiTac => SensorDecoder::FlexiTac(FlexiTacDecoder::new(self, device)),
        }
    }

    /// Builds the whole model, its parameter identities fixed by their paths (see
    /// [`stable_ids`]).
    pub fn init(&self, device: &Device) -> TactxModel {
        let branch = |kind| Branch {
            encoder: self.init_encoder(kind, device),
            decoder: self.init_decoder(kind, device),
        };
        stable_ids(TactxModel {
            daimon: branch(SensorKind::Daimon),
            eflesh: branch(SensorKind::EFlesh),
            flexitac: branch(SensorKind::FlexiTac),
        })
    }
}

/// Parameter identities from module paths, shared with the policy model: the optimizer state
/// is keyed by parameter identity, so this is what lets an Adam state saved by one process be
/// applied to a model built by another (`tactx train --resume`).
pub use act::stable_ids;

/// The three sensors' encoders and decoders.
#[derive(Module, Debug)]
pub struct TactxModel {
    /// Daimon (vision-based).
    pub daimon: Branch,
    /// eFlesh (magnetic).
    pub eflesh: Branch,
    /// FlexiTac (resistive).
    pub flexitac: Branch,
}

impl TactxModel {
    /// The branch of `kind`.
    pub fn branch(&self, kind: SensorKind) -> &Branch {
        match kind {
            SensorKind::Daimon => &self.daimon,
            SensorKind::EFlesh => &self.eflesh,
            SensorKind::FlexiTac => &self.flexitac,
        }
    }
}

/// One sensor's encoder and decoder.
#[derive(Module, Debug)]
pub struct Branch {
    /// x -> (mu, log sigma^2).
    pub encoder: SensorEncoder,
    /// z -> x.
    pub decoder: SensorDecoder,
}

/// Backbone plus projection head: the part deployment swaps per sensor.
#[derive(Module, Debug)]
pub struct SensorEncoder {
    /// Signal-specific backbone to the 512-D feature.
    pub backbone: Backbone,
    /// 512 -> 512 -> 2d.
    pub head: Head,
}

/// A diagonal Gaussian posterior.
#[derive(Debug, Clone)]
pub struct Posterior {
    /// Mean, [batch, d].
    pub mu: Tensor<2>,
    /// Log variance, [batch, d].
    pub log_var: Tensor<2>,
}

impl SensorEncoder {
    /// Posterior of a batch of normalized inputs ([batch, ...] as `input_shape`).
    pub fn forward(&self, x: Tensor<4>) -> Posterior {
        self.head.forward(self.backbone.forward(x))
    }
}

/// The signal-specific backbones.
#[derive(Module, Debug)]
pub enum Backbone {
    /// ResNet-18 (or a narrower one of the same structure).
    Daimon(ResNet),
    /// MLP on the 15-D field.
    EFlesh(Mlp),
    /// Residual CNN on the 12 x 16 grid.
    FlexiTac(ResidualCnn),
}

impl Backbone {
    /// Feature of a batch. Every input travels as a rank-4 tensor; the eFlesh vector as
    /// [batch, 15, 1, 1].
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        match self {
            Backbone::Daimon(m) => m.forward(x),
            Backbone::EFlesh(m) => {
                let [b, c, _, _] = x.dims();
                relu(m.forward(x.reshape([b, c])))
            }
            Backbone::FlexiTac(m) => m.forward(x),
        }
    }
}

/// The shared-form projection head (Linear-ReLU-Linear).
#[derive(Module, Debug)]
pub struct Head {
    fc1: Linear,
    fc2: Linear,
    latent_dim: usize,
}

impl Head {
    fn forward(&self, feature: Tensor<2>) -> Posterior {
        let out = self.fc2.forward(relu(self.fc1.forward(feature)));
        let d = self.latent_dim;
        let [b, _] = out.dims();
        Posterior {
            mu: out.clone().slice([0..b, 0..d]),
            log_var: out.slice([0..b, d..2 * d]),
        }
    }
}

/// The sensor-specific decoders.
#[derive(Module, Debug)]
pub enum SensorDecoder {
    /// Linear -> transposed convolutions.
    Daimon(DaimonDecoder),
    /// The encoder's MLP reversed.
    EFlesh(Mlp),
    /// The encoder's CNN mirrored.
    FlexiTac(FlexiTacDecoder),
}

impl SensorDecoder {
    /// Reconstruction of a batch of latents [batch, d], shaped as the input (rank 4).
    pub fn forward(&self, z: Tensor<2>) -> Tensor<4> {
        match self {
            SensorDecoder::Daimon(m) => m.forward(z),
            SensorDecoder::EFlesh(m) => {
                let y = m.forward(z);
                let [b, c] = y.dims();
                y.reshape([b, c, 1, 1])
            }
            SensorDecoder::FlexiTac(m) => m.forward(z),
        }
    }
}

fn conv(cin: usize, cout: usize, k: usize, stride: usize, pad: usize, d: &Device) -> Conv2d {
    Conv2dConfig::new([cin, cout], [k, k])
        .with_stride([stride, stride])
        .with_padding(PaddingConfig2d::Explicit(pad, pad, pad, pad))
        .with_bias(false)
        .init(d)
}

fn bn(c: usize, d: &Device) -> BatchNorm {
    BatchNormConfig::new(c).init(d)
}

/// The ResNet basic block: two 3x3 convolutions with batch norm and an identity (or 1x1
/// projection) shortcut.
#[derive(Module, Debug)]
pub struct BasicBlock {
    conv1: Conv2d,
    bn1: BatchNorm,
    conv2: Conv2d,
    bn2: BatchNorm,
    downsample: Option<Downsample>,
}

/// 1x1 projection shortcut.
#[derive(Module, Debug)]
pub struct Downsample {
    conv: Conv2d,
    bn: BatchNorm,
}

impl BasicBlock {
    fn new(cin: usize, cout: usize, stride: usize, d: &Device) -> Self {
        let downsample = (stride != 1 || cin != cout).then(|| Downsample {
            conv: conv(cin, cout, 1, stride, 0, d),
            bn: bn(cout, d),
        });
        Self {
            conv1: conv(cin, cout, 3, stride, 1, d),
            bn1: bn(cout, d),
            conv2: conv(cout, cout, 3, 1, 1, d),
            bn2: bn(cout, d),
            downsample,
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let y = relu(self.bn1.forward(self.conv1.forward(x.clone())));
        let y = self.bn2.forward(self.conv2.forward(y));
        let shortcut = match &self.downsample {
            Some(ds) => ds.bn.forward(ds.conv.forward(x)),
            None => x,
        };
        relu(y + shortcut)
    }
}

/// ResNet-18 structure: 7x7/2 stem, 3x3/2 max pool, stages of basic blocks (the first at
/// stride 1, the others at stride 2), global average pool.
#[derive(Module, Debug)]
pub struct ResNet {
    stem: Conv2d,
    stem_bn: BatchNorm,
    pool: MaxPool2d,
    blocks: Vec<BasicBlock>,
    avg: AdaptiveAvgPool2d,
    proj: Option<Linear>,
}

impl ResNet {
    fn new(c: &ModelConfig, d: &Device) -> Self {
        let mut blocks = Vec::new();
        let mut cin = c.daimon_stem;
        for (s, (&w, &n)) in c.daimon_widths.iter().zip(&c.daimon_blocks).enumerate() {
            for b in 0..n {
                let stride = if s > 0 && b == 0 { 2 } else { 1 };
                blocks.push(BasicBlock::new(cin, w, stride, d));
                cin = w;
            }
        }
        Self {
            stem: conv(3, c.daimon_stem, 7, 2, 3, d),
            stem_bn: bn(c.daimon_stem, d),
            pool: MaxPool2dConfig::new([3, 3])
                .with_strides([2, 2])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(),
            blocks,
            avg: AdaptiveAvgPool2dConfig::new([1, 1]).init(),
            proj: (cin != c.feature_dim).then(|| LinearConfig::new(cin, c.feature_dim).init(d)),
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let mut y = self
            .pool
            .forward(relu(self.stem_bn.forward(self.stem.forward(x))));
        for b in &self.blocks {
            y = b.forward(y);
        }
        let [n, c, _, _] = y.dims();
        let f = self.avg.forward(y).reshape([n, c]);
        match &self.proj {
            Some(p) => relu(p.forward(f)),
            None => f,
        }
    }
}

/// A multilayer perceptron with ReLU between layers (none after the last).
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    fn new(input: usize, hidden: &[usize], output: usize, d: &Device) -> Self {
        let mut dims = vec![input];
        dims.extend_from_slice(hidden);
        dims.push(output);
        Self {
            layers: dims
                .windows(2)
                .map(|w| LinearConfig::new(w[0], w[1]).init(d))
                .collect(),
        }
    }

    fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        for (k, l) in self.layers.iter().enumerate() {
            x = l.forward(x);
            if k < last {
                x = relu(x);
            }
        }
        x
    }
}

/// The FlexiTac residual CNN: a 3x3 stem, one basic block per stage (stages after the first
/// halve the resolution), global average pool, linear to the feature.
#[derive(Module, Debug)]
pub struct ResidualCnn {
    stem: Conv2d,
    stem_bn: BatchNorm,
    blocks: Vec<BasicBlock>,
    avg: AdaptiveAvgPool2d,
    proj: Linear,
}

impl ResidualCnn {
    fn new(c: &ModelConfig, d: &Device) -> Self {
        let w0 = c.flexitac_widths[0];
        let mut blocks = Vec::new();
        let mut cin = w0;
        for (s, &w) in c.flexitac_widths.iter().enumerate() {
            blocks.push(BasicBlock::new(cin, w, if s == 0 { 1 } else { 2 }, d));
            cin = w;
        }
        Self {
            stem: conv(1, w0, 3, 1, 1, d),
            stem_bn: bn(w0, d),
            blocks,
            avg: AdaptiveAvgPool2dConfig::new([1, 1]).init(),
            proj: LinearConfig::new(cin, c.feature_dim).init(d),
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let mut y = relu(self.stem_bn.forward(self.stem.forward(x)));
        for b in &self.blocks {
            y = b.forward(y);
        }
        let [n, c, _, _] = y.dims();
        relu(self.proj.forward(self.avg.forward(y).reshape([n, c])))
    }
}

fn up(cin: usize, cout: usize, d: &Device) -> ConvTranspose2d {
    // Kernel 4, stride 2, padding 1: exactly doubles the resolution.
    ConvTranspose2dConfig::new([cin, cout], [4, 4])
        .with_stride([2, 2])
        .with_padding([1, 1])
        .init(d)
}

/// Linear to a [C, h, w] map, ReLU, transposed convolutions (each with a ReLU), a last
/// convolution: the shape both convolutional decoders share.
fn decode_maps(
    fc: &Linear,
    ups: &[ConvTranspose2d],
    out: &Conv2d,
    z: Tensor<2>,
    [c, h, w]: [usize; 3],
) -> Tensor<4> {
    let [b, _] = z.dims();
    let mut y = relu(fc.forward(z)).reshape([b, c, h, w]);
    for u in ups {
        y = relu(u.forward(y));
    }
    out.forward(y)
}

/// Daimon decoder: linear to a C x s x s map, then transposed convolutions each doubling the
/// resolution, then a 3x3 convolution to the three channels.
#[derive(Module, Debug)]
pub struct DaimonDecoder {
    fc: Linear,
    ups: Vec<ConvTranspose2d>,
    out: Conv2d,
    start: usize,
    channels: usize,
}

impl DaimonDecoder {
    fn new(c: &ModelConfig, d: &Device) -> Self {
        let start = c.daimon_resolution >> c.daimon_decoder.len();
        let c0 = c.daimon_decoder[0];
        let ups = c
            .daimon_decoder
            .iter()
            .enumerate()
            .map(|(k, &w)| up(if k == 0 { c0 } else { c.daimon_decoder[k - 1] }, w, d))
            .collect();
        Self {
            fc: LinearConfig::new(c.latent_dim, c0 * start * start).init(d),
            ups,
            out: Conv2dConfig::new([*c.daimon_decoder.last().unwrap(), 3], [3, 3])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(d),
            start,
            channels: c0,
        }
    }

    fn forward(&self, z: Tensor<2>) -> Tensor<4> {
        let shape = [self.channels, self.start, self.start];
        decode_maps(&self.fc, &self.ups, &self.out, z, shape)
    }
}

/// FlexiTac decoder, the encoder mirrored: linear to the coarsest map, transposed
/// convolutions back up the stages, a 3x3 convolution to the one channel.
#[derive(Module, Debug)]
pub struct FlexiTacDecoder {
    fc: Linear,
    ups: Vec<ConvTranspose2d>,
    out: Conv2d,
    rows: usize,
    cols: usize,
    channels: usize,
}

impl FlexiTacDecoder {
    fn new(c: &ModelConfig, d: &Device) -> Self {
        let widths: Vec<usize> = c.flexitac_widths.iter().rev().copied().collect();
        let stages = widths.len() - 1;
        let (rows, cols) = (FLEXITAC_ROWS >> stages, FLEXITAC_COLS >> stages);
        let ups = widths.windows(2).map(|w| up(w[0], w[1], d)).collect();
        Self {
            fc: LinearConfig::new(c.latent_dim, widths[0] * rows * cols).init(d),
            ups,
            out: Conv2dConfig::new([*widths.last().unwrap(), 1], [3, 3])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(d),
            rows,
            cols,
            channels: widths[0],
        }
    }

    fn forward(&self, z: Tensor<2>) -> Tensor<4> {
        let shape = [self.channels, self.rows, self.cols];
        decode_maps(&self.fc, &self.ups, &self.out, z, shape)
    }
}

#[cfg(test)]
mod tests {
    use burn::module::Module;

    /// The sizes of the `ci` and `paper` models pinned to the PyTorch mirror of the training
    /// step that the speed comparison runs (`docs/speed.md`): 1,353,547 and 14,756,403
    /// trainable parameters there, plus the batch norms' running means and variances (1,392
    /// and 10,944), which burn's `num_params` counts as well. A change of architecture fails
    /// here until the mirror is changed with it.
    #[test]
    fn the_ci_and_paper_models_have_the_pytorch_mirrors_sizes() {
        let device = burn::tensor::Device::flex();
        for (preset, n) in [
            ("ci.toml", 1_353_547 + 1_392),
            ("paper.toml", 14_756_403 + 10_944),
        ] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("experiments")
                .join(preset);
            let exp = crate::experiment::Experiment::load(&path).unwrap();
            let model = exp.train.unwrap().model.init(&device);
            assert_eq!(model.num_params(), n, "{preset}");
        }
    }
}
