//! Emulation: simulated observations written as the real devices' bytes, on a
//! pseudo-terminal, at the device's rate, so tools written for the devices (and our own
//! drivers) read simulated data unchanged.

use std::time::{Duration, Instant};

use sensor_models::observation::{EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{EFleshObservation, FlexiTacObservation};

use crate::eflesh::{BoardFrame, CHIPS};
use crate::flexitac::Layout;

/// The board frame of a zeroed eFlesh observation: the chips' rest field added back (what
/// the board sends before the host zeroes it), at die temperature `temperature_c`.
pub fn eflesh_frame(
    obs: &EFleshObservation,
    rest_ut: &[f64; EFLESH_CHANNELS],
    temperature_c: f32,
) -> BoardFrame {
    let mut field_ut = [0f32; EFLESH_CHANNELS];
    for (c, v) in field_ut.iter_mut().enumerate() {
        *v = (obs.field_ut[c] as f64 + rest_ut[c]) as f32;
    }
    BoardFrame {
        field_ut,
        temperature_c: [temperature_c; CHIPS],
    }
}

/// The firmware frame (taxel bytes, row-major) of a FlexiTac observation on a pad of
/// `layout`: the observation's 12 x 16 raw bytes at the top-left, the rest of a larger pad
/// at the observation's lowest (rest-like) code.
pub fn flexitac_frame(obs: &FlexiTacObservation, layout: Layout) -> Vec<u8> {
    let rest = obs.raw.iter().copied().min().unwrap_or(0);
    let mut out = vec![rest; layout.taxels()];
    for r in 0..FLEXITAC_ROWS.min(layout.rows) {
        for c in 0..FLEXITAC_COLS.min(layout.cols) {
            out[r * layout.cols + c] = obs.raw[r * FLEXITAC_COLS + c];
        }
    }
    out
}

/// A pseudo-terminal pair: write the device's bytes to `master`; a reader opens `path`.
pub struct Pty {
    /// The emulated device's end.
    pub master: serialport::TTYPort,
    /// The other end, held open so the terminal stays up until a reader opens `path`.
    pub slave: serialport::TTYPort,
    /// Device path of the other end (e.g. `/dev/pts/4`).
    pub path: String,
}

/// Opens a pseudo-terminal pair.
pub fn open_pty() -> Result<Pty, crate::Error> {
    let (master, slave) =
        serialport::TTYPort::pair().map_err(|e| crate::error::Kind::Pty(e.to_string()))?;
    let path = serialport::SerialPort::name(&slave)
        .ok_or_else(|| crate::error::Kind::Pty("it has no device path".into()))?;
    Ok(Pty {
        master,
        slave,
        path,
    })
}

/// Keeps a fixed frame rate: [`Pacer::wait`] sleeps until the next frame is due.
#[derive(Debug)]
pub struct Pacer {
    period: Duration,
    next: Instant,
}

impl Pacer {
    /// A pacer at `hz` frames per second.
    pub fn new(hz: f64) -> Self {
        Self {
            period: Duration::from_secs_f64(1.0 / hz.max(1e-3)),
            next: Instant::now(),
        }
    }

    /// Sleeps until the next frame is due. The schedule is anchored to the wall clock, as a
    /// device's own clock is: late frames are caught up, so independent emulators started
    /// together stay in step however the host schedules them.
    pub fn wait(&mut self) {
        let now = Instant::now();
        if self.next > now {
            std::thread::sleep(self.next - now);
        }
        self.next += self.period;
    }
}

/// Bytes written to the pseudo-terminal that its reader has not taken yet (0 when that
/// cannot be told), read through the emulator's own hold on `slave`.
pub fn unread(slave: &serialport::TTYPort) -> u32 {
    serialport::SerialPort::bytes_to_read(slave).unwrap_or(0)
}

/// The environment variable that declares a machine without usable pseudo-terminals
/// (README, "Tests"): set to `1`, the tests that need one skip and say so; unset, they fail.
pub const NO_PTY_ENV: &str = "TACTX_NO_PTY";

/// For the tests that drive a pseudo-terminal: `true` when this machine can open and use
/// one. Where it cannot, returns `false` (the caller skips, printing why) only if
/// [`NO_PTY_ENV`] is `1`, and panics otherwise, so a test that cannot run never passes
/// silently.
pub fn pty_tests_can_run() -> bool {
    let usable = open_pty().and_then(|p| crate::driver::open_serial(&p.path, 115_200).map(|_| ()));
    match usable {
        Ok(()) => true,
        Err(e) if std::env::var(NO_PTY_ENV).as_deref() == Ok("1") => {
            eprintln!("skipped ({NO_PTY_ENV}=1): no usable pseudo-terminal on this machine: {e}");
            false
        }
        Err(e) => panic!(
            "no usable pseudo-terminal on this machine ({e}); on a machine without one, set \
             {NO_PTY_ENV}=1 to skip the tests that need it"
        ),
    }
}
