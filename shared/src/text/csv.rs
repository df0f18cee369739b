//! Comma-separated text: one record a line, fields split at every `,` and trimmed of
//! surrounding ASCII whitespace (so `\r\n` line ends and `1, 2` both read). No quoting: every
//! file the repository reads holds numbers and plain names.
//!
//! [`Lines`] numbers a text's lines, [`Fields`] reads one line's fields in order, and
//! [`Rows`] is the common case of a header line followed by rows of integers.

use core::fmt;

use super::number::parse_int;

/// Why a line could not be read; every variant names the 1-based line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum CsvError {
    /// The line ended after `found` fields, before the one the reader asked for.
    TooFewFields {
        /// 1-based line.
        line: u32,
        /// Fields the line has.
        found: u16,
    },
    /// The line has more than the `expected` fields.
    TooManyFields {
        /// 1-based line.
        line: u32,
        /// Fields the reader takes.
        expected: u16,
    },
    /// A field is not a number of the wanted kind (decimal integer or float).
    NotANumber {
        /// 1-based line.
        line: u32,
        /// 1-based field.
        column: u16,
    },
    /// A field is an integer outside the wanted type's range.
    OutOfRange {
        /// 1-based line.
        line: u32,
        /// 1-based field.
        column: u16,
    },
    /// The text has no header line.
    Empty,
}

impl CsvError {
    /// The 1-based line of the error (0 for [`CsvError::Empty`]).
    pub const fn line(&self) -> u32 {
        match *self {
            CsvError::TooFewFields { line, .. }
            | CsvError::TooManyFields { line, .. }
            | CsvError::NotANumber { line, .. }
            | CsvError::OutOfRange { line, .. } => line,
            CsvError::Empty => 0,
        }
    }
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            CsvError::TooFewFields { line, found } => {
                write!(f, "line {line}: only {found} fields")
            }
            CsvError::TooManyFields { line, expected } => {
                write!(f, "line {line}: more than {expected} fields")
            }
            CsvError::NotANumber { line, column } => {
                write!(f, "line {line}, field {column}: not a number")
            }
            CsvError::OutOfRange { line, column } => {
                write!(f, "line {line}, field {column}: out of range")
            }
            CsvError::Empty => write!(f, "no header line"),
        }
    }
}

impl core::error::Error for CsvError {}

/// The lines of a text with their 1-based numbers (`str::lines`: `\n` or `\r\n` ends).
#[derive(Clone, Debug)]
pub struct Lines<'a> {
    lines: core::str::Lines<'a>,
    line: u32,
}

impl<'a> Lines<'a> {
    /// The lines of `text`, from line 1.
    pub fn new(text: &'a str) -> Lines<'a> {
        Lines {
            lines: text.lines(),
            line: 0,
        }
    }

    /// The number of the line returned last (0 before the first).
    pub fn line(&self) -> u32 {
        self.line
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (u32, &'a str);

    fn next(&mut self) -> Option<(u32, &'a str)> {
        let text = self.lines.next()?;
        self.line = self.line.saturating_add(1);
        Some((self.line, text))
    }
}

/// The fields of one line, read front to back; `line` labels every error.
#[derive(Clone, Debug)]
pub struct Fields<'a> {
    rest: Option<&'a str>,
    line: u32,
    taken: u16,
}

impl<'a> Fields<'a> {
    /// The fields of `text`, line `line`. An empty line has one empty field.
    pub fn new(text: &'a str, line: u32) -> Fields<'a> {
        Fields {
            rest: Some(text),
            line,
            taken: 0,
        }
    }

    /// The line number errors carry.
    pub fn line(&self) -> u32 {
        self.line
    }

    /// Fields read so far; the 1-based column of the last one read.
    pub fn taken(&self) -> u16 {
        self.taken
    }

    /// The next field, trimmed; `None` past the last.
    pub fn next_field(&mut self) -> Option<&'a str> {
        let rest = self.rest?;
        let (field, rest) = match rest.split_once(',') {
            Some((field, rest)) => (field, Some(rest)),
            None => (rest, None),
        };
        self.rest = rest;
        self.taken = self.taken.saturating_add(1);
        Some(field.trim_ascii())
    }

    /// The next field, trimmed; an error if the line has no more.
    pub fn next_str(&mut self) -> Result<&'a str, CsvError> {
        self.next_field().ok_or(CsvError::TooFewFields {
            line: self.line,
            found: self.taken,
        })
    }

    /// The next field as a decimal integer of type `T`.
    pub fn next_int<T: TryFrom<i64>>(&mut self) -> Result<T, CsvError> {
        let field = self.next_str()?;
        let value = parse_int(field).ok_or(self.not_a_number())?;
        T::try_from(value).map_err(|_| CsvError::OutOfRange {
            line: self.line,
            column: self.taken,
        })
    }

    /// The next field as an `f32` (any form `core` parses: `1`, `-0.25`, `1e-7`, `inf`, `NaN`).
    pub fn next_f32(&mut self) -> Result<f32, CsvError> {
        let field = self.next_str()?;
        field.parse().map_err(|_| self.not_a_number())
    }

    /// The next field as an `f64`.
    pub fn next_f64(&mut self) -> Result<f64, CsvError> {
        let field = self.next_str()?;
        field.parse().map_err(|_| self.not_a_number())
    }

    /// The next `N` fields as integers of type `T`.
    pub fn next_ints<T: TryFrom<i64> + Copy + Default, const N: usize>(
        &mut self,
    ) -> Result<[T; N], CsvError> {
        let mut out = [T::default(); N];
        for slot in &mut out {
            *slot = self.next_int()?;
        }
        Ok(out)
    }

    /// Succeeds if every field has been read.
    pub fn finish(mut self) -> Result<(), CsvError> {
        let expected = self.taken;
        match self.next_field() {
            None => Ok(()),
            Some(_) => Err(CsvError::TooManyFields {
                line: self.line,
                expected,
            }),
        }
    }

    fn not_a_number(&self) -> CsvError {
        CsvError::NotANumber {
            line: self.line,
            column: self.taken,
        }
    }
}

/// The remaining fields, trimmed.
impl<'a> Iterator for Fields<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        self.next_field()
    }
}

