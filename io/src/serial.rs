//! octolink over a serial port or a pseudo-terminal (`serialport` crate,
//! without its libudev default): frames out, frames in, every wait bounded.
//!
//! - [`Port`]: the bytes of one port end, with deadlines on every read and
//!   write, and optional pacing to the line's nominal byte rate;
//! - [`SerialLink`]: octolink's serial framing over a port;
//! - [`SlcanLink`]: octolink's CAN mapping as SLCAN lines over a port;
//! - [`MessageLink`]: what both offer the executive and the board emulator;
//! - [`greet`]: a host's handshake ([`HostSession`]) run on any of them.
//!
//! It sends and receives [`Message`]s; what they mean (whose state, which
//! cycle, what to do when one is missing) is the caller's.

use std::io::{Read as _, Write as _};
use std::time::{Duration, Instant};

use serialport::{SerialPort as _, TTYPort};

use crate::clock::Clock;
use crate::link::can::{split_message, CanId, CanKind, Reassembler};
use crate::link::host::{Greeting, HelloError, HostSession, Next};
use crate::link::serial::{encode_frame, FrameCounts, FrameDecoder, MAX_ENCODED_FRAME};
use crate::link::slcan::{self, Line, LineDecoder, LineError};
use crate::link::Message;

/// The default baud rate of a serial link.
pub const DEFAULT_BAUD: u32 = 921_600;

pub use crate::link_error::LinkError;

/// The bytes of one end of a serial line.
pub struct Port {
    port: TTYPort,
    /// The other end of a pseudo-terminal this port created, kept open so
    /// the line stays up while no peer has the path open.
    _pty_peer: Option<TTYPort>,
    path: String,
    /// Bytes read but not yet taken.
    rx: [u8; 256],
    rx_at: usize,
    rx_len: usize,
    /// Hold writes to this byte rate (10 bits a byte), as a real UART would.
    pace_bytes_per_s: Option<f64>,
    paced_until: Option<Instant>,
}

fn is_hangup(e: &std::io::Error) -> bool {
    // EIO: a pseudo-terminal whose other end closed; EBADF / ENXIO /
    // ENODEV: a device that went away.
    matches!(e.raw_os_error(), Some(5 | 6 | 9 | 19))
        || e.kind() == std::io::ErrorKind::BrokenPipe
        || e.kind() == std::io::ErrorKind::UnexpectedEof
}

