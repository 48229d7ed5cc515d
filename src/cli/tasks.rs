//! `tactx demos` and `tactx rollout`: the policy stage's scripted demonstrations and
//! closed-loop episodes.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use sensor_models::SensorKind;
use sim::arm::PandaArm;
use sim::task::{TaskKind, TasksConfig};

use super::AssetArgs;
use crate::experiment::Experiment;
use crate::policy::rollout::{Harness, rollout_id, run_episode, summary};

/// Arguments of `tactx demos`.
#[derive(Debug, Args)]
pub struct DemosArgs {
    /// Experiment preset (TOML); its [tasks] and [demos] sections (defaults when absent).
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// The task: pick_and_place, pick_and_place_ood, insertion or wiping.
    #[arg(long)]
    task: String,
    /// Output folder (created if missing; a rerun keeps finished episodes).
    #[arg(long)]
    out: PathBuf,
    /// Episodes [default: the preset's demos.episodes].
    #[arg(long)]
    episodes: Option<u64>,
    /// Demonstrate with the expert that ignores touch (for the touch-matters comparison).
    #[arg(long)]
    no_touch: bool,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    assets: AssetArgs,
}

/// Arguments of `tactx export-lerobot`.
#[derive(Debug, Args)]
pub struct ExportLerobotArgs {
    /// Demonstrations folder (written by `tactx demos`).
    demos: PathBuf,
    /// The sensor whose observations become `observation.tactile.left` and `.right`.
    #[arg(long)]
    sensor: String,
    /// Output folder: the LeRobot v3.0 dataset.
    #[arg(long)]
    out: PathBuf,
    /// Side of the exported Daimon map (px): 224 keeps every pixel, a divisor of 224
    /// averages square blocks.
    #[arg(long, default_value_t = 224)]
    daimon_resolution: usize,
    /// Leave out the demonstrations whose task failed.
    #[arg(long)]
    only_successful: bool,
}

/// Runs `tactx export-lerobot`.
pub fn export_lerobot(args: ExportLerobotArgs) -> Result<()> {
    let sensor = parse_sensor(&args.sensor)?;
    let opts = lerobot::ExportOptions {
        daimon_resolution: args.daimon_resolution,
        only_successful: args.only_successful,
    };
    let s = lerobot::export_with(&args.demos, sensor, &args.out, &opts)?;
    println!(
        "{} episodes, {} frames at {} fps ({} failed left out) -> {}",
        s.episodes,
        s.frames,
        s.fps,
        s.skipped_failed,
        args.out.display()
    );
    Ok(())
}

/// Arguments of `tactx rollout`.
#[derive(Debug, Args)]
pub struct RolloutArgs {
    /// Experiment preset (TOML); its [tasks] section (defaults when absent).
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// The task: pick_and_place, pick_and_place_ood, insertion or wiping.
    #[arg(long)]
    task: String,
    /// The policy: expert (reads touch) or expert-no-touch.
    #[arg(long, default_value = "expert")]
    policy: String,
    /// The sensor on both fingers whose observations the policy receives.
    #[arg(long, default_value = "flexitac")]
    sensor: String,
    /// Episodes.
    #[arg(long, default_value_t = 10)]
    episodes: u64,
    /// Seed of the episodes' scenes and noise [default: the preset's]. Rollout episodes are
    /// numbered apart from demonstrations', so they never share a scene.
    #[arg(long)]
    seed: Option<u64>,
    /// Also write each episode's outcome as JSON lines to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Record every episode to this rerun file (the scene, both cameras at the [demos]
    /// cameras' sizes, contacts with force arrows, every tactile signal, the actions, the
    /// policy's phase), each under `episode_K/`; episodes then run one after another.
    #[cfg(feature = "rerun")]
    #[arg(long)]
    save: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    assets: AssetArgs,
}

/// The robot, the tasks section and the sensor models of a preset.
fn load(
    config: &std::path::Path,
    assets: &AssetArgs,
) -> Result<(Experiment, PandaArm, TasksConfig, crate::sensors::SensorSet)> {
    let exp = Experiment::load(config)?;
    let (arm, sensors) = crate::policy::load_assets(&assets.paths())?;
    let tasks = exp.tasks.clone().unwrap_or_default();
    Ok((exp, arm, tasks, sensors))
}

fn parse_sensor(name: &str) -> Result<SensorKind> {
    match name {
        "daimon" => Ok(SensorKind::Daimon),
        "eflesh" => Ok(SensorKind::EFlesh),
        "flexitac" => Ok(SensorKind::FlexiTac),
        _ => anyhow::bail!("--sensor: unknown sensor \"{name}\"; known: daimon, eflesh, flexitac"),
    }
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()?)
}

