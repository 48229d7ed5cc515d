//! Device drivers: a byte stream (a serial port, a pseudo-terminal, a file) in, zeroed native
//! observations out, as [`TactileSource`]s that downstream code cannot tell from a
//! simulated finger.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read};
use std::time::{Duration, Instant};

use sensor_models::observation::{DAIMON_SIZE, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{
    DaimonObservation, EFleshObservation, FlexiTacObservation, Health, Observation, Sample,
    SensorKind, SourceError, TactileSource,
};

use crate::ParseStats;
use crate::daimon::{self, Field};
use crate::eflesh::{BinaryParser, BoardFrame, TextParser};
use crate::flexitac::{FrameParser, HostProcessing, Layout};

/// Opens a serial device (or a pseudo-terminal's device path) with a short read timeout, so
/// a silent device is retried rather than blocking forever.
pub fn open_serial(path: &str, baud: u32) -> Result<Box<dyn serialport::SerialPort>, crate::Error> {
    serialport::new(path, baud)
        .timeout(Duration::from_millis(100))
        .open()
        .map_err(|e| {
            crate::error::Kind::Open {
                path: path.to_string(),
                reason: e.to_string(),
            }
            .into()
        })
}

/// Reads once into `buf`: the bytes read, `Ok(None)` at the end of the stream; timeouts and
/// interruptions read nothing and are retried by the caller.
fn read_some<R: Read>(
    reader: &mut R,
    buf: &mut [u8],
    name: &str,
) -> Result<Option<usize>, SourceError> {
    match reader.read(buf) {
        Ok(0) => Ok(None),
        Ok(n) => Ok(Some(n)),
        Err(e)
            if matches!(
                e.kind(),
                ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
            ) =>
        {
            Ok(Some(0))
        }
        Err(e) => Err(SourceError::disconnected(name.to_string(), e.to_string())),
    }
}

/// Reads once and hands what came to `push`: `Ok(false)` once the stream has ended, an error
/// when the device is gone, either kept in `lost` for the health state.
fn pump<R: Read>(
    reader: &mut R,
    buf: &mut [u8],
    name: &str,
    lost: &mut Option<String>,
    push: impl FnOnce(&[u8]),
) -> Result<bool, SourceError> {
    if lost.is_some() {
        return Ok(false);
    }
    match read_some(reader, buf, name) {
        Ok(Some(n)) => {
            push(&buf[..n]);
            Ok(true)
        }
        Ok(None) => {
            *lost = Some("end of stream".into());
            Ok(false)
        }
        Err(e) => {
            *lost = Some(e.to_string());
            Err(e)
        }
    }
}

fn health(stats: ParseStats, zeroing: bool, lost: &Option<String>) -> Health {
    if let Some(reason) = lost {
        return Health::Lost {
            reason: reason.clone(),
        };
    }
    if zeroing {
        return Health::Zeroing;
    }
    if stats.resyncs > 0 || stats.rejected > 0 {
        Health::Degraded {
            frames: stats.frames,
            resyncs: stats.resyncs,
            rejected: stats.rejected,
        }
    } else {
        Health::Ok
    }
}

/// The host's zeroing of the eFlesh and Daimon drivers: the baseline is the mean of the
/// first `frames` readings after a start or a [`TactileSource::zero`], and every later
/// reading is returned less it.
#[derive(Debug, Clone)]
struct MeanBaseline {
    frames: usize,
    sum: Vec<f64>,
    seen: usize,
    baseline: Option<Vec<f32>>,
}

impl MeanBaseline {
    fn new(frames: usize) -> Self {
        Self {
            frames: frames.max(1),
            sum: Vec::new(),
            seen: 0,
            baseline: None,
        }
    }

    /// The reading zeroed, or `None` while the baseline is being captured.
    fn apply(&mut self, mut reading: Vec<f32>) -> Option<Vec<f32>> {
        if let Some(b) = &self.baseline
            && b.len() == reading.len()
        {
            for (v, b) in reading.iter_mut().zip(b) {
                *v -= b;
            }
            return Some(reading);
        }
        if self.sum.len() != reading.len() {
            // First reading, or a reading of another size (a vendor-side resolution change):
            // start over.
            self.sum = vec![0.0; reading.len()];
            self.seen = 0;
            self.baseline = None;
        }
        for (s, v) in self.sum.iter_mut().zip(&reading) {
            *s += *v as f64;
        }
        self.seen += 1;
        if self.seen == self.frames {
            let n = self.seen as f64;
            self.baseline = Some(self.sum.iter().map(|s| (s / n) as f32).collect());
        }
        None
    }

    fn rezero(&mut self) {
        *self = Self::new(self.frames);
    }

    fn baseline(&self) -> Option<&[f32]> {
        self.baseline.as_deref()
    }
}

/// The AnySkin board's two serial modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EFleshMode {
    /// 82-byte float32 frames.
    Binary,
    /// One line of 20 numbers per frame.
    Text,
}

