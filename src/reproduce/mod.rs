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
//! settings. A run whose weights are gone but whose `run.json` and evaluation are kept (the
//! small files `scripts/keep-results` copies) counts as finished too, so a study carried to
//! another machine continues with its remaining seeds. A rerun skips what is finished and restarts an interrupted stage from its last
//! durable state. The report is rebuilt every time from the evaluations.

mod figures;
mod paper;
mod report;
mod scaling;
mod stats;

pub use crate::config::reproduce::ReproduceConfig;
pub use paper::{Check, PaperValues, checks, paper_values};
pub use report::{REPORT_FORMAT, Report, VariantReport, markdown};
pub use stats::{Headline, Stat, Summary, fmt, pct};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use dataset::writer::sha256_hex;
use serde::{Deserialize, Serialize};

use crate::assets::AssetPaths;
use crate::dataset::pairing::PairDataset;
use crate::eval::{self, EvalOptions, RunEvaluation};
use crate::experiment::Experiment;
use crate::train::loss::Objective;
use crate::train::trainer::{RunDir, TrainOptions};
use crate::train::{Backend, write_json};

use figures::write_figures;
use stats::*;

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
    /// Leave out the policy stage even when the preset has `[policy.study]`.
    pub skip_policy: bool,
    /// Training runs (each with its evaluation), and then policy trainings and deployments,
    /// at a time, each on its share of the cores (`crate::parallel`); 1 runs them one after
    /// the other. The results are the same either way.
    pub jobs: usize,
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
/// Shared by the runs that train at the same time (`--jobs`), so it records through `&self`.
struct Stages {
    path: PathBuf,
    inner: std::sync::Mutex<StagesInner>,
}

struct StagesInner {
    last: BTreeMap<String, f64>,
    list: Vec<StageTime>,
}

impl Stages {
    fn open(out: &Path) -> Self {
        let path = out.join("stages.json");
        let last = crate::train::read_json(&path).unwrap_or_default();
        Self {
            path,
            inner: std::sync::Mutex::new(StagesInner {
                last,
                list: Vec::new(),
            }),
        }
    }

    fn record(&self, stage: String, seconds: f64, skipped: bool) -> Result<()> {
        let mut s = self.inner.lock().expect("no stage recording panicked");
        if !skipped {
            s.last.insert(stage.clone(), seconds);
            write_json(&self.path, &s.last)?;
        }
        let last_run_seconds = s.last.get(&stage).copied();
        s.list.push(StageTime {
            last_run_seconds,
            stage,
            seconds,
            skipped,
        });
        Ok(())
    }

    /// This invocation's stages, in the order they finished.
    fn into_list(self) -> Vec<StageTime> {
        self.inner
            .into_inner()
            .expect("no stage recording panicked")
            .list
    }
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
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let stages = Stages::open(out);

    // 1. The dataset.
    let data_dir = out.join("dataset");
    let ctx = Stage {
        out,
        data_dir: &data_dir,
        opts,
        ecfg: &ecfg,
    };
    let t = Instant::now();
    let text_str = String::from_utf8(text.clone())
        .with_context(|| format!("{}: not UTF-8", preset.display()))?;
    let Some(dataset) = exp.dataset.as_ref() else {
        bail!("{}: section [dataset] is missing", preset.display());
    };
    let spec = crate::dataset::generate::Generation {
        grasping: exp.grasping(),
        dataset,
        preset_text: &text_str,
        assets: &opts.assets,
    };
    if data_dir.join("manifest.json").exists() {
        let ds = crate::dataset::manifest::Dataset::open(&data_dir)?;
        if ds.manifest.settings.is_empty() {
            bail!(
                "{}: {}",
                data_dir.display(),
                crate::dataset::manifest::LEGACY_IDENTITY
            );
        }
        if ds.manifest.config_sha256 != spec.origin()?.sha256() {
            bail!(
                "{}: holds a dataset of other settings than {} (its preset, the defaults or \
                 the asset files differ); choose another --out",
                data_dir.display(),
                preset.display()
            );
        }
        stages.record("generate".into(), 0.0, true)?;
        ctx.say(format!("generate: {} already finished", data_dir.display()));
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
        let m = crate::dataset::generate::generate(&sim, &sensors, &spec, &data_dir, &bar)?;
        bar.finish_and_clear();
        if opts.progress {
            print!("{}", crate::dataset::generate::summary(&m));
        }
        stages.record("generate".into(), t.elapsed().as_secs_f64(), false)?;
        ctx.say(format!("generate: {:.1} s", t.elapsed().as_secs_f64()));
    }

