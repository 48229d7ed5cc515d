//! `tactx reproduce`: the paper's representation study (Sections 4.1 to 4.3) from one preset:
//! generate the paired dataset, train the objective variants on all three pair datasets and
//! on D_DE + D_EF alone (the transitive test), evaluate every run, and write a report that
//! sets our numbers beside the paper's.
//!
//! Layout of the output folder:
//! - `dataset/`: the paired dataset (`tactx generate`);
//! - `runs/seed-S/<variant>/` and `runs/seed-S/transitive-<variant>/`: training runs, each
//!   with its `eval/evaluation.json`;
//! - `report.json`, `report.md`, `figures/*.png`, `report.rrd`.
//!
//! Every stage is resumable. The dataset keeps its finished shards and writes its manifest
//! last; a run continues from its last checkpoint and is finished once its encoders exist;
//! an evaluation is finished once its `evaluation.json` (written last) exists with the same
//! settings. A rerun skips what is finished and restarts an interrupted stage from its last
//! durable state. The report is rebuilt every time from the evaluations.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use sensor_models::SensorKind;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::assets::AssetPaths;
use crate::dataset::pairing::{PairDataset, PerPair};
use crate::eval::draw::{self, PAIR_LABELS};
use crate::eval::{self, EvalOptions, ModelMetrics, RunEvaluation, plots};
use crate::experiment::Experiment;
use crate::train::diagnose::SensorDiagnostics;
use crate::train::loss::Objective;
use crate::train::trainer::{RunDir, TrainOptions};
use crate::train::{Backend, write_json};

/// `format` of `report.json`.
pub const REPORT_FORMAT: &str = "tactx-report/1";

pub use crate::config::reproduce::ReproduceConfig;

/// Options of [`reproduce`].
#[derive(Debug, Clone)]
pub struct ReproduceOptions {
    /// Asset folder (gripper, indentors, sensors).
    pub assets: AssetPaths,
    /// Training backend.
    pub backend: Backend,
    /// Progress bars and per-stage lines on the terminal.
    pub progress: bool,
    /// Seeds overriding `reproduce.seeds`.
    pub seeds: Option<Vec<u64>>,
}

/// Wall time of one stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTime {
    /// `generate`, `train <run>`, `evaluate <run>` or `report`.
    pub stage: String,
    /// Seconds it took this invocation (0 when skipped).
    pub seconds: f64,
    /// Whether this invocation found it already finished.
    pub skipped: bool,
    /// Seconds it took when it last ran, in this or an earlier invocation (`stages.json`).
    pub last_run_seconds: Option<f64>,
}

/// The stages of one invocation, with the wall time of each stage's last run kept in
/// `OUT/stages.json` (rewritten after every stage, so an interruption keeps what ran).
struct Stages {
    path: PathBuf,
    last: BTreeMap<String, f64>,
    list: Vec<StageTime>,
}

impl Stages {
    fn open(out: &Path) -> Self {
        let path = out.join("stages.json");
        let last = crate::train::read_json(&path).unwrap_or_default();
        Self {
            path,
            last,
            list: Vec::new(),
        }
    }

    fn record(&mut self, stage: String, seconds: f64, skipped: bool) -> Result<()> {
        if !skipped {
            self.last.insert(stage.clone(), seconds);
            write_json(&self.path, &self.last)?;
        }
        self.list.push(StageTime {
            last_run_seconds: self.last.get(&stage).copied(),
            stage,
            seconds,
            skipped,
        });
        Ok(())
    }
}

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
}

fn headline(seed: u64, full: &ModelMetrics, transitive: Option<&ModelMetrics>) -> Headline {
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
    }
}

/// One number per sensor (D, E, F) from a model's latent diagnostics.
fn per_sensor(m: &ModelMetrics, f: impl Fn(&SensorDiagnostics) -> Option<f64>) -> [Option<f64>; 3] {
    SensorKind::ALL.map(|k| m.latent.as_ref().and_then(|l| l[k].as_ref()).and_then(&f))
}

/// Headline numbers over seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
}

fn summary(h: &[Headline]) -> Summary {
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
    }
}

