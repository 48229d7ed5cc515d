//! The real sensors' wire formats, as their public device software defines them
//! (`SENSOR_FACTS.md`): streaming parsers for the eFlesh (AnySkin board, binary burst and
//! text modes) and FlexiTac serial streams, the FlexiTac host processing, and the encoders
//! that write the same bytes (for emulation and tests).
//!
//! Every parser takes bytes as they arrive, in chunks of any size, and never panics on any
//! input: garbage, a torn frame or a dropped byte costs the frames it touches, the parser
//! resynchronizes on the next valid frame, and [`ParseStats`] counts what was lost.

#![warn(missing_docs)]

pub mod driver;
pub mod eflesh;
pub mod emulate;
pub mod flexitac;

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
