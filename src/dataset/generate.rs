//! `tactx generate`: the synthetic version of the paper's pretraining data.
//!
//! Every trajectory is one job: simulate the grasp, observe both fingers, gate, write its
//! shard atomically. Jobs run in parallel (rayon) and each depends only on (seed, trajectory
//! id), so the files are byte-identical whatever the thread count. A shard already on disk
//! that maps and checks is kept, so an interrupted run resumes; the manifest is written last,
//! so a folder without one is never mistaken for a finished dataset.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use sensor_models::Observation;
use sim::{Simulator, splitmix64};

use super::DatasetError;
use super::manifest::{FORMAT, Manifest, Split, TrajectoryEntry};
use super::pairing::{Mounting, contact_gate};
use super::shard::{Shard, ShardData, write_shard};
use crate::experiment::Experiment;
use crate::sensors::SensorSet;

/// The `[dataset]` section of an experiment preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetConfig {
    /// Trajectories per mounting configuration (the paper: about 445).
    pub trajectories_per_config: usize,
    /// Fraction of trajectories in the validation split (default: 0.2).
    #[serde(default = "default_val_fraction")]
    pub val_fraction: f64,
    /// Objects to use, cycled through in order (empty: the whole catalogue).
    #[serde(default)]
    pub indentors: Vec<String>,
}

fn default_val_fraction() -> f64 {
    0.2
}

/// Salt of the split draw, so it is independent of the trajectory's physics draws.
const SPLIT_SALT: u64 = 0x7370_6c69_745f_7631;

/// The episode-level split: each trajectory goes to validation with probability
/// `val_fraction`, from its own hash, so validation is spread across the recording order.
pub fn split_of(seed: u64, id: u64, val_fraction: f64) -> Split {
    let u = (splitmix64(seed ^ splitmix64(id ^ SPLIT_SALT)) >> 11) as f64 / (1u64 << 53) as f64;
    if u < val_fraction {
        Split::Val
    } else {
        Split::Train
    }
}

/// One planned trajectory.
#[derive(Debug, Clone)]
struct Job {
    id: u64,
    mounting: Mounting,
    object_id: usize,
    object: String,
}

/// Generates the dataset of `exp` (whose preset text is `config_text`) into `out`.
pub fn generate(
    sim: &Simulator,
    sensors: &SensorSet,
    exp: &Experiment,
    config_text: &str,
    out: &Path,
    progress: &indicatif::ProgressBar,
) -> anyhow::Result<Manifest> {
    let cfg = exp
        .dataset
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("the preset has no [dataset] section"))?;
    let config_sha256 = format!("{:x}", Sha256::digest(config_text.as_bytes()));
    let out_err = |what: String| DatasetError::Output {
        path: out.to_path_buf(),
        what,
    };
    let manifest_path = out.join("manifest.json");
    if manifest_path.exists() {
        let old = super::manifest::Dataset::open(out)?;
        if old.manifest.config_sha256 != config_sha256 {
            return Err(out_err(
                "holds a dataset made from another preset; choose another --out or delete it"
                    .into(),
            )
            .into());
        }
    }
    let shards = out.join("shards");
    std::fs::create_dir_all(&shards)
        .map_err(|e| out_err(format!("cannot create the output folder: {e}")))?;
    // Half-written shards of an interrupted run: never renamed into place, safe to drop.
    for entry in
        std::fs::read_dir(&shards).map_err(|e| out_err(format!("cannot list shards/: {e}")))?
    {
        let path = entry
            .map_err(|e| out_err(format!("cannot list shards/: {e}")))?
            .path();
        if path.extension().is_some_and(|x| x == "partial") {
            std::fs::remove_file(&path)
                .map_err(|e| out_err(format!("cannot remove {}: {e}", path.display())))?;
        }
    }

    let catalogue = sim.catalogue();
    let names: Vec<String> = if cfg.indentors.is_empty() {
        catalogue.names().map(String::from).collect()
    } else {
        cfg.indentors.clone()
    };
    let ids: Vec<usize> = names
        .iter()
        .map(|n| {
            catalogue
                .get(n)
                .map(|_| catalogue.names().position(|m| m == n).unwrap())
        })
        .collect::<Result<_, _>>()?;
    let mut jobs = Vec::new();
    for m in Mounting::ALL {
        for e in 0..cfg.trajectories_per_config {
            let k = e % names.len();
            jobs.push(Job {
                id: jobs.len() as u64,
                mounting: m,
                object_id: ids[k],
                object: names[k].clone(),
            });
        }
    }
    progress.set_length(jobs.len() as u64);
    let plan = Plan {
        sim,
        sensors,
        exp,
        cfg,
        out,
        config_sha256: &config_sha256,
    };
    let entries: Vec<TrajectoryEntry> = jobs
        .par_iter()
        .map(|job| {
            let entry = run_job(&plan, job);
            progress.inc(1);
            entry
        })
        .collect::<anyhow::Result<_>>()?;
    let manifest = Manifest {
        format: FORMAT.into(),
        config: config_text.into(),
        config_sha256,
        eflesh_magnetometers: sensors.eflesh.params().magnetometers.clone(),
        channels: CHANNELS.iter().map(|s| s.to_string()).collect(),
        rotation: ROTATION.into(),
        trajectories: entries,
    };
    manifest.write(out)?;
    Ok(manifest)
}

