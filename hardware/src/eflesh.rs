//! eFlesh through the AnySkin magnetometer board: five MLX90393 chips read in burst mode
//! (temperature, x, y, z each), sent over USB-CDC serial (nominally 115200 baud) by the
//! public `anyskin` Arduino sketch in one of two modes:
//!
//! - binary: 5 x (t, x, y, z) little-endian float32, then the two bytes `\r\n`: 82 bytes;
//! - text: the same 20 numbers separated by spaces or tabs, one frame per line.
//!
//! Field in microtesla, temperature in degrees Celsius. The host drops temperature, giving
//! the 15-D reading ordered x0, y0, z0, ..., x4, y4, z4 (`EFleshObservation::field_ut`).

use crate::ParseStats;

/// Magnetometer chips on the board.
pub const CHIPS: usize = 5;
/// Values per frame on the wire (t, x, y, z per chip).
pub const WIRE_VALUES: usize = 4 * CHIPS;
/// Bytes of one binary frame: 20 float32 and `\r\n`.
pub const BINARY_FRAME: usize = 4 * WIRE_VALUES + 2;
/// Largest field magnitude accepted as a reading (uT). The MLX90393's widest range is about
/// +-50 mT; anything far beyond is a misaligned or corrupted frame.
pub const MAX_FIELD_UT: f32 = 2.0e5;
/// Temperatures accepted as a reading (degrees C; the chip is specified for -40 to 125).
pub const TEMPERATURE_RANGE_C: (f32, f32) = (-100.0, 250.0);
/// Longest text line accepted (bytes); a longer run without a newline is garbage.
pub const MAX_LINE: usize = 1024;

/// One board frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardFrame {
    /// Field per chip and axis, x0, y0, z0, ..., x4, y4, z4 (uT).
    pub field_ut: [f32; 3 * CHIPS],
    /// Die temperature per chip (degrees C).
    pub temperature_c: [f32; CHIPS],
}

impl BoardFrame {
    /// The 20 wire values in the sketch's order: t0, x0, y0, z0, t1, ...
    pub fn wire_values(&self) -> [f32; WIRE_VALUES] {
        let mut v = [0f32; WIRE_VALUES];
        for c in 0..CHIPS {
            v[4 * c] = self.temperature_c[c];
            v[4 * c + 1..4 * c + 4].copy_from_slice(&self.field_ut[3 * c..3 * c + 3]);
        }
        v
    }

    /// The frame of 20 wire values, if they are a plausible reading.
    pub fn from_wire_values(v: &[f32; WIRE_VALUES]) -> Option<Self> {
        let mut f = BoardFrame {
            field_ut: [0.0; 3 * CHIPS],
            temperature_c: [0.0; CHIPS],
        };
        for c in 0..CHIPS {
            let t = v[4 * c];
            if !(TEMPERATURE_RANGE_C.0..=TEMPERATURE_RANGE_C.1).contains(&t) {
                return None;
            }
            f.temperature_c[c] = t;
            for a in 0..3 {
                let b = v[4 * c + 1 + a];
                if !(b.is_finite() && b.abs() <= MAX_FIELD_UT) {
                    return None;
                }
                f.field_ut[3 * c + a] = b;
            }
        }
        Some(f)
    }
}

/// One frame in binary mode.
pub fn encode_binary(f: &BoardFrame) -> [u8; BINARY_FRAME] {
    let mut out = [0u8; BINARY_FRAME];
    for (k, v) in f.wire_values().iter().enumerate() {
        out[4 * k..4 * k + 4].copy_from_slice(&v.to_le_bytes());
    }
    out[BINARY_FRAME - 2] = b'\r';
    out[BINARY_FRAME - 1] = b'\n';
    out
}

/// One frame in text mode: the 20 values separated by spaces, then `\r\n` (Arduino
/// `println`). Values are written with enough digits to read back the same float32.
pub fn encode_text(f: &BoardFrame) -> String {
    let mut s = f
        .wire_values()
        .iter()
        .map(|v| format!("{v:?}"))
        .collect::<Vec<_>>()
        .join(" ");
    s.push_str("\r\n");
    s
}

/// Streaming parser of the binary mode.
///
/// In step with the stream, each 82-byte frame must end in `\r\n` and hold a plausible
/// reading; otherwise the parser drops alignment and scans byte by byte for the next
/// position where a plausible reading ends in `\r\n`.
#[derive(Debug, Default)]
pub struct BinaryParser {
    buf: Vec<u8>,
    aligned: bool,
    stats: ParseStats,
}

impl BinaryParser {
    /// A parser that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// What it has seen so far.
    pub fn stats(&self) -> ParseStats {
        self.stats
    }

    /// Feeds `bytes` and returns the frames they complete.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<BoardFrame> {
        self.buf.extend_from_slice(bytes);
        crate::scan(
            &mut self.buf,
            &mut self.aligned,
            &mut self.stats,
            BINARY_FRAME,
            BINARY_FRAME,
            frame_at,
        )
    }
}

