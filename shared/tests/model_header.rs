//! The pinned wire format of the model file: the header as a table of (bytes, result),
//! written out by hand from the layout documented in `shared::model`, and one complete
//! tiny model whose every byte was derived by hand from the postcard spec.

mod model_support;

use myogrip_shared::emg::{FeatureParams, MAX_CHANNELS};
use myogrip_shared::model::{
    CRC, CRC_LEN, HEADER_LEN, Header, JointTable, MAX_BODY_BYTES, Model, ModelError,
    SIGNATURE_BLOCK_LEN, TimeBase, WeightFormat,
};
use myogrip_shared::network::{JointRangeCentideg, Topology, Wiring};
use myogrip_shared::units::MilliHertz;

/// The file CRC is CRC-32/ISO-HDLC: its catalogue check value, and zlib's value of a
/// longer text (every byte value, so the bitwise update sees each one).
#[test]
fn file_crc_is_crc32_iso_hdlc() {
    assert_eq!(CRC.checksum(b"123456789"), 0xCBF4_3926);
    let all: Vec<u8> = (0..=255u8).collect();
    assert_eq!(CRC.checksum(&all), 0x2905_8C73);
}

#[test]
fn header_table() {
    #[rustfmt::skip]
    let cases: &[(&[u8], Result<Header, ModelError>)] = &[
        // magic           version     flags       body length (LE)
        (&[b'M', b'Y', b'O', b'G', 0x03, 0x00, 0x00, 0x00, 0xCB, 0x00, 0x00, 0x00],
            Ok(Header { version: 3, flags: 0, body_len: 203 })),
        (&[b'M', b'Y', b'O', b'G', 0x03, 0x00, 0x00, 0x00, 0x84, 0x0D, 0x00, 0x00],
            Ok(Header { version: 3, flags: 0, body_len: 0x0D84 })),
        (&[b'M', b'Y', b'O', b'G', 0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00],
            Ok(Header { version: 3, flags: 0, body_len: 0 })),
        (&[b'M', b'Y', b'O', b'G', 0x04, 0x00, 0x00, 0x00, 0xCB, 0x00, 0x00, 0x00],
            Err(ModelError::UnsupportedVersion { found: 4 })),
        (&[b'M', b'Y', b'O', b'G', 0x00, 0x00, 0x00, 0x00, 0xCB, 0x00, 0x00, 0x00],
            Err(ModelError::UnsupportedVersion { found: 0 })),
        (&[b'M', b'Y', b'O', b'G', 0x00, 0x01, 0x00, 0x00, 0xCB, 0x00, 0x00, 0x00],
            Err(ModelError::UnsupportedVersion { found: 0x0100 })),
        (&[b'M', b'Y', b'O', b'G', 0x03, 0x00, 0x01, 0x00, 0xCB, 0x00, 0x00, 0x00],
            Err(ModelError::UnsupportedFlags { found: 1 })),
        (&[b'M', b'Y', b'O', b'G', 0x03, 0x00, 0x00, 0x80, 0xCB, 0x00, 0x00, 0x00],
            Err(ModelError::UnsupportedFlags { found: 0x8000 })),
        (&[b'M', b'Y', b'O', b'G', 0x03, 0x00, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0xFF],
            Err(ModelError::TooLarge { body_len: u32::MAX, max: MAX_BODY_BYTES as u32 })),
        (&[b'M', b'Y', b'O', b'H', 0x03, 0x00, 0x00, 0x00, 0xCB, 0x00, 0x00, 0x00],
            Err(ModelError::BadMagic { found: *b"MYOH" })),
        (&[b'G', b'O', b'Y', b'M', 0x03, 0x00, 0x00, 0x00, 0xCB, 0x00, 0x00, 0x00],
            Err(ModelError::BadMagic { found: *b"GOYM" })),
        // Short input: a matching prefix is a truncation, a wrong one a foreign file.
        (&[], Err(ModelError::Truncated { need: 12, have: 0 })),
        (b"MY", Err(ModelError::Truncated { need: 12, have: 2 })),
        (b"MX", Err(ModelError::BadMagic { found: [b'M', b'X', 0, 0] })),
        (&[b'M', b'Y', b'O', b'G', 0x03, 0x00, 0x00, 0x00, 0xCB, 0x00, 0x00],
            Err(ModelError::Truncated { need: 12, have: 11 })),
    ];
    for (bytes, expected) in cases {
        assert_eq!(Header::parse(bytes), *expected, "bytes {bytes:02x?}");
        if let Ok(header) = expected {
            assert_eq!(&header.to_bytes()[..], *bytes);
            assert_eq!(header.total_len(), 12 + header.body_len as usize + 4 + 80);
        }
    }
    assert_eq!((HEADER_LEN, CRC_LEN), (12, 4));
    // Versions 1 and 2 are read only with the `read-v1` feature, and have no signature
    // block.
    for version in [1u8, 2] {
        let old = [
            b'M', b'Y', b'O', b'G', version, 0x00, 0x00, 0x00, 0xCB, 0x00, 0x00, 0x00,
        ];
        let expected = if cfg!(feature = "read-v1") {
            Ok(Header {
                version: u16::from(version),
                flags: 0,
                body_len: 203,
            })
        } else {
            Err(ModelError::UnsupportedVersion {
                found: u16::from(version),
            })
        };
        assert_eq!(Header::parse(&old), expected);
        if let Ok(header) = expected {
            assert_eq!(header.total_len(), 12 + 203 + 4);
        }
    }
}