/// eFlesh through the AnySkin board. Temperature is dropped; the baseline is the mean of the
/// first `zero_frames` frames (and again after [`TactileSource::zero`]), as the public host
/// software zeroes.
pub struct EFleshDriver<R: Read + Send> {
    name: String,
    reader: R,
    mode: EFleshMode,
    binary: BinaryParser,
    text: TextParser,
    pending: VecDeque<BoardFrame>,
    zeroing: MeanBaseline,
    start: Instant,
    lost: Option<String>,
}

impl<R: Read + Send> EFleshDriver<R> {
    /// A driver reading `reader` (named `name` in messages) in `mode`.
    pub fn new(name: &str, reader: R, mode: EFleshMode, zero_frames: usize) -> Self {
        Self {
            name: name.to_string(),
            reader,
            mode,
            binary: BinaryParser::new(),
            text: TextParser::new(),
            pending: VecDeque::new(),
            zeroing: MeanBaseline::new(zero_frames),
            start: Instant::now(),
            lost: None,
        }
    }

    /// The parser's counts.
    pub fn stats(&self) -> ParseStats {
        match self.mode {
            EFleshMode::Binary => self.binary.stats(),
            EFleshMode::Text => self.text.stats(),
        }
    }

    /// The current baseline (uT), once captured.
    pub fn baseline(&self) -> Option<&[f32]> {
        self.zeroing.baseline()
    }

    /// Timestamps samples from `epoch` (by default, the driver's creation), so that several
    /// sources share one clock.
    pub fn with_epoch(mut self, epoch: Instant) -> Self {
        self.start = epoch;
        self
    }
}

impl<R: Read + Send> TactileSource for EFleshDriver<R> {
    fn kind(&self) -> SensorKind {
        SensorKind::EFlesh
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn next_sample(&mut self) -> Result<Option<Sample>, SourceError> {
        let mut buf = [0u8; 4096];
        loop {
            while let Some(f) = self.pending.pop_front() {
                let Some(zeroed) = self.zeroing.apply(f.field_ut.to_vec()) else {
                    continue;
                };
                return Ok(Some(Sample {
                    time_s: self.start.elapsed().as_secs_f64(),
                    observation: Observation::EFlesh(EFleshObservation {
                        field_ut: zeroed.try_into().expect("15 channels"),
                    }),
                }));
            }
            let (mode, binary, text, pending) = (
                self.mode,
                &mut self.binary,
                &mut self.text,
                &mut self.pending,
            );
            let push = |bytes: &[u8]| {
                pending.extend(match mode {
                    EFleshMode::Binary => binary.push(bytes),
                    EFleshMode::Text => text.push(bytes),
                })
            };
            if !pump(&mut self.reader, &mut buf, &self.name, &mut self.lost, push)? {
                return Ok(None);
            }
        }
    }

    fn zero(&mut self) {
        self.zeroing.rezero();
    }

    fn health(&self) -> Health {
        health(self.stats(), self.zeroing.baseline().is_none(), &self.lost)
    }
}

/// FlexiTac through its firmware's frame stream, with the public host processing. Frames of
/// a pad larger than the model's 12 x 16 grid are cut to the 12 x 16 window at `origin`
/// (row, column); the paper's grid is plausibly half of a 12 x 32 pad.
pub struct FlexiTacDriver<R: Read + Send> {
    name: String,
    reader: R,
    layout: Layout,
    origin: (usize, usize),
    parser: FrameParser,
    host: HostProcessing,
    pending: VecDeque<Vec<u8>>,
    start: Instant,
    lost: Option<String>,
    unreported: Option<String>,
}

impl<R: Read + Send> FlexiTacDriver<R> {
    /// A driver for a pad of `layout`, keeping the 12 x 16 window at `origin`. A window that
    /// does not fit the pad is an error.
    pub fn new(
        name: &str,
        reader: R,
        layout: Layout,
        origin: (usize, usize),
    ) -> Result<Self, crate::Error> {
        if origin.0 + FLEXITAC_ROWS > layout.rows || origin.1 + FLEXITAC_COLS > layout.cols {
            return Err(crate::error::Kind::Window {
                name: name.to_string(),
                rows: FLEXITAC_ROWS,
                cols: FLEXITAC_COLS,
                origin,
                pad_rows: layout.rows,
                pad_cols: layout.cols,
            }
            .into());
        }
        Ok(Self {
            name: name.to_string(),
            reader,
            layout,
            origin,
            parser: FrameParser::new(layout),
            host: HostProcessing::new(FLEXITAC_ROWS * FLEXITAC_COLS),
            pending: VecDeque::new(),
            start: Instant::now(),
            lost: None,
            unreported: None,
        })
    }

