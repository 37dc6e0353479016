//! COBS (consistent overhead byte stuffing): a frame with no zero byte in
//! it, so a zero can only be the delimiter. The `cobs` crate's (no_std, no
//! allocation) behind the protocol's own rules: a frame here never holds
//! its delimiter, so a zero inside one is malformed (the crate would end
//! the frame there), and an empty frame decodes to nothing.

/// Why a COBS frame does not decode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CobsError {
    /// The output does not fit the buffer given.
    TooLong,
    /// A zero byte inside the frame, or a code that runs past its end.
    Malformed,
}

/// The most bytes `n` input bytes encode to (without the delimiter).
#[must_use]
pub const fn max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// Encodes `src` into `dst`; returns the encoded length (no delimiter).
pub fn encode(src: &[u8], dst: &mut [u8]) -> Result<usize, CobsError> {
    cobs::try_encode(src, dst).map_err(|_| CobsError::TooLong)
}

/// Decodes one frame (without its delimiter) into `dst`; returns the
/// decoded length.
pub fn decode(src: &[u8], dst: &mut [u8]) -> Result<usize, CobsError> {
    if src.is_empty() {
        return Ok(0);
    }
    if src.contains(&0) {
        return Err(CobsError::Malformed);
    }
    cobs::decode(src, dst).map_err(|e| match e {
        cobs::DecodeError::TargetBufTooSmall => CobsError::TooLong,
        cobs::DecodeError::EmptyFrame | cobs::DecodeError::InvalidFrame { .. } => {
            CobsError::Malformed
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(data: &[u8]) {
        let mut enc = [0u8; 1200];
        let n = encode(data, &mut enc).expect("fits");
        assert!(n <= max_encoded_len(data.len()));
        assert!(!enc[..n].contains(&0), "no zero in {:?}", &enc[..n]);
        let mut dec = [0u8; 1200];
        let m = decode(&enc[..n], &mut dec).expect("decodes");
        assert_eq!(&dec[..m], data);
    }

    #[test]
    fn known_edges_round_trip() {
        round_trip(&[]);
        round_trip(&[0]);
        round_trip(&[0, 0]);
        round_trip(&[1, 2, 0, 3]);
        round_trip(&[0xFF; 254]);
        round_trip(&[0xFF; 255]);
        round_trip(&[7; 600]);
        let mut mixed = [0u8; 700];
        for (i, b) in mixed.iter_mut().enumerate() {
            *b = (i % 7) as u8;
        }
        round_trip(&mixed);
    }

    #[test]
    fn the_textbook_example_encodes_as_published() {
        let mut enc = [0u8; 8];
        let n = encode(&[0x11, 0x22, 0x00, 0x33], &mut enc).expect("fits");
        assert_eq!(&enc[..n], &[0x03, 0x11, 0x22, 0x02, 0x33]);
    }

    #[test]
    fn zeros_and_overruns_are_malformed() {
        let mut dec = [0u8; 16];
        assert_eq!(
            decode(&[0x03, 0x11, 0x00], &mut dec),
            Err(CobsError::Malformed)
        );
        assert_eq!(decode(&[0x05, 0x11], &mut dec), Err(CobsError::Malformed));
        assert_eq!(decode(&[0x00], &mut dec), Err(CobsError::Malformed));
        let mut small = [0u8; 1];
        assert_eq!(
            decode(&[0x03, 0x11, 0x22], &mut small),
            Err(CobsError::TooLong)
        );
    }
}
