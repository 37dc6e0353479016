//! Why a link to a board or an autopilot failed, whatever carries it.

use crate::transport::{ErrorKind, TransportError};

/// A link that failed: serial, SLCAN, SocketCAN, or MAVLink and
/// ArduPilot over serial, TCP and UDP. [`TransportError::kind`] says which
/// kind of failure it is, whatever the link.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The port could not be opened or set up.
    #[error("link {path}: {reason}")]
    Open {
        /// The port.
        path: String,
        /// Why.
        reason: String,
    },
    /// The peer hung up (a pseudo-terminal closed, a USB device unplugged).
    #[error("link {path}: the other end is gone ({reason})")]
    Disconnected {
        /// The port.
        path: String,
        /// What the system said.
        reason: String,
    },
    /// A write did not finish by its deadline (the peer stopped reading).
    #[error("link {path}: a frame could not be written by its deadline")]
    WriteTimeout {
        /// The port.
        path: String,
    },
    /// The peer ended the session (`BYE`) while this side still needed it.
    #[error("link {path}: the peer ended the session (BYE reason {reason}: {})", crate::link::message::bye_reason(*reason))]
    SessionEnded {
        /// The port.
        path: String,
        /// The `BYE`'s reason code.
        reason: u8,
    },
    /// Any other I/O error.
    #[error("link {path}: {source}")]
    Io {
        /// The port.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

impl TransportError for LinkError {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::Open { .. } => ErrorKind::Setup,
            Self::Disconnected { .. } | Self::SessionEnded { .. } => ErrorKind::Disconnected,
            Self::WriteTimeout { .. } => ErrorKind::Overflow,
            Self::Io { .. } => ErrorKind::Other,
        }
    }
}
