//! Integers in decimal and bytes in hex, without `core`'s `FromStr` (whose error type and
//! accepted forms differ by integer type).

/// A decimal integer with an optional `+`/`-` sign; `None` on anything else or overflow.
pub fn parse_int(field: &str) -> Option<i64> {
    let (negative, digits) = match field.as_bytes() {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        all => (false, all),
    };
    if digits.is_empty() {
        return None;
    }
    let mut value = 0i64;
    for &d in digits {
        let digit = match d {
            b'0'..=b'9' => i64::from(d - b'0'),
            _ => return None,
        };
        // Accumulated negative so that i64::MIN is reachable.
        value = value.checked_mul(10)?.checked_sub(digit)?;
    }
    if negative {
        Some(value)
    } else {
        value.checked_neg()
    }
}

/// Parses `hex` (an even number of hex digits, either case) into the front of `out`;
/// returns the byte count, `None` if a digit is not hex, the count is odd or `out` is short.
pub fn parse_hex(hex: &str, out: &mut [u8]) -> Option<usize> {
    let digits = hex.as_bytes();
    if !digits.len().is_multiple_of(2) || digits.len() / 2 > out.len() {
        return None;
    }
    for (dst, pair) in out.iter_mut().zip(digits.chunks_exact(2)) {
        *dst = (hex_digit(pair[0])? << 4) | hex_digit(pair[1])?;
    }
    Some(digits.len() / 2)
}

/// A hex number of 1 to 8 digits.
pub(super) fn parse_hex_u32(hex: &str) -> Option<u32> {
    if hex.is_empty() || hex.len() > 8 {
        return None;
    }
    hex.bytes()
        .try_fold(0u32, |acc, d| Some((acc << 4) | u32::from(hex_digit(d)?)))
}

fn hex_digit(d: u8) -> Option<u8> {
    match d {
        b'0'..=b'9' => Some(d - b'0'),
        b'a'..=b'f' => Some(d - b'a' + 10),
        b'A'..=b'F' => Some(d - b'A' + 10),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers_reach_both_ends_and_refuse_the_rest() {
        assert_eq!(parse_int("0"), Some(0));
        assert_eq!(parse_int("+17"), Some(17));
        assert_eq!(parse_int("-8192"), Some(-8192));
        assert_eq!(parse_int("-9223372036854775808"), Some(i64::MIN));
        assert_eq!(parse_int("9223372036854775807"), Some(i64::MAX));
        for bad in [
            "",
            "-",
            "+",
            "9223372036854775808",
            "1.0",
            " 1",
            "1e3",
            "0x10",
        ] {
            assert_eq!(parse_int(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn hex_bytes_and_words() {
        let mut out = [0u8; 8];
        assert_eq!(parse_hex("01abFF", &mut out), Some(3));
        assert_eq!(out[..3], [0x01, 0xAB, 0xFF]);
        assert_eq!(parse_hex("", &mut out), Some(0));
        assert_eq!(parse_hex("0", &mut out), None);
        assert_eq!(parse_hex("GG", &mut out), None);
        assert_eq!(parse_hex("000000000000000000", &mut out), None);
        assert_eq!(parse_hex_u32("1234abcd"), Some(0x1234_ABCD));
        assert_eq!(parse_hex_u32(""), None);
        assert_eq!(parse_hex_u32("123456789"), None);
    }
}
