//! The byte streams PX4 talks MAVLink over, each wait bounded by a
//! CLOCK_MONOTONIC deadline: a serial port or pseudo-terminal (HITL over
//! USB), a TCP connection (SITL's `simulator_mavlink`, which connects as a
//! client), and a UDP socket (either end may send first).
//!
//! A stream carries bytes; the frames in them are [`super::frame`]'s. On UDP
//! a datagram is read whole, and a socket bound to answer learns its peer
//! from the first datagram and keeps it: datagrams from anyone else are
//! dropped and counted.

use std::io::{Read as _, Write as _};
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::os::fd::AsRawFd as _;
use std::time::Duration;

use nix::poll::PollFlags;

use crate::clock::{monotonic_ns, until};
use crate::serial::{wait_fd, LinkError, Port};

/// Bytes out and in, every wait bounded.
pub trait ByteStream: Send {
    /// Writes all of `bytes`, giving up at `deadline_ns`.
    fn write_all(&mut self, bytes: &[u8], deadline_ns: u64) -> Result<(), LinkError>;
    /// What has arrived, into `buf`, waiting no later than `deadline_ns` for
    /// the first byte; 0 when nothing came.
    fn read_some(&mut self, buf: &mut [u8], deadline_ns: u64) -> Result<usize, LinkError>;
    /// Where the stream goes: a path or an address.
    fn describe(&self) -> &str;
    /// Datagrams dropped because they came from a stranger (UDP only).
    fn strangers(&self) -> u32 {
        0
    }
}

impl ByteStream for Port {
    fn write_all(&mut self, bytes: &[u8], deadline_ns: u64) -> Result<(), LinkError> {
        Port::write_all(self, bytes, deadline_ns)
    }
    fn read_some(&mut self, buf: &mut [u8], deadline_ns: u64) -> Result<usize, LinkError> {
        Port::read_some(self, buf, deadline_ns)
    }
    fn describe(&self) -> &str {
        self.path()
    }
}

fn io_error(name: &str, e: std::io::Error) -> LinkError {
    match e.kind() {
        std::io::ErrorKind::BrokenPipe
        | std::io::ErrorKind::ConnectionReset
        | std::io::ErrorKind::ConnectionAborted
        | std::io::ErrorKind::UnexpectedEof => LinkError::Disconnected {
            path: name.to_string(),
            reason: e.to_string(),
        },
        _ => LinkError::Io {
            path: name.to_string(),
            source: e,
        },
    }
}

fn open_error(name: &str, reason: impl std::fmt::Display) -> LinkError {
    LinkError::Open {
        path: name.to_string(),
        reason: reason.to_string(),
    }
}

fn would_block(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted
    )
}

/// Waits until `fd` is readable or `deadline_ns` passes; false once the
/// deadline has passed with nothing to read.
fn readable_by(fd: std::os::fd::RawFd, deadline_ns: u64) -> bool {
    wait_fd(fd, PollFlags::POLLIN, until(deadline_ns)) || monotonic_ns() < deadline_ns
}

/// One TCP connection, non-blocking underneath, Nagle off.
pub struct Tcp {
    stream: TcpStream,
    name: String,
}

impl Tcp {
    fn on(stream: TcpStream, name: String) -> Result<Self, LinkError> {
        stream
            .set_nodelay(true)
            .and_then(|()| stream.set_nonblocking(true))
            .map_err(|e| open_error(&name, e))?;
        Ok(Self { stream, name })
    }

    /// Listens on `addr` and takes the first connection that arrives by
    /// `deadline_ns` (octohil's side: PX4 SITL connects as a client).
    pub fn accept(addr: &str, deadline_ns: u64) -> Result<Self, LinkError> {
        let name = format!("tcp {addr}");
        let listener = TcpListener::bind(addr).map_err(|e| open_error(&name, e))?;
        listener
            .set_nonblocking(true)
            .map_err(|e| open_error(&name, e))?;
        loop {
            match listener.accept() {
                Ok((stream, peer)) => return Self::on(stream, format!("tcp {addr} from {peer}")),
                Err(e) if would_block(&e) => {}
                Err(e) => return Err(open_error(&name, e)),
            }
            let left = until(deadline_ns);
            if left.is_zero() {
                return Err(open_error(
                    &name,
                    "no peer connected before the start-up timeout",
                ));
            }
            wait_fd(
                listener.as_raw_fd(),
                PollFlags::POLLIN,
                left.min(Duration::from_millis(100)),
            );
        }
    }