#[test]
fn body_length_limit_is_inclusive() {
    let at = (MAX_BODY_BYTES as u32).to_le_bytes();
    let over = (MAX_BODY_BYTES as u32 + 1).to_le_bytes();
    let mut bytes = *b"MYOG\x03\x00\x00\x00\x00\x00\x00\x00";
    bytes[8..].copy_from_slice(&at);
    assert_eq!(
        Header::parse(&bytes).map(|h| h.body_len),
        Ok(MAX_BODY_BYTES as u32)
    );
    bytes[8..].copy_from_slice(&over);
    assert!(matches!(
        Header::parse(&bytes),
        Err(ModelError::TooLarge { .. })
    ));
}

/// 1 EMG channel, 1 hidden neuron: topology (6, 1, 16), 1·8 + 16·2 = 40 weights.
fn tiny_features() -> FeatureParams {
    let mut iemgmax = [0.0f32; MAX_CHANNELS];
    iemgmax[0] = 0.5;
    FeatureParams {
        rate: MilliHertz::new(2_667_683),
        temg: 5,
        channels: 1,
        highpass_hz: 50,
        emgmax: 8192,
        iemgmax,
    }
}

/// The tiny model's file, byte by byte. Derived by hand from the layout in
/// `shared::model` and the postcard wire spec (unsigned integers as LEB128 varints, 7 bits
/// a byte, low group first, high bit = more; signed as zig-zag `(n << 1) ^ (n >> 15)` then
/// varint; `u8` as one raw byte; `f32` as 4 LE bytes; unit and struct enum variants as a
/// varint index then the fields; fixed arrays and structs as their fields in order, no
/// length; byte slices as a varint length then the bytes). The varints were re-checked
/// with a ten-line Python encoder; the CRC (the only value not derivable by hand) with
/// Python's `zlib.crc32` over bytes 0..216.
#[rustfmt::skip]
const TINY_FILE_V2: [u8; 220] = [
    // header: magic, version 2, flags 0, body length 204 (0xCC)
    b'M', b'Y', b'O', b'G', 0x02, 0x00, 0x00, 0x00, 0xCC, 0x00, 0x00, 0x00,
    // topology: inputs 6, hidden 1, outputs 16 (raw u8s), wiring Full = variant 2
    0x06, 0x01, 0x10, 0x02,
    // features: rate 2_667_683 mHz = varint A3 E9 A2 01; TEMG 5; channels 1; high-pass 50;
    // emgmax 8192 = varint 80 40
    0xA3, 0xE9, 0xA2, 0x01, 0x05, 0x01, 0x32, 0x80, 0x40,
    // iemgmax: 0.5 (0x3F000000 LE), then 7 × 0.0
    0x00, 0x00, 0x00, 0x3F,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    // control period 10_000 µs = varint 90 4E; time base Realtime = variant 0
    0x90, 0x4E, 0x00,
    // joint table, (min, max) centidegrees, zig-zag: -1000 → 1999 = CF 0F, 8000 → 16000 =
    // 80 7D, 6000 → 12000 = E0 5D, 0 → 00, 9000 → 18000 = D0 8C 01, 10000 → 20000 =
    // A0 9C 01, -4500 → 8999 = A7 46
    0xCF, 0x0F, 0x80, 0x7D,         // thumb_1  -10 .. 80
    0xCF, 0x0F, 0xE0, 0x5D,         // thumb_2  -10 .. 60
    0x00, 0xD0, 0x8C, 0x01,         // thumb_3    0 .. 90
    0x00, 0xD0, 0x8C, 0x01,         // thumb_4    0 .. 90
    0xCF, 0x0F, 0xD0, 0x8C, 0x01,   // index_1  -10 .. 90
    0x00, 0xA0, 0x9C, 0x01,         // index_2    0 .. 100
    0xA7, 0x46, 0xD0, 0x8C, 0x01,   // index_3  -45 .. 90
    0xCF, 0x0F, 0xD0, 0x8C, 0x01,   // middle
    0x00, 0xA0, 0x9C, 0x01,
    0xA7, 0x46, 0xD0, 0x8C, 0x01,
    0xCF, 0x0F, 0xD0, 0x8C, 0x01,   // ring
    0x00, 0xA0, 0x9C, 0x01,
    0xA7, 0x46, 0xD0, 0x8C, 0x01,
    0xCF, 0x0F, 0xD0, 0x8C, 0x01,   // little
    0x00, 0xA0, 0x9C, 0x01,
    0xA7, 0x46, 0xD0, 0x8C, 0x01,
    // weight format I16Pow2 = variant 0, hidden shift 12, output shift 13
    0x00, 0x0C, 0x0D,
    // weights: 80 bytes (varint 0x50), here simply the bytes 0x00..=0x4F
    0x50,
    0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F,
    0x10, 0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x17, 0x18, 0x19, 0x1A, 0x1B, 0x1C, 0x1D, 0x1E, 0x1F,
    0x20, 0x21, 0x22, 0x23, 0x24, 0x25, 0x26, 0x27, 0x28, 0x29, 0x2A, 0x2B, 0x2C, 0x2D, 0x2E, 0x2F,
    0x30, 0x31, 0x32, 0x33, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3A, 0x3B, 0x3C, 0x3D, 0x3E, 0x3F,
    0x40, 0x41, 0x42, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49, 0x4A, 0x4B, 0x4C, 0x4D, 0x4E, 0x4F,
    // CRC-32/ISO-HDLC of the 216 bytes above, LE: 0x8B9EC926
    0x26, 0xC9, 0x9E, 0x8B,
];

