//! `tactx record` end to end: two emulated devices (eFlesh on the left finger, FlexiTac on
//! the right, each streaming its own finger of the same simulated grasps over a
//! pseudo-terminal) are recorded into a dataset that opens, holds one trajectory per grasp
//! with contact where the grasp is, refuses other settings, and that `tactx train` accepts.

use crate::common::{err_line, ok};

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use sensor_models::{Observation, SensorKind};
use tactx::dataset::manifest::{Dataset, Split};
use tactx::dataset::pairing::PairDataset;

const PRESET: &str =
    "seed = 5\n[protocol]\nframe_rate = 30.0\n[grasp]\nepisodes_per_indentor = 1\n";

const TRAIN: &str = r#"
[train]
epochs = 1
batch_size = 8
learning_rate = 1e-3
checkpoint_every = 1

[train.model]
feature_dim = 32
daimon_resolution = 28
daimon_stem = 8
daimon_widths = [8, 16]
daimon_blocks = [1, 1]
daimon_decoder = [16, 8]
eflesh_hidden = [16, 32]
flexitac_widths = [8, 16]
"#;

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_tactx")
}

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// The rig's turn, a folder and the emulators' preset in it; `None` (skipped, saying why)
/// without a usable pseudo-terminal where `TACTX_NO_PTY=1` says so (a failure otherwise).
fn rig() -> Option<(
    std::sync::MutexGuard<'static, ()>,
    tempfile::TempDir,
    PathBuf,
)> {
    let turn = crate::turn();
    if !hardware::emulate::pty_tests_can_run() {
        return None;
    }
    let tmp = tempfile::tempdir().unwrap();
    let preset = tmp.path().join("emu.toml");
    std::fs::write(&preset, PRESET).unwrap();
    Some((turn, tmp, preset))
}

/// Starts `tactx emulate` and returns it with the device path it printed.
fn emulate(preset: &Path, sensor: &str, finger: &str, rate: &str) -> (Child, String) {
    let (child, line) = crate::common::emulate(
        &[
            "--sensor",
            sensor,
            "--finger",
            finger,
            "--indentor",
            "small_ball",
            "--episodes",
            "3",
            "--rate",
            rate,
            "--idle",
            "1.5",
            "--delay",
            "1.0",
        ],
        preset,
    );
    let path = line.trim().rsplit(' ').next().unwrap().to_string();
    assert!(path.starts_with("/dev/"), "{line}");
    (child, path)
}

