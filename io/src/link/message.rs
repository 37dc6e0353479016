//! The messages of the protocol and their byte layout (`PROTOCOL.md`,
//! "Messages"): encoding into a caller's buffer and strict decoding, with
//! no allocation.

/// Protocol version this codec speaks.
pub const VERSION: u16 = 1;
/// Bytes of the common header.
pub const HEADER_LEN: usize = 6;
/// The longest message (`WRENCH` with `EXTENDED`, f64).
pub const MAX_MESSAGE_LEN: usize = HEADER_LEN + 16 + 18 * 8;

/// Header flag bits.
pub mod flags {
    /// Numbers are f32.
    pub const F32: u8 = 1;
    /// A state message carries the true state.
    pub const TRUE_STATE: u8 = 2;
    /// The wrench applied over the last cycle was the host's fallback.
    pub const FALLBACK: u8 = 4;
    /// A wrench message carries the unsaturated wrench and the surface.
    pub const EXTENDED: u8 = 8;
}

/// Message kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// Host asks a board to take a role.
    Hello = 1,
    /// The board's answer.
    HelloAck = 2,
    /// A vehicle state.
    State = 3,
    /// A wrench.
    Wrench = 4,
    /// Alive, between or during runs.
    Heartbeat = 5,
    /// Clock probe.
    TimeSync = 6,
    /// Clock probe answer.
    TimeSyncReply = 7,
    /// End of a session.
    Bye = 8,
}

impl Kind {
    /// The kind of a byte.
    #[must_use]
    pub fn from_u8(b: u8) -> Option<Self> {
        Some(match b {
            1 => Self::Hello,
            2 => Self::HelloAck,
            3 => Self::State,
            4 => Self::Wrench,
            5 => Self::Heartbeat,
            6 => Self::TimeSync,
            7 => Self::TimeSyncReply,
            8 => Self::Bye,
            _ => return None,
        })
    }
}

/// Width of the numbers in `STATE` and `WRENCH`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// IEEE 754 binary64.
    F64,
    /// IEEE 754 binary32 (see `PROTOCOL.md` for the tolerance).
    F32,
}

impl Precision {
    /// Bytes per number.
    #[must_use]
    pub const fn width(self) -> usize {
        match self {
            Self::F64 => 8,
            Self::F32 => 4,
        }
    }

    /// Its name on the command line, in the TOML and the JSON.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::F64 => "f64",
            Self::F32 => "f32",
        }
    }

    /// The handshake's precision byte.
    #[must_use]
    pub fn from_width(b: u8) -> Option<Self> {
        match b {
            8 => Some(Self::F64),
            4 => Some(Self::F32),
            _ => None,
        }
    }
}

/// The role a board takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Role {
    /// The board runs the control law.
    Controller = 1,
    /// The board stands for the vehicle.
    Plant = 2,
}

impl Role {
    fn from_u8(b: u8) -> Option<Self> {
        match b {
            1 => Some(Self::Controller),
            2 => Some(Self::Plant),
            _ => None,
        }
    }
}

/// The time block of `STATE` and `WRENCH` [ns, the sender's clock].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TimeBlock {
    /// When the sender received the peer's message of this cycle (0: none).
    pub rx_ns: u64,
    /// When the sender sent this one.
    pub tx_ns: u64,
}

/// A vehicle state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateBody {
    /// Send and receive times.
    pub time: TimeBlock,
    /// Position, inertial [m].
    pub position: [f64; 3],
    /// Attitude `q_{B/I}` `[w, x, y, z]`.
    pub attitude: [f64; 4],
    /// Body velocity [m/s].
    pub velocity: [f64; 3],
    /// Body angular velocity [rad/s].
    pub angular_velocity: [f64; 3],
    /// True state (else measured).
    pub true_state: bool,
}

/// A wrench, body frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WrenchBody {
    /// Send and receive times.
    pub time: TimeBlock,
    /// `[f [N], τ [N·m]]`.
    pub wrench: [f64; 6],
    /// The unsaturated wrench and the sliding variable, when sent.
    pub extended: Option<([f64; 6], [f64; 6])>,
}

