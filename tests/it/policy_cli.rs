//! `tactx demos` and `tactx rollout`: demonstrations byte-identical at any thread count and
//! readable from Python; a closed-loop rollout's summary; bad input refused with one line.

use crate::common::{err_line, ok};

use std::path::Path;
use std::process::Command;

const PRESET: &str = "seed = 5\n[grasp]\nepisodes_per_indentor = 1\n[tasks.pick_and_place]\ntime_limit_s = 9.0\n[demos]\nepisodes = 2\nsensors = [\"eflesh\", \"flexitac\"]\n";

fn tactx(args: &[&str]) -> Command {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut c = Command::new(env!("CARGO_BIN_EXE_tactx"));
    c.args(args).args(["--assets", assets.to_str().unwrap()]);
    c
}

/// Every file of a demos folder (name, SHA-256 of its bytes), sorted.
fn files(dir: &Path) -> Vec<(String, String)> {
    use sha2::Digest;
    let hash = |p: &Path| format!("{:x}", sha2::Sha256::digest(std::fs::read(p).unwrap()));
    let mut v: Vec<(String, String)> = std::fs::read_dir(dir.join("episodes"))
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (p.file_name().unwrap().to_string_lossy().into(), hash(&p))
        })
        .collect();
    v.push(("demos.json".into(), hash(&dir.join("demos.json"))));
    v.sort();
    v
}

#[test]
fn demos_are_the_same_at_any_thread_count_and_python_reads_them() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("preset.toml");
    std::fs::write(&cfg, PRESET).unwrap();
    let run = |out: &str, threads: &str| {
        let out = dir.path().join(out);
        let o = tactx(&[
            "demos",
            "--config",
            cfg.to_str().unwrap(),
            "--task",
            "pick_and_place",
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
        ])
        .output()
        .unwrap();
        (ok(&o), out)
    };
    let (line, a) = run("a", "1");
    assert!(
        line.contains("2 demonstrations of pick_and_place"),
        "{line}"
    );
    let (_, b) = run("b", "2");
    assert_eq!(files(&a), files(&b));
    // A rerun keeps what is there.
    let (_, a2) = run("a", "2");
    assert_eq!(files(&a), files(&a2));

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_demos.py");
    let py = Command::new("python3")
        .arg(&script)
        .arg(&a)
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "python3 with safetensors and numpy reads the demos (scripts/test installs them): {}",
        String::from_utf8_lossy(&py.stderr)
    );
    assert!(String::from_utf8_lossy(&py.stdout).contains("2 episodes"));

    // One episode in rerun: simulated again and checked against the recording.
    let rrd = dir.path().join("demo.rrd");
    let view = [
        "view",
        a.to_str().unwrap(),
        "--episode",
        "1",
        "--save",
        rrd.to_str().unwrap(),
    ];
    let line = ok(&tactx(&view).output().unwrap());
    assert!(line.contains("saved"), "{line}");
    assert!(std::fs::metadata(&rrd).unwrap().len() > 100_000);
    let e = err_line(
        &tactx(&["view", a.to_str().unwrap(), "--episode", "7"])
            .output()
            .unwrap(),
    );
    assert!(e.contains("no episode 7"), "{e}");

    // The LeRobot export of the same demonstrations, and a sensor they were not seen by.
    let lr = dir.path().join("lerobot");
    let export = |sensor: &str| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_tactx"));
        c.args(["export-lerobot", a.to_str().unwrap(), "--sensor", sensor])
            .args(["--out", lr.to_str().unwrap()]);
        c
    };
    let line = ok(&export("flexitac").output().unwrap());
    assert!(
        line.contains("2 episodes") && line.contains("30 fps"),
        "{line}"
    );
    let info = std::fs::read_to_string(lr.join("meta/info.json")).unwrap();
    assert!(info.contains("\"codebase_version\": \"v3.0\""), "{info}");
    assert!(lr.join("data/chunk-000/file-000.parquet").is_file());
    let e = err_line(&export("daimon").output().unwrap());
    assert!(e.contains("daimon"), "{e}");
}

#[test]
fn rollout_prints_its_summary_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("preset.toml");
    std::fs::write(&cfg, PRESET).unwrap();
    let c = cfg.to_str().unwrap();
    let out = tactx(&[
        "rollout",
        "--config",
        c,
        "--task",
        "pick_and_place",
        "--policy",
        "expert",
        "--sensor",
        "eflesh",
        "--episodes",
        "1",
    ])
    .output()
    .unwrap();
    let table = ok(&out);
    assert!(
        table.contains("| pick_and_place | expert | eflesh | 1 |"),
        "{table}"
    );
    // --save records the episode (scene, cameras, touch, signals, actions) for rerun.
    let rrd = dir.path().join("rollout.rrd");
    let out = tactx(&[
        "rollout",
        "--config",
        c,
        "--task",
        "wiping",
        "--policy",
        "expert-no-touch",
        "--sensor",
        "flexitac",
        "--episodes",
        "1",
        "--save",
        rrd.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    assert!(ok(&out).contains("| wiping | expert-no-touch | flexitac | 1 |"));
    let bytes = std::fs::metadata(&rrd).unwrap().len();
    assert!(bytes > 100_000, "a recording of {bytes} bytes");
    for (args, what) in [
        (vec!["--task", "juggling"], "juggling"),
        (vec!["--task", "wiping", "--policy", "act"], "act"),
        (vec!["--task", "wiping", "--sensor", "gelsight"], "gelsight"),
    ] {
        let mut a = vec!["rollout", "--config", c, "--episodes", "1"];
        a.extend(args);
        let e = err_line(&tactx(&a).output().unwrap());
        assert!(e.contains(what), "{e}");
    }
}

#[test]
fn an_arm_urdf_without_the_tasks_joints_is_one_line() {
    // The assets with panda_joint4 renamed: the task's robot needs all seven joints.
    let dir = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let copy = |from: &Path, to: &Path| {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(from).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
            }
        }
    };
    let assets = dir.path().join("assets");
    copy(&src, &assets);
    copy(&src.join("sensors"), &assets.join("sensors"));
    let urdf = std::fs::read_to_string(assets.join("franka_panda.urdf")).unwrap();
    assert!(urdf.contains("\"panda_joint4\""));
    let broken = urdf.replace("\"panda_joint4\"", "\"panda_elbow\"");
    std::fs::write(assets.join("franka_panda.urdf"), broken).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tactx"))
        .args([
            "rollout",
            "--task",
            "pick_and_place",
            "--episodes",
            "1",
            "--assets",
        ])
        .arg(&assets)
        .output()
        .unwrap();
    let e = err_line(&o);
    assert!(
        e.contains("franka_panda.urdf") && e.contains("panda_joint4"),
        "{e}"
    );
}
