//! Cortex-M4 kernels of two formulas shared defines, behind safe APIs: the network's layers
//! ([`DspLayer`], shared's [`PackedLayer`] contract: row sums, own state, tanh) and a tick's
//! targets ([`limit_targets`]: Eq. 19, rate limit, joint clamp).
//!
//! # The layer kernel
//!
//! One `asm!` block runs a whole layer. Per group of 8 weights: one `LDM` of 4 activation
//! words, one `LDM` of 4 weight words and four `SMLALD`s (two exact 16 × 16 → 64-bit MACs
//! each), 6 instructions, where LLVM's loop over [`myogrip_shared::network::dot_packed`]
//! takes about 16. A row is one straight run of [`UNROLLED`] such blocks entered part-way
//! (`add pc`) so that exactly its groups run, with no loop counter: the blocks need every
//! register the inline assembler lends, so the layer's parameters live in a 40-byte frame
//! on the stack and come back with one `LDM`. Then shared's neuron for the shifts of
//! [`WORD_PATH_SHIFTS`](myogrip_shared::network::WORD_PATH_SHIFTS) (the trainer's models
//! have 14): the own state enters the sum as `prev · 2^shift` (`SMULL`), and tanh is
//! shared's 32-bit path — `±1` if the sum does not fit i32 or `x23 = |sum| >> (shift - 9)`
//! reaches the table's end, else the interpolation
//! `(t0 + (((t1 - t0) · (x23 & 0xFFFF) + 2^17) >> 16)) >> 2` in
//! [`TANH_TABLE`](myogrip_shared::network::TANH_TABLE), negated for a negative sum. About
//! 29 + 6 · groups instructions a neuron, against about 60 + 6 · groups for Rust around a
//! dot-product kernel (fw bench).
//!
//! The sums are exact i64 (`|Σ| < 2^40`, shared's `neuron`), so the order of the terms
//! cannot change a bit; the on-target test `dsp_layer_equals_portable_layer`
//! (firmware/images/tests/vectors.rs) checks every group count and shift against [`PortableLayer`].
//!
//! Elsewhere (the host; other shifts; rows of more than [`UNROLLED`] groups, which shared
//! never makes; buffers off a word boundary, which `LDM` cannot read) it is
//! [`PortableLayer`].
//!
//! # The targets kernel
//!
//! Shared's `limits::limited_targets` two joints at a time, in the halfword lanes of the
//! DSP extension: 21 instructions a pair (with the loop), against about 40 a joint for the compiled Rust
//! (fw bench). Per pair:
//! - Eq. 19: `SSAT16 #15` clamps both outputs to `[-16384, 16383]`, which gives the same
//!   target as shared's clamp to `[-16384, 16384]` for spans up to `2^14` (every joint's,
//!   checked at compile time; shared's `EQ19_JOINTS` has the proof), then `SMLABB`/`SMLATT`
//!   compute `(y·span + 2^14·(span + 1) + min·2^15)`, whose `>> 15` is
//!   `min + ((y + 2^14)·span + 2^14) >> 15` exactly (`min·2^15` is a multiple of `2^15`),
//!   and `PKHTB` packs the two targets;
//! - the rate limit: `QSUB16` gives `target - previous` saturated to i16, which clamps to
//!   `±max_step` the same as the exact difference for steps up to 32767 (larger ones take
//!   shared's code); `SSUB16` + `SEL` pairs take the min and max (`SSUB16` sets the GE
//!   flags from the exact difference); `SADD16` adds it back (exact: the sum lies between
//!   the previous and the Eq. 19 target, both i16);
//! - the joint clamp: `SSUB16` + `SEL` against the pair's bounds.
//!
//! The on-target test `dsp_targets_equal_shared_targets` (firmware/images/tests/vectors.rs) checks every output
//! value on every joint against shared's.

use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::network::{
    JOINT_RANGES_CENTIDEG, MAX_ROW_GROUPS, PACK_LANES, PackedLayer, PortableLayer,
};