/// The binary frame at `p` of `buf`, if it ends in `\r\n` and holds a plausible reading.
fn frame_at(buf: &[u8], p: usize) -> Option<BoardFrame> {
    let b = &buf[p..p + BINARY_FRAME];
    if &b[BINARY_FRAME - 2..] != b"\r\n" {
        return None;
    }
    let mut v = [0f32; WIRE_VALUES];
    for (k, x) in v.iter_mut().enumerate() {
        *x = f32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]]);
    }
    BoardFrame::from_wire_values(&v)
}

/// Streaming parser of the text mode: one frame per line of exactly 20 numbers.
#[derive(Debug, Default)]
pub struct TextParser {
    line: Vec<u8>,
    overflow: bool,
    stats: ParseStats,
}

impl TextParser {
    /// A parser that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// What it has seen so far.
    pub fn stats(&self) -> ParseStats {
        self.stats
    }

    fn parse_line(line: &[u8]) -> Option<BoardFrame> {
        let text = std::str::from_utf8(line).ok()?;
        let mut v = [0f32; WIRE_VALUES];
        let mut n = 0;
        for tok in text.split([' ', '\t', '\r', ',']).filter(|t| !t.is_empty()) {
            if n == WIRE_VALUES {
                return None;
            }
            v[n] = tok.parse().ok()?;
            n += 1;
        }
        if n != WIRE_VALUES {
            return None;
        }
        BoardFrame::from_wire_values(&v)
    }

    /// Feeds `bytes` and returns the frames of the lines they complete. The first line of a
    /// stream may be a partial line; a malformed line is counted as rejected.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<BoardFrame> {
        let mut out = Vec::new();
        for &b in bytes {
            if b == b'\n' {
                if self.overflow {
                    self.overflow = false;
                } else if self.line.iter().any(|c| !c.is_ascii_whitespace()) {
                    match Self::parse_line(&self.line) {
                        Some(f) => out.push(f),
                        None => {
                            self.stats.rejected += 1;
                            self.stats.skipped_bytes += self.line.len() as u64 + 1;
                        }
                    }
                }
                self.line.clear();
            } else if self.overflow {
                self.stats.skipped_bytes += 1;
            } else if self.line.len() == MAX_LINE {
                self.stats.skipped_bytes += self.line.len() as u64 + 1;
                self.stats.resyncs += 1;
                self.line.clear();
                self.overflow = true;
            } else {
                self.line.push(b);
            }
        }
        self.stats.frames += out.len() as u64;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(k: f32) -> BoardFrame {
        let mut f = BoardFrame {
            field_ut: [0.0; 15],
            temperature_c: [25.0 + k; 5],
        };
        for (i, v) in f.field_ut.iter_mut().enumerate() {
            *v = 9000.0 - 613.7 * i as f32 + k;
        }
        f
    }

    #[test]
    fn a_binary_frame_is_82_bytes_in_the_sketch_order() {
        let b = encode_binary(&frame(0.0));
        assert_eq!(b.len(), 82);
        assert_eq!(&b[80..], b"\r\n");
        assert_eq!(f32::from_le_bytes(b[0..4].try_into().unwrap()), 25.0);
        assert_eq!(f32::from_le_bytes(b[4..8].try_into().unwrap()), 9000.0);
        assert_eq!(f32::from_le_bytes(b[16..20].try_into().unwrap()), 25.0);
        assert_eq!(
            f32::from_le_bytes(b[20..24].try_into().unwrap()),
            9000.0 - 613.7 * 3.0
        );
    }

    #[test]
    fn binary_frames_split_anywhere_decode_and_a_dropped_byte_costs_one_frame() {
        let mut bytes = Vec::new();
        for k in 0..4 {
            bytes.extend(encode_binary(&frame(k as f32)));
        }
        // Byte 100 (inside frame 1) is lost on the wire.
        bytes.remove(100);
        let mut p = BinaryParser::new();
        let mut got = Vec::new();
        for chunk in bytes.chunks(7) {
            got.extend(p.push(chunk));
        }
        assert_eq!(got, vec![frame(0.0), frame(2.0), frame(3.0)]);
        assert_eq!(p.stats().resyncs, 1);
        assert_eq!(p.stats().skipped_bytes, 81);
    }

    #[test]
    fn text_lines_decode_and_malformed_ones_are_counted() {
        let mut s = String::from("0.5 1.5\r\n");
        s += &encode_text(&frame(1.0));
        s += "1 2 3 nan 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20\r\n";
        s += &encode_text(&frame(2.0)).replace(' ', "\t");
        let mut p = TextParser::new();
        let got: Vec<_> = s.as_bytes().chunks(5).flat_map(|c| p.push(c)).collect();
        assert_eq!(got, vec![frame(1.0), frame(2.0)]);
        assert_eq!(p.stats().rejected, 2);
    }
}
