//! `tactx emulate` and `tactx record`: the simulator behind a device's wire format, and
//! paired recording from two devices.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use sensor_models::{EFleshParams, SensorKind};

use sensor_models::SensorParams;

use super::AssetArgs;
use crate::emulate::Wire;
use crate::emulate::stream::{DRAIN, Device, STALL, spawn_writer};
use crate::experiment::Experiment;

/// The AnySkin board's serial mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EFleshModeArg {
    /// 82-byte binary frames.
    Binary,
    /// One text line of 20 numbers per frame.
    Text,
}

impl From<EFleshModeArg> for hardware::driver::EFleshMode {
    fn from(m: EFleshModeArg) -> Self {
        match m {
            EFleshModeArg::Binary => Self::Binary,
            EFleshModeArg::Text => Self::Text,
        }
    }
}

/// A FlexiTac pad layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LayoutArg {
    /// 12 x 16 (the paper's).
    #[value(name = "12x16")]
    R12x16,
    /// 12 x 32 (the firmware's default).
    #[value(name = "12x32")]
    R12x32,
    /// 16 x 32.
    #[value(name = "16x32")]
    R16x32,
}

impl From<LayoutArg> for hardware::flexitac::Layout {
    fn from(l: LayoutArg) -> Self {
        match l {
            LayoutArg::R12x16 => Self::R12X16,
            LayoutArg::R12x32 => Self::R12X32,
            LayoutArg::R16x32 => Self::R16X32,
        }
    }
}

/// A finger of the gripper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FingerArg {
    /// The left finger (0).
    Left,
    /// The right finger (1).
    Right,
}

/// Arguments of `tactx emulate`.
#[derive(Debug, Args)]
pub struct EmulateArgs {
    /// Sensor: eflesh, flexitac or daimon.
    #[arg(long)]
    sensor: SensorKind,
    /// Indentors to grasp, in turn [default: the whole catalogue].
    #[arg(long)]
    indentor: Vec<String>,
    /// eFlesh serial mode.
    #[arg(long, value_enum, default_value = "binary")]
    mode: EFleshModeArg,
    /// FlexiTac pad layout.
    #[arg(long, value_enum, default_value = "12x16")]
    layout: LayoutArg,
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
    /// Finger the emulated sensor sits on (its own contact and noise draws, as `tactx
    /// generate` makes them).
    #[arg(long, value_enum, default_value = "left")]
    finger: FingerArg,
    /// Daimon only: where to serve the frame stream, a socket path or host:port [default: a
    /// socket in the temporary folder].
    #[arg(long)]
    listen: Option<String>,
    #[command(flatten)]
    assets: AssetArgs,
}

/// Arguments of `tactx record`.
#[derive(Debug, Args)]
pub struct RecordArgs {
    /// Sensor on the left finger, as SENSOR:DEVICE: eflesh:/dev/ttyUSB0,
    /// flexitac:/dev/ttyACM0, daimon:/run/daimon.sock or daimon:127.0.0.1:5555.
    #[arg(long)]
    left: crate::record::DeviceSpec,
    /// Sensor on the right finger, as --left.
    #[arg(long)]
    right: crate::record::DeviceSpec,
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
    /// eFlesh board mode.
    #[arg(long, value_enum, default_value = "binary")]
    eflesh_mode: EFleshModeArg,
    /// FlexiTac pad layout.
    #[arg(long, value_enum, default_value = "12x16")]
    flexitac_layout: LayoutArg,
    /// Top-left taxel (row,col) of the 12 x 16 window of a larger FlexiTac pad.
    #[arg(long, default_value = "0,0")]
    flexitac_origin: String,
    /// Frames the eFlesh and Daimon baselines are the mean of.
    #[arg(long, default_value_t = 30)]
    zero_frames: usize,
    #[command(flatten)]
    assets: AssetArgs,
}

/// Runs `tactx emulate`.
pub fn emulate(args: EmulateArgs) -> Result<()> {
    let wire = match args.sensor {
        SensorKind::EFlesh => Wire::EFlesh(args.mode.into()),
        SensorKind::FlexiTac => Wire::FlexiTac(args.layout.into()),
        SensorKind::Daimon => Wire::Daimon,
    };
    let mut exp = Experiment::load(&args.config)?;
    exp.protocol = crate::emulate::at_rate(&exp.protocol, args.rate);
    exp.protocol
        .validate()
        .map_err(|e| anyhow::anyhow!("--rate: {e}"))?;
    if !(args.idle >= 0.0 && args.idle.is_finite()) {
        bail!("--idle: expected seconds >= 0, got {}", args.idle);
    }
    let assets = args.assets.paths();
    let sim = sim::Simulator::load(&assets.gripper(), &assets.indentors())?;
    let sensors = crate::sensors::SensorSet::load(&assets.sensors())?;
    let names = sim.catalogue().names_or_all(&args.indentor)?;
    let mut device = if wire == Wire::Daimon {
        let address = args.listen.clone().unwrap_or_else(|| {
            std::env::temp_dir()
                .join(format!("tactx-daimon-{}.sock", std::process::id()))
                .display()
                .to_string()
        });
        Device::frame_stream(&address, || {
            println!(
                "emulating {} (frame stream, {} Hz) on {address}",
                args.sensor.name(),
                args.rate
            );
            Ok(std::io::stdout().flush()?)
        })?
    } else {
        let d = Device::pty()?;
        println!(
            "emulating {} ({wire:?}, {} Hz) on {}",
            args.sensor.name(),
            args.rate,
            d.path
        );
        std::io::stdout().flush()?;
        d
    };
    std::thread::sleep(std::time::Duration::from_secs_f64(args.delay.max(0.0)));
    let finger = match args.finger {
        FingerArg::Left => 0,
        FingerArg::Right => 1,
    };
    let idle_frames = (args.idle * args.rate).round() as usize;
    let (tx, writer) = spawn_writer(device.take_sink(), args.rate, device.path.clone(), STALL);
    let mut episode = 0u64;
    'episodes: while args.episodes.is_none_or(|n| episode < n) {
        let name = &names[episode as usize % names.len()];
        let rest = crate::emulate::rest_observations(
            &sim,
            &sensors,
            args.sensor,
            name,
            idle_frames,
            sim::episode_seed(exp.seed, episode) ^ finger as u64,
        )?;
        let obs = crate::emulate::episode_observations(
            &sim,
            &sensors,
            exp.grasping(),
            args.sensor,
            name,
            episode,
            finger,
        )?;
        for o in rest.iter().chain(&obs) {
            if tx
                .send(crate::emulate::wire_bytes(o, wire, &sensors)?)
                .is_err()
            {
                break 'episodes; // the writer stopped: its error follows
            }
        }
        episode += 1;
    }
    drop(tx);
    let sink = writer.join().expect("the writer does not panic")?;
    device.close(sink, DRAIN);
    Ok(())
}

/// Runs `tactx record`.
pub fn record(args: RecordArgs) -> Result<()> {
    use crate::record::*;
    use std::sync::atomic::{AtomicBool, Ordering};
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
        eflesh_mode: args.eflesh_mode.into(),
        flexitac_layout: args.flexitac_layout.into(),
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
    let assets = args.assets.paths();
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
