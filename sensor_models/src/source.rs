//! [`TactileSource`]: a stream of timestamped native observations of one sensor, the one
//! interface behind which a simulated finger and a real device are the same thing to
//! everything downstream (recording, datasets, training, deployment).

use crate::{Observation, SensorKind};

/// One observation and when it was taken.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Seconds since the source started (host clock for a device, simulated time for a
    /// simulation).
    pub time_s: f64,
    /// The native observation, zeroed against the source's baseline.
    pub observation: Observation,
}

/// How a source is doing.
#[derive(Debug, Clone, PartialEq)]
pub enum Health {
    /// Capturing its baseline (zeroing); no samples yet.
    Zeroing,
    /// Streaming.
    Ok,
    /// Streaming, but frames were lost (garbage, torn frames, dropped bytes).
    Degraded {
        /// Frames decoded so far.
        frames: u64,
        /// Times the stream lost alignment.
        resyncs: u64,
        /// Frames rejected (implausible values, malformed lines).
        rejected: u64,
    },
    /// The stream ended or the device disappeared.
    Lost {
        /// What happened.
        reason: String,
    },
}

/// Why a source could not give a sample: one line naming the source. Opaque, so a new kind
/// of failure is not a breaking change for the sources other crates implement.
#[derive(Debug, thiserror::Error)]
#[error("{source_name}: the device stopped answering: {reason}")]
pub struct SourceError {
    source_name: String,
    reason: String,
}

impl SourceError {
    /// The device behind `source_name` disappeared or its stream failed mid-stream, as
    /// `reason` (what the operating system said) tells.
    pub fn disconnected(source_name: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            source_name: source_name.into(),
            reason: reason.into(),
        }
    }

    /// What the operating system said.
    pub fn reason(&self) -> &str {
        &self.reason
    }
}

/// A stream of one sensor's observations.
pub trait TactileSource: Send {
    /// Which sensor.
    fn kind(&self) -> SensorKind;

    /// A name for messages (a device path, or `sim:<sensor>`).
    fn name(&self) -> &str;

    /// Blocks until the next sample; `Ok(None)` when the stream has ended cleanly.
    fn next_sample(&mut self) -> Result<Option<Sample>, SourceError>;

    /// Captures a new rest baseline from the next frames (the host's zeroing).
    fn zero(&mut self);

    /// How the source is doing.
    fn health(&self) -> Health;
}
