//! The parsers over arbitrary byte streams (no panic, nothing invented from nothing, the
//! same frames whatever the chunking) and over valid frames spliced with garbage and fed in
//! arbitrary chunks (every valid frame after a resynchronization is recovered, in order);
//! then the drivers over the same streams read through `std::io::Read` in any chunks, with
//! read timeouts and an unplugged device (exactly the parser's frames come out, zeroed and,
//! for FlexiTac, windowed, and the stream ends with at most one error).
//!
//! Cases per harness: `TACTX_FUZZ_CASES` (default 200, the fast run CI does; the Daimon
//! driver, which resamples every field to 224 x 224, a hundredth of it). A long run:
//!
//! ```text
//! TACTX_FUZZ_CASES=1000000 cargo test --release -p hardware --test fuzz
//! ```
//!
//! A failing case is shrunk and its seed saved to `fuzz.proptest-regressions` beside this
//! file (proptest's default), which is checked in and replayed before the new cases.

use hardware::daimon;
use hardware::driver::{DaimonDriver, EFleshDriver, EFleshMode, FlexiTacDriver};
use hardware::eflesh::{self, BINARY_FRAME, BinaryParser, BoardFrame, TextParser};
use hardware::flexitac::{self, FrameParser, HostProcessing, Layout};
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::sample::Index;
use sensor_models::observation::{DAIMON_SIZE, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{Health, Observation, TactileSource};

/// The proptest settings of every harness here: `TACTX_FUZZ_CASES` cases (default 200).
fn config() -> ProptestConfig {
    let cases = match std::env::var("TACTX_FUZZ_CASES") {
        Ok(v) => v
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("TACTX_FUZZ_CASES must be a count, got {v:?}")),
        Err(_) => 200,
    };
    ProptestConfig {
        cases,
        ..ProptestConfig::default()
    }
}

const LAYOUTS: [Layout; 3] = [Layout::R12X16, Layout::R12X32, Layout::R16X32];

fn board_frame() -> impl Strategy<Value = BoardFrame> {
    (
        proptest::array::uniform15(-12_000.0f32..12_000.0),
        proptest::array::uniform5(-40.0f32..125.0),
    )
        .prop_map(|(field_ut, temperature_c)| BoardFrame {
            field_ut: field_ut.map(no_cr),
            temperature_c: temperature_c.map(no_cr),
        })
}

/// `v` a little nearer zero where one of its bytes is `\r`, so that a frame holds `\r\n`
/// only at its end. Binary mode has nothing else to align on: a reading whose bytes hold
/// `\r\n` (49.009815 degrees C is `0d 0a 44 42`) ends a plausible frame that starts in the
/// garbage before it, which the parser takes in place of the real one (a 10^6-case run
/// found that).
fn no_cr(v: f32) -> f32 {
    f32::from_le_bytes(v.to_le_bytes().map(|b| if b == b'\r' { b - 1 } else { b }))
}

