//! `tactx grasp`, `tactx generate`, `tactx merge` and `tactx view`: the grasp survey, the
//! paired dataset (whole or in parts), and a look at one of its trajectories.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

#[cfg(feature = "rerun")]
use sensor_models::SensorParams;

use super::AssetArgs;
use crate::assets::AssetPaths;
use crate::experiment::Experiment;

/// Arguments of `tactx grasp`.
#[derive(Debug, Args)]
pub struct GraspArgs {
    /// Experiment preset (TOML), e.g. experiments/ci.toml.
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// Also write every trajectory's summary as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    assets: AssetArgs,
}

/// Arguments of `tactx generate`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// Experiment preset (TOML) with a [dataset] section.
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Write only part K (0-based) of N: trajectories whose id is K modulo N, and part.json
    /// instead of the manifest (`tactx merge` joins the parts).
    #[arg(long, value_name = "K/N")]
    shard: Option<crate::dataset::PartSpec>,
    #[command(flatten)]
    assets: AssetArgs,
}

/// Arguments of `tactx merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The merged dataset's folder (created if missing; may be one of the parts).
    #[arg(long)]
    out: PathBuf,
    /// The part folders, each written by `tactx generate --shard K/N`, in any order.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
}

/// Arguments of `tactx view`.
#[cfg(feature = "rerun")]
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// Dataset folder (written by `tactx generate`), or demonstrations (`tactx demos`).
    dir: PathBuf,
    /// Trajectory (or episode) id to show.
    #[arg(long, default_value_t = 0)]
    episode: u64,
    /// Write the recording to this .rrd file instead of spawning a viewer.
    #[arg(long)]
    save: Option<PathBuf>,
    #[command(flatten)]
    assets: AssetArgs,
}

/// What the trajectory-parallel commands share: the simulator, the three sensor models, a
/// worker pool of `threads` (all cores by default) and a progress bar counting `what`.
pub fn workers(
    assets: &AssetPaths,
    threads: Option<usize>,
    what: &str,
) -> Result<(
    sim::Simulator,
    crate::sensors::SensorSet,
    rayon::ThreadPool,
    indicatif::ProgressBar,
)> {
    let sim = sim::Simulator::load(&assets.gripper(), &assets.indentors())?;
    let sensors = crate::sensors::SensorSet::load(&assets.sensors())?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()?;
    let style = indicatif::ProgressStyle::with_template(&format!(
        "{{spinner}} {what} {{pos}}/{{len}} [{{elapsed_precise}}] {{wide_bar}} eta {{eta}}"
    ))?;
    Ok((
        sim,
        sensors,
        pool,
        indicatif::ProgressBar::new(0).with_style(style),
    ))
}

