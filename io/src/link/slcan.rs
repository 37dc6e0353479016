//! SLCAN (Lawicel ASCII) lines: CAN frames and adapter commands as text over
//! a serial port (`PROTOCOL.md`, "SLCAN"). Classic CAN only, as the
//! protocol is. Formatting into a caller's buffer; a line decoder that
//! resyncs at every `\r`.

/// Longest line this module writes or accepts, `\r` included.
pub const MAX_LINE: usize = 1 + 8 + 1 + 16 + 1;

/// The `Sn` bit rate codes, in bit/s.
pub const BITRATES: [u32; 9] = [
    10_000, 20_000, 50_000, 100_000, 125_000, 250_000, 500_000, 800_000, 1_000_000,
];

/// The `Sn` command of a bit rate, if SLCAN has one.
#[must_use]
pub fn bitrate_command(bitrate: u32) -> Option<[u8; 3]> {
    let n = BITRATES.iter().position(|&b| b == bitrate)?;
    Some([b'S', b'0' + n as u8, b'\r'])
}

/// Opens the channel.
pub const OPEN: &[u8] = b"O\r";
/// Closes the channel.
pub const CLOSE: &[u8] = b"C\r";

const HEX: &[u8; 16] = b"0123456789ABCDEF";

/// Writes an extended data frame as `T` + id + length + data + `\r`;
/// returns the line's length. `data` longer than 8 bytes is refused.
pub fn encode_frame(id: u32, data: &[u8], out: &mut [u8]) -> Option<usize> {
    if data.len() > 8 || id >= 1 << 29 {
        return None;
    }
    let n = 1 + 8 + 1 + 2 * data.len() + 1;
    let out = out.get_mut(..n)?;
    out[0] = b'T';
    for i in 0..8 {
        out[1 + i] = HEX[((id >> (28 - 4 * i)) & 0xF) as usize];
    }
    out[9] = b'0' + data.len() as u8;
    for (i, b) in data.iter().enumerate() {
        out[10 + 2 * i] = HEX[usize::from(b >> 4)];
        out[11 + 2 * i] = HEX[usize::from(b & 0xF)];
    }
    out[n - 1] = b'\r';
    Some(n)
}

/// What one line says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Line {
    /// A data frame: extended (`T`) or standard (`t`) identifier.
    Frame {
        /// The identifier.
        id: u32,
        /// Extended (29-bit) identifier.
        extended: bool,
        /// Data length.
        len: u8,
        /// Data.
        data: [u8; 8],
    },
    /// The adapter accepted a command (an empty line, or `z`/`Z` after a
    /// transmit).
    Ack,
    /// The adapter refused a command (BEL).
    Nack,
    /// Anything else: a line this decoder does not use.
    Other,
}

/// Why a line was thrown away.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineError {
    /// Longer than [`MAX_LINE`].
    TooLong,
    /// A frame line with a bad digit or length.
    Malformed,
}

fn hex(b: u8) -> Option<u32> {
    match b {
        b'0'..=b'9' => Some(u32::from(b - b'0')),
        b'A'..=b'F' => Some(u32::from(b - b'A' + 10)),
        b'a'..=b'f' => Some(u32::from(b - b'a' + 10)),
        _ => None,
    }
}

fn parse(line: &[u8]) -> Result<Line, LineError> {
    let Some((&first, rest)) = line.split_first() else {
        return Ok(Line::Ack);
    };
    let id_digits = match first {
        b'T' => 8,
        b't' => 3,
        b'z' | b'Z' => return Ok(Line::Ack),
        _ => return Ok(Line::Other),
    };
    if rest.len() < id_digits + 1 {
        return Err(LineError::Malformed);
    }
    let mut id = 0u32;
    for &d in &rest[..id_digits] {
        id = (id << 4) | hex(d).ok_or(LineError::Malformed)?;
    }
    let len = hex(rest[id_digits]).ok_or(LineError::Malformed)?;
    if len > 8 || (id_digits == 8 && id >= 1 << 29) || (id_digits == 3 && id >= 1 << 11) {
        return Err(LineError::Malformed);
    }
    let digits = &rest[id_digits + 1..];
    if digits.len() != 2 * len as usize {
        return Err(LineError::Malformed);
    }
    let mut data = [0u8; 8];
    for (i, pair) in digits.chunks_exact(2).enumerate() {
        let hi = hex(pair[0]).ok_or(LineError::Malformed)?;
        let lo = hex(pair[1]).ok_or(LineError::Malformed)?;
        data[i] = ((hi << 4) | lo) as u8;
    }
    Ok(Line::Frame {
        id,
        extended: id_digits == 8,
        len: len as u8,
        data,
    })
}

