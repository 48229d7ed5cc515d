//! Representation evaluation (`tactx evaluate`): the paper's Sections 4.1 to 4.3 on one
//! training run, for its trained encoders and for the same architecture untrained (its
//! initialization from the run's seed, the "before" of the paper's t-SNE).
//!
//! Everything is computed on frozen posterior means of contact-gated frames; see
//! [`metrics`] for the definitions. The result is `RUN/eval/evaluation.json` (written last,
//! so its presence marks a finished evaluation) with per-run figures beside it.

pub mod draw;
pub mod embed;
pub mod metrics;
pub mod plots;
pub mod recon;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use sensor_models::SensorKind;
use serde::{Deserialize, Serialize};

use crate::dataset::manifest::Split;
use crate::dataset::pairing::{PairDataset, PerPair};
use crate::train::checkpoint::{self, DeployedEncoder};
use crate::train::data::{TrainData, read_normalization};
use crate::train::diagnose::{Diagnoser, PerSensor, SensorDiagnostics};
use crate::train::encode::{Latents, encode_dataset, load_encoders};
use crate::train::loss::Objective;
use crate::train::trainer::{RunDir, RunInfo, initial_model};
use crate::train::{Backend, read_json, write_json};
use metrics::{ObjectScores, Score, VAL};
use recon::Reconstruction;

/// `format` of `evaluation.json`.
pub const EVAL_FORMAT: &str = "tactx-eval/1";

pub use crate::config::evaluate::EvalConfig;

/// A sample of cosines and its summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cosines {
    /// Mean (None when empty).
    pub mean: Option<f64>,
    /// Standard deviation (None when empty).
    pub std: Option<f64>,
    /// Number of values.
    pub n: usize,
    /// The values, in dataset order.
    pub values: Vec<f32>,
}

impl Cosines {
    fn of(values: Vec<f32>) -> Self {
        let n = values.len();
        let m = metrics::mean(&values);
        let sd = if n > 0 {
            (values.iter().map(|v| (*v as f64 - m).powi(2)).sum::<f64>() / n as f64).sqrt()
        } else {
            f64::NAN
        };
        Self {
            mean: (n > 0).then_some(m),
            std: (n > 0).then_some(sd),
            n,
            values,
        }
    }
}

/// Low-dimensional views of one model's validation latents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Embedding {
    /// Sensor code of each point.
    pub sensor: Vec<u8>,
    /// 2-D t-SNE of the unit-length latents (None with fewer than 8 points).
    pub tsne: Option<Vec<[f32; 2]>>,
    /// First three principal axes of the unit-length latents.
    pub pca: Vec<[f32; 3]>,
}

/// Every metric of one model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelMetrics {
    /// Positive-pair cosine per pair dataset (`D_DE`, `D_EF`, `D_FD`), validation split.
    pub pair_cosine: PerPair<Cosines>,
    /// Linear sensor-identity probe (fitted on train, scored on val, balanced; chance 1/3).
    pub sensor_probe: Option<Score>,
    /// The same probe on the latents' directions alone (unit length): whether sensor
    /// identity survives without the norms.
    pub sensor_probe_direction: Option<Score>,
    /// Transitive D-F cosine through the eFlesh bridge, validation split.
    pub transitive: Cosines,
    /// Object classification, self and cross sensor.
    pub objects: ObjectScores,
    /// Self- and cross-reconstruction (trained models with decoders only).
    pub reconstruction: Option<Reconstruction>,
    /// Views of the validation latents.
    pub embedding: Embedding,
    /// Per-sensor posterior diagnostics on the validation contacts of the run's pair
    /// datasets (KL, active units, |mu|, self-reconstruction against the training mean);
    /// absent in evaluations written before they existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latent: Option<PerSensor<Option<SensorDiagnostics>>>,
    /// Anything that could not be computed, and why.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// `evaluation.json`: one run, trained and untrained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunEvaluation {
    /// [`EVAL_FORMAT`].
    pub format: String,
    /// The run folder.
    pub run: PathBuf,
    /// Its objective variant.
    pub objective: Objective,
    /// The pair datasets it was trained on.
    pub pairs: Vec<PairDataset>,
    /// Its seed.
    pub seed: u64,
    /// SHA-256 of the dataset's preset.
    pub dataset_config_sha256: String,
    /// The evaluation settings.
    pub config: EvalConfig,
    /// The trained encoders.
    pub trained: ModelMetrics,
    /// The same architecture at its initialization.
    pub untrained: ModelMetrics,
    /// Wall time of the evaluation (s).
    pub seconds: f64,
}

