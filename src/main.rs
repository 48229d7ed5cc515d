//! The `tactx` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use sensor_models::{Contact, EFleshParams, Observation, SensorKind, SensorParams};
use tactx::assets::{AssetPaths, default_dir};
use tactx::figures;
use tactx::probe::{Load, probe};

/// TactX harness: simulated paired tactile data for the Daimon (vision-based), eFlesh
/// (magnetic) and FlexiTac (resistive) sensors.
#[derive(Debug, Parser)]
#[command(name = "tactx", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Press one indentor into one sensor model and summarize the signal it gives.
    ///
    /// The indentor is centred on the pad (or moved by --offset) and pressed along the pad
    /// normal, either to a given approach (--depth) or with a given normal force (--force);
    /// the model finds the other through its own contact stiffness. Prints the
    /// observation's summary as a table, or as JSON with --json.
    Probe(ProbeArgs),
    /// Grasp every indentor in each of the six mounting configurations and summarize both
    /// fingers' signals (the CI-scale end-to-end run of the physics and sensor models).
    ///
    /// Each trajectory follows the paper's scripted protocol (approach, contact, stable grasp,
    /// release, withdraw) with its contact point, rotation, grasp force and lift drawn from
    /// the preset's seed; trajectories run in parallel and give the same result whatever the
    /// thread count.
    Grasp(GraspArgs),
    /// Generate the paired dataset of a preset: the six mounting configurations over the
    /// catalogue, both fingers' observations, contact labels and the episode-level split,
    /// as safetensors shards (one per trajectory) and a JSON manifest.
    ///
    /// Deterministic: the same preset gives byte-identical files whatever the thread count.
    /// An interrupted run resumes: finished shards are kept and the manifest is written last.
    Generate(GenerateArgs),
    /// Show one trajectory of a dataset in rerun, on a per-frame timeline: pads and indentor
    /// with their poses, contact forces, Daimon depth and shear images, the eFlesh field
    /// (arrows and values per magnetometer), the FlexiTac grid.
    ///
    /// With --save the recording is written to a file and no viewer is needed; without it a
    /// rerun viewer is spawned (the `rerun` binary must be on PATH).
    #[cfg(feature = "rerun")]
    View(ViewArgs),
    /// Train TactX on a paired dataset: the three encoder/decoder pairs, pairwise joint
    /// training with the preset's objective, per-epoch losses (each term, train and val) to
    /// the terminal, RUN/metrics.jsonl and RUN/train.rrd, checkpoints in RUN/checkpoints, and
    /// at the end RUN/model.safetensors and one encoder per sensor in RUN/encoders.
    ///
    /// Deterministic for a seed; --resume continues an interrupted run from its last
    /// checkpoint to the same result as an uninterrupted run.
    Train(TrainArgs),
    /// Encode every frame of a dataset with a run's trained encoders (each sensor's loaded
    /// on its own) and write the posterior means with their sensor, finger, pair dataset,
    /// trajectory, frame, object, split and contact label as one safetensors file.
    Encode(EncodeArgs),
    /// Evaluate a finished training run on frozen posterior means (the paper's Sections 4.1
    /// to 4.3): positive-pair cosine, the linear sensor-identity probe, transitive D-F
    /// alignment, object classification self and cross sensor, self- and cross-
    /// reconstruction, and t-SNE, each for the trained encoders and for the untrained ones.
    ///
    /// Writes RUN/eval/evaluation.json, figures (cosines.png, tsne.png, reconstruction.png)
    /// and RUN/eval/evaluation.rrd.
    Evaluate(EvaluateArgs),
    /// The paper's whole representation study from one preset: generate the paired dataset,
    /// train the four objective variants and the transitive-test models, evaluate them, and
    /// write OUT/report.md, OUT/report.json, OUT/figures/*.png and OUT/report.rrd with our
    /// numbers beside the paper's.
    ///
    /// Resumable: finished stages are skipped on a rerun, and an interrupted stage restarts
    /// from its last durable state.
    Reproduce(ReproduceArgs),
    /// Emulate a real device: grasp trajectories of the chosen indentors are simulated at the
    /// device's rate and each frame is sent in the device's wire format, so tools written for
    /// the device read it. eFlesh (AnySkin board) and FlexiTac go out on a pseudo-terminal;
    /// Daimon's depth and shear fields on the TactX frame stream, on a local socket.
    ///
    /// Prints the device path (for Daimon, waits for a reader to connect), waits --delay
    /// seconds, then streams --episodes trajectories (cycling over the indentors; forever
    /// without --episodes), each after --idle seconds of rest frames.
    Emulate(EmulateArgs),
    /// Record paired data from two real sensors into a dataset that `tactx train` reads.
    ///
    /// Both devices are zeroed (keep them untouched for the first second), read on one host
    /// clock and paired by nearest timestamp at --rate; each grasp becomes one trajectory
    /// (from --lead seconds before the first contact frame to --lead after the last, once
    /// contact has been off for --gap), labelled with the contact gate of generated data
    /// and appended to --out with its mounting (left, right) and object. Ctrl-C ends the
    /// open trajectory cleanly; every trajectory is on disk as soon as it closes.
    Record(RecordArgs),
}

