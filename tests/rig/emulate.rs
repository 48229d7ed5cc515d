//! `tactx emulate` end to end: the emulated device's stream, read over its pseudo-terminal by
//! the real driver, decodes to what the simulator produced for the same episodes.

use std::path::Path;
use std::process::Command;

use hardware::driver::{EFleshDriver, EFleshMode, open_serial};
use sensor_models::{Observation, SensorKind, TactileSource};
use tactx::assets::AssetPaths;

const PRESET: &str = "seed = 5\n[grasp]\nepisodes_per_indentor = 1\n";
/// The grasp sampled at 1000 Hz, as the emulator is run (fast) in these tests: `--rate`
/// equal to the preset's rate keeps the preset's frame counts.
const PRESET_FAST: &str =
    "seed = 5\n[protocol]\nframe_rate = 1000.0\n[grasp]\nepisodes_per_indentor = 1\n";

fn assets() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

#[test]
fn the_driver_decodes_the_emulated_eflesh_as_simulated() {
    let _turn = crate::turn();
    if !hardware::emulate::pty_tests_can_run() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let preset = tmp.path().join("emu.toml");
    std::fs::write(&preset, PRESET_FAST).unwrap();
    for mode in ["binary", "text"] {
        let (mut child, line) = crate::common::emulate(
            &[
                "--sensor",
                "eflesh",
                "--mode",
                mode,
                "--indentor",
                "small_ball",
                "--indentor",
                "square",
                "--episodes",
                "2",
                "--rate",
                "1000",
                "--delay",
                "0.5",
                "--idle",
                "0",
            ],
            &preset,
        );
        let path = line.trim().rsplit(' ').next().unwrap().to_string();
        assert!(
            line.contains("emulating eflesh") && path.starts_with("/dev/"),
            "{line}"
        );
        let m = if mode == "text" {
            EFleshMode::Text
        } else {
            EFleshMode::Binary
        };
        let zero = 5;
        let mut driver = EFleshDriver::new(&path, open_serial(&path, 115_200).unwrap(), m, zero);
        let mut got = Vec::new();
        while let Ok(Some(s)) = driver.next_sample() {
            let Observation::EFlesh(o) = s.observation else {
                panic!()
            };
            got.push(o.field_ut);
        }
        assert!(child.wait().unwrap().success());

        // The same episodes from the library, zeroed as the driver zeroes: against the mean of
        // the first frames the board sent.
        let a = AssetPaths::new(assets());
        let sim = sim::Simulator::load(&a.gripper(), &a.indentors()).unwrap();
        let sensors = tactx::sensors::SensorSet::load(&a.sensors()).unwrap();
        let mut exp = tactx::experiment::Experiment::load(&preset).unwrap();
        exp.protocol.frame_rate = 1000.0;
        let mut sent = Vec::new();
        for (episode, name) in ["small_ball", "square"].iter().enumerate() {
            for o in tactx::emulate::episode_observations(
                &sim,
                &sensors,
                exp.grasping(),
                SensorKind::EFlesh,
                name,
                episode as u64,
                0,
            )
            .unwrap()
            {
                let Observation::EFlesh(o) = o else { panic!() };
                sent.push(o.field_ut);
            }
        }
        let mut base = [0f32; 15];
        for f in &sent[..zero] {
            for (b, v) in base.iter_mut().zip(f) {
                *b += v / zero as f32;
            }
        }
        assert_eq!(got.len(), sent.len() - zero, "{mode}");
        let peak = got
            .iter()
            .flat_map(|f| f.iter())
            .fold(0f32, |m, v| m.max(v.abs()));
        assert!(peak > 50.0, "contact reaches the wire: {peak} uT");
        for (g, s) in got.iter().zip(&sent[zero..]) {
            for c in 0..15 {
                assert!(
                    (g[c] - (s[c] - base[c])).abs() < 0.05,
                    "{mode}: {g:?} vs {s:?}"
                );
            }
        }
    }
}

