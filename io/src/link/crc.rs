//! The two CRCs of the protocol (see `PROTOCOL.md`): CRC-32C for serial
//! frames, CRC-16/CCITT-FALSE for multi-frame CAN transfers. Table-driven,
//! tables built at compile time, no allocation.

/// CRC-32C (Castagnoli), reflected polynomial.
const CRC32C_REFLECTED: u32 = 0x82F6_3B78;

const fn crc32c_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut bit = 0;
        while bit < 8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ CRC32C_REFLECTED
            } else {
                c >> 1
            };
            bit += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
}

static CRC32C: [u32; 256] = crc32c_table();

/// CRC-32C of `data` (initial value and final XOR 0xFFFFFFFF).
#[must_use]
pub fn crc32c(data: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c = (c >> 8) ^ CRC32C[((c ^ u32::from(b)) & 0xFF) as usize];
    }
    !c
}

const fn crc16_table() -> [u16; 256] {
    let mut table = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = (i as u16) << 8;
        let mut bit = 0;
        while bit < 8 {
            c = if c & 0x8000 != 0 {
                (c << 1) ^ 0x1021
            } else {
                c << 1
            };
            bit += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
}

static CRC16: [u16; 256] = crc16_table();

/// CRC-16/CCITT-FALSE of `data` (polynomial 0x1021, initial 0xFFFF, no
/// reflection, no final XOR).
#[must_use]
pub fn crc16_ccitt_false(data: &[u8]) -> u16 {
    let mut c = 0xFFFFu16;
    for &b in data {
        c = (c << 8) ^ CRC16[(((c >> 8) ^ u16::from(b)) & 0xFF) as usize];
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_values_are_the_catalogued_ones() {
        // The standard check input of CRC catalogues.
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc16_ccitt_false(b"123456789"), 0x29B1);
        assert_eq!(crc32c(b""), 0);
        assert_eq!(crc16_ccitt_false(b""), 0xFFFF);
    }

    #[test]
    fn one_flipped_bit_changes_the_crc() {
        let data = *b"octolink state message of cycle 42";
        for i in 0..data.len() * 8 {
            let mut d = data;
            d[i / 8] ^= 1 << (i % 8);
            assert_ne!(crc32c(&d), crc32c(&data), "bit {i}");
            assert_ne!(crc16_ccitt_false(&d), crc16_ccitt_false(&data), "bit {i}");
        }
    }
}
