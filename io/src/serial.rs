//! octolink over a serial port or a pseudo-terminal (`serialport` crate,
//! without its libudev default): frames out, frames in, every wait bounded.
//!
//! Owns the port and the frame decoder of one link end. It sends and
//! receives [`Message`]s; what they mean (whose state, which cycle, what to
//! do when one is missing) is the caller's.

use std::io::{Read as _, Write as _};
use std::time::{Duration, Instant};

use serialport::{SerialPort as _, TTYPort};

use crate::link::serial::{encode_frame, FrameCounts, FrameDecoder, MAX_ENCODED_FRAME};
use crate::link::Message;
use crate::transport::{ErrorKind, TransportError};

/// The default baud rate of a serial link.
pub const DEFAULT_BAUD: u32 = 921_600;

/// A serial link that failed.
#[derive(Debug, thiserror::Error)]
pub enum SerialError {
    /// The port could not be opened or set up.
    #[error("serial port {path}: {reason}")]
    Open {
        /// The port.
        path: String,
        /// Why.
        reason: String,
    },
    /// The peer hung up (a pseudo-terminal closed, a USB device unplugged).
    #[error("serial port {path}: the other end is gone ({reason})")]
    Disconnected {
        /// The port.
        path: String,
        /// What the system said.
        reason: String,
    },
    /// A write did not finish by its deadline (the peer stopped reading).
    #[error("serial port {path}: a frame could not be written by its deadline")]
    WriteTimeout {
        /// The port.
        path: String,
    },
    /// Any other I/O error.
    #[error("serial port {path}: {source}")]
    Io {
        /// The port.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

impl TransportError for SerialError {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::Open { .. } => ErrorKind::Setup,
            Self::Disconnected { .. } => ErrorKind::Disconnected,
            Self::WriteTimeout { .. } => ErrorKind::Overflow,
            Self::Io { .. } => ErrorKind::Other,
        }
    }
}

/// One end of a serial link.
pub struct SerialLink {
    port: TTYPort,
    /// The other end of a pseudo-terminal this link created, kept open so
    /// the link stays up while no peer has the path open.
    _pty_peer: Option<TTYPort>,
    path: String,
    decoder: FrameDecoder,
    /// Bytes read but not yet decoded (what followed the last frame).
    rx: [u8; 256],
    rx_at: usize,
    rx_len: usize,
    /// Hold writes to this byte rate (10 bits a byte), as a real UART would.
    pace_bytes_per_s: Option<f64>,
    paced_until: Option<Instant>,
}

fn is_hangup(e: &std::io::Error) -> bool {
    // EIO: a pseudo-terminal whose other end closed; EBADF / ENXIO: a device
    // that went away.
    matches!(e.raw_os_error(), Some(5 | 6 | 9 | 19))
        || e.kind() == std::io::ErrorKind::BrokenPipe
        || e.kind() == std::io::ErrorKind::UnexpectedEof
}

