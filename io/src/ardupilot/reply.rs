//! The physics engine's reply: one compact JSON line per servo packet,
//! written so that every generation of SIM_JSON's parser reads it (the
//! legacy `strstr` keytable, the old `sscanf` one and the strict streaming
//! parser):
//!
//! ```text
//! \n{"timestamp":T,"imu":{"gyro":[p,q,r],"accel_body":[x,y,z]},"position":[n,e,d],"quaternion":[w,x,y,z],"velocity":[n,e,d]}\n
//! ```
//!
//! - a `\n` before and after (the legacy parser only reads between two);
//! - exactly these keys in exactly this order, no spaces;
//! - numbers in the JSON grammar: shortest round-trip digits, no `+`, no
//!   leading `.`, the exponent form for magnitudes under 1e-5 or from 1e16
//!   on, so no number is longer than [`LONGEST_NUMBER`] bytes and no reply
//!   longer than [`LONGEST_REPLY`];
//! - finite values only: the legacy parser would take a NaN and corrupt
//!   SITL's time, the strict one refuses the packet. [`PhysicsState::encode`]
//!   refuses instead, naming the field.
//!
//! The reply is written into a [`ReplyBuffer`] through `core::fmt::Write`:
//! no allocation. [`PhysicsState::decode`] reads back exactly that form and
//! nothing else, for stand-ins and tests; it is not a JSON parser.

use core::fmt::{self, Write as _};

/// The capacity of a [`ReplyBuffer`] [bytes].
pub const MAX_REPLY: usize = 1024;

/// The longest number the encoder writes [bytes]:
/// `-1.2345678901234567e-308` or `-0.000012345678901234567`.
pub const LONGEST_NUMBER: usize = 24;

/// The numbers in a reply.
pub const NUMBERS: usize = 1 + 3 + 3 + 3 + 4 + 3;

/// The text around the numbers, in order: what precedes each field.
const BEFORE: [&str; 6] = [
    "\n{\"timestamp\":",
    ",\"imu\":{\"gyro\":",
    ",\"accel_body\":",
    "},\"position\":",
    ",\"quaternion\":",
    ",\"velocity\":",
];
const AFTER: &str = "}\n";
/// The brackets of the five arrays and the commas inside them.
const ARRAY_PUNCTUATION: usize = 5 * 2 + (NUMBERS - 1 - 5);

const fn fixed_len() -> usize {
    let mut total = AFTER.len() + ARRAY_PUNCTUATION;
    let mut i = 0;
    while i < BEFORE.len() {
        total += BEFORE[i].len();
        i += 1;
    }
    total
}

/// The longest reply the encoder writes [bytes].
pub const LONGEST_REPLY: usize = fixed_len() + NUMBERS * LONGEST_NUMBER;
// Within the buffer, and within the strict parser's MAX_PACKET_LEN (4096).
const _: () = assert!(LONGEST_REPLY <= MAX_REPLY && MAX_REPLY <= 4096);

/// What the engine tells SITL each frame. Frames: body FRD (x forward,
/// y right, z down), earth NED.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PhysicsState {
    /// Physics time [s], absolute, from near 0, never decreasing.
    pub timestamp_s: f64,
    /// Body rates p, q, r [rad/s], FRD.
    pub gyro_radps: [f64; 3],
    /// Specific force [m/s²], FRD: about `[0, 0, -9.80665]` level at rest.
    pub accel_body_mps2: [f64; 3],
    /// Position from home [m], NED.
    pub position_ned_m: [f64; 3],
    /// Velocity [m/s], NED.
    pub velocity_ned_mps: [f64; 3],
    /// Attitude w, x, y, z: body (FRD) to NED.
    pub quaternion: [f64; 4],
}

/// A value the reply cannot carry: NaN or an infinity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the reply's `{field}` is not finite (NaN or infinity); SIM_JSON must never see one")]
pub struct NonFinite {
    /// The field's path in the reply: `timestamp`, `imu.gyro`, ...
    pub field: &'static str,
}