/// The units and encodings of the stored channels (copied into every manifest).
pub const CHANNELS: [&str; 5] = [
    "daimon: depth (mm, positive into the gel), shear x, shear y (mm); stored as int8 with a per-frame, per-channel float32 scale (mm per step): x = q * scale, error <= 0.39 % of the frame's channel peak",
    "eflesh: baseline-subtracted magnetic flux density (uT), float32, ordered x0, y0, z0, ..., x4, y4, z4",
    "flexitac: processed pressure clip(raw - baseline - 25, 0, 100) / 100 in [0, 1], float32, 12 rows (pad y) x 16 columns (pad x); raw wire bytes as uint8",
    "daimon image rows run along pad y (row 0 at -12 mm), columns along pad x",
    "contact: 1 if Daimon |depth| mean > 0.003 mm or FlexiTac grid mean > 0.01 (the paper's gate), else 0",
];

/// How the load-time rotation works (copied into every manifest).
pub const ROTATION: &str = "shards store each finger's reading as recorded; at load time the right finger's sensor is turned by 180 degrees about the gripper's approach axis (pad y): columns mirrored (x -> -x), in-plane x components negated, eFlesh chips at mirrored positions swapped; normal components keep their sign";

/// Simulates, observes and writes trajectory `id` (mounting `mounting`, object `object`) of
/// `exp` into `out/shards/`, as `generate` does for each of its jobs; returns its manifest
/// entry. The shard is kept if it is already there, checks, and came from the same preset
/// (here: the preset's TOML serialization).
pub fn write_trajectory(
    sim: &Simulator,
    sensors: &SensorSet,
    exp: &Experiment,
    out: &Path,
    mounting: Mounting,
    object: &str,
    id: u64,
) -> anyhow::Result<TrajectoryEntry> {
    let cfg = exp
        .dataset
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("the preset has no [dataset] section"))?;
    let object_id = sim
        .catalogue()
        .names()
        .position(|n| n == object)
        .ok_or_else(|| anyhow::anyhow!("unknown object {object}"))?;
    std::fs::create_dir_all(out.join("shards"))?;
    let job = Job {
        id,
        mounting,
        object_id,
        object: object.to_string(),
    };
    let config_sha256 = format!("{:x}", Sha256::digest(toml::to_string(exp)?.as_bytes()));
    run_job(
        &Plan {
            sim,
            sensors,
            exp,
            cfg,
            out,
            config_sha256: &config_sha256,
        },
        &job,
    )
}

/// What every job of one generation shares.
struct Plan<'a> {
    sim: &'a Simulator,
    sensors: &'a SensorSet,
    exp: &'a Experiment,
    cfg: &'a DatasetConfig,
    out: &'a Path,
    /// SHA-256 of the preset, stamped into every shard.
    config_sha256: &'a str,
}