/// Groups the straight-line kernel holds: every row shared can produce.
pub const UNROLLED: usize = 10;
const _: () = assert!(UNROLLED >= MAX_ROW_GROUPS);

/// The controller's layer kernel (see the module docs).
#[derive(Clone, Copy, Debug, Default)]
pub struct DspLayer;

impl PackedLayer for DspLayer {
    #[inline]
    fn layer(
        &self,
        rows: &[[i16; PACK_LANES]],
        groups: usize,
        acts: &[[i16; PACK_LANES]],
        shift: u8,
        prev: &[i16],
        out: &mut [i16],
    ) {
        #[cfg(target_arch = "arm")]
        {
            let word_aligned = |p: *const [i16; PACK_LANES]| (p as usize).is_multiple_of(4);
            if myogrip_shared::network::WORD_PATH_SHIFTS.contains(&shift)
                && (1..=UNROLLED).contains(&groups)
                && acts.len() >= groups
                && word_aligned(rows.as_ptr())
                && word_aligned(acts.as_ptr())
            {
                let n = (rows.len() / groups).min(prev.len()).min(out.len());
                if n > 0 {
                    arm::layer(rows, groups, acts, shift, &prev[..n], &mut out[..n]);
                }
                return;
            }
        }
        PortableLayer.layer(rows, groups, acts, shift, prev, out);
    }
}

/// A value on a word boundary: the targets kernel reads and writes joint pairs as words.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C, align(4))]
pub struct WordAligned<T>(pub T);

/// Joint pairs of the targets kernel.
const PAIRS: usize = JOINT_COUNT / 2;
const _: () = assert!(JOINT_COUNT.is_multiple_of(2));

/// Two i16 as the halfwords of a word (the first in the low half, as `LDR` loads them).
const fn halves(low: i32, high: i32) -> u32 {
    (low as i16 as u16 as u32) | ((high as i16 as u16 as u32) << 16)
}

/// Eq. 19's addend `2^14 · (span + 1) + min · 2^15` (|·| < 2^30 for i16 ranges).
const fn eq19_addend(min: i32, span: i32) -> u32 {
    ((1 << 14) * (span + 1) + min * (1 << 15)) as u32
}

/// Per joint pair `(j, j + 1)`: `[span pair, Eq. 19 addend of j, of j + 1, min pair,
/// max pair]` ([`eq19_addend`]). Building it fails at
/// compile time unless every range has `0 ≤ max - min ≤ 2^14`.
#[cfg_attr(not(target_arch = "arm"), allow(dead_code))]
static TARGET_PAIRS: [[u32; 5]; PAIRS] = {
    let mut pairs = [[0; 5]; PAIRS];
    let mut k = 0;
    while k < PAIRS {
        let (a, b) = (
            JOINT_RANGES_CENTIDEG[2 * k],
            JOINT_RANGES_CENTIDEG[2 * k + 1],
        );
        let (min_a, max_a, min_b, max_b) = (a.min as i32, a.max as i32, b.min as i32, b.max as i32);
        let (span_a, span_b) = (max_a - min_a, max_b - min_b);
        assert!(0 <= span_a && span_a <= 1 << 14 && 0 <= span_b && span_b <= 1 << 14);
        pairs[k] = [
            halves(span_a, span_b),
            eq19_addend(min_a, span_a),
            eq19_addend(min_b, span_b),
            halves(min_a, min_b),
            halves(max_a, max_b),
        ];
        k += 1;
    }
    pairs
};

/// `targets = limited_targets(targets, outputs, max_step)` (shared's `limits`: Eq. 19
/// targets of the network outputs, rate-limited from the previous targets, clamped into
/// each joint's range), in place, on the DSP kernel when `max_step ≤ 32767` and `outputs`
/// is on a word boundary (see the module docs), else shared's code.
#[inline]
pub fn limit_targets(
    targets: &mut WordAligned<[i16; JOINT_COUNT]>,
    outputs: &[i16; JOINT_COUNT],
    max_step: u16,
) {
    #[cfg(target_arch = "arm")]
    if max_step <= i16::MAX as u16 && (outputs.as_ptr() as usize).is_multiple_of(4) {
        arm::limit_targets(targets, outputs, max_step);
        return;
    }
    targets.0 = myogrip_shared::limits::limited_targets(&targets.0, outputs, max_step);
}

