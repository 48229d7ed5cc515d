//! The real sensors' wire formats, as their public device software defines them (see
//! docs/wire-formats.md): streaming parsers for the eFlesh (AnySkin board, binary burst and
//! text modes) and FlexiTac serial streams, the FlexiTac host processing, the Daimon frame
//! stream that the vendor software's depth and shear fields are sent over, and the encoders
//! that write the same bytes (for emulation and tests).
//!
//! Every parser takes bytes as they arrive, in chunks of any size, and never panics on any
//! input: garbage, a torn frame or a dropped byte costs the frames it touches, the parser
//! resynchronizes on the next valid frame, and [`ParseStats`] counts what was lost.

#![warn(missing_docs)]

pub mod daimon;
pub mod driver;
pub mod eflesh;
pub mod emulate;
pub mod error;
pub mod flexitac;

pub use error::Error;

/// What a parser has seen so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ParseStats {
    /// Frames decoded.
    pub frames: u64,
    /// Bytes skipped while looking for the next frame (garbage and torn frames).
    pub skipped_bytes: u64,
    /// Times the stream lost frame alignment and had to resynchronize.
    pub resyncs: u64,
    /// Frames that were complete on the wire but rejected (implausible values, a malformed
    /// text line).
    pub rejected: u64,
}

/// The resynchronizing scan both binary parsers share: at each position of `buf` with at
/// least `need` bytes left, `accept` either decodes a frame of `len` bytes there (the scan
/// moves past it, in step with the stream) or not (the scan skips one byte, counting a
/// resynchronization when it was in step). What was consumed is drained from `buf`.
pub(crate) fn scan<T>(
    buf: &mut Vec<u8>,
    aligned: &mut bool,
    stats: &mut ParseStats,
    len: usize,
    need: usize,
    accept: impl Fn(&[u8], usize) -> Option<T>,
) -> Vec<T> {
    let mut out = Vec::new();
    let mut p = 0;
    while buf.len() - p >= need {
        if let Some(f) = accept(buf, p) {
            out.push(f);
            p += len;
            *aligned = true;
            continue;
        }
        if *aligned {
            *aligned = false;
            stats.resyncs += 1;
        }
        p += 1;
        stats.skipped_bytes += 1;
    }
    buf.drain(..p);
    stats.frames += out.len() as u64;
    out
}
