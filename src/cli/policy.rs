//! `tactx policy train` and `tactx policy eval`: ACT policies on the demonstrations, and
//! their closed-loop evaluation with any sensor.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use sensor_models::SensorKind;
use sim::task::TaskKind;

use super::AssetArgs;
use crate::experiment::Experiment;
use crate::imitation::Variant;
use crate::imitation::deploy::Execution;
use crate::imitation::eval::evaluate_policy;
use crate::imitation::trainer::{PolicyTrainOptions, train_policy};
use crate::policy::rollout::summary;
use crate::train::Backend;

/// `tactx policy`.
#[derive(Debug, Subcommand)]
pub enum PolicyCommand {
    /// Train an ACT policy of one tactile variant on a task's demonstrations seen through
    /// one sensor (the paper's Appendix D). Writes RUN/run.json, metrics.jsonl, checkpoints/,
    /// and at the end RUN/policy.safetensors (weights, variant, normalization, the
    /// demonstrations' preset, the TactX latent space or the contact detectors) and
    /// losses.rrd. Resumable with --resume.
    Train(TrainArgs),
    /// Roll a trained policy out in closed loop, deployed with a sensor (another than it was
    /// trained with swaps only the TactX encoder or the contact detector), and score it.
    Eval(EvalArgs),
}

/// Arguments of `tactx policy train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Experiment preset (TOML): its [policy] section (defaults when absent).
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// Demonstrations folder (`tactx demos`).
    #[arg(long)]
    demos: PathBuf,
    /// Tactile variant.
    #[arg(long, value_enum)]
    variant: Variant,
    /// The sensor whose observations the policy is trained on.
    #[arg(long, value_parser = parse_sensor)]
    sensor: SensorKind,
    /// Output run folder.
    #[arg(long)]
    out: PathBuf,
    /// The task the demonstrations must be of (a check: the task is the demonstrations').
    #[arg(long)]
    task: Option<String>,
    /// The TactX run (`tactx train --out`) whose frozen encoders a tactx policy reads.
    #[arg(long)]
    tactx_run: Option<PathBuf>,
    /// Training steps [default: the preset's policy.steps].
    #[arg(long)]
    steps: Option<usize>,
    /// Seed [default: the demonstrations' preset seed].
    #[arg(long)]
    seed: Option<u64>,
    /// Continue the run in --out from its last checkpoint.
    #[arg(long)]
    resume: bool,
    /// Stop after this many steps in total (the run stays resumable).
    #[arg(long)]
    stop_after: Option<usize>,
    /// burn backend.
    #[arg(long, value_enum, default_value = "flex")]
    backend: Backend,
    #[command(flatten)]
    assets: AssetArgs,
}

/// Arguments of `tactx policy eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The policy run folder (its policy.safetensors), or a policy file.
    #[arg(long)]
    run: PathBuf,
    /// The sensor the policy is deployed with [default: the one it was trained with].
    #[arg(long, value_parser = parse_sensor)]
    deploy_sensor: Option<SensorKind>,
    /// The task setting [default: the policy's task]; a pick_and_place policy may be scored
    /// on pick_and_place_ood (white objects).
    #[arg(long)]
    task: Option<String>,
    /// Episodes.
    #[arg(long, default_value_t = 10)]
    episodes: u64,
    /// Seed of the episodes [default: the demonstrations' preset seed]; rollout episodes
    /// never share a scene with demonstrations.
    #[arg(long)]
    seed: Option<u64>,
    /// The TactX run whose encoder of the deployed sensor a tactx policy reads [default: the
    /// run it was trained with].
    #[arg(long)]
    encoders: Option<PathBuf>,
    /// Execute each chunk open loop instead of temporal ensembling.
    #[arg(long)]
    open_loop: bool,
    /// Also write the outcome (per episode and the rate) as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// burn backend.
    #[arg(long, value_enum, default_value = "flex")]
    backend: Backend,
    #[command(flatten)]
    assets: AssetArgs,
}

fn parse_sensor(name: &str) -> Result<SensorKind, String> {
    SensorKind::ALL
        .into_iter()
        .find(|k| k.name() == name)
        .ok_or_else(|| format!("unknown sensor \"{name}\"; known: daimon, eflesh, flexitac"))
}

/// Runs `tactx policy`.
pub fn run(cmd: PolicyCommand) -> Result<()> {
    match cmd {
        PolicyCommand::Train(a) => train(a),
        PolicyCommand::Eval(a) => eval(a),
    }
}

fn train(args: TrainArgs) -> Result<()> {
    let exp = Experiment::load(&args.config)?;
    if let Some(t) = &args.task {
        let want = TaskKind::parse(t).context("--task")?;
        let m = dataset::episodes::DemoManifest::read(&args.demos)?;
        if m.task != want.name() {
            anyhow::bail!(
                "{}: demonstrations of {}, not of {want}",
                args.demos.display(),
                m.task
            );
        }
    }
    let mut cfg = exp.policy.clone().unwrap_or_default();
    if let Some(s) = args.steps {
        cfg.steps = s;
    }
    let (_, sensors) = crate::policy::load_assets(&args.assets.paths())?;
    let opts = PolicyTrainOptions {
        tactx_run: args.tactx_run.clone(),
        seed: args.seed,
        resume: args.resume,
        stop_after: args.stop_after,
        backend: args.backend,
        progress: true,
    };
    let start = std::time::Instant::now();
    let s = train_policy(
        &cfg,
        &args.demos,
        args.variant,
        args.sensor,
        &args.out,
        &opts,
        sensors.daimon.params(),
    )?;
    let last = s.metrics.last();
    println!(
        "{} policy on {} demonstrations: {} steps, L1 {:.4} (first logged {:.4}), KL {:.3}, \
         {:.1} s{} -> {}",
        args.variant,
        args.sensor,
        last.map_or(0, |m| m.step),
        last.map_or(f64::NAN, |m| m.l1),
        s.metrics.first().map_or(f64::NAN, |m| m.l1),
        last.map_or(f64::NAN, |m| m.kl),
        start.elapsed().as_secs_f64(),
        if s.finished {
            ""
        } else {
            " (stopped early; --resume continues)"
        },
        args.out.display()
    );
    Ok(())
}

fn eval(args: EvalArgs) -> Result<()> {
    let execution = args.open_loop.then_some(Execution::OpenLoop);
    let (report, outcomes) = evaluate_policy(
        &args.run,
        args.deploy_sensor,
        args.task.as_deref(),
        args.episodes,
        args.seed,
        args.encoders.as_deref(),
        execution,
        args.backend,
        &args.assets.paths(),
    )?;
    let task = TaskKind::parse(&report.task)?;
    let name = format!(
        "act-{} ({} -> {})",
        report.variant, report.trained, report.deployed
    );
    print!(
        "{}",
        summary(task, &name, report.deployed.name(), &outcomes)
    );
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)?;
        crate::dataset::atomic::write(path, text.as_bytes())
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    Ok(())
}
