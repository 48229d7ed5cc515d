//! `tactx emulate` end to end: the emulated device's stream, read over its pseudo-terminal by
//! the real driver, decodes to what the simulator produced for the same episodes.

#[allow(dead_code)]
mod common;
use common::err_line;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

use hardware::driver::{EFleshDriver, EFleshMode, open_serial};
use sensor_models::{Observation, SensorKind, TactileSource};
use tactx::assets::AssetPaths;

const PRESET: &str = "seed = 5\n[grasp]\nepisodes_per_indentor = 1\n";

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_tactx")
}

fn assets() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

#[test]
fn the_driver_decodes_the_emulated_eflesh_as_simulated() {
    let usable =
        hardware::emulate::open_pty().and_then(|p| open_serial(&p.path, 115_200).map(|_| ()));
    if let Err(e) = usable {
        eprintln!("skipped: no usable pseudo-terminal on this machine: {e}");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let preset = tmp.path().join("emu.toml");
    std::fs::write(&preset, PRESET).unwrap();
    for mode in ["binary", "text"] {
        let mut child = Command::new(exe())
            .args(["emulate", "--sensor", "eflesh", "--mode", mode])
            .args(["--indentor", "small_ball", "--indentor", "square"])
            .args(["--episodes", "2", "--rate", "1000", "--delay", "0.5"])
            .args(["--config", preset.to_str().unwrap()])
            .args(["--assets", assets().to_str().unwrap()])
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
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
                &exp,
                SensorKind::EFlesh,
                name,
                episode as u64,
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
    let e = err_line(
        &Command::new(exe())
            .args(["emulate", "--sensor", "daimon", "--episodes", "1"])
            .output()
            .unwrap(),
    );
    assert!(e.contains("no serial wire format"), "{e}");
}

#[test]
fn a_simulated_finger_is_a_tactile_source_like_a_device() {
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
        &exp,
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
                &exp,
                SensorKind::FlexiTac,
                &names[e],
                e as u64,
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
            &exp,
            SensorKind::EFlesh,
            vec!["nope".into()],
            1
        )
        .is_err()
    );
}
