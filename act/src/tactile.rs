//! The tactile vector encoder of [`TactileConfig::Vector`](crate::TactileConfig::Vector): one
//! token per finger from that finger's signal vector.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;

/// `dim -> hidden[0] -> ... -> out` with ReLU between layers (none after the last), applied to
/// every finger with the same weights.
#[derive(Module, Debug)]
pub struct TactileMlp {
    /// The layers in order.
    pub layers: Vec<Linear>,
}

impl TactileMlp {
    /// An MLP from `dim` through `hidden` to `out`.
    pub fn new(dim: usize, hidden: &[usize], out: usize, device: &Device) -> Self {
        let mut dims = vec![dim];
        dims.extend_from_slice(hidden);
        dims.push(out);
        Self {
            layers: dims
                .windows(2)
                .map(|w| LinearConfig::new(w[0], w[1]).init(device))
                .collect(),
        }
    }

    /// `[b, fingers, dim] -> [b, fingers, out]`.
    pub fn forward(&self, mut x: Tensor<3>) -> Tensor<3> {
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
