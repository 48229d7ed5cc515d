//! Daimon: the vendor's software turns the camera images into depth and shear fields; a few
//! lines on the vendor side (README, "Feeding Daimon frames") send each field over a local
//! socket as one frame of the **TactX frame stream**, which [`FrameParser`] reads.
//!
//! One frame on the wire (all integers little-endian):
//!
//! | bytes | field |
//! |---|---|
//! | 4 | magic `TXFS` |
//! | 4 | `u32` header length `H`, 2 to [`MAX_HEADER`] |
//! | 4 | `u32` payload length `P`, at most [`MAX_PAYLOAD`] |
//! | `H` | header: a UTF-8 JSON object, `{"shape": [rows, cols, 3], "dtype": "<f4"}`, optionally `"time": seconds` (the sender's clock) |
//! | `P` | payload: rows x cols x 3 values of `dtype` (`<f4` or `<f8`, numpy's `dtype.str`), row-major, channels last: depth (mm, positive into the gel), shear x, shear y (mm) |
//! | 4 | `u32` CRC-32 (zlib's, Python's `zlib.crc32`) of header and payload |
//!
//! A stream socket does not drop bytes, but a sender can die mid-frame or a user can point
//! the driver at the wrong port: the parser validates the header before it waits for a
//! payload (so garbage that happens to contain the magic cannot stall it), checks the CRC,
//! and on any mismatch resynchronizes on the next magic, counting what it lost.

use serde::Deserialize;

use crate::ParseStats;

/// Frame magic.
pub const MAGIC: [u8; 4] = *b"TXFS";
/// Largest header accepted (bytes).
pub const MAX_HEADER: usize = 4096;
/// Largest payload accepted (bytes): 64 MiB, a 2048 x 2048 x 3 float64 field and more.
pub const MAX_PAYLOAD: usize = 64 << 20;
/// Largest side of a field (pixels).
pub const MAX_SIDE: usize = 4096;

/// Whether a frame stream address is a Unix socket path (it starts with `/` or `.`) rather
/// than a TCP `host:port`.
pub fn is_socket_path(address: &str) -> bool {
    address.starts_with('/') || address.starts_with('.')
}

/// One decoded frame: a rows x cols x 3 field in millimetres.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// rows x cols x 3 values, channels last (depth, shear x, shear y), mm.
    pub values: Vec<f32>,
    /// The sender's timestamp (s), when it sent one.
    pub time: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    shape: Vec<usize>,
    dtype: String,
    #[serde(default)]
    time: Option<f64>,
}

/// Bytes per value of a dtype the stream accepts.
fn dtype_size(dtype: &str) -> Option<usize> {
    match dtype {
        "<f4" | "float32" => Some(4),
        "<f8" | "float64" => Some(8),
        _ => None,
    }
}