/// The numbers the paper states (Section 4; the rest are only in its figures).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperValues {
    /// Sensor probe accuracy.
    pub sensor_probe: Option<f64>,
    /// Transitive D-F cosine.
    pub transitive: Option<f64>,
    /// Object classification, self.
    pub object_self: Option<f64>,
    /// Object classification, cross.
    pub object_cross: Option<f64>,
}

/// What the paper's text reports for an objective variant.
pub fn paper_values(o: Objective) -> PaperValues {
    let none = PaperValues {
        sensor_probe: None,
        transitive: None,
        object_self: None,
        object_cross: None,
    };
    match o {
        Objective::Tactx => PaperValues {
            sensor_probe: Some(0.475),
            transitive: Some(0.928),
            object_self: Some(0.608),
            object_cross: Some(0.562),
        },
        Objective::ReconOnly => PaperValues {
            sensor_probe: Some(0.675),
            transitive: Some(0.626),
            ..none
        },
        Objective::L2Align => PaperValues {
            transitive: Some(0.679),
            ..none
        },
        Objective::ContrastiveOnly => none,
    }
}

/// One objective variant's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariantReport {
    /// The variant.
    pub objective: Objective,
    /// Its numbers at each seed.
    pub seeds: Vec<Headline>,
    /// Over seeds.
    pub summary: Summary,
    /// What the paper reports.
    pub paper: PaperValues,
    /// Its run folders.
    pub runs: Vec<PathBuf>,
}

/// Whether one of the paper's orderings holds on our data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// The paper's claim.
    pub claim: String,
    /// The paper's numbers behind it.
    pub paper: String,
    /// Holds, does not hold, or cannot be judged (a variant or number is missing).
    pub holds: Option<bool>,
    /// Our numbers.
    pub ours: String,
}

/// `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// [`REPORT_FORMAT`].
    pub format: String,
    /// The preset.
    pub preset: PathBuf,
    /// SHA-256 of its text.
    pub preset_sha256: String,
    /// SHA-256 of the preset the dataset was generated from.
    pub dataset_config_sha256: String,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// The untrained encoders (each seed's initialization), as a baseline.
    pub untrained: Summary,
    /// Untrained numbers per seed.
    pub untrained_seeds: Vec<Headline>,
    /// Each objective variant.
    pub variants: Vec<VariantReport>,
    /// The paper's orderings, checked.
    pub checks: Vec<Check>,
    /// Stage wall times: this invocation's, and each stage's last run.
    pub stages: Vec<StageTime>,
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn run_dir(out: &Path, seed: u64, o: Objective, transitive: bool) -> PathBuf {
    let name = if transitive {
        format!("transitive-{}", o.name())
    } else {
        o.name().to_string()
    };
    out.join("runs").join(format!("seed-{seed}")).join(name)
}

fn finished_training(run: &Path) -> bool {
    let dir = RunDir(run.to_path_buf());
    dir.model().exists()
        && sensor_models::SensorKind::ALL
            .iter()
            .all(|k| dir.encoder(*k).exists())
}

/// The seeds a config asks for.
pub fn seeds_of(exp: &Experiment) -> Vec<u64> {
    let r = exp.reproduce.clone().unwrap_or_default();
    if !r.seeds.is_empty() {
        return r.seeds;
    }
    vec![exp.train.as_ref().and_then(|t| t.seed).unwrap_or(exp.seed)]
}