/// One line of exactly `N` integers; `line` labels errors.
pub fn parse_row<const N: usize>(text: &str, line: u32) -> Result<[i64; N], CsvError> {
    let mut fields = Fields::new(text, line);
    let row = fields.next_ints()?;
    fields.finish()?;
    Ok(row)
}

/// The data rows of a text whose first line is a header, with their line numbers.
#[derive(Clone, Debug)]
pub struct Rows<'a> {
    lines: Lines<'a>,
    header: Option<&'a str>,
}

impl<'a> Rows<'a> {
    /// The rows of `text` after its header line.
    pub fn new(text: &'a str) -> Rows<'a> {
        let mut lines = Lines::new(text);
        let header = lines.next().map(|(_, header)| header);
        Rows { lines, header }
    }

    /// The header line; [`CsvError::Empty`] for an empty text.
    pub fn header(&self) -> Result<&'a str, CsvError> {
        self.header.ok_or(CsvError::Empty)
    }

    /// The next row as exactly `N` integers; `None` at the end of the text.
    pub fn next_row<const N: usize>(&mut self) -> Option<Result<[i64; N], CsvError>> {
        let (line, text) = self.lines.next()?;
        Some(parse_row(text, line))
    }

    /// The next row's fields; `None` at the end of the text.
    pub fn next_fields(&mut self) -> Option<Fields<'a>> {
        let (line, text) = self.lines.next()?;
        Some(Fields::new(text, line))
    }

    /// The next row unparsed, with its line number; `None` at the end of the text.
    pub fn next_line(&mut self) -> Option<(u32, &'a str)> {
        self.lines.next()
    }

    /// The line number of the row returned last (1, the header's, before the first).
    pub fn line(&self) -> u32 {
        self.lines.line()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_skip_the_header_and_number_the_lines() {
        let mut rows = Rows::new("a,b\n1,-2\r\n 3 , 4\n");
        assert_eq!(rows.header(), Ok("a,b"));
        assert_eq!(rows.next_row::<2>(), Some(Ok([1, -2])));
        assert_eq!(rows.line(), 2);
        assert_eq!(rows.next_row::<2>(), Some(Ok([3, 4])));
        assert_eq!(rows.next_row::<2>(), None);
        assert_eq!(Rows::new("").header(), Err(CsvError::Empty));
    }

    #[test]
    fn bad_input_names_its_line_and_field() {
        let text = "h0,h1,h2\n1,2,3\n4,x,6\n7,8\n9,10,11,12\n";
        let mut rows = Rows::new(text);
        assert_eq!(rows.next_row::<3>(), Some(Ok([1, 2, 3])));
        let err = rows.next_row::<3>().unwrap().unwrap_err();
        assert_eq!(err, CsvError::NotANumber { line: 3, column: 2 });
        assert_eq!(std::format!("{err}"), "line 3, field 2: not a number");
        let err = rows.next_row::<3>().unwrap().unwrap_err();
        assert_eq!(err, CsvError::TooFewFields { line: 4, found: 2 });
        assert_eq!(std::format!("{err}"), "line 4: only 2 fields");
        let err = rows.next_row::<3>().unwrap().unwrap_err();
        assert_eq!(
            err,
            CsvError::TooManyFields {
                line: 5,
                expected: 3
            }
        );
        assert_eq!(std::format!("{err}"), "line 5: more than 3 fields");
        assert_eq!(err.line(), 5);
    }

    #[test]
    fn typed_fields_check_their_range() {
        let mut f = Fields::new("70000,-1,0.1,1e-7,,grasp", 9);
        assert_eq!(
            f.clone().next_int::<i16>(),
            Err(CsvError::OutOfRange { line: 9, column: 1 })
        );
        assert_eq!(f.next_int::<i32>(), Ok(70000));
        assert_eq!(
            f.clone().next_int::<u8>(),
            Err(CsvError::OutOfRange { line: 9, column: 2 })
        );
        assert_eq!(f.next_int::<i8>(), Ok(-1));
        assert_eq!(f.next_f32(), Ok(0.1));
        assert_eq!(f.next_f64(), Ok(1e-7));
        assert_eq!(f.next_str(), Ok(""));
        assert_eq!(f.next_str(), Ok("grasp"));
        assert_eq!(
            f.next_str(),
            Err(CsvError::TooFewFields { line: 9, found: 6 })
        );
    }

    #[test]
    fn floats_read_back_bit_for_bit() {
        for x in [0.1f32, -1.0 / 3.0, f32::MIN_POSITIVE, 1e-7, f32::MAX] {
            let text = std::format!("{x}");
            assert_eq!(
                Fields::new(&text, 1).next_f32().unwrap().to_bits(),
                x.to_bits()
            );
        }
    }
}