fn run_job(plan: &Plan<'_>, job: &Job) -> anyhow::Result<TrajectoryEntry> {
    let Plan {
        sim,
        sensors,
        exp,
        cfg,
        out,
        config_sha256,
    } = *plan;
    let frames = exp.protocol.phases.total();
    let rel = format!("shards/traj-{:06}.safetensors", job.id);
    let path = out.join(&rel);
    let split = split_of(exp.seed, job.id, cfg.val_fraction);
    let sides = [job.mounting.left, job.mounting.right];
    let entry = |bytes: u64, time: Vec<f64>, contact: Vec<bool>| TrajectoryEntry {
        id: job.id,
        shard: rel.clone(),
        bytes,
        mounting: job.mounting.label(),
        pair: job.mounting.pair(),
        left: sides[0],
        right: sides[1],
        object_id: job.object_id,
        object: job.object.clone(),
        split,
        time,
        contact: contact.into_iter().map(u8::from).collect(),
    };
    // Resume: a finished shard (it was renamed into place whole) that maps and checks.
    if let Ok(len) = std::fs::metadata(&path).map(|m| m.len())
        && let Ok(shard) = Shard::open(&path, frames, sides, len)
        && shard.config_sha256() == Some(config_sha256)
    {
        return Ok(entry(len, shard.time(), shard.contact()));
    }
    let traj = sim.simulate(&job.object, &exp.protocol, exp.seed, job.id)?;
    let episode_seed = sim::episode_seed(exp.seed, job.id);
    let mut obs: [Vec<Observation>; 2] = [Vec::with_capacity(frames), Vec::with_capacity(frames)];
    for (side, kind) in sides.iter().enumerate() {
        // Each finger's sensor noise from its own stream of (seed, trajectory, side).
        let mut rng = ChaCha8Rng::seed_from_u64(splitmix64(episode_seed ^ (side as u64 + 1)));
        let model = sensors.get(*kind);
        obs[side] = traj
            .frames
            .iter()
            .map(|f| model.observe(&f.contacts[side], &mut rng))
            .collect();
    }
    let contact: Vec<bool> = (0..traj.frames.len())
        .map(|k| contact_gate([&obs[0][k], &obs[1][k]]))
        .collect();
    let pose = |p: &nalgebra::Isometry3<f64>| {
        let (t, q) = (p.translation.vector, p.rotation.coords);
        [t.x, t.y, t.z, q.x, q.y, q.z, q.w]
    };
    let data = ShardData {
        sensors: sides,
        time: traj.frames.iter().map(|f| f.time).collect(),
        opening: traj.frames.iter().map(|f| f.opening).collect(),
        grasp_force: traj.frames.iter().map(|f| f.grasp_force).collect(),
        normal_force: traj
            .frames
            .iter()
            .map(|f| [f.contacts[0].normal_force, f.contacts[1].normal_force])
            .collect(),
        indentor_pose: traj.frames.iter().map(|f| pose(&f.indentor_pose)).collect(),
        pad_poses: traj
            .frames
            .iter()
            .map(|f| [pose(&f.pad_poses[0]), pose(&f.pad_poses[1])])
            .collect(),
        contact: contact.clone(),
        obs,
        config_sha256: config_sha256.to_string(),
    };
    let bytes = write_shard(&path, &data)?;
    Ok(entry(bytes, data.time, contact))
}

/// The summary table of a manifest, laid out like the paper's "Pretraining data composition".
pub fn summary(m: &Manifest) -> String {
    use super::pairing::PairDataset;
    let mut out = String::new();
    let mut objects: Vec<&str> = m.trajectories.iter().map(|t| t.object.as_str()).collect();
    objects.sort();
    objects.dedup();
    out.push_str(&format!(
        "Objects ({}): {}\n",
        objects.len(),
        objects.join(", ")
    ));
    out.push_str(&format!(
        "{:<8} {:>8} {:>6} {:>6} {:>9} {:>9} {:>9} {:>10}\n",
        "pair", "configs", "traj", "val", "frames", "contact", "val fr.", "GB"
    ));
    let mut total = (0usize, 0usize, 0usize, 0usize, 0usize, 0u64);
    for p in PairDataset::ALL {
        let ts: Vec<_> = m.trajectories.iter().filter(|t| t.pair == p).collect();
        let mut configs: Vec<&str> = ts.iter().map(|t| t.mounting.as_str()).collect();
        configs.sort();
        configs.dedup();
        let frames: usize = ts.iter().map(|t| t.time.len()).sum();
        let contact: usize = ts
            .iter()
            .map(|t| t.contact.iter().filter(|&&c| c == 1).count())
            .sum();
        let val = ts.iter().filter(|t| t.split == Split::Val).count();
        let val_frames: usize = ts
            .iter()
            .filter(|t| t.split == Split::Val)
            .map(|t| t.time.len())
            .sum();
        let bytes: u64 = ts.iter().map(|t| t.bytes).sum();
        out.push_str(&format!(
            "{:<8} {:>8} {:>6} {:>6} {:>9} {:>9} {:>9} {:>10.3}\n",
            p.name(),
            configs.join("+"),
            ts.len(),
            val,
            frames,
            contact,
            val_frames,
            bytes as f64 / 1e9
        ));
        total = (
            total.0 + ts.len(),
            total.1 + val,
            total.2 + frames,
            total.3 + contact,
            total.4 + val_frames,
            total.5 + bytes,
        );
    }
    out.push_str(&format!(
        "{:<8} {:>8} {:>6} {:>6} {:>9} {:>9} {:>9} {:>10.3}\n",
        "total",
        6,
        total.0,
        total.1,
        total.2,
        total.3,
        total.4,
        total.5 as f64 / 1e9
    ));
    out
}
