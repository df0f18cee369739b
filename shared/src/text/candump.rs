//! can-utils' log format (`candump -l`, read by `canplayer`): one data frame a line,
//! `(seconds.micros) iface ID#DATA`, the ID as 3 hex digits (base) or 8 (extended), the
//! data as 0 to 8 hex bytes.

use core::fmt;

use embedded_can::Frame;

use super::number::{parse_hex, parse_hex_u32, parse_int};
use crate::protocol::RawFrame;

/// One parsed log line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CandumpLine<'a> {
    /// The stamp, µs.
    pub time_us: u64,
    /// The interface name (`can0`, `vcan0`).
    pub interface: &'a str,
    /// The data frame.
    pub frame: RawFrame,
}

/// What is wrong with a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum CandumpFault {
    /// Not three space-separated parts.
    Shape,
    /// The stamp is not `(seconds.micros)` with six decimals.
    Stamp,
    /// The ID is neither 3 nor 8 hex digits, or out of range.
    Id,
    /// The data is not 0 to 8 hex bytes.
    Data,
}

/// Why a line could not be read, with its 1-based number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct CandumpError {
    /// 1-based line.
    pub line: u32,
    /// What is wrong.
    pub fault: CandumpFault,
}

impl fmt::Display for CandumpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.fault {
            CandumpFault::Shape => "expected `(seconds.micros) iface ID#DATA`",
            CandumpFault::Stamp => "the time is not `(seconds.micros)` with 6 decimals",
            CandumpFault::Id => "the ID is neither a 3-digit base nor an 8-digit extended ID",
            CandumpFault::Data => "the data is not 0 to 8 hex bytes",
        };
        write!(f, "line {}: {what}", self.line)
    }
}

impl core::error::Error for CandumpError {}

/// Parses line `line` (1-based, for the error) of a log, e.g.
/// `(0000000000.010000) can0 100#111E97066C083D04`.
pub fn parse_line(text: &str, line: u32) -> Result<CandumpLine<'_>, CandumpError> {
    let err = |fault| CandumpError { line, fault };
    let mut parts = text.split_ascii_whitespace();
    let (Some(stamp), Some(interface), Some(frame), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return Err(err(CandumpFault::Shape));
    };
    let time_us = parse_stamp(stamp).ok_or(err(CandumpFault::Stamp))?;
    let (id, hex) = frame.split_once('#').ok_or(err(CandumpFault::Shape))?;
    let mut data = [0u8; 8];
    let len = parse_hex(hex, &mut data).ok_or(err(CandumpFault::Data))?;
    let raw = parse_hex_u32(id).ok_or(err(CandumpFault::Id))?;
    let frame = match id.len() {
        3 => u16::try_from(raw)
            .ok()
            .and_then(|id| RawFrame::standard(id, &data[..len])),
        8 => RawFrame::extended(raw, &data[..len]),
        _ => None,
    }
    .ok_or(err(CandumpFault::Id))?;
    Ok(CandumpLine {
        time_us,
        interface,
        frame,
    })
}

/// `(seconds.micros)` in µs.
fn parse_stamp(stamp: &str) -> Option<u64> {
    let (secs, micros) = stamp
        .strip_prefix('(')?
        .strip_suffix(')')?
        .split_once('.')?;
    if micros.len() != 6 || secs.starts_with(['+', '-']) || micros.starts_with(['+', '-']) {
        return None;
    }
    let secs = u64::try_from(parse_int(secs)?).ok()?;
    let micros = u64::try_from(parse_int(micros)?).ok()?;
    secs.checked_mul(1_000_000)?.checked_add(micros)
}

/// The frames of a whole log, numbered from line 1; blank lines are skipped.
pub fn lines(text: &str) -> impl Iterator<Item = Result<CandumpLine<'_>, CandumpError>> {
    super::csv::Lines::new(text)
        .filter(|(_, l)| !l.trim_ascii().is_empty())
        .map(|(n, l)| parse_line(l, n))
}

impl CandumpLine<'_> {
    /// The frame's data bytes.
    pub fn data(&self) -> &[u8] {
        self.frame.data()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_can::{Frame, Id};

    #[test]
    fn reads_base_and_extended_frames() {
        let l = parse_line("(0000000012.345678) vcan0 101#01ABff", 1).unwrap();
        assert_eq!(l.time_us, 12_345_678);
        assert_eq!(l.interface, "vcan0");
        assert_eq!(
            l.frame,
            RawFrame::standard(0x101, &[0x01, 0xAB, 0xFF]).unwrap()
        );
        let l = parse_line("(1.000000) can0 12345678#", 1).unwrap();
        assert_eq!(
            l.frame.id(),
            Id::Extended(embedded_can::ExtendedId::new(0x1234_5678).unwrap())
        );
        assert_eq!(l.data(), &[] as &[u8]);
    }

    #[test]
    fn bad_lines_name_their_line_and_fault() {
        use CandumpFault::*;
        for (bad, fault) in [
            ("", Shape),
            ("(1.000000) vcan0", Shape),
            ("(1.000000) vcan0 101#00 extra", Shape),
            ("(1.000000) vcan0 10100", Shape),
            ("1.000000 vcan0 101#00", Stamp),
            ("(1.00) vcan0 101#00", Stamp),
            ("(-1.000000) vcan0 101#00", Stamp),
            ("(1.000000) vcan0 101#0", Data),
            ("(1.000000) vcan0 101#GG", Data),
            ("(1.000000) vcan0 101#000000000000000000", Data),
            ("(1.000000) vcan0 1011#00", Id),
            ("(1.000000) vcan0 FFF#00", Id),
            ("(1.000000) vcan0 #00", Id),
        ] {
            assert_eq!(
                parse_line(bad, 7),
                Err(CandumpError { line: 7, fault }),
                "{bad:?}"
            );
        }
        let err = lines("(0.000001) can0 100#\n\n(0.000002) can0 100#0\n")
            .find_map(Result::err)
            .unwrap();
        assert_eq!(
            err,
            CandumpError {
                line: 3,
                fault: Data
            }
        );
        assert_eq!(
            std::format!("{err}"),
            "line 3: the data is not 0 to 8 hex bytes"
        );
    }
}
