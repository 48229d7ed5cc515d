//! `tactx train`, `tactx encode`, `tactx evaluate` and `tactx reproduce`: TactX training, its
//! deployed encoders, the Section 4 metrics of one run, and the whole study.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use clap::builder::TypedValueParser as _;

use super::{AssetArgs, global_threads};
use crate::config::train::Objective;
use crate::dataset::PairDataset;
use crate::experiment::Experiment;
use crate::train::Backend;

/// Arguments of `tactx train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Experiment preset (TOML) with a [train] section.
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// Dataset folder (written by `tactx generate`).
    #[arg(long)]
    dataset: PathBuf,
    /// Run folder (created; must not hold another run unless --resume).
    #[arg(long)]
    out: PathBuf,
    /// Continue the run in --out from its last checkpoint.
    #[arg(long)]
    resume: bool,
    /// Objective, overriding the preset's `train.loss.objective`.
    #[arg(long, value_enum)]
    objective: Option<Objective>,
    /// Pair datasets to train on, overriding `train.pairs` (e.g. D_DE,D_EF).
    #[arg(
        long,
        value_delimiter = ',',
        value_parser = clap::builder::PossibleValuesParser::new(PairDataset::ALL.map(|p| p.name()))
            .map(|s| s.parse::<PairDataset>().expect("one of the possible values"))
    )]
    pairs: Option<Vec<PairDataset>>,
    /// Epochs, overriding `train.epochs`.
    #[arg(long)]
    epochs: Option<usize>,
    /// burn backend.
    #[arg(long, value_enum, default_value = "flex")]
    backend: Backend,
    /// Worker threads for data loading [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
}

/// Arguments of `tactx encode`.
#[derive(Debug, Args)]
pub struct EncodeArgs {
    /// Training run folder (its encoders/ are loaded, one per sensor).
    #[arg(long)]
    checkpoint: PathBuf,
    /// Dataset folder (written by `tactx generate`).
    #[arg(long)]
    dataset: PathBuf,
    /// Output file (.safetensors).
    #[arg(long)]
    out: PathBuf,
    /// Frames per forward pass.
    #[arg(long, default_value_t = 256)]
    batch: usize,
    /// burn backend.
    #[arg(long, value_enum, default_value = "flex")]
    backend: Backend,
}

/// Arguments of `tactx evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Training run folder (finished: its encoders/ and model.safetensors exist).
    #[arg(long)]
    run: PathBuf,
    /// Dataset folder [default: the one recorded in RUN/run.json].
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// Preset whose [evaluate] section sets the evaluation [default: its defaults].
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output folder [default: RUN/eval].
    #[arg(long)]
    out: Option<PathBuf>,
    /// burn backend [default: the run's].
    #[arg(long, value_enum)]
    backend: Option<Backend>,
}

/// Arguments of `tactx reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Experiment preset (TOML) with [dataset] and [train] sections.
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// Output folder (dataset, runs, report); a rerun into it resumes.
    #[arg(long, default_value = "out/reproduce")]
    out: PathBuf,
    #[command(flatten)]
    assets: AssetArgs,
    /// burn backend.
    #[arg(long, value_enum, default_value = "flex")]
    backend: Backend,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Training seeds, overriding `reproduce.seeds` (e.g. 1,2,3 for mean and spread).
    #[arg(long, value_delimiter = ',')]
    seeds: Option<Vec<u64>>,
    /// Leave out the policy stage (the preset's [policy.study]).
    #[arg(long)]
    skip_policy: bool,
    /// Training runs (each with its evaluation), and then the policy stage's trainings and
    /// deployments, at a time, the cores shared out between them (2 on a 2-core machine: one
    /// thread each). The results are the same as one at a time; the memory is that many runs'.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    jobs: u16,
}

