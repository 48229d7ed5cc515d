//! The device end of an emulation: where the frames go (a pseudo-terminal, or the Daimon
//! frame stream on a socket), the device's pace, its back-pressure, and when it closes.
//!
//! Frames are queued to a writer thread that paces them at the device's rate, so the next
//! grasp can be simulated while the current one streams. A reader busy for a moment fills
//! the device's buffer and is waited for; one that takes nothing for [`STALL`] is gone and
//! ends the emulation with an error. At the end the device closes only once its reader has
//! taken the last frames (a pty drops what is still queued when its master closes), or
//! after [`DRAIN`] without a reader.

use std::any::Any;
use std::io::{ErrorKind, Write};
use std::path::PathBuf;
use std::sync::mpsc::{SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

/// How long a reader may take nothing before the emulation ends with an error.
pub const STALL: Duration = Duration::from_secs(5);
/// How long a closing device waits for its reader to take the last frames.
pub const DRAIN: Duration = Duration::from_secs(10);

/// Where the device writes.
pub type Sink = Box<dyn Write + Send>;

/// An open emulated device.
pub struct Device {
    /// Its path (pseudo-terminal) or address (frame stream), as a reader opens it.
    pub path: String,
    sink: Option<Sink>,
    /// Bytes written that the reader has not taken yet (0 where that cannot be told); holds
    /// the device's other end (the pty's slave, the listener) open.
    queued: Box<dyn Fn() -> u32>,
    /// A socket file to remove once the device is closed.
    socket_file: Option<PathBuf>,
}

impl Device {
    /// A pseudo-terminal (eFlesh and FlexiTac are serial devices).
    pub fn pty() -> Result<Self> {
        let pty = hardware::emulate::open_pty()?;
        let slave = pty.slave;
        Ok(Self {
            path: pty.path,
            sink: Some(Box::new(pty.master)),
            queued: Box::new(move || hardware::emulate::unread(&slave)),
            socket_file: None,
        })
    }

    /// The Daimon frame stream at `address` (a socket path, or `host:port`): binds, calls
    /// `announce` (where a reader should connect), and waits for one reader.
    pub fn frame_stream(address: &str, announce: impl FnOnce() -> Result<()>) -> Result<Self> {
        let (sink, listener, socket_file): (Sink, Box<dyn Any>, _) =
            if hardware::daimon::is_socket_path(address) {
                let _ = std::fs::remove_file(address);
                let listener = std::os::unix::net::UnixListener::bind(address)
                    .with_context(|| format!("--listen {address}: cannot bind"))?;
                announce()?;
                let (stream, _) = listener
                    .accept()
                    .with_context(|| format!("{address}: accept"))?;
                (
                    Box::new(stream),
                    Box::new(listener),
                    Some(PathBuf::from(address)),
                )
            } else {
                let listener = std::net::TcpListener::bind(address)
                    .with_context(|| format!("--listen {address}: cannot bind"))?;
                announce()?;
                let (stream, _) = listener
                    .accept()
                    .with_context(|| format!("{address}: accept"))?;
                (Box::new(stream), Box::new(listener), None)
            };
        Ok(Self {
            path: address.to_string(),
            sink: Some(sink),
            queued: Box::new(move || {
                let _open = &listener;
                0
            }),
            socket_file,
        })
    }

    /// The writer end, for [`spawn_writer`] (once).
    pub fn take_sink(&mut self) -> Sink {
        self.sink.take().expect("the sink is taken once")
    }

    /// Closes the device once its reader has taken what is queued (or after `drain`),
    /// `sink` being the writer end the writer thread gave back.
    pub fn close(self, sink: Sink, drain: Duration) {
        let until = Instant::now() + drain;
        while (self.queued)() > 0 && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(Duration::from_millis(100));
        drop(sink);
        drop(self.queued);
        if let Some(f) = &self.socket_file {
            let _ = std::fs::remove_file(f);
        }
    }
}

/// Writes all of `bytes` to `sink`, waiting while it is full; a sink that takes nothing for
/// `stall` (its reader is gone) or fails is an error naming `device`.
pub fn write_frame(
    sink: &mut dyn Write,
    bytes: &[u8],
    stall: Duration,
    device: &str,
) -> Result<()> {
    let (mut rest, mut progress) = (bytes, Instant::now());
    while !rest.is_empty() {
        match sink.write(rest) {
            Ok(n) if n > 0 => {
                rest = &rest[n..];
                progress = Instant::now();
            }
            Ok(_) => {}
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) => {}
            Err(e) => bail!("{device}: cannot write: {e}"),
        }
        if !rest.is_empty() {
            if progress.elapsed() >= stall {
                bail!(
                    "{device}: no one is reading (nothing taken for {} s)",
                    stall.as_secs_f64()
                );
            }
            std::thread::yield_now();
        }
    }
    Ok(())
}

