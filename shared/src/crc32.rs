//! The two checksums of the crate — CRC-32/ISO-HDLC of the model file
//! ([`crate::model::CRC`]) and CRC-32C of a transferred image
//! ([`crate::protocol::IMAGE_CRC`]) — both reflected 32-bit CRCs, computed four bits at a
//! time: a 64-byte table per polynomial instead of the usual 1 KB one (the firmware's flash
//! holds both), about 2.5 times the work of a byte table, which an image checked once per
//! load or transfer does not notice. The `crc` crate's own table-less `NoTable` was
//! measured too: its checksum alone is 1578 bytes of Cortex-M4 code. The parameters are the
//! `crc` crate's catalogue entries; the tests compare with its implementation.

/// A reflected CRC-32 (`refin` and `refout`, width 32).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crc32 {
    /// The initial register value, reflected.
    init: u32,
    xorout: u32,
    /// The register's update for each low nibble.
    table: [u32; 16],
}

impl Crc32 {
    /// The CRC of `algorithm`; a compile error (in a `const`) for one that is not a
    /// reflected CRC-32.
    pub const fn new(algorithm: &crc::Algorithm<u32>) -> Crc32 {
        assert!(algorithm.width == 32 && algorithm.refin && algorithm.refout);
        let poly = algorithm.poly.reverse_bits();
        let mut table = [0u32; 16];
        let mut i = 0;
        while i < 16 {
            let mut v = i as u32;
            let mut bit = 0;
            while bit < 4 {
                v = (v >> 1) ^ ((v & 1) * poly);
                bit += 1;
            }
            table[i] = v;
            i += 1;
        }
        Crc32 {
            init: algorithm.init.reverse_bits(),
            xorout: algorithm.xorout,
            table,
        }
    }

    /// The CRC of `bytes`. Not inlined: unrolled into each caller it costs flash, and no
    /// caller is on a hot path.
    #[inline(never)]
    pub fn checksum(&self, bytes: &[u8]) -> u32 {
        let mut crc = self.init;
        for &byte in bytes {
            crc ^= u32::from(byte);
            crc = (crc >> 4) ^ self.table[(crc & 0xF) as usize];
            crc = (crc >> 4) ^ self.table[(crc & 0xF) as usize];
        }
        crc ^ self.xorout
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALGORITHMS: [&crc::Algorithm<u32>; 4] = [
        &crc::CRC_32_ISO_HDLC,
        &crc::CRC_32_ISCSI,
        &crc::CRC_32_JAMCRC,
        &crc::CRC_32_AUTOSAR,
    ];

    #[test]
    fn matches_the_catalogue_check_values() {
        for alg in ALGORITHMS {
            assert_eq!(Crc32::new(alg).checksum(b"123456789"), alg.check);
        }
    }

    #[test]
    fn matches_the_crc_crate_on_every_length_and_byte() {
        // A byte pattern that sweeps all values; every prefix length up to 600.
        let data: Vec<u8> = (0..600u32)
            .map(|i| (i.wrapping_mul(197) ^ (i >> 3)) as u8)
            .collect();
        for alg in ALGORITHMS {
            let ours = Crc32::new(alg);
            let reference = crc::Crc::<u32>::new(alg);
            for n in 0..=data.len() {
                assert_eq!(ours.checksum(&data[..n]), reference.checksum(&data[..n]));
            }
        }
    }
}
