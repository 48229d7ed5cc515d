//! Does the latent carry the contact? Per-sensor diagnostics of the posteriors, written every
//! epoch by the trainer and by `tactx evaluate` on validation.
//!
//! For each sensor, over a fixed set of contact-gated frames of every pair dataset it is in:
//! - the KL of its posterior from N(0, I) in nats, in total (summed over the latent) and per
//!   latent dimension; a KL of a few tenths of a nat means the sampled latent the decoders
//!   see is almost pure prior noise (posterior collapse);
//! - the active units: latent dimensions whose posterior mean varies over the data,
//!   `Cov_x[mu_k(x)] > 0.01` (Burda, Grosse and Salakhutdinov, "Importance Weighted
//!   Autoencoders", ICLR 2016, Section 5.2);
//! - the mean norm of mu;
//! - the self-reconstruction L1 of the decoded mean `g(mu)` (normalized units, mean-reduced
//!   over the target as the loss), beside the L1 of always predicting the training mean of
//!   every element: a decoder that ignores its latent cannot do better than that mean.

use burn::prelude::*;
use sensor_models::SensorKind;
use serde::{Deserialize, Serialize};

use super::data::{FrameRef, Normalization, TrainData, normalized, sensor_index};
use super::model::TactxModel;
use crate::dataset::manifest::Split;
use crate::dataset::pairing::PairDataset;

/// A latent dimension is active when its posterior mean's variance over the data exceeds this.
pub const ACTIVE_UNIT_VARIANCE: f64 = 0.01;

/// One value per sensor, indexed by [`SensorKind`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PerSensor<T> {
    /// Daimon.
    pub daimon: T,
    /// eFlesh.
    pub eflesh: T,
    /// FlexiTac.
    pub flexitac: T,
}

impl<T> PerSensor<T> {
    /// Builds each value from its sensor.
    pub fn from_fn(mut f: impl FnMut(SensorKind) -> T) -> Self {
        Self {
            daimon: f(SensorKind::Daimon),
            eflesh: f(SensorKind::EFlesh),
            flexitac: f(SensorKind::FlexiTac),
        }
    }

    /// The sensors with their values, in D, E, F order.
    pub fn iter(&self) -> impl Iterator<Item = (SensorKind, &T)> {
        [
            (SensorKind::Daimon, &self.daimon),
            (SensorKind::EFlesh, &self.eflesh),
            (SensorKind::FlexiTac, &self.flexitac),
        ]
        .into_iter()
    }
}

impl<T> std::ops::Index<SensorKind> for PerSensor<T> {
    type Output = T;
    fn index(&self, k: SensorKind) -> &T {
        match k {
            SensorKind::Daimon => &self.daimon,
            SensorKind::EFlesh => &self.eflesh,
            SensorKind::FlexiTac => &self.flexitac,
        }
    }
}

/// The diagnostics of one sensor's posteriors over a set of frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorDiagnostics {
    /// Frames they were computed on.
    pub frames: usize,
    /// Mean over the frames of KL(q(z|x) || N(0, I)), summed over the latent (nats).
    pub kl: f64,
    /// The same per latent dimension (nats); sums to `kl`.
    pub kl_per_dim: Vec<f64>,
    /// Latent dimensions with `Var_x[mu_k] > ACTIVE_UNIT_VARIANCE`.
    pub active_units: usize,
    /// `Var_x[mu_k]` per latent dimension.
    pub mu_variance: Vec<f64>,
    /// Mean over the frames of `|mu|`.
    pub mu_norm: f64,
    /// Mean over the frames of `exp(log_var)`, averaged over the latent: near 1 when the
    /// posterior is the prior.
    pub sigma2: f64,
    /// Self-reconstruction L1 of `g(mu)` (normalized units; None without decoders).
    pub recon_self: Option<f64>,
    /// L1 of predicting every element's training mean.
    pub recon_mean_predictor: f64,
    /// L1 of predicting every element's training median: the best a decoder that ignores
    /// its latent can do under an L1 loss (for sparse signals well below the mean's).
    #[serde(default)]
    pub recon_median_predictor: f64,
}