/// [`TINY_FILE_V2`] as version 3: the version byte 3, the CRC over the changed header
/// (Python's `zlib.crc32` of bytes 0..216: 0xF8A1332D), then an unsigned signature
/// block (counter 0, key id 0, signature 0: 80 zero bytes).
const TINY_FILE: [u8; 300] = {
    let mut file = [0u8; 300];
    let mut i = 0;
    while i < 216 {
        file[i] = TINY_FILE_V2[i];
        i += 1;
    }
    file[4] = 0x03;
    let crc: [u8; 4] = [0x2D, 0x33, 0xA1, 0xF8];
    file[216] = crc[0];
    file[217] = crc[1];
    file[218] = crc[2];
    file[219] = crc[3];
    file
};

/// The tiny model's version-1 file (no wiring byte: read as `Wiring::Full`), byte by byte. Derived by hand from the layout in
/// `shared::model` and the postcard wire spec (unsigned integers as LEB128 varints, 7 bits
/// a byte, low group first, high bit = more; signed as zig-zag `(n << 1) ^ (n >> 15)` then
/// varint; `u8` as one raw byte; `f32` as 4 LE bytes; unit and struct enum variants as a
/// varint index then the fields; fixed arrays and structs as their fields in order, no
/// length; byte slices as a varint length then the bytes). The varints were re-checked
/// with a ten-line Python encoder; the CRC (the only value not derivable by hand) with
/// Python's `zlib.crc32` over bytes 0..215.
#[rustfmt::skip]
const TINY_FILE_V1: [u8; 219] = [
    // header: magic, version 1, flags 0, body length 203 (0xCB)
    b'M', b'Y', b'O', b'G', 0x01, 0x00, 0x00, 0x00, 0xCB, 0x00, 0x00, 0x00,
    // topology: inputs 6, hidden 1, outputs 16 (raw u8s)
    0x06, 0x01, 0x10,
    // features: rate 2_667_683 mHz = varint A3 E9 A2 01; TEMG 5; channels 1; high-pass 50;
    // emgmax 8192 = varint 80 40
    0xA3, 0xE9, 0xA2, 0x01, 0x05, 0x01, 0x32, 0x80, 0x40,
    // iemgmax: 0.5 (0x3F000000 LE), then 7 × 0.0
    0x00, 0x00, 0x00, 0x3F,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    // control period 10_000 µs = varint 90 4E; time base Realtime = variant 0
    0x90, 0x4E, 0x00,
    // joint table, (min, max) centidegrees, zig-zag: -1000 → 1999 = CF 0F, 8000 → 16000 =
    // 80 7D, 6000 → 12000 = E0 5D, 0 → 00, 9000 → 18000 = D0 8C 01, 10000 → 20000 =
    // A0 9C 01, -4500 → 8999 = A7 46
    0xCF, 0x0F, 0x80, 0x7D,         // thumb_1  -10 .. 80
    0xCF, 0x0F, 0xE0, 0x5D,         // thumb_2  -10 .. 60
    0x00, 0xD0, 0x8C, 0x01,         // thumb_3    0 .. 90
    0x00, 0xD0, 0x8C, 0x01,         // thumb_4    0 .. 90
    0xCF, 0x0F, 0xD0, 0x8C, 0x01,   // index_1  -10 .. 90
    0x00, 0xA0, 0x9C, 0x01,         // index_2    0 .. 100
    0xA7, 0x46, 0xD0, 0x8C, 0x01,   // index_3  -45 .. 90
    0xCF, 0x0F, 0xD0, 0x8C, 0x01,   // middle
    0x00, 0xA0, 0x9C, 0x01,
    0xA7, 0x46, 0xD0, 0x8C, 0x01,
    0xCF, 0x0F, 0xD0, 0x8C, 0x01,   // ring
    0x00, 0xA0, 0x9C, 0x01,
    0xA7, 0x46, 0xD0, 0x8C, 0x01,
    0xCF, 0x0F, 0xD0, 0x8C, 0x01,   // little
    0x00, 0xA0, 0x9C, 0x01,
    0xA7, 0x46, 0xD0, 0x8C, 0x01,
    // weight format I16Pow2 = variant 0, hidden shift 12, output shift 13
    0x00, 0x0C, 0x0D,
    // weights: 80 bytes (varint 0x50), here simply the bytes 0x00..=0x4F
    0x50,
    0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F,
    0x10, 0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x17, 0x18, 0x19, 0x1A, 0x1B, 0x1C, 0x1D, 0x1E, 0x1F,
    0x20, 0x21, 0x22, 0x23, 0x24, 0x25, 0x26, 0x27, 0x28, 0x29, 0x2A, 0x2B, 0x2C, 0x2D, 0x2E, 0x2F,
    0x30, 0x31, 0x32, 0x33, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3A, 0x3B, 0x3C, 0x3D, 0x3E, 0x3F,
    0x40, 0x41, 0x42, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49, 0x4A, 0x4B, 0x4C, 0x4D, 0x4E, 0x4F,
    // CRC-32/ISO-HDLC of the 215 bytes above, LE: 0x90D2C351
    0x51, 0xC3, 0xD2, 0x90,
];

