//! The numbers of the study: each model's headline numbers at one seed, and their mean and
//! spread over seeds.

use sensor_models::SensorKind;
use serde::{Deserialize, Serialize};

use crate::dataset::pairing::PerPair;
use crate::eval::ModelMetrics;
use crate::train::diagnose::SensorDiagnostics;

/// Mean and spread of a number over seeds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Mean over the seeds that have the number.
    pub mean: Option<f64>,
    /// Population standard deviation over them (0 for one seed).
    pub std: Option<f64>,
    /// Seeds that have it.
    pub n: usize,
}

impl Stat {
    fn of(v: impl IntoIterator<Item = Option<f64>>) -> Self {
        let v: Vec<f64> = v.into_iter().flatten().filter(|x| x.is_finite()).collect();
        let n = v.len();
        if n == 0 {
            return Self {
                mean: None,
                std: None,
                n,
            };
        }
        let m = v.iter().sum::<f64>() / n as f64;
        let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n as f64).sqrt();
        Self {
            mean: Some(m),
            std: Some(sd),
            n,
        }
    }
}

/// The headline numbers of one model at one seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Headline {
    /// Seed.
    pub seed: u64,
    /// Mean positive-pair cosine per pair dataset (D_DE, D_EF, D_FD), validation.
    pub pair_cosine: PerPair<Option<f64>>,
    /// Mean over the three pair datasets.
    pub pair_cosine_mean: Option<f64>,
    /// Sensor-identity probe accuracy (chance 1/3).
    pub sensor_probe: Option<f64>,
    /// The same probe on the latents' directions alone.
    pub sensor_probe_direction: Option<f64>,
    /// Transitive D-F cosine of the model trained on D_DE + D_EF.
    pub transitive: Option<f64>,
    /// Object classification, self sensor.
    pub object_self: Option<f64>,
    /// Object classification, cross sensor.
    pub object_cross: Option<f64>,
    /// Object chance level (one over the classes).
    pub object_chance: Option<f64>,
    /// Self-reconstruction L1 (normalized units).
    pub recon_self: Option<f64>,
    /// Cross-reconstruction L1 from the nearest latent of another sensor.
    pub recon_cross: Option<f64>,
    /// L1 of a decoder that always outputs the training mean, on the same targets.
    pub recon_mean_predictor: Option<f64>,
    /// Per sensor (D, E, F), validation: KL of the posterior from the prior (nats, summed
    /// over the latent).
    #[serde(default)]
    pub latent_kl: [Option<f64>; 3],
    /// Per sensor: active latent units (posterior-mean variance over the data above 0.01).
    #[serde(default)]
    pub active_units: [Option<f64>; 3],
    /// Per sensor: self-reconstruction L1 of g(mu) over the diagnostic frames.
    #[serde(default)]
    pub latent_recon_self: [Option<f64>; 3],
    /// Per sensor: L1 of predicting every element's training mean on the same frames.
    #[serde(default)]
    pub latent_recon_mean: [Option<f64>; 3],
    /// Per sensor: L1 of predicting every element's training median on the same frames.
    #[serde(default)]
    pub latent_recon_median: [Option<f64>; 3],
}

pub(super) fn headline(
    seed: u64,
    full: &ModelMetrics,
    transitive: Option<&ModelMetrics>,
) -> Headline {
    let pc = full.pair_cosine.map(|c| c.mean);
    let present: Vec<f64> = pc.iter().filter_map(|(_, v)| *v).collect();
    let object_chance = full
        .objects
        .self_sensor
        .iter()
        .flatten()
        .map(|s| s.chance)
        .next();
    Headline {
        seed,
        pair_cosine: pc,
        pair_cosine_mean: (present.len() == 3).then(|| present.iter().sum::<f64>() / 3.0),
        sensor_probe: full.sensor_probe.as_ref().map(|s| s.accuracy),
        sensor_probe_direction: full.sensor_probe_direction.as_ref().map(|s| s.accuracy),
        transitive: transitive.and_then(|t| t.transitive.mean),
        object_self: full.objects.mean_self,
        object_cross: full.objects.mean_cross,
        object_chance,
        recon_self: full
            .reconstruction
            .as_ref()
            .and_then(|r| r.scores.mean_self),
        recon_cross: full
            .reconstruction
            .as_ref()
            .and_then(|r| r.scores.mean_cross),
        recon_mean_predictor: full
            .reconstruction
            .as_ref()
            .and_then(|r| r.scores.mean_predictor_mean),
        latent_kl: per_sensor(full, |d| Some(d.kl)),
        active_units: per_sensor(full, |d| Some(d.active_units as f64)),
        latent_recon_self: per_sensor(full, |d| d.recon_self),
        latent_recon_mean: per_sensor(full, |d| Some(d.recon_mean_predictor)),
        latent_recon_median: per_sensor(full, |d| Some(d.recon_median_predictor)),
    }
}

