//! The policy stage of `tactx reproduce` (the paper's Section 4.4): demonstrations of each
//! task, ACT policies of every variant trained on each source sensor's view of them, each
//! deployed in closed loop with its own sensor (in-domain) and, for the variants that
//! transfer, with every other sensor (cross-sensor); the results as the paper's tables.
//!
//! Layout under `OUT/policy/`: `demos/<task>/` (`tactx demos`),
//! `runs/<task>/<variant>-<sensor>/run-R/` (`tactx policy train`, with `eval/<setting>-
//! <deploy>.json` per deployment, written last), `study.json`, `study.md`,
//! `figures/transfer-<setting>.png`, `recordings/*.rrd` (one rollout per setting, for
//! rerun). Every piece is kept once finished and skipped by a rerun.
//!
//! Because one simulated episode is observed by every sensor, the demonstrations of all
//! sources are the same physical episodes: a vision-only policy's input does not depend on
//! the source or the deployed sensor, so it is trained once per run and its one score
//! stands for every direction (on hardware each source had its own demonstrations).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use sensor_models::SensorKind;
use serde::{Deserialize, Serialize};
use sim::task::TaskKind;

use super::Variant;
use super::eval::{EvalReport, evaluate_policy};
use super::trainer::{PolicyRun, PolicyTrainOptions, train_policy};
use crate::assets::AssetPaths;
use crate::config::Experiment;
use crate::config::policy::PolicyStudy;
use crate::train::{Backend, read_json, write_json};

/// Options of the stage.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Assets.
    pub assets: AssetPaths,
    /// Backend.
    pub backend: Backend,
    /// Progress on the terminal (the trainer's bar only while one piece runs at a time).
    pub progress: bool,
    /// Policy trainings, and then deployments, at a time, each on its share of the cores
    /// (`crate::parallel`); the scores are the same as one at a time.
    pub jobs: usize,
}

/// One deployment's score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Task setting.
    pub setting: String,
    /// Variant.
    pub variant: Variant,
    /// Trained with (for vision-only: the demonstrations' first study sensor).
    pub source: SensorKind,
    /// Deployed with.
    pub deploy: SensorKind,
    /// Training run index.
    pub run: usize,
    /// Successes.
    pub successes: usize,
    /// Rollouts.
    pub rollouts: usize,
}

/// The stage's results (`study.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyStudyReport {
    /// `[policy.study]` as run.
    pub study: PolicyStudy,
    /// Training steps of every policy.
    pub steps: usize,
    /// Every deployment's score.
    pub scores: Vec<Score>,
    /// The rollouts recorded for rerun (none in a build without the `rerun` feature).
    #[serde(default)]
    pub recordings: Vec<Recording>,
}

/// One recorded rollout (`recordings/<file>`, with its outcome beside it in `<file>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// The file under `policy/recordings/`.
    pub file: String,
    /// Task setting.
    pub setting: String,
    /// Variant.
    pub variant: Variant,
    /// Trained with.
    pub source: SensorKind,
    /// Deployed with.
    pub deploy: SensorKind,
    /// Whether the rollout accomplished the task.
    pub success: bool,
    /// Control steps it ran.
    pub steps: u64,
}

/// The base task a setting's policies are trained on (the OOD setting is scored with the
/// pick-and-place policies).
pub fn base_task(setting: TaskKind) -> TaskKind {
    match setting {
        TaskKind::PickAndPlaceOod => TaskKind::PickAndPlace,
        t => t,
    }
}

fn policy_dir(root: &Path, task: TaskKind, v: Variant, s: SensorKind, run: usize) -> PathBuf {
    let name = match v {
        Variant::Vision => "vision".to_string(),
        v => format!("{v}-{s}"),
    };
    root.join("runs")
        .join(task.name())
        .join(name)
        .join(format!("run-{run}"))
}

