//! Device drivers: a byte stream (a serial port, a pseudo-terminal, a file) in, zeroed native
//! observations out, as [`TactileSource`]s that downstream code cannot tell from a
//! simulated finger.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read};
use std::time::{Duration, Instant};

use sensor_models::observation::{EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{
    EFleshObservation, FlexiTacObservation, Health, Observation, Sample, SensorKind, SourceError,
    TactileSource,
};

use crate::ParseStats;
use crate::eflesh::{BinaryParser, BoardFrame, TextParser};
use crate::flexitac::{FrameParser, HostProcessing, Layout};

/// Opens a serial device (or a pseudo-terminal's device path) with a short read timeout, so
/// a silent device is retried rather than blocking forever.
pub fn open_serial(path: &str, baud: u32) -> Result<Box<dyn serialport::SerialPort>, String> {
    serialport::new(path, baud)
        .timeout(Duration::from_millis(100))
        .open()
        .map_err(|e| format!("{path}: cannot open: {e}"))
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
        Err(e) => Err(SourceError::Disconnected {
            source_name: name.to_string(),
            reason: e.to_string(),
        }),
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
    zero_frames: usize,
    collected: Vec<[f32; EFLESH_CHANNELS]>,
    baseline: Option<[f32; EFLESH_CHANNELS]>,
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
            zero_frames: zero_frames.max(1),
            collected: Vec::new(),
            baseline: None,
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
    pub fn baseline(&self) -> Option<&[f32; EFLESH_CHANNELS]> {
        self.baseline.as_ref()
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
                let Some(base) = &self.baseline else {
                    self.collected.push(f.field_ut);
                    if self.collected.len() == self.zero_frames {
                        let n = self.collected.len() as f64;
                        let mut b = [0f32; EFLESH_CHANNELS];
                        for (c, v) in b.iter_mut().enumerate() {
                            *v = (self.collected.iter().map(|r| r[c] as f64).sum::<f64>() / n)
                                as f32;
                        }
                        self.baseline = Some(b);
                        self.collected.clear();
                    }
                    continue;
                };
                let mut field_ut = f.field_ut;
                for (v, b) in field_ut.iter_mut().zip(base) {
                    *v -= b;
                }
                return Ok(Some(Sample {
                    time_s: self.start.elapsed().as_secs_f64(),
                    observation: Observation::EFlesh(EFleshObservation { field_ut }),
                }));
            }
            if self.lost.is_some() {
                return Ok(None);
            }
            match read_some(&mut self.reader, &mut buf, &self.name) {
                Ok(Some(n)) => {
                    let frames = match self.mode {
                        EFleshMode::Binary => self.binary.push(&buf[..n]),
                        EFleshMode::Text => self.text.push(&buf[..n]),
                    };
                    self.pending.extend(frames);
                }
                Ok(None) => {
                    self.lost = Some("end of stream".into());
                    return Ok(None);
                }
                Err(e) => {
                    self.lost = Some(e.to_string());
                    return Err(e);
                }
            }
        }
    }

    fn zero(&mut self) {
        self.baseline = None;
        self.collected.clear();
    }

    fn health(&self) -> Health {
        health(self.stats(), self.baseline.is_none(), &self.lost)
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
    ) -> Result<Self, String> {
        if origin.0 + FLEXITAC_ROWS > layout.rows || origin.1 + FLEXITAC_COLS > layout.cols {
            return Err(format!(
                "{name}: a {FLEXITAC_ROWS} x {FLEXITAC_COLS} window at {origin:?} does not fit a \
                 {} x {} pad",
                layout.rows, layout.cols
            ));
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
                return Err(SourceError::Disconnected {
                    source_name: self.name.clone(),
                    reason,
                });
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
                Err(SourceError::Disconnected { reason, .. }) => {
                    self.lost = Some(reason.clone());
                    self.unreported = Some(reason);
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