/// Diagnostics of every sensor on the training subset and on validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatentDiagnostics {
    /// On a fixed, evenly spaced subset of the training frames.
    pub train: PerSensor<Option<SensorDiagnostics>>,
    /// On the validation frames (at most the same number).
    pub val: PerSensor<Option<SensorDiagnostics>>,
}

/// The statistics of posteriors `mu`, `log_var` (one row per frame, `d` columns each) and of
/// the per-frame reconstruction errors.
pub fn summarize(
    mu: &[f32],
    log_var: &[f32],
    d: usize,
    recon_self: Option<f64>,
    [recon_mean_predictor, recon_median_predictor]: [f64; 2],
) -> SensorDiagnostics {
    let n = mu.len() / d.max(1);
    let nf = n.max(1) as f64;
    let mut kl_per_dim = vec![0.0; d];
    let mut mean = vec![0.0; d];
    let mut sq = vec![0.0; d];
    let mut mu_norm = 0.0;
    let mut sigma2 = 0.0;
    for r in 0..n {
        let (m, lv) = (&mu[r * d..(r + 1) * d], &log_var[r * d..(r + 1) * d]);
        let mut norm2 = 0.0;
        for k in 0..d {
            let (m, lv) = (m[k] as f64, lv[k] as f64);
            kl_per_dim[k] += 0.5 * (m * m + lv.exp() - lv - 1.0);
            mean[k] += m;
            sq[k] += m * m;
            norm2 += m * m;
            sigma2 += lv.exp();
        }
        mu_norm += norm2.sqrt();
    }
    for k in 0..d {
        kl_per_dim[k] /= nf;
        mean[k] /= nf;
    }
    let mu_variance: Vec<f64> = (0..d)
        .map(|k| (sq[k] / nf - mean[k] * mean[k]).max(0.0))
        .collect();
    SensorDiagnostics {
        frames: n,
        kl: kl_per_dim.iter().sum(),
        active_units: mu_variance
            .iter()
            .filter(|v| **v > ACTIVE_UNIT_VARIANCE)
            .count(),
        kl_per_dim,
        mu_variance,
        mu_norm: mu_norm / nf,
        sigma2: sigma2 / (nf * d.max(1) as f64),
        recon_self,
        recon_mean_predictor,
        recon_median_predictor,
    }
}

/// The frames diagnosed and the training mean each sensor's reconstruction is compared with.
pub struct Diagnoser {
    /// Per split (train, val) and sensor (D, E, F): the frames, with their pair dataset.
    frames: [[Vec<(PairDataset, FrameRef)>; 3]; 2],
    /// Per sensor: the training mean and median of every normalized input element.
    constants: [[Vec<f32>; 2]; 3],
    batch: usize,
}

/// The normalized inputs of sensor `kind` at `frames`, flat, one row each.
fn inputs_of(
    data: &TrainData,
    norm: &Normalization,
    kind: SensorKind,
    frames: &[(PairDataset, FrameRef)],
) -> Vec<Vec<f32>> {
    frames
        .iter()
        .map(|&(pair, f)| {
            normalized(
                kind,
                &data.observation(kind, pair, f),
                norm,
                data.daimon_resolution,
            )
        })
        .collect()
}

/// The mean and the median of every element over the rows `xs` (all of one length).
fn element_mean_and_median(xs: &[Vec<f32>]) -> [Vec<f32>; 2] {
    let len = xs.first().map_or(0, Vec::len);
    let n = xs.len().max(1);
    let mut mean = vec![0f32; len];
    let mut median = vec![0f32; len];
    let mut column = Vec::with_capacity(xs.len());
    for e in 0..len {
        column.clear();
        column.extend(xs.iter().map(|x| x[e]));
        mean[e] = (column.iter().map(|v| *v as f64).sum::<f64>() / n as f64) as f32;
        column.sort_by(f32::total_cmp);
        let m = column.len();
        median[e] = if m % 2 == 1 {
            column[m / 2]
        } else {
            0.5 * (column[m / 2 - 1] + column[m / 2])
        };
    }
    [mean, median]
}

/// At most `max` evenly spaced items of `v`.
fn evenly<T: Clone>(v: &[T], max: usize) -> Vec<T> {
    if v.len() <= max {
        return v.to_vec();
    }
    (0..max).map(|k| v[k * v.len() / max].clone()).collect()
}

