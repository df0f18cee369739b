//! Code size read from build artifacts (rlib archives and ELF files).
use std::path::Path;

use anyhow::{Context, Result};
use object::read::archive::ArchiveFile;
use object::{Object, ObjectSection, SectionKind};

/// Bytes of executable code (`.text*`) in every object of an rlib/staticlib archive.
pub fn archive_text_bytes(path: &Path) -> Result<u64> {
    let data = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let archive =
        ArchiveFile::parse(&*data).with_context(|| format!("parsing {}", path.display()))?;
    let mut total = 0;
    for member in archive.members() {
        let member = member?;
        let name = String::from_utf8_lossy(member.name()).into_owned();
        if !name.ends_with(".o") {
            continue; // lib.rmeta and the like
        }
        let bytes = member.data(&*data)?;
        let file = object::File::parse(bytes).with_context(|| format!("parsing member {name}"))?;
        total += file
            .sections()
            .filter(|s| s.kind() == SectionKind::Text)
            .map(|s| s.size())
            .sum::<u64>();
    }
    Ok(total)
}

/// What a Cortex-M firmware ELF occupies, from its allocated sections.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FirmwareMemory {
    /// Flash: code, constants, the vector table and the initial values of `.data`.
    pub flash: u64,
    /// RAM taken by statics (`.data`, `.bss`, `.uninit`); the stack comes on top.
    pub ram_static: u64,
    /// Board test input kept in `.test_data` (not part of the firmware's budget).
    pub test_data: u64,
}

/// Where RAM starts on every Cortex-M board here (the Armv7-M SRAM region).
const RAM_BASE: u64 = 0x2000_0000;
/// The section that holds a board's test input (see firmware/core/memory/qemu.x).
const TEST_DATA: &str = ".test_data";

/// Sums the allocated sections of `path` into flash and RAM.
pub fn firmware_memory(path: &Path) -> Result<FirmwareMemory> {
    let data = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let file =
        object::File::parse(&*data).with_context(|| format!("parsing {}", path.display()))?;
    let mut mem = FirmwareMemory::default();
    for section in file.sections() {
        let object::SectionFlags::Elf { sh_flags, .. } = section.flags() else {
            continue;
        };
        if sh_flags.0 & object::elf::SHF_ALLOC.0 == 0 || section.size() == 0 {
            continue; // debug info, defmt's string table, empty sections
        }
        let name = section.name().unwrap_or_default();
        if name == TEST_DATA {
            mem.test_data += section.size();
        } else if section.address() >= RAM_BASE {
            mem.ram_static += section.size();
            if section.kind() != SectionKind::UninitializedData {
                mem.flash += section.size(); // .data's initial values are stored in flash
            }
        } else {
            mem.flash += section.size();
        }
    }
    Ok(mem)
}

/// The address of the symbol `name` (Thumb bit cleared), if the ELF has it.
pub fn symbol_address(path: &Path, name: &str) -> Result<Option<u64>> {
    use object::ObjectSymbol;
    let data = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let file =
        object::File::parse(&*data).with_context(|| format!("parsing {}", path.display()))?;
    Ok(file
        .symbols()
        .find(|s| s.name() == Ok(name))
        .map(|s| s.address() & !1))
}

/// The value of the 4-byte little-endian static `name` (a `usize` or `u32` on the MCU), if
/// the ELF has it: defmt-test's `DEFMT_TEST_COUNT`, the number of tests in a suite.
pub fn symbol_u32(path: &Path, name: &str) -> Result<Option<u32>> {
    use object::ObjectSymbol;
    let data = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let file =
        object::File::parse(&*data).with_context(|| format!("parsing {}", path.display()))?;
    let Some(symbol) = file.symbols().find(|s| s.name() == Ok(name)) else {
        return Ok(None);
    };
    let Some(index) = symbol.section_index() else {
        return Ok(None);
    };
    let bytes = file
        .section_by_index(index)?
        .data_range(symbol.address(), 4)?
        .with_context(|| format!("{name} lies outside its section"))?;
    Ok(Some(u32::from_le_bytes(bytes.try_into()?)))
}