#[test]
fn the_daimon_driver_decodes_the_emulated_frame_stream_as_simulated() {
    let _turn = crate::turn();
    let tmp = tempfile::tempdir().unwrap();
    let preset = tmp.path().join("emu.toml");
    std::fs::write(&preset, PRESET_FAST).unwrap();
    let sock = tmp.path().join("daimon.sock");
    let (mut child, line) = crate::common::emulate(
        &[
            "--sensor",
            "daimon",
            "--indentor",
            "large_ball",
            "--episodes",
            "1",
            "--rate",
            "1000",
            "--delay",
            "0",
            "--idle",
            "0",
            "--listen",
            sock.to_str().unwrap(),
        ],
        &preset,
    );
    assert!(
        line.contains("emulating daimon (frame stream")
            && line.trim().ends_with(sock.to_str().unwrap()),
        "{line}"
    );
    let zero = 4;
    let stream = hardware::driver::open_frame_stream(sock.to_str().unwrap()).unwrap();
    let mut driver = hardware::driver::DaimonDriver::new("daimon", stream, zero);
    let got = daimon_images(&mut driver);
    assert!(child.wait().unwrap().success());
    assert_eq!(driver.stats().resyncs, 0);

    let a = AssetPaths::new(assets());
    let sim = sim::Simulator::load(&a.gripper(), &a.indentors()).unwrap();
    let sensors = tactx::sensors::SensorSet::load(&a.sensors()).unwrap();
    let mut exp = tactx::experiment::Experiment::load(&preset).unwrap();
    exp.protocol.frame_rate = 1000.0;
    let sent: Vec<Vec<f32>> = tactx::emulate::episode_observations(
        &sim,
        &sensors,
        exp.grasping(),
        SensorKind::Daimon,
        "large_ball",
        0,
        0,
    )
    .unwrap()
    .into_iter()
    .map(|o| match o {
        Observation::Daimon(d) => d.image,
        _ => unreachable!(),
    })
    .collect();
    assert_eq!(got.len(), sent.len() - zero);
    let n = sent[0].len();
    let base: Vec<f64> = (0..n)
        .map(|k| sent[..zero].iter().map(|f| f[k] as f64).sum::<f64>() / zero as f64)
        .collect();
    let mut peak = 0f32;
    for (g, s) in got.iter().zip(&sent[zero..]) {
        for k in 0..n {
            assert!(
                (g[k] as f64 - (s[k] as f64 - base[k])).abs() < 1e-5,
                "value {k}"
            );
            if k % 3 == 0 {
                peak = peak.max(g[k]);
            }
        }
    }
    assert!(peak > 0.05, "the grasp reaches the stream: {peak} mm");
}

#[test]
fn a_simulated_finger_is_a_tactile_source_like_a_device() {
    let _turn = crate::turn();
    let tmp = tempfile::tempdir().unwrap();
    let preset = tmp.path().join("emu.toml");
    std::fs::write(&preset, PRESET).unwrap();
    let a = AssetPaths::new(assets());
    let sim = sim::Simulator::load(&a.gripper(), &a.indentors()).unwrap();
    let sensors = tactx::sensors::SensorSet::load(&a.sensors()).unwrap();
    let exp = tactx::experiment::Experiment::load(&preset).unwrap();
    let names = vec!["small_ball".to_string(), "square".to_string()];
    let mut finger = tactx::emulate::SimulatedFinger::new(
        &sim,
        &sensors,
        exp.grasping(),
        SensorKind::FlexiTac,
        names.clone(),
        2,
    )
    .unwrap();
    let src: &mut dyn TactileSource = &mut finger;
    assert_eq!(
        (src.kind(), src.name()),
        (SensorKind::FlexiTac, "sim:flexitac")
    );
    let mut got = Vec::new();
    while let Some(s) = src.next_sample().unwrap() {
        got.push(s);
    }
    assert!(matches!(src.health(), sensor_models::Health::Lost { .. }));
    let want: Vec<Observation> = (0..2)
        .flat_map(|e| {
            tactx::emulate::episode_observations(
                &sim,
                &sensors,
                exp.grasping(),
                SensorKind::FlexiTac,
                &names[e],
                e as u64,
                0,
            )
            .unwrap()
        })
        .collect();
    assert_eq!(got.len(), want.len());
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(&g.observation, w);
        assert!((g.time_s - k as f64 / exp.protocol.frame_rate).abs() < 1e-12);
    }
    assert!(
        tactx::emulate::SimulatedFinger::new(
            &sim,
            &sensors,
            exp.grasping(),
            SensorKind::EFlesh,
            vec!["nope".into()],
            1
        )
        .is_err()
    );
}