impl Role {
    /// `controller` or `plant`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Controller => "controller",
            Self::Plant => "plant",
        }
    }
}

/// `HELLO`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hello {
    /// Protocol version.
    pub version: u16,
    /// The role asked of the board.
    pub role: Role,
    /// Number width.
    pub precision: Precision,
    /// Loop rate [mHz].
    pub rate_mhz: u32,
    /// Cycles of the run.
    pub planned_cycles: u32,
    /// Session id, echoed by the board.
    pub session: u32,
}

/// `HELLO_ACK`'s status: whether the board takes the run, and if not why.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HelloStatus {
    /// 0: the run is accepted.
    Accepted,
    /// 1: the board does not speak this protocol version.
    Version,
    /// 2: the board does not play the role asked.
    Role,
    /// 3: the board does not take numbers of this precision.
    Precision,
    /// 4: the board does not run at this rate.
    Rate,
    /// Any other value: refused for a reason this version does not name.
    Other(u8),
}

impl HelloStatus {
    /// The byte on the wire.
    #[must_use]
    pub fn to_u8(self) -> u8 {
        match self {
            Self::Accepted => 0,
            Self::Version => 1,
            Self::Role => 2,
            Self::Precision => 3,
            Self::Rate => 4,
            Self::Other(v) => v,
        }
    }

    /// From the byte on the wire (every byte has a meaning).
    #[must_use]
    pub fn from_u8(v: u8) -> Self {
        match v {
            0 => Self::Accepted,
            1 => Self::Version,
            2 => Self::Role,
            3 => Self::Precision,
            4 => Self::Rate,
            v => Self::Other(v),
        }
    }
}

/// `HELLO_ACK`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HelloAck {
    /// The board's protocol version.
    pub version: u16,
    /// The role it took.
    pub role: Role,
    /// Number width.
    pub precision: Precision,
    /// Session id (echoed).
    pub session: u32,
    /// Accepted, or why not.
    pub status: HelloStatus,
}

/// What a message says, by kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Body {
    /// `HELLO`.
    Hello(Hello),
    /// `HELLO_ACK`.
    HelloAck(HelloAck),
    /// `STATE`.
    State(StateBody),
    /// `WRENCH`.
    Wrench(WrenchBody),
    /// `HEARTBEAT`: the sender's clock [ns] and status (0 idle, 1 in a run).
    Heartbeat {
        /// Sender's clock [ns].
        clock_ns: u64,
        /// 0 idle, 1 in a run.
        status: u8,
    },
    /// `TIME_SYNC`: t1.
    TimeSync {
        /// Host clock when sent [ns].
        t1: u64,
    },
    /// `TIME_SYNC_REPLY`.
    TimeSyncReply {
        /// Echoed.
        t1: u64,
        /// Board clock on receipt [ns].
        t2: u64,
        /// Board clock when sent [ns].
        t3: u64,
    },
    /// `BYE`: 0 run complete, 1 stopped, 2 error.
    Bye {
        /// Why.
        reason: u8,
    },
}

/// What a `BYE`'s reason code means (io/PROTOCOL.md, "Sessions").
#[must_use]
pub const fn bye_reason(reason: u8) -> &'static str {
    match reason {
        0 => "run complete",
        1 => "stopped",
        2 => "error, or it stopped hearing its peer",
        _ => "a reason this version does not define",
    }
}

/// One message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Message {
    /// The cycle it belongs to.
    pub cycle: u32,
    /// Number width of `STATE` and `WRENCH`; on `HELLO` and `HELLO_ACK`,
    /// the `F32` flag (set for f32); ignored by the other kinds.
    pub precision: Precision,
    /// The last applied wrench was the host's fallback.
    pub fallback: bool,
    /// What it says.
    pub body: Body,
}

/// Why bytes are not a message, or a message does not fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CodecError {
    /// The output buffer is too small.
    BufferTooSmall,
    /// Fewer bytes than a header.
    Truncated,
    /// An unknown kind byte.
    UnknownKind(u8),
    /// A length that is not the kind's (given its flags).
    BadLength {
        /// The kind.
        kind: u8,
        /// What the kind and flags call for.
        expected: usize,
        /// What came.
        got: usize,
    },
    /// Flag bits the kind does not allow.
    BadFlags(u8),
    /// A field outside its range (role, precision).
    BadField,
}