    /// Connects to `addr`, retrying until `deadline_ns` (the board's side:
    /// how PX4 SITL reaches its simulator).
    pub fn connect(addr: &str, deadline_ns: u64) -> Result<Self, LinkError> {
        let name = format!("tcp {addr}");
        loop {
            match TcpStream::connect(addr) {
                Ok(stream) => return Self::on(stream, name),
                Err(e) if until(deadline_ns).is_zero() => return Err(open_error(&name, e)),
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        }
    }
}

impl ByteStream for Tcp {
    fn write_all(&mut self, bytes: &[u8], deadline_ns: u64) -> Result<(), LinkError> {
        let mut at = 0;
        while at < bytes.len() {
            match self.stream.write(&bytes[at..]) {
                Ok(0) => return Err(io_error(&self.name, std::io::ErrorKind::BrokenPipe.into())),
                Ok(k) => at += k,
                Err(e) if would_block(&e) => {
                    let left = until(deadline_ns);
                    if left.is_zero() {
                        return Err(LinkError::WriteTimeout {
                            path: self.name.clone(),
                        });
                    }
                    wait_fd(self.stream.as_raw_fd(), PollFlags::POLLOUT, left);
                }
                Err(e) => return Err(io_error(&self.name, e)),
            }
        }
        Ok(())
    }

    fn read_some(&mut self, buf: &mut [u8], deadline_ns: u64) -> Result<usize, LinkError> {
        loop {
            match self.stream.read(buf) {
                Ok(0) => {
                    return Err(io_error(
                        &self.name,
                        std::io::ErrorKind::UnexpectedEof.into(),
                    ))
                }
                Ok(n) => return Ok(n),
                Err(e) if would_block(&e) => {}
                Err(e) => return Err(io_error(&self.name, e)),
            }
            if !readable_by(self.stream.as_raw_fd(), deadline_ns) {
                return Ok(0);
            }
        }
    }

    fn describe(&self) -> &str {
        &self.name
    }
}

/// A UDP socket and its one peer.
pub struct Udp {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    name: String,
    strangers: u32,
}

impl Udp {
    /// Binds `addr` and answers whoever sends first (the peer is unknown,
    /// and writes are dropped, until then).
    pub fn answering(addr: &str) -> Result<Self, LinkError> {
        Self::bound(addr, None, format!("udp {addr} (answering)"))
    }

    /// Sends to `addr` from an ephemeral port, first.
    pub fn sending_to(addr: &str) -> Result<Self, LinkError> {
        let name = format!("udp {addr}");
        let peer = resolve(addr).map_err(|e| open_error(&name, e))?;
        let any = if peer.is_ipv4() {
            "0.0.0.0:0"
        } else {
            "[::]:0"
        };
        Self::bound(any, Some(peer), name)
    }

    fn bound(addr: &str, peer: Option<SocketAddr>, name: String) -> Result<Self, LinkError> {
        let socket = UdpSocket::bind(addr).map_err(|e| open_error(&name, e))?;
        socket
            .set_nonblocking(true)
            .map_err(|e| open_error(&name, e))?;
        Ok(Self {
            socket,
            peer,
            name,
            strangers: 0,
        })
    }

    /// The address this socket is bound to.
    pub fn local_addr(&self) -> Option<SocketAddr> {
        self.socket.local_addr().ok()
    }
}

/// The first address `addr` resolves to.
pub fn resolve(addr: &str) -> std::io::Result<SocketAddr> {
    use std::net::ToSocketAddrs as _;
    addr.to_socket_addrs()?
        .next()
        .ok_or_else(|| std::io::Error::other("the name resolves to no address"))
}

impl ByteStream for Udp {
    fn write_all(&mut self, bytes: &[u8], _deadline_ns: u64) -> Result<(), LinkError> {
        let Some(peer) = self.peer else {
            return Ok(());
        };
        match self.socket.send_to(bytes, peer) {
            Ok(_) => Ok(()),
            // A full socket buffer drops the datagram, as UDP may.
            Err(e) if would_block(&e) => Ok(()),
            // Nobody listening yet (ICMP port unreachable): not fatal on UDP.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(io_error(&self.name, e)),
        }
    }

    fn read_some(&mut self, buf: &mut [u8], deadline_ns: u64) -> Result<usize, LinkError> {
        loop {
            match self.socket.recv_from(buf) {
                Ok((n, from)) => match self.peer {
                    None => {
                        self.peer = Some(from);
                        return Ok(n);
                    }
                    Some(p) if p == from => return Ok(n),
                    Some(_) => self.strangers = self.strangers.saturating_add(1),
                },
                Err(e) if would_block(&e) || e.kind() == std::io::ErrorKind::ConnectionRefused => {}
                Err(e) => return Err(io_error(&self.name, e)),
            }
            if !readable_by(self.socket.as_raw_fd(), deadline_ns) {
                return Ok(0);
            }
        }
    }

    fn describe(&self) -> &str {
        &self.name
    }

    fn strangers(&self) -> u32 {
        self.strangers
    }
}