    // 2. Training runs, each evaluated (3.) as soon as it is trained, so that a study
    // stopped part-way holds finished, evaluated runs (what `scripts/keep-results` keeps).
    let mut jobs: Vec<Job> = Vec::new();
    for &seed in &seeds {
        for &o in &rcfg.variants {
            jobs.push((seed, o, false));
        }
        for &o in &rcfg.transitive_variants {
            jobs.push((seed, o, true));
        }
    }
    let job = |&(seed, o, transitive): &Job| {
        let mut cfg = train_cfg.clone();
        cfg.loss.objective = o;
        cfg.pairs = if transitive {
            vec![PairDataset::De, PairDataset::Ef]
        } else {
            PairDataset::ALL.to_vec()
        };
        let dir = run_dir(out, seed, o, transitive);
        ctx.train(&stages, &dir, &cfg, seed)?;
        ctx.evaluate(&stages, &dir)
    };
    // `--jobs N`: N runs at a time, each on its share of the cores (crate::parallel).
    let results = crate::parallel::map(&jobs, opts.jobs, job)?;
    let evals: Evals = jobs.iter().copied().zip(results).collect();

    // The scaling curves, at the first seed.
    let scaling = match &rcfg.scaling {
        Some(sc) => Some(scaling::run(&ctx, &stages, sc, train_cfg, seeds[0])?),
        None => None,
    };

    // 5. The policy study, with the TactX encoders of the first seed.
    let policy = match exp.policy.as_ref().and_then(|p| p.study.as_ref()) {
        Some(_) if !opts.skip_policy => {
            if !rcfg.variants.contains(&Objective::Tactx) {
                bail!(
                    "{}: [policy.study] deploys TactX encoders: `reproduce.variants` must \
                     include \"tactx\"",
                    preset.display()
                );
            }
            let text_str = String::from_utf8(text.clone())
                .with_context(|| format!("{}: not UTF-8", preset.display()))?;
            let tactx = run_dir(out, seeds[0], Objective::Tactx, false);
            let sopts = crate::imitation::study::StudyOptions {
                assets: opts.assets.clone(),
                backend: opts.backend,
                progress: opts.progress,
                jobs: opts.jobs,
            };
            let record = |s: String, t: f64, k: bool| {
                if !k {
                    ctx.say(format!("{s}: {t:.1} s"));
                }
                stages.record(s, t, k)
            };
            Some(crate::imitation::study::run_study(
                &exp, &text_str, out, &tactx, &sopts, &record,
            )?)
        }
        _ => None,
    };

    // 4. The report.
    let t = Instant::now();
    let dataset_sha = evals
        .values()
        .next()
        .map(|e| e.dataset_config_sha256.clone())
        .unwrap_or_default();
    let mut report = build_report(preset, &text, &dataset_sha, &seeds, &rcfg, &evals, out);
    report.scaling = scaling;
    report.policy = policy;
    write_figures(&report, &rcfg, &seeds, &evals, out)?;
    if let Some(sc) = &report.scaling {
        scaling::figures(sc, &out.join("figures"))?;
    }
    stages.record("report".into(), t.elapsed().as_secs_f64(), false)?;
    report.stages = stages.into_list();
    write_json(&out.join("report.json"), &report)?;
    crate::dataset::atomic::write(&out.join("report.md"), markdown(&report).as_bytes())
        .with_context(|| format!("{}: cannot write", out.join("report.md").display()))?;
    Ok(report)
}

/// One training run of the study: seed, objective, trained on D_DE + D_EF only.
pub(super) type Job = (u64, Objective, bool);

pub(super) type Evals = BTreeMap<Job, RunEvaluation>;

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
        scaling: None,
        policy: None,
    }
}

/// What every training and evaluation stage of one study shares.
struct Stage<'a> {
    out: &'a Path,
    data_dir: &'a Path,
    opts: &'a ReproduceOptions,
    ecfg: &'a crate::eval::EvalConfig,
}