/// One number per sensor (D, E, F) from a model's latent diagnostics.
pub(super) fn per_sensor(
    m: &ModelMetrics,
    f: impl Fn(&SensorDiagnostics) -> Option<f64>,
) -> [Option<f64>; 3] {
    SensorKind::ALL.map(|k| m.latent.as_ref().and_then(|l| l[k].as_ref()).and_then(&f))
}

/// Headline numbers over seeds.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Per pair dataset (`D_DE`, ...).
    pub pair_cosine: PerPair<Stat>,
    /// Mean over the pair datasets.
    pub pair_cosine_mean: Stat,
    /// Sensor probe accuracy.
    pub sensor_probe: Stat,
    /// Sensor probe accuracy on directions.
    pub sensor_probe_direction: Stat,
    /// Transitive D-F cosine.
    pub transitive: Stat,
    /// Object classification, self.
    pub object_self: Stat,
    /// Object classification, cross.
    pub object_cross: Stat,
    /// Self-reconstruction L1.
    pub recon_self: Stat,
    /// Cross-reconstruction L1.
    pub recon_cross: Stat,
    /// Mean-predictor L1.
    pub recon_mean_predictor: Stat,
    /// Per sensor (D, E, F): posterior KL (nats).
    #[serde(default)]
    pub latent_kl: [Stat; 3],
    /// Per sensor: active latent units.
    #[serde(default)]
    pub active_units: [Stat; 3],
    /// Per sensor: self-reconstruction of g(mu) on the diagnostic frames.
    #[serde(default)]
    pub latent_recon_self: [Stat; 3],
    /// Per sensor: the training-mean predictor on the same frames.
    #[serde(default)]
    pub latent_recon_mean: [Stat; 3],
    /// Per sensor: the training-median predictor on the same frames.
    #[serde(default)]
    pub latent_recon_median: [Stat; 3],
}

pub(super) fn summary(h: &[Headline]) -> Summary {
    Summary {
        pair_cosine: PerPair::from_fn(|p| Stat::of(h.iter().map(|x| x.pair_cosine[p]))),
        pair_cosine_mean: Stat::of(h.iter().map(|x| x.pair_cosine_mean)),
        sensor_probe: Stat::of(h.iter().map(|x| x.sensor_probe)),
        sensor_probe_direction: Stat::of(h.iter().map(|x| x.sensor_probe_direction)),
        transitive: Stat::of(h.iter().map(|x| x.transitive)),
        object_self: Stat::of(h.iter().map(|x| x.object_self)),
        object_cross: Stat::of(h.iter().map(|x| x.object_cross)),
        recon_self: Stat::of(h.iter().map(|x| x.recon_self)),
        recon_cross: Stat::of(h.iter().map(|x| x.recon_cross)),
        recon_mean_predictor: Stat::of(h.iter().map(|x| x.recon_mean_predictor)),
        latent_kl: [0, 1, 2].map(|k| Stat::of(h.iter().map(|x| x.latent_kl[k]))),
        active_units: [0, 1, 2].map(|k| Stat::of(h.iter().map(|x| x.active_units[k]))),
        latent_recon_self: [0, 1, 2].map(|k| Stat::of(h.iter().map(|x| x.latent_recon_self[k]))),
        latent_recon_mean: [0, 1, 2].map(|k| Stat::of(h.iter().map(|x| x.latent_recon_mean[k]))),
        latent_recon_median: [0, 1, 2]
            .map(|k| Stat::of(h.iter().map(|x| x.latent_recon_median[k]))),
    }
}

/// A number to three decimals, or `n/a`.
pub fn fmt(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |x| format!("{x:.3}"))
}

/// A fraction as a percentage to one decimal, or `n/a`.
pub fn pct(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |x| format!("{:.1}%", 100.0 * x))
}
