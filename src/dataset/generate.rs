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

use sensor_models::Observation;
use sim::Simulator;

use super::manifest::{Manifest, Split, TrajectoryEntry};
use super::pairing::{Mounting, contact_gate};
use super::parts::PartSpec;
use super::shard::ShardData;
use super::writer::{DatasetWriter, TrajectoryMeta, split_of};
use crate::assets::AssetPaths;
use crate::config::Grasping;
use crate::sensors::SensorSet;
use serde::Serialize;

pub use crate::config::dataset::DatasetConfig;

/// What `tactx generate` takes from a preset: the grasping stages' seed and protocol, the
/// `[dataset]` section, the preset's text (stored in the manifest) and the assets; their
/// resolved settings identify the dataset ([`Generation::origin`]).
#[derive(Debug, Clone, Copy)]
pub struct Generation<'a> {
    /// Seed and protocol.
    pub grasping: Grasping<'a>,
    /// The `[dataset]` section.
    pub dataset: &'a DatasetConfig,
    /// The preset's text.
    pub preset_text: &'a str,
    /// The assets the simulator and sensors were loaded from.
    pub assets: &'a AssetPaths,
}

/// What a generated dataset's bytes depend on besides the code: its identity
/// ([`dataset::Origin`]), serialized in this field order.
#[derive(Serialize)]
struct GenerationSettings<'a> {
    stage: &'static str,
    format: &'static str,
    seed: u64,
    protocol: &'a sim::ProtocolConfig,
    dataset: &'a DatasetConfig,
    assets: std::collections::BTreeMap<String, String>,
}

impl Generation<'_> {
    /// The dataset's origin: the preset's text, and as its identity the seed, the protocol
    /// and the `[dataset]` section with every default filled in, and the SHA-256 of the
    /// gripper, indentor and sensor files.
    pub fn origin(&self) -> anyhow::Result<crate::dataset::Origin> {
        let a = self.assets;
        let settings = GenerationSettings {
            stage: "generate",
            format: crate::dataset::manifest::FORMAT,
            seed: self.grasping.seed,
            protocol: self.grasping.protocol,
            dataset: self.dataset,
            assets: a.digests(&[a.gripper(), a.indentors()], true)?,
        };
        Ok(crate::dataset::Origin {
            preset: self.preset_text.to_string(),
            settings: serde_json::to_string(&settings)?,
        })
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

/// Generates the dataset of `spec` into `out`.
pub fn generate(
    sim: &Simulator,
    sensors: &SensorSet,
    spec: &Generation,
    out: &Path,
    progress: &indicatif::ProgressBar,
) -> anyhow::Result<Manifest> {
    generate_part(sim, sensors, spec, out, PartSpec::WHOLE, progress)
}

/// Generates part `part` of the dataset of `spec` into `out`: the trajectories
/// [`PartSpec::holds`], their shards and `part.json` (`tactx merge` joins the parts); the
/// whole dataset, with its manifest, for [`PartSpec::WHOLE`]. Each shard is the same file
/// whatever the part count.
pub fn generate_part(
    sim: &Simulator,
    sensors: &SensorSet,
    spec: &Generation,
    out: &Path,
    part: PartSpec,
    progress: &indicatif::ProgressBar,
) -> anyhow::Result<Manifest> {
    let cfg = spec.dataset;
    let writer = open_writer(sensors, spec, out)?;
    let catalogue = sim.catalogue();
    let names = catalogue.names_or_all(&cfg.indentors)?;
    let ids: Vec<usize> = names
        .iter()
        .map(|n| catalogue.id(n))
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
    let total = jobs.len() as u64;
    jobs.retain(|j| part.holds(j.id));
    progress.set_length(jobs.len() as u64);
    let plan = Plan {
        sim,
        sensors,
        grasping: spec.grasping,
        cfg,
        writer: &writer,
    };
    let entries: Vec<TrajectoryEntry> = jobs
        .par_iter()
        .map(|job| {
            let entry = run_job(&plan, job);
            progress.inc(1);
            entry
        })
        .collect::<anyhow::Result<_>>()?;
    Ok(writer.finish_part(entries, part, total)?)
}

/// Simulates, observes and writes trajectory `id` (mounting `mounting`, object `object`) of
/// `spec` into `out/shards/`, as `generate` does for each of its jobs; returns its manifest
/// entry. The shard is kept if it is already there, checks, and came from the same preset.
pub fn write_trajectory(
    sim: &Simulator,
    sensors: &SensorSet,
    spec: &Generation,
    out: &Path,
    mounting: Mounting,
    object: &str,
    id: u64,
) -> anyhow::Result<TrajectoryEntry> {
    let cfg = spec.dataset;
    let object_id = sim.catalogue().id(object)?;
    let job = Job {
        id,
        mounting,
        object_id,
        object: object.to_string(),
    };
    let writer = open_writer(sensors, spec, out)?;
    run_job(
        &Plan {
            sim,
            sensors,
            grasping: spec.grasping,
            cfg,
            writer: &writer,
        },
        &job,
    )
}

/// The dataset writer of `spec` into `out`.
fn open_writer(
    sensors: &SensorSet,
    spec: &Generation,
    out: &Path,
) -> anyhow::Result<DatasetWriter> {
    Ok(DatasetWriter::open(
        out,
        spec.origin()?,
        sensors.eflesh.params().magnetometers.clone(),
        &[],
        |_| {
            "holds a dataset of other settings (preset, defaults or asset files); choose another --out or delete it".into()
        },
    )?)
}

/// What every job of one generation shares.
struct Plan<'a> {
    sim: &'a Simulator,
    sensors: &'a SensorSet,
    grasping: Grasping<'a>,
    cfg: &'a DatasetConfig,
    writer: &'a DatasetWriter,
}

