//! A training epoch's batches: which frames each step reads (whole shuffled permutations
//! fixed by seed, epoch and pair dataset), the reparameterization noise of each step, and the
//! host data of a step, which the trainer prepares on a second thread while the device runs
//! the step before.

use burn::prelude::*;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::data::{FrameRef, Normalization, TrainData};
use super::trainer::StepBatch;
use crate::dataset::pairing::PairDataset;

/// Seeds of the per-(epoch, step, stream) generators.
pub(super) fn rng(seed: u64, epoch: usize, step: usize, stream: u64) -> ChaCha8Rng {
    let mut s = seed ^ 0x7ac7_0000_0000_0000;
    for v in [epoch as u64, step as u64, stream] {
        s = sim::splitmix64(s ^ v);
    }
    ChaCha8Rng::seed_from_u64(s)
}

/// The batches of one pair dataset for one epoch: whole shuffled permutations cut into
/// batches of `b` distinct frames (a permutation's tail shorter than `b` is dropped, and a
/// new permutation is drawn), `steps` of them.
pub(super) fn epoch_batches(
    frames: &[FrameRef],
    b: usize,
    steps: usize,
    seed: u64,
    epoch: usize,
    pair: usize,
) -> Vec<Vec<FrameRef>> {
    let mut r = rng(seed, epoch, 0, 1 + pair as u64);
    let mut out = Vec::with_capacity(steps);
    let mut perm: Vec<FrameRef> = Vec::new();
    let mut at = 0;
    while out.len() < steps {
        if perm.len() - at < b {
            perm = frames.to_vec();
            perm.shuffle(&mut r);
            at = 0;
        }
        out.push(perm[at..at + b].to_vec());
        at += b;
    }
    out
}

/// Standard normal noise [n, d] from a seeded generator.
pub(super) fn noise(r: &mut ChaCha8Rng, n: usize, d: usize) -> TensorData {
    let v: Vec<f32> = (0..n * d).map(|_| StandardNormal.sample(r)).collect();
    TensorData::new(v, [n, d])
}

/// A [`StepBatch`] as host data, before it is put on the device.
pub(super) struct HostBatch {
    pair: PairDataset,
    x: [TensorData; 2],
    eps: [TensorData; 2],
}

impl HostBatch {
    pub(super) fn on(self, device: &Device) -> StepBatch {
        StepBatch {
            pair: self.pair,
            x: self.x.map(|x| Tensor::from_data(x, device)),
            eps: self.eps.map(|e| Tensor::from_data(e, device)),
        }
    }
}

/// Step `step` of `epoch`'s batches of every selected pair dataset, from `plans` (per pair
/// dataset, per step, its frames), with their reparameterization noise: `step + 1` seeds the
/// step's noise stream, drawn pair dataset by pair dataset, two sensors each.
#[allow(clippy::too_many_arguments)]
pub(super) fn host_batches(
    data: &TrainData,
    plans: &[Vec<Vec<FrameRef>>],
    norm: &Normalization,
    sizes: &[usize],
    d: usize,
    seed: u64,
    epoch: usize,
    step: usize,
) -> Vec<HostBatch> {
    let mut r = rng(seed, epoch, step + 1, 0);
    data.pairs
        .iter()
        .enumerate()
        .map(|(k, p)| HostBatch {
            pair: p.pair,
            x: data.batch_data(p.pair, &plans[k][step], norm),
            eps: [noise(&mut r, sizes[k], d), noise(&mut r, sizes[k], d)],
        })
        .collect()
}