/// Where a run's evaluation goes: `RUN/eval/`.
pub fn eval_dir(run: &Path) -> PathBuf {
    run.join("eval")
}

/// Reads an `evaluation.json`.
pub fn read_evaluation(path: &Path) -> Result<RunEvaluation> {
    let e: RunEvaluation = read_json(path)?;
    if e.format != EVAL_FORMAT {
        bail!(
            "{}: format `{}`, expected `{EVAL_FORMAT}`",
            path.display(),
            e.format
        );
    }
    Ok(e)
}

/// The metrics of one set of latents.
pub fn model_metrics(
    l: &Latents,
    cfg: &EvalConfig,
    seed: u64,
    recon: Option<Reconstruction>,
    latent: Option<PerSensor<Option<SensorDiagnostics>>>,
) -> ModelMetrics {
    let mut notes = Vec::new();
    let pair_cosine = PerPair::from_fn(|p| {
        let k = PairDataset::ALL
            .iter()
            .position(|q| *q == p)
            .expect("one of ALL") as u8;
        Cosines::of(metrics::pair_cosines(l, k, VAL))
    });
    let sensor_probe = match metrics::sensor_probe(l, cfg.classifier) {
        Ok(s) => Some(s),
        Err(e) => {
            notes.push(format!("sensor probe: {e}"));
            None
        }
    };
    let unit = metrics::unit_latents(l);
    let sensor_probe_direction = match metrics::sensor_probe(&unit, cfg.classifier) {
        Ok(s) => Some(s),
        Err(e) => {
            notes.push(format!("sensor probe on directions: {e}"));
            None
        }
    };
    let transitive = match metrics::transitive_cosines(l, VAL) {
        Ok(v) => Cosines::of(v),
        Err(e) => {
            notes.push(format!("transitive alignment: {e}"));
            Cosines::of(Vec::new())
        }
    };
    let objects = metrics::object_classification(l, cfg.classifier);
    let val = metrics::contact_rows(l, VAL, None);
    let pick: Vec<usize> = embed::evenly_spaced(val.len(), cfg.tsne.points)
        .into_iter()
        .map(|k| val[k])
        .collect();
    // Embedded by direction (chordal distance between unit vectors, a metric as t-SNE's
    // trees require): sensors whose latents point alike mix even if their norms differ.
    let rows: Vec<&[f32]> = pick.iter().map(|&i| metrics::row(&unit, i)).collect();
    let embedding = Embedding {
        sensor: pick.iter().map(|&i| l.sensor[i]).collect(),
        tsne: embed::tsne_2d(&rows, cfg.tsne, seed),
        pca: embed::pca_3d(&rows),
    };
    ModelMetrics {
        pair_cosine,
        sensor_probe,
        sensor_probe_direction,
        transitive,
        objects,
        reconstruction: recon,
        embedding,
        latent,
        notes,
    }
}

/// Options of [`evaluate_run`].
#[derive(Debug, Clone, Default)]
pub struct EvalOptions {
    /// The dataset, if not the one recorded in `run.json`.
    pub dataset: Option<PathBuf>,
    /// Output folder, if not `RUN/eval`.
    pub out: Option<PathBuf>,
    /// Backend, if not the run's.
    pub backend: Option<Backend>,
}

