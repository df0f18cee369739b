//! The integer CSV files of `shared/vectors/`, read in `no_std` straight from the image
//! (`include_str!`): a header line, then rows of comma-separated decimal integers.

/// Why a row could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, defmt::Format)]
pub enum CsvError {
    /// Fewer fields than the caller expects.
    TooFewFields { line: u32 },
    /// More fields than the caller expects.
    TooManyFields { line: u32 },
    /// A field that is not a decimal integer fitting `i64`.
    NotANumber { line: u32, field: u16 },
}

/// The data rows of a CSV text (its header line skipped), with their 1-based line numbers.
pub struct Rows<'a> {
    lines: core::str::Lines<'a>,
    line: u32,
}

impl<'a> Rows<'a> {
    pub fn new(text: &'a str) -> Rows<'a> {
        let mut lines = text.lines();
        lines.next(); // the header
        Rows { lines, line: 1 }
    }

    /// The next row parsed into exactly `N` integers; `None` at the end of the text.
    pub fn next_row<const N: usize>(&mut self) -> Option<Result<[i64; N], CsvError>> {
        let (line, text) = self.next_line()?;
        Some(parse_row(text, line))
    }

    /// The next row unparsed, with its line number; `None` at the end of the text.
    pub fn next_line(&mut self) -> Option<(u32, &'a str)> {
        let text = self.lines.next()?;
        self.line = self.line.saturating_add(1);
        Some((self.line, text))
    }

    /// The line number of the row returned last.
    pub fn line(&self) -> u32 {
        self.line
    }
}

/// One row of exactly `N` integers; `line` only labels errors.
pub fn parse_row<const N: usize>(text: &str, line: u32) -> Result<[i64; N], CsvError> {
    let mut out = [0i64; N];
    let mut fields = text.split(',');
    for (i, slot) in out.iter_mut().enumerate() {
        let field = fields.next().ok_or(CsvError::TooFewFields { line })?;
        *slot = parse_int(field).ok_or(CsvError::NotANumber {
            line,
            field: u16::try_from(i).unwrap_or(u16::MAX),
        })?;
    }
    if fields.next().is_some() {
        return Err(CsvError::TooManyFields { line });
    }
    Ok(out)
}

/// A decimal integer with an optional sign; `None` on anything else or overflow.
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
        value = value.checked_mul(10)?.checked_sub(digit)?; // negative: reaches i64::MIN
    }
    if negative {
        Some(value)
    } else {
        value.checked_neg()
    }
}

/// Parses `hex` (an even number of hex digits) into `out`; returns the byte count.
pub fn parse_hex(hex: &str, out: &mut [u8]) -> Option<usize> {
    let digits = hex.as_bytes();
    if digits.len() % 2 != 0 || digits.len() / 2 > out.len() {
        return None;
    }
    for (dst, pair) in out.iter_mut().zip(digits.chunks_exact(2)) {
        *dst = (hex_digit(pair[0])? << 4) | hex_digit(pair[1])?;
    }
    Some(digits.len() / 2)
}

fn hex_digit(d: u8) -> Option<u8> {
    match d {
        b'0'..=b'9' => Some(d - b'0'),
        b'a'..=b'f' => Some(d - b'a' + 10),
        b'A'..=b'F' => Some(d - b'A' + 10),
        _ => None,
    }
}

/// One line of `frames.log` (candump log format, standard IDs, data frames).
#[derive(Clone, Copy, Debug, PartialEq, Eq, defmt::Format)]
pub struct CandumpLine<'a> {
    /// The stamp in µs.
    pub time_us: u64,
    pub interface: &'a str,
    pub id: u16,
    pub len: usize,
    pub data: [u8; 8],
}

/// Parses `(0000000000.010000) can0 100#111E97066C083D04`; `None` if malformed.
pub fn parse_candump(line: &str) -> Option<CandumpLine<'_>> {
    let mut parts = line.split(' ');
    let stamp = parts.next()?.strip_prefix('(')?.strip_suffix(')')?;
    let interface = parts.next()?;
    let frame = parts.next()?;
    if parts.next().is_some() {
        return None;
    }
    let (secs, micros) = stamp.split_once('.')?;
    if micros.len() != 6 {
        return None;
    }
    let secs = u64::try_from(parse_int(secs)?).ok()?;
    let micros = u64::try_from(parse_int(micros)?).ok()?;
    let time_us = secs.checked_mul(1_000_000)?.checked_add(micros)?;
    let (id, hex) = frame.split_once('#')?;
    if id.len() != 3 {
        return None;
    }
    let mut id_bytes = [0u8; 2];
    let padded = [b'0', id.as_bytes()[0], id.as_bytes()[1], id.as_bytes()[2]];
    parse_hex(core::str::from_utf8(&padded).ok()?, &mut id_bytes)?;
    let mut data = [0u8; 8];
    let len = parse_hex(hex, &mut data)?;
    Some(CandumpLine {
        time_us,
        interface,
        id: u16::from_be_bytes(id_bytes),
        len,
        data,
    })
}