impl Diagnoser {
    /// Chooses at most `max_frames` evenly spaced contact frames per sensor and split from
    /// the selected pair datasets of `data` (every pair dataset a sensor is in), and
    /// computes the training means.
    pub fn new(data: &TrainData, norm: &Normalization, max_frames: usize, batch: usize) -> Self {
        let mut frames: [[Vec<(PairDataset, FrameRef)>; 3]; 2] = Default::default();
        for (s, split) in [Split::Train, Split::Val].into_iter().enumerate() {
            let mut all: [Vec<(PairDataset, FrameRef)>; 3] = Default::default();
            for p in &data.pairs {
                for kind in p.pair.sensors() {
                    all[sensor_index(kind)].extend(p.split(split).iter().map(|f| (p.pair, *f)));
                }
            }
            for k in 0..3 {
                frames[s][k] = evenly(&all[k], max_frames);
            }
        }
        let constants = SensorKind::ALL.map(|kind| {
            let list = &frames[0][sensor_index(kind)];
            element_mean_and_median(&inputs_of(data, norm, kind, list))
        });
        Self {
            frames,
            constants,
            batch: batch.max(1),
        }
    }

    /// The diagnostics of `model` (in inference mode) on `split`; a sensor with no frames
    /// there is `None`. `decode` says whether the model's decoders are trained.
    pub fn diagnose(
        &self,
        model: &TactxModel,
        data: &TrainData,
        norm: &Normalization,
        split: Split,
        decode: bool,
    ) -> PerSensor<Option<SensorDiagnostics>> {
        let device = &model.devices()[0];
        let s = match split {
            Split::Train => 0,
            Split::Val => 1,
        };
        PerSensor::from_fn(|kind| {
            let list = &self.frames[s][sensor_index(kind)];
            if list.is_empty() {
                return None;
            }
            let branch = model.branch(kind);
            let [mean, median] = &self.constants[sensor_index(kind)];
            let (mut mu, mut log_var) = (Vec::new(), Vec::new());
            let (mut err_self, mut elements) = (0.0f64, 0usize);
            let mut err_const = [0.0f64; 2];
            let mut d = 0;
            for chunk in list.chunks(self.batch) {
                let xs = inputs_of(data, norm, kind, chunk);
                for x in &xs {
                    for (err, c) in err_const.iter_mut().zip([mean, median]) {
                        *err += x
                            .iter()
                            .zip(c)
                            .map(|(a, b)| (a - b).abs() as f64)
                            .sum::<f64>();
                    }
                    elements += x.len();
                }
                let flat: Vec<f32> = xs.iter().flatten().copied().collect();
                let [c, h, w] = item_shape(kind, data.daimon_resolution);
                let shape = [chunk.len(), c, h, w];
                let x = Tensor::<4>::from_data(TensorData::new(flat, shape), device);
                let p = branch.encoder.forward(x.clone());
                d = p.mu.dims()[1];
                if decode {
                    let y = branch.decoder.forward(p.mu.clone());
                    err_self += (y - x).abs().sum().into_scalar::<f32>() as f64;
                }
                mu.extend(p.mu.into_data().try_to_vec::<f32>().expect("f32 means"));
                log_var.extend(
                    p.log_var
                        .into_data()
                        .try_to_vec::<f32>()
                        .expect("f32 log variances"),
                );
            }
            let e = elements.max(1) as f64;
            Some(summarize(
                &mu,
                &log_var,
                d,
                decode.then_some(err_self / e),
                err_const.map(|v| v / e),
            ))
        })
    }
}

/// The per-item shape of a sensor's input tensor (without the batch).
fn item_shape(kind: SensorKind, daimon_resolution: usize) -> [usize; 3] {
    use sensor_models::observation::{EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};
    match kind {
        SensorKind::Daimon => [3, daimon_resolution, daimon_resolution],
        SensorKind::EFlesh => [EFLESH_CHANNELS, 1, 1],
        SensorKind::FlexiTac => [1, FLEXITAC_ROWS, FLEXITAC_COLS],
    }
}

