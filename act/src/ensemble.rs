//! ACT's temporal ensembling (the paper's Section 3.3; `imitate_episodes.py` with
//! `--temporal_agg`): the policy is queried every step, and the action executed at step t is
//! the weighted mean of every chunk prediction made so far that covers t.

use std::collections::VecDeque;

/// Running temporal ensemble over one episode.
///
/// The chunk predicted at step `s` covers steps `s .. s + chunk`. At step t the predictions
/// covering t are ordered oldest first, `i = 0` the oldest, and weighted `exp(-k i)`,
/// normalized to sum to 1 (the original's `exp_weights`; with k > 0 older predictions weigh
/// more). The original keeps a `[T, T + chunk, dim]` buffer and selects "populated" rows as
/// those with no zero entry, which also drops any real prediction with an exact 0 component;
/// here predictions are tracked explicitly, so zeros are ensembled like any other value.
#[derive(Debug, Clone)]
pub struct TemporalEnsemble {
    chunk: usize,
    action_dim: usize,
    k: f64,
    step: usize,
    /// (step it was predicted at, its chunk), oldest first.
    history: VecDeque<(usize, Vec<Vec<f32>>)>,
}

impl TemporalEnsemble {
    /// An empty ensemble for chunks of `chunk` actions of width `action_dim`, decay `k` (ACT:
    /// 0.01).
    pub fn new(chunk: usize, action_dim: usize, k: f64) -> Self {
        assert!(
            chunk > 0 && action_dim > 0,
            "chunk and action_dim must be positive"
        );
        Self {
            chunk,
            action_dim,
            k,
            step: 0,
            history: VecDeque::with_capacity(chunk),
        }
    }

    /// Forgets every prediction and restarts at step 0 (a new episode).
    pub fn reset(&mut self) {
        self.step = 0;
        self.history.clear();
    }

    /// The step the next [`push`](Self::push) is for.
    pub fn step(&self) -> usize {
        self.step
    }

    /// Records the chunk predicted at the current step (`chunk` rows of `action_dim` values)
    /// and returns the ensembled action for this step; then advances one step.
    ///
    /// # Panics
    ///
    /// If the prediction does not have `chunk` rows of `action_dim` values.
    pub fn push(&mut self, chunk_prediction: &[Vec<f32>]) -> Vec<f32> {
        assert_eq!(
            chunk_prediction.len(),
            self.chunk,
            "temporal ensemble: expected a chunk of {} actions",
            self.chunk
        );
        for row in chunk_prediction {
            assert_eq!(
                row.len(),
                self.action_dim,
                "temporal ensemble: expected actions of width {}",
                self.action_dim
            );
        }
        let t = self.step;
        self.history.push_back((t, chunk_prediction.to_vec()));
        while let Some((s, _)) = self.history.front() {
            if s + self.chunk <= t {
                self.history.pop_front();
            } else {
                break;
            }
        }
        let w = Self::weights(self.history.len(), self.k);
        let mut out = vec![0f64; self.action_dim];
        for ((s, pred), wi) in self.history.iter().zip(&w) {
            for (o, a) in out.iter_mut().zip(&pred[t - s]) {
                *o += wi * *a as f64;
            }
        }
        self.step += 1;
        out.into_iter().map(|v| v as f32).collect()
    }

    /// The weights of `n` predictions, oldest first: `exp(-k i) / sum_j exp(-k j)`.
    pub fn weights(n: usize, k: f64) -> Vec<f64> {
        let w: Vec<f64> = (0..n).map(|i| (-k * i as f64).exp()).collect();
        let sum: f64 = w.iter().sum();
        w.into_iter().map(|x| x / sum).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_act_exponential_oldest_first() {
        // exp(0), exp(-0.01), exp(-0.02) over their sum 2.9702485.
        let w = TemporalEnsemble::weights(3, 0.01);
        let want = [0.336_672_166_5, 0.333_322_222_5, 0.330_005_611_0];
        for (a, b) in w.iter().zip(want) {
            assert!((a - b).abs() < 1e-9, "{w:?}");
        }
        assert_eq!(TemporalEnsemble::weights(1, 0.01), vec![1.0]);
        // A full 64-step window: the oldest weighs exp(0.63) ~ 1.878 times the newest.
        let w = TemporalEnsemble::weights(64, 0.01);
        assert!((w[0] - 0.021_049_305_7).abs() < 1e-9);
        assert!((w[63] - 0.011_210_687_6).abs() < 1e-9);
    }

    /// k = ln 2 makes the weights 1, 1/2, 1/4 before normalization.
    #[test]
    fn an_ensembling_sequence_by_hand() {
        let mut e = TemporalEnsemble::new(3, 1, std::f64::consts::LN_2);
        let chunk = |base: f32| vec![vec![base], vec![base + 1.0], vec![base + 2.0]];
        let close = |a: Vec<f32>, b: f64| assert!((a[0] as f64 - b).abs() < 1e-5, "{a:?} vs {b}");
        // t = 0: only the chunk of t = 0, its step 0.
        close(e.push(&chunk(10.0)), 10.0);
        // t = 1: 11 (from t = 0, weight 2/3) and 20 (from t = 1, weight 1/3).
        close(e.push(&chunk(20.0)), 14.0);
        // t = 2: 12, 21, 30 weighted 4/7, 2/7, 1/7 = 120 / 7.
        close(e.push(&chunk(30.0)), 120.0 / 7.0);
        // t = 3: the chunk of t = 0 has run out; 22, 31, 40 -> (88 + 62 + 40) / 7.
        close(e.push(&chunk(40.0)), 190.0 / 7.0);
        assert_eq!(e.step(), 4);
        e.reset();
        close(e.push(&chunk(5.0)), 5.0);
    }

    #[test]
    fn zero_actions_are_ensembled_like_any_other() {
        let mut e = TemporalEnsemble::new(2, 2, 0.0);
        e.push(&[vec![0.0, 4.0], vec![0.0, 0.0]]);
        // Equal weights (k = 0): mean of (0, 0) and (2, 2).
        assert_eq!(e.push(&[vec![2.0, 2.0], vec![9.0, 9.0]]), vec![1.0, 1.0]);
    }
}