/// The vendor-side lines of `docs/devices.md`, run as written (with a `fields()` of known
/// values), feed the Daimon driver.
#[test]
fn the_readme_vendor_lines_feed_the_daimon_driver() {
    let _turn = crate::turn();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/devices.md");
    let readme = std::fs::read_to_string(path).unwrap();
    let block = readme
        .split("<!-- daimon-vendor -->")
        .nth(1)
        .and_then(|s| s.split("<!-- /daimon-vendor -->").next())
        .expect("docs/devices.md has the vendor block");
    let code = block
        .trim()
        .trim_start_matches("```python")
        .trim_end_matches("```");
    let tmp = tempfile::tempdir().unwrap();
    let sock = tmp.path().join("d.sock");
    // Six 60 x 80 fields: depth k * 0.1 mm plus a column ramp, shear x 0.01 mm, shear y 0.
    let script = format!(
        "import numpy as np\n\
         def fields():\n    \
             for k in range(6):\n        \
                 d = np.full((60, 80), 0.1 * k) + np.linspace(0, 0.79, 80)[None, :]\n        \
                 yield d, np.full((60, 80), 0.01), np.zeros((60, 80))\n{}",
        code.replace("/tmp/daimon.sock", sock.to_str().unwrap())
    );
    let py = tmp.path().join("vendor.py");
    std::fs::write(&py, script).unwrap();
    let mut child = match Command::new("python3")
        .arg(&py)
        .stderr(std::process::Stdio::piped())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => panic!("python3 is needed for this test (.ci/run installs numpy): {e}"),
    };
    let start = std::time::Instant::now();
    while !sock.exists() {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
            panic!(
                "the vendor script ended ({status}) before listening (.ci/run installs numpy):\n{err}"
            );
        }
        assert!(
            start.elapsed().as_secs() < 20,
            "the vendor script never listened"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let stream = loop {
        match hardware::driver::open_frame_stream(sock.to_str().unwrap()) {
            Ok(s) => break s,
            Err(e) => {
                assert!(start.elapsed().as_secs() < 20, "{e}");
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        }
    };
    let mut driver = hardware::driver::DaimonDriver::new("vendor", stream, 1);
    let got = daimon_images(&mut driver);
    assert!(child.wait().unwrap().success());
    assert_eq!(got.len(), 5, "six fields, the first taken as the baseline");
    for (k, img) in got.iter().enumerate() {
        // Zeroed against the first field: depth (k + 1) * 0.1 mm everywhere, shear 0.
        for (i, v) in img.iter().enumerate() {
            let want = if i % 3 == 0 {
                (k + 1) as f32 * 0.1
            } else {
                0.0
            };
            assert!((v - want).abs() < 1e-5, "frame {k}, value {i}: {v}");
        }
    }
    assert_eq!(driver.stats().resyncs, 0);
}

/// Every image the driver delivers until its stream ends.
fn daimon_images(driver: &mut impl TactileSource) -> Vec<Vec<f32>> {
    let mut got = Vec::new();
    while let Some(s) = driver.next_sample().unwrap() {
        let Observation::Daimon(o) = s.observation else {
            panic!("a Daimon driver gives Daimon observations")
        };
        got.push(o.image);
    }
    got
}
