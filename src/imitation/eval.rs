//! Closed-loop evaluation of a trained policy deployed with a sensor (`tactx policy eval`,
//! the transfer study).

use std::path::Path;

use anyhow::{Context, Result, bail};
use sensor_models::SensorKind;
use sim::task::TaskKind;

use super::Variant;
use super::deploy::{ActPolicy, Execution};
use super::trainer::PolicyRun;
use crate::policy::rollout::{Harness, Outcome, rollout_id, run_episode};
use crate::train::Backend;

/// The outcome of `tactx policy eval`, as its --json file holds it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct EvalReport {
    /// The task setting.
    pub task: String,
    /// The variant.
    pub variant: Variant,
    /// Trained with.
    pub trained: SensorKind,
    /// Deployed with.
    pub deployed: SensorKind,
    /// SHA-256 of the ACT weights.
    pub weights_sha256: String,
    /// Successes.
    pub successes: usize,
    /// Episodes.
    pub episodes: usize,
    /// Per episode: (id, success, steps).
    pub outcomes: Vec<(u64, bool, u64)>,
    /// Wall time of every control step of the rollouts together (policy, physics, cameras,
    /// tactile models), s.
    pub seconds: f64,
}

/// Evaluates the policy file (or run folder) `run` deployed with `deployed` on `episodes`
/// rollout episodes of `task` (default: its own).
#[allow(clippy::too_many_arguments)]
pub fn evaluate_policy(
    run: &Path,
    deployed: Option<SensorKind>,
    task: Option<&str>,
    episodes: u64,
    seed: Option<u64>,
    encoders: Option<&Path>,
    execution: Option<Execution>,
    backend: Backend,
    assets: &crate::assets::AssetPaths,
) -> Result<(EvalReport, Vec<Outcome>)> {
    let file = if run.is_dir() {
        PolicyRun(run.to_path_buf()).policy()
    } else {
        run.to_path_buf()
    };
    if !file.exists() {
        bail!(
            "{}: no policy file (a finished `tactx policy train` run holds policy.safetensors)",
            file.display()
        );
    }
    let meta = super::checkpoint::read_policy_meta(&file)?;
    let deployed = deployed.unwrap_or(meta.sensor);
    let trained_task = TaskKind::parse(&meta.task)?;
    let task = match task {
        None => trained_task,
        Some(t) => {
            let t = TaskKind::parse(t).context("--task")?;
            let ood = trained_task == TaskKind::PickAndPlace && t == TaskKind::PickAndPlaceOod;
            if t != trained_task && !ood {
                bail!(
                    "{}: a {trained_task} policy cannot be scored on {t}",
                    file.display()
                );
            }
            t
        }
    };
    let (arm, sensors) = crate::policy::load_assets(assets)?;
    let cfg = super::PresetView::of(&meta.preset, &file)?;
    let execution = execution.unwrap_or(if cfg.policy.temporal_ensemble {
        Execution::Ensemble(cfg.policy.ensemble_k)
    } else {
        Execution::OpenLoop
    });
    let device = backend.device()?;
    let mut policy = ActPolicy::load(
        &file,
        deployed,
        encoders,
        sensors.daimon.params(),
        execution,
        &device,
    )?;
    let observe = policy.observes();
    let h = Harness {
        arm: &arm,
        tasks: &cfg.tasks,
        task,
        seed: seed.unwrap_or(cfg.seed),
        sensors: &sensors,
        observe: &observe,
        cameras: Some(&cfg.cameras),
    };
    let outcomes = (0..episodes)
        .map(|k| run_episode(&h, &mut policy, rollout_id(k), false, None))
        .collect::<Result<Vec<_>>>()?;
    let report = EvalReport {
        task: task.to_string(),
        variant: meta.variant,
        trained: meta.sensor,
        deployed,
        weights_sha256: policy.weights_sha256(),
        successes: outcomes.iter().filter(|o| o.success).count(),
        episodes: outcomes.len(),
        seconds: outcomes.iter().map(|o| o.seconds).sum(),
        outcomes: outcomes
            .iter()
            .map(|o| (o.id, o.success, o.steps))
            .collect(),
    };
    Ok((report, outcomes))
}