impl Port {
    /// Opens a serial device (or the path of a pseudo-terminal) at `baud`.
    pub fn open(path: &str, baud: u32) -> Result<Self, LinkError> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(10))
            .open_native()
            .map_err(|e| LinkError::Open {
                path: path.to_string(),
                reason: e.to_string(),
            })?;
        Ok(Self::with_port(port, None, path.to_string()))
    }

    /// Creates a new pseudo-terminal and takes its controlling end; a peer
    /// opens [`Port::path`] as if it were a serial device.
    pub fn open_pty() -> Result<Self, LinkError> {
        let fail = |e: serialport::Error| LinkError::Open {
            path: "a new pseudo-terminal".to_string(),
            reason: e.to_string(),
        };
        let (master, slave) = TTYPort::pair().map_err(fail)?;
        let path = slave.name().ok_or_else(|| LinkError::Open {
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

    fn io_error(&self, e: std::io::Error) -> LinkError {
        if is_hangup(&e) {
            LinkError::Disconnected {
                path: self.path.clone(),
                reason: e.to_string(),
            }
        } else {
            LinkError::Io {
                path: self.path.clone(),
                source: e,
            }
        }
    }

    /// Writes all of `bytes`, giving up at `deadline_ns` (CLOCK_MONOTONIC).
    pub fn write_all(&mut self, bytes: &[u8], deadline_ns: u64) -> Result<(), LinkError> {
        // Paced: the bytes take the line for their length at the byte rate,
        // as a real UART's would, and reach the peer when the last one
        // does: so the write waits out their time on the line first.
        if let Some(rate) = self.pace_bytes_per_s {
            let now = Instant::now();
            let start = self.paced_until.map_or(now, |t| t.max(now));
            let end = start + Duration::from_secs_f64(bytes.len() as f64 / rate);
            self.paced_until = Some(end);
            std::thread::sleep(end - now);
        }
        let mut at = 0;
        while at < bytes.len() {
            let left = crate::clock::until(deadline_ns);
            if left.is_zero() {
                return Err(LinkError::WriteTimeout {
                    path: self.path.clone(),
                });
            }
            self.port
                .set_timeout(left)
                .map_err(|e| self.io_error(e.into()))?;
            match self.port.write(&bytes[at..]) {
                Ok(0) => {
                    return Err(LinkError::Disconnected {
                        path: self.path.clone(),
                        reason: "write returned 0".to_string(),
                    })
                }
                Ok(k) => at += k,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::TimedOut | std::io::ErrorKind::Interrupted
                    ) => {}
                Err(e) => return Err(self.io_error(e)),
            }
        }
        Ok(())
    }

    /// True when the port has bytes to read (or a hang-up to report) within
    /// `timeout`.
    fn readable_within(&self, timeout: Duration) -> bool {
        use std::os::fd::AsRawFd as _;
        wait_fd(self.port.as_raw_fd(), nix::poll::PollFlags::POLLIN, timeout)
    }

    /// Whatever bytes are there, into `buf`: those already read first, else
    /// one read once the port is readable; 0 when nothing came by
    /// `deadline_ns` (CLOCK_MONOTONIC).
    pub fn read_some(&mut self, buf: &mut [u8], deadline_ns: u64) -> Result<usize, LinkError> {
        let mut n = 0;
        while n < buf.len() {
            let waited = if n == 0 { deadline_ns } else { 0 };
            match self.next_byte(waited)? {
                Some(b) => {
                    buf[n] = b;
                    n += 1;
                }
                None => break,
            }
            if self.rx_at == self.rx_len {
                break;
            }
        }
        Ok(n)
    }

    /// The next byte, waiting no later than `deadline_ns` (CLOCK_MONOTONIC).
    pub fn next_byte(&mut self, deadline_ns: u64) -> Result<Option<u8>, LinkError> {
        loop {
            if self.rx_at < self.rx_len {
                self.rx_at += 1;
                return Ok(Some(self.rx[self.rx_at - 1]));
            }
            let left = crate::clock::until(deadline_ns);
            // Wait here, not in the port's read: its timeout is an error
            // that allocates, and this runs every cycle on a cycle thread.
            // One poll even at the deadline, so bytes already here are seen.
            if !self.readable_within(left) {
                if crate::clock::monotonic_ns() >= deadline_ns {
                    return Ok(None);
                }
                continue;
            }
            self.port
                .set_timeout(Duration::ZERO)
                .map_err(|e| self.io_error(e.into()))?;
            let n = match self.port.read(&mut self.rx) {
                Ok(0) => {
                    return Err(LinkError::Disconnected {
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
            if n == 0 && crate::clock::monotonic_ns() >= deadline_ns {
                return Ok(None);
            }
        }
    }
}

/// True when descriptor `fd` is ready for `events` (or has a hang-up to
/// report) within `timeout`. The caller keeps `fd` open for the call.
pub(crate) fn wait_fd(
    fd: std::os::fd::RawFd,
    events: nix::poll::PollFlags,
    timeout: Duration,
) -> bool {
    use nix::poll::{ppoll, PollFd};
    use nix::sys::time::TimeSpec;
    // SAFETY: the caller owns `fd` and keeps it open for this call; it is
    // only polled here, never closed.
    #[allow(unsafe_code)]
    let fd = unsafe { std::os::fd::BorrowedFd::borrow_raw(fd) };
    let mut fds = [PollFd::new(fd, events)];
    matches!(ppoll(&mut fds, Some(TimeSpec::from_duration(timeout)), None), Ok(n) if n > 0)
}

/// What a link end offers: messages out and in, every wait bounded.
pub trait MessageLink: Send {
    /// Sends one message, giving up at `deadline_ns` (CLOCK_MONOTONIC); returns the bytes it put
    /// on the line.
    fn send(&mut self, message: &Message, deadline_ns: u64) -> Result<usize, LinkError>;
    /// The next message, waiting no later than `deadline_ns`; what is damaged
    /// or out of order is counted and skipped.
    fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<Message>, LinkError>;
    /// The path a peer opens.
    fn path(&self) -> &str;
    /// What was received and thrown away, by cause.
    fn counts(&self) -> FrameCounts;
    /// Holds writes to the nominal byte rate of `baud`.
    fn set_pace(&mut self, baud: Option<u32>);
    /// Sends the next message with its integrity check broken (a CRC bit
    /// flipped on serial, the first CAN frame's toggle bit cleared on
    /// SLCAN and SocketCAN): for testing that a peer refuses it.
    fn damage_next(&mut self);
}

/// Runs the host's handshake `session` on `link` to its end, for every
/// host alike: sends what the session says (each send given
/// `send_within_ns`), waits as long as it says, and hands it each message
/// with the time `clock` reads when it came. A `BYE` the session owes the
/// board goes out best effort. Every decision is the session's; this is
/// only its link and its clock.
pub fn greet(
    link: &mut dyn MessageLink,
    clock: &impl Clock,
    session: &mut HostSession,
    send_within_ns: u64,
) -> Result<Result<Greeting, HelloError>, LinkError> {
    loop {
        match session.poll(clock.now_ns()) {
            Next::Send(m) => {
                link.send(&m, clock.now_ns().saturating_add(send_within_ns))?;
            }
            Next::Wait { until_ns } => {
                if let Some(m) = link.receive_until(until_ns)? {
                    session.receive(&m, clock.now_ns());
                }
            }
            Next::Ready(greeting) => return Ok(Ok(greeting)),
            Next::Failed { error, bye } => {
                if let Some(bye) = bye {
                    let _ = link.send(&bye, clock.now_ns().saturating_add(send_within_ns));
                }
                return Ok(Err(error));
            }
        }
    }
}

/// octolink's serial framing over a port.
pub struct SerialLink {
    port: Port,
    decoder: FrameDecoder,
    damage_next: bool,
}

impl SerialLink {
    /// Opens a serial device (or a pseudo-terminal's path) at `baud`.
    pub fn open(path: &str, baud: u32) -> Result<Self, LinkError> {
        Ok(Self::on(Port::open(path, baud)?))
    }

    /// Creates a new pseudo-terminal; a peer opens [`MessageLink::path`].
    pub fn open_pty() -> Result<Self, LinkError> {
        Ok(Self::on(Port::open_pty()?))
    }

    /// The framing over `port`.
    #[must_use]
    pub fn on(port: Port) -> Self {
        Self {
            port,
            decoder: FrameDecoder::new(),
            damage_next: false,
        }
    }
}

impl MessageLink for SerialLink {
    fn send(&mut self, message: &Message, deadline_ns: u64) -> Result<usize, LinkError> {
        let mut frame = [0u8; MAX_ENCODED_FRAME];
        let encode = if std::mem::take(&mut self.damage_next) {
            crate::link::serial::encode_damaged_frame
        } else {
            encode_frame
        };
        let n = encode(message, &mut frame).map_err(|e| LinkError::Io {
            path: self.port.path.clone(),
            source: std::io::Error::other(format!("encoding: {e:?}")),
        })?;
        self.port.write_all(&frame[..n], deadline_ns)?;
        Ok(n)
    }

    fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<Message>, LinkError> {
        while let Some(b) = self.port.next_byte(deadline_ns)? {
            if let Some(Ok(m)) = self.decoder.push(b) {
                return Ok(Some(m));
            }
        }
        Ok(None)
    }

    fn path(&self) -> &str {
        self.port.path()
    }

    fn counts(&self) -> FrameCounts {
        self.decoder.counts()
    }

    fn set_pace(&mut self, baud: Option<u32>) {
        self.port.set_pace(baud);
    }

    fn damage_next(&mut self) {
        self.damage_next = true;
    }
}

/// Which end of a link this is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The host (`octohil run`, CAN node 1). On SLCAN it talks to an
    /// adapter, and opens the CAN channel.
    Host,
    /// A board or its emulator (CAN node 16). On SLCAN it stands behind an
    /// adapter, and answers the adapter's commands as the adapter would.
    Board,
}

/// The (own, peer) CAN node ids of an end.
pub(crate) fn nodes(end: End) -> (u8, u8) {
    match end {
        End::Host => (crate::link::can::HOST_NODE, crate::link::can::BOARD_NODE),
        End::Board => (crate::link::can::BOARD_NODE, crate::link::can::HOST_NODE),
    }
}

/// octolink's CAN mapping (classic frames) as SLCAN lines over a port.
pub struct SlcanLink {
    port: Port,
    end: End,
    lines: LineDecoder,
    /// One reassembler per message kind (kinds 1-8), as transfers of
    /// different kinds may interleave on a bus.
    transfers: [Reassembler; 9],
    counts: FrameCounts,
    damage_next: bool,
}

/// How long a board's SLCAN end has to answer an adapter command.
const ADAPTER_ANSWER: Duration = Duration::from_millis(100);

impl SlcanLink {
    /// An SLCAN link over `port`. The host end sets the adapter's CAN bit
    /// rate and opens its channel (`C`, `S<n>`, `O`), and fails with a
    /// clear error if the adapter refuses.
    pub fn on(port: Port, end: End, bitrate: u32) -> Result<Self, LinkError> {
        let mut link = Self {
            port,
            end,
            lines: LineDecoder::new(),
            transfers: core::array::from_fn(|_| Reassembler::new()),
            counts: FrameCounts::default(),
            damage_next: false,
        };
        if end == End::Host {
            let speed = slcan::bitrate_command(bitrate).ok_or_else(|| LinkError::Open {
                path: link.port.path.clone(),
                reason: format!("SLCAN has no CAN bit rate {bitrate}"),
            })?;
            let deadline_ns = crate::clock::after(Duration::from_millis(500));
            for command in [slcan::CLOSE, &speed[..], slcan::OPEN] {
                link.port.write_all(command, deadline_ns)?;
            }
            // An adapter answers each command with \r, or BEL to refuse.
            let settle = crate::clock::after(Duration::from_millis(100));
            while let Some(b) = link.port.next_byte(settle)? {
                if let Some(Ok(Line::Nack)) = link.lines.push(b) {
                    return Err(LinkError::Open {
                        path: link.port.path.clone(),
                        reason: "the SLCAN adapter refused a command (C, S, O)".to_string(),
                    });
                }
            }
        }
        Ok(link)
    }
}

impl MessageLink for SlcanLink {
    fn send(&mut self, message: &Message, deadline_ns: u64) -> Result<usize, LinkError> {
        // Every frame's line, written in one go.
        let mut text = [0u8; 32 * slcan::MAX_LINE];
        let mut len = 0;
        let (source, destination) = nodes(self.end);
        let mut overflow = false;
        let mut damage = std::mem::take(&mut self.damage_next);
        split_message(
            message,
            CanKind::Classic,
            source,
            destination,
            |id, data| {
                let mut frame = [0u8; 8];
                frame[..data.len()].copy_from_slice(data);
                if std::mem::take(&mut damage) {
                    crate::link::can::damage_first_frame(&mut frame[..data.len()]);
                }
                match slcan::encode_frame(id, &frame[..data.len()], &mut text[len..]) {
                    Some(n) => len += n,
                    None => overflow = true,
                }
            },
        )
        .map_err(|e| LinkError::Io {
            path: self.port.path.clone(),
            source: std::io::Error::other(format!("encoding: {e:?}")),
        })?;
        if overflow {
            return Err(LinkError::Io {
                path: self.port.path.clone(),
                source: std::io::Error::other("a message longer than 32 CAN frames"),
            });
        }
        self.port.write_all(&text[..len], deadline_ns)?;
        Ok(len)
    }

    fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<Message>, LinkError> {
        let (me, _) = nodes(self.end);
        while let Some(b) = self.port.next_byte(deadline_ns)? {
            let Some(line) = self.lines.push(b) else {
                continue;
            };
            match line {
                Ok(Line::Frame {
                    id,
                    extended: true,
                    len,
                    data,
                }) => {
                    let cid = CanId::unpack(id);
                    if cid.destination != me {
                        continue;
                    }
                    let Some(r) = self.transfers.get_mut(usize::from(cid.kind)) else {
                        self.counts.malformed += 1;
                        continue;
                    };
                    match r.push(&data[..usize::from(len)]) {
                        None => {}
                        Some(Ok(m)) => {
                            self.counts.ok += 1;
                            return Ok(Some(m));
                        }
                        Some(Err(e)) => self.counts.reject_transfer(e),
                    }
                }
                Ok(Line::Other) if self.end == End::Board => {
                    // The host's adapter commands (S, O, C, ...): answer as
                    // an adapter would, by a deadline of the answer's own:
                    // the read's may have passed already on a loaded host,
                    // which is no reason to fail the read. An answer the
                    // line will not take in time is dropped, as an
                    // adapter's would be (the host reads them only while it
                    // opens, and opens without them).
                    let answer_by = crate::clock::after(ADAPTER_ANSWER);
                    match self.port.write_all(b"\r", answer_by) {
                        Ok(()) | Err(LinkError::WriteTimeout { .. }) => {}
                        Err(e) => return Err(e),
                    }
                }
                Ok(_) => {}
                Err(LineError::TooLong) => self.counts.oversize += 1,
                Err(LineError::Malformed) => self.counts.framing += 1,
            }
        }
        Ok(None)
    }

    fn path(&self) -> &str {
        self.port.path()
    }

    fn counts(&self) -> FrameCounts {
        self.counts
    }

    fn set_pace(&mut self, baud: Option<u32>) {
        self.port.set_pace(baud);
    }

    fn damage_next(&mut self) {
        self.damage_next = true;
    }
}