/// One field as a frame on the wire, float32 (what the vendor side sends; for emulation
/// and tests). `values` holds rows x cols x 3 values.
pub fn encode(rows: usize, cols: usize, values: &[f32], time: Option<f64>) -> Vec<u8> {
    assert_eq!(values.len(), rows * cols * 3, "rows x cols x 3 values");
    let header = match time {
        Some(t) => format!(r#"{{"shape": [{rows}, {cols}, 3], "dtype": "<f4", "time": {t}}}"#),
        None => format!(r#"{{"shape": [{rows}, {cols}, 3], "dtype": "<f4"}}"#),
    };
    let payload: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    let mut crc = crc32fast::Hasher::new();
    crc.update(header.as_bytes());
    crc.update(&payload);
    let mut out = Vec::with_capacity(16 + header.len() + payload.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&crc.finalize().to_le_bytes());
    out
}

fn u32_at(buf: &[u8], at: usize) -> usize {
    u32::from_le_bytes(buf[at..at + 4].try_into().expect("4 bytes")) as usize
}

/// What the header says, or why it is not a frame's header.
fn parse_header(bytes: &[u8], payload: usize) -> Result<(usize, usize, usize, Option<f64>), ()> {
    let h: Header = serde_json::from_slice(bytes).map_err(|_| ())?;
    let size = dtype_size(&h.dtype).ok_or(())?;
    let [rows, cols, 3] = h.shape[..] else {
        return Err(());
    };
    if rows == 0 || cols == 0 || rows > MAX_SIDE || cols > MAX_SIDE {
        return Err(());
    }
    if rows * cols * 3 * size != payload || h.time.is_some_and(|t| !t.is_finite()) {
        return Err(());
    }
    Ok((rows, cols, size, h.time))
}

/// Streaming parser of the frame stream.
#[derive(Debug, Default)]
pub struct FrameParser {
    buf: Vec<u8>,
    aligned: bool,
    stats: ParseStats,
}

impl FrameParser {
    /// A parser at the start of a stream.
    pub fn new() -> Self {
        Self::default()
    }

    /// What it has seen so far.
    pub fn stats(&self) -> ParseStats {
        self.stats
    }

    /// Skips the byte at the front, counting a resynchronization if the stream was in step.
    fn skip(&mut self, n: usize) {
        if self.aligned {
            self.aligned = false;
            self.stats.resyncs += 1;
        }
        self.buf.drain(..n);
        self.stats.skipped_bytes += n as u64;
    }

    /// Takes the next bytes of the stream; returns the frames they complete.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<Field> {
        self.buf.extend_from_slice(bytes);
        let mut out = Vec::new();
        loop {
            // Find the magic; keep a partial magic at the end for the next push.
            match self.buf.windows(4).position(|w| w == MAGIC) {
                Some(0) => {}
                Some(p) => {
                    self.skip(p);
                    continue;
                }
                None => {
                    let keep = (1..4)
                        .rev()
                        .find(|&k| k <= self.buf.len() && self.buf.ends_with(&MAGIC[..k]))
                        .unwrap_or(0);
                    let n = self.buf.len() - keep;
                    if n > 0 {
                        self.skip(n);
                    }
                    break;
                }
            }
            if self.buf.len() < 12 {
                break;
            }
            let (h, p) = (u32_at(&self.buf, 4), u32_at(&self.buf, 8));
            if !(2..=MAX_HEADER).contains(&h) || p > MAX_PAYLOAD {
                self.skip(1);
                continue;
            }
            if self.buf.len() < 12 + h {
                break;
            }
            let Ok((rows, cols, size, time)) = parse_header(&self.buf[12..12 + h], p) else {
                self.skip(1);
                continue;
            };
            let total = 12 + h + p + 4;
            if self.buf.len() < total {
                break;
            }
            let crc = crc32fast::hash(&self.buf[12..12 + h + p]);
            if crc as usize != u32_at(&self.buf, 12 + h + p) {
                // A torn frame (the next frame's bytes read as this one's) or garbage.
                self.skip(1);
                continue;
            }
            let payload = &self.buf[12 + h..12 + h + p];
            let values: Vec<f32> = if size == 4 {
                payload
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
                    .collect()
            } else {
                payload
                    .chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")) as f32)
                    .collect()
            };
            self.buf.drain(..total);
            self.aligned = true;
            if values.iter().any(|v| !v.is_finite()) {
                self.stats.rejected += 1;
                continue;
            }
            self.stats.frames += 1;
            out.push(Field {
                rows,
                cols,
                values,
                time,
            });
        }
        out
    }
}

/// Resamples a rows x cols x 3 field to `size` x `size` x 3 by bilinear interpolation on
/// pixel centres (the vendor's field is taken to image the same sensing area as the model's
/// frame). A field of that size already is returned as it is.
pub fn resample(field: &Field, size: usize) -> Vec<f32> {
    if field.rows == size && field.cols == size {
        return field.values.clone();
    }
    let at = |r: usize, c: usize, ch: usize| field.values[(r * field.cols + c) * 3 + ch];
    let coord = |i: usize, n: usize| -> (usize, usize, f32) {
        let x = ((i as f32 + 0.5) * n as f32 / size as f32 - 0.5).clamp(0.0, (n - 1) as f32);
        let lo = x.floor() as usize;
        (lo, (lo + 1).min(n - 1), x - lo as f32)
    };
    let mut out = vec![0.0f32; size * size * 3];
    for i in 0..size {
        let (r0, r1, fr) = coord(i, field.rows);
        for j in 0..size {
            let (c0, c1, fc) = coord(j, field.cols);
            for ch in 0..3 {
                let top = at(r0, c0, ch) * (1.0 - fc) + at(r0, c1, ch) * fc;
                let bottom = at(r1, c0, ch) * (1.0 - fc) + at(r1, c1, ch) * fc;
                out[(i * size + j) * 3 + ch] = top * (1.0 - fr) + bottom * fr;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(rows: usize, cols: usize, seed: f32) -> Vec<f32> {
        (0..rows * cols * 3)
            .map(|k| ((k as f32) * 0.37 + seed).sin())
            .collect()
    }

    #[test]
    fn frames_round_trip_in_any_chunks() {
        let mut wire = Vec::new();
        let sent: Vec<Vec<f32>> = (0..3).map(|k| field(4, 5, k as f32)).collect();
        for (k, v) in sent.iter().enumerate() {
            wire.extend(encode(4, 5, v, Some(k as f64 * 0.5)));
        }
        for chunk in [1, 3, 7, 64, wire.len()] {
            let mut p = FrameParser::new();
            let got: Vec<Field> = wire.chunks(chunk).flat_map(|c| p.push(c)).collect();
            assert_eq!(got.len(), 3, "chunk {chunk}");
            for (k, f) in got.iter().enumerate() {
                assert_eq!((f.rows, f.cols, f.time), (4, 5, Some(k as f64 * 0.5)));
                assert_eq!(f.values, sent[k]);
            }
            assert_eq!(p.stats().resyncs, 0);
        }
    }

    #[test]
    fn a_torn_frame_costs_itself_and_the_stream_resynchronizes() {
        let a = encode(3, 3, &field(3, 3, 1.0), None);
        let b = encode(3, 3, &field(3, 3, 2.0), None);
        let mut wire = a.clone();
        wire.truncate(a.len() - 10); // the sender died mid-frame and restarted
        wire.extend(&b);
        wire.extend(b"garbage");
        wire.extend(&a);
        let mut p = FrameParser::new();
        let got = p.push(&wire);
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].values, field(3, 3, 2.0));
        assert_eq!(got[1].values, field(3, 3, 1.0));
        assert!(p.stats().resyncs >= 1 && p.stats().skipped_bytes > 0);
    }

    fn raw_frame(header: &[u8], payload: &[u8]) -> Vec<u8> {
        let mut frame = MAGIC.to_vec();
        frame.extend((header.len() as u32).to_le_bytes());
        frame.extend((payload.len() as u32).to_le_bytes());
        frame.extend(header);
        frame.extend(payload);
        let mut crc = crc32fast::Hasher::new();
        crc.update(header);
        crc.update(payload);
        frame.extend(crc.finalize().to_le_bytes());
        frame
    }

    #[test]
    fn float64_payloads_decode_and_malformed_headers_are_not_frames() {
        let payload: Vec<u8> = (0..6)
            .flat_map(|k| (k as f64 * 0.25).to_le_bytes())
            .collect();
        let good = raw_frame(br#"{"shape": [1, 2, 3], "dtype": "<f8"}"#, &payload);
        let got = FrameParser::new().push(&good);
        assert_eq!(got[0].values, vec![0.0, 0.25, 0.5, 0.75, 1.0, 1.25]);
        for header in [
            &br#"{"shape": [2, 2, 3], "dtype": "<f8"}"#[..], // shape disagrees with payload
            br#"{"shape": [1, 2, 3], "dtype": "<i2"}"#,      // dtype not accepted
            br#"{"shape": [4, 3], "dtype": "<f8"}"#,         // not rows x cols x 3
            br#"{"shape": [1, 2, 3], "dtype": "<f8", "x": 1}"#, // unknown field
            b"not json",
        ] {
            let mut p = FrameParser::new();
            let mut wire = raw_frame(header, &payload);
            wire.extend(&good);
            let got = p.push(&wire);
            assert_eq!(got.len(), 1, "{}", String::from_utf8_lossy(header));
            assert_eq!(got[0].values.len(), 6);
        }
        // Finite values only: a NaN field is complete on the wire but rejected.
        let nan: Vec<u8> = (0..6).flat_map(|_| f64::NAN.to_le_bytes()).collect();
        let mut p = FrameParser::new();
        assert!(
            p.push(&raw_frame(br#"{"shape": [1, 2, 3], "dtype": "<f8"}"#, &nan))
                .is_empty()
        );
        assert_eq!(p.stats().rejected, 1);
    }

    #[test]
    fn resampling_keeps_a_constant_and_a_ramp() {
        let rows = 6;
        let cols = 8;
        let values: Vec<f32> = (0..rows * cols * 3)
            .map(|k| {
                let c = (k / 3) % cols;
                if k % 3 == 0 { c as f32 } else { 2.0 }
            })
            .collect();
        let f = Field {
            rows,
            cols,
            values,
            time: None,
        };
        let out = resample(&f, 16);
        for i in 0..16 {
            for j in 0..16 {
                let k = (i * 16 + j) * 3;
                assert_eq!(out[k + 1], 2.0);
                // The column ramp maps linearly (away from the clamped edges).
                if (2..14).contains(&j) {
                    let x = (j as f32 + 0.5) * 8.0 / 16.0 - 0.5;
                    assert!((out[k] - x).abs() < 1e-5, "{j}: {} vs {x}", out[k]);
                }
            }
        }
    }
}
