//! Helpers shared by the command-line tests.

// Not every helper is used by every module.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;

/// Asserts the command succeeded (showing its stderr if not) and returns its stdout.
pub fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).to_string()
}

/// Asserts the command failed without a panic and returns its `error:` line.
pub fn err_line(out: &Output) -> String {
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!e.contains("panicked"), "{e}");
    e.lines()
        .find(|l| l.starts_with("error"))
        .unwrap_or_else(|| panic!("no error line: {e}"))
        .to_string()
}

/// Starts `tactx emulate` with `args` on the preset at `preset` and the project's assets, and
/// returns it with the line it announced its device with.
pub fn emulate(args: &[&str], preset: &Path) -> (Child, String) {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut child = Command::new(env!("CARGO_BIN_EXE_tactx"))
        .arg("emulate")
        .args(args)
        .args(["--config", preset.to_str().unwrap()])
        .args(["--assets", assets.to_str().unwrap()])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    (child, line.trim().to_string())
}

/// The pair dataset the training and export tests share: 6 configurations x 4 trajectories of
/// three objects, 40 % validation.
const DATA_PRESET: &str = "seed = 11\n[protocol]\nframe_rate = 30.0\n[grasp]\nepisodes_per_indentor = 1\n[dataset]\ntrajectories_per_config = 4\nval_fraction = 0.4\nindentors = [\"small_ball\", \"square\", \"cylinder\"]\n";

/// That dataset, generated once per test process with `tactx generate` and the project's
/// assets (tests read it, none writes into it).
pub fn pair_dataset() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("tactx-pair-dataset-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let cfg = dir.join("data.toml");
        std::fs::write(&cfg, DATA_PRESET).unwrap();
        let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        let out = dir.join("data");
        ok(&Command::new(env!("CARGO_BIN_EXE_tactx"))
            .args(["generate", "--config", cfg.to_str().unwrap()])
            .args(["--out", out.to_str().unwrap()])
            .args(["--assets", assets.to_str().unwrap()])
            .output()
            .unwrap());
        out
    })
}
