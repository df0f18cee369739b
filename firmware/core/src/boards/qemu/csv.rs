//! The CSV and candump files of `shared/vectors/`, read in `no_std` straight from the image
//! (`include_str!`) by shared's one reader ([`myogrip_shared::text`]). The QEMU tests
//! compare base-ID frames by their raw ID and bytes, so [`parse_candump`] gives them that
//! form.

use embedded_can::{Frame, Id};
pub use myogrip_shared::text::csv::{CsvError, Rows, parse_row};
pub use myogrip_shared::text::{parse_hex, parse_int};

/// One line of `frames.log` with a base ID.
#[derive(Clone, Copy, Debug, PartialEq, Eq, defmt::Format)]
pub struct CandumpLine<'a> {
    /// The stamp in µs.
    pub time_us: u64,
    pub interface: &'a str,
    pub id: u16,
    pub len: usize,
    pub data: [u8; 8],
}

/// Parses `(0000000000.010000) can0 100#111E97066C083D04`; `None` if malformed or
/// extended.
pub fn parse_candump(line: &str) -> Option<CandumpLine<'_>> {
    let parsed = myogrip_shared::text::candump::parse_line(line, 0).ok()?;
    let Id::Standard(id) = parsed.frame.id() else {
        return None;
    };
    let mut data = [0u8; 8];
    let len = parsed.frame.data().len();
    data[..len].copy_from_slice(parsed.frame.data());
    Some(CandumpLine {
        time_us: parsed.time_us,
        interface: parsed.interface,
        id: id.as_raw(),
        len,
        data,
    })
}
