//! The format without physics: shards and manifests written by the one writer, read back,
//! resumed and refused, at tiny sizes (three frames, synthetic observations).

use std::path::Path;

use dataset::manifest::{Dataset, Origin, Split};
use dataset::pairing::Mounting;
use dataset::shard::{Shard, ShardData};
use dataset::writer::{DatasetWriter, TrajectoryMeta, config_sha256, shard_file, split_of};
use sensor_models::observation::DAIMON_SIZE;
use sensor_models::{
    DaimonObservation, EFleshObservation, FlexiTacObservation, Observation, SensorKind,
};

const MAGNETOMETERS: [[f64; 2]; 5] = [
    [0.0, 0.0],
    [-0.008, -0.008],
    [0.008, -0.008],
    [-0.008, 0.008],
    [0.008, 0.008],
];

fn obs(kind: SensorKind, k: usize) -> Observation {
    let v = k as f32 + 1.0;
    match kind {
        SensorKind::Daimon => Observation::Daimon(DaimonObservation {
            image: (0..DAIMON_SIZE * DAIMON_SIZE * 3)
                .map(|i| ((i % 97) as f32 - 48.0) * 1e-3 * v)
                .collect(),
        }),
        SensorKind::EFlesh => Observation::EFlesh(EFleshObservation {
            field_ut: std::array::from_fn(|c| c as f32 * 10.0 * v - 70.0),
        }),
        SensorKind::FlexiTac => Observation::FlexiTac(FlexiTacObservation {
            raw: (0..192).map(|i| ((i + k) % 256) as u8).collect(),
            pressure: (0..192).map(|i| (i as f32 / 191.0) * 0.5 * v).collect(),
        }),
    }
}

fn data(m: Mounting, frames: usize) -> ShardData {
    let nan = f64::NAN;
    ShardData {
        sensors: [m.left, m.right],
        time: (0..frames).map(|k| k as f64 / 30.0).collect(),
        opening: vec![0.02; frames],
        grasp_force: vec![3.0; frames],
        normal_force: vec![[1.0, 2.0]; frames],
        indentor_pose: vec![[nan; 7]; frames],
        pad_poses: vec![[[0.0; 7]; 2]; frames],
        contact: (0..frames).map(|k| k > 0).collect(),
        obs: [
            (0..frames).map(|k| obs(m.left, k)).collect(),
            (0..frames).map(|k| obs(m.right, k)).collect(),
        ],
        config_sha256: String::new(),
    }
}

fn meta(id: u64, m: Mounting) -> TrajectoryMeta {
    TrajectoryMeta {
        id,
        mounting: m,
        object_id: 3,
        object: "square".into(),
        split: split_of(7, id, 0.5),
    }
}

fn writer(dir: &Path, preset: &str) -> Result<DatasetWriter, dataset::DatasetError> {
    DatasetWriter::open(
        dir,
        Origin::resolved(preset.into()),
        MAGNETOMETERS.to_vec(),
        &[],
        |_| "holds a dataset of other settings".into(),
    )
}

#[test]
fn every_sensor_roundtrips_through_a_shard_and_the_manifest() {
    let tmp = tempfile::tempdir().unwrap();
    let w = writer(tmp.path(), "seed = 7\n").unwrap();
    let mut entries = Vec::new();
    for (id, m) in Mounting::ALL.into_iter().enumerate() {
        entries.push(w.write_shard(&meta(id as u64, m), data(m, 3)).unwrap());
    }
    let manifest = w.finish(entries).unwrap();
    assert_eq!(manifest.config_sha256, config_sha256("seed = 7\n"));
    let ds = Dataset::open(tmp.path()).unwrap();
    assert_eq!(ds.manifest, manifest);
    for (k, t) in ds.manifest.trajectories.iter().enumerate() {
        assert_eq!(t.shard, shard_file(t.id));
        assert_eq!(t.contact, vec![0, 1, 1]);
        let shard = ds.shard(k).unwrap();
        assert_eq!(shard.frames(), 3);
        assert_eq!(shard.config_sha256(), Some(manifest.config_sha256.as_str()));
        assert_eq!(shard.f64s("grasp_force"), vec![3.0; 3]);
        for side in 0..2 {
            let kind = [t.left, t.right][side];
            for f in 0..3 {
                let (got, want) = (shard.observation(side, f), obs(kind, f));
                match (&got, &want) {
                    // Daimon is stored as int8 with a per-frame, per-channel scale: within
                    // half a step (1/254 of the channel's peak) of the original.
                    (Observation::Daimon(a), Observation::Daimon(b)) => {
                        let peak = b.image.iter().fold(0f32, |m, x| m.max(x.abs()));
                        for (x, y) in a.image.iter().zip(&b.image) {
                            assert!((x - y).abs() <= peak / 254.0 + 1e-7, "{x} vs {y}");
                        }
                    }
                    _ => assert_eq!(got, want),
                }
            }
        }
    }
}