/// Splits a byte stream into SLCAN lines.
pub struct LineDecoder {
    buf: [u8; MAX_LINE],
    len: usize,
    overflow: bool,
}

impl Default for LineDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl LineDecoder {
    /// Waiting for a line.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_LINE],
            len: 0,
            overflow: false,
        }
    }

    /// Takes one byte; at the end of a line (`\r`, or a BEL), what it says.
    pub fn push(&mut self, byte: u8) -> Option<Result<Line, LineError>> {
        match byte {
            b'\r' => {
                let (len, overflow) = (self.len, self.overflow);
                self.len = 0;
                self.overflow = false;
                Some(if overflow {
                    Err(LineError::TooLong)
                } else {
                    parse(&self.buf[..len])
                })
            }
            0x07 => {
                self.len = 0;
                self.overflow = false;
                Some(Ok(Line::Nack))
            }
            b'\n' => None,
            _ => {
                if self.len < MAX_LINE {
                    self.buf[self.len] = byte;
                    self.len += 1;
                } else {
                    self.overflow = true;
                }
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(bytes: &[u8]) -> ([Option<Result<Line, LineError>>; 8], usize) {
        let mut d = LineDecoder::new();
        let mut out = [None; 8];
        let mut n = 0;
        for &b in bytes {
            if let Some(l) = d.push(b) {
                out[n] = Some(l);
                n += 1;
            }
        }
        (out, n)
    }

    #[test]
    fn a_frame_is_27_bytes_of_text_and_reads_back() {
        let mut out = [0u8; MAX_LINE];
        let data = [0xDE, 0xAD, 0xBE, 0xEF, 0x00, 0x01, 0x7F, 0x80];
        let n = encode_frame(0x0C21_1001, &data, &mut out).expect("fits");
        assert_eq!(n, 27);
        assert_eq!(&out[..n], b"T0C2110018DEADBEEF00017F80\r");
        let (got, k) = lines(&out[..n]);
        assert_eq!(k, 1);
        assert_eq!(
            got[0],
            Some(Ok(Line::Frame {
                id: 0x0C21_1001,
                extended: true,
                len: 8,
                data
            }))
        );
    }

    #[test]
    fn garbage_lines_are_refused_and_the_next_line_reads() {
        let (got, k) = lines(b"T12345678Z00\rT000000010\r\x07\rt1232ABCD\r");
        assert_eq!(k, 5);
        assert_eq!(got[0], Some(Err(LineError::Malformed)));
        assert!(matches!(
            got[1],
            Some(Ok(Line::Frame { id: 1, len: 0, .. }))
        ));
        assert_eq!(got[2], Some(Ok(Line::Nack)));
        assert_eq!(got[3], Some(Ok(Line::Ack)));
        assert!(matches!(
            got[4],
            Some(Ok(Line::Frame {
                id: 0x123,
                extended: false,
                len: 2,
                ..
            }))
        ));
        let long = [b'T'; 100];
        let mut d = LineDecoder::new();
        for &b in &long {
            assert_eq!(d.push(b), None);
        }
        assert_eq!(d.push(b'\r'), Some(Err(LineError::TooLong)));
    }

    #[test]
    fn bitrates_map_to_their_commands() {
        assert_eq!(bitrate_command(1_000_000), Some(*b"S8\r"));
        assert_eq!(bitrate_command(125_000), Some(*b"S4\r"));
        assert_eq!(bitrate_command(123), None);
    }
}
