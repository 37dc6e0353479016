//! octolink over SocketCAN (`socketcan` crate): classic CAN 2.0B or CAN FD
//! frames on a Linux CAN interface (`can0`, `vcan0`), every wait bounded.
//!
//! Owns one socket and the reassembly of what it receives. A kernel without
//! CAN support refuses to open the socket; that is reported as a setup
//! error naming the interface, never a hang.

use std::time::Duration;

use socketcan::{
    CanAnyFrame, CanDataFrame, CanFdFrame, CanFdSocket, EmbeddedFrame as _, ExtendedId, Frame as _,
    Socket as _,
};

use crate::link::can::{split_message, CanId, CanKind, Reassembler};
use crate::link::serial::FrameCounts;
use crate::link::Message;
use crate::serial::{nodes, wait_fd, End, LinkError, MessageLink};

/// octolink on a SocketCAN interface.
pub struct CanLink {
    socket: CanFdSocket,
    iface: String,
    kind: CanKind,
    end: End,
    transfers: [Reassembler; 9],
    counts: FrameCounts,
    damage_next: bool,
}

impl CanLink {
    /// Opens `iface` (classic frames, or FD frames with `fd`).
    pub fn open(iface: &str, fd: bool, end: End) -> Result<Self, LinkError> {
        let fail = |e: std::io::Error| LinkError::Open {
            path: format!("CAN interface {iface}"),
            reason: e.to_string(),
        };
        let socket = CanFdSocket::open(iface).map_err(fail)?;
        socket.set_nonblocking(true).map_err(fail)?;
        Ok(Self {
            socket,
            iface: iface.to_string(),
            kind: if fd { CanKind::Fd } else { CanKind::Classic },
            end,
            transfers: core::array::from_fn(|_| Reassembler::new()),
            counts: FrameCounts::default(),
            damage_next: false,
        })
    }

    fn io_error(&self, e: std::io::Error) -> LinkError {
        LinkError::Io {
            path: format!("CAN interface {}", self.iface),
            source: e,
        }
    }

    /// Waits until the socket is ready for `events` or `timeout` passes.
    fn ready(&self, events: nix::poll::PollFlags, timeout: Duration) -> bool {
        use std::os::fd::AsRawFd as _;
        wait_fd(self.socket.as_raw_fd(), events, timeout)
    }
}

impl MessageLink for CanLink {
    fn send(&mut self, message: &Message, deadline_ns: u64) -> Result<usize, LinkError> {
        let mut frames = [(0u32, [0u8; 64], 0usize); 32];
        let mut n = 0;
        let (source, destination) = nodes(self.end);
        split_message(message, self.kind, source, destination, |id, data| {
            if n < frames.len() {
                frames[n].0 = id;
                frames[n].1[..data.len()].copy_from_slice(data);
                frames[n].2 = data.len();
                n += 1;
            }
        })
        .map_err(|e| self.io_error(std::io::Error::other(format!("encoding: {e:?}"))))?;
        if std::mem::take(&mut self.damage_next) && n > 0 {
            let len = frames[0].2;
            crate::link::can::damage_first_frame(&mut frames[0].1[..len]);
        }
        let mut bytes = 0;
        for (id, data, len) in &frames[..n] {
            let id =
                ExtendedId::new(*id).ok_or_else(|| self.io_error(std::io::Error::other("id")))?;
            loop {
                let sent = match self.kind {
                    CanKind::Classic => {
                        CanDataFrame::new(id, &data[..*len]).map(|f| self.socket.write_frame(&f))
                    }
                    CanKind::Fd => {
                        CanFdFrame::new(id, &data[..*len]).map(|f| self.socket.write_frame(&f))
                    }
                }
                .ok_or_else(|| self.io_error(std::io::Error::other("frame length")))?;
                match sent {
                    Ok(()) => break,
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                        let left = crate::clock::until(deadline_ns);
                        if left.is_zero() || !self.ready(nix::poll::PollFlags::POLLOUT, left) {
                            return Err(LinkError::WriteTimeout {
                                path: format!("CAN interface {}", self.iface),
                            });
                        }
                    }
                    Err(e) => return Err(self.io_error(e)),
                }
            }
            bytes += len;
        }
        Ok(bytes)
    }

    fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<Message>, LinkError> {
        let (me, _) = nodes(self.end);
        loop {
            let frame = match self.socket.read_frame() {
                Ok(f) => f,
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    let left = crate::clock::until(deadline_ns);
                    if (left.is_zero() || !self.ready(nix::poll::PollFlags::POLLIN, left))
                        && crate::clock::monotonic_ns() >= deadline_ns
                    {
                        return Ok(None);
                    }
                    continue;
                }
                Err(e) => return Err(self.io_error(e)),
            };
            let (raw_id, extended, data): (u32, bool, &[u8]) = match &frame {
                CanAnyFrame::Normal(f) => (f.raw_id(), f.is_extended(), f.data()),
                CanAnyFrame::Fd(f) => (f.raw_id(), f.is_extended(), f.data()),
                CanAnyFrame::Remote(_) | CanAnyFrame::Error(_) => continue,
            };
            if !extended {
                continue;
            }
            let id = CanId::unpack(raw_id);
            if id.destination != me {
                continue;
            }
            let Some(r) = self.transfers.get_mut(usize::from(id.kind)) else {
                self.counts.malformed += 1;
                continue;
            };
            match r.push(data) {
                None => {}
                Some(Ok(m)) => {
                    self.counts.ok += 1;
                    return Ok(Some(m));
                }
                Some(Err(e)) => self.counts.reject_transfer(e),
            }
        }
    }

    fn path(&self) -> &str {
        &self.iface
    }

    fn counts(&self) -> FrameCounts {
        self.counts
    }

    fn set_pace(&mut self, _baud: Option<u32>) {
        // A CAN interface runs at its own bit rate.
    }

    fn damage_next(&mut self) {
        self.damage_next = true;
    }
}
