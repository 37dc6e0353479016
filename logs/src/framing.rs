//! MCAP's framing, read from a byte slice: the magic a file opens with, the
//! records that follow it (an opcode, a little-endian u64 body length, the
//! body), and the fixed head of a chunk record.
//!
//! Owns the one walk over raw records that both the reader (its check of
//! uncompressed chunks before mcap's parser sees them) and `recover` (its
//! salvage of a file cut short) use, and the checks that say where and how
//! a walk ran out of bytes. It must not parse record bodies beyond a
//! chunk's head, decompress anything, or allocate: what a record means is
//! its callers' business. It never panics on any input.

/// The MCAP magic, at both ends of a file.
pub(crate) const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// A record's opcode and length: the bytes before its body.
pub(crate) const HEAD: usize = 9;
/// A chunk body's fixed fields (times, size, CRC, the name's length),
/// before its compression's name.
pub(crate) const CHUNK_FIXED: usize = 32;

/// A record wholly inside the bytes walked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Raw<'a> {
    /// Its opcode.
    pub opcode: u8,
    /// Where it starts (its opcode), from the start of the bytes walked.
    pub at: usize,
    /// Its body.
    pub body: &'a [u8],
}

impl Raw<'_> {
    /// Where the next record starts.
    pub fn end(&self) -> usize {
        self.at + HEAD + self.body.len()
    }
}

/// How a walk ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Stop<'a> {
    /// At the end of the bytes, after a whole record (or none).
    End,
    /// Inside the opcode and length of the record at `at`.
    CutHead {
        /// Where that record starts.
        at: usize,
    },
    /// Inside the body of the record at `at`: its length runs past the
    /// bytes.
    CutBody {
        /// Where that record starts.
        at: usize,
        /// Its opcode.
        opcode: u8,
        /// What the bytes hold of its body.
        body: &'a [u8],
        /// Where its length says it ends; `None` past any address.
        end: Option<usize>,
    },
}

/// The whole records of a byte slice, in order, from a given offset; once
/// they run out, [`Records::finish`] says why.
#[derive(Clone, Debug)]
pub(crate) struct Records<'a> {
    bytes: &'a [u8],
    at: usize,
    stop: Option<Stop<'a>>,
}

impl<'a> Records<'a> {
    /// The records of `bytes` from offset `at` on (offsets stay those of
    /// `bytes`).
    pub fn new(bytes: &'a [u8], at: usize) -> Self {
        Self {
            bytes,
            at,
            stop: None,
        }
    }

    /// Skips what records are left and says how the walk ended.
    pub fn finish(mut self) -> Stop<'a> {
        while self.next().is_some() {}
        self.stop.unwrap_or(Stop::End)
    }
}

impl<'a> Iterator for Records<'a> {
    type Item = Raw<'a>;

    fn next(&mut self) -> Option<Raw<'a>> {
        if self.stop.is_some() {
            return None;
        }
        let at = self.at;
        let Some(len) = at
            .checked_add(HEAD)
            .and_then(|head_end| self.bytes.get(at + 1..head_end))
            .and_then(|b| b.try_into().ok())
            .map(u64::from_le_bytes)
        else {
            self.stop = Some(if at >= self.bytes.len() {
                Stop::End
            } else {
                Stop::CutHead { at }
            });
            return None;
        };
        let opcode = self.bytes[at];
        let body = at + HEAD;
        let end = usize::try_from(len)
            .ok()
            .and_then(|len| body.checked_add(len));
        match end {
            Some(end) if end <= self.bytes.len() => {
                self.at = end;
                Some(Raw {
                    opcode,
                    at,
                    body: &self.bytes[body..end],
                })
            }
            _ => {
                self.stop = Some(Stop::CutBody {
                    at,
                    opcode,
                    body: &self.bytes[body..],
                    end,
                });
                None
            }
        }
    }
}

/// The head of a chunk record's body: start and end times, uncompressed
/// size, CRC, compression, then the length of the records that follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ChunkHead<'a> {
    /// The size the records decompress to.
    pub uncompressed_size: u64,
    /// The compression's name (empty: none).
    pub compression: &'a [u8],
    /// The records' length, as the chunk declares it.
    pub records_len: u64,
    /// Where the records start, from the start of the body.
    pub records_at: usize,
}