impl SerialLink {
    /// Opens a serial device (or the path of a pseudo-terminal) at `baud`.
    pub fn open(path: &str, baud: u32) -> Result<Self, SerialError> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(10))
            .open_native()
            .map_err(|e| SerialError::Open {
                path: path.to_string(),
                reason: e.to_string(),
            })?;
        Ok(Self::with_port(port, None, path.to_string()))
    }

    /// Creates a new pseudo-terminal and takes its controlling end; a peer
    /// opens [`SerialLink::path`] as if it were a serial device.
    pub fn open_pty() -> Result<Self, SerialError> {
        let fail = |e: serialport::Error| SerialError::Open {
            path: "a new pseudo-terminal".to_string(),
            reason: e.to_string(),
        };
        let (master, slave) = TTYPort::pair().map_err(fail)?;
        let path = slave.name().ok_or_else(|| SerialError::Open {
            path: "a new pseudo-terminal".to_string(),
            reason: "it has no name".to_string(),
        })?;
        Ok(Self::with_port(master, Some(slave), path))
    }

    fn with_port(port: TTYPort, peer: Option<TTYPort>, path: String) -> Self {
        Self {
            port,
            _pty_peer: peer,
            path,
            decoder: FrameDecoder::new(),
            rx: [0; 256],
            rx_at: 0,
            rx_len: 0,
            pace_bytes_per_s: None,
            paced_until: None,
        }
    }

    /// The path a peer opens (the device, or the pseudo-terminal's).
    #[must_use]
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Holds every write to the byte rate of `baud` with 8N1 framing, so a
    /// pseudo-terminal carries no more than the real line would.
    pub fn set_pace(&mut self, baud: Option<u32>) {
        self.pace_bytes_per_s = baud.map(|b| f64::from(b) / 10.0);
    }

    fn io_error(&self, e: std::io::Error) -> SerialError {
        if is_hangup(&e) {
            SerialError::Disconnected {
                path: self.path.clone(),
                reason: e.to_string(),
            }
        } else {
            SerialError::Io {
                path: self.path.clone(),
                source: e,
            }
        }
    }

    /// Sends one message as a frame, giving up at `deadline`.
    pub fn send(&mut self, message: &Message, deadline: Instant) -> Result<usize, SerialError> {
        let mut frame = [0u8; MAX_ENCODED_FRAME];
        let n = encode_frame(message, &mut frame).map_err(|e| SerialError::Io {
            path: self.path.clone(),
            source: std::io::Error::other(format!("encoding: {e:?}")),
        })?;
        // Paced: the frame takes the line for n bytes at the byte rate, as
        // a real UART's would, and reaches the peer when its last byte does:
        // so the write waits out the frame's time on the line first.
        if let Some(rate) = self.pace_bytes_per_s {
            let now = Instant::now();
            let start = self.paced_until.map_or(now, |t| t.max(now));
            let end = start + Duration::from_secs_f64(n as f64 / rate);
            self.paced_until = Some(end);
            std::thread::sleep(end - now);
        }
        let mut at = 0;
        while at < n {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(SerialError::WriteTimeout {
                    path: self.path.clone(),
                });
            }
            self.port
                .set_timeout(left)
                .map_err(|e| self.io_error(e.into()))?;
            match self.port.write(&frame[at..n]) {
                Ok(0) => {
                    return Err(SerialError::Disconnected {
                        path: self.path.clone(),
                        reason: "write returned 0".to_string(),
                    })
                }
                Ok(k) => at += k,
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(self.io_error(e)),
            }
        }
        Ok(n)
    }

    /// The next message, waiting no later than `deadline`; garbage and
    /// damaged frames are counted ([`SerialLink::counts`]) and skipped.
    pub fn receive_until(&mut self, deadline: Instant) -> Result<Option<Message>, SerialError> {
        loop {
            // Bytes already read first: a frame may be waiting in them.
            while self.rx_at < self.rx_len {
                let b = self.rx[self.rx_at];
                self.rx_at += 1;
                if let Some(Ok(m)) = self.decoder.push(b) {
                    return Ok(Some(m));
                }
            }
            let left = deadline.saturating_duration_since(Instant::now());
            // One read even at the deadline, so bytes already here are seen.
            self.port
                .set_timeout(left)
                .map_err(|e| self.io_error(e.into()))?;
            let n = match self.port.read(&mut self.rx) {
                Ok(0) => {
                    return Err(SerialError::Disconnected {
                        path: self.path.clone(),
                        reason: "end of file".to_string(),
                    })
                }
                Ok(n) => n,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::TimedOut
                            | std::io::ErrorKind::WouldBlock
                            | std::io::ErrorKind::Interrupted
                    ) =>
                {
                    0
                }
                Err(e) => return Err(self.io_error(e)),
            };
            self.rx_at = 0;
            self.rx_len = n;
            if n == 0 && Instant::now() >= deadline {
                return Ok(None);
            }
        }
    }

    /// Frames decoded and thrown away, by cause.
    #[must_use]
    pub fn counts(&self) -> FrameCounts {
        self.decoder.counts()
    }
}