const TINY_WEIGHTS: [u8; 80] = {
    let mut w = [0u8; 80];
    let mut i = 0;
    while i < 80 {
        w[i] = i as u8;
        i += 1;
    }
    w
};

fn tiny_model() -> Model<'static> {
    Model {
        topology: Topology {
            inputs: 6,
            hidden: 1,
            outputs: 16,
            wiring: Wiring::Full,
        },
        features: tiny_features(),
        control_period_us: 10_000,
        time_base: TimeBase::Realtime,
        joints: JointTable::DEFAULT,
        weight_format: WeightFormat::I16Pow2 {
            hidden_shift: 12,
            output_shift: 13,
        },
        weights: &TINY_WEIGHTS,
    }
}

#[test]
fn tiny_model_encodes_to_the_pinned_bytes() {
    let model = tiny_model();
    let mut buf = [0u8; 512];
    let n = model.encode(&mut buf).unwrap();
    assert_eq!(&buf[..n], &TINY_FILE[..]);
    assert_eq!(model.encoded_len(), Some(TINY_FILE.len()));
}

#[test]
fn pinned_bytes_decode_to_the_tiny_model_without_copying() {
    let (header, model) = Model::decode_with_header(&TINY_FILE).unwrap();
    assert_eq!(
        header,
        Header {
            version: 3,
            flags: 0,
            body_len: 204
        }
    );
    assert_eq!(model, tiny_model());
    // Zero copy: the weights are the file's own 80 bytes just before the CRC.
    let weights_at = TINY_FILE.len() - SIGNATURE_BLOCK_LEN - CRC_LEN - 80;
    assert!(core::ptr::eq(
        model.weights.as_ptr(),
        TINY_FILE[weights_at..].as_ptr()
    ));
}

