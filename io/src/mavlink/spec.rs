//! How a MAVLink link is named and opened:
//!
//! - `mavlink+serial:PATH[@BAUD]`: a serial port or pseudo-terminal (HITL
//!   over USB; 921600 baud by default). On the board's side a PATH of
//!   `pty` makes a new pseudo-terminal.
//! - `mavlink+tcp:[HOST[:PORT]]`: octohil listens (PX4 SITL connects as a
//!   client); the stand-in connects. 127.0.0.1:4560 by default, PX4's port
//!   for instance 0.
//! - `mavlink+udp:HOST:PORT`: with an unspecified HOST (`0.0.0.0`, `::`)
//!   this end binds PORT and answers whoever sends first; with any other
//!   HOST it sends first, to HOST:PORT, from an ephemeral port. Those are
//!   the two ways PX4 uses UDP.

use std::fmt;
use std::str::FromStr;

use super::link::MavLink;
use super::stream::{resolve, Tcp, Udp};
use crate::serial::{End, LinkError, Port, DEFAULT_BAUD};

/// PX4 SITL's simulator port for instance 0.
pub const DEFAULT_TCP_PORT: u16 = 4560;
/// PX4's system id, and the component id of an autopilot.
pub const AUTOPILOT_IDS: (u8, u8) = (1, 1);
/// The ids octohil sends as: a simulator is a separate system to PX4.
pub const SIMULATOR_IDS: (u8, u8) = (1, 51);

/// A MAVLink link, as named.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MavlinkSpec {
    /// A serial port.
    Serial {
        /// The device, or `pty`.
        path: String,
        /// Baud rate.
        baud: u32,
    },
    /// TCP: octohil listens, the board connects.
    Tcp {
        /// `HOST:PORT`.
        addr: String,
    },
    /// UDP, in either direction.
    Udp {
        /// `HOST:PORT`.
        addr: String,
    },
}

/// A name that is not a MAVLink link.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct BadMavlinkSpec(String);

impl FromStr for MavlinkSpec {
    type Err = BadMavlinkSpec;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = |why: &str| BadMavlinkSpec(format!("link `{s}`: {why}"));
        let (kind, rest) = s
            .strip_prefix("mavlink+")
            .map(|r| r.split_once(':').unwrap_or((r, "")))
            .ok_or_else(|| bad("a MAVLink link starts with `mavlink+`"))?;
        match kind {
            "serial" => {
                let (path, baud) = match rest.rsplit_once('@') {
                    Some((p, b)) => (
                        p,
                        b.parse()
                            .map_err(|_| bad("the baud rate is not a number"))?,
                    ),
                    None => (rest, DEFAULT_BAUD),
                };
                if path.is_empty() {
                    return Err(bad("expected mavlink+serial:PATH[@BAUD]"));
                }
                Ok(Self::Serial {
                    path: path.to_string(),
                    baud,
                })
            }
            "tcp" => {
                let addr = match rest {
                    "" => format!("127.0.0.1:{DEFAULT_TCP_PORT}"),
                    r if r
                        .rsplit_once(':')
                        .is_some_and(|(_, p)| p.parse::<u16>().is_ok()) =>
                    {
                        r.to_string()
                    }
                    r => format!("{r}:{DEFAULT_TCP_PORT}"),
                };
                Ok(Self::Tcp { addr })
            }
            "udp" => {
                if rest
                    .rsplit_once(':')
                    .is_none_or(|(_, p)| p.parse::<u16>().is_err())
                {
                    return Err(bad("expected mavlink+udp:HOST:PORT"));
                }
                Ok(Self::Udp {
                    addr: rest.to_string(),
                })
            }
            _ => Err(bad("expected mavlink+serial, mavlink+tcp or mavlink+udp")),
        }
    }
}

impl fmt::Display for MavlinkSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Serial { path, baud } => write!(f, "mavlink+serial:{path}@{baud}"),
            Self::Tcp { addr } => write!(f, "mavlink+tcp:{addr}"),
            Self::Udp { addr } => write!(f, "mavlink+udp:{addr}"),
        }
    }
}

