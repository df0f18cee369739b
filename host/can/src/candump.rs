//! The candump log format of can-utils: `(seconds.micros) iface ID#DATA`, one frame a line,
//! base IDs as three hex digits, data as upper-case hex (`candump -l`, read by `canplayer`).
use std::fmt::Write;

use embedded_can::{Frame, Id};
use myogrip_shared::protocol::RawFrame;
use myogrip_shared::text::candump;

/// One log line (without the newline) for a data frame at `time_us`.
pub fn format_line(time_us: u64, iface: &str, frame: &RawFrame) -> String {
    let mut line = format!(
        "({:010}.{:06}) {iface} ",
        time_us / 1_000_000,
        time_us % 1_000_000
    );
    match frame.id() {
        Id::Standard(id) => write!(line, "{:03X}#", id.as_raw()),
        Id::Extended(id) => write!(line, "{:08X}#", id.as_raw()),
    }
    .expect("writing to a String cannot fail");
    for byte in frame.data() {
        write!(line, "{byte:02X}").expect("writing to a String cannot fail");
    }
    line
}

/// A parsed log line: time in µs, interface name, frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogLine {
    pub time_us: u64,
    pub iface: String,
    pub frame: RawFrame,
}

/// Parses line `line` (1-based, named in the error) of a candump log with shared's reader
/// ([`myogrip_shared::text::candump`]).
pub fn parse_line(text: &str, line: u32) -> anyhow::Result<LogLine> {
    let parsed = candump::parse_line(text, line)?;
    Ok(LogLine {
        time_us: parsed.time_us,
        iface: parsed.interface.to_owned(),
        frame: parsed.frame,
    })
}

/// Every frame of a log; blank lines are skipped, the first bad line is the error.
pub fn parse_log(text: &str) -> anyhow::Result<Vec<LogLine>> {
    candump::lines(text)
        .map(|line| {
            let parsed = line?;
            Ok(LogLine {
                time_us: parsed.time_us,
                iface: parsed.interface.to_owned(),
                frame: parsed.frame,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_like_candump_and_parses_back() {
        let frame = RawFrame::standard(0x101, &[0x01, 0xAB, 0xFF]).unwrap();
        let line = format_line(12_345_678, "vcan0", &frame);
        assert_eq!(line, "(0000000012.345678) vcan0 101#01ABFF");
        let parsed = parse_line(&line, 1).unwrap();
        assert_eq!(parsed.time_us, 12_345_678);
        assert_eq!(parsed.iface, "vcan0");
        assert_eq!(parsed.frame, frame);
        let ext = RawFrame::extended(0x1234_5678, &[]).unwrap();
        assert_eq!(
            parse_line(&format_line(0, "can0", &ext), 1).unwrap().frame,
            ext
        );
    }

    #[test]
    fn rejects_malformed_lines() {
        for bad in [
            "",
            "(1.000000) vcan0",
            "1.000000 vcan0 101#00",
            "(1.00) vcan0 101#00",
            "(1.000000) vcan0 101#0",
            "(1.000000) vcan0 1011#00",
            "(1.000000) vcan0 FFF#00",
            "(1.000000) vcan0 101#GG",
            "(1.000000) vcan0 101#000000000000000000",
        ] {
            assert!(parse_line(bad, 1).is_err(), "accepted {bad:?}");
        }
        let err = parse_log("(0.000001) can0 100#\n(0.000002) can0 1#00\n").unwrap_err();
        assert_eq!(
            err.to_string(),
            "line 2: the ID is neither a 3-digit base nor an 8-digit extended ID"
        );
    }
}
