//! The TactX objective (the paper's equations total_loss, recon_loss and align_loss), term by
//! term, on burn tensors so that autodiff differentiates exactly what is written here.

use burn::prelude::*;

use super::model::Posterior;

/// L1 error mean-reduced over every element of the target: `mean |pred - target|`.
pub fn l1<const D: usize>(pred: Tensor<D>, target: Tensor<D>) -> Tensor<1> {
    (pred - target).abs().mean()
}

/// KL divergence of a diagonal Gaussian posterior from N(0, I), summed over the latent
/// dimensions and averaged over the batch:
/// `mean_n 0.5 * sum_k (mu^2 + sigma^2 - log sigma^2 - 1)`, in nats.
pub fn kl_standard_normal(p: &Posterior) -> Tensor<1> {
    let per = p.mu.clone().powi_scalar(2) + p.log_var.clone().exp() - p.log_var.clone() - 1.0;
    per.sum_dim(1).mean().mul_scalar(0.5)
}

/// The KL term as the objective weighs it: [`kl_standard_normal`] for
/// [`KlReduction::Sum`], divided by the latent dimension for [`KlReduction::Mean`].
pub fn kl_term(p: &Posterior, reduction: KlReduction) -> Tensor<1> {
    let kl = kl_standard_normal(p);
    match reduction {
        KlReduction::Sum => kl,
        KlReduction::Mean => {
            let d = p.mu.dims()[1];
            kl.div_scalar(d as f64)
        }
    }
}

/// Rows scaled to unit L2 norm (`x / max(|x|, 1e-12)`, as torch's `F.normalize`).
pub fn l2_normalize(x: Tensor<2>) -> Tensor<2> {
    let norm = x.clone().powi_scalar(2).sum_dim(1).sqrt().clamp_min(1e-12);
    x / norm
}

/// Log-sum-exp along `dim`, stabilized by the (detached) maximum.
fn logsumexp(x: Tensor<2>, dim: usize) -> Tensor<2> {
    let m = x.clone().max_dim(dim).detach();
    (x - m.clone()).exp().sum_dim(dim).log() + m
}

/// Symmetric NT-Xent on L2-normalized posterior means with temperature `tau`.
///
/// With `s_nm = mu~_i^(n) . mu~_j^(m) / tau` over a batch of N pairs, the i -> j direction is
/// the paper's equation `-1/N sum_n log( exp(s_nn) / sum_m exp(s_nm) )`; the j -> i direction
/// is the same with the roles swapped (columns); the loss is their mean. Positives are the two
/// means of one contact, negatives the other contacts of the batch on the other sensor.
pub fn nt_xent(mu_i: Tensor<2>, mu_j: Tensor<2>, tau: f64) -> Tensor<1> {
    let a = l2_normalize(mu_i);
    let b = l2_normalize(mu_j);
    let s = a.clone().matmul(b.clone().transpose()).div_scalar(tau);
    let pos = (a * b).sum_dim(1).div_scalar(tau); // [N, 1], the diagonal of s
    let i_to_j = (logsumexp(s.clone(), 1) - pos.clone()).mean();
    let j_to_i = (logsumexp(s, 0).transpose() - pos).mean();
    (i_to_j + j_to_i).mul_scalar(0.5)
}

/// The L2-alignment variant: the squared distance between paired means, summed over the
/// latent dimensions and averaged over the batch.
pub fn l2_align(mu_i: Tensor<2>, mu_j: Tensor<2>) -> Tensor<1> {
    (mu_i - mu_j).powi_scalar(2).sum_dim(1).mean()
}

/// Cosine similarity of each pair of rows, [N, 1].
pub fn pair_cosine(a: Tensor<2>, b: Tensor<2>) -> Tensor<2> {
    (l2_normalize(a) * l2_normalize(b)).sum_dim(1)
}

pub use crate::config::train::{KlReduction, LossConfig, Objective, Weights};

/// The terms of one pair's loss, each a scalar tensor.
#[derive(Debug, Clone)]
pub struct PairTerms {
    /// ||g_i(z_i) - x_i||_1 + ||g_j(z_j) - x_j||_1 (absent when nothing is decoded).
    pub recon_self: Option<Tensor<1>>,
    /// ||g_i(z_j) - x_i||_1 + ||g_j(z_i) - x_j||_1.
    pub recon_cross: Option<Tensor<1>>,
    /// NT-Xent (or the L2 pull for [`Objective::L2Align`]).
    pub align: Tensor<1>,
    /// KL_i + KL_j, reduced over the latent as [`LossConfig::kl_reduction`] says.
    pub kl: Tensor<1>,
    /// Mean cosine of the paired posterior means (a metric, not a loss).
    pub cosine: Tensor<1>,
}

