//! `tactx record`: paired data from two real sensors (or anything else behind a
//! [`TactileSource`]) into a dataset in exactly the format `tactx generate` writes.
//!
//! - **Pairing** (the paper's Appendix A): both streams are read on one host clock and
//!   resampled to a matched rate; at each tick each stream's sample nearest in time is taken,
//!   and a tick where either is farther than the tolerance is dropped (and counted).
//! - **Contact gating**: every paired frame is labelled with the same gate as generated data
//!   ([`contact_gate`]).
//! - **Trajectories**: one grasp is one trajectory: it opens `lead_s` before the first contact
//!   frame and closes `lead_s` after the last, once contact has been off for `gap_s` (or at
//!   `max_trajectory_s`); idle time between grasps is not stored.
//! - **Writing**: each trajectory's shard is written atomically, then the manifest
//!   (atomically, with the trajectory appended), so an interruption, a device that
//!   disappears or Ctrl-C never loses a trajectory already written; a rerun appends to the
//!   same dataset.
//!
//! A recorded shard has the generated shard's tensors; what a real rig does not measure
//! (pad opening, grasp force, normal forces, poses) is NaN.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use sensor_models::{Health, Sample, SensorKind, TactileSource};

use crate::dataset::manifest::{Manifest, TrajectoryEntry};
use crate::dataset::pairing::Mounting;
use crate::dataset::shard::ShardData;

mod pairing;
use crate::dataset::writer::{DatasetWriter, TrajectoryMeta, split_of};
pub use pairing::{PairedFrame, Pairer, Segmenter};

/// The settings of a recorded dataset: stored as its manifest's `config`, and the same for
/// every session that appends to it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordConfig {
    /// Seed of the episode-level split draw.
    pub seed: u64,
    /// Fraction of trajectories in the validation split.
    pub val_fraction: f64,
    /// Matched rate both streams are resampled to (Hz).
    pub rate_hz: f64,
    /// Largest distance between a tick and a stream's nearest sample (s).
    pub tolerance_s: f64,
    /// No-contact time that ends a trajectory (s).
    pub gap_s: f64,
    /// No-contact time kept before the first and after the last contact frame (s).
    pub lead_s: f64,
    /// Longest trajectory (s); a longer grasp is cut into several.
    pub max_trajectory_s: f64,
}

impl Default for RecordConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            val_fraction: 0.2,
            rate_hz: 30.0,
            tolerance_s: 1.0 / 60.0,
            gap_s: 1.0,
            lead_s: 0.5,
            max_trajectory_s: 60.0,
        }
    }
}

#[derive(Serialize)]
struct ConfigFile<'a> {
    record: &'a RecordConfig,
}

impl RecordConfig {
    /// Checks every field, naming the one that is wrong.
    pub fn validate(&self) -> Result<()> {
        let pos = |name: &str, v: f64| -> Result<()> {
            if !(v.is_finite() && v > 0.0) {
                bail!("record.{name}: expected a positive number, got {v}");
            }
            Ok(())
        };
        pos("rate_hz", self.rate_hz)?;
        pos("tolerance_s", self.tolerance_s)?;
        pos("gap_s", self.gap_s)?;
        pos("max_trajectory_s", self.max_trajectory_s)?;
        if !(self.lead_s.is_finite() && self.lead_s >= 0.0) {
            bail!("record.lead_s: expected seconds >= 0, got {}", self.lead_s);
        }
        if !(0.0..1.0).contains(&self.val_fraction) {
            bail!(
                "record.val_fraction: expected 0 <= f < 1, got {}",
                self.val_fraction
            );
        }
        Ok(())
    }

    /// The manifest's `config` text.
    pub fn to_toml(&self) -> String {
        format!(
            "# Recorded with tactx record: pairing, gating and segmentation settings.\n{}",
            toml::to_string(&ConfigFile { record: self }).expect("plain fields")
        )
    }

    fn frames(&self, seconds: f64) -> usize {
        (seconds * self.rate_hz).round() as usize
    }
}

/// Which sensor on which device: `eflesh:/dev/ttyUSB0`, `flexitac:/dev/ttyACM0`,
/// `daimon:/run/daimon.sock` or `daimon:127.0.0.1:5555`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeviceSpec {
    /// The sensor.
    pub kind: SensorKind,
    /// Serial device, socket path or `host:port`.
    pub address: String,
}

