//! The ResNet backbone in torchvision's layout and parameter naming, ending at the `layer4`
//! feature map (ACT's `Backbone` returns `IntermediateLayerGetter(..., {'layer4': '0'})`).
//!
//! Module paths are torchvision's (`conv1`, `bn1`, `layer1.0.conv1`, `layer1.0.bn1`, ...,
//! `layer4.1.bn2`) except the projection shortcut: torchvision's `layerN.0.downsample` is an
//! `nn.Sequential` whose children are named `0` (conv) and `1` (batch norm), which a Rust field
//! cannot be called, so here they are `downsample.conv` and `downsample.bn`;
//! [`ResNet::load_torchvision`] maps `downsample.0.` / `downsample.1.` onto them. Batch-norm
//! scale and shift are burn's `gamma` / `beta`, matched to torchvision's `weight` / `bias` by
//! burn-store's `PyTorchToBurnAdapter`.

use std::path::Path;

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, Initializer, PaddingConfig2d};
use burn::prelude::*;
use burn::store::{ModuleSnapshot, PyTorchToBurnAdapter, SafetensorsStore};
use burn::tensor::activation::relu;

use crate::config::ResNetConfig;

/// A failed [`ResNet::load_torchvision`].
#[derive(Debug, thiserror::Error)]
pub enum TorchvisionLoadError {
    /// The file could not be read or parsed, or a tensor could not be applied.
    #[error("{path}: cannot load: {message}")]
    Store {
        /// The checkpoint.
        path: String,
        /// burn-store's message.
        message: String,
    },
    /// Tensors of the backbone absent from the file.
    #[error("{path}: {} backbone tensors missing, first: {}", missing.len(), missing[0])]
    Missing {
        /// The checkpoint.
        path: String,
        /// Module paths not found.
        missing: Vec<String>,
    },
    /// Tensors in the file that this backbone does not have (other than `fc.*` and
    /// `num_batches_tracked`, which are ignored): another architecture's checkpoint.
    #[error("{path}: {} tensors not in this backbone, first: {}", unused.len(), unused[0])]
    Unexpected {
        /// The checkpoint.
        path: String,
        /// Keys of the file that matched nothing.
        unused: Vec<String>,
    },
    /// Tensors of the right name but another shape, or otherwise refused.
    #[error("{path}: {} tensors refused, first: {}", errors.len(), errors[0])]
    Refused {
        /// The checkpoint.
        path: String,
        /// burn-store's per-tensor errors.
        errors: Vec<String>,
    },
}

/// What [`ResNet::load_torchvision`] applied.
#[derive(Debug, Clone)]
pub struct TorchvisionLoad {
    /// Module paths that received a tensor from the file.
    pub applied: Vec<String>,
    /// Keys of the file that were ignored (`fc.*`, `*.num_batches_tracked`).
    pub ignored: Vec<String>,
}

fn conv(cin: usize, cout: usize, k: usize, stride: usize, pad: usize, d: &Device) -> Conv2d {
    Conv2dConfig::new([cin, cout], [k, k])
        .with_stride([stride, stride])
        .with_padding(PaddingConfig2d::Explicit(pad, pad, pad, pad))
        .with_bias(false)
        // torchvision: kaiming_normal_(mode="fan_out", nonlinearity="relu").
        .with_initializer(Initializer::KaimingNormal {
            gain: std::f64::consts::SQRT_2,
            fan_out_only: true,
        })
        .init(d)
}

fn bn(c: usize, frozen: bool, d: &Device) -> BatchNorm {
    let bn = BatchNormConfig::new(c).init(d);
    // `freeze` clears the gradient requirement of gamma / beta and the layer's training flag,
    // so the layer normalizes with its running statistics and never updates them: torchvision's
    // `FrozenBatchNorm2d` (epsilon 1e-5 as ACT's). `Module::train` restores this frozen state.
    if frozen { bn.freeze() } else { bn }
}

/// The 1x1 projection shortcut of a block that changes width or resolution (torchvision's
/// `downsample`: `0` is the convolution, `1` the batch norm).
#[derive(Module, Debug)]
pub struct Downsample {
    /// 1x1 convolution with the block's stride (torchvision `downsample.0`).
    pub conv: Conv2d,
    /// Batch norm (torchvision `downsample.1`).
    pub bn: BatchNorm,
}

/// torchvision's `BasicBlock`: `relu(bn2(conv2(relu(bn1(conv1(x))))) + shortcut(x))`.
#[derive(Module, Debug)]
pub struct BasicBlock {
    /// 3x3 convolution with the block's stride.
    pub conv1: Conv2d,
    /// Batch norm after `conv1`.
    pub bn1: BatchNorm,
    /// 3x3 convolution at stride 1.
    pub conv2: Conv2d,
    /// Batch norm after `conv2`.
    pub bn2: BatchNorm,
    /// Projection shortcut, present when the block changes width or stride.
    pub downsample: Option<Downsample>,
}

impl BasicBlock {
    fn new(cin: usize, cout: usize, stride: usize, frozen: bool, d: &Device) -> Self {
        let downsample = (stride != 1 || cin != cout).then(|| Downsample {
            conv: conv(cin, cout, 1, stride, 0, d),
            bn: bn(cout, frozen, d),
        });
        Self {
            conv1: conv(cin, cout, 3, stride, 1, d),
            bn1: bn(cout, frozen, d),
            conv2: conv(cout, cout, 3, 1, 1, d),
            bn2: bn(cout, frozen, d),
            downsample,
        }
    }

