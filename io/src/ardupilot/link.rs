//! The two ends of an ArduPilot JSON link over UDP.
//!
//! [`ArdupilotLink`] is the physics engine's: it binds the port SITL sends
//! to, takes each valid servo packet, remembers who sent it (SITL sends from
//! an ephemeral port, and a restarted SITL from a new one) and sends the
//! reply there. A datagram that is not a servo packet is counted and
//! skipped, never delivered; a reply the socket cannot take at once is
//! dropped and counted, as UDP may, never waited for.
//!
//! [`ArdupilotClient`] is ArduPilot's, for the project's stand-in and tests:
//! it sends servo packets from an ephemeral port and reads the replies.
//!
//! Both sockets are non-blocking, every wait bounded by a CLOCK_MONOTONIC
//! deadline ([`crate::clock`]); receiving and replying do not allocate, only
//! the errors do. What a packet's `frame_count` means for the physics is
//! not this module's to decide.

use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd as _;

use nix::poll::PollFlags;

use super::packet::{PacketError, ServoPacket, LEN_32};
use super::reply::{PhysicsState, ReplyError};
use super::spec::ArdupilotSpec;
use crate::clock::{monotonic_ns, until};
use crate::mavlink::stream::resolve;
use crate::serial::wait_fd;

/// The engine's receive buffer: longer than any servo packet, so a longer
/// datagram, cut to this length by the kernel, is still seen as too long.
const PACKET_BUFFER: usize = 2 * LEN_32;

/// The client's receive buffer: the largest datagram SIM_JSON's strict
/// parser takes (`MAX_PACKET_LEN + 64`).
const REPLY_BUFFER: usize = 4096 + 64;

/// What goes wrong on an ArduPilot link.
#[derive(Debug, thiserror::Error)]
pub enum ArdupilotError {
    /// The socket could not be opened.
    #[error("ArduPilot link {addr}: cannot open: {source}")]
    Open {
        /// The address to bind or to send to.
        addr: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The socket failed.
    #[error("ArduPilot link {addr}: {source}")]
    Io {
        /// The socket's address.
        addr: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A reply that is not the engine's JSON line (the client only).
    #[error("ArduPilot link: a bad reply: {0}")]
    Reply(#[from] ReplyError),
}

/// A failure worth retrying or ignoring on UDP: nothing there yet, an
/// interrupted call, or an ICMP port-unreachable from an earlier send.
fn transient(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock
            | std::io::ErrorKind::Interrupted
            | std::io::ErrorKind::ConnectionRefused
    )
}

/// Waits until `socket` is readable or `deadline_ns` passes; false once the
/// deadline has passed with nothing to read.
fn readable_by(socket: &UdpSocket, deadline_ns: u64) -> bool {
    wait_fd(socket.as_raw_fd(), PollFlags::POLLIN, until(deadline_ns))
        || monotonic_ns() < deadline_ns
}

/// The next datagram into `buf` and its sender, waiting no later than
/// `deadline_ns`; `None` at the deadline. `name` names the socket in an
/// error.
fn next_datagram(
    socket: &UdpSocket,
    buf: &mut [u8],
    deadline_ns: u64,
    name: &str,
) -> Result<Option<(usize, SocketAddr)>, ArdupilotError> {
    loop {
        match socket.recv_from(buf) {
            Ok(got) => return Ok(Some(got)),
            Err(e) if transient(&e) => {}
            Err(source) => {
                return Err(ArdupilotError::Io {
                    addr: name.to_string(),
                    source,
                })
            }
        }
        if !readable_by(socket, deadline_ns) {
            return Ok(None);
        }
    }
}

fn nonblocking(socket: UdpSocket, addr: &str) -> Result<UdpSocket, ArdupilotError> {
    socket
        .set_nonblocking(true)
        .map(|()| socket)
        .map_err(|source| ArdupilotError::Open {
            addr: addr.to_string(),
            source,
        })
}

/// The physics engine's end.
pub struct ArdupilotLink {
    socket: UdpSocket,
    name: String,
    peer: Option<SocketAddr>,
    garbled: u32,
    last_garble: Option<PacketError>,
    dropped_sends: u32,
    buf: [u8; PACKET_BUFFER],
}

impl ArdupilotLink {
    /// Binds the spec's address.
    pub fn bind(spec: &ArdupilotSpec) -> Result<Self, ArdupilotError> {
        let open = |source| ArdupilotError::Open {
            addr: spec.addr.clone(),
            source,
        };
        let socket = nonblocking(UdpSocket::bind(&spec.addr).map_err(open)?, &spec.addr)?;
        let bound = socket
            .local_addr()
            .map_or_else(|_| spec.addr.clone(), |a| a.to_string());
        Ok(Self {
            socket,
            name: format!("udp {bound} (ArduPilot JSON)"),
            peer: None,
            garbled: 0,
            last_garble: None,
            dropped_sends: 0,
            buf: [0; PACKET_BUFFER],
        })
    }

    /// The address the socket is bound to.
    #[must_use]
    pub fn local_addr(&self) -> Option<SocketAddr> {
        self.socket.local_addr().ok()
    }

    /// The next valid servo packet, waiting no later than `deadline_ns`
    /// (0: whatever has arrived, without waiting); `None` at the deadline.
    /// Its sender becomes the peer replies go to. Datagrams that are not
    /// servo packets are counted in [`Self::garbled`] and skipped.
    pub fn receive_until(
        &mut self,
        deadline_ns: u64,
    ) -> Result<Option<ServoPacket>, ArdupilotError> {
        while let Some((n, from)) =
            next_datagram(&self.socket, &mut self.buf, deadline_ns, &self.name)?
        {
            match ServoPacket::decode(&self.buf[..n.min(PACKET_BUFFER)]) {
                Ok(packet) => {
                    self.peer = Some(from);
                    return Ok(Some(packet));
                }
                Err(e) => {
                    self.garbled = self.garbled.saturating_add(1);
                    self.last_garble = Some(e);
                }
            }
        }
        Ok(None)
    }

    /// Sends `bytes`, one datagram, to the sender of the newest valid
    /// packet: true when sent; false when nobody has sent yet, or when the
    /// socket could not take it at once (dropped, and counted in
    /// [`Self::dropped_sends`]).
    pub fn reply(&mut self, bytes: &[u8]) -> Result<bool, ArdupilotError> {
        let Some(peer) = self.peer else {
            return Ok(false);
        };
        loop {
            match self.socket.send_to(bytes, peer) {
                Ok(_) => return Ok(true),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) if transient(&e) => {
                    self.dropped_sends = self.dropped_sends.saturating_add(1);
                    return Ok(false);
                }
                Err(source) => {
                    return Err(ArdupilotError::Io {
                        addr: self.name.clone(),
                        source,
                    })
                }
            }
        }
    }

    /// Who replies go to: the sender of the newest valid packet.
    #[must_use]
    pub fn peer(&self) -> Option<SocketAddr> {
        self.peer
    }

    /// Datagrams that were not servo packets.
    #[must_use]
    pub fn garbled(&self) -> u32 {
        self.garbled
    }

    /// Why the newest garbled datagram was not a servo packet.
    #[must_use]
    pub fn last_garble(&self) -> Option<PacketError> {
        self.last_garble
    }

    /// Replies dropped because the socket could not take them.
    #[must_use]
    pub fn dropped_sends(&self) -> u32 {
        self.dropped_sends
    }

    /// `udp ADDR (ArduPilot JSON)`, with the address bound.
    #[must_use]
    pub fn describe(&self) -> String {
        self.name.clone()
    }
}

/// ArduPilot's end: servo packets out from an ephemeral port, replies in
/// from the engine only (the socket is connected to it).
pub struct ArdupilotClient {
    socket: UdpSocket,
    name: String,
    dropped_sends: u32,
    buf: [u8; REPLY_BUFFER],
}

impl ArdupilotClient {
    /// A socket on an ephemeral port, sending to `engine` (`HOST:PORT`).
    pub fn connect(engine: &str) -> Result<Self, ArdupilotError> {
        let open = |source| ArdupilotError::Open {
            addr: engine.to_string(),
            source,
        };
        let to = resolve(engine).map_err(open)?;
        let any = if to.is_ipv4() { "0.0.0.0:0" } else { "[::]:0" };
        let socket = UdpSocket::bind(any).map_err(open)?;
        socket.connect(to).map_err(open)?;
        Ok(Self {
            socket: nonblocking(socket, engine)?,
            name: format!("udp {to} (ArduPilot SITL's end)"),
            dropped_sends: 0,
            buf: [0; REPLY_BUFFER],
        })
    }

