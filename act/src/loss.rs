//! ACT's training objective (`ACTPolicy.__call__` in tonyzhaozh/act `policy.py`): L1 between
//! predicted and demonstrated action chunks plus a weighted KL of the CVAE posterior, with the
//! L1 normalized over valid entries only (see [`act_loss`]).

use burn::prelude::*;

use crate::model::{ActOutput, ActTarget};

/// The loss terms, each a one-element tensor.
#[derive(Debug, Clone)]
pub struct ActLosses {
    /// `l1 + kl_weight * kl`.
    pub total: Tensor<1>,
    /// Mean absolute error over the valid (step, dimension) entries.
    pub l1: Tensor<1>,
    /// KL of the posterior from N(0, I), summed over the latent, averaged over the batch.
    pub kl: Tensor<1>,
}

/// The ACT loss of `out` against `target`.
///
/// - L1: `sum_{b,t,j} valid[b,t] |a_hat - a| / (action_dim * sum_{b,t} valid[b,t])`, the
///   mean over the valid entries only. The original computes
///   `(l1_loss(actions, a_hat, reduction='none') * ~is_pad.unsqueeze(-1)).mean()`, a mean over
///   all entries including the zeroed padded ones, which shrinks the loss of chunks that run
///   past an episode's end; here padded steps neither contribute nor dilute. A batch without
///   valid steps gives 0.
/// - KL: `mean_b 0.5 sum_k (mu^2 + exp(log_var) - log_var - 1)` (the original's `total_kld`),
///   0 when `out` has no posterior (an inference output).
/// - total: `l1 + kl_weight * kl` (the paper's beta; ACT uses 10).
///
/// The target is read as the model reads it: its first `chunk` steps and `action_dim`
/// columns; `valid` counts as valid where it exceeds 0.5.
pub fn act_loss(out: &ActOutput, target: &ActTarget, kl_weight: f64) -> ActLosses {
    let [b, chunk, a] = out.actions.dims();
    let actions = target.actions.clone().narrow(1, 0, chunk).narrow(2, 0, a);
    let valid = target
        .valid
        .clone()
        .narrow(1, 0, chunk)
        .greater_elem(0.5)
        .float();
    let mask = valid.clone().unsqueeze_dim::<3>(2).expand([b, chunk, a]);
    let abs = (out.actions.clone() - actions).abs() * mask;
    let count = valid.sum().mul_scalar(a as f64).clamp_min(1.0);
    let l1 = abs.sum() / count;
    let kl = match (&out.mu, &out.log_var) {
        (Some(mu), Some(lv)) => kl_standard_normal(mu.clone(), lv.clone()),
        _ => Tensor::zeros([1], &out.actions.device()),
    };
    ActLosses {
        total: l1.clone() + kl.clone().mul_scalar(kl_weight),
        l1,
        kl,
    }
}