/// With `read-v1`, a version-1 file is a full-wiring network: it decodes (zero copy) to the
/// tiny model and re-encodes as version 2 with the wiring byte.
#[cfg(feature = "read-v1")]
#[test]
fn version_1_files_read_as_full_wiring_and_upgrade_on_encode() {
    let (header, model) = Model::decode_with_header(&TINY_FILE_V1).unwrap();
    assert_eq!((header.version, header.body_len), (1, 203));
    assert_eq!(model, tiny_model());
    assert_eq!(model.topology.wiring, Wiring::Full);
    let weights_at = TINY_FILE_V1.len() - CRC_LEN - 80;
    assert!(core::ptr::eq(
        model.weights.as_ptr(),
        TINY_FILE_V1[weights_at..].as_ptr()
    ));
    let mut buf = [0u8; 512];
    let n = model.encode(&mut buf).unwrap();
    assert_eq!(&buf[..n], &TINY_FILE[..]);
}

/// With `read-v1`, a version-2 file (no signature block) decodes to the same model and
/// re-encodes as version 3, unsigned.
#[cfg(feature = "read-v1")]
#[test]
fn version_2_files_read_and_upgrade_on_encode() {
    let (header, model) = Model::decode_with_header(&TINY_FILE_V2).unwrap();
    assert_eq!((header.version, header.body_len), (2, 204));
    assert_eq!(model, tiny_model());
    assert_eq!(
        myogrip_shared::model::SignatureBlock::of(&TINY_FILE_V2),
        None
    );
    let mut buf = [0u8; 512];
    let n = model.encode(&mut buf).unwrap();
    assert_eq!(&buf[..n], &TINY_FILE[..]);
}

/// Without `read-v1` (the firmware), a version-2 file is refused by its version, never
/// read as a version-3 file with its last bytes as a signature.
#[cfg(not(feature = "read-v1"))]
#[test]
fn version_2_files_are_refused_by_their_version() {
    assert_eq!(
        Model::decode(&TINY_FILE_V2),
        Err(ModelError::UnsupportedVersion { found: 2 })
    );
}

/// Without `read-v1` (the firmware), a version-1 file is refused by its version.
#[cfg(not(feature = "read-v1"))]
#[test]
fn version_1_files_are_refused_by_their_version() {
    assert_eq!(
        Model::decode(&TINY_FILE_V1),
        Err(ModelError::UnsupportedVersion { found: 1 })
    );
}

/// The wiring byte is the `Wiring` variant index; an unknown index is a body error, and a
/// layered wiring with the full wiring's weight count is a shape error.
#[test]
fn wiring_byte_is_pinned_and_checked() {
    let wiring_at = HEADER_LEN + 3;
    assert_eq!(TINY_FILE[wiring_at], 2);
    let mut file = TINY_FILE;
    let recrc = |file: &mut [u8; 300]| {
        let n = file.len() - SIGNATURE_BLOCK_LEN - CRC_LEN;
        let crc = CRC.checksum(&file[..n]).to_le_bytes();
        file[n..n + CRC_LEN].copy_from_slice(&crc);
    };
    file[wiring_at] = 3;
    recrc(&mut file);
    assert!(matches!(Model::decode(&file), Err(ModelError::Body(_))));
    for (index, wiring) in [(0, Wiring::Layered), (1, Wiring::LayeredBias)] {
        file[wiring_at] = index;
        recrc(&mut file);
        let expected = 2 * Topology {
            wiring,
            ..tiny_model().topology
        }
        .param_count();
        assert!(
            matches!(
                Model::decode(&file),
                Err(ModelError::Shape(myogrip_shared::model::ShapeError::WeightBytes { expected: e, found: 80 })) if e == expected
            ),
            "{wiring:?}"
        );
    }
}

#[test]
fn default_joint_table_is_the_paper_table_in_centidegrees() {
    let expected: [(i16, i16); 16] = [
        (-1000, 8000),
        (-1000, 6000),
        (0, 9000),
        (0, 9000),
        (-1000, 9000),
        (0, 10000),
        (-4500, 9000),
        (-1000, 9000),
        (0, 10000),
        (-4500, 9000),
        (-1000, 9000),
        (0, 10000),
        (-4500, 9000),
        (-1000, 9000),
        (0, 10000),
        (-4500, 9000),
    ];
    let table = expected.map(|(min, max)| JointRangeCentideg { min, max });
    assert_eq!(JointTable::DEFAULT, JointTable(table));
}
