//! The binary-contact variant's detector (the paper's Appendix D.3): a finger is in contact
//! when mean(|x - x_baseline|) > tau_s, with a per-sensor baseline and threshold fitted on
//! the training demonstrations only. Serving a contact policy on other hardware swaps only
//! this pair.

use anyhow::{Result, bail};
use sensor_models::{Observation, SensorKind};
use serde::{Deserialize, Serialize};

use super::variant::contact_signal;

/// One sensor's fitted (baseline, threshold).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactDetector {
    /// The sensor.
    pub sensor: SensorKind,
    /// x_baseline: the element-wise mean of the untouched training frames' signals.
    pub baseline: Vec<f32>,
    /// tau_s: the score above which a frame is in contact.
    pub threshold: f64,
    /// Training frames it was fitted on (touched, untouched).
    pub frames: [usize; 2],
    /// Its balanced accuracy against the simulation's contact labels on those frames.
    pub balanced_accuracy: f64,
}

impl ContactDetector {
    /// mean(|x - x_baseline|) of a signal.
    pub fn score_signal(&self, x: &[f32]) -> f64 {
        let sum: f64 = x
            .iter()
            .zip(&self.baseline)
            .map(|(&a, &b)| (a as f64 - b as f64).abs())
            .sum();
        sum / self.baseline.len().max(1) as f64
    }

    /// The contact bit of an observation of this detector's sensor.
    pub fn bit(&self, obs: &Observation) -> Result<bool> {
        if obs.kind() != self.sensor {
            bail!(
                "the {} contact detector was given a {} observation",
                self.sensor.name(),
                obs.kind().name()
            );
        }
        let x = contact_signal(obs);
        if x.len() != self.baseline.len() {
            bail!(
                "the {} contact detector's baseline has {} values, the observation {}",
                self.sensor.name(),
                self.baseline.len(),
                x.len()
            );
        }
        Ok(self.score_signal(&x) > self.threshold)
    }

    /// Fits the detector of `sensor` on training frames. `frames` is called twice (the
    /// baseline, then the scores) and yields each frame's signal with its contact label, so
    /// Daimon's 150,528 values a frame are never all held at once.
    pub fn fit<I>(sensor: SensorKind, frames: impl Fn() -> I) -> Result<Self>
    where
        I: Iterator<Item = (Vec<f32>, bool)>,
    {
        let mut sum: Vec<f64> = Vec::new();
        let mut untouched = 0usize;
        for (x, touched) in frames() {
            if touched {
                continue;
            }
            if sum.is_empty() {
                sum = vec![0.0; x.len()];
            }
            for (s, v) in sum.iter_mut().zip(&x) {
                *s += *v as f64;
            }
            untouched += 1;
        }
        if untouched == 0 {
            bail!(
                "no untouched {} frame in the training demonstrations: the contact baseline \
                 cannot be fitted",
                sensor.name()
            );
        }
        let baseline: Vec<f32> = sum.iter().map(|s| (s / untouched as f64) as f32).collect();
        let mut d = Self {
            sensor,
            baseline,
            threshold: 0.0,
            frames: [0, untouched],
            balanced_accuracy: 0.0,
        };
        let scored: Vec<(f64, bool)> = frames().map(|(x, t)| (d.score_signal(&x), t)).collect();
        let touched = scored.iter().filter(|s| s.1).count();
        if touched == 0 {
            bail!(
                "no touched {} frame in the training demonstrations: the contact threshold \
                 cannot be fitted",
                sensor.name()
            );
        }
        d.frames[0] = touched;
        (d.threshold, d.balanced_accuracy) = best_threshold(&scored);
        Ok(d)
    }
}

/// The threshold maximizing balanced accuracy ((TPR + TNR) / 2) of `score > threshold`,
/// among the midpoints between consecutive distinct scores (ties: the lowest), with it.
pub fn best_threshold(scored: &[(f64, bool)]) -> (f64, f64) {
    let mut s: Vec<(f64, bool)> = scored.to_vec();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    let pos = s.iter().filter(|x| x.1).count() as f64;
    let neg = s.len() as f64 - pos;
    // Threshold below everything: every frame called touched.
    let (mut tp, mut tn) = (pos, 0.0);
    let mut best = (s[0].0 - 1e-9, 0.5 * (tp / pos.max(1.0) + tn / neg.max(1.0)));
    let mut i = 0;
    while i < s.len() {
        let v = s[i].0;
        // Move every frame scoring `v` below the threshold.
        while i < s.len() && s[i].0 == v {
            if s[i].1 {
                tp -= 1.0;
            } else {
                tn += 1.0;
            }
            i += 1;
        }
        let t = if i < s.len() { 0.5 * (v + s[i].0) } else { v };
        let acc = 0.5 * (tp / pos.max(1.0) + tn / neg.max(1.0));
        if acc > best.1 {
            best = (t, acc);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use sensor_models::EFleshObservation;

    fn eflesh(v: f32) -> Observation {
        Observation::EFlesh(EFleshObservation { field_ut: [v; 15] })
    }

    #[test]
    fn the_threshold_separates_touched_frames_at_the_best_midpoint() {
        // Scores 0, 1, 2 untouched; 5, 6 touched: separated halfway between 2 and 5.
        let s = [
            (0.0, false),
            (1.0, false),
            (2.0, false),
            (5.0, true),
            (6.0, true),
        ];
        let (t, acc) = best_threshold(&s);
        assert_eq!((t, acc), (3.5, 1.0));
        let s = [(0.0, false), (1.0, true), (2.0, false), (3.0, true)];
        // Above 0.5: TPR 1, TNR 1/2 -> 0.75; above 2.5: TPR 1/2, TNR 1 -> 0.75 (lowest kept).
        assert_eq!(best_threshold(&s), (0.5, 0.75));
    }

    #[test]
    fn fitted_on_labelled_frames_and_refuses_another_sensor() {
        // Untouched frames at 1 and 3 uT (baseline 2), touched ones at 10 and 12.
        let frames = || {
            [(1.0, false), (3.0, false), (10.0, true), (12.0, true)]
                .into_iter()
                .map(|(v, t)| (vec![v; 15], t))
        };
        let d = ContactDetector::fit(SensorKind::EFlesh, frames).unwrap();
        assert!(d.baseline.iter().all(|&b| b == 2.0));
        // Scores 1, 1, 8, 10: the threshold halfway between 1 and 8.
        assert_eq!(d.threshold, 4.5);
        assert_eq!(d.frames, [2, 2]);
        assert!(d.bit(&eflesh(9.0)).unwrap());
        assert!(!d.bit(&eflesh(2.5)).unwrap());
        let flexitac = Observation::FlexiTac(sensor_models::FlexiTacObservation {
            raw: vec![0; 192],
            pressure: vec![0.0; 192],
        });
        assert!(
            d.bit(&flexitac)
                .unwrap_err()
                .to_string()
                .contains("flexitac observation")
        );
        let none = || [(vec![1.0f32; 15], true)].into_iter();
        let e = ContactDetector::fit(SensorKind::EFlesh, none).unwrap_err();
        assert!(e.to_string().contains("no untouched eflesh frame"), "{e}");
    }
}
