//! The export read by pyarrow (`tests/read_lerobot.py`): what LeRobot's loader reads it
//! with. Needs `python3` with pyarrow and numpy (`scripts/test` installs them); fails, not
//! skips, without them.

use std::path::Path;
use std::process::Command;

use sensor_models::SensorKind;

fn python_with_pyarrow() {
    let ok = Command::new("python3")
        .args(["-c", "import pyarrow, numpy"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "python3 with pyarrow and numpy is needed to check the LeRobot export \
         (`scripts/test` installs them; or put a venv with `pip install pyarrow numpy` first \
         on PATH)"
    );
}

fn check(out: &Path) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_lerobot.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(out)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        o.status.success() && text.trim_end().ends_with("ok"),
        "read_lerobot.py: {text}"
    );
}

#[test]
fn pyarrow_reads_every_column_index_and_stat_of_an_export() {
    python_with_pyarrow();
    let tmp = tempfile::tempdir().unwrap();
    let demos = tmp.path().join("demos");
    crate::common::write_demos(&demos, true);
    for sensor in [SensorKind::FlexiTac, SensorKind::EFlesh] {
        let out = tmp.path().join(sensor.name());
        lerobot::export(&demos, sensor, &out).unwrap();
        check(&out);
    }
    let out = tmp.path().join("daimon");
    let opts = lerobot::ExportOptions {
        daimon_resolution: 28,
        ..Default::default()
    };
    lerobot::export_with(&demos, SensorKind::Daimon, &out, &opts).unwrap();
    check(&out);
}

#[test]
fn the_check_script_catches_a_broken_export() {
    // The script must be able to fail: a stats.json with a wrong mean is reported.
    python_with_pyarrow();
    let tmp = tempfile::tempdir().unwrap();
    let (demos, out) = (tmp.path().join("demos"), tmp.path().join("out"));
    crate::common::write_demos(&demos, false);
    lerobot::export(&demos, SensorKind::EFlesh, &out).unwrap();
    let path = out.join("meta/stats.json");
    let mut stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    stats["observation.state"]["mean"][0] = serde_json::json!(123.0);
    std::fs::write(&path, stats.to_string()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_lerobot.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!o.status.success(), "{text}");
    assert!(text.contains("stats.json observation.state/mean"), "{text}");
}
