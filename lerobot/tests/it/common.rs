//! A small demonstrations folder written through the `dataset` crate's own writer.

use std::path::Path;

use dataset::episodes::{CameraEntry, DEMOS_FORMAT, DemoManifest, DemoWriter, EpisodeData, PADDED};
use sensor_models::observation::{DAIMON_SIZE, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{
    DaimonObservation, EFleshObservation, FlexiTacObservation, Observation, SensorKind,
};

/// Steps of each episode.
pub const STEPS: [usize; 2] = [3, 4];
/// Camera sizes (name, width, height).
pub const CAMERAS: [(&str, u32, u32); 2] = [("cam0", 4, 3), ("cam1", 5, 2)];
/// The task's name.
pub const TASK: &str = "pick_and_place";

/// State value `j` of step `k` of episode `e` (padding beyond 8 is 100 + j, so that an
/// export of the padding shows).
pub fn state(e: usize, k: usize, j: usize) -> f32 {
    if j < 8 {
        0.1 * j as f32 + k as f32 + 10.0 * e as f32
    } else {
        100.0 + j as f32
    }
}

/// eFlesh channel `c` of finger `s` at step `k` of episode `e` (uT).
pub fn field(e: usize, k: usize, s: usize, c: usize) -> f32 {
    (c as f32 - 7.0) * (1.0 + k as f32) + 50.0 * s as f32 - 3.0 * e as f32
}

/// The sensors the folder holds.
pub fn sensors(with_daimon: bool) -> Vec<SensorKind> {
    let mut v = vec![SensorKind::EFlesh, SensorKind::FlexiTac];
    if with_daimon {
        v.insert(0, SensorKind::Daimon);
    }
    v
}

fn episode(e: usize, n: usize, with_daimon: bool) -> EpisodeData {
    let mut d = EpisodeData::default();
    for k in 0..n {
        d.time.push(k as f64 / 30.0);
        let mut s = [0.0f32; PADDED];
        let mut a = [0.0f32; PADDED];
        for j in 0..PADDED {
            s[j] = state(e, k, j);
            a[j] = -state(e, k, j);
        }
        d.state.push(s);
        d.action.push(a);
        d.normal_force.push([0.1 * k as f64, 0.0]);
        d.object_pose.push([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    }
    for kind in sensors(with_daimon) {
        let sides: [Vec<Observation>; 2] = std::array::from_fn(|s| {
            (0..n)
                .map(|k| match kind {
                    SensorKind::EFlesh => Observation::EFlesh(EFleshObservation {
                        field_ut: std::array::from_fn(|c| field(e, k, s, c)),
                    }),
                    SensorKind::FlexiTac => {
                        let len = FLEXITAC_ROWS * FLEXITAC_COLS;
                        Observation::FlexiTac(FlexiTacObservation {
                            raw: (0..len).map(|i| (i % 256) as u8).collect(),
                            pressure: (0..len)
                                .map(|i| ((i + k + 7 * s + 5 * e) % 11) as f32 / 10.0)
                                .collect(),
                        })
                    }
                    SensorKind::Daimon => Observation::Daimon(DaimonObservation {
                        // Depth 0.5 mm on the left half, 0 on the right, per frame scaled.
                        image: (0..DAIMON_SIZE * DAIMON_SIZE * 3)
                            .map(|i| {
                                let x = (i / 3) % DAIMON_SIZE;
                                match i % 3 {
                                    0 if x < DAIMON_SIZE / 2 => 0.5 * (1 + k + s) as f32,
                                    1 => 0.01,
                                    _ => 0.0,
                                }
                            })
                            .collect(),
                    }),
                })
                .collect()
        });
        d.obs.push((kind, sides));
    }
    for (c, (name, w, h)) in CAMERAS.iter().enumerate() {
        let frames = (0..n)
            .map(|k| {
                (0..(w * h * 3) as usize)
                    .map(|i| ((i * 37 + k * 11 + c * 5 + e * 3) % 256) as u8)
                    .collect()
            })
            .collect();
        d.images.push((name.to_string(), *w, *h, frames));
    }
    d
}

/// Writes episodes of [`STEPS`] (ids 7 and 9, the second failed) to `dir`.
pub fn write_demos(dir: &Path, with_daimon: bool) -> DemoManifest {
    let header = DemoManifest {
        format: DEMOS_FORMAT.into(),
        task: TASK.into(),
        policy: "expert".into(),
        config: "[task]\n".into(),
        settings: "[task]\n".into(),
        config_sha256: "ab".repeat(32),
        control_hz: 30.0,
        sensors: sensors(with_daimon),
        cameras: CAMERAS
            .iter()
            .map(|(name, width, height)| CameraEntry {
                name: name.to_string(),
                width: *width,
                height: *height,
            })
            .collect(),
        episodes: vec![],
    };
    let w = DemoWriter::open(dir, header).unwrap();
    let entries = STEPS
        .iter()
        .enumerate()
        .map(|(e, &n)| {
            w.write(7 + 2 * e as u64, &episode(e, n, with_daimon), e == 0)
                .unwrap()
        })
        .collect();
    w.finish(entries).unwrap()
}