impl Kind {
    fn of(body: &Body) -> Self {
        match body {
            Body::Hello(_) => Self::Hello,
            Body::HelloAck(_) => Self::HelloAck,
            Body::State(_) => Self::State,
            Body::Wrench(_) => Self::Wrench,
            Body::Heartbeat { .. } => Self::Heartbeat,
            Body::TimeSync { .. } => Self::TimeSync,
            Body::TimeSyncReply { .. } => Self::TimeSyncReply,
            Body::Bye { .. } => Self::Bye,
        }
    }
}

/// Length of a message of `kind` with `flags`.
#[must_use]
pub fn message_len(kind: Kind, flags: u8) -> usize {
    let w = if flags & flags::F32 != 0 { 4 } else { 8 };
    HEADER_LEN
        + match kind {
            Kind::Hello => 16,
            Kind::HelloAck => 9,
            Kind::State => 16 + 13 * w,
            Kind::Wrench => 16 + if flags & flags::EXTENDED != 0 { 18 } else { 6 } * w,
            Kind::Heartbeat => 9,
            Kind::TimeSync => 8,
            Kind::TimeSyncReply => 24,
            Kind::Bye => 1,
        }
}

/// Flags each kind may carry.
fn allowed_flags(kind: Kind) -> u8 {
    match kind {
        Kind::State => flags::F32 | flags::TRUE_STATE | flags::FALLBACK,
        Kind::Wrench => flags::F32 | flags::FALLBACK | flags::EXTENDED,
        // The handshake carries no numbers; a peer may still mark it with
        // the precision it speaks.
        Kind::Hello | Kind::HelloAck => flags::F32,
        _ => 0,
    }
}

/// A little writer over a slice that has been checked to be long enough.
struct Put<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Put<'_> {
    fn bytes(&mut self, b: &[u8]) {
        self.buf[self.at..self.at + b.len()].copy_from_slice(b);
        self.at += b.len();
    }
    fn u8(&mut self, v: u8) {
        self.bytes(&[v]);
    }
    fn u16(&mut self, v: u16) {
        self.bytes(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    fn numbers(&mut self, xs: &[f64], p: Precision) {
        for &x in xs {
            match p {
                Precision::F64 => self.bytes(&x.to_le_bytes()),
                // Rounds to nearest, as PROTOCOL.md's tolerance assumes.
                #[allow(clippy::cast_possible_truncation)]
                Precision::F32 => self.bytes(&(x as f32).to_le_bytes()),
            }
        }
    }
}

/// A reader over a slice that has been checked to be long enough.
struct Get<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Get<'_> {
    fn array<const N: usize>(&mut self) -> [u8; N] {
        let mut a = [0u8; N];
        a.copy_from_slice(&self.buf[self.at..self.at + N]);
        self.at += N;
        a
    }
    fn u8(&mut self) -> u8 {
        self.array::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.array())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.array())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.array())
    }
    fn numbers<const N: usize>(&mut self, p: Precision) -> [f64; N] {
        let mut out = [0.0; N];
        for x in &mut out {
            *x = match p {
                Precision::F64 => f64::from_le_bytes(self.array()),
                Precision::F32 => f64::from(f32::from_le_bytes(self.array())),
            };
        }
        out
    }
    fn time(&mut self) -> TimeBlock {
        TimeBlock {
            rx_ns: self.u64(),
            tx_ns: self.u64(),
        }
    }
    /// The version, role and precision that `HELLO` and `HELLO_ACK` both
    /// open with.
    fn handshake(&mut self) -> Result<(u16, Role, Precision), CodecError> {
        let version = self.u16();
        let role = Role::from_u8(self.u8()).ok_or(CodecError::BadField)?;
        let precision = Precision::from_width(self.u8()).ok_or(CodecError::BadField)?;
        Ok((version, role, precision))
    }
}

impl Body {
    /// The time block of a `STATE` or `WRENCH`; `None` for other kinds.
    #[must_use]
    pub fn time(&self) -> Option<TimeBlock> {
        match self {
            Self::State(s) => Some(s.time),
            Self::Wrench(w) => Some(w.time),
            _ => None,
        }
    }
}