    /// The block on `[n, cin, h, w]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let y = relu(self.bn1.forward(self.conv1.forward(x.clone())));
        let y = self.bn2.forward(self.conv2.forward(y));
        let shortcut = match &self.downsample {
            Some(ds) => ds.bn.forward(ds.conv.forward(x)),
            None => x,
        };
        relu(y + shortcut)
    }
}

/// ResNet up to `layer4` (see the module docs for the naming).
#[derive(Module, Debug)]
pub struct ResNet {
    /// 7x7/2 stem convolution, 3 -> `widths[0]`.
    pub conv1: Conv2d,
    /// Stem batch norm.
    pub bn1: BatchNorm,
    /// 3x3/2 max pool (padding 1).
    pub maxpool: MaxPool2d,
    /// Stage 1 (stride 1).
    pub layer1: Vec<BasicBlock>,
    /// Stage 2 (stride 2).
    pub layer2: Vec<BasicBlock>,
    /// Stage 3 (stride 2).
    pub layer3: Vec<BasicBlock>,
    /// Stage 4 (stride 2).
    pub layer4: Vec<BasicBlock>,
}

impl ResNetConfig {
    /// Builds the backbone.
    pub fn init(&self, device: &Device) -> ResNet {
        let frozen = self.frozen_batch_norm;
        let mut cin = self.widths[0];
        let mut stages: Vec<Vec<BasicBlock>> = Vec::with_capacity(4);
        for (s, (&w, &n)) in self.widths.iter().zip(&self.blocks).enumerate() {
            let blocks = (0..n)
                .map(|b| {
                    let stride = if s > 0 && b == 0 { 2 } else { 1 };
                    let block = BasicBlock::new(cin, w, stride, frozen, device);
                    cin = w;
                    block
                })
                .collect();
            stages.push(blocks);
        }
        let [layer1, layer2, layer3, layer4]: [Vec<BasicBlock>; 4] =
            stages.try_into().expect("four stages");
        ResNet {
            conv1: conv(3, self.widths[0], 7, 2, 3, device),
            bn1: bn(self.widths[0], frozen, device),
            maxpool: MaxPool2dConfig::new([3, 3])
                .with_strides([2, 2])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(),
            layer1,
            layer2,
            layer3,
            layer4,
        }
    }
}

impl ResNet {
    /// The `layer4` feature map of `[n, 3, h, w]` images: `[n, widths[3], h', w']` with
    /// `h' = ResNetConfig::output_side(h)`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let mut y = self
            .maxpool
            .forward(relu(self.bn1.forward(self.conv1.forward(x))));
        for block in self
            .layer1
            .iter()
            .chain(&self.layer2)
            .chain(&self.layer3)
            .chain(&self.layer4)
        {
            y = block.forward(y);
        }
        y
    }

    /// Whether the batch-norm layers normalize with their stored statistics, so that samples
    /// of a batch are independent: frozen batch norm, or any backbone in `valid()` mode (the
    /// training flag is off in both).
    pub fn is_batch_norm_frozen(&self) -> bool {
        !self.bn1.training.is_enabled()
    }

    /// Initializes the backbone from a safetensors file in torchvision's naming (a
    /// `torchvision.models.resnet18` state dict saved with `safetensors.torch.save_file`):
    /// `conv1.weight`, `bn1.{weight,bias,running_mean,running_var}`,
    /// `layerN.B.{conv1,bn1,conv2,bn2}.*`, `layerN.0.downsample.{0,1}.*`. The classifier
    /// (`fc.*`) and `num_batches_tracked` counters are ignored; every tensor of the backbone
    /// must be present with its shape, and any other key is refused as a sign of another
    /// architecture. Frozen batch norm stays frozen; the loaded running statistics are what it
    /// normalizes with. Nothing is downloaded: `path` is a local file.
    pub fn load_torchvision(
        &mut self,
        path: impl AsRef<Path>,
    ) -> Result<TorchvisionLoad, TorchvisionLoadError> {
        let path = path.as_ref();
        let p = path.display().to_string();
        let mut store = SafetensorsStore::from_file(path)
            .with_from_adapter(PyTorchToBurnAdapter)
            .with_key_remapping(r"\.downsample\.0\.", ".downsample.conv.")
            .with_key_remapping(r"\.downsample\.1\.", ".downsample.bn.")
            .allow_partial(true);
        let result = self
            .load_from(&mut store)
            .map_err(|e| TorchvisionLoadError::Store {
                path: p.clone(),
                message: e.to_string(),
            })?;
        if !result.errors.is_empty() {
            return Err(TorchvisionLoadError::Refused {
                path: p,
                errors: result.errors.iter().map(|e| format!("{e:?}")).collect(),
            });
        }
        if !result.missing.is_empty() {
            return Err(TorchvisionLoadError::Missing {
                path: p,
                missing: result.missing.iter().map(|(k, _)| k.clone()).collect(),
            });
        }
        let ignorable = |k: &str| k.starts_with("fc.") || k.ends_with(".num_batches_tracked");
        let (ignored, unused): (Vec<String>, Vec<String>) =
            result.unused.into_iter().partition(|k| ignorable(k));
        if !unused.is_empty() {
            return Err(TorchvisionLoadError::Unexpected { path: p, unused });
        }
        Ok(TorchvisionLoad {
            applied: result.applied,
            ignored,
        })
    }
}
