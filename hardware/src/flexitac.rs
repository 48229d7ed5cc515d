//! FlexiTac: the public firmware scans the row/column matrix and sends each frame as the
//! header bytes 0xAA 0x55 followed by rows x cols unsigned bytes (each 10-bit ADC reading
//! shifted right by 2), row-major, at 2,000,000 baud. The public host software takes the
//! median of the first 30 frames as the baseline and keeps
//! clip(raw - baseline - 25, 0, 100), normalized to [0, 1].

use crate::ParseStats;

/// Frame header on the wire.
pub const HEADER: [u8; 2] = [0xAA, 0x55];
/// Frames the host's baseline is the median of.
pub const BASELINE_FRAMES: usize = 30;
/// Host dead band above the baseline (wire counts).
pub const DEADBAND: f32 = 25.0;
/// Host clip span above the dead band (wire counts).
pub const SPAN: f32 = 100.0;

/// A taxel layout of the public software (rows x cols).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
}

impl Layout {
    /// The firmware's default pad.
    pub const R12X32: Layout = Layout { rows: 12, cols: 32 };
    /// The 16 x 32 pad.
    pub const R16X32: Layout = Layout { rows: 16, cols: 32 };
    /// The paper's 12 x 16 grid.
    pub const R12X16: Layout = Layout { rows: 12, cols: 16 };

    /// Taxels per frame.
    pub fn taxels(self) -> usize {
        self.rows * self.cols
    }

    /// Bytes per frame on the wire, header included.
    pub fn frame_bytes(self) -> usize {
        HEADER.len() + self.taxels()
    }
}

/// One frame on the wire.
pub fn encode(raw: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER.len() + raw.len());
    out.extend_from_slice(&HEADER);
    out.extend_from_slice(raw);
    out
}

/// Streaming frame parser for one layout.
///
/// Taxel bytes take every value, the header's included, so a header alone does not mark a
/// frame: a frame is accepted once the next frame's header follows it exactly (or, at the
/// end of the stream, [`FrameParser::finish`] accepts a last complete frame). That costs one
/// frame of latency and makes a torn frame (a dropped or an extra byte) fail the check
/// instead of passing as a shifted image.
#[derive(Debug)]
pub struct FrameParser {
    layout: Layout,
    buf: Vec<u8>,
    aligned: bool,
    stats: ParseStats,
}

impl FrameParser {
    /// A parser for frames of `layout`.
    pub fn new(layout: Layout) -> Self {
        Self {
            layout,
            buf: Vec::new(),
            aligned: false,
            stats: ParseStats::default(),
        }
    }

    /// What it has seen so far.
    pub fn stats(&self) -> ParseStats {
        self.stats
    }

    fn header_at(&self, p: usize) -> bool {
        header_at(&self.buf, p)
    }

    /// Feeds `bytes` and returns the frames (taxel bytes, row-major) now confirmed.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<Vec<u8>> {
        self.buf.extend_from_slice(bytes);
        let n = self.layout.frame_bytes();
        crate::scan(
            &mut self.buf,
            &mut self.aligned,
            &mut self.stats,
            n,
            n + HEADER.len(),
            |b, p| {
                (header_at(b, p) && header_at(b, p + n))
                    .then(|| b[p + HEADER.len()..p + n].to_vec())
            },
        )
    }

    /// The end of the stream: the last frame, if the stream ends in a complete frame (its
    /// header exactly one frame before the end).
    pub fn finish(&mut self) -> Option<Vec<u8>> {
        let n = self.layout.frame_bytes();
        let start = self.buf.len().checked_sub(n);
        let last = start
            .filter(|&p| self.header_at(p))
            .map(|p| self.buf[p + HEADER.len()..].to_vec());
        self.stats.skipped_bytes += (self.buf.len() - if last.is_some() { n } else { 0 }) as u64;
        self.stats.frames += last.is_some() as u64;
        self.buf.clear();
        last
    }
}

fn header_at(buf: &[u8], p: usize) -> bool {
    buf.get(p..p + 2) == Some(&HEADER[..])
}

/// The public host processing: a per-taxel baseline from the median of the first
/// [`BASELINE_FRAMES`] frames, then clip(raw - baseline - 25, 0, 100) / 100.
#[derive(Debug, Clone)]
pub struct HostProcessing {
    taxels: usize,
    collected: Vec<Vec<u8>>,
    baseline: Option<Vec<f32>>,
}

impl HostProcessing {
    /// Processing for frames of `taxels` bytes.
    pub fn new(taxels: usize) -> Self {
        Self {
            taxels,
            collected: Vec::new(),
            baseline: None,
        }
    }

    /// The baseline, once the first frames are in.
    pub fn baseline(&self) -> Option<&[f32]> {
        self.baseline.as_deref()
    }

    /// Starts collecting a new baseline (the host's re-zeroing).
    pub fn rezero(&mut self) {
        self.collected.clear();
        self.baseline = None;
    }

    /// Processes one frame: None while the baseline is being collected (and for a frame of
    /// another size), the pressure image in [0, 1] after.
    pub fn process(&mut self, raw: &[u8]) -> Option<Vec<f32>> {
        if raw.len() != self.taxels {
            return None;
        }
        let Some(base) = &self.baseline else {
            self.collected.push(raw.to_vec());
            if self.collected.len() == BASELINE_FRAMES {
                let base = (0..self.taxels)
                    .map(|t| {
                        let mut v: Vec<u8> = self.collected.iter().map(|f| f[t]).collect();
                        v.sort_unstable();
                        // numpy's median: the mean of the two middle values.
                        let m = v.len() / 2;
                        (v[m - 1] as f32 + v[m] as f32) / 2.0
                    })
                    .collect();
                self.baseline = Some(base);
                self.collected.clear();
            }
            return None;
        };
        Some(
            raw.iter()
                .zip(base)
                .map(|(r, b)| (*r as f32 - b - DEADBAND).clamp(0.0, SPAN) / SPAN)
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(k: u8, layout: Layout) -> Vec<u8> {
        (0..layout.taxels())
            .map(|i| (i as u8).wrapping_mul(31).wrapping_add(k))
            .collect()
    }

    #[test]
    fn frames_are_confirmed_by_the_next_header_and_a_torn_one_is_dropped() {
        let l = Layout::R12X16;
        let mut bytes = Vec::new();
        for k in 0..5 {
            bytes.extend(encode(&image(k, l)));
        }
        // One byte of frame 2 lost.
        bytes.remove(2 * l.frame_bytes() + 40);
        let mut p = FrameParser::new(l);
        let mut got: Vec<Vec<u8>> = bytes.chunks(13).flat_map(|c| p.push(c)).collect();
        got.extend(p.finish());
        assert_eq!(
            got,
            vec![image(0, l), image(1, l), image(3, l), image(4, l)]
        );
        assert_eq!(p.stats().resyncs, 1);
        assert_eq!(p.stats().frames, 4);
    }

    #[test]
    fn host_processing_matches_the_public_formula() {
        let mut h = HostProcessing::new(2);
        for k in 0..BASELINE_FRAMES {
            assert!(h.process(&[40 + (k % 3) as u8, 10]).is_none());
        }
        assert_eq!(h.baseline().unwrap(), &[41.0, 10.0]);
        let v = h.process(&[41 + 25 + 50, 250]).unwrap();
        assert_eq!(v, vec![0.5, 1.0]);
        assert_eq!(h.process(&[0, 0]).unwrap(), vec![0.0, 0.0]);
        assert!(h.process(&[1, 2, 3]).is_none());
    }
}
