//! The candump log format of can-utils: `(seconds.micros) iface ID#DATA`, one frame a line,
//! base IDs as three hex digits, data as upper-case hex (`candump -l`, read by `canplayer`).
use std::fmt::Write;

use anyhow::{Context, bail};
use embedded_can::{Frame, Id};
use myogrip_shared::protocol::RawFrame;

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

/// Parses one data-frame line of a candump log.
pub fn parse_line(line: &str) -> anyhow::Result<LogLine> {
    let mut parts = line.split_whitespace();
    let (Some(time), Some(iface), Some(frame), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        bail!("expected `(time) iface ID#DATA`");
    };
    let time = time
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .context("time is not in parentheses")?;
    let (secs, micros) = time.split_once('.').context("time has no `.`")?;
    if micros.len() != 6 {
        bail!("time `{time}` does not have 6 decimals");
    }
    let time_us = secs
        .parse::<u64>()
        .ok()
        .zip(micros.parse::<u64>().ok())
        .and_then(|(s, us)| s.checked_mul(1_000_000)?.checked_add(us))
        .with_context(|| format!("time `{time}` is not a number"))?;
    let (id, data) = frame.split_once('#').context("frame has no `#`")?;
    if data.len() % 2 != 0 || data.len() > 16 {
        bail!("data `{data}` is not 0 to 8 hex bytes");
    }
    let bytes = (0..data.len() / 2)
        .map(|i| u8::from_str_radix(&data[2 * i..2 * i + 2], 16))
        .collect::<Result<Vec<u8>, _>>()
        .with_context(|| format!("data `{data}` is not hex"))?;
    let raw = u32::from_str_radix(id, 16).with_context(|| format!("ID `{id}` is not hex"))?;
    let frame = match id.len() {
        3 => u16::try_from(raw)
            .ok()
            .and_then(|id| RawFrame::standard(id, &bytes)),
        8 => RawFrame::extended(raw, &bytes),
        _ => None,
    }
    .with_context(|| format!("ID `{id}` is neither a 3-digit base nor an 8-digit extended ID"))?;
    Ok(LogLine {
        time_us,
        iface: iface.to_owned(),
        frame,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_like_candump_and_parses_back() {
        let frame = RawFrame::standard(0x101, &[0x01, 0xAB, 0xFF]).unwrap();
        let line = format_line(12_345_678, "vcan0", &frame);
        assert_eq!(line, "(0000000012.345678) vcan0 101#01ABFF");
        let parsed = parse_line(&line).unwrap();
        assert_eq!(parsed.time_us, 12_345_678);
        assert_eq!(parsed.iface, "vcan0");
        assert_eq!(parsed.frame, frame);
        let ext = RawFrame::extended(0x1234_5678, &[]).unwrap();
        assert_eq!(
            parse_line(&format_line(0, "can0", &ext)).unwrap().frame,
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
            assert!(parse_line(bad).is_err(), "accepted {bad:?}");
        }
    }
}