/// Runs `tactx demos`.
pub fn demos(args: DemosArgs) -> Result<()> {
    let task = TaskKind::parse(&args.task).context("--task")?;
    let (exp, arm, tasks, sensors) = load(&args.config, &args.assets)?;
    let text = std::fs::read_to_string(&args.config)?;
    let cfg = exp.demos.clone().unwrap_or_default();
    let episodes = args.episodes.unwrap_or(cfg.episodes);
    cfg.validate()?;
    let h = Harness {
        arm: &arm,
        tasks: &tasks,
        task,
        seed: exp.seed,
        sensors: &sensors,
        observe: &cfg.sensors,
        cameras: Some(&cfg.cameras),
    };
    let bar = indicatif::ProgressBar::new(episodes);
    let start = std::time::Instant::now();
    let origin = crate::policy::demos::origin(&h, !args.no_touch, &text, &args.assets.paths())?;
    let m = pool(args.threads)?.install(|| {
        crate::policy::demos::write_demos(&h, !args.no_touch, episodes, origin, &args.out, &bar)
    })?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    let ok = m.episodes.iter().filter(|e| e.success).count();
    let steps: usize = m.episodes.iter().map(|e| e.steps).sum();
    let bytes: u64 = m.episodes.iter().map(|e| e.bytes).sum();
    println!(
        "{} demonstrations of {task} by the {}: {ok} succeeded; {steps} steps, {:.1} MB, \
         {secs:.1} s ({:.1} demos/min) -> {}",
        m.episodes.len(),
        m.policy,
        bytes as f64 / 1e6,
        m.episodes.len() as f64 / secs * 60.0,
        args.out.display()
    );
    Ok(())
}

/// Runs `tactx rollout`.
pub fn rollout(args: RolloutArgs) -> Result<()> {
    let task = TaskKind::parse(&args.task).context("--task")?;
    let sensor = parse_sensor(&args.sensor)?;
    crate::policy::policy_by_name(&args.policy)?;
    let (exp, arm, tasks, sensors) = load(&args.config, &args.assets)?;
    let observe = [sensor];
    let h = Harness {
        arm: &arm,
        tasks: &tasks,
        task,
        seed: args.seed.unwrap_or(exp.seed),
        sensors: &sensors,
        observe: &observe,
        cameras: None,
    };
    #[cfg(feature = "rerun")]
    if let Some(path) = &args.save {
        let cameras = exp.demos.clone().unwrap_or_default().cameras;
        let h = Harness {
            cameras: Some(&cameras),
            ..h
        };
        let (rec, tmp) = crate::recording::create("tactx_rollout", path)?;
        let daimon = sensors.daimon.params().clone();
        let mut outcomes = Vec::new();
        for k in 0..args.episodes {
            let mut policy = crate::policy::policy_by_name(&args.policy)?;
            let prefix = format!("episode_{k}");
            let mut log = |ep: &sim::task::Episode, s: &crate::policy::rollout::StepView| {
                crate::policy::record::log_step(&rec, &prefix, ep, s, &daimon)
            };
            outcomes.push(run_episode(
                &h,
                policy.as_mut(),
                rollout_id(k),
                false,
                Some(&mut log),
            )?);
        }
        crate::recording::finish(rec, tmp, path)?;
        return report(task, &args, &outcomes);
    }
    use rayon::prelude::*;
    let outcomes = pool(args.threads)?.install(|| {
        (0..args.episodes)
            .into_par_iter()
            .map(|k| {
                let mut policy = crate::policy::policy_by_name(&args.policy)?;
                run_episode(&h, policy.as_mut(), rollout_id(k), false, None)
            })
            .collect::<Result<Vec<_>>>()
    })?;
    report(task, &args, &outcomes)
}

/// Prints the summary table and writes the JSON lines.
fn report(
    task: TaskKind,
    args: &RolloutArgs,
    outcomes: &[crate::policy::rollout::Outcome],
) -> Result<()> {
    print!("{}", summary(task, &args.policy, &args.sensor, outcomes));
    if let Some(path) = &args.json {
        let lines: String = outcomes
            .iter()
            .map(|o| {
                serde_json::json!({
                    "episode": o.id, "success": o.success, "steps": o.steps,
                    "coverage": o.coverage, "seconds": o.seconds,
                })
                .to_string()
                    + "\n"
            })
            .collect();
        crate::dataset::atomic::write(path, lines.as_bytes())
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    Ok(())
}
