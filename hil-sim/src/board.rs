//! The host board of the firmware core: a [`CanLink`] as the core's `CanBus + BusHealth`,
//! and a model flash that can be kept in a file.
//!
//! Bus-off on a host: vcan has no error counters and cannot go bus-off. Two things are
//! reported to the core as bus-off: the interface being down (`ENETDOWN` on send or
//! receive, e.g. after `ip link set vcan0 down`; recovered when frames flow again), and an
//! injected interval of bus time ([`LinkBus::inject_bus_off`]), during which the node
//! neither sends (frames stay queued in the core) nor hears anything (received frames are
//! discarded), exactly what a bus-off CAN controller does.
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use myogrip_can::link::{CanLink, LinkError};
use myogrip_firmware::controller::sim::SimFlash;
use myogrip_firmware::controller::{BusHealth, CanBus};
use myogrip_shared::protocol::RawFrame;

use crate::buslog::BusLog;

/// The controller's model flash: 16 KiB, 8-byte writes, 2 KiB pages (two 8 KiB slots), as
/// the firmware's host tests use.
pub type HostFlash = SimFlash<16384, 8, 2048>;

/// Why the host bus refused an operation (the core counts it by kind).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BusError(embedded_can::ErrorKind);

impl embedded_can::Error for BusError {
    fn kind(&self) -> embedded_can::ErrorKind {
        self.0
    }
}

/// A [`CanLink`] as the core's bus.
pub struct LinkBus<L> {
    link: L,
    rx: VecDeque<RawFrame>,
    now_us: u64,
    bus_off: Option<(u64, u64)>,
    link_down: bool,
    /// Frames sent and received, stamped with the core's clock (bus time).
    pub log: Option<BusLog>,
    /// Frames the core transmitted since the last [`LinkBus::take_sent`].
    sent: Vec<RawFrame>,
    /// Frames discarded while bus-off.
    pub lost_while_bus_off: u64,
}

impl<L: CanLink> LinkBus<L> {
    pub fn new(link: L) -> LinkBus<L> {
        LinkBus {
            link,
            rx: VecDeque::new(),
            now_us: 0,
            bus_off: None,
            link_down: false,
            log: None,
            sent: Vec::new(),
            lost_while_bus_off: 0,
        }
    }

    /// The core's time (bus time), for the injected bus-off and the log.
    pub fn set_now(&mut self, now_us: u64) {
        self.now_us = now_us;
    }

    /// Bus-off from `from_us` for `duration_us` of bus time.
    pub fn inject_bus_off(&mut self, from_us: u64, duration_us: u64) {
        self.bus_off = Some((from_us, from_us.saturating_add(duration_us)));
    }

    fn injected(&self) -> bool {
        self.bus_off
            .is_some_and(|(from, until)| (from..until).contains(&self.now_us))
    }

    /// True while the node can neither send nor receive.
    pub fn off(&self) -> bool {
        self.injected() || self.link_down
    }

    /// Waits up to `timeout` (wall) for a frame and queues it for the core; returns it.
    pub fn wait_frame(&mut self, timeout: Duration) -> Option<RawFrame> {
        if self.off() {
            return None;
        }
        match self.link.recv(timeout) {
            Ok(Some(frame)) => {
                self.log_frame(&frame);
                self.rx.push_back(frame);
                Some(frame)
            }
            Ok(None) => None,
            Err(LinkError::Down) => {
                self.link_down = true;
                None
            }
            Err(e) => {
                eprintln!("controller: CAN receive: {e}");
                None
            }
        }
    }

    /// The frames the core sent since the last call.
    pub fn take_sent(&mut self) -> Vec<RawFrame> {
        std::mem::take(&mut self.sent)
    }

    fn log_frame(&mut self, frame: &RawFrame) {
        let now = self.now_us;
        if let Some(log) = &mut self.log {
            log.frame(now, frame);
        }
    }
}

impl<L: CanLink> embedded_can::nb::Can for LinkBus<L> {
    type Frame = RawFrame;
    type Error = BusError;