/// Runs the stage into `out/policy` (`record(stage, seconds, skipped)` logs each piece, from
/// the worker that ran it when `opts.jobs` > 1) with the TactX encoders of `tactx_run`.
pub fn run_study(
    exp: &Experiment,
    preset_text: &str,
    out: &Path,
    tactx_run: &Path,
    opts: &StudyOptions,
    record: &(dyn Fn(String, f64, bool) -> Result<()> + Sync),
) -> Result<PolicyStudyReport> {
    let cfg = exp.policy.clone().unwrap_or_default();
    let Some(study) = cfg.study.clone() else {
        bail!("section [policy.study] is missing");
    };
    let demos_cfg = exp.demos.clone().unwrap_or_default();
    let settings: Vec<TaskKind> = study
        .tasks
        .iter()
        .map(|t| TaskKind::parse(t).with_context(|| "field `policy.study.tasks`".to_string()))
        .collect::<Result<_>>()?;
    let variants: Vec<Variant> = study
        .variants
        .iter()
        .map(|v| Variant::parse(v).context("field `policy.study.variants`"))
        .collect::<Result<_>>()?;
    if let Some(s) = study
        .sensors
        .iter()
        .find(|s| !demos_cfg.sensors.contains(s))
    {
        bail!("field `policy.study.sensors`: {s} is not among `demos.sensors`");
    }
    let root = out.join("policy");
    let (arm, sensors) = crate::policy::load_assets(&opts.assets)?;
    let tasks_cfg = exp.tasks.clone().unwrap_or_default();
    let mut bases: Vec<TaskKind> = settings.iter().map(|&s| base_task(s)).collect();
    bases.dedup();

    // Demonstrations.
    for &task in &bases {
        let dir = root.join("demos").join(task.name());
        let t = Instant::now();
        let h = crate::policy::rollout::Harness {
            arm: &arm,
            tasks: &tasks_cfg,
            task,
            seed: exp.seed,
            sensors: &sensors,
            observe: &demos_cfg.sensors,
            cameras: Some(&demos_cfg.cameras),
        };
        let origin = crate::policy::demos::origin(&h, true, preset_text, &opts.assets)?;
        if let Ok(m) = dataset::episodes::DemoManifest::read(&dir) {
            if m.settings.is_empty() {
                bail!("{}: {}", dir.display(), dataset::manifest::LEGACY_IDENTITY);
            }
            if m.config_sha256 != origin.sha256() {
                bail!("{}: demonstrations of other settings", dir.display());
            }
            if m.episodes.len() as u64 == demos_cfg.episodes {
                record(format!("demos {task}"), 0.0, true)?;
                continue;
            }
        }
        let bar = indicatif::ProgressBar::hidden();
        crate::policy::demos::write_demos(&h, true, demos_cfg.episodes, origin, &dir, &bar)?;
        record(format!("demos {task}"), t.elapsed().as_secs_f64(), false)?;
    }

    // Policies: vision-only once per run, the others per source sensor.
    let mut jobs: Vec<(TaskKind, Variant, SensorKind, usize)> = Vec::new();
    for &task in &bases {
        for &v in &variants {
            let sources: &[SensorKind] = if v == Variant::Vision {
                &study.sensors[..1]
            } else {
                &study.sensors
            };
            for &s in sources {
                for r in 0..study.runs {
                    jobs.push((task, v, s, r));
                }
            }
        }
    }
    let train = |&(task, v, s, r): &(TaskKind, Variant, SensorKind, usize)| -> Result<()> {
        let dir = policy_dir(&root, task, v, s, r);
        let label = format!("policy train {task} {v} {s} run {r}");
        if PolicyRun(dir.clone()).policy().exists() {
            return record(label, 0.0, true);
        }
        let t = Instant::now();
        let o = PolicyTrainOptions {
            tactx_run: (v == Variant::Tactx).then(|| tactx_run.to_path_buf()),
            seed: Some(sim::splitmix64(exp.seed ^ (0x5eed_0000 + r as u64))),
            resume: PolicyRun(dir.clone()).run_json().exists(),
            stop_after: None,
            backend: opts.backend,
            progress: opts.progress && opts.jobs <= 1,
        };
        let demos = root.join("demos").join(task.name());
        train_policy(&cfg, &demos, v, s, &dir, &o, sensors.daimon.params())
            .with_context(|| label.clone())?;
        record(label, t.elapsed().as_secs_f64(), false)
    };
    crate::parallel::map(&jobs, opts.jobs, train)?;

    // Deployments: every policy in every setting it is scored in, with its own sensor and,
    // where the variant transfers, every other.
    let mut deployments = Vec::new();
    for &setting in &settings {
        for &(task, v, s, r) in jobs.iter().filter(|j| j.0 == base_task(setting)) {
            let deploys: Vec<SensorKind> = if v.transfers() && v != Variant::Vision {
                study.sensors.clone()
            } else {
                vec![s]
            };
            for d in deploys {
                deployments.push((setting, (task, v, s, r), d));
            }
        }
    }
    let deploy = |&(setting, (task, v, s, r), d): &(TaskKind, _, SensorKind)| -> Result<Score> {
        let dir = policy_dir(&root, task, v, s, r);
        let file = dir.join("eval").join(format!("{setting}-{d}.json"));
        let label = format!("policy eval {setting} {v} {s}->{d} run {r}");
        let rep: EvalReport = if file.exists() {
            record(label, 0.0, true)?;
            read_json(&file)?
        } else {
            let t = Instant::now();
            let (rep, _) = evaluate_policy(
                &dir,
                Some(d),
                Some(setting.name()),
                study.rollouts,
                None,
                None,
                None,
                opts.backend,
                &opts.assets,
            )
            .with_context(|| label.clone())?;
            std::fs::create_dir_all(dir.join("eval"))?;
            write_json(&file, &rep)?;
            record(label, t.elapsed().as_secs_f64(), false)?;
            rep
        };
        Ok(Score {
            setting: setting.name().into(),
            variant: v,
            source: s,
            deploy: d,
            run: r,
            successes: rep.successes,
            rollouts: rep.episodes,
        })
    };
    let scores = crate::parallel::map(&deployments, opts.jobs, deploy)?;
    // One recorded rollout per setting: the first transfer of the first policy that
    // transfers (else the first in-domain one), for rerun.
    #[allow(unused_mut)]
    let mut recordings = Vec::new();
    #[cfg(feature = "rerun")]
    for &setting in &settings {
        let base = base_task(setting);
        let pick = jobs
            .iter()
            .filter(|j| j.0 == base && j.3 == 0)
            .find(|j| j.1 != Variant::Vision && j.1.transfers())
            .or_else(|| jobs.iter().find(|j| j.0 == base));
        let Some(&(task, v, s, r)) = pick else {
            continue;
        };
        let d = if v.transfers() && v != Variant::Vision {
            study.sensors.iter().copied().find(|&d| d != s).unwrap_or(s)
        } else {
            s
        };
        let file = format!("{setting}-{v}-{s}-to-{d}.rrd");
        let path = root.join("recordings").join(&file);
        let outcome = root.join("recordings").join(format!("{file}.json"));
        let label = format!("policy record {setting} {v} {s}->{d}");
        if path.exists() && outcome.exists() {
            record(label, 0.0, true)?;
            recordings.push(read_json(&outcome)?);
            continue;
        }
        let t = Instant::now();
        std::fs::create_dir_all(root.join("recordings"))?;
        let o = record_rollout(&policy_dir(&root, task, v, s, r), setting, d, &path, opts)
            .with_context(|| label.clone())?;
        let rec = Recording {
            file,
            setting: setting.name().into(),
            variant: v,
            source: s,
            deploy: d,
            success: o.success,
            steps: o.steps,
        };
        write_json(&outcome, &rec)?;
        recordings.push(rec);
        record(label, t.elapsed().as_secs_f64(), false)?;
    }
    let report = PolicyStudyReport {
        study,
        steps: cfg.steps,
        scores,
        recordings,
    };
    write_json(&root.join("study.json"), &report)?;
    let md = super::tables::markdown(&report);
    crate::dataset::atomic::write(&root.join("study.md"), md.as_bytes())
        .with_context(|| format!("{}: cannot write", root.join("study.md").display()))?;
    super::tables::figures(&report, &root.join("figures"))?;
    Ok(report)
}