    /// The parser's counts.
    pub fn stats(&self) -> ParseStats {
        self.parser.stats()
    }

    /// Timestamps samples from `epoch` (by default, the driver's creation), so that several
    /// sources share one clock.
    pub fn with_epoch(mut self, epoch: Instant) -> Self {
        self.start = epoch;
        self
    }

    fn window(&self, frame: &[u8]) -> Vec<u8> {
        let (r0, c0) = self.origin;
        (0..FLEXITAC_ROWS)
            .flat_map(|r| {
                let at = (r0 + r) * self.layout.cols + c0;
                frame[at..at + FLEXITAC_COLS].iter().copied()
            })
            .collect()
    }
}

impl<R: Read + Send> TactileSource for FlexiTacDriver<R> {
    fn kind(&self) -> SensorKind {
        SensorKind::FlexiTac
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn next_sample(&mut self) -> Result<Option<Sample>, SourceError> {
        let mut buf = [0u8; 8192];
        loop {
            while let Some(frame) = self.pending.pop_front() {
                let raw = self.window(&frame);
                if let Some(pressure) = self.host.process(&raw) {
                    return Ok(Some(Sample {
                        time_s: self.start.elapsed().as_secs_f64(),
                        observation: Observation::FlexiTac(FlexiTacObservation { raw, pressure }),
                    }));
                }
            }
            if let Some(reason) = self.unreported.take() {
                return Err(SourceError::disconnected(self.name.clone(), reason));
            }
            if self.lost.is_some() {
                return Ok(None);
            }
            match read_some(&mut self.reader, &mut buf, &self.name) {
                Ok(Some(n)) => {
                    let frames = self.parser.push(&buf[..n]);
                    self.pending.extend(frames);
                    continue;
                }
                Ok(None) => self.lost = Some("end of stream".into()),
                Err(e) => {
                    self.lost = Some(e.reason().to_string());
                    self.unreported = Some(e.reason().to_string());
                }
            }
            // The stream ended: its last frame has no header after it to confirm it, and
            // the frames still queued are delivered before the end (or the error) is.
            self.pending.extend(self.parser.finish());
        }
    }

    fn zero(&mut self) {
        self.host.rezero();
    }

    fn health(&self) -> Health {
        health(self.stats(), self.host.baseline().is_none(), &self.lost)
    }
}

/// Connects to a Daimon frame stream ([`crate::daimon`]) served on the vendor side: a Unix
/// socket when `address` is a path (it starts with `/` or `.`), otherwise a TCP `host:port`
/// (loopback, in practice). Reads time out after 100 ms, so a silent sender is retried.
pub fn open_frame_stream(address: &str) -> Result<Box<dyn Read + Send>, crate::Error> {
    let timeout = Some(Duration::from_millis(100));
    let fail = |what: &str, e: std::io::Error| crate::error::Kind::Connect {
        address: address.to_string(),
        what: what.to_string(),
        reason: e.to_string(),
    };
    if daimon::is_socket_path(address) {
        let s = std::os::unix::net::UnixStream::connect(address)
            .map_err(|e| fail("cannot connect to the frame stream", e))?;
        s.set_read_timeout(timeout)
            .map_err(|e| fail("cannot set a read timeout", e))?;
        Ok(Box::new(s))
    } else {
        let s = std::net::TcpStream::connect(address).map_err(|e| {
            fail(
                "cannot connect to the frame stream (host:port or a socket path)",
                e,
            )
        })?;
        s.set_read_timeout(timeout)
            .map_err(|e| fail("cannot set a read timeout", e))?;
        Ok(Box::new(s))
    }
}

/// Daimon through the vendor software's depth and shear fields, read from a frame stream
/// ([`crate::daimon`]). Each field is resampled to the model's 224 x 224 frame and zeroed
/// against the mean of the first `zero_frames` fields (and again after
/// [`TactileSource::zero`]).
pub struct DaimonDriver<R: Read + Send> {
    name: String,
    reader: R,
    parser: daimon::FrameParser,
    pending: VecDeque<Field>,
    zeroing: MeanBaseline,
    start: Instant,
    lost: Option<String>,
    buf: Vec<u8>,
}

impl<R: Read + Send> DaimonDriver<R> {
    /// A driver reading `reader` (named `name` in messages).
    pub fn new(name: &str, reader: R, zero_frames: usize) -> Self {
        Self {
            name: name.to_string(),
            reader,
            parser: daimon::FrameParser::new(),
            pending: VecDeque::new(),
            zeroing: MeanBaseline::new(zero_frames),
            start: Instant::now(),
            lost: None,
            buf: vec![0u8; 1 << 16],
        }
    }

