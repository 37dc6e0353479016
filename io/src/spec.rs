//! The one grammar for naming a link, on the command line and in the TOML:
//!
//! - `serial:PATH[@BAUD]` (921600 baud by default);
//! - `slcan:PATH[@BAUD][:CAN_BITRATE]` (CAN at 1 Mbit/s by default);
//! - `can:IFACE[:fd]` (SocketCAN; `fd` for CAN FD);
//! - `pty`, short for `serial:pty`: a PATH of `pty` asks the board emulator
//!   to open a new pseudo-terminal;
//! - `mavlink+serial:...`, `mavlink+tcp:...`, `mavlink+udp:...`: a PX4
//!   board over MAVLink instead of octolink (see `crate::mavlink::spec`);
//! - `ardupilot+udp[:[HOST:]PORT]`: ArduPilot SITL's JSON backend, servo
//!   packets in and JSON lines out, not octolink (see
//!   `crate::ardupilot::spec`; `0.0.0.0:9002` by default).

use std::fmt;
use std::str::FromStr;

use crate::serial::{LinkError, MessageLink, DEFAULT_BAUD};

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
    /// MAVLink to a PX4 board, not octolink.
    #[cfg(feature = "mavlink")]
    Mavlink(crate::mavlink::MavlinkSpec),
    /// ArduPilot SITL's JSON backend, not octolink.
    #[cfg(feature = "mavlink")]
    Ardupilot(crate::ardupilot::ArdupilotSpec),
}

/// The kinds of link, for the messages that list them.
#[cfg(feature = "mavlink")]
const KINDS: &str =
    "serial, slcan, can, pty, mavlink+serial, mavlink+tcp, mavlink+udp or ardupilot+udp";
#[cfg(not(feature = "mavlink"))]
const KINDS: &str = "serial, slcan, can or pty";
#[cfg(feature = "mavlink")]
const MORE_FORMS: &str = ", mavlink+serial:PATH[@BAUD], mavlink+tcp:[HOST[:PORT]], mavlink+udp:HOST:PORT, ardupilot+udp[:[HOST:]PORT]";
#[cfg(not(feature = "mavlink"))]
const MORE_FORMS: &str = "";

impl LinkSpec {
    /// Opens this link as `end`. A path of `pty` (the board's end only)
    /// makes a new pseudo-terminal, whose path the link then reports.
    pub fn open(&self, end: crate::serial::End) -> Result<Box<dyn MessageLink>, LinkError> {
        use crate::serial::{End, Port, SerialLink, SlcanLink};
        if self.is_pty() && end == End::Host {
            return Err(LinkError::Open {
                path: "pty".to_string(),
                reason: format!(
                    "link {self}: `pty` is for the board emulator; give the run the path it printed"
                ),
            });
        }
        let port = |path: &str, baud: u32| {
            if path == "pty" {
                Port::open_pty()
            } else {
                Port::open(path, baud)
            }
        };
        Ok(match self {
            #[cfg(feature = "mavlink")]
            Self::Mavlink(m) => {
                return Err(LinkError::Open {
                    path: m.to_string(),
                    reason: "a MAVLink link does not carry octolink".to_string(),
                })
            }
            #[cfg(feature = "mavlink")]
            Self::Ardupilot(a) => {
                return Err(LinkError::Open {
                    path: a.to_string(),
                    reason: "an ArduPilot link does not carry octolink".to_string(),
                })
            }
            Self::Serial { path, baud } => Box::new(SerialLink::on(port(path, *baud)?)),
            Self::Slcan {
                path,
                baud,
                bitrate,
            } => Box::new(SlcanLink::on(port(path, *baud)?, end, *bitrate)?),
            #[cfg(feature = "socketcan")]
            Self::Can { iface, fd } => Box::new(crate::can_link::CanLink::open(iface, *fd, end)?),
            #[cfg(not(feature = "socketcan"))]
            Self::Can { .. } => {
                return Err(LinkError::Open {
                    path: self.to_string(),
                    reason: "built without the socketcan feature".to_string(),
                })
            }
        })
    }

    /// The nominal baud of a serial line, for pacing (none for SocketCAN).
    #[must_use]
    pub fn baud(&self) -> Option<u32> {
        match self {
            Self::Serial { baud, .. } | Self::Slcan { baud, .. } => Some(*baud),
            Self::Can { .. } => None,
            #[cfg(feature = "mavlink")]
            Self::Mavlink(m) => m.baud(),
            #[cfg(feature = "mavlink")]
            Self::Ardupilot(_) => None,
        }
    }