/// Text that is not a reply as [`PhysicsState::encode`] writes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ReplyError {
    /// A required key is absent, out of order, or misspelt.
    #[error(
        "no key `{key}` at byte {at} (a reply has timestamp, imu.gyro, imu.accel_body, \
         position, quaternion, velocity, in that order)"
    )]
    MissingKey {
        /// The key's path.
        key: &'static str,
        /// Where it should start.
        at: usize,
    },
    /// An array with the wrong count of numbers.
    #[error("`{key}` holds {found} numbers, not {expected}")]
    ArrayLength {
        /// The key's path.
        key: &'static str,
        /// 3, or 4 for the quaternion.
        expected: usize,
        /// How many it holds.
        found: usize,
    },
    /// Something other than a JSON number where a number goes.
    #[error("`{key}`: no JSON number at byte {at}")]
    BadNumber {
        /// The key's path.
        key: &'static str,
        /// Where it should start.
        at: usize,
    },
    /// A number out of the range of an `f64`.
    #[error("`{key}` is not finite")]
    NonFinite {
        /// The key's path.
        key: &'static str,
    },
    /// Any other departure from the compact form.
    #[error("expected {expected} at byte {at}")]
    Syntax {
        /// What should be there.
        expected: &'static str,
        /// Where.
        at: usize,
    },
    /// More than a reply can be.
    #[error("a reply is at most {MAX_REPLY} bytes, not {len}")]
    TooLong {
        /// The text's length [bytes].
        len: usize,
    },
}

/// A reply's bytes, on the stack.
#[derive(Clone, Debug)]
pub struct ReplyBuffer {
    bytes: [u8; MAX_REPLY],
    len: usize,
}

impl Default for ReplyBuffer {
    fn default() -> Self {
        Self {
            bytes: [0; MAX_REPLY],
            len: 0,
        }
    }
}

impl ReplyBuffer {
    /// The reply last written.
    #[must_use]
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

impl fmt::Write for ReplyBuffer {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        let into = self.bytes.get_mut(self.len..end).ok_or(fmt::Error)?;
        into.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// Writes `x` as a JSON number, shortest round-trip digits; the exponent
/// form for magnitudes under 1e-5 or from 1e16 on.
fn number(w: &mut impl fmt::Write, x: f64) -> fmt::Result {
    let a = x.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        write!(w, "{x:e}")
    } else {
        write!(w, "{x}")
    }
}

impl PhysicsState {
    /// The fields in reply order, with their paths.
    fn fields(&self) -> [(&'static str, &[f64]); 6] {
        [
            ("timestamp", core::slice::from_ref(&self.timestamp_s)),
            ("imu.gyro", &self.gyro_radps),
            ("imu.accel_body", &self.accel_body_mps2),
            ("position", &self.position_ned_m),
            ("quaternion", &self.quaternion),
            ("velocity", &self.velocity_ned_mps),
        ]
    }

    /// Writes `"\n{...}\n"` into `out` (see the module) and returns it;
    /// refuses a state with a value that is not finite, naming its field.
    pub fn encode<'b>(&self, out: &'b mut ReplyBuffer) -> Result<&'b [u8], NonFinite> {
        let fields = self.fields();
        if let Some((field, _)) = fields
            .iter()
            .find(|(_, values)| values.iter().any(|v| !v.is_finite()))
        {
            return Err(NonFinite { field });
        }
        out.len = 0;
        let written = Self::write(out, &fields);
        // LONGEST_REPLY <= MAX_REPLY, checked at compile time: a finite
        // state always fits.
        debug_assert!(written.is_ok(), "a reply outgrew MAX_REPLY");
        Ok(out.as_bytes())
    }

