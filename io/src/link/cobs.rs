//! COBS (consistent overhead byte stuffing): a frame with no zero byte in
//! it, so a zero can only be the delimiter. Slices in, slices out, no
//! allocation.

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
    let mut code_at = 0usize;
    let mut out = 1usize;
    let mut code = 1u8;
    for &b in src {
        if b == 0 {
            *dst.get_mut(code_at).ok_or(CobsError::TooLong)? = code;
            code_at = out;
            out += 1;
            code = 1;
        } else {
            *dst.get_mut(out).ok_or(CobsError::TooLong)? = b;
            out += 1;
            code += 1;
            if code == 0xFF {
                *dst.get_mut(code_at).ok_or(CobsError::TooLong)? = code;
                code_at = out;
                out += 1;
                code = 1;
            }
        }
    }
    *dst.get_mut(code_at).ok_or(CobsError::TooLong)? = code;
    Ok(out)
}

/// Decodes one frame (without its delimiter) into `dst`; returns the
/// decoded length.
pub fn decode(src: &[u8], dst: &mut [u8]) -> Result<usize, CobsError> {
    let mut i = 0usize;
    let mut out = 0usize;
    while i < src.len() {
        let code = src[i];
        if code == 0 {
            return Err(CobsError::Malformed);
        }
        let run = usize::from(code) - 1;
        let end = i + 1 + run;
        if end > src.len() {
            return Err(CobsError::Malformed);
        }
        for &b in &src[i + 1..end] {
            if b == 0 {
                return Err(CobsError::Malformed);
            }
            *dst.get_mut(out).ok_or(CobsError::TooLong)? = b;
            out += 1;
        }
        i = end;
        // A full run (code 0xFF) carries no implied zero; the last run none.
        if code != 0xFF && i < src.len() {
            *dst.get_mut(out).ok_or(CobsError::TooLong)? = 0;
            out += 1;
        }
    }
    Ok(out)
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
