//! The fixed 12-byte header in front of the body.

use super::{
    CRC_LEN, FORMAT_VERSION, FORMAT_VERSION_V1, FORMAT_VERSION_V2, HEADER_LEN, MAGIC,
    MAX_BODY_BYTES, ModelError, SIGNATURE_BLOCK_LEN,
};

/// The header's fields after the magic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Header {
    /// Format version, bytes `[4..6]` ([`FORMAT_VERSION`]; [`FORMAT_VERSION_V1`] and
    /// [`FORMAT_VERSION_V2`] are read with the `read-v1` feature).
    pub version: u16,
    /// Flags, bytes `[6..8]`: none are defined, so 0 in every accepted file.
    pub flags: u16,
    /// Body length in bytes, bytes `[8..12]`; at most [`MAX_BODY_BYTES`] in every accepted
    /// file.
    pub body_len: u32,
}

impl Header {
    /// The header of a current-version file with a body of `body_len` bytes.
    pub const fn new(body_len: u32) -> Header {
        Header {
            version: FORMAT_VERSION,
            flags: 0,
            body_len,
        }
    }

    /// Length of the whole file this header announces. Only meaningful for a header that
    /// [`Header::parse`] accepted (its body length is bounded, so this cannot overflow).
    pub const fn total_len(&self) -> usize {
        self.crc_end() + self.signature_len()
    }

    /// End of the CRC: where the signature block starts (version 3) or the file ends.
    pub const fn crc_end(&self) -> usize {
        HEADER_LEN + self.body_len as usize + CRC_LEN
    }

    /// Bytes of the signature block: [`SIGNATURE_BLOCK_LEN`] from version 3 on, none
    /// before (such a file is unsigned).
    pub const fn signature_len(&self) -> usize {
        if self.version >= FORMAT_VERSION {
            SIGNATURE_BLOCK_LEN
        } else {
            0
        }
    }

    /// Checks a whole file's length, `size` bytes, against [`Header::total_len`]: shorter is
    /// [`ModelError::Truncated`], longer [`ModelError::TrailingBytes`]. For a header that
    /// [`Header::parse`] accepted; the decoder and a device receiving a file piecewise (which
    /// knows the size before the bytes) both check with it.
    pub fn check_len(&self, size: usize) -> Result<(), ModelError> {
        let total = self.total_len();
        if size < total {
            return Err(ModelError::Truncated {
                need: total,
                have: size,
            });
        }
        if size > total {
            return Err(ModelError::TrailingBytes {
                expected: total,
                have: size,
            });
        }
        Ok(())
    }

    /// The wire bytes.
    pub fn to_bytes(&self) -> [u8; HEADER_LEN] {
        let mut out = [0u8; HEADER_LEN];
        out[0..4].copy_from_slice(&MAGIC);
        out[4..6].copy_from_slice(&self.version.to_le_bytes());
        out[6..8].copy_from_slice(&self.flags.to_le_bytes());
        out[8..12].copy_from_slice(&self.body_len.to_le_bytes());
        out
    }

    /// Reads and checks the header at the start of `bytes` (which may hold the whole file
    /// or just its beginning). Order: magic on whatever prefix exists (a foreign file is
    /// named as such even when short), then length, version, flags, body size limit.
    pub fn parse(bytes: &[u8]) -> Result<Header, ModelError> {
        let mut found = [0u8; 4];
        for (dst, src) in found.iter_mut().zip(bytes) {
            *dst = *src;
        }
        let available = bytes.len().min(MAGIC.len());
        if found[..available] != MAGIC[..available] {
            return Err(ModelError::BadMagic { found });
        }
        let Some(fixed) = bytes.first_chunk::<HEADER_LEN>() else {
            return Err(ModelError::Truncated {
                need: HEADER_LEN,
                have: bytes.len(),
            });
        };
        let version = u16::from_le_bytes([fixed[4], fixed[5]]);
        let readable = version == FORMAT_VERSION
            || (cfg!(feature = "read-v1")
                && (version == FORMAT_VERSION_V1 || version == FORMAT_VERSION_V2));
        if !readable {
            return Err(ModelError::UnsupportedVersion { found: version });
        }
        let flags = u16::from_le_bytes([fixed[6], fixed[7]]);
        if flags != 0 {
            return Err(ModelError::UnsupportedFlags { found: flags });
        }
        let body_len = u32::from_le_bytes([fixed[8], fixed[9], fixed[10], fixed[11]]);
        if usize::try_from(body_len).map_or(true, |n| n > MAX_BODY_BYTES) {
            return Err(ModelError::TooLarge {
                body_len,
                max: MAX_BODY_BYTES as u32,
            });
        }
        Ok(Header {
            version,
            flags,
            body_len,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_len_accepts_only_the_announced_length() {
        let header = Header::new(203);
        let total = HEADER_LEN + 203 + CRC_LEN + SIGNATURE_BLOCK_LEN;
        assert_eq!(header.check_len(total), Ok(()));
        assert_eq!(
            header.check_len(total - 1),
            Err(ModelError::Truncated {
                need: total,
                have: total - 1
            })
        );
        assert_eq!(
            header.check_len(total + 1),
            Err(ModelError::TrailingBytes {
                expected: total,
                have: total + 1
            })
        );
        assert_eq!(
            header.check_len(0),
            Err(ModelError::Truncated {
                need: total,
                have: 0
            })
        );
        assert_eq!(
            header.check_len(usize::MAX),
            Err(ModelError::TrailingBytes {
                expected: total,
                have: usize::MAX
            })
        );
        // An empty body: the file is header, CRC and signature block only.
        let empty = HEADER_LEN + CRC_LEN + SIGNATURE_BLOCK_LEN;
        assert_eq!(Header::new(0).check_len(empty), Ok(()));
        // Version 2 has no signature block.
        let v2 = Header {
            version: FORMAT_VERSION_V2,
            ..Header::new(0)
        };
        assert_eq!(v2.check_len(HEADER_LEN + CRC_LEN), Ok(()));
    }
}
