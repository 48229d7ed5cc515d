//! `tactx view DEMOS --episode K`: one demonstration in rerun. The episode file holds the
//! signals but not the scene, so the episode is simulated again from what its folder
//! records (the preset's text, the task, the expert, the sensors) and every action is
//! checked against the recorded one: a replay that drifts (another build, other assets) is
//! refused rather than shown.

use std::path::Path;

use anyhow::{Context, Result, bail};
use rerun::RecordingStream;

use sim::task::TaskKind;

use super::rollout::{Harness, StepView, run_episode};
use crate::assets::AssetPaths;
use crate::experiment::Experiment;

/// The demonstrations of `dir` and the index of episode `id` in them (checked before any
/// recording or viewer is opened).
pub fn find(dir: &Path, id: u64) -> Result<(dataset::Demos, usize)> {
    let demos = dataset::Demos::open(dir)?;
    let k = demos
        .manifest
        .episodes
        .iter()
        .position(|e| e.id == id)
        .with_context(|| {
            let ids: Vec<String> = demos
                .manifest
                .episodes
                .iter()
                .map(|e| e.id.to_string())
                .collect();
            format!(
                "{}: no episode {id} (ids: {})",
                dir.display(),
                ids.join(", ")
            )
        })?;
    Ok((demos, k))
}

/// Logs demonstration `id` of the folder `dir` to `rec`.
pub fn view_demo(rec: &RecordingStream, dir: &Path, id: u64, assets: &AssetPaths) -> Result<()> {
    let (demos, k) = find(dir, id)?;
    let m = &demos.manifest;
    let recorded = demos.episode(k)?;
    let exp = Experiment::from_text(&m.config, &dir.join("demos.json"))?;
    let task = TaskKind::parse(&m.task)?;
    let mut policy = super::policy_by_name(&m.policy)
        .with_context(|| format!("{}: its policy", dir.join("demos.json").display()))?;
    let (arm, sensors) = super::load_assets(assets)?;
    let tasks = exp.tasks.clone().unwrap_or_default();
    let cameras = exp.demos.clone().unwrap_or_default().cameras;
    let h = Harness {
        arm: &arm,
        tasks: &tasks,
        task,
        seed: exp.seed,
        sensors: &sensors,
        observe: &m.sensors,
        cameras: Some(&cameras),
    };
    let daimon = sensors.daimon.params().clone();
    let mut log = |ep: &sim::task::Episode, s: &StepView| -> Result<()> {
        let step = s.step as usize;
        let want = recorded
            .action
            .get(step * dataset::episodes::PADDED..(step + 1) * dataset::episodes::PADDED);
        if want != Some(&s.action.to_padded()[..]) {
            bail!(
                "{}: episode {id} does not replay: its action at step {step} differs from the \
                 recorded one (recorded by another build, or with other assets)",
                dir.display()
            );
        }
        super::record::log_step(rec, "demo", ep, s, &daimon)
    };
    let o = run_episode(&h, policy.as_mut(), id, false, Some(&mut log))?;
    if o.steps as usize != recorded.steps {
        bail!(
            "{}: episode {id} does not replay: {} steps, {} recorded",
            dir.display(),
            o.steps,
            recorded.steps
        );
    }
    Ok(())
}