impl std::str::FromStr for DeviceSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (kind, address) = s.split_once(':').ok_or_else(|| {
            format!(
                "{s}: expected SENSOR:DEVICE, e.g. eflesh:/dev/ttyUSB0 or daimon:127.0.0.1:5555"
            )
        })?;
        let kind = SensorKind::parse(kind).ok_or_else(|| {
            format!("{s}: unknown sensor {kind}; expected daimon, eflesh or flexitac")
        })?;
        if address.is_empty() {
            return Err(format!("{s}: no device after the sensor"));
        }
        Ok(Self {
            kind,
            address: address.to_string(),
        })
    }
}

/// How the devices are read.
#[derive(Debug, Clone)]
pub struct DeviceOptions {
    /// eFlesh board mode.
    pub eflesh_mode: hardware::driver::EFleshMode,
    /// eFlesh serial rate (baud).
    pub eflesh_baud: u32,
    /// FlexiTac pad layout.
    pub flexitac_layout: hardware::flexitac::Layout,
    /// The 12 x 16 window of a larger FlexiTac pad (row, column).
    pub flexitac_origin: (usize, usize),
    /// FlexiTac serial rate (baud).
    pub flexitac_baud: u32,
    /// Frames the eFlesh and Daimon baselines are the mean of (FlexiTac's host takes the
    /// median of its first 30, as its public software does).
    pub zero_frames: usize,
}

impl Default for DeviceOptions {
    fn default() -> Self {
        Self {
            eflesh_mode: hardware::driver::EFleshMode::Binary,
            eflesh_baud: 115_200,
            flexitac_layout: hardware::flexitac::Layout::R12X16,
            flexitac_origin: (0, 0),
            flexitac_baud: 2_000_000,
            zero_frames: 30,
        }
    }
}

/// Opens the driver of `spec`, its samples timestamped from `epoch`.
pub fn open_device(
    spec: &DeviceSpec,
    opts: &DeviceOptions,
    epoch: Instant,
) -> Result<Box<dyn TactileSource>> {
    use hardware::driver::*;
    let a = &spec.address;
    Ok(match spec.kind {
        SensorKind::EFlesh => Box::new(
            EFleshDriver::new(
                a,
                open_serial(a, opts.eflesh_baud)?,
                opts.eflesh_mode,
                opts.zero_frames,
            )
            .with_epoch(epoch),
        ),
        SensorKind::FlexiTac => Box::new(
            FlexiTacDriver::new(
                a,
                open_serial(a, opts.flexitac_baud)?,
                opts.flexitac_layout,
                opts.flexitac_origin,
            )?
            .with_epoch(epoch),
        ),
        SensorKind::Daimon => Box::new(
            DaimonDriver::new(a, open_frame_stream(a)?, opts.zero_frames).with_epoch(epoch),
        ),
    })
}

/// Marks every channel the rig does not measure (CHANNELS has the rest).
pub const RECORDED: &str = "recorded (tactx record): opening, grasp_force, normal_force, indentor_pose and pad_poses are NaN (not measured); time is the host clock from the trajectory's first frame";

/// A dataset folder that recorded trajectories are appended to.
#[derive(Debug)]
pub struct Appender {
    writer: DatasetWriter,
}

