//! `tactx demos`: the scripted expert's demonstrations of one task, observed through every
//! sensor, written through the `dataset` crate's episode writer (one file per episode,
//! atomic, the manifest last; a rerun keeps finished episodes).

use std::path::Path;

use anyhow::Result;
use rayon::prelude::*;

use dataset::episodes::{CameraEntry, DEMOS_FORMAT, DemoManifest, DemoWriter, EpisodeEntry};
use sensor_models::SensorKind;

use super::rollout::{Harness, run_episode};
use super::{ExpertPolicy, Policy};

/// Every sensor, in the order demonstrations store them.
pub const SENSORS: [SensorKind; 3] = [SensorKind::Daimon, SensorKind::EFlesh, SensorKind::FlexiTac];

/// What the demonstrations of `h`'s task by the expert (`tactile` or not) depend on besides
/// the code and the episode count (a folder grows episode by episode), serialized in this
/// field order: their identity ([`dataset::Origin`]).
#[derive(serde::Serialize)]
struct DemoSettings<'a> {
    stage: &'static str,
    format: &'static str,
    task: &'static str,
    policy: String,
    seed: u64,
    control_hz: f64,
    tasks: &'a sim::task::TasksConfig,
    observe: &'a [SensorKind],
    cameras: Option<&'a sim::task::Cameras>,
    assets: std::collections::BTreeMap<String, String>,
}

/// The origin of the demonstrations of `h`'s task by the expert (`tactile` or not), from the
/// preset `preset_text` with the assets `assets`: the seed, the `[tasks]` section, the
/// observing sensors and the cameras with every default filled in, and the SHA-256 of the
/// arm, gripper and sensor files.
pub fn origin(
    h: &Harness,
    tactile: bool,
    preset_text: &str,
    assets: &crate::assets::AssetPaths,
) -> Result<dataset::Origin> {
    let settings = DemoSettings {
        stage: "demos",
        format: DEMOS_FORMAT,
        task: h.task.name(),
        policy: ExpertPolicy::new(tactile).name(),
        seed: h.seed,
        control_hz: sim::arm::CONTROL_HZ,
        tasks: h.tasks,
        observe: h.observe,
        cameras: h.cameras,
        assets: assets.digests(&[assets.arm(), assets.gripper()], true)?,
    };
    Ok(dataset::Origin {
        preset: preset_text.into(),
        settings: serde_json::to_string(&settings)?,
    })
}

/// Writes episodes `0..episodes` of `h`'s task by the expert (`tactile` or not), of
/// `origin` ([`origin`]), into `out`, in parallel on the current rayon pool; the files are
/// the same whatever the thread count.
pub fn write_demos(
    h: &Harness,
    tactile: bool,
    episodes: u64,
    origin: dataset::Origin,
    out: &Path,
    progress: &indicatif::ProgressBar,
) -> Result<DemoManifest> {
    let header = DemoManifest {
        format: DEMOS_FORMAT.into(),
        task: h.task.name().into(),
        policy: ExpertPolicy::new(tactile).name(),
        config_sha256: origin.sha256(),
        config: origin.preset,
        settings: origin.settings,
        control_hz: sim::arm::CONTROL_HZ,
        sensors: h.observe.to_vec(),
        cameras: h
            .cameras
            .map(|c| {
                [("cam0", c.cam0), ("cam1", c.cam1)]
                    .map(|(name, s)| CameraEntry {
                        name: name.into(),
                        width: s.width,
                        height: s.height,
                    })
                    .to_vec()
            })
            .unwrap_or_default(),
        episodes: Vec::new(),
    };
    let writer = DemoWriter::open(out, header)?;
    progress.set_length(episodes);
    let entries: Vec<EpisodeEntry> = (0..episodes)
        .into_par_iter()
        .map(|id| {
            let entry = match writer.existing(id) {
                Some(e) => e,
                None => {
                    let mut policy = ExpertPolicy::new(tactile);
                    let o = run_episode(h, &mut policy, id, true, None)?;
                    let data = o.data.expect("recorded");
                    writer.write(id, &data, o.success)?
                }
            };
            progress.inc(1);
            Ok(entry)
        })
        .collect::<Result<_>>()?;
    Ok(writer.finish(entries)?)
}