#[cfg(target_arch = "arm")]
mod arm {
    use super::{JOINT_COUNT, PACK_LANES, TARGET_PAIRS, UNROLLED, WordAligned, halves};
    use myogrip_shared::network::TANH_TABLE;

    /// The targets kernel; the caller checked `max_step ≤ 32767` and that `outputs` is on
    /// a word boundary.
    #[inline(always)]
    pub(super) fn limit_targets(
        targets: &mut WordAligned<[i16; JOINT_COUNT]>,
        outputs: &[i16; JOINT_COUNT],
        max_step: u16,
    ) {
        let step = i32::from(max_step);
        // SAFETY: one pass per pair until the `outputs` pointer reaches its end: reads the
        // PAIRS words of `outputs` (16 i16) and the PAIRS × 5 words of
        // TARGET_PAIRS, reads each of the PAIRS words of `targets` before writing it back
        // (one pointer for both: in place), all through post-incremented pointers, all on
        // word boundaries (checked by the caller, by `WordAligned`, by the table's type);
        // every register written is an operand or a clobber; no stack, no call. It sets the
        // GE flags (and no others): not `preserves_flags`.
        unsafe {
            core::arch::asm!(
                "2:",
                "ldm r11!, {{r0, r1, r2, r3, r4}}",
                "ldr r5, [r8], #4",
                // Eq. 19.
                "ssat16 r5, #15, r5",
                "smlabb r1, r5, r0, r1",
                "smlatt r2, r5, r0, r2",
                "lsl r2, r2, #1",
                "pkhtb r5, r2, r1, asr #15",
                // The rate limit: previous + clamp(target - previous, ±step).
                "ldr r0, [r9]",
                "qsub16 r1, r5, r0",
                "ssub16 r2, r1, r12",
                "sel r1, r12, r1",
                "ssub16 r2, r1, lr",
                "sel r1, r1, lr",
                "sadd16 r1, r0, r1",
                // Into the joints' ranges.
                "ssub16 r2, r1, r4",
                "sel r1, r4, r1",
                "ssub16 r2, r1, r3",
                "sel r1, r1, r3",
                "str r1, [r9], #4",
                "cmp r8, r10",
                "bne 2b",
                out("r0") _,
                out("r1") _,
                out("r2") _,
                out("r3") _,
                out("r4") _,
                out("r5") _,
                inout("r8") outputs.as_ptr() => _,
                inout("r9") targets.0.as_mut_ptr() => _,
                in("r10") outputs.as_ptr_range().end,
                inout("r11") TARGET_PAIRS.as_ptr() => _,
                in("r12") halves(step, step),
                in("lr") halves(-step, -step),
                options(nostack),
            );
        }
    }

    /// Bytes of code per group: two 32-bit `LDM`s and four 32-bit `SMLALD`s.
    const BLOCK_BYTES: usize = 24;

