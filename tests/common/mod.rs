//! Helpers shared by the command-line tests.

// Each test binary uses some of them.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};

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