/// Runs every stage into `out` (see the module documentation) and returns the report.
pub fn reproduce(preset: &Path, out: &Path, opts: &ReproduceOptions) -> Result<Report> {
    let exp = Experiment::load(preset)?;
    let text =
        std::fs::read(preset).with_context(|| format!("{}: cannot read", preset.display()))?;
    let Some(train_cfg) = exp.train.clone() else {
        bail!("{}: section [train] is missing", preset.display());
    };
    if exp.dataset.is_none() {
        bail!("{}: section [dataset] is missing", preset.display());
    }
    let rcfg = exp.reproduce.clone().unwrap_or_default();
    if rcfg.variants.is_empty() {
        bail!(
            "{}: field `reproduce.variants`: expected at least one objective variant",
            preset.display()
        );
    }
    let ecfg = exp.evaluate.clone().unwrap_or_default();
    let seeds = opts.seeds.clone().unwrap_or_else(|| seeds_of(&exp));
    if seeds.is_empty() {
        bail!("no training seed given");
    }
    let say = |s: String| {
        if opts.progress {
            println!("{s}");
        }
    };
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let mut stages = Stages::open(out);

    // 1. The dataset.
    let data_dir = out.join("dataset");
    let t = Instant::now();
    if data_dir.join("manifest.json").exists() {
        let ds = crate::dataset::manifest::Dataset::open(&data_dir)?;
        if ds.manifest.config_sha256 != sha256_hex(&text) {
            bail!(
                "{}: holds a dataset of another preset than {}; choose another --out",
                data_dir.display(),
                preset.display()
            );
        }
        stages.record("generate".into(), 0.0, true)?;
        say(format!("generate: {} already finished", data_dir.display()));
    } else {
        let sim = sim::Simulator::load(&opts.assets.gripper(), &opts.assets.indentors())?;
        let sensors = crate::sensors::SensorSet::load(&opts.assets.sensors())?;
        let bar = if opts.progress {
            indicatif::ProgressBar::new(0).with_style(indicatif::ProgressStyle::with_template(
                "{spinner} generate {pos}/{len} [{elapsed_precise}] {wide_bar} eta {eta}",
            )?)
        } else {
            indicatif::ProgressBar::hidden()
        };
        let text_str = String::from_utf8(text.clone())
            .with_context(|| format!("{}: not UTF-8", preset.display()))?;
        let m =
            crate::dataset::generate::generate(&sim, &sensors, &exp, &text_str, &data_dir, &bar)?;
        bar.finish_and_clear();
        if opts.progress {
            print!("{}", crate::dataset::generate::summary(&m));
        }
        stages.record("generate".into(), t.elapsed().as_secs_f64(), false)?;
        say(format!("generate: {:.1} s", t.elapsed().as_secs_f64()));
    }

    // 2. Training runs, then 3. their evaluations.
    let mut jobs: Vec<(u64, Objective, bool)> = Vec::new();
    for &seed in &seeds {
        for &o in &rcfg.variants {
            jobs.push((seed, o, false));
        }
        for &o in &rcfg.transitive_variants {
            jobs.push((seed, o, true));
        }
    }
    for &(seed, o, transitive) in &jobs {
        let run = run_dir(out, seed, o, transitive);
        let label = run.strip_prefix(out).unwrap_or(&run).display().to_string();
        let t = Instant::now();
        if finished_training(&run) {
            stages.record(format!("train {label}"), 0.0, true)?;
            say(format!("train {label}: already finished"));
        } else {
            let mut cfg = train_cfg.clone();
            cfg.loss.objective = o;
            cfg.pairs = if transitive {
                vec![PairDataset::De, PairDataset::Ef]
            } else {
                PairDataset::ALL.to_vec()
            };
            cfg.validate()?;
            // An evaluation of an earlier state of this run no longer holds.
            let stale = eval::eval_dir(&run).join("evaluation.json");
            if stale.exists() {
                std::fs::remove_file(&stale)
                    .with_context(|| format!("{}: cannot remove", stale.display()))?;
            }
            say(format!("train {label}"));
            let s = crate::train::trainer::train(
                &cfg,
                seed,
                &data_dir,
                &run,
                &TrainOptions {
                    resume: true,
                    stop_after: None,
                    backend: opts.backend,
                    progress: opts.progress,
                },
            )?;
            if !s.finished {
                bail!("{}: training stopped before its last epoch", run.display());
            }
            stages.record(format!("train {label}"), t.elapsed().as_secs_f64(), false)?;
            say(format!("train {label}: {:.1} s", t.elapsed().as_secs_f64()));
        }
    }
    let mut evals: BTreeMap<(u64, Objective, bool), RunEvaluation> = BTreeMap::new();
    for &(seed, o, transitive) in &jobs {
        let run = run_dir(out, seed, o, transitive);
        let label = run.strip_prefix(out).unwrap_or(&run).display().to_string();
        let path = eval::eval_dir(&run).join("evaluation.json");
        let t = Instant::now();
        let done = path
            .exists()
            .then(|| eval::read_evaluation(&path).ok())
            .flatten()
            .filter(|e| e.config == ecfg);
        let e = match done {
            Some(e) => {
                stages.record(format!("evaluate {label}"), 0.0, true)?;
                say(format!("evaluate {label}: already finished"));
                e
            }
            None => {
                let e = eval::evaluate_run(
                    &run,
                    &ecfg,
                    &EvalOptions {
                        dataset: Some(data_dir.clone()),
                        out: None,
                        backend: Some(opts.backend),
                    },
                )?;
                stages.record(
                    format!("evaluate {label}"),
                    t.elapsed().as_secs_f64(),
                    false,
                )?;
                say(format!(
                    "evaluate {label}: {:.1} s",
                    t.elapsed().as_secs_f64()
                ));
                e
            }
        };
        evals.insert((seed, o, transitive), e);
    }

    // 4. The report.
    let t = Instant::now();
    let dataset_sha = evals
        .values()
        .next()
        .map(|e| e.dataset_config_sha256.clone())
        .unwrap_or_default();
    let mut report = build_report(preset, &text, &dataset_sha, &seeds, &rcfg, &evals, out);
    write_figures(&report, &rcfg, &seeds, &evals, out)?;
    stages.record("report".into(), t.elapsed().as_secs_f64(), false)?;
    report.stages = stages.list;
    write_json(&out.join("report.json"), &report)?;
    crate::dataset::atomic::write(&out.join("report.md"), markdown(&report).as_bytes())
        .with_context(|| format!("{}: cannot write", out.join("report.md").display()))?;
    Ok(report)
}