    fn write(w: &mut ReplyBuffer, fields: &[(&'static str, &[f64]); 6]) -> fmt::Result {
        for (before, (_, values)) in BEFORE.iter().zip(fields) {
            w.write_str(before)?;
            match values {
                [x] => number(w, *x)?,
                _ => {
                    w.write_char('[')?;
                    for (i, x) in values.iter().enumerate() {
                        if i > 0 {
                            w.write_char(',')?;
                        }
                        number(w, *x)?;
                    }
                    w.write_char(']')?;
                }
            }
        }
        w.write_str(AFTER)
    }

    /// Reads a reply in exactly the form [`Self::encode`] writes (the
    /// leading and trailing `\n` optional), bit for bit; refuses anything
    /// else, saying why.
    pub fn decode(text: &[u8]) -> Result<Self, ReplyError> {
        if text.len() > MAX_REPLY {
            return Err(ReplyError::TooLong { len: text.len() });
        }
        let mut r = Reader { text, at: 0 };
        let mut s = Self::default();
        r.optional(b'\n');
        r.punct(b'{', "`{`")?;
        r.key("timestamp", "timestamp")?;
        s.timestamp_s = r.number("timestamp")?;
        r.punct(b',', "`,`")?;
        r.key("imu", "imu")?;
        r.punct(b'{', "`{` opening imu")?;
        r.array_field("gyro", "imu.gyro", &mut s.gyro_radps)?;
        r.punct(b',', "`,`")?;
        r.array_field("accel_body", "imu.accel_body", &mut s.accel_body_mps2)?;
        r.punct(b'}', "`}` closing imu")?;
        for (key, into) in [
            ("position", &mut s.position_ned_m[..]),
            ("quaternion", &mut s.quaternion[..]),
            ("velocity", &mut s.velocity_ned_mps[..]),
        ] {
            r.punct(b',', "`,`")?;
            r.array_field(key, key, into)?;
        }
        r.punct(b'}', "`}` closing the reply")?;
        r.optional(b'\n');
        if r.at != text.len() {
            return Err(ReplyError::Syntax {
                expected: "the end of the reply",
                at: r.at,
            });
        }
        Ok(s)
    }
}

/// A cursor over a reply's bytes.
struct Reader<'a> {
    text: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn peek(&self) -> Option<u8> {
        self.text.get(self.at).copied()
    }

    fn optional(&mut self, c: u8) {
        if self.peek() == Some(c) {
            self.at += 1;
        }
    }

    fn punct(&mut self, c: u8, expected: &'static str) -> Result<(), ReplyError> {
        if self.peek() != Some(c) {
            return Err(ReplyError::Syntax {
                expected,
                at: self.at,
            });
        }
        self.at += 1;
        Ok(())
    }

    /// `"name":`.
    fn key(&mut self, name: &str, path: &'static str) -> Result<(), ReplyError> {
        let missing = ReplyError::MissingKey {
            key: path,
            at: self.at,
        };
        let end = self.at + name.len() + 2;
        match self.text.get(self.at..end) {
            Some([b'"', inner @ .., b'"']) if inner == name.as_bytes() => self.at = end,
            _ => return Err(missing),
        }
        self.punct(b':', "`:`")
    }

    fn digits(&mut self) -> usize {
        let start = self.at;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.at += 1;
        }
        self.at - start
    }

