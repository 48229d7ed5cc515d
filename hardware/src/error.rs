//! [`Error`]: what can go wrong opening a device. Opaque, as urdf-rs's error is: its kind is
//! private, so a new kind of failure is not a breaking change; its `Display` is one line
//! naming the device.

/// An error opening or configuring a device.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct Error(#[from] Kind);

#[derive(Debug, thiserror::Error)]
pub(crate) enum Kind {
    /// A serial device (or pseudo-terminal) that cannot be opened.
    #[error("{path}: cannot open: {reason}")]
    Open { path: String, reason: String },
    /// A frame stream that cannot be connected to.
    #[error("{address}: {what}: {reason}")]
    Connect {
        address: String,
        what: String,
        reason: String,
    },
    /// No pseudo-terminal could be made.
    #[error("cannot open a pseudo-terminal: {0}")]
    Pty(String),
    /// A FlexiTac window that does not fit its pad.
    #[error(
        "{name}: a {rows} x {cols} window at {origin:?} does not fit a {pad_rows} x {pad_cols} pad"
    )]
    Window {
        name: String,
        rows: usize,
        cols: usize,
        origin: (usize, usize),
        pad_rows: usize,
        pad_cols: usize,
    },
}

impl Error {
    /// Whether the device (or terminal) could not be opened at all, as opposed to opened
    /// with settings that do not fit it.
    pub fn is_open_failure(&self) -> bool {
        matches!(
            self.0,
            Kind::Open { .. } | Kind::Pty(_) | Kind::Connect { .. }
        )
    }
}
