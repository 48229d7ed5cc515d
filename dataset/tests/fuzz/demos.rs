//! The demonstrations reader ([`Demos::open`], [`Demos::episode`]) over a valid folder whose
//! `demos.json` and first episode file are damaged as the dataset's manifest and shards are.

use std::path::PathBuf;
use std::sync::OnceLock;

use dataset::episodes::{
    CameraEntry, DEMOS_FORMAT, DEMOS_MANIFEST, DemoManifest, DemoWriter, Demos,
};
use dataset::episodes::{EpisodeData, PADDED};
use proptest::collection::vec;
use proptest::prelude::*;
use sensor_models::observation::EFLESH_CHANNELS;
use sensor_models::{EFleshObservation, Observation, SensorKind};

use super::{
    ManifestEdit, ShardEdit, apply_shard, check_error, config, edited_json, manifest_edit, put,
    scratch, shard_edit,
};

/// The bytes of a valid demonstrations folder: `demos.json`, then its two episodes' files
/// (3 and 2 steps, observed through eFlesh, one 3 x 2 camera).
fn valid_demos() -> &'static (Vec<u8>, [Vec<u8>; 2]) {
    static FILES: OnceLock<(Vec<u8>, [Vec<u8>; 2])> = OnceLock::new();
    FILES.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let header = DemoManifest {
            format: DEMOS_FORMAT.into(),
            task: "insertion".into(),
            policy: "expert".into(),
            config: "seed = 1\n".into(),
            settings: "seed = 1\n".into(),
            config_sha256: dataset::writer::config_sha256("seed = 1\n"),
            control_hz: 30.0,
            sensors: vec![SensorKind::EFlesh],
            cameras: vec![CameraEntry {
                name: "cam0".into(),
                width: 3,
                height: 2,
            }],
            episodes: vec![],
        };
        let w = DemoWriter::open(tmp.path(), header).unwrap();
        let entries = [3usize, 2]
            .iter()
            .enumerate()
            .map(|(id, &steps)| {
                let obs = |side: f32| -> Vec<Observation> {
                    (0..steps)
                        .map(|t| {
                            Observation::EFlesh(EFleshObservation {
                                field_ut: [side + t as f32; EFLESH_CHANNELS],
                            })
                        })
                        .collect()
                };
                let d = EpisodeData {
                    time: (0..steps).map(|t| t as f64 / 30.0).collect(),
                    state: vec![[0.25; PADDED]; steps],
                    action: vec![[-0.5; PADDED]; steps],
                    normal_force: vec![[1.0, 0.0]; steps],
                    object_pose: vec![[0.5, 0.1, 0.03, 0.0, 0.0, 0.0, 1.0]; steps],
                    obs: vec![(SensorKind::EFlesh, [obs(0.0), obs(100.0)])],
                    images: vec![("cam0".into(), 3, 2, vec![vec![7u8; 18]; steps])],
                };
                w.write(id as u64, &d, id == 0).unwrap()
            })
            .collect();
        let m = w.finish(entries).unwrap();
        let read = |file: &str| std::fs::read(tmp.path().join(file)).unwrap();
        (
            read(DEMOS_MANIFEST),
            [read(&m.episodes[0].file), read(&m.episodes[1].file)],
        )
    })
}

/// Writes the folder (`demos.json`, the two episode files) into the scratch folder and reads
/// it: a clean error about the manifest, or a manifest each of whose episodes reads back as
/// it says (steps, success, state and action of the padded width, every listed sensor's
/// observations and camera's frames) or gives a clean error about its file.
pub(crate) fn open_demos(manifest: &[u8], episodes: &[Vec<u8>; 2]) -> Result<(), TestCaseError> {
    let dir: PathBuf = scratch().join("demos");
    std::fs::create_dir_all(dir.join("episodes")).unwrap();
    let path = dir.join(DEMOS_MANIFEST);
    put(&path, manifest);
    for (id, bytes) in episodes.iter().enumerate() {
        put(&dir.join(dataset::episodes::episode_file(id as u64)), bytes);
    }
    let demos = match Demos::open(&dir) {
        Err(e) => return check_error(&e, &path),
        Ok(d) => d,
    };
    prop_assert_eq!(demos.manifest.format.as_str(), DEMOS_FORMAT);
    for (k, entry) in demos.manifest.episodes.iter().enumerate() {
        match demos.episode(k) {
            Err(e) => check_error(&e, &dir.join(&entry.file))?,
            Ok(ep) => {
                let n = entry.steps;
                prop_assert_eq!(ep.steps, n);
                prop_assert_eq!(ep.success, entry.success);
                prop_assert_eq!(ep.state.len(), n * PADDED);
                prop_assert_eq!(ep.action.len(), n * PADDED);
                prop_assert_eq!(ep.contact().len(), n);
                prop_assert_eq!(ep.normal_force().len(), n);
                // What opening checked: the manifest's sensors and cameras, at every step.
                for step in 0..n {
                    for &kind in &demos.manifest.sensors {
                        for side in 0..2 {
                            prop_assert_eq!(ep.observation(kind, side, step).kind(), kind);
                        }
                    }
                    for c in &demos.manifest.cameras {
                        let frame = ep.image(&c.name, step);
                        let size = c.width as usize * c.height as usize * 3;
                        prop_assert_eq!(frame.map(<[u8]>::len), Some(size), "{}", c.name);
                    }
                }
            }
        }
    }
    Ok(())
}

/// How the folder is damaged: its manifest, its first episode's file, or both.
#[derive(Debug, Clone)]
pub(crate) enum DemoEdit {
    Manifest(ManifestEdit),
    Episode(ShardEdit),
}

fn demo_edit() -> impl Strategy<Value = DemoEdit> {
    prop_oneof![
        manifest_edit().prop_map(DemoEdit::Manifest),
        shard_edit().prop_map(DemoEdit::Episode),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn demos_over_damaged_valid_folders(edits in vec(demo_edit(), 1..4)) {
        let (manifest, episodes) = valid_demos();
        let mut manifest = manifest.clone();
        let mut episodes = episodes.clone();
        for e in &edits {
            match e {
                DemoEdit::Manifest(m) => {
                    manifest = edited_json(&manifest, std::slice::from_ref(m))
                }
                DemoEdit::Episode(s) => apply_shard(&mut episodes[0], s),
            }
        }
        open_demos(&manifest, &episodes)?;
    }
}

#[test]
fn the_valid_demos_read_back() {
    let (manifest, episodes) = valid_demos();
    open_demos(manifest, episodes).unwrap();
    let demos = Demos::open(&scratch().join("demos")).unwrap();
    assert_eq!(demos.manifest.episodes.len(), 2);
    for k in 0..2 {
        assert_eq!(demos.episode(k).unwrap().steps, 3 - k);
    }
}
