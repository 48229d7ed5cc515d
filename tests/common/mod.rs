//! Helpers shared by the command-line tests.

use std::process::Output;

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