/// A Daimon frame on the wire as a sender could write it: float32 or float64, with or
/// without a time.
fn daimon_frame(rows: usize, cols: usize, f64s: bool, seed: f32, time: Option<f64>) -> Vec<u8> {
    let values: Vec<f32> = (0..rows * cols * 3)
        .map(|k| (k as f32 * 0.37 + seed).sin())
        .collect();
    if !f64s {
        return daimon::encode(rows, cols, &values, time);
    }
    let header = match time {
        Some(t) => format!(r#"{{"shape": [{rows}, {cols}, 3], "dtype": "<f8", "time": {t}}}"#),
        None => format!(r#"{{"shape": [{rows}, {cols}, 3], "dtype": "<f8"}}"#),
    };
    let payload: Vec<u8> = values
        .iter()
        .flat_map(|&v| (v as f64).to_le_bytes())
        .collect();
    let mut crc = crc32fast::Hasher::new();
    crc.update(header.as_bytes());
    crc.update(&payload);
    let mut out = daimon::MAGIC.to_vec();
    out.extend((header.len() as u32).to_le_bytes());
    out.extend((payload.len() as u32).to_le_bytes());
    out.extend(header.as_bytes());
    out.extend(&payload);
    out.extend(crc.finalize().to_le_bytes());
    out
}

/// What a valid frame becomes on a bad wire: whole, cut short (either end), or with one
/// byte changed.
fn damaged(frame: Vec<u8>, how: u8, at: Index, byte: u8) -> Vec<u8> {
    let k = at.index(frame.len());
    match how % 4 {
        0 => frame,
        1 => frame[..k].to_vec(),
        2 => frame[k..].to_vec(),
        _ => {
            let mut f = frame;
            f[k] ^= byte | 1;
            f
        }
    }
}

/// Byte soup that reaches past the parsers' first checks: random runs, the formats' markers,
/// numeric text, and whole, torn and corrupted frames of every format.
fn soup() -> impl Strategy<Value = Vec<u8>> {
    let piece = prop_oneof![
        4 => vec(any::<u8>(), 0..64),
        1 => Just(b"\r\n".to_vec()),
        1 => Just(flexitac::HEADER.to_vec()),
        1 => Just(daimon::MAGIC.to_vec()),
        1 => "[-+0-9.eEnaifNI \t,\r\n]{0,80}".prop_map(String::into_bytes),
        2 => (board_frame(), any::<bool>(), any::<u8>(), any::<Index>(), any::<u8>()).prop_map(
            |(f, binary, how, at, byte)| {
                let wire = if binary {
                    eflesh::encode_binary(&f).to_vec()
                } else {
                    eflesh::encode_text(&f).into_bytes()
                };
                damaged(wire, how, at, byte)
            }
        ),
        2 => (0..LAYOUTS.len(), any::<u8>(), any::<u8>(), any::<Index>(), any::<u8>()).prop_map(
            |(l, fill, how, at, byte)| {
                let raw: Vec<u8> = (0..LAYOUTS[l].taxels())
                    .map(|i| (i as u8).wrapping_mul(fill))
                    .collect();
                damaged(flexitac::encode(&raw), how, at, byte)
            }
        ),
        2 => (
            1usize..5,
            1usize..5,
            any::<bool>(),
            -2.0f32..2.0,
            proptest::option::of(-1e3f64..1e3),
            any::<u8>(),
            any::<Index>(),
            any::<u8>(),
        )
            .prop_map(|(rows, cols, f64s, seed, time, how, at, byte)| {
                damaged(daimon_frame(rows, cols, f64s, seed, time), how, at, byte)
            }),
    ];
    vec(piece, 0..24).prop_map(|pieces| pieces.concat())
}

/// Any bytes at all, or the soup.
fn bytes() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![vec(any::<u8>(), 0..2000), soup()]
}

fn chunks() -> impl Strategy<Value = Vec<usize>> {
    vec(1usize..300, 1..8)
}

/// Feeds `bytes` to `push` in the chunk sizes given (cycled).
fn feed<T>(bytes: &[u8], chunks: &[usize], mut push: impl FnMut(&[u8]) -> Vec<T>) -> Vec<T> {
    let mut out = Vec::new();
    let mut at = 0;
    let mut k = 0;
    while at < bytes.len() {
        let n = chunks[k % chunks.len()].max(1).min(bytes.len() - at);
        out.extend(push(&bytes[at..at + n]));
        at += n;
        k += 1;
    }
    out
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

/// A frame the board could have sent: the plausibility check accepts its wire values as
/// they are.
fn plausible(f: &BoardFrame) -> bool {
    BoardFrame::from_wire_values(&f.wire_values()) == Some(*f)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn eflesh_binary_over_arbitrary_bytes(bytes in bytes(), chunks in chunks()) {
        let mut p = BinaryParser::new();
        let got = feed(&bytes, &chunks, |c| p.push(c));
        let s = p.stats();
        prop_assert_eq!(s.frames as usize, got.len());
        // Every byte went into a frame or was skipped, but for less than a frame held back.
        let used = s.skipped_bytes as usize + got.len() * BINARY_FRAME;
        prop_assert!(used <= bytes.len() && bytes.len() - used < BINARY_FRAME);
        for f in &got {
            prop_assert!(plausible(f), "{:?}", f);
            prop_assert!(contains(&bytes, &eflesh::encode_binary(f)), "{:?} is not in the input", f);
        }
        prop_assert_eq!(BinaryParser::new().push(&bytes), got);
    }

    #[test]
    fn eflesh_text_over_arbitrary_bytes(bytes in bytes(), chunks in chunks()) {
        let mut p = TextParser::new();
        let got = feed(&bytes, &chunks, |c| p.push(c));
        let s = p.stats();
        prop_assert_eq!(s.frames as usize, got.len());
        prop_assert!(s.skipped_bytes as usize <= bytes.len());
        // One frame per complete line at most.
        let lines = bytes.iter().filter(|&&b| b == b'\n').count();
        prop_assert!(got.len() + s.rejected as usize <= lines);
        for f in &got {
            prop_assert!(plausible(f), "{:?}", f);
        }
        prop_assert_eq!(TextParser::new().push(&bytes), got);
    }

    #[test]
    fn flexitac_over_arbitrary_bytes(bytes in bytes(), chunks in chunks()) {
        for layout in LAYOUTS {
            let mut p = FrameParser::new(layout);
            let mut got = feed(&bytes, &chunks, |c| p.push(c));
            got.extend(p.finish());
            let s = p.stats();
            prop_assert_eq!(s.frames as usize, got.len());
            // After the end of the stream, every byte went into a frame or was skipped.
            prop_assert_eq!(
                s.skipped_bytes as usize + got.len() * layout.frame_bytes(),
                bytes.len()
            );
            for f in &got {
                prop_assert_eq!(f.len(), layout.taxels());
                prop_assert!(contains(&bytes, &flexitac::encode(f)), "a frame not in the input");
            }
            let mut whole = FrameParser::new(layout);
            let mut again = whole.push(&bytes);
            again.extend(whole.finish());
            prop_assert_eq!(again, got);
        }
    }

    #[test]
    fn daimon_over_arbitrary_bytes(bytes in bytes(), chunks in chunks()) {
        let mut p = daimon::FrameParser::new();
        let got = feed(&bytes, &chunks, |c| p.push(c));
        let s = p.stats();
        prop_assert_eq!(s.frames as usize, got.len());
        prop_assert!(s.skipped_bytes as usize <= bytes.len());
        // Each frame, decoded or rejected, starts at a magic of its own.
        let magics = bytes.windows(4).filter(|w| *w == daimon::MAGIC).count();
        prop_assert!(got.len() + s.rejected as usize <= magics);
        for f in &got {
            prop_assert!((1..=daimon::MAX_SIDE).contains(&f.rows));
            prop_assert!((1..=daimon::MAX_SIDE).contains(&f.cols));
            prop_assert_eq!(f.values.len(), f.rows * f.cols * 3);
            prop_assert!(f.values.iter().all(|v| v.is_finite()));
            prop_assert!(f.time.is_none_or(f64::is_finite));
        }
        prop_assert_eq!(daimon::FrameParser::new().push(&bytes), got);
    }

    #[test]
    fn binary_frames_after_garbage_are_all_recovered(
        segments in vec(
            (vec(any::<u8>(), 0..120), vec(board_frame(), 1..4)),
            1..5,
        ),
        chunks in vec(1usize..200, 1..6),
    ) {
        let mut bytes = Vec::new();
        let mut want = Vec::new();
        for (garbage, frames) in &segments {
            bytes.extend(garbage);
            for f in frames {
                bytes.extend(eflesh::encode_binary(f));
                want.push(*f);
            }
        }
        let mut p = BinaryParser::new();
        let got = feed(&bytes, &chunks, |c| p.push(c));
        prop_assert_eq!(got, want);
    }

    #[test]
    fn text_frames_after_garbage_are_all_recovered(
        segments in vec(
            ("[ -~]{0,60}", vec(board_frame(), 1..4)),
            1..5,
        ),
        chunks in vec(1usize..200, 1..6),
    ) {
        let mut bytes = Vec::new();
        let mut want = Vec::new();
        for (garbage, frames) in &segments {
            // Garbage ends its line: a text frame starts a line.
            bytes.extend(garbage.as_bytes());
            bytes.extend(b"\r\n");
            for f in frames {
                bytes.extend(eflesh::encode_text(f).as_bytes());
                want.push(*f);
            }
        }
        let mut p = TextParser::new();
        let got = feed(&bytes, &chunks, |c| p.push(c));
        prop_assert_eq!(got, want);
    }

    #[test]
    fn flexitac_frames_after_garbage_are_all_recovered(
        segments in vec(
            // Garbage without the header's first byte, so it cannot hold a header itself,
            // and none or longer than a frame, so no header inside a frame's taxels can be
            // "confirmed" by the header after the garbage. (A map, not a filter: filtered
            // bytes would exceed proptest's budget of rejections in a long run.)
            (prop_oneof![
                Just(Vec::new()),
                vec((0u8..=254).prop_map(|b| if b >= 0xAA { b + 1 } else { b }), 200..300),
             ],
             vec(vec(any::<u8>(), 192), 1..4)),
            1..5,
        ),
        chunks in vec(1usize..500, 1..6),
    ) {
        let layout = Layout::R12X16;
        let mut bytes = Vec::new();
        let mut want: Vec<Vec<u8>> = Vec::new();
        let last = segments.len() - 1;
        for (k, (garbage, frames)) in segments.iter().enumerate() {
            bytes.extend(garbage);
            for (j, f) in frames.iter().enumerate() {
                bytes.extend(flexitac::encode(f));
                // A frame is confirmed by the header that follows it: the last one of a
                // segment followed by garbage is lost unless the garbage is empty.
                let confirmed = j + 1 < frames.len()
                    || k == last
                    || segments[k + 1].0.is_empty();
                if confirmed {
                    want.push(f.clone());
                }
            }
        }
        let mut p = FrameParser::new(layout);
        let mut got = feed(&bytes, &chunks, |c| p.push(c));
        got.extend(p.finish());
        prop_assert_eq!(got, want);
    }

    #[test]
    fn daimon_frames_after_garbage_and_torn_frames_are_all_recovered(
        segments in vec(
            (
                vec(any::<u8>(), 0..80),
                // A torn frame before the garbage: a valid frame cut short by this many bytes.
                proptest::option::of(1usize..60),
                vec(
                    (1usize..4, 1usize..5, vec(-5.0f32..5.0, 48)),
                    1..3,
                ),
            ),
            1..5,
        ),
        chunks in vec(1usize..300, 1..6),
    ) {
        let mut bytes = Vec::new();
        let mut want = Vec::new();
        for (garbage, torn, frames) in &segments {
            let mut garbage = garbage.clone();
            if let Some(cut) = torn {
                let f = daimon::encode(2, 2, &[0.5; 12], None);
                let kept = f.len().saturating_sub(*cut);
                bytes.extend(&f[..kept]);
                // Garbage that starts with the bytes cut off mends the frame (a 10^4-case
                // run drew a CRC byte so): it must not, for the frame to be torn.
                if let Some(g) = garbage.first_mut()
                    && *g == f[kept]
                {
                    *g ^= 1;
                }
            }
            bytes.extend(&garbage);
            for (rows, cols, pool) in frames {
                let values = pool[..rows * cols * 3].to_vec();
                bytes.extend(daimon::encode(*rows, *cols, &values, Some(1.5)));
                want.push((*rows, *cols, values));
            }
        }
        let mut p = daimon::FrameParser::new();
        let got: Vec<(usize, usize, Vec<f32>)> = feed(&bytes, &chunks, |c| p.push(c))
            .into_iter()
            .map(|f| (f.rows, f.cols, f.values))
            .collect();
        prop_assert_eq!(got, want);
    }
}

// ---- The drivers over the same streams ---------------------------------------------------

/// A device's stream as the drivers read it: `bytes` in the chunk sizes given (cycled), a
/// read that times out with nothing between some of them, then the end of the stream, or an
/// I/O error (the device unplugged) when `fails`.
struct Wire<'a> {
    bytes: &'a [u8],
    at: usize,
    chunks: &'a [usize],
    reads: usize,
    timeouts: bool,
    fails: bool,
}

impl<'a> Wire<'a> {
    fn new(bytes: &'a [u8], chunks: &'a [usize], timeouts: bool, fails: bool) -> Self {
        Self {
            bytes,
            at: 0,
            chunks,
            reads: 0,
            timeouts,
            fails,
        }
    }
}

impl std::io::Read for Wire<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.reads += 1;
        if self.timeouts && self.reads.is_multiple_of(3) {
            return Err(std::io::ErrorKind::TimedOut.into());
        }
        if self.at == self.bytes.len() {
            return if self.fails {
                Err(std::io::Error::new(
                    std::io::ErrorKind::BrokenPipe,
                    "unplugged",
                ))
            } else {
                Ok(0)
            };
        }
        let n = self.chunks[self.reads % self.chunks.len()]
            .min(buf.len())
            .min(self.bytes.len() - self.at);
        buf[..n].copy_from_slice(&self.bytes[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

/// Everything a source gives until its stream ends: the observations, and the error it
/// ended with (at most one: a source that has failed answers `Ok(None)` from then on, and
/// so does one whose stream ended, asked again).
fn drain(src: &mut dyn TactileSource) -> Result<(Vec<Observation>, bool), TestCaseError> {
    let mut out = Vec::new();
    let mut failed = false;
    loop {
        match src.next_sample() {
            Ok(Some(s)) => {
                prop_assert!(!failed, "a sample after the error");
                prop_assert!(s.time_s.is_finite() && s.time_s >= 0.0);
                out.push(s.observation);
            }
            Ok(None) => break,
            Err(e) => {
                prop_assert!(!failed, "a second error: {}", e);
                prop_assert!(e.to_string().starts_with("fuzz: "), "{}", e);
                failed = true;
            }
        }
    }
    prop_assert!(
        matches!(src.health(), Health::Lost { .. }),
        "{:?}",
        src.health()
    );
    prop_assert!(src.next_sample().unwrap().is_none());
    Ok((out, failed))
}

/// The mean of the first `n` readings, as the drivers' zeroing takes it (sums in f64).
fn mean_of(readings: &[Vec<f32>]) -> Vec<f32> {
    let n = readings.len() as f64;
    (0..readings[0].len())
        .map(|i| (readings.iter().map(|r| r[i] as f64).sum::<f64>() / n) as f32)
        .collect()
}

/// What a mean-zeroing driver gives for `readings`: nothing for the first `zero` (at least
/// one), then each reading less their mean.
fn zeroed(readings: &[Vec<f32>], zero: usize) -> Vec<Vec<f32>> {
    let zero = zero.max(1);
    if readings.len() <= zero {
        return Vec::new();
    }
    let base = mean_of(&readings[..zero]);
    readings[zero..]
        .iter()
        .map(|r| r.iter().zip(&base).map(|(v, b)| v - b).collect())
        .collect()
}

/// A run of valid frames of one kind, each after a little garbage, so that a driver gets
/// past its zeroing: eFlesh binary or text (kind 0, 1), FlexiTac of each layout (2 to 4) or
/// small Daimon fields (5).
fn run(kind: usize, frames: std::ops::Range<usize>) -> impl Strategy<Value = Vec<u8>> {
    let frame = (
        vec(any::<u8>(), 0..4),
        board_frame(),
        any::<u8>(),
        1usize..4,
        1usize..4,
        -2.0f32..2.0,
    )
        .prop_map(move |(garbage, f, fill, rows, cols, seed)| {
            let mut out = garbage;
            match kind {
                0 => out.extend(eflesh::encode_binary(&f)),
                1 => out.extend(eflesh::encode_text(&f).into_bytes()),
                2..=4 => {
                    let l = LAYOUTS[kind - 2];
                    let raw: Vec<u8> = (0..l.taxels())
                        .map(|i| (i as u8).wrapping_mul(fill))
                        .collect();
                    // No garbage inside a FlexiTac run: a frame is confirmed by the next
                    // header, so garbage would cost the frame before it.
                    out.clear();
                    out.extend(flexitac::encode(&raw));
                }
                _ => out.extend(daimon_frame(rows, cols, false, seed, None)),
            }
            out
        });
    vec(frame, frames).prop_map(|v| v.concat())
}

/// Any bytes or the soup, or a run of frames of `kind` (see [`run`]) between two soups.
fn stream(kind: usize, frames: std::ops::Range<usize>) -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        bytes(),
        (soup(), run(kind, frames), soup()).prop_map(|(a, b, c)| [a, b, c].concat()),
    ]
}

/// The Daimon driver's cases: it resamples every field to 224 x 224 (a millisecond or so),
/// so it runs a hundredth of `TACTX_FUZZ_CASES` (at least 20).
fn daimon_driver_config() -> ProptestConfig {
    let c = config();
    ProptestConfig {
        cases: (c.cases / 100).max(20),
        ..c
    }
}

proptest! {
    #![proptest_config(config())]

    /// The eFlesh driver gives, for any stream in any chunks, with timeouts and with the
    /// device unplugged at the end, the parser's frames less the mean of the first
    /// `zero` of them, and ends with one error naming it (unplugged) or none (end of stream).
    #[test]
    fn the_eflesh_driver_over_arbitrary_streams(
        (text, bytes) in any::<bool>().prop_flat_map(|t| (Just(t), stream(t as usize, 0..40))),
        chunks in chunks(),
        zero in 0usize..12,
        timeouts in any::<bool>(),
        fails in any::<bool>(),
    ) {
        let (mode, frames) = if text {
            (EFleshMode::Text, TextParser::new().push(&bytes))
        } else {
            (EFleshMode::Binary, BinaryParser::new().push(&bytes))
        };
        let wire = Wire::new(&bytes, &chunks, timeouts, fails);
        let mut d = EFleshDriver::new("fuzz", wire, mode, zero);
        let (got, failed) = drain(&mut d)?;
        prop_assert_eq!(failed, fails);
        let readings: Vec<Vec<f32>> = frames.iter().map(|f| f.field_ut.to_vec()).collect();
        let want = zeroed(&readings, zero);
        prop_assert_eq!(got.len(), want.len());
        for (o, w) in got.iter().zip(&want) {
            let Observation::EFlesh(e) = o else {
                return Err(TestCaseError::fail(format!("not an eFlesh observation: {o:?}")));
            };
            prop_assert_eq!(&e.field_ut[..], &w[..]);
        }
    }

    /// The FlexiTac driver, for any stream, pad and window origin: a window that does not fit
    /// the pad is refused; one that does gives the parser's frames (the last one too, at the
    /// end of the stream), windowed, after the host processing's zeroing.
    #[test]
    fn the_flexitac_driver_over_arbitrary_streams(
        (layout, bytes, origin) in (0..LAYOUTS.len()).prop_flat_map(|l| {
            let pad = LAYOUTS[l];
            let fitting = (0..=pad.rows - FLEXITAC_ROWS, 0..=pad.cols - FLEXITAC_COLS);
            (
                Just(l),
                stream(2 + l, 25..40),
                prop_oneof![4 => fitting, 1 => (0usize..6, 0usize..20)],
            )
        }),
        chunks in chunks(),
        timeouts in any::<bool>(),
        fails in any::<bool>(),
    ) {
        let layout = LAYOUTS[layout];
        let wire = Wire::new(&bytes, &chunks, timeouts, fails);
        let fits = origin.0 + FLEXITAC_ROWS <= layout.rows && origin.1 + FLEXITAC_COLS <= layout.cols;
        let mut d = match FlexiTacDriver::new("fuzz", wire, layout, origin) {
            Ok(d) => d,
            Err(e) => {
                prop_assert!(!fits, "{}", e);
                prop_assert!(e.to_string().starts_with("fuzz: "), "{}", e);
                return Ok(());
            }
        };
        prop_assert!(fits);
        let (got, failed) = drain(&mut d)?;
        prop_assert_eq!(failed, fails);
        let mut parser = FrameParser::new(layout);
        let mut frames = parser.push(&bytes);
        frames.extend(parser.finish());
        let mut host = HostProcessing::new(FLEXITAC_ROWS * FLEXITAC_COLS);
        let want: Vec<(Vec<u8>, Vec<f32>)> = frames
            .iter()
            .filter_map(|f| {
                let raw: Vec<u8> = (0..FLEXITAC_ROWS)
                    .flat_map(|r| {
                        let at = (origin.0 + r) * layout.cols + origin.1;
                        f[at..at + FLEXITAC_COLS].to_vec()
                    })
                    .collect();
                host.process(&raw).map(|p| (raw, p))
            })
            .collect();
        prop_assert_eq!(got.len(), want.len());
        for (o, (raw, pressure)) in got.iter().zip(&want) {
            let Observation::FlexiTac(t) = o else {
                return Err(TestCaseError::fail(format!("not a FlexiTac observation: {o:?}")));
            };
            prop_assert_eq!(&t.raw, raw);
            prop_assert_eq!(&t.pressure, pressure);
            prop_assert!(t.pressure.iter().all(|p| (0.0..=1.0).contains(p)));
        }
    }
}

proptest! {
    #![proptest_config(daimon_driver_config())]

    /// The Daimon driver gives, for any stream, the parser's fields resampled to the model's
    /// frame, less the mean of the first `zero`: finite (the fields here are bounded).
    #[test]
    fn the_daimon_driver_over_arbitrary_streams(
        bytes in stream(5, 0..8),
        chunks in chunks(),
        zero in 0usize..4,
        timeouts in any::<bool>(),
        fails in any::<bool>(),
    ) {
        let fields = daimon::FrameParser::new().push(&bytes);
        let wire = Wire::new(&bytes, &chunks, timeouts, fails);
        let mut d = DaimonDriver::new("fuzz", wire, zero);
        let (got, failed) = drain(&mut d)?;
        prop_assert_eq!(failed, fails);
        let readings: Vec<Vec<f32>> = fields.iter().map(|f| daimon::resample(f, DAIMON_SIZE)).collect();
        let want = zeroed(&readings, zero);
        prop_assert_eq!(got.len(), want.len());
        for (o, w) in got.iter().zip(&want) {
            let Observation::Daimon(i) = o else {
                return Err(TestCaseError::fail(format!("not a Daimon observation: {o:?}")));
            };
            prop_assert_eq!(i.image.len(), DAIMON_SIZE * DAIMON_SIZE * 3);
            prop_assert!(i.image == *w, "not the zeroed resampled field");
            prop_assert!(i.image.iter().all(|v| v.is_finite()));
        }
    }
}