/// Evaluates the training run in `run`: writes `evaluation.json`, `cosines.png`,
/// `tsne.png`, `reconstruction.png` (models with decoders) and, with the rerun feature,
/// `evaluation.rrd` into the output folder.
pub fn evaluate_run(run: &Path, cfg: &EvalConfig, opts: &EvalOptions) -> Result<RunEvaluation> {
    cfg.validate().context("[evaluate]")?;
    let t0 = Instant::now();
    let dir = RunDir(run.to_path_buf());
    if !dir.run_json().exists() {
        bail!("{}: not a training run (no run.json)", run.display());
    }
    let info: RunInfo = read_json(&dir.run_json())?;
    for kind in SensorKind::ALL {
        if !dir.encoder(kind).exists() {
            bail!(
                "{}: the run has not finished (no {}); finish it with `tactx train --resume`",
                run.display(),
                dir.encoder(kind).display()
            );
        }
    }
    let dataset_dir = opts.dataset.clone().unwrap_or_else(|| info.dataset.clone());
    // Opened once: the encodings, the reconstruction targets and the latent diagnostics (on
    // the run's own pair datasets) read the same mapped shards.
    let data = TrainData::open(
        &dataset_dir,
        &info.train.pairs,
        info.train.model.daimon_resolution,
    )?;
    let dataset = &data.dataset;
    if dataset.manifest.config_sha256 != info.dataset_config_sha256 {
        bail!(
            "{}: was trained on a dataset of other settings than {} (another identity)",
            run.display(),
            dataset_dir.display()
        );
    }
    let device = opts.backend.unwrap_or(info.backend).device()?;
    let encoders = load_encoders(run, &device)?;
    let norm = read_normalization(&dir.normalization())?;
    let config = encoders[0].config.clone();
    let trained = encode_dataset(&encoders, dataset, cfg.batch, true)?;
    let init = initial_model(&info.train, info.seed, &device);
    let untrained_encoders: Vec<DeployedEncoder> = SensorKind::ALL
        .iter()
        .map(|&k| {
            DeployedEncoder::from_parts(
                k,
                config.clone(),
                norm.clone(),
                init.branch(k).encoder.clone(),
                &device,
            )
        })
        .collect();
    let untrained = encode_dataset(&untrained_encoders, dataset, cfg.batch, true)?;

    let (model, _) = checkpoint::load_model(&dir.model(), Some(&config), &device)?;
    let diagnoser = Diagnoser::new(&data, &norm, info.train.diagnostic_frames, cfg.batch);
    let decode = info.train.loss.reconstructs();
    let latent_trained = diagnoser.diagnose(&model, &data, &norm, Split::Val, decode);
    let latent_untrained = diagnoser.diagnose(&init, &data, &norm, Split::Val, false);
    let recon = if decode {
        Some(recon::reconstruct(
            &model,
            &data,
            &trained,
            &norm,
            &cfg.recon_objects,
            &device,
        )?)
    } else {
        None
    };
    let out = opts.out.clone().unwrap_or_else(|| eval_dir(run));
    std::fs::create_dir_all(&out).with_context(|| format!("{}: cannot create", out.display()))?;
    let e = RunEvaluation {
        format: EVAL_FORMAT.into(),
        run: run.to_path_buf(),
        objective: info.train.loss.objective,
        pairs: info.train.pairs.clone(),
        seed: info.seed,
        dataset_config_sha256: info.dataset_config_sha256.clone(),
        config: cfg.clone(),
        trained: model_metrics(&trained, cfg, info.seed, recon, Some(latent_trained)),
        untrained: model_metrics(&untrained, cfg, info.seed, None, Some(latent_untrained)),
        seconds: 0.0,
    };
    draw::run_figures(&e, &out)?;
    #[cfg(feature = "rerun")]
    draw::recording(
        &[
            ("untrained".to_string(), &e.untrained),
            (e.objective.name().to_string(), &e.trained),
        ],
        &out.join("evaluation.rrd"),
    )?;
    let e = RunEvaluation {
        seconds: t0.elapsed().as_secs_f64(),
        ..e
    };
    write_json(&out.join("evaluation.json"), &e)?;
    Ok(e)
}
