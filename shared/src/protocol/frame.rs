//! [`RawFrame`]: a minimal `embedded_can::Frame` for tests and tools.

use embedded_can::{ExtendedId, Frame, Id, StandardId};

/// A classic CAN frame: base or extended ID, data or remote, up to 8 bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RawFrame {
    id: Id,
    remote: bool,
    dlc: u8,
    /// Bytes past `dlc` (and all bytes of a remote frame) are 0.
    data: [u8; 8],
}

impl Default for RawFrame {
    /// An empty data frame with ID 0.
    fn default() -> Self {
        RawFrame {
            id: Id::Standard(StandardId::ZERO),
            remote: false,
            dlc: 0,
            data: [0; 8],
        }
    }
}

impl RawFrame {
    /// A base-ID data frame; `None` if `id > 0x7FF` or `data` is longer than 8 bytes.
    pub fn standard(id: u16, data: &[u8]) -> Option<RawFrame> {
        Frame::new(StandardId::new(id)?, data)
    }

    /// An extended-ID data frame; `None` if `id ≥ 2^29` or `data` is longer than 8 bytes.
    pub fn extended(id: u32, data: &[u8]) -> Option<RawFrame> {
        Frame::new(ExtendedId::new(id)?, data)
    }

    /// The ID as a number (without telling base from extended).
    pub fn raw_id(&self) -> u32 {
        match self.id {
            Id::Standard(id) => u32::from(id.as_raw()),
            Id::Extended(id) => id.as_raw(),
        }
    }
}

impl Frame for RawFrame {
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        let dlc = u8::try_from(data.len()).ok().filter(|&n| n <= 8)?;
        // Eight bytes (most frames) as one fixed-size copy; shorter ones byte by byte.
        let bytes = match <[u8; 8]>::try_from(data) {
            Ok(full) => full,
            Err(_) => {
                let mut bytes = [0u8; 8];
                for (dst, src) in bytes.iter_mut().zip(data) {
                    *dst = *src;
                }
                bytes
            }
        };
        Some(RawFrame {
            id: id.into(),
            remote: false,
            dlc,
            data: bytes,
        })
    }

    fn new_remote(id: impl Into<Id>, dlc: usize) -> Option<Self> {
        let dlc = u8::try_from(dlc).ok().filter(|&n| n <= 8)?;
        Some(RawFrame {
            id: id.into(),
            remote: true,
            dlc,
            data: [0; 8],
        })
    }

    fn is_extended(&self) -> bool {
        matches!(self.id, Id::Extended(_))
    }

    fn is_remote_frame(&self) -> bool {
        self.remote
    }

    fn id(&self) -> Id {
        self.id
    }

    fn dlc(&self) -> usize {
        usize::from(self.dlc)
    }

    fn data(&self) -> &[u8] {
        let len = if self.remote {
            0
        } else {
            usize::from(self.dlc)
        };
        // len ≤ 8 by construction; `get` keeps that from ever mattering.
        self.data.get(..len).unwrap_or(&[])
    }
}

#[cfg(feature = "defmt")]
impl defmt::Format for RawFrame {
    fn format(&self, f: defmt::Formatter) {
        defmt::write!(
            f,
            "RawFrame {{ id: {=u32:#x}, extended: {=bool}, remote: {=bool}, data: {=[u8]:x} }}",
            self.raw_id(),
            self.is_extended(),
            self.remote,
            self.data()
        );
    }
}