impl HelloAck {
    /// The answer of a board playing `role` to `hello`: this version, the
    /// precision asked, the session echoed, and `status`.
    #[must_use]
    pub fn answering(hello: &Hello, role: Role, status: HelloStatus) -> Self {
        Self {
            version: VERSION,
            role,
            precision: hello.precision,
            session: hello.session,
            status,
        }
    }
}

impl Message {
    /// A message that belongs to no cycle (the handshake, a clock probe,
    /// the end of a session): cycle 0, flags clear.
    #[must_use]
    pub fn outside_cycles(body: Body) -> Self {
        Self {
            cycle: 0,
            precision: Precision::F64,
            fallback: false,
            body,
        }
    }

    /// The header's flag byte.
    #[must_use]
    pub fn flags(&self) -> u8 {
        let mut f = 0;
        match &self.body {
            Body::State(s) => {
                if s.true_state {
                    f |= flags::TRUE_STATE;
                }
            }
            Body::Wrench(w) => {
                if w.extended.is_some() {
                    f |= flags::EXTENDED;
                }
            }
            // The handshake carries `F32` only when the message is built
            // with f32 precision (`outside_cycles` builds it clear, as v1
            // sends it); no other flag.
            Body::Hello(_) | Body::HelloAck(_) => {
                return if self.precision == Precision::F32 {
                    flags::F32
                } else {
                    0
                };
            }
            _ => return 0,
        }
        if self.precision == Precision::F32 {
            f |= flags::F32;
        }
        if self.fallback {
            f |= flags::FALLBACK;
        }
        f
    }

    /// Its kind.
    #[must_use]
    pub fn kind(&self) -> Kind {
        Kind::of(&self.body)
    }

    /// Its encoded length.
    #[must_use]
    pub fn len(&self) -> usize {
        message_len(self.kind(), self.flags())
    }

    /// Never empty: a header at least.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Writes the message at the start of `buf`; returns its length.
    pub fn encode(&self, buf: &mut [u8]) -> Result<usize, CodecError> {
        let n = self.len();
        if buf.len() < n {
            return Err(CodecError::BufferTooSmall);
        }
        let p = self.precision;
        let mut w = Put { buf, at: 0 };
        w.u8(self.kind() as u8);
        w.u8(self.flags());
        w.u32(self.cycle);
        match &self.body {
            Body::Hello(h) => {
                w.u16(h.version);
                w.u8(h.role as u8);
                w.u8(h.precision.width() as u8);
                w.u32(h.rate_mhz);
                w.u32(h.planned_cycles);
                w.u32(h.session);
            }
            Body::HelloAck(a) => {
                w.u16(a.version);
                w.u8(a.role as u8);
                w.u8(a.precision.width() as u8);
                w.u32(a.session);
                w.u8(a.status.to_u8());
            }
            Body::State(s) => {
                w.u64(s.time.rx_ns);
                w.u64(s.time.tx_ns);
                w.numbers(&s.position, p);
                w.numbers(&s.attitude, p);
                w.numbers(&s.velocity, p);
                w.numbers(&s.angular_velocity, p);
            }
            Body::Wrench(x) => {
                w.u64(x.time.rx_ns);
                w.u64(x.time.tx_ns);
                w.numbers(&x.wrench, p);
                if let Some((unsaturated, surface)) = &x.extended {
                    w.numbers(unsaturated, p);
                    w.numbers(surface, p);
                }
            }
            Body::Heartbeat { clock_ns, status } => {
                w.u64(*clock_ns);
                w.u8(*status);
            }
            Body::TimeSync { t1 } => w.u64(*t1),
            Body::TimeSyncReply { t1, t2, t3 } => {
                w.u64(*t1);
                w.u64(*t2);
                w.u64(*t3);
            }
            Body::Bye { reason } => w.u8(*reason),
        }
        debug_assert_eq!(w.at, n);
        Ok(n)
    }

    /// Reads a message that fills `bytes` exactly.
    pub fn decode(bytes: &[u8]) -> Result<Self, CodecError> {
        Self::decode_inner(bytes, false)
    }