#[derive(Debug, Args)]
struct RecordArgs {
    /// Sensor on the left finger, as SENSOR:DEVICE: eflesh:/dev/ttyUSB0,
    /// flexitac:/dev/ttyACM0, daimon:/run/daimon.sock or daimon:127.0.0.1:5555.
    #[arg(long)]
    left: tactx::record::DeviceSpec,
    /// Sensor on the right finger, as --left.
    #[arg(long)]
    right: tactx::record::DeviceSpec,
    /// Object being grasped (a name of the indentor catalogue).
    #[arg(long)]
    object: String,
    /// Dataset folder (created, or appended to with the same settings).
    #[arg(long)]
    out: PathBuf,
    /// Matched rate the two streams are paired at (Hz).
    #[arg(long, default_value_t = 30.0)]
    rate: f64,
    /// Largest distance between a tick and each stream's nearest sample (s) [default: half
    /// a period].
    #[arg(long)]
    tolerance: Option<f64>,
    /// No-contact time that ends a trajectory (s).
    #[arg(long, default_value_t = 1.0)]
    gap: f64,
    /// No-contact time kept before the first and after the last contact frame (s).
    #[arg(long, default_value_t = 0.5)]
    lead: f64,
    /// Longest trajectory (s).
    #[arg(long, default_value_t = 60.0)]
    max_trajectory: f64,
    /// Seed of the episode-level split draw.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Fraction of trajectories in the validation split.
    #[arg(long, default_value_t = 0.2)]
    val_fraction: f64,
    /// Stop after this many trajectories [default: at Ctrl-C].
    #[arg(long)]
    trajectories: Option<usize>,
    /// Stop after this many seconds [default: at Ctrl-C].
    #[arg(long)]
    duration: Option<f64>,
    /// eFlesh board mode: binary or text.
    #[arg(long, default_value = "binary")]
    eflesh_mode: String,
    /// FlexiTac pad layout: 12x16, 12x32 or 16x32.
    #[arg(long, default_value = "12x16")]
    flexitac_layout: String,
    /// Top-left taxel (row,col) of the 12 x 16 window of a larger FlexiTac pad.
    #[arg(long, default_value = "0,0")]
    flexitac_origin: String,
    /// Frames the eFlesh and Daimon baselines are the mean of.
    #[arg(long, default_value_t = 30)]
    zero_frames: usize,
    /// Asset folder [default: the repository's assets/].
    #[arg(long)]
    assets: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct EmulateArgs {
    /// Sensor: eflesh, flexitac or daimon.
    #[arg(long, value_parser = parse_sensor)]
    sensor: SensorKind,
    /// Indentors to grasp, in turn [default: the whole catalogue].
    #[arg(long)]
    indentor: Vec<String>,
    /// eFlesh serial mode: binary (82-byte frames) or text (one line per frame).
    #[arg(long, default_value = "binary")]
    mode: String,
    /// FlexiTac pad layout: 12x16 (the paper's), 12x32 (firmware default) or 16x32.
    #[arg(long, default_value = "12x16")]
    layout: String,
    /// Frames per second on the wire: the grasp is sampled at this rate, each phase keeping
    /// the preset's duration.
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// Preset whose protocol and seed drive the simulation.
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// Trajectories to stream, then close the device [default: forever].
    #[arg(long)]
    episodes: Option<u64>,
    /// Seconds between printing the device path and the first frame.
    #[arg(long, default_value_t = 1.0)]
    delay: f64,
    /// Seconds of rest frames (nothing touching) before the first grasp and between grasps,
    /// as a device sends while it waits: a host zeroes against them (FlexiTac's baseline
    /// takes 30 frames).
    #[arg(long, default_value_t = 1.0)]
    idle: f64,
    /// Finger the emulated sensor sits on: left or right (its own contact and noise draws,
    /// as `tactx generate` makes them).
    #[arg(long, default_value = "left")]
    finger: String,
    /// Daimon only: where to serve the frame stream, a socket path or host:port [default: a
    /// socket in the temporary folder].
    #[arg(long)]
    listen: Option<String>,
    /// Asset folder [default: the repository's assets/].
    #[arg(long)]
    assets: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct EvaluateArgs {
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
    backend: Option<tactx::train::Backend>,
}

#[derive(Debug, Args)]
struct ReproduceArgs {
    /// Experiment preset (TOML) with [dataset] and [train] sections.
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// Output folder (dataset, runs, report); a rerun into it resumes.
    #[arg(long, default_value = "out/reproduce")]
    out: PathBuf,
    /// Asset folder [default: the repository's assets/].
    #[arg(long)]
    assets: Option<PathBuf>,
    /// burn backend.
    #[arg(long, value_enum, default_value = "flex")]
    backend: tactx::train::Backend,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Training seeds, overriding `reproduce.seeds` (e.g. 1,2,3 for mean and spread).
    #[arg(long, value_delimiter = ',')]
    seeds: Option<Vec<u64>>,
}

#[derive(Debug, Args)]
struct TrainArgs {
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
    #[arg(long, value_parser = parse_objective)]
    objective: Option<tactx::train::loss::Objective>,
    /// Pair datasets to train on, overriding `train.pairs` (e.g. D_DE,D_EF).
    #[arg(long, value_delimiter = ',', value_parser = parse_pair)]
    pairs: Option<Vec<tactx::dataset::pairing::PairDataset>>,
    /// Epochs, overriding `train.epochs`.
    #[arg(long)]
    epochs: Option<usize>,
    /// burn backend.
    #[arg(long, value_enum, default_value = "flex")]
    backend: tactx::train::Backend,
    /// Worker threads for data loading [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(Debug, Args)]
struct EncodeArgs {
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
    backend: tactx::train::Backend,
}

fn parse_objective(s: &str) -> Result<tactx::train::loss::Objective, String> {
    serde_json::from_value(serde_json::Value::String(s.to_string())).map_err(|_| {
        format!("unknown objective `{s}`: expected tactx, recon_only, contrastive_only or l2_align")
    })
}

fn parse_pair(s: &str) -> Result<tactx::dataset::pairing::PairDataset, String> {
    serde_json::from_value(serde_json::Value::String(s.trim().to_string()))
        .map_err(|_| format!("unknown pair dataset `{s}`: expected D_DE, D_EF or D_FD"))
}

#[cfg(feature = "rerun")]
#[derive(Debug, Args)]
struct ViewArgs {
    /// Dataset folder (written by `tactx generate`).
    dir: PathBuf,
    /// Trajectory id to show.
    #[arg(long, default_value_t = 0)]
    episode: u64,
    /// Write the recording to this .rrd file instead of spawning a viewer.
    #[arg(long)]
    save: Option<PathBuf>,
    /// Assets folder [default: ./assets, else the source tree's].
    #[arg(long)]
    assets: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct GenerateArgs {
    /// Experiment preset (TOML) with a [dataset] section.
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Assets folder (gripper, indentors.toml, sensors/*.toml) [default: ./assets, else the
    /// source tree's].
    #[arg(long)]
    assets: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct GraspArgs {
    /// Experiment preset (TOML), e.g. experiments/ci.toml.
    #[arg(long, default_value = "experiments/ci.toml")]
    config: PathBuf,
    /// Also write every trajectory's summary as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Assets folder (gripper, indentors.toml, sensors/*.toml) [default: ./assets, else the
    /// source tree's].
    #[arg(long)]
    assets: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct ProbeArgs {
    /// Sensor model: daimon, eflesh or flexitac (or D, E, F).
    #[arg(long, value_parser = parse_sensor)]
    sensor: SensorKind,
    /// Indentor by its name in the catalogue (assets/indentors.toml), e.g. small_ball.
    #[arg(long)]
    indentor: String,
    /// Approach of the indentor into the skin, in metres (e.g. 0.0005).
    #[arg(
        long,
        conflicts_with = "force",
        required_unless_present = "force",
        allow_negative_numbers = true
    )]
    depth: Option<f64>,
    /// Normal force, in newtons (e.g. 2.0).
    #[arg(long, allow_negative_numbers = true)]
    force: Option<f64>,
    /// Offset of the indentor from the pad centre, pad x and y in metres [default: 0,0].
    #[arg(long, value_parser = parse_xy, allow_hyphen_values = true, value_name = "X,Y")]
    offset: Option<[f64; 2]>,
    /// Rotation of the indentor about the pad normal, in degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    rotation: f64,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also write the observation as a PNG image to this file.
    #[arg(long)]
    save: Option<PathBuf>,
    /// Also write the observation to this rerun recording (.rrd); needs no viewer.
    #[cfg(feature = "rerun")]
    #[arg(long)]
    rrd: Option<PathBuf>,
    /// Assets folder (gripper, indentors.toml, sensors/*.toml) [default: ./assets, else the
    /// source tree's].
    #[arg(long)]
    assets: Option<PathBuf>,
}

fn parse_sensor(s: &str) -> Result<SensorKind, String> {
    SensorKind::parse(s)
        .ok_or_else(|| format!("unknown sensor `{s}`: expected daimon, eflesh or flexitac"))
}

fn parse_xy(s: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [x, y] => match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(x), Ok(y)) if x.is_finite() && y.is_finite() => Ok([x, y]),
            _ => Err(format!("expected two numbers in metres as X,Y, got `{s}`")),
        },
        _ => Err(format!("expected two numbers in metres as X,Y, got `{s}`")),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Probe(args) => run_probe(args),
        Command::Grasp(args) => run_grasp(args),
        Command::Generate(args) => run_generate(args),
        #[cfg(feature = "rerun")]
        Command::View(args) => run_view(args),
        Command::Train(args) => run_train(args),
        Command::Encode(args) => run_encode(args),
        Command::Evaluate(args) => run_evaluate(args),
        Command::Reproduce(args) => run_reproduce(args),
        Command::Emulate(args) => run_emulate(args),
        Command::Record(args) => run_record(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run_probe(args: ProbeArgs) -> Result<()> {
    let assets = AssetPaths::new(args.assets.clone().unwrap_or_else(default_dir));
    let load = match (args.depth, args.force) {
        (Some(d), None) if d.is_finite() && (0.0..=0.02).contains(&d) => Load::Depth(d),
        (Some(d), None) => bail!("--depth: expected an approach in [0, 0.02] m, got {d}"),
        (None, Some(f)) if f.is_finite() && (0.0..=500.0).contains(&f) => Load::Force(f),
        (None, Some(f)) => bail!("--force: expected a normal force in [0, 500] N, got {f}"),
        _ => bail!("give exactly one of --depth and --force"),
    };
    let offset = args.offset.unwrap_or([0.0, 0.0]);
    if offset.iter().any(|v| v.abs() > 0.05) {
        bail!("--offset: expected offsets within 0.05 m of the pad centre, got {offset:?}");
    }
    if !args.rotation.is_finite() {
        bail!(
            "--rotation: expected an angle in degrees, got {}",
            args.rotation
        );
    }
    let catalogue = sim::IndentorCatalogue::load(&assets.indentors())?;
    let indentor = catalogue.get(&args.indentor)?;
    let orientation = nalgebra::UnitQuaternion::from_axis_angle(
        &nalgebra::Vector3::z_axis(),
        args.rotation.to_radians(),
    ) * indentor.orientation();
    let contact = Contact::pressed(indentor.shape.clone(), orientation, offset, 0.0);
    let model = tactx::sensors::load_one(&assets.sensors(), args.sensor)?;
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let (applied, obs, report) = probe(model.as_ref(), &indentor.name, contact, load, &mut rng);
    #[cfg(not(feature = "rerun"))]
    drop(applied);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.table());
    }
    if let Some(path) = &args.save {
        let img = match &obs {
            Observation::Daimon(o) => {
                let params =
                    sensor_models::DaimonParams::load(&assets.sensors().join("daimon.toml"))?;
                figures::daimon(o, &sensor_models::daimon::composite(o, &params))
            }
            Observation::EFlesh(o) => {
                let p = EFleshParams::load(&assets.sensors().join("eflesh.toml"))?;
                figures::eflesh(o, &p.magnetometers, p.width)
            }
            Observation::FlexiTac(o) => figures::flexitac(o),
        };
        figures::save_png(&img, path).context("--save")?;
        if !args.json {
            println!("saved {}", path.display());
        }
    }
    #[cfg(feature = "rerun")]
    if let Some(path) = &args.rrd {
        let daimon = sensor_models::DaimonParams::load(&assets.sensors().join("daimon.toml"))?;
        let (rec, tmp) = tactx::recording::create("tactx_probe", path)?;
        let base = format!("probe/{}/{}", args.sensor, indentor.name);
        tactx::recording::log_observation(&rec, &base, Some(applied.normal_force), &obs, &daimon)?;
        tactx::recording::finish(rec, &tmp, path)?;
        if !args.json {
            println!("saved {}", path.display());
        }
    }
    Ok(())
}

/// What the trajectory-parallel commands share: the simulator, the three sensor models, a
/// worker pool of `threads` (all cores by default) and a progress bar counting `what`.
fn workers(
    assets: &AssetPaths,
    threads: Option<usize>,
    what: &str,
) -> Result<(
    sim::Simulator,
    tactx::sensors::SensorSet,
    rayon::ThreadPool,
    indicatif::ProgressBar,
)> {
    let sim = sim::Simulator::load(&assets.gripper(), &assets.indentors())?;
    let sensors = tactx::sensors::SensorSet::load(&assets.sensors())?;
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

fn run_grasp(args: GraspArgs) -> Result<()> {
    let assets = AssetPaths::new(args.assets.clone().unwrap_or_else(default_dir));
    let exp = tactx::experiment::Experiment::load(&args.config)?;
    let (sim, sensors, pool, bar) = workers(&assets, args.threads, "grasps")?;
    let start = std::time::Instant::now();
    let rows = pool.install(|| tactx::grasp::survey(&sim, &sensors, &exp, &bar))?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    print!("{}", tactx::grasp::table(&rows));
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
        let tmp = path.with_extension("json.partial");
        std::fs::write(&tmp, serde_json::to_string_pretty(&rows)?)
            .with_context(|| format!("{}: cannot write", path.display()))?;
        std::fs::rename(&tmp, path)
            .with_context(|| format!("{}: cannot move into place", path.display()))?;
    }
    Ok(())
}

fn run_generate(args: GenerateArgs) -> Result<()> {
    let assets = AssetPaths::new(args.assets.clone().unwrap_or_else(default_dir));
    let exp = tactx::experiment::Experiment::load(&args.config)?;
    if exp.dataset.is_none() {
        bail!(
            "{}: section [dataset] is missing (trajectories_per_config, val_fraction)",
            args.config.display()
        );
    }
    let text = std::fs::read_to_string(&args.config)
        .with_context(|| format!("{}: cannot read", args.config.display()))?;
    let (sim, sensors, pool, bar) = workers(&assets, args.threads, "trajectories")?;
    let start = std::time::Instant::now();
    let manifest = pool.install(|| {
        tactx::dataset::generate::generate(&sim, &sensors, &exp, &text, &args.out, &bar)
    })?;
    bar.finish_and_clear();
    print!("{}", tactx::dataset::generate::summary(&manifest));
    println!(
        "written to {} in {:.1} s ({} threads)",
        args.out.display(),
        start.elapsed().as_secs_f64(),
        pool.current_num_threads()
    );
    Ok(())
}

fn run_train(args: TrainArgs) -> Result<()> {
    let exp = tactx::experiment::Experiment::load(&args.config)?;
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
    if let Some(n) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("--threads")?;
    }
    let seed = cfg.seed.unwrap_or(exp.seed);
    let start = std::time::Instant::now();
    let summary = tactx::train::trainer::train(
        &cfg,
        seed,
        &args.dataset,
        &args.out,
        &tactx::train::trainer::TrainOptions {
            resume: args.resume,
            stop_after: None,
            backend: args.backend,
            progress: true,
        },
    )?;
    if let Some(last) = summary.epochs.last() {
        println!("{}", tactx::train::trainer::epoch_line(last));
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

fn run_encode(args: EncodeArgs) -> Result<()> {
    let device = args.backend.device()?;
    let encoders = tactx::train::encode::load_encoders(&args.checkpoint, &device)?;
    let ds = tactx::dataset::manifest::Dataset::open(&args.dataset)?;
    let latents = tactx::train::encode::encode_dataset(&encoders, &ds, args.batch, false)?;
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
    tactx::train::encode::write_latents(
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
        tactx::reproduce::pct(v)
    } else {
        tactx::reproduce::fmt(v)
    }
}

fn run_evaluate(args: EvaluateArgs) -> Result<()> {
    let cfg = match &args.config {
        Some(p) => tactx::experiment::Experiment::load(p)?
            .evaluate
            .unwrap_or_default(),
        None => tactx::eval::EvalConfig::default(),
    };
    let e = tactx::eval::evaluate_run(
        &args.run,
        &cfg,
        &tactx::eval::EvalOptions {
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
        let pc = |k: &str| opt(m.pair_cosine[k].mean, false);
        println!(
            "{:<10} {:>7} {:>7} {:>7} {:>8} {:>10} {:>8} {:>8}",
            name,
            pc("D_DE"),
            pc("D_EF"),
            pc("D_FD"),
            opt(m.sensor_probe.as_ref().map(|s| s.accuracy), true),
            opt(m.transitive.mean, false),
            opt(m.objects.mean_self, true),
            opt(m.objects.mean_cross, true)
        );
        for n in &m.notes {
            println!("  note: {n}");
        }
    }
    let out = args.out.unwrap_or_else(|| tactx::eval::eval_dir(&args.run));
    println!(
        "evaluated {} ({}) into {} in {:.1} s",
        args.run.display(),
        e.objective.name(),
        out.display(),
        e.seconds
    );
    Ok(())
}

fn run_emulate(args: EmulateArgs) -> Result<()> {
    use std::io::Write;
    use tactx::emulate::Wire;
    let wire = match args.sensor {
        SensorKind::EFlesh => Wire::EFlesh(parse_eflesh_mode(&args.mode).context("--mode")?),
        SensorKind::FlexiTac => Wire::FlexiTac(parse_layout(&args.layout).context("--layout")?),
        SensorKind::Daimon => Wire::Daimon,
    };
    let mut exp = tactx::experiment::Experiment::load(&args.config)?;
    exp.protocol = tactx::emulate::at_rate(&exp.protocol, args.rate);
    exp.protocol
        .validate()
        .map_err(|e| anyhow::anyhow!("--rate: {e}"))?;
    let assets = AssetPaths::new(args.assets.clone().unwrap_or_else(default_dir));
    let sim = sim::Simulator::load(&assets.gripper(), &assets.indentors())?;
    let sensors = tactx::sensors::SensorSet::load(&assets.sensors())?;
    let names: Vec<String> = if args.indentor.is_empty() {
        sim.catalogue().names().map(String::from).collect()
    } else {
        for n in &args.indentor {
            sim.catalogue().get(n)?;
        }
        args.indentor.clone()
    };
    // The device end: a pseudo-terminal for the serial sensors, a listening socket for the
    // Daimon frame stream (which waits for its reader to connect).
    // `keep` holds the device's other end (the pty's slave, the listener) open, and tells how
    // many bytes still wait there for the reader.
    type Queued = Box<dyn Fn() -> u32>;
    let (mut master, path, keep): (Box<dyn Write + Send>, String, Queued) = if wire == Wire::Daimon
    {
        let path = args.listen.clone().unwrap_or_else(|| {
            std::env::temp_dir()
                .join(format!("tactx-daimon-{}.sock", std::process::id()))
                .display()
                .to_string()
        });
        let (stream, listener) = listen_frame_stream(&path, &args)?;
        (
            stream,
            path,
            Box::new(move || {
                let _open = &listener;
                0
            }),
        )
    } else {
        let pty = hardware::emulate::open_pty().map_err(|e| anyhow::anyhow!(e))?;
        println!(
            "emulating {} ({wire:?}, {} Hz) on {}",
            args.sensor.name(),
            args.rate,
            pty.path
        );
        std::io::stdout().flush()?;
        let slave = pty.slave;
        (
            Box::new(pty.master),
            pty.path,
            Box::new(move || hardware::emulate::unread(&slave)),
        )
    };
    std::thread::sleep(std::time::Duration::from_secs_f64(args.delay.max(0.0)));
    let finger = match args.finger.as_str() {
        "left" => 0,
        "right" => 1,
        f => bail!("--finger: expected left or right, got {f}"),
    };
    if !(args.idle >= 0.0 && args.idle.is_finite()) {
        bail!("--idle: expected seconds >= 0, got {}", args.idle);
    }
    let idle_frames = (args.idle * args.rate).round() as usize;
    // The next episode is simulated while the current one streams, so the device never
    // falls silent between grasps: frames go through a queue of about two seconds to a
    // writer that paces them.
    let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<u8>>(((2.0 * args.rate) as usize).max(16));
    let rate = args.rate;
    let device = path.clone();
    let writer = std::thread::spawn(move || -> Result<Box<dyn Write + Send>> {
        let mut pacer = hardware::emulate::Pacer::new(rate);
        for bytes in rx {
            // A reader busy for a moment fills the terminal's buffer; one that has taken
            // nothing for 5 s is gone.
            let (mut rest, mut progress) = (&bytes[..], std::time::Instant::now());
            while !rest.is_empty() {
                match master.write(rest) {
                    Ok(n) if n > 0 => {
                        rest = &rest[n..];
                        progress = std::time::Instant::now();
                    }
                    Ok(_) => {}
                    Err(e)
                        if matches!(
                            e.kind(),
                            std::io::ErrorKind::TimedOut
                                | std::io::ErrorKind::WouldBlock
                                | std::io::ErrorKind::Interrupted
                        ) => {}
                    Err(e) => bail!("{device}: cannot write: {e}"),
                }
                if !rest.is_empty() && progress.elapsed().as_secs() >= 5 {
                    bail!("{device}: no one is reading (nothing taken for 5 s)");
                }
            }
            pacer.wait();
        }
        master.flush()?;
        Ok(master)
    });
    let mut episode = 0u64;
    'episodes: while args.episodes.is_none_or(|n| episode < n) {
        let name = &names[episode as usize % names.len()];
        let rest = tactx::emulate::rest_observations(
            &sim,
            &sensors,
            args.sensor,
            name,
            idle_frames,
            sim::episode_seed(exp.seed, episode) ^ finger as u64,
        )?;
        let obs = tactx::emulate::episode_observations(
            &sim,
            &sensors,
            &exp,
            args.sensor,
            name,
            episode,
            finger,
        )?;
        for o in rest.iter().chain(&obs) {
            if tx
                .send(tactx::emulate::wire_bytes(o, wire, &sensors)?)
                .is_err()
            {
                break 'episodes; // the writer stopped: its error follows
            }
        }
        episode += 1;
    }
    drop(tx);
    let master = writer.join().expect("the writer does not panic")?;
    // The device disappears only once its reader has taken the last frames (a pty drops
    // what is still queued when its master closes), or after 10 s without a reader.
    let until = std::time::Instant::now() + std::time::Duration::from_secs(10);
    while keep() > 0 && std::time::Instant::now() < until {
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    std::thread::sleep(std::time::Duration::from_millis(100));
    drop(master);
    drop(keep);
    if wire == Wire::Daimon {
        let _ = std::fs::remove_file(&path);
    }
    Ok(())
}

/// Binds the Daimon frame stream at `address` (a socket path, or `host:port`), prints where,
/// and waits for one reader to connect.
fn listen_frame_stream(
    address: &str,
    args: &EmulateArgs,
) -> Result<(Box<dyn std::io::Write + Send>, Box<dyn std::any::Any>)> {
    use std::io::Write;
    let say = || -> Result<()> {
        println!(
            "emulating {} (frame stream, {} Hz) on {address}",
            args.sensor.name(),
            args.rate
        );
        std::io::stdout().flush()?;
        Ok(())
    };
    if hardware::daimon::is_socket_path(address) {
        let _ = std::fs::remove_file(address);
        let listener = std::os::unix::net::UnixListener::bind(address)
            .with_context(|| format!("--listen {address}: cannot bind"))?;
        say()?;
        let (stream, _) = listener
            .accept()
            .with_context(|| format!("{address}: accept"))?;
        Ok((Box::new(stream), Box::new(listener)))
    } else {
        let listener = std::net::TcpListener::bind(address)
            .with_context(|| format!("--listen {address}: cannot bind"))?;
        say()?;
        let (stream, _) = listener
            .accept()
            .with_context(|| format!("{address}: accept"))?;
        Ok((Box::new(stream), Box::new(listener)))
    }
}

fn parse_eflesh_mode(m: &str) -> Result<hardware::driver::EFleshMode> {
    Ok(match m {
        "binary" => hardware::driver::EFleshMode::Binary,
        "text" => hardware::driver::EFleshMode::Text,
        m => bail!("expected binary or text, got {m}"),
    })
}

fn parse_layout(l: &str) -> Result<hardware::flexitac::Layout> {
    Ok(match l {
        "12x16" => hardware::flexitac::Layout::R12X16,
        "12x32" => hardware::flexitac::Layout::R12X32,
        "16x32" => hardware::flexitac::Layout::R16X32,
        l => bail!("expected 12x16, 12x32 or 16x32, got {l}"),
    })
}

fn run_record(args: RecordArgs) -> Result<()> {
    use std::sync::atomic::{AtomicBool, Ordering};
    use tactx::record::*;
    let cfg = RecordConfig {
        seed: args.seed,
        val_fraction: args.val_fraction,
        rate_hz: args.rate,
        tolerance_s: args.tolerance.unwrap_or(0.5 / args.rate),
        gap_s: args.gap,
        lead_s: args.lead,
        max_trajectory_s: args.max_trajectory,
    };
    cfg.validate()?;
    let origin = args
        .flexitac_origin
        .split_once(',')
        .and_then(|(r, c)| Some((r.trim().parse().ok()?, c.trim().parse().ok()?)))
        .with_context(|| {
            format!(
                "--flexitac-origin: expected ROW,COL, got {}",
                args.flexitac_origin
            )
        })?;
    let opts = DeviceOptions {
        eflesh_mode: parse_eflesh_mode(&args.eflesh_mode).context("--eflesh-mode")?,
        flexitac_layout: parse_layout(&args.flexitac_layout).context("--flexitac-layout")?,
        flexitac_origin: origin,
        zero_frames: args.zero_frames,
        ..Default::default()
    };
    if args.left.kind == args.right.kind {
        bail!(
            "--left and --right are both {}: a pair needs two different sensors",
            args.left.kind
        );
    }
    let assets = AssetPaths::new(args.assets.clone().unwrap_or_else(default_dir));
    let catalogue = sim::IndentorCatalogue::load(&assets.indentors())?;
    let object_id = object_id(&catalogue, &args.object)?;
    let eflesh = EFleshParams::load(&assets.sensors().join("eflesh.toml"))?;
    let mut appender = Appender::open(&args.out, &cfg, eflesh.magnetometers.clone())?;
    let epoch = std::time::Instant::now();
    let sources = [
        open_device(&args.left, &opts, epoch).context("--left")?,
        open_device(&args.right, &opts, epoch).context("--right")?,
    ];
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst))
            .context("cannot install the Ctrl-C handler")?;
    }
    println!(
        "recording {} (left, {}) and {} (right, {}) at {} Hz into {}; zeroing, keep both untouched",
        args.left.kind,
        args.left.address,
        args.right.kind,
        args.right.address,
        args.rate,
        args.out.display()
    );
    let session = record(
        sources,
        &mut appender,
        &cfg,
        (&args.object, object_id),
        &stop,
        &StopWhen {
            trajectories: args.trajectories,
            duration_s: args.duration,
        },
        |e| match e {
            Event::Streaming => println!("streaming; grasp {} (Ctrl-C to stop)", args.object),
            Event::Contact => println!("contact: trajectory open"),
            Event::Wrote {
                id,
                frames,
                contact,
            } => println!("trajectory {id}: {frames} frames, {contact} in contact"),
        },
    )?;
    println!(
        "{}: wrote {} trajectories ({} in the dataset); {} paired frames, {} ticks dropped; \
         left {:?}, right {:?}",
        session.ended_by,
        session.written,
        session.total,
        session.paired,
        session.dropped,
        session.health[0],
        session.health[1]
    );
    Ok(())
}

fn run_reproduce(args: ReproduceArgs) -> Result<()> {
    if let Some(n) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("--threads")?;
    }
    let start = std::time::Instant::now();
    let report = tactx::reproduce::reproduce(
        &args.config,
        &args.out,
        &tactx::reproduce::ReproduceOptions {
            assets: AssetPaths::new(args.assets.clone().unwrap_or_else(default_dir)),
            backend: args.backend,
            progress: true,
            seeds: args.seeds,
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

#[cfg(feature = "rerun")]
fn run_view(args: ViewArgs) -> Result<()> {
    let assets = AssetPaths::new(args.assets.clone().unwrap_or_else(default_dir));
    let ds = tactx::dataset::manifest::Dataset::open(&args.dir)?;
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
    let eflesh = EFleshParams::load(&assets.sensors().join("eflesh.toml"))?;
    match &args.save {
        Some(path) => {
            let (rec, tmp) = tactx::recording::create("tactx_view", path)?;
            tactx::recording::log_trajectory(&rec, &ds, k, &catalogue, &daimon, &eflesh)?;
            tactx::recording::finish(rec, &tmp, path)?;
            println!("saved {}", path.display());
        }
        None => {
            let rec = rerun::RecordingStreamBuilder::new("tactx_view").spawn().map_err(|e| {
                let first = e.to_string().lines().next().unwrap_or_default().to_string();
                anyhow::anyhow!("cannot spawn a rerun viewer ({first}); install one (pip install rerun-sdk==0.36.3) or use --save FILE.rrd")
            })?;
            tactx::recording::log_trajectory(&rec, &ds, k, &catalogue, &daimon, &eflesh)?;
            rec.flush_blocking()?;
        }
    }
    Ok(())
}