#[test]
fn a_finished_shard_is_kept_on_resume_and_a_damaged_one_is_not() {
    let tmp = tempfile::tempdir().unwrap();
    let m = Mounting::ALL[1];
    let w = writer(tmp.path(), "a").unwrap();
    let e = w.write_shard(&meta(0, m), data(m, 3)).unwrap();
    assert_eq!(w.existing(&meta(0, m), 3), Some(e.clone()));
    // Another frame count, another preset: not this trajectory's shard.
    assert_eq!(w.existing(&meta(0, m), 4), None);
    let other = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(other.path().join("shards")).unwrap();
    std::fs::copy(
        tmp.path().join(shard_file(0)),
        other.path().join(shard_file(0)),
    )
    .unwrap();
    assert_eq!(
        writer(other.path(), "b").unwrap().existing(&meta(0, m), 3),
        None
    );
    // A truncated file is not kept.
    let path = tmp.path().join(shard_file(0));
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    assert_eq!(w.existing(&meta(0, m), 3), None);
    let err = Shard::open(&path, 3, [m.left, m.right], e.bytes).unwrap_err();
    assert!(
        err.to_string().starts_with(&path.display().to_string()),
        "{err}"
    );
}

#[test]
fn what_an_interrupted_write_left_is_removed_and_another_preset_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let m = Mounting::ALL[0];
    let w = writer(tmp.path(), "a").unwrap();
    let e = w.write_shard(&meta(0, m), data(m, 2)).unwrap();
    w.finish(vec![e]).unwrap();
    let leftover = tmp
        .path()
        .join("shards/.traj-000001.safetensors.x1y2z3.partial");
    std::fs::write(&leftover, b"half a shard").unwrap();
    let w = writer(tmp.path(), "a").unwrap();
    assert!(!leftover.exists());
    assert_eq!(w.next_id(), 1);
    assert_eq!(w.manifest().trajectories.len(), 1);
    let err = writer(tmp.path(), "b").unwrap_err().to_string();
    assert!(err.contains("other settings"), "{err}");
    let err = DatasetWriter::open(
        tmp.path(),
        Origin::resolved("a".into()),
        vec![[0.0; 2]; 5],
        &[],
        |_| String::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("magnetometer layout"), "{err}");
}

#[test]
fn observations_of_other_sensors_than_the_mounting_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let w = writer(tmp.path(), "a").unwrap();
    let err = w
        .write_shard(&meta(0, Mounting::ALL[0]), data(Mounting::ALL[2], 2))
        .unwrap_err()
        .to_string();
    assert!(err.contains("for mounting"), "{err}");
}

#[test]
fn a_bad_manifest_field_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let m = Mounting::ALL[0];
    let w = writer(tmp.path(), "a").unwrap();
    let e = w.write_shard(&meta(0, m), data(m, 2)).unwrap();
    w.finish(vec![e]).unwrap();
    let path = tmp.path().join("manifest.json");
    let text = std::fs::read_to_string(&path).unwrap();
    for (from, to, field) in [
        ("\"split\":\"", "\"split\":\"x", "split"),
        ("\"pair\":\"D_DE\"", "\"pair\":\"D_EF\"", "disagree"),
        (
            "\"shard\":\"shards/",
            "\"shard\":\"../",
            "inside the dataset",
        ),
        ("tactx-paired-dataset/1", "tactx-paired-dataset/0", "format"),
    ] {
        std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
        let err = Dataset::open(tmp.path()).unwrap_err().to_string();
        assert!(
            err.contains("manifest.json") && err.contains(field),
            "{err}"
        );
    }
}

#[test]
fn the_split_is_a_fraction_of_the_trajectories_and_fixed_by_seed_and_id() {
    let val = (0..10_000)
        .filter(|&id| split_of(3, id, 0.2) == Split::Val)
        .count();
    assert!((1_800..2_200).contains(&val), "{val}");
    assert!((0..100).all(|id| split_of(3, id, 0.2) == split_of(3, id, 0.2)));
    assert!((0..100).any(|id| split_of(3, id, 0.5) != split_of(4, id, 0.5)));
    assert!((0..100).all(|id| split_of(3, id, 0.0) == Split::Train));
}

#[test]
fn a_manifest_of_an_older_build_is_read_but_never_appended_to() {
    let tmp = tempfile::tempdir().unwrap();
    let m = Mounting::ALL[0];
    let w = writer(tmp.path(), "seed = 7\n").unwrap();
    let e = w.write_shard(&meta(0, m), data(m, 2)).unwrap();
    w.finish(vec![e]).unwrap();
    // An older build wrote no `settings`, and hashed the preset's text alone.
    let path = tmp.path().join("manifest.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["settings"], "seed = 7\n");
    v.as_object_mut().unwrap().remove("settings");
    std::fs::write(&path, v.to_string()).unwrap();
    let ds = Dataset::open(tmp.path()).unwrap();
    assert_eq!(ds.manifest.settings, "");
    assert_eq!(ds.manifest.trajectories.len(), 1);
    let err = writer(tmp.path(), "seed = 7\n").unwrap_err().to_string();
    assert!(err.contains("older build"), "{err}");
    assert!(err.starts_with(&tmp.path().display().to_string()), "{err}");
}