/// A thread writing the frames sent to it to `sink` at `rate` Hz (about two seconds of
/// frames can wait in the queue). It ends when the sender is dropped, giving the sink
/// back, or at the first write error; a send that fails means it has ended and its error
/// comes with `join`.
pub fn spawn_writer(
    mut sink: Sink,
    rate: f64,
    device: String,
    stall: Duration,
) -> (SyncSender<Vec<u8>>, JoinHandle<Result<Sink>>) {
    let (tx, rx) = sync_channel::<Vec<u8>>(((2.0 * rate) as usize).max(16));
    let writer = std::thread::spawn(move || -> Result<Sink> {
        let mut pacer = hardware::emulate::Pacer::new(rate);
        for bytes in rx {
            write_frame(&mut sink, &bytes, stall, &device)?;
            pacer.wait();
        }
        sink.flush()?;
        Ok(sink)
    });
    (tx, writer)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    /// Takes at most `chunk` bytes per call and refuses every other call, as a busy reader.
    struct Slow {
        got: Vec<u8>,
        chunk: usize,
        calls: usize,
    }

    impl Write for Slow {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.calls += 1;
            if self.calls.is_multiple_of(2) {
                return Err(ErrorKind::WouldBlock.into());
            }
            let n = b.len().min(self.chunk);
            self.got.extend_from_slice(&b[..n]);
            Ok(n)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    struct Full;
    impl Write for Full {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(ErrorKind::WouldBlock.into())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    struct Broken;
    impl Write for Broken {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(ErrorKind::BrokenPipe.into())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_busy_reader_is_waited_for_and_gets_every_byte_in_order() {
        let mut s = Slow {
            got: Vec::new(),
            chunk: 3,
            calls: 0,
        };
        let frame: Vec<u8> = (0..=255).collect();
        write_frame(&mut s, &frame, Duration::from_secs(1), "dev").unwrap();
        assert_eq!(s.got, frame);
    }

    #[test]
    fn a_reader_that_takes_nothing_ends_the_emulation_naming_the_device() {
        let t = Instant::now();
        let e = write_frame(&mut Full, b"frame", Duration::from_millis(50), "/dev/pts/9")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("/dev/pts/9") && e.contains("no one is reading"),
            "{e}"
        );
        assert!(t.elapsed() >= Duration::from_millis(50));
    }

    #[test]
    fn a_write_error_is_one_line_naming_the_device() {
        let e = write_frame(&mut Broken, b"x", STALL, "sock")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("sock: cannot write"), "{e}");
    }

    #[test]
    fn the_writer_paces_frames_at_the_rate() {
        let (tx, writer) = spawn_writer(Box::new(Vec::<u8>::new()), 100.0, "v".into(), STALL);
        let t = Instant::now();
        for k in 0..11u8 {
            tx.send(vec![k]).unwrap();
        }
        drop(tx);
        writer.join().unwrap().unwrap();
        // 11 frames at 100 Hz: the last is due 100 ms after the first.
        assert!(
            t.elapsed() >= Duration::from_millis(95),
            "{:?}",
            t.elapsed()
        );
    }

    #[cfg(unix)]
    #[test]
    fn the_frame_stream_serves_one_reader_and_removes_its_socket() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.sock");
        let p = path.display().to_string();
        let reader = {
            let p = p.clone();
            std::thread::spawn(move || {
                let mut s = loop {
                    match std::os::unix::net::UnixStream::connect(&p) {
                        Ok(s) => break s,
                        Err(_) => std::thread::sleep(Duration::from_millis(5)),
                    }
                };
                let mut got = Vec::new();
                s.read_to_end(&mut got).unwrap();
                got
            })
        };
        let mut dev = Device::frame_stream(&p, || Ok(())).unwrap();
        let (tx, writer) = spawn_writer(dev.take_sink(), 1000.0, p.clone(), STALL);
        tx.send(b"TXFS one".to_vec()).unwrap();
        tx.send(b"TXFS two".to_vec()).unwrap();
        drop(tx);
        let sink = writer.join().unwrap().unwrap();
        dev.close(sink, DRAIN);
        assert_eq!(reader.join().unwrap(), b"TXFS oneTXFS two");
        assert!(!path.exists());
    }
}