fn run_job(plan: &Plan<'_>, job: &Job) -> anyhow::Result<TrajectoryEntry> {
    let Plan {
        sim,
        sensors,
        grasping,
        cfg,
        writer,
    } = *plan;
    let frames = grasping.protocol.phases.total();
    let meta = TrajectoryMeta {
        id: job.id,
        mounting: job.mounting,
        object_id: job.object_id,
        object: job.object.clone(),
        split: split_of(grasping.seed, job.id, cfg.val_fraction),
    };
    let sides = [job.mounting.left, job.mounting.right];
    // Resume: a finished shard of this preset is kept.
    if let Some(entry) = writer.existing(&meta, frames) {
        return Ok(entry);
    }
    // Each pad's skin shears as its own sensor's does.
    let traj = sim.simulate_with_skins(
        &job.object,
        grasping.protocol,
        grasping.seed,
        job.id,
        sensors.skins(sides[0], sides[1]),
    )?;
    let mut obs: [Vec<Observation>; 2] = [Vec::with_capacity(frames), Vec::with_capacity(frames)];
    for (side, kind) in sides.iter().enumerate() {
        // Each finger's sensor noise from its own stream of (seed, trajectory, side).
        let mut rng =
            ChaCha8Rng::seed_from_u64(sim::finger_noise_seed(grasping.seed, job.id, side));
        let model = sensors.get(*kind);
        // In time order through one film: FlexiTac's Velostat remembers the trajectory's load.
        let frames: Vec<(f64, &sensor_models::Contact)> = traj
            .frames
            .iter()
            .map(|f| (f.time, &f.contacts[side]))
            .collect();
        obs[side] = model.observe_sequence(&frames, &mut rng);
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
        contact,
        obs,
        config_sha256: String::new(),
    };
    Ok(writer.write_shard(&meta, data)?)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The origin of the ci preset's text `text` (with `twist` as its protocol's twist range)
    /// and the assets in `assets`.
    fn origin(text: &str, twist: f64, assets: &AssetPaths) -> crate::dataset::Origin {
        let exp = crate::config::Experiment::from_text(text, Path::new("ci.toml")).unwrap();
        let protocol = sim::ProtocolConfig {
            twist_range: twist,
            ..exp.protocol.clone()
        };
        Generation {
            grasping: Grasping {
                seed: exp.seed,
                protocol: &protocol,
            },
            dataset: exp.dataset.as_ref().unwrap(),
            preset_text: text,
            assets,
        }
        .origin()
        .unwrap()
    }

    #[test]
    fn the_identity_follows_defaults_and_asset_files_not_comments() {
        let shipped = AssetPaths::new(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"));
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/ci.toml"),
        )
        .unwrap();
        let twist = sim::ProtocolConfig::default().twist_range;
        let base = origin(&text, twist, &shipped);
        assert_eq!(base.preset, text);
        assert!(
            base.settings.contains("\"twist_range\""),
            "{}",
            base.settings
        );
        assert!(base.settings.contains("\"sensors/daimon.toml\""));
        // A comment is not a setting.
        let commented = format!("# a note\n{text}");
        assert_eq!(origin(&commented, twist, &shipped).sha256(), base.sha256());
        // A default the preset leaves out is.
        assert_ne!(origin(&text, 0.0, &shipped).sha256(), base.sha256());
        // So is every sensor file.
        let tmp = tempfile::tempdir().unwrap();
        let copy = AssetPaths::new(tmp.path());
        std::fs::create_dir(copy.sensors()).unwrap();
        for f in [shipped.gripper(), shipped.indentors()] {
            std::fs::copy(&f, tmp.path().join(f.file_name().unwrap())).unwrap();
        }
        for e in std::fs::read_dir(shipped.sensors()).unwrap() {
            let f = e.unwrap().path();
            std::fs::copy(&f, copy.sensors().join(f.file_name().unwrap())).unwrap();
        }
        assert_eq!(origin(&text, twist, &copy).sha256(), base.sha256());
        let eflesh = copy.sensors().join("eflesh.toml");
        let edited = format!("{}\n# edited\n", std::fs::read_to_string(&eflesh).unwrap());
        std::fs::write(&eflesh, edited).unwrap();
        assert_ne!(origin(&text, twist, &copy).sha256(), base.sha256());
    }
}
