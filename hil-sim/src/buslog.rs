//! A bus log in candump's `-l` format (`(seconds.micros) iface ID#DATA`), written with
//! `myogrip_can::candump` so `canplayer`, `log2asc` and the replay read it.
use std::io::Write;
use std::path::Path;

use anyhow::Context;
use myogrip_shared::protocol::RawFrame;

pub struct BusLog {
    out: std::io::BufWriter<std::fs::File>,
    iface: String,
}

impl BusLog {
    pub fn create(path: &Path, iface: &str) -> anyhow::Result<BusLog> {
        let file =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        Ok(BusLog {
            out: std::io::BufWriter::new(file),
            iface: iface.to_owned(),
        })
    }

    /// One frame at `time_us`. A failed write is reported once per call and not fatal: the
    /// log is a diagnostic, the bus goes on.
    pub fn frame(&mut self, time_us: u64, frame: &RawFrame) {
        let line = myogrip_can::candump::format_line(time_us, &self.iface, frame);
        if let Err(e) = writeln!(self.out, "{line}") {
            eprintln!("bus log: {e}");
        }
    }

    pub fn flush(&mut self) {
        if let Err(e) = self.out.flush() {
            eprintln!("bus log: {e}");
        }
    }
}

impl Drop for BusLog {
    fn drop(&mut self) {
        self.flush();
    }
}