    /// One number in the JSON grammar.
    fn number(&mut self, key: &'static str) -> Result<f64, ReplyError> {
        let start = self.at;
        let bad = ReplyError::BadNumber { key, at: start };
        self.optional(b'-');
        match self.peek() {
            Some(b'0') => self.at += 1,
            Some(b'1'..=b'9') => {
                self.digits();
            }
            _ => return Err(bad),
        }
        if self.peek() == Some(b'.') {
            self.at += 1;
            if self.digits() == 0 {
                return Err(bad);
            }
        }
        if matches!(self.peek(), Some(b'e' | b'E')) {
            self.at += 1;
            if matches!(self.peek(), Some(b'+' | b'-')) {
                self.at += 1;
            }
            if self.digits() == 0 {
                return Err(bad);
            }
        }
        let x = self
            .text
            .get(start..self.at)
            .and_then(|t| core::str::from_utf8(t).ok())
            .and_then(|t| t.parse::<f64>().ok())
            .ok_or(bad)?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(ReplyError::NonFinite { key })
        }
    }

    /// `"name":[a,b,...]` into `into`; `path` names it in errors.
    fn array_field(
        &mut self,
        name: &str,
        path: &'static str,
        into: &mut [f64],
    ) -> Result<(), ReplyError> {
        self.key(name, path)?;
        self.array(into, path)
    }

    /// `[a,b,...]` with exactly `into.len()` numbers.
    fn array(&mut self, into: &mut [f64], key: &'static str) -> Result<(), ReplyError> {
        self.punct(b'[', "`[`")?;
        let mut found = 0;
        if self.peek() == Some(b']') {
            self.at += 1;
        } else {
            loop {
                let x = self.number(key)?;
                if let Some(slot) = into.get_mut(found) {
                    *slot = x;
                }
                found += 1;
                match self.peek() {
                    Some(b',') => self.at += 1,
                    Some(b']') => {
                        self.at += 1;
                        break;
                    }
                    _ => {
                        return Err(ReplyError::Syntax {
                            expected: "`,` or `]`",
                            at: self.at,
                        })
                    }
                }
            }
        }
        if found == into.len() {
            Ok(())
        } else {
            Err(ReplyError::ArrayLength {
                key,
                expected: into.len(),
                found,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The research notes' §2.5 state.
    fn example() -> PhysicsState {
        PhysicsState {
            timestamp_s: 0.0025,
            gyro_radps: [0.0; 3],
            accel_body_mps2: [0.0, 0.0, -9.80665],
            position_ned_m: [0.0, 0.0, -0.1],
            velocity_ned_mps: [0.0; 3],
            quaternion: [1.0, 0.0, 0.0, 0.0],
        }
    }

    fn text(state: &PhysicsState) -> String {
        let mut out = ReplyBuffer::default();
        let bytes = state.encode(&mut out).expect("finite");
        String::from_utf8(bytes.to_vec()).expect("ASCII")
    }

    fn bits(s: &PhysicsState) -> Vec<u64> {
        s.fields()
            .iter()
            .flat_map(|(_, v)| v.iter().map(|x| x.to_bits()))
            .collect()
    }

    #[test]
    fn the_example_state_encodes_to_the_line_every_parser_accepts() {
        let t = text(&example());
        assert_eq!(
            t,
            "\n{\"timestamp\":0.0025,\"imu\":{\"gyro\":[0,0,0],\"accel_body\":[0,0,-9.80665]},\
             \"position\":[0,0,-0.1],\"quaternion\":[1,0,0,0],\"velocity\":[0,0,0]}\n"
        );
        assert!(t.starts_with('\n') && t.ends_with('\n'));
        assert_eq!(t.matches('\n').count(), 2);
        assert!(!t.contains(' ') && !t.contains('+'));
        let json: serde_json::Value = serde_json::from_str(t.trim()).expect("valid JSON");
        assert_eq!(json["imu"]["accel_body"][2], -9.80665);
        assert_eq!(json["quaternion"].as_array().map(Vec::len), Some(4));
        let order = [
            "\"timestamp\"",
            "\"imu\"",
            "\"gyro\"",
            "\"accel_body\"",
            "\"position\"",
            "\"quaternion\"",
            "\"velocity\"",
        ]
        .map(|k| t.find(k).expect(k));
        assert!(order.windows(2).all(|w| w[0] < w[1]), "{order:?}");
        assert_eq!(PhysicsState::decode(t.as_bytes()), Ok(example()));
        // 32 digits, signs and points in its numbers; the rest is fixed.
        assert_eq!(t.len(), fixed_len() + 32);
    }

    #[test]
    fn non_finite_values_are_refused_naming_the_field() {
        let mut out = ReplyBuffer::default();
        for field in [
            "timestamp",
            "imu.gyro",
            "imu.accel_body",
            "position",
            "quaternion",
            "velocity",
        ] {
            let mut s = example();
            match field {
                "timestamp" => s.timestamp_s = f64::NAN,
                "imu.gyro" => s.gyro_radps[1] = f64::INFINITY,
                "imu.accel_body" => s.accel_body_mps2[2] = f64::NEG_INFINITY,
                "position" => s.position_ned_m[0] = f64::NAN,
                "quaternion" => s.quaternion[3] = -f64::NAN,
                _ => s.velocity_ned_mps[2] = f64::INFINITY,
            }
            let e = s.encode(&mut out).expect_err(field);
            assert_eq!(e, NonFinite { field });
            assert!(e.to_string().contains(field), "{e}");
        }
    }

    #[test]
    fn tiny_and_huge_values_take_the_exponent_form() {
        let mut s = example();
        s.gyro_radps = [1e-7, -2.5e-6, 1e-5];
        s.position_ned_m = [1e16, -1.5e300, 5e-324];
        s.velocity_ned_mps = [-0.0, 123.456, 9_999_999_999_999_998.0];
        let t = text(&s);
        assert!(t.contains("\"gyro\":[1e-7,-2.5e-6,0.00001]"), "{t}");
        assert!(t.contains("\"position\":[1e16,-1.5e300,5e-324]"), "{t}");
        assert!(
            t.contains("\"velocity\":[-0,123.456,9999999999999998]"),
            "{t}"
        );
        serde_json::from_str::<serde_json::Value>(t.trim()).expect("valid JSON");
        let back = PhysicsState::decode(t.as_bytes()).expect("decodes");
        assert_eq!(bits(&back), bits(&s));
    }

    #[test]
    fn the_longest_numbers_fit() {
        let worst = [
            -1.234_567_890_123_456_7e-308,
            -1.234_567_890_123_456_7e-5,
            -f64::MAX,
            -f64::MIN_POSITIVE,
            -9_999_999_999_999_998.0,
        ];
        for x in worst {
            let mut one = ReplyBuffer::default();
            number(&mut one, x).expect("fits");
            assert!(one.as_bytes().len() <= LONGEST_NUMBER, "{x}");
        }
        // Every number 24 bytes long.
        let w = -f64::MIN_POSITIVE;
        let s = PhysicsState {
            timestamp_s: w,
            gyro_radps: [w; 3],
            accel_body_mps2: [w; 3],
            position_ned_m: [w; 3],
            velocity_ned_mps: [w; 3],
            quaternion: [w; 4],
        };
        let t = text(&s);
        assert_eq!(t.len(), LONGEST_REPLY);
    }

    #[test]
    fn decode_refuses_what_encode_does_not_write() {
        let good = text(&example());
        let with = |from: &str, to: &str| good.replacen(from, to, 1);
        let refused = |t: &str| PhysicsState::decode(t.as_bytes()).expect_err(t);
        assert_eq!(
            refused(&with("\"position\":[0,0,-0.1],", "")),
            ReplyError::MissingKey {
                key: "position",
                at: good.find("\"position\"").expect("a key")
            }
        );
        assert!(matches!(
            refused(&with("\"gyro\":[0,0,0]", "\"gyro\":[0,0]")),
            ReplyError::ArrayLength {
                key: "imu.gyro",
                expected: 3,
                found: 2
            }
        ));
        assert!(matches!(
            refused(&with(
                "\"quaternion\":[1,0,0,0]",
                "\"quaternion\":[1,0,0,0,0]"
            )),
            ReplyError::ArrayLength { found: 5, .. }
        ));
        assert!(matches!(
            refused(&with("[0,0,0]", "[NaN,0,0]")),
            ReplyError::BadNumber {
                key: "imu.gyro",
                ..
            }
        ));
        assert!(matches!(
            refused(&with("0.0025", "1e999")),
            ReplyError::NonFinite { key: "timestamp" }
        ));
        for bad in ["+1", ".5", "1.", "01", "1e", "-", "null", "Infinity"] {
            assert!(
                matches!(
                    refused(&with("-9.80665", bad)),
                    ReplyError::BadNumber { .. } | ReplyError::Syntax { .. }
                ),
                "{bad}"
            );
        }
        assert!(matches!(
            refused(&with(":0.0025", ": 0.0025")),
            ReplyError::BadNumber { .. }
        ));
        assert!(matches!(
            refused(&with("\"gyro\"", "\"gyros\"")),
            ReplyError::MissingKey {
                key: "imu.gyro",
                ..
            }
        ));
        assert!(matches!(
            refused(&format!("{good}x")),
            ReplyError::Syntax { .. }
        ));
        assert!(matches!(refused(""), ReplyError::Syntax { at: 0, .. }));
        assert!(matches!(
            refused(&" ".repeat(MAX_REPLY + 1)),
            ReplyError::TooLong { .. }
        ));
        // The newlines are optional; the compact form is not.
        assert_eq!(PhysicsState::decode(good.trim().as_bytes()), Ok(example()));
        assert!(PhysicsState::decode(format!("\n{good}").as_bytes()).is_err());
    }

    fn finite() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<u64>()
                .prop_map(f64::from_bits)
                .prop_filter("finite", |x| x.is_finite()),
            -1e4..1e4_f64,
            Just(0.0),
            Just(-0.0),
        ]
    }

    fn state() -> impl Strategy<Value = PhysicsState> {
        (
            finite(),
            prop::array::uniform3(finite()),
            prop::array::uniform3(finite()),
            prop::array::uniform3(finite()),
            prop::array::uniform3(finite()),
            prop::array::uniform4(finite()),
        )
            .prop_map(|(t, g, a, p, v, q)| PhysicsState {
                timestamp_s: t,
                gyro_radps: g,
                accel_body_mps2: a,
                position_ned_m: p,
                velocity_ned_mps: v,
                quaternion: q,
            })
    }

    proptest! {
        #[test]
        fn decode_of_encode_is_bit_exact(s in state()) {
            let mut out = ReplyBuffer::default();
            let bytes = s.encode(&mut out).expect("finite");
            prop_assert!(bytes.len() <= LONGEST_REPLY);
            let back = PhysicsState::decode(bytes).expect("decodes");
            prop_assert_eq!(bits(&back), bits(&s));
        }

        #[test]
        fn every_number_is_short_and_valid_json(x in finite()) {
            let mut one = ReplyBuffer::default();
            number(&mut one, x).expect("fits");
            let t = core::str::from_utf8(one.as_bytes()).expect("ASCII");
            prop_assert!(t.len() <= LONGEST_NUMBER, "{}", t);
            prop_assert!(!t.starts_with('+') && !t.starts_with('.') && !t.starts_with("-."));
            let parsed: f64 = serde_json::from_str(t).expect("a JSON number");
            prop_assert_eq!(parsed.to_bits(), x.to_bits());
        }

        #[test]
        fn decode_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
            let _ = PhysicsState::decode(&bytes);
        }
    }
}