impl Appender {
    /// Opens `dir` for appending (creating the dataset if it has no manifest yet). A dataset
    /// of other settings, or generated rather than recorded, is refused in one line.
    pub fn open(
        dir: &Path,
        cfg: &RecordConfig,
        eflesh_magnetometers: Vec<[f64; 2]>,
    ) -> Result<Self> {
        let writer = DatasetWriter::open(
            dir,
            crate::dataset::Origin::resolved(cfg.to_toml()),
            eflesh_magnetometers,
            &[RECORDED],
            |old| {
                format!(
                    "holds a dataset of other settings; append with the same settings ({}) or choose another --out",
                    old.config
                        .lines()
                        .filter(|l| !l.starts_with('#') && l.contains('='))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            },
        )?;
        Ok(Self { writer })
    }

    /// Trajectories in the dataset.
    pub fn trajectories(&self) -> usize {
        self.writer.manifest().trajectories.len()
    }

    /// The manifest as written.
    pub fn manifest(&self) -> &Manifest {
        self.writer.manifest()
    }

    /// Writes one trajectory (its shard, then the manifest with it appended).
    pub fn append(
        &mut self,
        mounting: Mounting,
        object: &str,
        object_id: usize,
        frames: Vec<PairedFrame>,
        cfg: &RecordConfig,
    ) -> Result<&TrajectoryEntry> {
        if frames.is_empty() {
            bail!("a trajectory needs at least one frame");
        }
        let id = self.writer.next_id();
        let meta = TrajectoryMeta {
            id,
            mounting,
            object_id,
            object: object.to_string(),
            split: split_of(cfg.seed, id, cfg.val_fraction),
        };
        let n = frames.len();
        let t0 = frames[0].time;
        let nan = f64::NAN;
        let time = frames.iter().map(|f| f.time - t0).collect();
        let contact = frames.iter().map(|f| f.contact).collect();
        let (left, right) = frames.into_iter().map(|f| f.obs.into()).unzip();
        let data = ShardData {
            sensors: [mounting.left, mounting.right],
            time,
            opening: vec![nan; n],
            grasp_force: vec![nan; n],
            normal_force: vec![[nan; 2]; n],
            indentor_pose: vec![[nan; 7]; n],
            pad_poses: vec![[[nan; 7]; 2]; n],
            contact,
            obs: [left, right],
            config_sha256: String::new(),
        };
        let entry = self.writer.write_shard(&meta, data)?;
        Ok(self.writer.append(entry)?)
    }
}

/// When a session stops.
#[derive(Debug, Clone, Default)]
pub struct StopWhen {
    /// After this many trajectories of this session.
    pub trajectories: Option<usize>,
    /// After this long (s).
    pub duration_s: Option<f64>,
}

/// What happened during a session, for the caller to print.
#[derive(Debug, Clone)]
pub enum Event {
    /// Both sources are zeroed and streaming.
    Streaming,
    /// Contact: a grasp has opened a trajectory.
    Contact,
    /// A trajectory was written.
    Wrote {
        /// Its id in the dataset.
        id: u64,
        /// Frames.
        frames: usize,
        /// Contact frames.
        contact: usize,
    },
}

/// The outcome of a session.
#[derive(Debug, Clone)]
pub struct Session {
    /// Trajectories this session wrote.
    pub written: usize,
    /// Trajectories in the dataset now.
    pub total: usize,
    /// Paired frames seen.
    pub paired: u64,
    /// Ticks dropped by the pairing (a stream had no sample within the tolerance).
    pub dropped: u64,
    /// Each source's health at the end, left then right.
    pub health: [Health; 2],
    /// Why the session ended.
    pub ended_by: String,
}

enum Msg {
    Sample(usize, Sample),
    End(usize, Option<String>),
}

/// Records from `sources` (left, right) into `appender` until `stop` is set (Ctrl-C), a
/// stop condition is met, or a source ends. The open trajectory is closed and written
/// first in every case; a source that failed is then an error naming it, with the count of
/// what was kept.
#[allow(clippy::too_many_arguments)]
pub fn record(
    sources: [Box<dyn TactileSource>; 2],
    appender: &mut Appender,
    cfg: &RecordConfig,
    object: (&str, usize),
    stop: &AtomicBool,
    when: &StopWhen,
    mut on_event: impl FnMut(&Event),
) -> Result<Session> {
    cfg.validate()?;
    let mounting = Mounting {
        left: sources[0].kind(),
        right: sources[1].kind(),
    };
    if mounting.left == mounting.right {
        bail!(
            "--left and --right are both {}: a pair needs two different sensors",
            mounting.left
        );
    }
    let names = [sources[0].name().to_string(), sources[1].name().to_string()];
    let health: [Arc<Mutex<Health>>; 2] = [0, 1].map(|_| Arc::new(Mutex::new(Health::Zeroing)));
    let (tx, rx) = mpsc::channel();
    for (side, mut src) in sources.into_iter().enumerate() {
        let (tx, health) = (tx.clone(), health[side].clone());
        // Readers block in the driver; they end with their stream, or at the first send
        // after the session is over.
        std::thread::spawn(move || {
            loop {
                let r = src.next_sample();
                *health.lock().expect("not poisoned") = src.health();
                let msg = match r {
                    Ok(Some(s)) => Msg::Sample(side, s),
                    Ok(None) => Msg::End(side, None),
                    Err(e) => Msg::End(side, Some(e.to_string())),
                };
                let last = matches!(msg, Msg::End(..));
                if tx.send(msg).is_err() || last {
                    break;
                }
            }
        });
    }
    drop(tx);
    let mut pairer = Pairer::new(cfg.rate_hz, cfg.tolerance_s);
    let mut seg = Segmenter::new(cfg);
    let started = Instant::now();
    let (mut written, mut paired, mut streaming) = (0usize, 0u64, false);
    let mut failure: Option<String> = None;
    let mut ended = [false; 2];
    // The first stream to end, and when: the other's samples up to that stream's last one
    // (perhaps still on their way) are paired before the session ends.
    let mut first_end: Option<(usize, Instant)> = None;
    let mut last = [f64::NEG_INFINITY; 2];
    let mut write = |traj: Vec<PairedFrame>,
                     written: &mut usize,
                     on_event: &mut dyn FnMut(&Event)|
     -> Result<()> {
        let e = appender.append(mounting, object.0, object.1, traj, cfg)?;
        *written += 1;
        on_event(&Event::Wrote {
            id: e.id,
            frames: e.time.len(),
            contact: e.contact.iter().filter(|&&c| c == 1).count(),
        });
        Ok(())
    };
    let ended_by = loop {
        if stop.load(Ordering::SeqCst) {
            break "interrupted".to_string();
        }
        if when.trajectories.is_some_and(|n| written >= n) {
            break format!("{written} trajectories recorded");
        }
        if when
            .duration_s
            .is_some_and(|d| started.elapsed().as_secs_f64() >= d)
        {
            break "the duration elapsed".to_string();
        }
        match rx.recv_timeout(Duration::from_millis(50)) {
            Ok(Msg::Sample(side, s)) => {
                if !streaming && pairer.has_samples(1 - side) {
                    streaming = true;
                    on_event(&Event::Streaming);
                }
                last[side] = s.time_s;
                pairer.push(side, s);
            }
            Ok(Msg::End(side, err)) => {
                pairer.end(side);
                ended[side] = true;
                first_end.get_or_insert((side, Instant::now()));
                if let Some(e) = err {
                    failure = Some(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => {}
        }
        for f in pairer.pop() {
            paired += 1;
            let open = seg.in_contact();
            if let Some(traj) = seg.push(f) {
                write(traj, &mut written, &mut on_event)?;
            } else if !open && seg.in_contact() {
                on_event(&Event::Contact);
            }
        }
        if let Some((side, at)) = first_end
            && (ended[1 - side]
                || last[1 - side] >= last[side]
                || at.elapsed() > Duration::from_secs(1))
        {
            break match &failure {
                Some(e) => e.clone(),
                None => format!("{} {}: end of stream", ["left", "right"][side], names[side]),
            };
        }
    };
    // Whatever is open ends here, cleanly.
    pairer.end(0);
    pairer.end(1);
    for f in pairer.pop() {
        paired += 1;
        if let Some(traj) = seg.push(f) {
            write(traj, &mut written, &mut on_event)?;
        }
    }
    if let Some(traj) = seg.close() {
        write(traj, &mut written, &mut on_event)?;
    }
    let session = Session {
        written,
        total: appender.trajectories(),
        paired,
        dropped: pairer.dropped,
        health: [0, 1].map(|s| health[s].lock().expect("not poisoned").clone()),
        ended_by,
    };
    if let Some(e) = failure {
        bail!(
            "{e}; the {} trajectories already written to {} are intact ({} this session)",
            session.total,
            appender.writer.dir().display(),
            session.written
        );
    }
    Ok(session)
}

/// Resolves `object` in the indentor catalogue of `assets` (its id is its index, as in
/// generated data).
pub fn object_id(catalogue: &sim::IndentorCatalogue, object: &str) -> Result<usize> {
    catalogue.id(object).context("--object")
}

#[cfg(test)]
mod tests {
    use super::pairing::tests::support::{ef, ft, sample};
    use super::*;
    use crate::dataset::Dataset;
    use std::collections::VecDeque;

    /// A device replaying `samples`, then failing as an unplugged one does, or (`fails`
    /// false) streaming on at its own pace as a live one does.
    struct Scripted {
        kind: SensorKind,
        samples: VecDeque<Sample>,
        fails: bool,
        t: f64,
    }

    impl TactileSource for Scripted {
        fn kind(&self) -> SensorKind {
            self.kind
        }
        fn name(&self) -> &str {
            "scripted"
        }
        fn next_sample(&mut self) -> Result<Option<Sample>, sensor_models::SourceError> {
            match self.samples.pop_front() {
                Some(s) => {
                    self.t = s.time_s;
                    Ok(Some(s))
                }
                None if self.fails => Err(sensor_models::SourceError::disconnected(
                    "/dev/ttyACM0",
                    "No such device",
                )),
                None => {
                    std::thread::sleep(Duration::from_millis(5));
                    self.t += 0.1;
                    Ok(Some(sample(self.t, ef(1.0))))
                }
            }
        }
        fn zero(&mut self) {}
        fn health(&self) -> Health {
            Health::Ok
        }
    }

    #[test]
    fn a_device_lost_mid_grasp_is_named_and_every_trajectory_stays() {
        let cfg = RecordConfig {
            rate_hz: 10.0,
            gap_s: 0.5,
            lead_s: 0.2,
            val_fraction: 0.0,
            ..Default::default()
        };
        // FlexiTac: 10 idle, 8 contact, 10 idle (one grasp, closed), 5 contact, then the
        // device is unplugged mid-grasp; eFlesh streams on.
        let contact: Vec<bool> = [(10, false), (8, true), (10, false), (5, true)]
            .iter()
            .flat_map(|&(n, c)| std::iter::repeat_n(c, n))
            .collect();
        let at = |k: usize| k as f64 * 0.1;
        let left = Scripted {
            kind: SensorKind::EFlesh,
            samples: (0..60).map(|k| sample(at(k), ef(1.0))).collect(),
            fails: false,
            t: 0.0,
        };
        let right = Scripted {
            kind: SensorKind::FlexiTac,
            samples: (contact.iter().enumerate())
                .map(|(k, &c)| sample(at(k), ft(if c { 0.5 } else { 0.0 })))
                .collect(),
            fails: true,
            t: 0.0,
        };
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("rec");
        // The shipped cross of five magnetometers (a layout the load-time rotation accepts).
        let cross = vec![
            [0.0, 0.0],
            [0.009, 0.0],
            [0.0, 0.009],
            [-0.009, 0.0],
            [0.0, -0.009],
        ];
        let mut appender = Appender::open(&dir, &cfg, cross).unwrap();
        let mut wrote = Vec::new();
        let err = record(
            [Box::new(left), Box::new(right)],
            &mut appender,
            &cfg,
            ("small_ball", 0),
            &AtomicBool::new(false),
            &StopWhen::default(),
            |e| {
                if let Event::Wrote { frames, .. } = e {
                    wrote.push(*frames)
                }
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("/dev/ttyACM0: the device stopped answering: No such device")
                && err.contains("the 2 trajectories already written"),
            "{err}"
        );
        // The closed grasp with its lead and tail, and the open one up to the last frame.
        assert_eq!(wrote, [12, 7]);
        let ds = Dataset::open(&dir).unwrap();
        assert_eq!(ds.manifest.trajectories.len(), 2);
        for (k, t) in ds.manifest.trajectories.iter().enumerate() {
            assert_eq!(t.time.len(), wrote[k]);
            assert_eq!(ds.shard(k).unwrap().contact().len(), wrote[k]);
        }
    }

    #[test]
    fn device_specs_name_what_is_wrong() {
        let d: DeviceSpec = "daimon:127.0.0.1:5555".parse().unwrap();
        assert_eq!(
            (d.kind, d.address.as_str()),
            (SensorKind::Daimon, "127.0.0.1:5555")
        );
        assert!(
            "gelsight:/dev/x"
                .parse::<DeviceSpec>()
                .unwrap_err()
                .contains("unknown sensor")
        );
        assert!(
            "/dev/ttyUSB0"
                .parse::<DeviceSpec>()
                .unwrap_err()
                .contains("SENSOR:DEVICE")
        );
    }
}
