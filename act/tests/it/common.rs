//! Deterministic batches for the tests.

#![allow(dead_code)]

use act::{ActConfig, ActInput, ActTarget, TactileConfig, TactileInput};
use burn::prelude::*;

/// Values in [-1, 1) from a small multiplicative hash of (index, salt).
pub fn values(n: usize, salt: u64) -> Vec<f32> {
    (0..n as u64)
        .map(|i| {
            let mut x = (i + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ salt.wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x ^= x >> 31;
            x = x.wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^= x >> 29;
            (x >> 40) as f32 / (1u64 << 23) as f32 - 1.0
        })
        .collect()
}

pub fn tensor<const D: usize>(dims: [usize; D], salt: u64, device: &Device) -> Tensor<D> {
    let n = dims.iter().product();
    Tensor::from_data(TensorData::new(values(n, salt), dims), device)
}

/// Camera images 64 x 96 (a 2 x 3 layer-4 map for the tiny ResNet); tactile images 32 x 48
/// (1 x 2).
pub const IMAGE_HW: [usize; 2] = [64, 96];
pub const TACTILE_HW: [usize; 2] = [32, 48];

pub fn input(cfg: &ActConfig, b: usize, salt: u64, device: &Device) -> ActInput {
    let [h, w] = IMAGE_HW;
    let tactile = match &cfg.tactile {
        TactileConfig::None => None,
        TactileConfig::Image { .. } => {
            let [th, tw] = TACTILE_HW;
            Some(TactileInput::Images(tensor(
                [b, cfg.fingers, 3, th, tw],
                salt + 3,
                device,
            )))
        }
        TactileConfig::Vector { dim, .. } => Some(TactileInput::Vectors(tensor(
            [b, cfg.fingers, *dim],
            salt + 4,
            device,
        ))),
    };
    ActInput {
        images: tensor([b, cfg.cameras, 3, h, w], salt + 1, device),
        state: tensor([b, cfg.state_dim], salt + 2, device),
        tactile,
    }
}

/// A target whose sample `i` has `valid_steps[i]` valid steps, the rest padded.
pub fn target(cfg: &ActConfig, valid_steps: &[usize], salt: u64, device: &Device) -> ActTarget {
    let b = valid_steps.len();
    let mut valid = vec![0f32; b * cfg.chunk];
    for (i, &n) in valid_steps.iter().enumerate() {
        for t in 0..n {
            valid[i * cfg.chunk + t] = 1.0;
        }
    }
    ActTarget {
        actions: tensor([b, cfg.chunk, cfg.action_dim], salt + 5, device),
        valid: Tensor::from_data(TensorData::new(valid, [b, cfg.chunk]), device),
    }
}

pub fn to_vec<const D: usize>(t: &Tensor<D>) -> Vec<f32> {
    t.to_data().try_to_vec::<f32>().unwrap()
}

pub fn max_abs_diff<const D: usize>(a: &Tensor<D>, b: &Tensor<D>) -> f32 {
    to_vec(a)
        .iter()
        .zip(to_vec(b))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

pub fn tactile_image() -> TactileConfig {
    TactileConfig::Image {
        backbone: act::ResNetConfig::tiny(),
    }
}

pub fn tactile_vector() -> TactileConfig {
    TactileConfig::Vector {
        dim: 15,
        hidden: vec![64, 128],
    }
}
