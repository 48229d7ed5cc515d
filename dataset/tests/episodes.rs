//! Task demonstrations on disk: written, read back, resumed, and refused when damaged.

use dataset::episodes::{DEMOS_FORMAT, DemoManifest, DemoWriter, Demos, EpisodeData, PADDED};
use sensor_models::observation::EFLESH_CHANNELS;
use sensor_models::{EFleshObservation, Observation, SensorKind};

fn header(preset: &str) -> DemoManifest {
    DemoManifest {
        format: DEMOS_FORMAT.into(),
        task: "insertion".into(),
        policy: "expert".into(),
        config: preset.into(),
        settings: preset.into(),
        config_sha256: dataset::writer::config_sha256(preset),
        control_hz: 30.0,
        sensors: vec![SensorKind::EFlesh],
        cameras: vec![],
        episodes: vec![],
    }
}

fn episode(steps: usize, k: f32) -> EpisodeData {
    let obs = |side: f32| -> Vec<Observation> {
        (0..steps)
            .map(|t| {
                Observation::EFlesh(EFleshObservation {
                    field_ut: [k + side + t as f32; EFLESH_CHANNELS],
                })
            })
            .collect()
    };
    let pad = |t: usize| {
        let mut v = [0.0f32; PADDED];
        v[..8].copy_from_slice(&[k, t as f32, 0.1, -1.0, 0.2, 1.5, 0.3, 0.04]);
        v
    };
    EpisodeData {
        time: (0..steps).map(|t| t as f64 / 30.0).collect(),
        state: (0..steps).map(pad).collect(),
        action: (0..steps).map(|t| pad(t + 1)).collect(),
        normal_force: (0..steps).map(|t| [t as f64, 0.0]).collect(),
        object_pose: vec![[0.5, 0.1, 0.03, 0.0, 0.0, 0.0, 1.0]; steps],
        obs: vec![(SensorKind::EFlesh, [obs(0.0), obs(100.0)])],
        images: vec![("cam0".into(), 3, 2, vec![vec![7u8; 18]; steps])],
    }
}

#[test]
fn episodes_round_trip_resume_and_refuse_damage() {
    let dir = tempfile::tempdir().unwrap();
    let w = DemoWriter::open(dir.path(), header("seed = 1")).unwrap();
    let a = w.write(0, &episode(5, 1.0), true).unwrap();
    let b = w.write(1, &episode(3, 2.0), false).unwrap();
    // Before the manifest: a rerun finds both files finished.
    assert_eq!(w.existing(0), Some(a.clone()));
    assert_eq!(w.existing(1), Some(b.clone()));
    assert_eq!(w.existing(2), None);
    let m = w.finish(vec![b.clone(), a.clone()]).unwrap();
    assert_eq!(m.episodes, vec![a.clone(), b.clone()]);

    let demos = Demos::open(dir.path()).unwrap();
    let e = demos.episode(0).unwrap();
    assert_eq!((e.steps, e.success), (5, true));
    assert_eq!(
        &e.state[PADDED..PADDED + 8],
        &[1.0, 1.0, 0.1, -1.0, 0.2, 1.5, 0.3, 0.04]
    );
    assert_eq!(e.action[1], 1.0);
    assert!(e.state[8..PADDED].iter().all(|&v| v == 0.0));

    // Another preset is refused with one line naming the folder.
    let err = DemoWriter::open(dir.path(), header("seed = 2"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("other settings") && !err.contains('\n'),
        "{err}"
    );

    // A truncated episode: one line naming the file; a resumed writer rewrites it.
    let path = dir.path().join(&b.file);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
    let err = demos.episode(1).unwrap_err().to_string();
    assert!(
        err.contains("ep-000001") && err.contains("truncated"),
        "{err}"
    );
    let w = DemoWriter::open(dir.path(), header("seed = 1")).unwrap();
    assert_eq!(w.existing(1), None);
    assert_eq!(w.existing(0), Some(a));
}

#[test]
fn unequal_columns_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let w = DemoWriter::open(dir.path(), header("seed = 1")).unwrap();
    let mut d = episode(4, 1.0);
    d.action.pop();
    let err = w.write(0, &d, true).unwrap_err().to_string();
    assert!(err.contains("unequal"), "{err}");
    assert!(!dir.path().join("episodes/ep-000000.safetensors").exists());
}
