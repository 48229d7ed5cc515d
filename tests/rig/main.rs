//! The tests that run emulated devices in real time (`tactx emulate` over pseudo-terminals and
//! sockets, `tactx record` of two of them), in a process of their own, one at a time (`turn`):
//! beside the CPU-heavy training tests of `tests/it` the two devices' clocks skewed apart.

#[path = "../it/common.rs"]
mod common;
mod emulate;
mod record;

/// One rig test at a time: four emulators and two recorders at once on a small machine would
/// skew the two devices' clocks more than a real rig's.
static RIG: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// This test's turn on the rig (a failed test's poisoned lock still gives it).
pub fn turn() -> std::sync::MutexGuard<'static, ()> {
    RIG.lock().unwrap_or_else(|e| e.into_inner())
}