#[test]
fn a_recording_of_two_emulated_devices_is_a_dataset_that_trains() {
    let Some((_rig, tmp, preset)) = rig() else {
        return;
    };
    // A split seed that puts the first trajectory in training and the second in validation,
    // so that both splits have contact frames to train and validate on.
    let seed = (0..1000u64)
        .find(|&s| {
            tactx::dataset::writer::split_of(s, 0, 0.5) == Split::Train
                && tactx::dataset::writer::split_of(s, 1, 0.5) == Split::Val
        })
        .unwrap();
    // Each device at its own rate (the grasp keeps its duration); pairing resamples to 30 Hz.
    let (mut left, lpath) = emulate(&preset, "eflesh", "left", "100");
    let (mut right, rpath) = emulate(&preset, "flexitac", "right", "30");
    let data = tmp.path().join("recorded");
    let record = |extra: &[&str]| {
        Command::new(exe())
            .args(["record", "--object", "small_ball"])
            .args(["--left", &format!("eflesh:{lpath}")])
            .args(["--right", &format!("flexitac:{rpath}")])
            .args(["--out", data.to_str().unwrap()])
            .args(["--gap", "0.5", "--lead", "0.2", "--zero-frames", "15"])
            .args(["--seed", &seed.to_string(), "--val-fraction", "0.5"])
            .args(["--assets", assets().to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap()
    };
    let out = ok(&record(&["--trajectories", "2"]));
    assert!(
        out.contains("trajectory 0:") && out.contains("trajectory 1:"),
        "{out}"
    );
    assert!(out.contains("2 trajectories recorded"), "{out}");
    let _ = left.kill();
    let _ = right.kill();
    let _ = (left.wait(), right.wait());

    let ds = Dataset::open(&data).unwrap();
    let m = &ds.manifest;
    assert_eq!(m.trajectories.len(), 2);
    assert!(m.config.contains("[record]") && m.config.contains("rate_hz = 30.0"));
    assert!(m.channels.iter().any(|c| c.contains("NaN (not measured)")));
    for (k, t) in m.trajectories.iter().enumerate() {
        assert_eq!((t.id, t.mounting.as_str()), (k as u64, "EF"));
        assert_eq!(
            (t.left, t.right, t.pair),
            (SensorKind::EFlesh, SensorKind::FlexiTac, PairDataset::Ef)
        );
        assert_eq!(t.object, "small_ball");
        assert_eq!(t.split, [Split::Train, Split::Val][k]);
        // One grasp: no contact in the lead, contact for most of the squeeze.
        let contact = t.contact.iter().filter(|&&c| c == 1).count();
        assert!(t.contact[0] == 0 && contact >= 10, "{:?}", t.contact);
        assert!(
            t.time.len() < 120,
            "one grasp per trajectory: {} frames",
            t.time.len()
        );
        // On the 30 Hz tick grid; a tick is only missing where a stream had nothing within
        // the tolerance (a host too busy to read in time), which is rare.
        let steps: Vec<f64> = t.time.windows(2).map(|w| (w[1] - w[0]) * 30.0).collect();
        assert!(
            steps
                .iter()
                .all(|s| s >= &0.999 && (s - s.round()).abs() < 1e-6),
            "matched rate: {steps:?}"
        );
        let single = steps.iter().filter(|s| (*s - 1.0).abs() < 1e-6).count();
        assert!(single * 10 >= steps.len() * 9, "matched rate: {steps:?}");
        let shard = ds.shard(k).unwrap();
        assert!(shard.f64s("normal_force").iter().all(|v| v.is_nan()));
        // The eFlesh field on the other finger moves where FlexiTac sees the contact.
        let peak = |frames: &mut dyn Iterator<Item = usize>| {
            frames
                .map(|f| match shard.observation(0, f) {
                    Observation::EFlesh(e) => e.field_ut.iter().fold(0f32, |a, v| a.max(v.abs())),
                    _ => panic!("eFlesh on the left"),
                })
                .fold(0f32, f32::max)
        };
        let touching = peak(&mut (0..t.contact.len()).filter(|&f| t.contact[f] == 1));
        let lead = peak(&mut (0..2));
        assert!(
            touching > 20.0 && touching > 5.0 * lead,
            "{touching} uT vs {lead} uT at rest"
        );
    }

    // Appending with other settings is refused before any device is opened.
    let e = err_line(&record(&["--rate", "20"]));
    assert!(e.contains("holds a dataset of other settings"), "{e}");

    // `tactx train` takes the recorded dataset as it takes a generated one.
    let train_preset = tmp.path().join("train.toml");
    std::fs::write(
        &train_preset,
        format!("seed = 1\n[grasp]\nepisodes_per_indentor = 1\n{TRAIN}"),
    )
    .unwrap();
    let run = tmp.path().join("run");
    let out = ok(&Command::new(exe())
        .args(["train", "--config", train_preset.to_str().unwrap()])
        .args(["--dataset", data.to_str().unwrap()])
        .args(["--out", run.to_str().unwrap(), "--pairs", "D_EF"])
        .output()
        .unwrap());
    assert!(out.contains("trained 1 epochs"), "{out}");
    assert!(run.join("encoders").exists());
}

#[test]
fn ctrl_c_mid_grasp_closes_that_trajectory_and_keeps_the_dataset() {
    let Some((_rig, tmp, preset)) = rig() else {
        return;
    };
    let (mut left, lpath) = emulate(&preset, "eflesh", "left", "100");
    let (mut right, rpath) = emulate(&preset, "flexitac", "right", "30");
    let data = tmp.path().join("recorded");
    let mut rec = Command::new(exe())
        .args(["record", "--object", "small_ball"])
        .args(["--left", &format!("eflesh:{lpath}")])
        .args(["--right", &format!("flexitac:{rpath}")])
        .args(["--out", data.to_str().unwrap()])
        .args(["--gap", "0.5", "--lead", "0.2", "--zero-frames", "15"])
        .args(["--assets", assets().to_str().unwrap()])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(rec.stdout.take().unwrap()).lines();
    let mut seen = Vec::new();
    // Through the first grasp and into the second.
    for line in lines.by_ref() {
        seen.push(line.unwrap());
        if seen.iter().filter(|l| l.starts_with("contact:")).count() == 2 {
            break;
        }
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let kill = Command::new("kill")
        .args(["-INT", &rec.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    seen.extend(lines.map(|l| l.unwrap()));
    let status = rec.wait().unwrap();
    let _ = (left.kill(), right.kill());
    let _ = (left.wait(), right.wait());
    let text = seen.join("\n");
    assert!(status.success(), "{status}: {text}");
    assert!(
        text.contains("interrupted: wrote 2 trajectories (2 in the dataset)"),
        "{text}"
    );
    let ds = Dataset::open(&data).unwrap();
    let [first, cut] = &ds.manifest.trajectories[..] else {
        panic!("two trajectories: {text}")
    };
    // The second grasp, cut short: written up to the interruption, in contact there.
    let count = |c: &[u8]| c.iter().filter(|&&c| c == 1).count();
    assert!(
        count(&cut.contact) >= 1 && cut.time.len() < first.time.len(),
        "{:?} after {:?}",
        cut.contact,
        first.contact
    );
    assert_eq!(ds.shard(1).unwrap().contact().len(), cut.time.len());
}

#[test]
fn a_recording_needs_two_different_sensors_and_a_known_object() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        err_line(
            &Command::new(exe())
                .arg("record")
                .args(["--out", tmp.path().join("d").to_str().unwrap()])
                .args(["--assets", assets().to_str().unwrap()])
                .args(args)
                .output()
                .unwrap(),
        )
    };
    let e = run(&[
        "--left",
        "eflesh:/dev/a",
        "--right",
        "eflesh:/dev/b",
        "--object",
        "small_ball",
    ]);
    assert!(e.contains("two different sensors"), "{e}");
    let e = run(&[
        "--left",
        "eflesh:/dev/a",
        "--right",
        "flexitac:/dev/b",
        "--object",
        "banana",
    ]);
    assert!(e.contains("banana") && e.contains("small_ball"), "{e}");
    let e = run(&[
        "--left",
        "eflesh:/nonexistent/tty",
        "--right",
        "flexitac:/dev/b",
        "--object",
        "small_ball",
    ]);
    assert!(
        e.contains("/nonexistent/tty") && e.contains("cannot open"),
        "{e}"
    );
    let e = run(&[
        "--left",
        "gelsight:/dev/a",
        "--right",
        "flexitac:/dev/b",
        "--object",
        "small_ball",
    ]);
    assert!(e.contains("unknown sensor gelsight"), "{e}");
}
