//! Stack high-water mark: paint the free stack below the current stack pointer with a
//! pattern, run the code, then find the lowest word that changed.
//!
//! Unsafe by nature (it writes memory no Rust object owns): the painted words lie
//! between `RESERVE` bytes below the current stack pointer and `PAINT_BYTES` below it,
//! inside the 4 MiB RAM of mps2-an386 and far above the statics at its bottom.

/// What free stack holds after [`paint`].
const PATTERN: u32 = 0x5AA5_C33C;
/// Bytes painted below the stack pointer (more than any call here needs).
pub const PAINT_BYTES: usize = 32 * 1024;
/// Bytes right below the stack pointer left alone (the painting call's own frame).
const RESERVE: usize = 256;

/// A painted stack region.
pub struct Painted {
    top: usize,
}

/// Paints the free stack below the caller.
#[inline(never)]
pub fn paint() -> Painted {
    let sp = cortex_m::register::msp::read() as usize;
    let top = sp - RESERVE;
    let mut addr = sp - PAINT_BYTES;
    while addr < top {
        // SAFETY: `addr` is word aligned, below every live stack frame (RESERVE below the
        // stack pointer of this call) and above the statics (see the module docs).
        unsafe { core::ptr::write_volatile(addr as *mut u32, PATTERN) };
        addr += 4;
    }
    Painted { top }
}

impl Painted {
    /// The deepest stack use below the painting call's frame since [`paint`], bytes.
    #[inline(never)]
    pub fn peak(&self) -> usize {
        let bottom = self.top + RESERVE - PAINT_BYTES;
        let mut addr = bottom;
        while addr < self.top {
            // SAFETY: as in `paint`: the same painted words, read only.
            if unsafe { core::ptr::read_volatile(addr as *const u32) } != PATTERN {
                break;
            }
            addr += 4;
        }
        self.top - addr
    }
}