    /// Reads a message followed by nothing but zero padding (CAN FD frames
    /// pad to their fixed lengths).
    pub fn decode_padded(bytes: &[u8]) -> Result<Self, CodecError> {
        Self::decode_inner(bytes, true)
    }

    fn decode_inner(bytes: &[u8], padded: bool) -> Result<Self, CodecError> {
        if bytes.len() < HEADER_LEN {
            return Err(CodecError::Truncated);
        }
        let kind = Kind::from_u8(bytes[0]).ok_or(CodecError::UnknownKind(bytes[0]))?;
        let f = bytes[1];
        if f & !allowed_flags(kind) != 0 {
            return Err(CodecError::BadFlags(f));
        }
        let n = message_len(kind, f);
        let length_ok = if padded {
            bytes.len() >= n && bytes[n..].iter().all(|&b| b == 0)
        } else {
            bytes.len() == n
        };
        if !length_ok {
            return Err(CodecError::BadLength {
                kind: bytes[0],
                expected: n,
                got: bytes.len(),
            });
        }
        let p = if f & flags::F32 != 0 {
            Precision::F32
        } else {
            Precision::F64
        };
        let mut r = Get {
            buf: &bytes[..n],
            at: 2,
        };
        let cycle = r.u32();
        let body = match kind {
            Kind::Hello => {
                let (version, role, precision) = r.handshake()?;
                Body::Hello(Hello {
                    version,
                    role,
                    precision,
                    rate_mhz: r.u32(),
                    planned_cycles: r.u32(),
                    session: r.u32(),
                })
            }
            Kind::HelloAck => {
                let (version, role, precision) = r.handshake()?;
                Body::HelloAck(HelloAck {
                    version,
                    role,
                    precision,
                    session: r.u32(),
                    status: HelloStatus::from_u8(r.u8()),
                })
            }
            Kind::State => Body::State(StateBody {
                time: r.time(),
                position: r.numbers(p),
                attitude: r.numbers(p),
                velocity: r.numbers(p),
                angular_velocity: r.numbers(p),
                true_state: f & flags::TRUE_STATE != 0,
            }),
            Kind::Wrench => {
                let time = r.time();
                let wrench = r.numbers(p);
                let extended = (f & flags::EXTENDED != 0).then(|| (r.numbers(p), r.numbers(p)));
                Body::Wrench(WrenchBody {
                    time,
                    wrench,
                    extended,
                })
            }
            Kind::Heartbeat => Body::Heartbeat {
                clock_ns: r.u64(),
                status: r.u8(),
            },
            Kind::TimeSync => Body::TimeSync { t1: r.u64() },
            Kind::TimeSyncReply => Body::TimeSyncReply {
                t1: r.u64(),
                t2: r.u64(),
                t3: r.u64(),
            },
            Kind::Bye => Body::Bye { reason: r.u8() },
        };
        Ok(Self {
            cycle,
            precision: p,
            fallback: f & flags::FALLBACK != 0,
            body,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(p: Precision) -> Message {
        Message {
            cycle: 77,
            precision: p,
            fallback: true,
            body: Body::State(StateBody {
                time: TimeBlock {
                    rx_ns: 5,
                    tx_ns: 1_000_000_007,
                },
                position: [1.0, -2.5, 20.0],
                attitude: [0.5, 0.5, -0.5, 0.5],
                velocity: [0.1, 0.2, 0.3],
                angular_velocity: [-1.0, 0.0, 1e-9],
                true_state: true,
            }),
        }
    }

    #[test]
    fn sizes_are_the_documented_ones() {
        let mut buf = [0u8; MAX_MESSAGE_LEN];
        assert_eq!(state(Precision::F64).encode(&mut buf), Ok(126));
        assert_eq!(state(Precision::F32).encode(&mut buf), Ok(74));
        let wrench = |p, extended| Message {
            cycle: 1,
            precision: p,
            fallback: false,
            body: Body::Wrench(WrenchBody {
                time: TimeBlock::default(),
                wrench: [1.0; 6],
                extended,
            }),
        };
        assert_eq!(wrench(Precision::F64, None).encode(&mut buf), Ok(70));
        assert_eq!(wrench(Precision::F32, None).encode(&mut buf), Ok(46));
        let ext = Some(([2.0; 6], [3.0; 6]));
        assert_eq!(
            wrench(Precision::F64, ext).encode(&mut buf),
            Ok(MAX_MESSAGE_LEN)
        );
        assert_eq!(wrench(Precision::F32, ext).encode(&mut buf), Ok(94));
    }

    #[test]
    fn f64_round_trips_exactly_and_f32_within_its_rounding() {
        let mut buf = [0u8; MAX_MESSAGE_LEN];
        let m = state(Precision::F64);
        let n = m.encode(&mut buf).expect("fits");
        assert_eq!(Message::decode(&buf[..n]), Ok(m));
        let m = state(Precision::F32);
        let n = m.encode(&mut buf).expect("fits");
        let back = Message::decode(&buf[..n]).expect("decodes");
        let (Body::State(a), Body::State(b)) = (m.body, back.body) else {
            panic!("a state");
        };
        for (x, y) in a.position.iter().zip(&b.position) {
            assert!((x - y).abs() <= x.abs() * 6.0e-8, "{x} {y}");
        }
        assert_eq!(a.time, b.time, "times are integers, never rounded");
        assert!(b.true_state && back.fallback && back.cycle == 77);
    }

    #[test]
    fn wrong_lengths_kinds_and_flags_are_refused() {
        let mut buf = [0u8; MAX_MESSAGE_LEN + 8];
        let n = state(Precision::F64).encode(&mut buf).expect("fits");
        assert!(matches!(
            Message::decode(&buf[..n - 1]),
            Err(CodecError::BadLength { .. })
        ));
        assert!(matches!(
            Message::decode(&buf[..n + 1]),
            Err(CodecError::BadLength { .. })
        ));
        assert!(
            Message::decode_padded(&buf[..n + 3]).is_ok(),
            "zero padding"
        );
        buf[n + 1] = 9;
        assert!(
            Message::decode_padded(&buf[..n + 3]).is_err(),
            "non-zero padding"
        );
        buf[1] |= flags::EXTENDED;
        assert_eq!(
            Message::decode(&buf[..n]),
            Err(CodecError::BadFlags(buf[1]))
        );
        buf[0] = 42;
        assert_eq!(Message::decode(&buf[..n]), Err(CodecError::UnknownKind(42)));
        assert_eq!(Message::decode(&buf[..3]), Err(CodecError::Truncated));
    }

    #[test]
    fn the_handshake_may_carry_the_f32_flag_and_a_status_names_every_byte() {
        let ack = Message {
            cycle: 0,
            precision: Precision::F32,
            fallback: false,
            body: Body::HelloAck(HelloAck {
                version: VERSION,
                role: Role::Controller,
                precision: Precision::F32,
                session: 7,
                status: HelloStatus::Accepted,
            }),
        };
        let mut buf = [0u8; 64];
        // Built as v1 builds it (outside the cycles), the handshake goes
        // with its flags clear...
        let plain = Message {
            precision: Precision::F64,
            ..ack
        };
        let n = plain.encode(&mut buf).expect("encodes");
        assert_eq!(buf[1], 0);
        let clear = Message::decode(&buf[..n]).expect("decodes");
        assert_eq!(clear.precision, Precision::F64);
        // ... and built in f32 it is marked F32, as a board may send it.
        assert_eq!(ack.encode(&mut buf), Ok(n));
        assert_eq!(buf[1], flags::F32);
        assert_eq!(Message::decode(&buf[..n]), Ok(ack));
        buf[1] |= flags::FALLBACK;
        assert_eq!(
            Message::decode(&buf[..n]),
            Err(CodecError::BadFlags(buf[1]))
        );
        for b in 0..=255u8 {
            assert_eq!(HelloStatus::from_u8(b).to_u8(), b);
        }
        assert_eq!(HelloStatus::from_u8(0), HelloStatus::Accepted);
        assert_eq!(HelloStatus::from_u8(4), HelloStatus::Rate);
        assert_eq!(HelloStatus::from_u8(9), HelloStatus::Other(9));
    }
}
