//! The two CRCs of the protocol (see `PROTOCOL.md`): CRC-32C for serial
//! frames, CRC-16/CCITT-FALSE for multi-frame CAN transfers. The `crc`
//! crate's (no_std, tables built at compile time, no allocation), named by
//! their catalogue entries; the test vectors hold them to the protocol's
//! bytes.

/// CRC-32C (Castagnoli): the catalogue's CRC-32/ISCSI.
const CRC32C: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);

/// CRC-16/CCITT-FALSE: the catalogue's CRC-16/IBM-3740.
const CRC16: crc::Crc<u16> = crc::Crc::<u16>::new(&crc::CRC_16_IBM_3740);

/// CRC-32C of `data` (initial value and final XOR 0xFFFFFFFF).
#[must_use]
pub fn crc32c(data: &[u8]) -> u32 {
    CRC32C.checksum(data)
}

/// CRC-16/CCITT-FALSE of `data` (polynomial 0x1021, initial 0xFFFF, no
/// reflection, no final XOR).
#[must_use]
pub fn crc16_ccitt_false(data: &[u8]) -> u16 {
    CRC16.checksum(data)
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
