//! The one grammar for naming a link, on the command line and in the TOML:
//!
//! - `serial:PATH[@BAUD]` (921600 baud by default);
//! - `slcan:PATH[@BAUD][:CAN_BITRATE]` (CAN at 1 Mbit/s by default);
//! - `can:IFACE[:fd]` (SocketCAN; `fd` for CAN FD);
//! - `pty`, short for `serial:pty`: a PATH of `pty` asks the board emulator
//!   to open a new pseudo-terminal.

use std::fmt;
use std::str::FromStr;

use crate::serial::DEFAULT_BAUD;

/// The default CAN bit rate of an SLCAN adapter.
pub const DEFAULT_CAN_BITRATE: u32 = 1_000_000;

/// A link, as named.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LinkSpec {
    /// octolink frames on a serial port.
    Serial {
        /// The device, or `pty`.
        path: String,
        /// Baud rate.
        baud: u32,
    },
    /// CAN frames as SLCAN text on a serial port.
    Slcan {
        /// The device, or `pty`.
        path: String,
        /// Baud rate of the serial side.
        baud: u32,
        /// CAN bit rate.
        bitrate: u32,
    },
    /// SocketCAN.
    Can {
        /// The interface (`can0`, `vcan0`).
        iface: String,
        /// CAN FD frames.
        fd: bool,
    },
}

impl LinkSpec {
    /// True when the path asks for a new pseudo-terminal.
    #[must_use]
    pub fn is_pty(&self) -> bool {
        matches!(self, Self::Serial { path, .. } | Self::Slcan { path, .. } if path == "pty")
    }
}

fn number(what: &str, s: &str, spec: &str) -> Result<u32, String> {
    s.parse::<u32>()
        .ok()
        .filter(|&n| n > 0)
        .ok_or_else(|| format!("link `{spec}`: {what} `{s}` is not a positive integer"))
}

/// Splits `PATH[@BAUD]`.
fn path_and_baud(rest: &str, spec: &str) -> Result<(String, u32), String> {
    let (path, baud) = match rest.rsplit_once('@') {
        Some((p, b)) => (p, number("baud rate", b, spec)?),
        None => (rest, DEFAULT_BAUD),
    };
    if path.is_empty() {
        return Err(format!("link `{spec}`: the path is empty"));
    }
    Ok((path.to_string(), baud))
}

impl FromStr for LinkSpec {
    type Err = String;

    fn from_str(spec: &str) -> Result<Self, String> {
        if spec == "pty" {
            return Ok(Self::Serial {
                path: "pty".to_string(),
                baud: DEFAULT_BAUD,
            });
        }
        let (scheme, rest) = spec.split_once(':').ok_or_else(|| {
            format!(
                "link `{spec}`: expected serial:PATH[@BAUD], slcan:PATH[@BAUD][:CAN_BITRATE], can:IFACE[:fd] or pty"
            )
        })?;
        match scheme {
            "serial" => {
                let (path, baud) = path_and_baud(rest, spec)?;
                Ok(Self::Serial { path, baud })
            }
            "slcan" => {
                // A device path has no ':' on Linux; the last ':' part, if
                // numeric, is the CAN bit rate.
                let (head, bitrate) = match rest.rsplit_once(':') {
                    Some((h, b)) if b.chars().all(|c| c.is_ascii_digit()) && !b.is_empty() => {
                        (h, number("CAN bit rate", b, spec)?)
                    }
                    _ => (rest, DEFAULT_CAN_BITRATE),
                };
                if !crate::link::slcan::BITRATES.contains(&bitrate) {
                    return Err(format!(
                        "link `{spec}`: SLCAN has no CAN bit rate {bitrate}; it has {:?}",
                        crate::link::slcan::BITRATES
                    ));
                }
                let (path, baud) = path_and_baud(head, spec)?;
                Ok(Self::Slcan {
                    path,
                    baud,
                    bitrate,
                })
            }
            "can" => {
                let (iface, fd) = match rest.strip_suffix(":fd") {
                    Some(i) => (i, true),
                    None => (rest, false),
                };
                if iface.is_empty() || iface.contains(':') {
                    return Err(format!("link `{spec}`: expected can:IFACE or can:IFACE:fd"));
                }
                Ok(Self::Can {
                    iface: iface.to_string(),
                    fd,
                })
            }
            other => Err(format!(
                "link `{spec}`: unknown kind `{other}` (serial, slcan, can or pty)"
            )),
        }
    }
}

impl fmt::Display for LinkSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Serial { path, baud } => write!(f, "serial:{path}@{baud}"),
            Self::Slcan {
                path,
                baud,
                bitrate,
            } => write!(f, "slcan:{path}@{baud}:{bitrate}"),
            Self::Can { iface, fd } => write!(f, "can:{iface}{}", if *fd { ":fd" } else { "" }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(s: &str) -> LinkSpec {
        s.parse().expect(s)
    }

    #[test]
    fn the_grammar_reads_every_form() {
        assert_eq!(
            spec("serial:/dev/ttyACM0@921600"),
            LinkSpec::Serial {
                path: "/dev/ttyACM0".into(),
                baud: 921_600
            }
        );
        assert_eq!(
            spec("serial:/dev/ttyUSB1"),
            LinkSpec::Serial {
                path: "/dev/ttyUSB1".into(),
                baud: DEFAULT_BAUD
            }
        );
        assert!(spec("pty").is_pty());
        assert!(spec("slcan:pty").is_pty());
        assert_eq!(
            spec("slcan:/dev/ttyACM1@115200:500000"),
            LinkSpec::Slcan {
                path: "/dev/ttyACM1".into(),
                baud: 115_200,
                bitrate: 500_000
            }
        );
        assert_eq!(
            spec("can:vcan0:fd"),
            LinkSpec::Can {
                iface: "vcan0".into(),
                fd: true
            }
        );
        for s in [
            "serial:/dev/ttyACM0@921600",
            "slcan:/dev/x@115200:500000",
            "can:can0",
        ] {
            assert_eq!(spec(&spec(s).to_string()), spec(s), "{s}");
        }
    }

    #[test]
    fn bad_links_say_what_is_wrong() {
        for (s, says) in [
            ("usb:/dev/x", "unknown kind"),
            ("serial:", "empty"),
            ("serial:/dev/x@fast", "baud rate"),
            ("slcan:/dev/x:123", "no CAN bit rate"),
            ("/dev/ttyACM0", "expected serial:PATH"),
        ] {
            let e = s.parse::<LinkSpec>().expect_err(s);
            assert!(e.contains(says), "{s}: {e}");
        }
    }
}