/// Runs `tactx train`.
pub fn train(args: TrainArgs) -> Result<()> {
    let exp = Experiment::load(&args.config)?;
    let Some(mut cfg) = exp.train.clone() else {
        bail!(
            "{}: section [train] is missing (epochs, batch_size, ..., [train.model])",
            args.config.display()
        );
    };
    if let Some(o) = args.objective {
        cfg.loss.objective = o;
    }
    if let Some(p) = args.pairs {
        cfg.pairs = p;
    }
    if let Some(e) = args.epochs {
        cfg.epochs = e;
    }
    cfg.validate()
        .with_context(|| args.config.display().to_string())?;
    global_threads(args.threads)?;
    let seed = cfg.seed.unwrap_or(exp.seed);
    let start = std::time::Instant::now();
    let summary = crate::train::trainer::train(
        &cfg,
        seed,
        &args.dataset,
        &args.out,
        &crate::train::trainer::TrainOptions {
            resume: args.resume,
            stop_after: None,
            backend: args.backend,
            progress: true,
        },
    )?;
    if let Some(last) = summary.epochs.last() {
        println!("{}", crate::train::trainer::epoch_line(last));
    }
    println!(
        "trained {} epochs ({}) into {} in {:.1} s",
        summary.epochs.len(),
        cfg.loss.objective.name(),
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Runs `tactx encode`.
pub fn encode(args: EncodeArgs) -> Result<()> {
    let device = args.backend.device()?;
    let encoders = crate::train::encode::load_encoders(&args.checkpoint, &device)?;
    let ds = crate::dataset::Dataset::open(&args.dataset)?;
    let latents = crate::train::encode::encode_dataset(&encoders, &ds, args.batch, false)?;
    let mut objects: Vec<(usize, String)> = ds
        .manifest
        .trajectories
        .iter()
        .map(|t| (t.object_id, t.object.clone()))
        .collect();
    objects.sort();
    objects.dedup();
    let mut names = vec![String::new(); objects.last().map_or(0, |o| o.0 + 1)];
    for (id, name) in objects {
        names[id] = name;
    }
    crate::train::encode::write_latents(
        &latents,
        &names,
        &args.checkpoint.display().to_string(),
        &args.out,
    )?;
    println!(
        "encoded {} frames ({}-D) into {}",
        latents.len(),
        latents.dim,
        args.out.display()
    );
    Ok(())
}

fn opt(v: Option<f64>, percent: bool) -> String {
    if percent {
        crate::reproduce::pct(v)
    } else {
        crate::reproduce::fmt(v)
    }
}

/// Runs `tactx evaluate`.
pub fn evaluate(args: EvaluateArgs) -> Result<()> {
    let cfg = match &args.config {
        Some(p) => Experiment::load(p)?.evaluate.unwrap_or_default(),
        None => crate::eval::EvalConfig::default(),
    };
    let e = crate::eval::evaluate_run(
        &args.run,
        &cfg,
        &crate::eval::EvalOptions {
            dataset: args.dataset,
            out: args.out.clone(),
            backend: args.backend,
        },
    )?;
    println!(
        "{:<10} {:>7} {:>7} {:>7} {:>8} {:>10} {:>8} {:>8}",
        "model", "D-E", "E-F", "F-D", "probe", "transitive", "obj self", "obj cross"
    );
    for (name, m) in [("untrained", &e.untrained), ("trained", &e.trained)] {
        let pc = |p: PairDataset| opt(m.pair_cosine[p].mean, false);
        println!(
            "{:<10} {:>7} {:>7} {:>7} {:>8} {:>10} {:>8} {:>8}",
            name,
            pc(PairDataset::De),
            pc(PairDataset::Ef),
            pc(PairDataset::Fd),
            opt(m.sensor_probe.as_ref().map(|s| s.accuracy), true),
            opt(m.transitive.mean, false),
            opt(m.objects.mean_self, true),
            opt(m.objects.mean_cross, true)
        );
        for n in &m.notes {
            println!("  note: {n}");
        }
    }
    for (name, m) in [("untrained", &e.untrained), ("trained", &e.trained)] {
        if let Some(l) = &m.latent {
            println!("{name} posteriors on validation:");
            for line in crate::train::diagnose::sensor_lines("val", l) {
                println!("{line}");
            }
        }
    }
    let out = args.out.unwrap_or_else(|| crate::eval::eval_dir(&args.run));
    println!(
        "evaluated {} ({}) into {} in {:.1} s",
        args.run.display(),
        e.objective.name(),
        out.display(),
        e.seconds
    );
    Ok(())
}

/// Runs `tactx reproduce`.
pub fn reproduce(args: ReproduceArgs) -> Result<()> {
    global_threads(args.threads)?;
    let start = std::time::Instant::now();
    let report = crate::reproduce::reproduce(
        &args.config,
        &args.out,
        &crate::reproduce::ReproduceOptions {
            assets: args.assets.paths(),
            backend: args.backend,
            progress: true,
            seeds: args.seeds,
            skip_policy: args.skip_policy,
            jobs: args.jobs.into(),
        },
    )?;
    println!();
    for c in &report.checks {
        let mark = match c.holds {
            Some(true) => "holds",
            Some(false) => "does not hold",
            None => "not judged",
        };
        println!(
            "[{mark}] {}\n    ours: {}\n    paper: {}",
            c.claim, c.ours, c.paper
        );
    }
    println!(
        "report: {} ({:.1} s)",
        args.out.join("report.md").display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