impl Stage<'_> {
    fn say(&self, s: String) {
        if self.opts.progress {
            println!("{s}");
        }
    }

    /// Whether the trainer draws its progress bar: not while runs share the terminal.
    fn bars(&self) -> bool {
        self.opts.progress && self.opts.jobs <= 1
    }

    fn label(&self, run: &Path) -> String {
        run.strip_prefix(self.out)
            .unwrap_or(run)
            .display()
            .to_string()
    }

    /// Trains `cfg` at `seed` into `run` unless it has finished (resuming an interrupted
    /// run); an evaluation of an earlier state of the run is dropped.
    fn train(
        &self,
        stages: &Stages,
        run: &Path,
        cfg: &crate::train::TrainConfig,
        seed: u64,
    ) -> Result<()> {
        let label = self.label(run);
        let t = Instant::now();
        if finished_training(run) {
            stages.record(format!("train {label}"), 0.0, true)?;
            self.say(format!("train {label}: already finished"));
            return Ok(());
        }
        if self.kept_results(run, cfg, seed) {
            stages.record(format!("train {label}"), 0.0, true)?;
            self.say(format!(
                "train {label}: already finished (kept as results, without weights)"
            ));
            return Ok(());
        }
        cfg.validate()?;
        let stale = eval::eval_dir(run).join("evaluation.json");
        if stale.exists() {
            std::fs::remove_file(&stale)
                .with_context(|| format!("{}: cannot remove", stale.display()))?;
        }
        self.say(format!("train {label}"));
        let s = crate::train::trainer::train(
            cfg,
            seed,
            self.data_dir,
            run,
            &TrainOptions {
                resume: true,
                stop_after: None,
                backend: self.opts.backend,
                progress: self.bars(),
            },
        )?;
        if !s.finished {
            bail!("{}: training stopped before its last epoch", run.display());
        }
        stages.record(format!("train {label}"), t.elapsed().as_secs_f64(), false)?;
        self.say(format!("train {label}: {:.1} s", t.elapsed().as_secs_f64()));
        Ok(())
    }

    /// Whether `run` is a finished run kept as results only: its `run.json` (this config and
    /// seed) and an `eval/evaluation.json` of these settings, its weights and checkpoints gone
    /// (`scripts/keep-results` keeps exactly these small files, so a study can be carried
    /// across machines and continued with more seeds). Such a run is not trained again.
    fn kept_results(&self, run: &Path, cfg: &crate::train::TrainConfig, seed: u64) -> bool {
        let dir = RunDir(run.to_path_buf());
        if dir.checkpoints().exists() || dir.model().exists() {
            return false;
        }
        let same_run = crate::train::read_json::<crate::train::trainer::RunInfo>(&dir.run_json())
            .is_ok_and(|i| &i.train == cfg && i.seed == seed);
        same_run
            && eval::read_evaluation(&eval::eval_dir(run).join("evaluation.json"))
                .is_ok_and(|e| &e.config == self.ecfg)
    }

    /// The evaluation of `run`: the finished one if it has the same settings, else a new one.
    fn evaluate(&self, stages: &Stages, run: &Path) -> Result<RunEvaluation> {
        let label = self.label(run);
        let path = eval::eval_dir(run).join("evaluation.json");
        let t = Instant::now();
        let done = path
            .exists()
            .then(|| eval::read_evaluation(&path).ok())
            .flatten()
            .filter(|e| &e.config == self.ecfg);
        if let Some(e) = done {
            stages.record(format!("evaluate {label}"), 0.0, true)?;
            self.say(format!("evaluate {label}: already finished"));
            return Ok(e);
        }
        let e = eval::evaluate_run(
            run,
            self.ecfg,
            &EvalOptions {
                dataset: Some(self.data_dir.to_path_buf()),
                out: None,
                backend: Some(self.opts.backend),
            },
        )?;
        stages.record(
            format!("evaluate {label}"),
            t.elapsed().as_secs_f64(),
            false,
        )?;
        self.say(format!(
            "evaluate {label}: {:.1} s",
            t.elapsed().as_secs_f64()
        ));
        Ok(e)
    }
}