/// Runs `tactx grasp`.
pub fn grasp(args: GraspArgs) -> Result<()> {
    let exp = Experiment::load(&args.config)?;
    let (sim, sensors, pool, bar) = workers(&args.assets.paths(), args.threads, "grasps")?;
    let start = std::time::Instant::now();
    let rows =
        pool.install(|| crate::grasp::survey(&sim, &sensors, exp.grasping(), &exp.grasp, &bar))?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    print!("{}", crate::grasp::table(&rows));
    let frames: usize = rows.iter().map(|r| r.frames).sum();
    println!(
        "{} trajectories, {} frames in {:.1} s ({:.0} frames/s, {} threads)",
        rows.len(),
        frames,
        secs,
        frames as f64 / secs,
        pool.current_num_threads()
    );
    if let Some(path) = &args.json {
        crate::dataset::atomic::write(path, serde_json::to_string_pretty(&rows)?.as_bytes())
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    Ok(())
}

/// Runs `tactx generate`.
pub fn generate(args: GenerateArgs) -> Result<()> {
    let exp = Experiment::load(&args.config)?;
    let Some(dataset) = exp.dataset.as_ref() else {
        bail!(
            "{}: section [dataset] is missing (trajectories_per_config, val_fraction)",
            args.config.display()
        );
    };
    let text = std::fs::read_to_string(&args.config)
        .with_context(|| format!("{}: cannot read", args.config.display()))?;
    let assets = args.assets.paths();
    let spec = crate::dataset::generate::Generation {
        grasping: exp.grasping(),
        dataset,
        preset_text: &text,
        assets: &assets,
    };
    let (sim, sensors, pool, bar) = workers(&assets, args.threads, "trajectories")?;
    let start = std::time::Instant::now();
    let part = args.shard.unwrap_or(crate::dataset::PartSpec::WHOLE);
    let manifest = pool.install(|| {
        crate::dataset::generate::generate_part(&sim, &sensors, &spec, &args.out, part, &bar)
    })?;
    bar.finish_and_clear();
    print!("{}", crate::dataset::generate::summary(&manifest));
    let what = match args.shard {
        Some(p) => format!("part {p} written"),
        None => "written".into(),
    };
    println!(
        "{what} to {} in {:.1} s ({} threads)",
        args.out.display(),
        start.elapsed().as_secs_f64(),
        pool.current_num_threads()
    );
    Ok(())
}

/// Runs `tactx merge`.
pub fn merge(args: MergeArgs) -> Result<()> {
    let manifest = crate::dataset::merge(&args.out, &args.parts)?;
    print!("{}", crate::dataset::generate::summary(&manifest));
    println!(
        "{} parts merged into {} ({} trajectories)",
        args.parts.len(),
        args.out.display(),
        manifest.trajectories.len()
    );
    Ok(())
}

/// Runs `tactx view`.
#[cfg(feature = "rerun")]
pub fn view(args: ViewArgs) -> Result<()> {
    let assets = args.assets.paths();
    if args.dir.join(dataset::episodes::DEMOS_MANIFEST).is_file() {
        return view_demo(&args, &assets);
    }
    let ds = crate::dataset::Dataset::open(&args.dir)?;
    let k = ds
        .manifest
        .trajectories
        .iter()
        .position(|t| t.id == args.episode)
        .with_context(|| {
            format!(
                "{}: no trajectory with id {} (ids 0 to {})",
                args.dir.display(),
                args.episode,
                ds.manifest.trajectories.len().saturating_sub(1)
            )
        })?;
    let catalogue = sim::IndentorCatalogue::load(&assets.indentors())?;
    let daimon = sensor_models::DaimonParams::load(&assets.sensors().join("daimon.toml"))?;
    let eflesh = sensor_models::EFleshParams::load(&assets.sensors().join("eflesh.toml"))?;
    match &args.save {
        Some(path) => {
            let (rec, tmp) = crate::recording::create("tactx_view", path)?;
            crate::recording::log_trajectory(&rec, &ds, k, &catalogue, &daimon, &eflesh)?;
            crate::recording::finish(rec, tmp, path)?;
            println!("saved {}", path.display());
        }
        None => {
            let rec = spawn_viewer()?;
            crate::recording::log_trajectory(&rec, &ds, k, &catalogue, &daimon, &eflesh)?;
            rec.flush_blocking()?;
        }
    }
    Ok(())
}

/// `tactx view` of a demonstrations folder.
#[cfg(feature = "rerun")]
fn view_demo(args: &ViewArgs, assets: &AssetPaths) -> Result<()> {
    crate::policy::view::find(&args.dir, args.episode)?;
    match &args.save {
        Some(path) => {
            let (rec, tmp) = crate::recording::create("tactx_view", path)?;
            crate::policy::view::view_demo(&rec, &args.dir, args.episode, assets)?;
            crate::recording::finish(rec, tmp, path)?;
            println!("saved {}", path.display());
        }
        None => {
            let rec = spawn_viewer()?;
            crate::policy::view::view_demo(&rec, &args.dir, args.episode, assets)?;
            rec.flush_blocking()?;
        }
    }
    Ok(())
}

/// A rerun viewer, spawned (the `rerun` binary must be on PATH).
#[cfg(feature = "rerun")]
fn spawn_viewer() -> Result<rerun::RecordingStream> {
    rerun::RecordingStreamBuilder::new("tactx_view").spawn().map_err(|e| {
        let first = e.to_string().lines().next().unwrap_or_default().to_string();
        anyhow::anyhow!(
            "cannot spawn a rerun viewer ({first}); install one (pip install rerun-sdk==0.36.3) \
             or use --save FILE.rrd"
        )
    })
}