    /// Sends one servo packet (dropped and counted if the socket cannot
    /// take it at once, or if nobody listens there yet).
    pub fn send(&mut self, packet: &ServoPacket) -> Result<(), ArdupilotError> {
        let mut out = [0u8; LEN_32];
        let n = packet.encode(&mut out);
        self.send_bytes(&out[..n])
    }

    /// Sends any datagram, for tests of what the engine refuses.
    pub fn send_bytes(&mut self, bytes: &[u8]) -> Result<(), ArdupilotError> {
        loop {
            match self.socket.send(bytes) {
                Ok(_) => return Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) if transient(&e) => {
                    self.dropped_sends = self.dropped_sends.saturating_add(1);
                    return Ok(());
                }
                Err(source) => {
                    return Err(ArdupilotError::Io {
                        addr: self.name.clone(),
                        source,
                    })
                }
            }
        }
    }

    /// The next reply, read with [`PhysicsState::decode`], waiting no later
    /// than `deadline_ns`; `None` at the deadline; a reply that does not
    /// decode is an [`ArdupilotError::Reply`].
    pub fn receive_until(
        &mut self,
        deadline_ns: u64,
    ) -> Result<Option<PhysicsState>, ArdupilotError> {
        // The socket is connected to the engine: only it is heard.
        match next_datagram(&self.socket, &mut self.buf, deadline_ns, &self.name)? {
            Some((n, _)) => PhysicsState::decode(&self.buf[..n.min(REPLY_BUFFER)])
                .map(Some)
                .map_err(ArdupilotError::Reply),
            None => Ok(None),
        }
    }

    /// The ephemeral address packets go out from.
    #[must_use]
    pub fn local_addr(&self) -> Option<SocketAddr> {
        self.socket.local_addr().ok()
    }

    /// Packets dropped because the socket could not take them.
    #[must_use]
    pub fn dropped_sends(&self) -> u32 {
        self.dropped_sends
    }

    /// `udp ENGINE (ArduPilot SITL's end)`.
    #[must_use]
    pub fn describe(&self) -> String {
        self.name.clone()
    }
}