impl MavlinkSpec {
    /// The nominal baud rate of a serial link.
    #[must_use]
    pub fn baud(&self) -> Option<u32> {
        match self {
            Self::Serial { baud, .. } => Some(*baud),
            _ => None,
        }
    }

    /// True for a USB CDC ACM port (`ttyACM*`), whose real rate is the USB
    /// bus's, not its nominal baud.
    #[must_use]
    pub fn is_usb_cdc(&self) -> bool {
        matches!(self, Self::Serial { path, .. } if path.contains("ttyACM"))
    }

    /// Opens this link as `end`, waiting for a peer (TCP) no later than
    /// `deadline_ns`. The host sends as a simulator, the board as PX4.
    pub fn open(&self, end: End, deadline_ns: u64) -> Result<MavLink, LinkError> {
        let (system, component) = match end {
            End::Host => SIMULATOR_IDS,
            End::Board => AUTOPILOT_IDS,
        };
        let stream: Box<dyn super::stream::ByteStream> = match (self, end) {
            (Self::Serial { path, .. }, End::Host) if path == "pty" => {
                return Err(LinkError::Open {
                    path: "pty".to_string(),
                    reason: format!(
                        "link {self}: `pty` is for the board's side; give the run the path it printed"
                    ),
                })
            }
            (Self::Serial { path, .. }, End::Board) if path == "pty" => Box::new(Port::open_pty()?),
            (Self::Serial { path, baud }, _) => Box::new(Port::open(path, *baud)?),
            (Self::Tcp { addr }, End::Host) => Box::new(Tcp::accept(addr, deadline_ns)?),
            (Self::Tcp { addr }, End::Board) => Box::new(Tcp::connect(addr, deadline_ns)?),
            (Self::Udp { addr }, _) => {
                let unspecified = resolve(addr).map_err(|e| LinkError::Open {
                    path: addr.clone(),
                    reason: e.to_string(),
                })?;
                if unspecified.ip().is_unspecified() {
                    Box::new(Udp::answering(addr)?)
                } else {
                    Box::new(Udp::sending_to(addr)?)
                }
            }
        };
        Ok(MavLink::on(stream, system, component))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_with_their_defaults() {
        let p = |s: &str| s.parse::<MavlinkSpec>();
        assert_eq!(
            p("mavlink+serial:/dev/ttyACM0"),
            Ok(MavlinkSpec::Serial {
                path: "/dev/ttyACM0".into(),
                baud: 921_600
            })
        );
        assert_eq!(
            p("mavlink+serial:/dev/ttyUSB0@57600"),
            Ok(MavlinkSpec::Serial {
                path: "/dev/ttyUSB0".into(),
                baud: 57_600
            })
        );
        assert_eq!(
            p("mavlink+tcp"),
            Ok(MavlinkSpec::Tcp {
                addr: "127.0.0.1:4560".into()
            })
        );
        assert_eq!(
            p("mavlink+tcp:0.0.0.0"),
            Ok(MavlinkSpec::Tcp {
                addr: "0.0.0.0:4560".into()
            })
        );
        assert_eq!(
            p("mavlink+tcp:127.0.0.1:4561"),
            Ok(MavlinkSpec::Tcp {
                addr: "127.0.0.1:4561".into()
            })
        );
        assert_eq!(
            p("mavlink+udp:0.0.0.0:14560"),
            Ok(MavlinkSpec::Udp {
                addr: "0.0.0.0:14560".into()
            })
        );
        for bad in [
            "serial:/dev/x",
            "mavlink+udp:host",
            "mavlink+serial:",
            "mavlink+can:x",
            "mavlink+serial:/x@fast",
        ] {
            assert!(p(bad).is_err(), "{bad}");
        }
        for s in [
            "mavlink+serial:/dev/x@57600",
            "mavlink+tcp:127.0.0.1:4560",
            "mavlink+udp:0.0.0.0:1",
        ] {
            assert_eq!(p(s).map(|x| x.to_string()).as_deref(), Ok(s));
        }
        assert!(p("mavlink+serial:/dev/ttyACM0").is_ok_and(|s| s.is_usb_cdc()));
    }
}