    /// The parser's counts.
    pub fn stats(&self) -> ParseStats {
        self.parser.stats()
    }

    /// Timestamps samples from `epoch` (by default, the driver's creation), so that several
    /// sources share one clock.
    pub fn with_epoch(mut self, epoch: Instant) -> Self {
        self.start = epoch;
        self
    }
}

impl<R: Read + Send> TactileSource for DaimonDriver<R> {
    fn kind(&self) -> SensorKind {
        SensorKind::Daimon
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn next_sample(&mut self) -> Result<Option<Sample>, SourceError> {
        loop {
            while let Some(f) = self.pending.pop_front() {
                let Some(image) = self.zeroing.apply(daimon::resample(&f, DAIMON_SIZE)) else {
                    continue;
                };
                return Ok(Some(Sample {
                    time_s: self.start.elapsed().as_secs_f64(),
                    observation: Observation::Daimon(DaimonObservation { image }),
                }));
            }
            let (parser, pending) = (&mut self.parser, &mut self.pending);
            let push = |bytes: &[u8]| pending.extend(parser.push(bytes));
            if !pump(
                &mut self.reader,
                &mut self.buf,
                &self.name,
                &mut self.lost,
                push,
            )? {
                return Ok(None);
            }
        }
    }

    fn zero(&mut self) {
        self.zeroing.rezero();
    }

    fn health(&self) -> Health {
        health(self.stats(), self.zeroing.baseline().is_none(), &self.lost)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_daimon_driver_resamples_zeroes_and_ends_with_the_stream() {
        let (rows, cols) = (12, 16);
        let rest: Vec<f32> = (0..rows * cols * 3)
            .map(|k| 0.01 * (k % 3) as f32)
            .collect();
        let mut wire = Vec::new();
        for _ in 0..3 {
            wire.extend(daimon::encode(rows, cols, &rest, None));
        }
        // A uniform 0.5 mm press on top of the rest field.
        let press: Vec<f32> = rest
            .iter()
            .enumerate()
            .map(|(k, v)| if k % 3 == 0 { v + 0.5 } else { *v })
            .collect();
        wire.extend(b"\x00\x01junk");
        wire.extend(daimon::encode(rows, cols, &press, Some(1.0)));
        let mut d = DaimonDriver::new("test", std::io::Cursor::new(wire), 3);
        assert_eq!(d.health(), Health::Zeroing);
        let s = d.next_sample().unwrap().expect("one sample after zeroing");
        let Observation::Daimon(o) = s.observation else {
            panic!("a Daimon observation")
        };
        assert_eq!(o.image.len(), DAIMON_SIZE * DAIMON_SIZE * 3);
        for (k, v) in o.image.iter().enumerate() {
            let want = if k % 3 == 0 { 0.5 } else { 0.0 };
            assert!((v - want).abs() < 1e-5, "value {k}: {v}");
        }
        assert!(matches!(d.health(), Health::Degraded { resyncs: 1, .. }));
        assert!(d.next_sample().unwrap().is_none());
        assert!(matches!(d.health(), Health::Lost { .. }));
    }

    #[test]
    fn a_frame_stream_that_is_not_there_is_named() {
        let e = open_frame_stream("/nonexistent/daimon.sock").err().unwrap();
        assert!(e.is_open_failure());
        let e = e.to_string();
        assert!(
            e.starts_with("/nonexistent/daimon.sock: cannot connect"),
            "{e}"
        );
        let e = open_serial("/nonexistent/ttyUSB9", 115_200).err().unwrap();
        assert!(e.is_open_failure());
        assert!(
            e.to_string()
                .starts_with("/nonexistent/ttyUSB9: cannot open"),
            "{e}"
        );
    }
}