/// Terminal lines: one per sensor and split.
pub fn lines(diag: &LatentDiagnostics) -> Vec<String> {
    let mut out = sensor_lines("train", &diag.train);
    out.extend(sensor_lines("val", &diag.val));
    out
}

/// One terminal line per sensor of `per`, labelled `split`.
pub fn sensor_lines(split: &str, per: &PerSensor<Option<SensorDiagnostics>>) -> Vec<String> {
    per.iter()
        .filter_map(|(kind, d)| {
            let d = d.as_ref()?;
            let recon = match d.recon_self {
                Some(r) => format!(
                    "  self-recon {r:.3} vs mean {:.3}, median {:.3}",
                    d.recon_mean_predictor, d.recon_median_predictor
                ),
                None => String::new(),
            };
            Some(format!(
                "  {:<8} {split:<5} latent: kl {:.2} nats, active {}/{}, |mu| {:.2}, sigma^2 {:.2}{recon}",
                kind.name(),
                d.kl,
                d.active_units,
                d.kl_per_dim.len(),
                d.mu_norm,
                d.sigma2,
            ))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kl_active_units_and_norms_of_known_posteriors() {
        // Two dims, four frames. Dim 0: mu in {-1, 1} (variance 1, active), sigma^2 = 1;
        // dim 1: mu = 0.05 constant (inactive), sigma^2 = e^-1 (log_var -1).
        let mu = [-1.0, 0.05, 1.0, 0.05, -1.0, 0.05, 1.0, 0.05];
        let lv = [0.0, -1.0, 0.0, -1.0, 0.0, -1.0, 0.0, -1.0];
        let d = summarize(&mu, &lv, 2, Some(0.3), [0.6, 0.5]);
        assert_eq!(d.frames, 4);
        let kl0 = 0.5 * (1.0 + 1.0 - 0.0 - 1.0);
        let kl1 = 0.5 * (0.0025 + (-1f64).exp() + 1.0 - 1.0);
        assert!((d.kl_per_dim[0] - kl0).abs() < 1e-6, "{:?}", d.kl_per_dim);
        assert!((d.kl_per_dim[1] - kl1).abs() < 1e-6, "{:?}", d.kl_per_dim);
        assert!((d.kl - kl0 - kl1).abs() < 1e-6);
        assert_eq!(d.active_units, 1);
        assert!((d.mu_variance[0] - 1.0).abs() < 1e-6);
        assert!(d.mu_variance[1] < 1e-9);
        assert!((d.mu_norm - (1.0f64 + 0.0025).sqrt()).abs() < 1e-6);
        assert!((d.sigma2 - (1.0 + (-1f64).exp()) / 2.0).abs() < 1e-6);
        assert_eq!(d.recon_self, Some(0.3));
    }

    #[test]
    fn the_prior_itself_has_no_kl_and_no_active_unit() {
        let mu = [0.0f32; 12];
        let lv = [0.0f32; 12];
        let d = summarize(&mu, &lv, 3, None, [1.0, 1.0]);
        assert_eq!(d.kl, 0.0);
        assert_eq!(d.active_units, 0);
        assert_eq!(d.sigma2, 1.0);
    }

    #[test]
    fn the_constant_predictors_are_each_elements_mean_and_median() {
        // A sparse element (mostly 0, one large value): the median stays at 0.
        let xs = vec![
            vec![0.0, 1.0],
            vec![0.0, 2.0],
            vec![9.0, 4.0],
            vec![0.0, 3.0],
        ];
        let [mean, median] = element_mean_and_median(&xs);
        assert_eq!(mean, vec![2.25, 2.5]);
        assert_eq!(median, vec![0.0, 2.5]);
        let [_, odd] = element_mean_and_median(&xs[..3]);
        assert_eq!(odd, vec![0.0, 2.0]);
    }

    #[test]
    fn per_sensor_is_indexed_by_kind() {
        let p = PerSensor::from_fn(|k| k.name().len());
        assert_eq!(p[SensorKind::EFlesh], "eflesh".len());
        let names: Vec<_> = p.iter().map(|(k, _)| k).collect();
        assert_eq!(names, SensorKind::ALL.to_vec());
    }
}