type Evals = BTreeMap<(u64, Objective, bool), RunEvaluation>;

fn build_report(
    preset: &Path,
    text: &[u8],
    dataset_sha: &str,
    seeds: &[u64],
    rcfg: &ReproduceConfig,
    evals: &Evals,
    out: &Path,
) -> Report {
    let variants: Vec<VariantReport> = rcfg
        .variants
        .iter()
        .map(|&o| {
            let seeds_h: Vec<Headline> = seeds
                .iter()
                .map(|&s| {
                    headline(
                        s,
                        &evals[&(s, o, false)].trained,
                        evals.get(&(s, o, true)).map(|e| &e.trained),
                    )
                })
                .collect();
            VariantReport {
                objective: o,
                summary: summary(&seeds_h),
                seeds: seeds_h,
                paper: paper_values(o),
                runs: seeds
                    .iter()
                    .flat_map(|&s| {
                        [false, true]
                            .into_iter()
                            .filter(move |t| evals.contains_key(&(s, o, *t)))
                            .map(move |t| run_dir(out, s, o, t))
                    })
                    .collect(),
            }
        })
        .collect();
    let first = rcfg.variants[0];
    let untrained_seeds: Vec<Headline> = seeds
        .iter()
        .map(|&s| {
            headline(
                s,
                &evals[&(s, first, false)].untrained,
                rcfg.transitive_variants
                    .first()
                    .and_then(|t| evals.get(&(s, *t, true)))
                    .map(|e| &e.untrained),
            )
        })
        .collect();
    let checks = checks(&variants);
    Report {
        format: REPORT_FORMAT.into(),
        preset: preset.to_path_buf(),
        preset_sha256: sha256_hex(text),
        dataset_config_sha256: dataset_sha.to_string(),
        seeds: seeds.to_vec(),
        untrained: summary(&untrained_seeds),
        untrained_seeds,
        variants,
        checks,
        stages: Vec::new(),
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

/// The paper's orderings on the seed means.
pub fn checks(variants: &[VariantReport]) -> Vec<Check> {
    let get = |o: Objective, f: &dyn Fn(&Summary) -> Stat| -> Option<f64> {
        variants
            .iter()
            .find(|v| v.objective == o)
            .and_then(|v| f(&v.summary).mean)
    };
    use Objective::*;
    let mut out = Vec::new();

    let probe = |o| get(o, &|s| s.sensor_probe);
    let (t, r, l) = (probe(Tactx), probe(ReconOnly), probe(L2Align));
    let dist = |x: f64| (x - 1.0 / 3.0).abs();
    out.push(Check {
        claim: "sensor probe: TactX closest to chance (33.3%) among the reconstruction-based \
                variants (TactX, reconstruction-only, L2-alignment)"
            .into(),
        paper: "reconstruction-only 67.5% -> TactX 47.5%".into(),
        holds: match (t, r, l) {
            (Some(t), Some(r), Some(l)) => Some(dist(t) < dist(r) && dist(t) < dist(l)),
            _ => None,
        },
        ours: format!(
            "TactX {}, reconstruction-only {}, L2-alignment {}",
            pct(t),
            pct(r),
            pct(l)
        ),
    });

    let tr = |o| get(o, &|s| s.transitive);
    let (t, l, r) = (tr(Tactx), tr(L2Align), tr(ReconOnly));
    out.push(Check {
        claim: "transitive D-F cosine: TactX > L2-alignment > reconstruction-only".into(),
        paper: "0.928 > 0.679 > 0.626".into(),
        holds: match (t, l, r) {
            (Some(t), Some(l), Some(r)) => Some(t > l && l > r),
            _ => None,
        },
        ours: format!(
            "TactX {}, L2-alignment {}, reconstruction-only {}",
            fmt(t),
            fmt(l),
            fmt(r)
        ),
    });

    for (name, f, paper) in [
        (
            "self",
            (&|s: &Summary| s.object_self) as &dyn Fn(&Summary) -> Stat,
            "60.8%",
        ),
        ("cross", &|s: &Summary| s.object_cross, "56.2%"),
    ] {
        let vals: Vec<(Objective, Option<f64>)> = variants
            .iter()
            .map(|v| (v.objective, f(&v.summary).mean))
            .collect();
        let t = get(Tactx, f);
        let holds = if vals.len() == 4 && vals.iter().all(|(_, v)| v.is_some()) {
            t.map(|t| {
                vals.iter()
                    .filter(|(o, _)| *o != Tactx)
                    .all(|(_, v)| t > v.expect("checked"))
            })
        } else {
            None
        };
        out.push(Check {
            claim: format!("object classification ({name}): TactX highest of the four variants"),
            paper: format!("TactX {paper}, the highest"),
            holds,
            ours: vals
                .iter()
                .map(|(o, v)| format!("{} {}", o.name(), pct(*v)))
                .collect::<Vec<_>>()
                .join(", "),
        });
    }

    let pc = |o| get(o, &|s| s.pair_cosine_mean);
    let obj = |o| {
        let s = get(o, &|s| s.object_self)?;
        let c = get(o, &|s| s.object_cross)?;
        Some((s + c) / 2.0)
    };
    let (c_pc, r_pc, c_obj, t_obj) = (
        pc(ContrastiveOnly),
        pc(ReconOnly),
        obj(ContrastiveOnly),
        obj(Tactx),
    );
    out.push(Check {
        claim: "contrastive-only: high positive-pair similarity (above reconstruction-only) but \
                weaker content (object accuracy, self and cross averaged, below TactX)"
            .into(),
        paper: "stated qualitatively (Section 4.1)".into(),
        holds: match (c_pc, r_pc, c_obj, t_obj) {
            (Some(a), Some(b), Some(c), Some(d)) => Some(a > b && c < d),
            _ => None,
        },
        ours: format!(
            "pair cosine: contrastive-only {}, reconstruction-only {}; object accuracy: \
             contrastive-only {}, TactX {}",
            fmt(c_pc),
            fmt(r_pc),
            pct(c_obj),
            pct(t_obj)
        ),
    });
    out
}

fn mean_spread(s: &Stat) -> (f64, Option<f64>) {
    (s.mean.unwrap_or(f64::NAN), s.std.filter(|_| s.n > 1))
}

fn write_figures(
    report: &Report,
    rcfg: &ReproduceConfig,
    seeds: &[u64],
    evals: &Evals,
    out: &Path,
) -> Result<()> {
    let fig = out.join("figures");
    std::fs::create_dir_all(&fig).with_context(|| format!("{}: cannot create", fig.display()))?;
    let names: Vec<String> = report
        .variants
        .iter()
        .map(|v| v.objective.name().to_string())
        .collect();
    let groups: Vec<String> = PAIR_LABELS.map(String::from).to_vec();
    let bars: Vec<Vec<(f64, Option<f64>)>> = PairDataset::ALL
        .iter()
        .map(|p| {
            report
                .variants
                .iter()
                .map(|v| mean_spread(&v.summary.pair_cosine[*p]))
                .collect()
        })
        .collect();
    plots::grouped_bars(
        &fig.join("alignment.png"),
        "Positive-pair cosine (validation)",
        "cosine similarity",
        &groups,
        &names,
        &bars,
        (-0.2, 1.05),
        false,
        None,
    )?;
    let s0 = seeds[0];
    let with_untrained: Vec<String> = std::iter::once("untrained".to_string())
        .chain(names.iter().cloned())
        .collect();
    let first = &evals[&(s0, rcfg.variants[0], false)];
    let samples: Vec<Vec<Vec<f32>>> = PairDataset::ALL
        .iter()
        .map(|p| {
            std::iter::once(first.untrained.pair_cosine[*p].values.clone())
                .chain(rcfg.variants.iter().map(|o| {
                    evals[&(s0, *o, false)].trained.pair_cosine[*p]
                        .values
                        .clone()
                }))
                .collect()
        })
        .collect();
    plots::distributions(
        &fig.join("cosine-distributions.png"),
        &format!("Positive-pair cosine distributions (validation, seed {s0})"),
        "cosine similarity",
        &groups,
        &with_untrained,
        &samples,
        (-1.0, 1.0),
        40,
    )?;
    if !rcfg.transitive_variants.is_empty() {
        let tnames: Vec<String> = rcfg
            .transitive_variants
            .iter()
            .map(|o| o.name().to_string())
            .collect();
        let tsamples = vec![
            rcfg.transitive_variants
                .iter()
                .map(|o| evals[&(s0, *o, true)].trained.transitive.values.clone())
                .collect(),
        ];
        plots::distributions(
            &fig.join("transitive.png"),
            &format!("Transitive D-F cosine through eFlesh (trained on D-E + E-F, seed {s0})"),
            "cosine similarity",
            &["D-F via E".to_string()],
            &tnames,
            &tsamples,
            (-1.0, 1.0),
            40,
        )?;
    }
    let probe: Vec<(f64, Option<f64>)> =
        std::iter::once(mean_spread(&report.untrained.sensor_probe))
            .chain(
                report
                    .variants
                    .iter()
                    .map(|v| mean_spread(&v.summary.sensor_probe)),
            )
            .collect();
    plots::grouped_bars(
        &fig.join("sensor-probe.png"),
        "Linear sensor-identity probe on frozen latents (lower is more invariant)",
        "accuracy",
        &["sensor probe".to_string()],
        &with_untrained,
        &[probe],
        (0.0, 1.05),
        true,
        Some((1.0 / 3.0, "chance")),
    )?;
    let chance = report
        .variants
        .iter()
        .flat_map(|v| v.seeds.iter().filter_map(|h| h.object_chance))
        .next();
    let objects: Vec<Vec<(f64, Option<f64>)>> = [
        (&|s: &Summary| s.object_self) as &dyn Fn(&Summary) -> Stat,
        &|s: &Summary| s.object_cross,
    ]
    .iter()
    .map(|f| {
        report
            .variants
            .iter()
            .map(|v| mean_spread(&f(&v.summary)))
            .collect()
    })
    .collect();
    plots::grouped_bars(
        &fig.join("objects.png"),
        "Object classification on frozen latents (unseen trajectories)",
        "accuracy",
        &["self".to_string(), "cross".to_string()],
        &names,
        &objects,
        (0.0, 1.05),
        true,
        chance.map(|c| (c, "chance")),
    )?;
    let models: Vec<(String, &ModelMetrics)> =
        std::iter::once(("untrained".to_string(), &first.untrained))
            .chain(
                rcfg.variants
                    .iter()
                    .map(|o| (o.name().to_string(), &evals[&(s0, *o, false)].trained)),
            )
            .collect();
    let refs: Vec<(&str, &ModelMetrics)> = models.iter().map(|(n, m)| (n.as_str(), *m)).collect();
    draw::tsne_figure(
        &fig.join("tsne.png"),
        &format!("t-SNE of validation latents by sensor, before and after training (seed {s0})"),
        &refs,
    )?;
    for o in &rcfg.variants {
        if let Some(r) = &evals[&(s0, *o, false)].trained.reconstruction {
            draw::recon_grid(
                &fig.join(format!("reconstruction-{}.png", o.name())),
                &format!("Self- and cross-reconstruction, {} (seed {s0})", o.name()),
                r,
            )?;
        }
    }
    #[cfg(feature = "rerun")]
    draw::recording(&models, &out.join("report.rrd"))?;
    Ok(())
}

/// Does the latent carry the contact: per-sensor KL, active units and self-reconstruction of
/// the posterior mean against the training-mean predictor, validation.
fn latent_section(s: &mut String, r: &Report) {
    use std::fmt::Write as _;
    if r.variants
        .iter()
        .all(|v| v.summary.latent_kl.iter().all(|k| k.n == 0))
    {
        return;
    }
    let _ = writeln!(
        s,
        "\n## Does the latent carry the contact? (validation, per sensor D / E / F)\n\n\
         | variant | KL (nats, summed over the latent) | active units | self-recon of g(mu) | \
         training-mean predictor |\n|---|---|---|---|---|"
    );
    let three = |st: &[Stat; 3]| {
        st.iter()
            .map(|x| cell(x, false))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let units = |st: &[Stat; 3]| {
        st.iter()
            .map(|x| x.mean.map_or("—".to_string(), |m| format!("{m:.1}")))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    for v in &r.variants {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            v.objective.name(),
            three(&v.summary.latent_kl),
            units(&v.summary.active_units),
            three(&v.summary.latent_recon_self),
            three(&v.summary.latent_recon_mean)
        );
    }
    let _ = writeln!(
        s,
        "\nA KL of a few tenths of a nat, no active unit (Burda et al.'s criterion: the \
         posterior mean's variance over the data above 0.01) and a reconstruction no better \
         than the per-element training mean mean the posterior has collapsed: the decoders \
         see prior noise and output the mean."
    );
}

fn cell(s: &Stat, percent: bool) -> String {
    let k = if percent { 100.0 } else { 1.0 };
    match (s.mean, s.std) {
        (Some(m), Some(sd)) if s.n > 1 => {
            if percent {
                format!("{:.1} ± {:.1}%", m * k, sd * k)
            } else {
                format!("{m:.3} ± {sd:.3}")
            }
        }
        (Some(m), _) => {
            if percent {
                format!("{:.1}%", m * k)
            } else {
                format!("{m:.3}")
            }
        }
        _ => "n/a".into(),
    }
}

fn paper_cell(v: Option<f64>, percent: bool) -> String {
    match v {
        Some(x) if percent => format!("{:.1}%", x * 100.0),
        Some(x) => format!("{x:.3}"),
        None => "—".into(),
    }
}

/// `report.md`: the paper's comparisons as tables, our value beside the paper's.
pub fn markdown(r: &Report) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let seeds = r
        .seeds
        .iter()
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    let _ = writeln!(s, "# TactX representation study (Sections 4.1 to 4.3)\n");
    let _ = writeln!(
        s,
        "Preset `{}` (SHA-256 `{}`), seeds {seeds}. Every number is computed on frozen \
         posterior means of contact-gated validation frames (unseen trajectories); classifiers \
         are fitted on the training split. With several seeds: mean ± standard deviation. \
         \"—\": the paper gives the number only in a figure.\n",
        r.preset.display(),
        &r.preset_sha256[..r.preset_sha256.len().min(12)]
    );
    let _ = writeln!(s, "## Orderings the paper reports\n");
    for c in &r.checks {
        let mark = match c.holds {
            Some(true) => "holds",
            Some(false) => "does NOT hold",
            None => "not judged (missing variant or number)",
        };
        let _ = writeln!(
            s,
            "- **{}** — {mark}. Paper: {}. Ours: {}.",
            c.claim, c.paper, c.ours
        );
    }
    let _ = writeln!(s, "\n## 4.1 Positive-pair alignment (mean cosine)\n");
    let _ = writeln!(
        s,
        "| variant | D-E | E-F | F-D | mean |\n|---|---|---|---|---|"
    );
    let row = |name: &str, sm: &Summary| {
        format!(
            "| {name} | {} | {} | {} | {} |",
            cell(&sm.pair_cosine.de, false),
            cell(&sm.pair_cosine.ef, false),
            cell(&sm.pair_cosine.fd, false),
            cell(&sm.pair_cosine_mean, false)
        )
    };
    let _ = writeln!(s, "{}", row("untrained", &r.untrained));
    for v in &r.variants {
        let _ = writeln!(s, "{}", row(v.objective.name(), &v.summary));
    }
    let _ = writeln!(
        s,
        "\n![alignment](figures/alignment.png)\n![distributions](figures/cosine-distributions.png)\n"
    );
    let _ = writeln!(s, "## 4.1 Sensor-identity probe (chance 33.3%)\n");
    let _ = writeln!(
        s,
        "| variant | ours | paper | ours, on directions only |\n|---|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| untrained | {} | — | {} |",
        cell(&r.untrained.sensor_probe, true),
        cell(&r.untrained.sensor_probe_direction, true)
    );
    for v in &r.variants {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            v.objective.name(),
            cell(&v.summary.sensor_probe, true),
            paper_cell(v.paper.sensor_probe, true),
            cell(&v.summary.sensor_probe_direction, true)
        );
    }
    let _ = writeln!(
        s,
        "\nThe probe is fitted on the posterior means as they are, as the paper describes; \
         the last column fits it on the means scaled to unit length, the geometry the \
         alignment term acts on: it tells whether the sensors are told apart by the \
         latents' norms or by their directions."
    );
    let _ = writeln!(
        s,
        "\n![probe](figures/sensor-probe.png)\n![t-SNE](figures/tsne.png)\n"
    );
    let _ = writeln!(
        s,
        "## 4.2 Transitive D-F alignment (trained on D-E + E-F only)\n"
    );
    let _ = writeln!(s, "| variant | ours | paper |\n|---|---|---|");
    let _ = writeln!(
        s,
        "| untrained | {} | — |",
        cell(&r.untrained.transitive, false)
    );
    for v in &r.variants {
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            v.objective.name(),
            cell(&v.summary.transitive, false),
            paper_cell(v.paper.transitive, false)
        );
    }
    let _ = writeln!(s, "\n![transitive](figures/transitive.png)\n");
    let _ = writeln!(s, "## 4.3 Object classification on frozen latents\n");
    let _ = writeln!(
        s,
        "| variant | self (ours) | self (paper) | cross (ours) | cross (paper) |\n|---|---|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| untrained | {} | — | {} | — |",
        cell(&r.untrained.object_self, true),
        cell(&r.untrained.object_cross, true)
    );
    for v in &r.variants {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            v.objective.name(),
            cell(&v.summary.object_self, true),
            paper_cell(v.paper.object_self, true),
            cell(&v.summary.object_cross, true),
            paper_cell(v.paper.object_cross, true)
        );
    }
    if let Some(c) = r
        .variants
        .iter()
        .flat_map(|v| v.seeds.iter().filter_map(|h| h.object_chance))
        .next()
    {
        let _ = writeln!(
            s,
            "\nChance: {:.1}% (one over the objects fitted).",
            c * 100.0
        );
    }
    let _ = writeln!(s, "\n![objects](figures/objects.png)\n");
    let _ = writeln!(
        s,
        "## 4.3 Reconstruction (L1, normalized units; cross: decoded from the nearest latent \
         of another sensor)\n"
    );
    let _ = writeln!(
        s,
        "| variant | self | cross | training-mean predictor |\n|---|---|---|---|"
    );
    for v in &r.variants {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            v.objective.name(),
            cell(&v.summary.recon_self, false),
            cell(&v.summary.recon_cross, false),
            cell(&v.summary.recon_mean_predictor, false)
        );
    }
    let _ = writeln!(
        s,
        "\nThe last column is the error of a decoder that always outputs the training mean, on \
         the same targets: a reconstruction below it has learned contact structure."
    );
    for v in &r.variants {
        if v.summary.recon_self.n > 0 {
            let _ = writeln!(
                s,
                "\n![reconstruction {0}](figures/reconstruction-{0}.png)",
                v.objective.name()
            );
        }
    }
    latent_section(&mut s, r);
    if !r.stages.is_empty() {
        let _ = writeln!(
            s,
            "\n## Stages\n\n| stage | wall time when it ran | this invocation |\n|---|---|---|"
        );
        for st in &r.stages {
            let last = st
                .last_run_seconds
                .map_or("not recorded".to_string(), |t| format!("{t:.1} s"));
            let now = if st.skipped {
                "already finished"
            } else {
                "ran"
            };
            let _ = writeln!(s, "| {} | {last} | {now} |", st.stage);
        }
    }
    s
}