    /// True when the path asks for a new pseudo-terminal.
    #[must_use]
    pub fn is_pty(&self) -> bool {
        #[cfg(feature = "mavlink")]
        if let Self::Mavlink(crate::mavlink::MavlinkSpec::Serial { path, .. }) = self {
            return path == "pty";
        }
        matches!(self, Self::Serial { path, .. } | Self::Slcan { path, .. } if path == "pty")
    }

    /// The MAVLink link this names, if it is one.
    #[cfg(feature = "mavlink")]
    #[must_use]
    pub fn mavlink(&self) -> Option<&crate::mavlink::MavlinkSpec> {
        match self {
            Self::Mavlink(m) => Some(m),
            _ => None,
        }
    }

    /// The ArduPilot JSON link this names, if it is one.
    #[cfg(feature = "mavlink")]
    #[must_use]
    pub fn ardupilot(&self) -> Option<&crate::ardupilot::ArdupilotSpec> {
        match self {
            Self::Ardupilot(a) => Some(a),
            _ => None,
        }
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
        #[cfg(feature = "mavlink")]
        if spec.starts_with("mavlink+") {
            return spec
                .parse()
                .map(Self::Mavlink)
                .map_err(|e: crate::mavlink::spec::BadMavlinkSpec| e.to_string());
        }
        #[cfg(feature = "mavlink")]
        if spec.starts_with("ardupilot") {
            return spec
                .parse()
                .map(Self::Ardupilot)
                .map_err(|e: crate::ardupilot::BadArdupilotSpec| e.to_string());
        }
        if spec == "pty" {
            return Ok(Self::Serial {
                path: "pty".to_string(),
                baud: DEFAULT_BAUD,
            });
        }
        let (scheme, rest) = spec.split_once(':').ok_or_else(|| {
            format!(
                "link `{spec}`: expected serial:PATH[@BAUD], slcan:PATH[@BAUD][:CAN_BITRATE], can:IFACE[:fd]{MORE_FORMS} or pty"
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
            other => Err(format!("link `{spec}`: unknown kind `{other}` ({KINDS})")),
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
            #[cfg(feature = "mavlink")]
            Self::Mavlink(m) => m.fmt(f),
            #[cfg(feature = "mavlink")]
            Self::Ardupilot(a) => a.fmt(f),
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

    #[cfg(feature = "mavlink")]
    #[test]
    fn ardupilot_links_parse_print_back_and_do_not_open_as_octolink() {
        use crate::ardupilot::ArdupilotSpec;
        for (s, addr) in [
            ("ardupilot+udp", "0.0.0.0:9002"),
            ("ardupilot+udp:9012", "0.0.0.0:9012"),
            ("ardupilot+udp:127.0.0.1:9002", "127.0.0.1:9002"),
        ] {
            let link = spec(s);
            assert_eq!(
                link,
                LinkSpec::Ardupilot(ArdupilotSpec {
                    addr: addr.to_string()
                })
            );
            assert_eq!(link.ardupilot().map(|a| a.addr.as_str()), Some(addr));
            assert!(link.mavlink().is_none() && !link.is_pty());
            assert_eq!(link.baud(), None);
            assert_eq!(spec(&link.to_string()), link);
            assert_eq!(link.to_string(), format!("ardupilot+udp:{addr}"));
            assert!(link
                .budget(crate::link::Precision::F64, crate::link::Role::Plant)
                .is_none());
            let e = link
                .open(crate::serial::End::Host)
                .err()
                .expect("not octolink");
            assert!(e.to_string().contains("does not carry octolink"), "{e}");
        }
        assert!(spec("serial:/dev/x").ardupilot().is_none());
        for (s, says) in [
            ("ardupilot+tcp:9002", "UDP only"),
            ("ardupilot+udp:host", "ardupilot+udp:[HOST:]PORT"),
            ("ardupilot", "UDP only"),
        ] {
            let e = s.parse::<LinkSpec>().expect_err(s);
            assert!(e.contains(says), "{s}: {e}");
        }
        let e = "usb:/dev/x".parse::<LinkSpec>().expect_err("unknown");
        assert!(e.contains("ardupilot+udp"), "{e}");
        let e = "/dev/ttyACM0".parse::<LinkSpec>().expect_err("no kind");
        assert!(e.contains("ardupilot+udp"), "{e}");
    }
}

/// What a link must carry per cycle, and what it can.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// Bytes on the line per cycle, host to board (the `STATE`).
    pub to_board: usize,
    /// Bytes on the line per cycle, board to host (the `WRENCH`).
    pub from_board: usize,
    /// Bytes per second the line carries each way (8N1: 10 bits a byte).
    pub line_bytes_per_s: f64,
    /// The highest loop rate the line carries each way [Hz] (bandwidth).
    pub max_rate_hz: f64,
    /// Time on the line for one lockstep exchange: the state out, then the
    /// wrench back [s]. A lockstep cycle needs this within its deadline.
    pub exchange_s: f64,
}

/// The share of a lockstep cycle's deadline the line may take: the rest is
/// left for the path around it (the hops through shared memory, the
/// wake-ups, the board's computation). Measured on a paced pty, the round
/// trip is the line's time plus 0.1-0.3 ms.
pub const LINE_SHARE_OF_DEADLINE: f64 = 0.75;

/// The loop rates a budget proposes instead of one that does not fit, in
/// order of preference.
pub const USUAL_RATES_HZ: [f64; 10] = [
    1000.0, 800.0, 500.0, 400.0, 250.0, 200.0, 100.0, 50.0, 20.0, 10.0,
];

impl Budget {
    /// The highest lockstep rate [Hz] when the deadline is
    /// `deadline_fraction` of the period: the exchange within
    /// [`LINE_SHARE_OF_DEADLINE`] of the deadline.
    #[must_use]
    pub fn lockstep_max_hz(&self, deadline_fraction: f64) -> f64 {
        LINE_SHARE_OF_DEADLINE * deadline_fraction / self.exchange_s
    }

    /// The highest rate [Hz] the link carries in lockstep: by bandwidth
    /// and by the exchange's time within the deadline.
    #[must_use]
    pub fn max_hz(&self, deadline_fraction: f64) -> f64 {
        self.max_rate_hz
            .min(self.lockstep_max_hz(deadline_fraction))
    }
}

/// The first of [`USUAL_RATES_HZ`] at or under `max_hz`; 1 Hz when none is.
#[must_use]
pub fn fitting_rate(max_hz: f64) -> f64 {
    USUAL_RATES_HZ
        .into_iter()
        .find(|&r| r <= max_hz)
        .unwrap_or(1.0)
}

/// Bits on a classic CAN bus for one extended data frame of `n` bytes, with
/// worst-case bit stuffing (a frame is 67 + 8n bits before stuffing, of
/// which 54 + 8n can be stuffed, one bit in four at worst).
fn can_frame_bits(n: usize) -> f64 {
    let stuffable = 54.0 + 8.0 * n as f64;
    67.0 + 8.0 * n as f64 + (stuffable / 4.0).floor()
}

impl LinkSpec {
    /// The budget of one lockstep exchange with a board playing `role`
    /// (controller: a `STATE` out, a `WRENCH` back; plant: a `WRENCH` out,
    /// the true and the measured `STATE` back), with `precision` numbers;
    /// `None` for SocketCAN, whose bit rate the interface sets.
    #[must_use]
    pub fn budget(
        &self,
        precision: crate::link::Precision,
        role: crate::link::Role,
    ) -> Option<Budget> {
        use crate::link::message::{flags, message_len, Kind};
        let f = if precision == crate::link::Precision::F32 {
            flags::F32
        } else {
            0
        };
        let state = message_len(Kind::State, f);
        let wrench = message_len(Kind::Wrench, f);
        // Messages out and back per cycle.
        let (out, back, back_count) = match role {
            crate::link::Role::Controller => (state, wrench, 1),
            crate::link::Role::Plant => (wrench, state, 2),
        };
        match self {
            Self::Serial { baud, .. } => {
                let line = f64::from(*baud) / 10.0;
                let (to, from) = (out + 6, back_count * (back + 6));
                Some(Budget {
                    to_board: to,
                    from_board: from,
                    line_bytes_per_s: line,
                    max_rate_hz: line / to.max(from) as f64,
                    exchange_s: (to + from) as f64 / line,
                })
            }
            Self::Slcan { baud, bitrate, .. } => {
                // Frames of 7 transfer bytes and a tail byte; a multi-frame
                // transfer adds its 2-byte CRC.
                let frames = |n: usize| -> (usize, usize) {
                    let payload = if n <= 7 { n } else { n + 2 };
                    let count = payload.div_ceil(7);
                    let last = payload - (count - 1) * 7;
                    let text = (count - 1) * 27 + 11 + 2 * (last + 1);
                    (count, text)
                };
                let ((fs, ts), (fw, tw)) = (frames(out), frames(back));
                let (fw, tw) = (fw * back_count, tw * back_count);
                let line = f64::from(*baud) / 10.0;
                // Both directions share the one CAN bus.
                let bus_s = (fs as f64 * can_frame_bits(8) + fw as f64 * can_frame_bits(8))
                    / f64::from(*bitrate);
                let line_rate = line / ts.max(tw) as f64;
                Some(Budget {
                    to_board: ts,
                    from_board: tw,
                    line_bytes_per_s: line,
                    max_rate_hz: line_rate.min(1.0 / bus_s),
                    exchange_s: ((ts + tw) as f64 / line).max(bus_s),
                })
            }
            Self::Can { .. } => None,
            // MAVLink's budget depends on the sensor rates: the executive's.
            #[cfg(feature = "mavlink")]
            Self::Mavlink(_) => None,
            // An ArduPilot link is UDP: no line to budget.
            #[cfg(feature = "mavlink")]
            Self::Ardupilot(_) => None,
        }
    }
}

#[cfg(test)]
mod budget_tests {
    use super::*;
    use crate::link::Precision;

    #[test]
    fn a_921600_baud_uart_does_not_carry_f64_at_1_khz_but_f32() {
        let s: LinkSpec = "serial:/dev/ttyACM0@921600".parse().expect("spec");
        let f64_budget = s
            .budget(Precision::F64, crate::link::Role::Controller)
            .expect("serial has a budget");
        assert_eq!((f64_budget.to_board, f64_budget.from_board), (132, 76));
        assert!(
            (f64_budget.max_rate_hz - 698.18).abs() < 0.1,
            "{f64_budget:?}"
        );
        let f32_budget = s
            .budget(Precision::F32, crate::link::Role::Controller)
            .expect("serial has a budget");
        assert_eq!((f32_budget.to_board, f32_budget.from_board), (80, 52));
        assert!(f32_budget.max_rate_hz > 1000.0);
        // But one lockstep exchange, state out then wrench back, takes the
        // line 1.43 ms with f32: more than a 1 kHz cycle.
        assert!((f32_budget.exchange_s - 132.0 / 92_160.0).abs() < 1e-12);
    }

    #[test]
    fn lockstep_at_921600_baud_tops_out_near_265_hz_with_f64_and_419_with_f32() {
        // The figures io/PROTOCOL.md and the README quote, with the
        // executive's default deadline of 0.8 T.
        let s: LinkSpec = "serial:/dev/ttyACM0@921600".parse().expect("spec");
        let role = crate::link::Role::Controller;
        let b64 = s.budget(Precision::F64, role).expect("budget");
        let b32 = s.budget(Precision::F32, role).expect("budget");
        assert!((b64.max_hz(0.8) - 265.8).abs() < 0.5, "{}", b64.max_hz(0.8));
        assert!((b32.max_hz(0.8) - 418.9).abs() < 0.5, "{}", b32.max_hz(0.8));
        assert_eq!(fitting_rate(b64.max_hz(0.8)), 250.0);
        assert_eq!(fitting_rate(b32.max_hz(0.8)), 400.0);
        assert_eq!(fitting_rate(0.5), 1.0);
        assert_eq!(fitting_rate(5000.0), 1000.0);
    }

    #[test]
    fn slcan_carries_3_4_times_the_bytes_and_shares_one_bus() {
        let s: LinkSpec = "slcan:/dev/ttyACM0@921600:1000000".parse().expect("spec");
        let b = s
            .budget(Precision::F64, crate::link::Role::Controller)
            .expect("slcan has a budget");
        assert_eq!((b.to_board, b.from_board), (503, 287));
        // 19 + 11 frames of up to 160 bits at 1 Mbit/s: about 200 Hz.
        assert!(b.max_rate_hz < 220.0 && b.max_rate_hz > 150.0, "{b:?}");
        assert!("can:vcan0"
            .parse::<LinkSpec>()
            .expect("spec")
            .budget(Precision::F64, crate::link::Role::Controller)
            .is_none());
        // A plant board sends two states back per cycle.
        let p = "serial:/dev/x".parse::<LinkSpec>().expect("spec");
        let plant = p
            .budget(Precision::F64, crate::link::Role::Plant)
            .expect("budget");
        assert_eq!((plant.to_board, plant.from_board), (76, 264));
    }
}