/// Records rollout 0 of `setting` by the policy in `dir` deployed with `deploy` to `path`:
/// the scene, both cameras, the pads' forces, the tactile signals and the actions; returns
/// how it went.
#[cfg(feature = "rerun")]
fn record_rollout(
    dir: &Path,
    setting: TaskKind,
    deploy: SensorKind,
    path: &Path,
    opts: &StudyOptions,
) -> Result<crate::policy::rollout::Outcome> {
    use super::deploy::{ActPolicy, Execution};
    let file = PolicyRun(dir.to_path_buf()).policy();
    let meta = super::checkpoint::read_policy_meta(&file)?;
    let view = super::PresetView::of(&meta.preset, &file)?;
    let (arm, sensors) = crate::policy::load_assets(&opts.assets)?;
    let execution = if view.policy.temporal_ensemble {
        Execution::Ensemble(view.policy.ensemble_k)
    } else {
        Execution::OpenLoop
    };
    let device = opts.backend.device()?;
    let daimon = sensors.daimon.params().clone();
    let mut policy = ActPolicy::load(&file, deploy, None, &daimon, execution, &device)?;
    let observe = policy.observes();
    let h = crate::policy::rollout::Harness {
        arm: &arm,
        tasks: &view.tasks,
        task: setting,
        seed: view.seed,
        sensors: &sensors,
        observe: &observe,
        cameras: Some(&view.cameras),
    };
    let (rec, tmp) = crate::recording::create("tactx_policy_rollout", path)?;
    let mut log = |ep: &sim::task::Episode, s: &crate::policy::rollout::StepView| {
        crate::policy::record::log_step(&rec, "rollout", ep, s, &daimon)
    };
    let id = crate::policy::rollout::rollout_id(0);
    let o = crate::policy::rollout::run_episode(&h, &mut policy, id, false, Some(&mut log))?;
    crate::recording::finish(rec, tmp, path)?;
    Ok(o)
}