    fn transmit(&mut self, frame: &RawFrame) -> nb::Result<Option<RawFrame>, BusError> {
        if self.off() {
            return Err(nb::Error::WouldBlock);
        }
        match self.link.send(frame) {
            Ok(()) => {
                self.log_frame(frame);
                self.sent.push(*frame);
                Ok(None)
            }
            Err(LinkError::Down) => {
                self.link_down = true;
                Err(nb::Error::WouldBlock)
            }
            Err(LinkError::Io(e)) if e.kind() == std::io::ErrorKind::WouldBlock => {
                // The socket's queue is full (ENOBUFS on a real interface): try later.
                Err(nb::Error::WouldBlock)
            }
            Err(_) => Err(nb::Error::Other(BusError(embedded_can::ErrorKind::Other))),
        }
    }

    fn receive(&mut self) -> nb::Result<RawFrame, BusError> {
        if self.injected() {
            // A bus-off controller hears nothing: what arrives is lost.
            while let Ok(Some(_)) = self.link.recv(Duration::ZERO) {
                self.lost_while_bus_off += 1;
            }
            return Err(nb::Error::WouldBlock);
        }
        if let Some(frame) = self.rx.pop_front() {
            return Ok(frame);
        }
        match self.link.recv(Duration::ZERO) {
            Ok(Some(frame)) => {
                self.link_down = false;
                self.log_frame(&frame);
                Ok(frame)
            }
            Ok(None) => Err(nb::Error::WouldBlock),
            Err(LinkError::Down) => {
                self.link_down = true;
                Err(nb::Error::WouldBlock)
            }
            Err(_) => Err(nb::Error::Other(BusError(embedded_can::ErrorKind::Other))),
        }
    }
}

impl<L: CanLink> BusHealth for LinkBus<L> {
    fn is_bus_off(&mut self) -> bool {
        if self.link_down && !self.injected() {
            // Probe: a frame (or a quiet but working socket) means the link is back.
            match self.link.recv(Duration::ZERO) {
                Ok(Some(frame)) => {
                    self.link_down = false;
                    self.log_frame(&frame);
                    self.rx.push_back(frame);
                }
                Ok(None) => self.link_down = false,
                Err(_) => {}
            }
        }
        self.off()
    }

    /// Nothing to start: an injected bus-off ends at its time, a down link when it is up.
    fn start_recovery(&mut self) {}
}

/// The core's bus must be a `CanBus`.
const _: fn() = || {
    fn is_bus<B: CanBus + BusHealth>() {}
    is_bus::<LinkBus<myogrip_can::link::MemoryLink>>();
};

/// A model store kept in a folder (`DIR/flash.bin`, the raw 16 KiB of both A/B slots), so
/// a flashed model survives a restart of the controller process.
pub struct FlashFile {
    path: PathBuf,
    saved: Vec<u8>,
}

impl FlashFile {
    /// Opens `dir/flash.bin` (erased flash if it does not exist) into `flash`.
    pub fn open(dir: &Path, flash: &mut HostFlash) -> anyhow::Result<FlashFile> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join("flash.bin");
        if path.exists() {
            let bytes =
                std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            let contents = flash.contents_mut();
            if bytes.len() != contents.len() {
                anyhow::bail!(
                    "{}: {} bytes, the model flash has {}",
                    path.display(),
                    bytes.len(),
                    contents.len()
                );
            }
            contents.copy_from_slice(&bytes);
        }
        Ok(FlashFile {
            path,
            saved: flash.contents().to_vec(),
        })
    }

    /// Writes the flash out if it changed since the last save.
    pub fn sync(&mut self, flash: &HostFlash) -> anyhow::Result<()> {
        if flash.contents()[..] != self.saved[..] {
            let tmp = self.path.with_extension("tmp");
            std::fs::write(&tmp, flash.contents())
                .with_context(|| format!("writing {}", tmp.display()))?;
            std::fs::rename(&tmp, &self.path)
                .with_context(|| format!("writing {}", self.path.display()))?;
            self.saved = flash.contents().to_vec();
        }
        Ok(())
    }
}