impl PairTerms {
    /// lambda L_recon + alpha L_align + beta L_KL.
    pub fn total(&self, w: Weights) -> Tensor<1> {
        let mut t = self.align.clone().mul_scalar(w.align) + self.kl.clone().mul_scalar(w.kl);
        if let (Some(s), Some(c)) = (&self.recon_self, &self.recon_cross) {
            t = t + (s.clone() + c.clone()).mul_scalar(w.recon);
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dev() -> Device {
        Device::flex()
    }

    fn t2(v: &[f32], rows: usize, d: &Device) -> Tensor<2> {
        Tensor::from_data(TensorData::new(v.to_vec(), [rows, v.len() / rows]), d)
    }

    fn val(t: Tensor<1>) -> f64 {
        t.into_scalar::<f32>() as f64
    }

    #[test]
    fn l1_of_a_constant_error_is_that_error() {
        let d = dev();
        let target: Vec<f32> = (0..24).map(|k| (k as f32 * 0.37).sin()).collect();
        // Errors of +0.25 and -0.25 alternating: mean |e| = 0.25 whatever the signs.
        let pred: Vec<f32> = target
            .iter()
            .enumerate()
            .map(|(k, v)| v + if k % 2 == 0 { 0.25 } else { -0.25 })
            .collect();
        let l = l1(t2(&pred, 4, &d), t2(&target, 4, &d));
        assert!((val(l) - 0.25).abs() < 1e-6);
    }

    #[test]
    fn kl_of_known_gaussians() {
        let d = dev();
        // Row 1: mu (1, 0), sigma^2 (1, 2): 0.5 (1 + 1 - 0 - 1) + 0.5 (0 + 2 - ln 2 - 1).
        // Row 2: N(0, I) itself: 0.
        let p = Posterior {
            mu: t2(&[1.0, 0.0, 0.0, 0.0], 2, &d),
            log_var: t2(&[0.0, 2f32.ln(), 0.0, 0.0], 2, &d),
        };
        let row1 = 0.5 * (1.0 + 1.0 - 0.0 - 1.0) + 0.5 * (0.0 + 2.0 - 2f64.ln() - 1.0);
        let want = (row1 + 0.0) / 2.0;
        assert!((val(kl_standard_normal(&p)) - want).abs() < 1e-6);
        // The same posterior under each reduction: the sum, and the sum over d = 2 dims / 2.
        assert!((val(kl_term(&p, KlReduction::Sum)) - want).abs() < 1e-6);
        assert!((val(kl_term(&p, KlReduction::Mean)) - want / 2.0).abs() < 1e-6);
        let cfg: LossConfig = toml::from_str("kl_reduction = \"mean\"").unwrap();
        assert_eq!(cfg.kl_reduction, KlReduction::Mean);
        assert_eq!(LossConfig::default().kl_reduction, KlReduction::Sum);
        assert!(toml::from_str::<LossConfig>("kl_reduction = \"max\"").is_err());
    }

    #[test]
    fn nt_xent_of_a_three_pair_batch_by_hand() {
        let d = dev();
        // Unnormalized means; after normalization a = (1,0), (0,1), (-1,0) and
        // b = (1,0), (0,1), (0,-1).
        let a = t2(&[2.0, 0.0, 0.0, 0.5, -3.0, 0.0], 3, &d);
        let b = t2(&[0.7, 0.0, 0.0, 4.0, 0.0, -5.0], 3, &d);
        for tau in [1.0f64, 0.5] {
            let e = |x: f64| (x / tau).exp();
            // s = a.b^T / tau: rows (1, 0, 0), (0, 1, -1), (-1, 0, 0); diagonal 1, 1, 0.
            let rows = [
                (e(1.0) + e(0.0) + e(0.0)).ln() - 1.0 / tau,
                (e(0.0) + e(1.0) + e(-1.0)).ln() - 1.0 / tau,
                (e(-1.0) + e(0.0) + e(0.0)).ln() - 0.0,
            ];
            // Columns (1, 0, -1), (0, 1, 0), (0, -1, 0).
            let cols = [
                (e(1.0) + e(0.0) + e(-1.0)).ln() - 1.0 / tau,
                (e(0.0) + e(1.0) + e(0.0)).ln() - 1.0 / tau,
                (e(0.0) + e(-1.0) + e(0.0)).ln() - 0.0,
            ];
            let want = 0.5 * (rows.iter().sum::<f64>() / 3.0 + cols.iter().sum::<f64>() / 3.0);
            let got = val(nt_xent(a.clone(), b.clone(), tau));
            assert!((got - want).abs() < 1e-5, "tau {tau}: {got} vs {want}");
        }
        // At tau = 0.01 the perfectly aligned batch costs almost nothing, the swapped one 100+.
        let got = val(nt_xent(a.clone(), a.clone(), 0.01));
        assert!(got < 1e-6, "{got}");
        let swapped = t2(&[0.0, 0.5, 2.0, 0.0, -3.0, 0.0], 3, &d);
        assert!(val(nt_xent(a, swapped, 0.01)) > 50.0);
    }

    #[test]
    fn l2_align_and_cosine() {
        let d = dev();
        let a = t2(&[1.0, 2.0, 0.0, 0.0], 2, &d);
        let b = t2(&[1.0, 0.0, 3.0, 4.0], 2, &d);
        // Squared distances 4 and 25.
        assert!((val(l2_align(a.clone(), b.clone())) - 14.5).abs() < 1e-6);
        let c: Vec<f32> = pair_cosine(a, b).into_data().try_to_vec().unwrap();
        assert!((c[0] as f64 - 1.0 / 5f64.sqrt()).abs() < 1e-6);
        assert!(
            c[1].abs() < 1e-6,
            "a zero vector has cosine 0, not NaN: {}",
            c[1]
        );
    }

    #[test]
    fn schedules_ramp_as_the_paper_says() {
        let c = LossConfig::default();
        assert_eq!(c.temperature, 0.01);
        let w0 = c.weights(0);
        let w15 = c.weights(15);
        let w40 = c.weights(40);
        assert_eq!((w0.recon, w0.align, w0.kl), (1.0, 0.0, 0.0));
        assert!((w15.kl - 0.05).abs() < 1e-12 && (w15.align - 0.5).abs() < 1e-12);
        assert!((w40.kl - 0.1).abs() < 1e-12 && (w40.align - 1.0).abs() < 1e-12);
        // Within an epoch the ramp is linear in the fraction of the epoch done.
        let w = c.weights_at(7.5);
        assert!((w.kl - 0.025).abs() < 1e-12 && (w.align - 0.25).abs() < 1e-12);
        assert_eq!(c.weights_at(15.0), w15);
        let r = LossConfig {
            objective: Objective::ReconOnly,
            ..c.clone()
        };
        assert_eq!(r.weights(40).align, 0.0);
        let k = LossConfig {
            objective: Objective::ContrastiveOnly,
            ..c
        };
        let w = k.weights(0);
        assert_eq!((w.recon, w.align, w.kl), (0.0, 1.0, 0.0));
    }

    /// The total objective's gradient against central finite differences, with respect to
    /// both posteriors and both reconstructions (every input of every term).
    #[test]
    fn total_loss_gradient_matches_finite_differences() {
        let dev = dev();
        let ad = dev.clone().autodiff();
        let (n, k, m) = (3usize, 4usize, 5usize);
        let mk = |seed: u32, len: usize| -> Vec<f32> {
            (0..len)
                .map(|i| ((i as f32 + 1.0) * 0.731 + seed as f32 * 1.37).sin() * 0.8)
                .collect()
        };
        let inputs = [
            mk(1, n * k), // mu_i
            mk(2, n * k), // log_var_i
            mk(3, n * k), // mu_j
            mk(4, n * k), // log_var_j
            mk(5, n * m), // reconstruction of x_i
            mk(6, n * m), // reconstruction of x_j
        ];
        let xi = mk(7, n * m);
        let xj = mk(8, n * m);
        let w = Weights {
            recon: 1.0,
            align: 0.7,
            kl: 0.1,
        };
        let f = |v: &[Vec<f32>], d: &Device, track: bool| {
            let ts: Vec<Tensor<2>> = v
                .iter()
                .enumerate()
                .map(|(q, x)| {
                    let t = t2(x, n, d);
                    if track && q < 6 { t.require_grad() } else { t }
                })
                .collect();
            let pi = Posterior {
                mu: ts[0].clone(),
                log_var: ts[1].clone(),
            };
            let pj = Posterior {
                mu: ts[2].clone(),
                log_var: ts[3].clone(),
            };
            let terms = PairTerms {
                recon_self: Some(l1(ts[4].clone(), t2(&xi, n, d))),
                recon_cross: Some(l1(ts[5].clone(), t2(&xj, n, d))),
                align: nt_xent(ts[0].clone(), ts[2].clone(), 0.1),
                kl: kl_standard_normal(&pi) + kl_standard_normal(&pj),
                cosine: pair_cosine(ts[0].clone(), ts[2].clone()).mean(),
            };
            (terms.total(w), ts)
        };
        let (loss, leaves) = f(&inputs, &ad, true);
        let grads = loss.backward();
        let h = 1e-3f32;
        for (q, leaf) in leaves.iter().enumerate() {
            let g: Vec<f32> = leaf.grad(&grads).unwrap().into_data().try_to_vec().unwrap();
            for e in 0..inputs[q].len() {
                let mut plus = inputs.to_vec();
                plus[q][e] += h;
                let mut minus = inputs.to_vec();
                minus[q][e] -= h;
                let fd = (val(f(&plus, &dev, false).0) - val(f(&minus, &dev, false).0))
                    / (2.0 * h as f64);
                let err = (g[e] as f64 - fd).abs();
                assert!(
                    err < 2e-3 + 2e-2 * fd.abs(),
                    "input {q} element {e}: autodiff {} vs finite difference {fd}",
                    g[e]
                );
            }
        }
    }
}