impl<'a> ChunkHead<'a> {
    /// The head at the start of `body`, or `None` where `body` stops
    /// before its records' length does.
    pub fn parse(body: &'a [u8]) -> Option<Self> {
        let u64_at = |at: usize| -> Option<u64> {
            Some(u64::from_le_bytes(
                body.get(at..at.checked_add(8)?)?.try_into().ok()?,
            ))
        };
        let uncompressed_size = u64_at(16)?;
        let name_len = u32::from_le_bytes(body.get(28..CHUNK_FIXED)?.try_into().ok()?);
        let name_end = CHUNK_FIXED.checked_add(usize::try_from(name_len).ok()?)?;
        let compression = body.get(CHUNK_FIXED..name_end)?;
        let records_len = u64_at(name_end)?;
        Some(Self {
            uncompressed_size,
            compression,
            records_len,
            records_at: name_end + 8,
        })
    }
}

/// Records and chunk bodies built by hand, for the tests of this crate.
#[cfg(test)]
pub(crate) mod build {
    /// A record of `opcode` whose length says `len`, whatever `body` is.
    pub fn record(opcode: u8, len: u64, body: &[u8]) -> Vec<u8> {
        let mut b = vec![opcode];
        b.extend_from_slice(&len.to_le_bytes());
        b.extend_from_slice(body);
        b
    }

    /// A chunk's body: zero times and CRC, `size` uncompressed, then
    /// `compression` and `records` (its length said as it is).
    pub fn chunk(size: u64, compression: &str, records: &[u8]) -> Vec<u8> {
        let mut body = vec![0u8; 16];
        body.extend_from_slice(&size.to_le_bytes());
        body.extend_from_slice(&[0; 4]);
        body.extend_from_slice(&(compression.len() as u32).to_le_bytes());
        body.extend_from_slice(compression.as_bytes());
        body.extend_from_slice(&(records.len() as u64).to_le_bytes());
        body.extend_from_slice(records);
        body
    }
}

#[cfg(test)]
mod tests {
    use super::build::{chunk, record};
    use super::*;

    #[test]
    fn records_stop_at_a_record_cut_short() {
        let mut b = record(0x05, 3, b"abc");
        b.extend(record(0x06, 10, b"xy"));
        let mut walk = Records::new(&b, 0);
        assert_eq!(
            walk.next(),
            Some(Raw {
                opcode: 0x05,
                at: 0,
                body: b"abc"
            })
        );
        assert_eq!(walk.clone().next(), None);
        assert_eq!(
            walk.finish(),
            Stop::CutBody {
                at: 12,
                opcode: 0x06,
                body: b"xy",
                end: Some(31)
            }
        );
    }

    #[test]
    fn a_walk_ends_cleanly_or_inside_a_head() {
        let b = record(0x02, 0, b"");
        assert_eq!(Records::new(&b, 0).count(), 1);
        assert_eq!(Records::new(&b, 0).finish(), Stop::End);
        assert_eq!(Records::new(&b[..5], 0).finish(), Stop::CutHead { at: 0 });
        assert_eq!(Records::new(&b, 9).finish(), Stop::End);
        assert_eq!(Records::new(&b, 100).finish(), Stop::End);
        assert_eq!(Records::new(&[], 0).finish(), Stop::End);
    }

    #[test]
    fn a_length_past_any_address_is_a_cut_body() {
        let b = record(0x06, u64::MAX, b"x");
        assert_eq!(
            Records::new(&b, 0).finish(),
            Stop::CutBody {
                at: 0,
                opcode: 0x06,
                body: b"x",
                end: None
            }
        );
    }

    #[test]
    fn a_chunk_head_is_read_as_far_as_the_records_length() {
        let body = chunk(77, "zstd", b"recs!");
        let head = ChunkHead::parse(&body).expect("whole head");
        assert_eq!(
            head,
            ChunkHead {
                uncompressed_size: 77,
                compression: b"zstd",
                records_len: 5,
                records_at: 44,
            }
        );
        assert_eq!(&body[head.records_at..], b"recs!");
        for cut in 0..44 {
            assert_eq!(ChunkHead::parse(&body[..cut]), None, "{cut}");
        }
        assert!(ChunkHead::parse(&body[..44]).is_some());
    }
}