    /// The kernel proper. The caller checked: `shift` in `WORD_PATH_SHIFTS` (9..=14),
    /// `1 ≤ groups ≤ UNROLLED`, `acts.len() ≥ groups`, `rows` and `acts` on a word
    /// boundary, `1 ≤ prev.len() == out.len() ≤ rows.len() / groups`.
    #[inline(always)]
    pub(super) fn layer(
        rows: &[[i16; PACK_LANES]],
        groups: usize,
        acts: &[[i16; PACK_LANES]],
        shift: u8,
        prev: &[i16],
        out: &mut [i16],
    ) {
        // Where to enter the blocks: past the first `UNROLLED - groups`.
        let skip = (UNROLLED - groups) * BLOCK_BYTES;
        let scale = 1u32 << (shift & 31);
        let down = u32::from(shift).wrapping_sub(9);
        // `out[i]` is stored at the advanced `prev` pointer (`&prev[i + 1]`) plus this.
        let delta = (out.as_mut_ptr() as usize)
            .wrapping_sub(prev.as_ptr() as usize)
            .wrapping_sub(2);
        let end = prev.as_ptr_range().end;
        let limit = ((TANH_TABLE.len() - 1) << 16) as u32;
        // SAFETY: reads `groups` groups of `acts` per row (it has at least that many),
        // `groups` groups of `rows` per row for `prev.len() ≤ rows.len() / groups` rows,
        // `prev[..]`, and the table at `x23 >> 16` and one past it, where
        // `x23 < limit = (len - 1) << 16` keeps both inside; `LDM` gets the word alignment
        // the caller checked (a group is 16 bytes, so every row keeps it). Writes `out[i]`
        // for each row `i < prev.len() == out.len()` (`prev` and `out` cannot overlap: one
        // is borrowed shared, the other exclusively). `add pc, r0` jumps forward within
        // the blocks only (pc reads as the `add`'s address plus 4: the first block, after
        // the 16-bit `nop`); the 40-byte frame pushed at the start is popped at the end;
        // every register written is an operand or a clobber; no call.
        unsafe {
            core::arch::asm!(
                // Frame: [sp] skip, +4 prev pointer, +8 2^shift, +12 acts, +16 down,
                // +20 table, +24 delta, +28 end, +32 limit, +36 out (unused).
                "push {{r0, r1, r2, r3, r4, r5, r8, r9, r10, r12}}",
                "2:",
                "ldm.w sp, {{r0, r1, r2, r12}}",
                "ldrsh r3, [r1], #2",
                "str r1, [sp, #4]",
                // The own state at the sum's scale starts the sum.
                "smull r10, r11, r3, r2",
                "add pc, r0",
                "nop",
                ".rept {unrolled}",
                "ldm.w r12!, {{r0, r1, r2, r3}}",
                "ldm.w lr!, {{r4, r5, r8, r9}}",
                "smlald r10, r11, r0, r4",
                "smlald r10, r11, r1, r5",
                "smlald r10, r11, r2, r8",
                "smlald r10, r11, r3, r9",
                ".endr",
                // r1 next prev pointer, r4 down, r5 table, r8 delta, r9 end, r12 limit.
                "ldm.w sp, {{r0, r1, r2, r3, r4, r5, r8, r9, r12}}",
                // Outside i32: saturated.
                "teq r11, r10, asr #31",
                "bne 4f",
                "eor r0, r10, r10, asr #31",
                "sub r0, r0, r10, asr #31",
                "lsr r0, r0, r4",
                "cmp r0, r12",
                "bhs 4f",
                "lsr r2, r0, #16",
                "add r2, r5, r2, lsl #1",
                "ldrh r3, [r2, #2]",
                "ldrh r2, [r2]",
                "uxth r0, r0",
                "sub r3, r3, r2",
                "mul r0, r3, r0",
                "add r0, r0, #0x20000",
                "add r0, r2, r0, lsr #16",
                "lsr r0, r0, #2",
                // The sign of the sum.
                "3:",
                "eor r0, r0, r11, asr #31",
                "sub r0, r0, r11, asr #31",
                "strh r0, [r1, r8]",
                "cmp r1, r9",
                "bne 2b",
                "b 5f",
                "4:",
                "mov r0, #0x4000",
                "b 3b",
                "5:",
                "add sp, #40",
                unrolled = const UNROLLED,
                inout("r0") skip => _,
                inout("r1") prev.as_ptr() => _,
                inout("r2") scale => _,
                inout("r3") acts.as_ptr() => _,
                inout("r4") down => _,
                inout("r5") TANH_TABLE.as_ptr() => _,
                inout("r8") delta => _,
                inout("r9") end => _,
                inout("r10") limit => _,
                out("r11") _,
                inout("r12") out.as_mut_ptr() => _,
                inout("lr") rows.as_ptr() => _,
            );
        }
    }
}