/// `mean_b 0.5 sum_k (mu^2 + exp(log_var) - log_var - 1)` of `[b, latent]` tensors.
pub fn kl_standard_normal(mu: Tensor<2>, log_var: Tensor<2>) -> Tensor<1> {
    let per = mu.powi_scalar(2) + log_var.clone().exp() - log_var - 1.0;
    per.sum_dim(1).mean().mul_scalar(0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dev() -> Device {
        Device::flex()
    }

    fn t3(v: &[f32], dims: [usize; 3]) -> Tensor<3> {
        Tensor::from_data(TensorData::new(v.to_vec(), dims), &dev())
    }

    fn t2(v: &[f32], dims: [usize; 2]) -> Tensor<2> {
        Tensor::from_data(TensorData::new(v.to_vec(), dims), &dev())
    }

    fn val(t: Tensor<1>) -> f64 {
        t.into_scalar::<f32>() as f64
    }

    /// Batch of 2, chunk 3, action width 2.
    ///
    /// Sample 0, valid [1, 1, 0]: |diff| = (1, 0), (1, 0), padded -> 2 over 4 entries.
    /// Sample 1, valid [1, 0, 0]: |diff| = (1, 1), padded, padded -> 2 over 2 entries.
    /// L1 = (2 + 2) / (4 + 2) = 2 / 3 (the original's padded mean would be 4 / 12 = 1 / 3).
    ///
    /// KL, sample 0: mu (0, 1), log_var (0, ln 2): 0.5 (0 + 1 - 0 - 1) + 0.5 (1 + 2 - ln 2 - 1)
    /// = 1 - ln(2) / 2 = 0.6534264; sample 1: mu (2, 0), log_var (0, 0): 0.5 (4 + 1 - 1) + 0 = 2.
    /// KL = (0.6534264 + 2) / 2 = 1.3267132; total with weight 10 = 2/3 + 13.267132.
    fn fixture() -> (ActOutput, ActTarget) {
        let out = ActOutput {
            actions: t3(&[1., 2., 3., 4., 5., 6., 0., 0., 0., 0., 0., 0.], [2, 3, 2]),
            mu: Some(t2(&[0., 1., 2., 0.], [2, 2])),
            log_var: Some(t2(&[0., std::f32::consts::LN_2, 0., 0.], [2, 2])),
        };
        let target = ActTarget {
            actions: t3(
                &[0., 2., 4., 4., 100., -100., 1., 1., 2., 2., 3., 3.],
                [2, 3, 2],
            ),
            valid: t2(&[1., 1., 0., 1., 0., 0.], [2, 3]),
        };
        (out, target)
    }

    #[test]
    fn l1_and_kl_match_hand_computed_values() {
        let (out, target) = fixture();
        let l = act_loss(&out, &target, 10.0);
        assert!((val(l.l1) - 2.0 / 3.0).abs() < 1e-6);
        assert!((val(l.kl.clone()) - 1.326_713_2).abs() < 1e-5);
        assert!((val(l.total) - (2.0 / 3.0 + 13.267_132)).abs() < 1e-4);
    }

    #[test]
    fn padded_steps_do_not_contribute() {
        let (mut out, mut target) = fixture();
        let before = val(act_loss(&out, &target, 10.0).l1);
        // Change the prediction and the target at every padded step.
        out.actions = t3(
            &[1., 2., 3., 4., -7., 9., 0., 0., 5., 5., 8., -8.],
            [2, 3, 2],
        );
        target.actions = t3(
            &[0., 2., 4., 4., 0., 0., 1., 1., -2., 6., 3., 30.],
            [2, 3, 2],
        );
        assert_eq!(val(act_loss(&out, &target, 10.0).l1), before);
        // A valid one does change it: sample 1 step 0 prediction 0 -> 3 adds |3-1| - |0-1| = 1
        // to the summed error: (4 + 1) / 6.
        out.actions = t3(
            &[1., 2., 3., 4., -7., 9., 3., 0., 5., 5., 8., -8.],
            [2, 3, 2],
        );
        assert!((val(act_loss(&out, &target, 10.0).l1) - 5.0 / 6.0).abs() < 1e-6);
    }

    #[test]
    fn inference_outputs_have_no_kl_and_targets_are_cut_to_the_prediction() {
        let (mut out, target) = fixture();
        out.mu = None;
        out.log_var = None;
        let l = act_loss(&out, &target, 10.0);
        assert_eq!(val(l.kl), 0.0);
        assert!((val(l.total) - 2.0 / 3.0).abs() < 1e-6);
        // A wider, longer target (the data pads actions) reads as its leading block.
        let (out, target) = fixture();
        let mut wide = vec![0f32; 2 * 4 * 3];
        let src = target.actions.to_data().try_to_vec::<f32>().unwrap();
        for b in 0..2 {
            for t in 0..3 {
                for j in 0..2 {
                    wide[(b * 4 + t) * 3 + j] = src[(b * 3 + t) * 2 + j];
                }
                wide[(b * 4 + t) * 3 + 2] = 99.0;
            }
        }
        let wide = ActTarget {
            actions: t3(&wide, [2, 4, 3]),
            valid: t2(&[1., 1., 0., 1., 1., 0., 0., 1.], [2, 4]),
        };
        assert!((val(act_loss(&out, &wide, 10.0).l1) - 2.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn a_batch_without_valid_steps_has_zero_l1() {
        let (out, mut target) = fixture();
        target.valid = t2(&[0.; 6], [2, 3]);
        assert_eq!(val(act_loss(&out, &target, 1.0).l1), 0.0);
    }
}
