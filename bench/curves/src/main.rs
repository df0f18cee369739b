//! One signature verification under QEMU mps2-an386, per candidate crate (a feature), for
//! the curve choice of docs/lab-notes/2026-12-21-signing.md. Run with `-icount shift=0`
//! (one instruction = 1 ns of virtual time), so SysTick at the 25 MHz core clock counts
//! one tick per 40 instructions; prints the instructions and whether the good signature
//! verified and a tampered one did not.
#![no_std]
#![no_main]

use cortex_m::peripheral::{SYST, syst::SystClkSource};
use semihosting::println;

const MESSAGE: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/message.bin"));
#[allow(dead_code)]
const ED_PUB: &[u8; 32] = include_bytes!(concat!(env!("OUT_DIR"), "/ed25519.pub"));
#[allow(dead_code)]
const ED_SIG: &[u8; 64] = include_bytes!(concat!(env!("OUT_DIR"), "/ed25519.sig"));
#[allow(dead_code)]
const P_PUB: &[u8; 65] = include_bytes!(concat!(env!("OUT_DIR"), "/p256.pub"));
#[allow(dead_code)]
const P_SIG: &[u8; 64] = include_bytes!(concat!(env!("OUT_DIR"), "/p256.sig"));

#[inline(never)]
fn verify(message: &[u8]) -> bool {
    let message = core::hint::black_box(message);
    #[cfg(feature = "none")]
    {
        message.len() == MESSAGE.len()
    }
    #[cfg(feature = "salty")]
    {
        let Ok(pk) = salty::PublicKey::try_from(core::hint::black_box(ED_PUB)) else {
            return false;
        };
        let sig = salty::Signature::from(core::hint::black_box(ED_SIG));
        pk.verify(message, &sig).is_ok()
    }
    #[cfg(feature = "ed25519-compact")]
    {
        let Ok(pk) = ed25519_compact::PublicKey::from_slice(core::hint::black_box(ED_PUB)) else {
            return false;
        };
        let Ok(sig) = ed25519_compact::Signature::from_slice(core::hint::black_box(ED_SIG)) else {
            return false;
        };
        pk.verify(message, &sig).is_ok()
    }
    #[cfg(feature = "ed25519-dalek")]
    {
        let Ok(pk) = ed25519_dalek::VerifyingKey::from_bytes(core::hint::black_box(ED_PUB)) else {
            return false;
        };
        let sig = ed25519_dalek::Signature::from_bytes(core::hint::black_box(ED_SIG));
        pk.verify_strict(message, &sig).is_ok()
    }
    #[cfg(feature = "p256")]
    {
        use p256::ecdsa::signature::Verifier as _;
        let Ok(pk) = p256::ecdsa::VerifyingKey::from_sec1_bytes(core::hint::black_box(P_PUB))
        else {
            return false;
        };
        let Ok(sig) = p256::ecdsa::Signature::from_slice(core::hint::black_box(P_SIG)) else {
            return false;
        };
        pk.verify(message, &sig).is_ok()
    }
    #[cfg(feature = "p256-cm4")]
    {
        use sha2::Digest as _;
        let hash: [u8; 32] = sha2::Sha256::digest(message).into();
        let (mut x, mut y) = ([0u32; 8], [0u32; 8]);
        if !p256_cm4::octet_string_to_point(&mut x, &mut y, core::hint::black_box(P_PUB)) {
            return false;
        }
        let sig = core::hint::black_box(P_SIG);
        let (mut r, mut s) = ([0u32; 8], [0u32; 8]);
        let words = |w: &mut [u32; 8], be: &[u8]| {
            for (i, word) in w.iter_mut().enumerate() {
                let at = 32 - 4 * (i + 1);
                *word = u32::from_be_bytes([be[at], be[at + 1], be[at + 2], be[at + 3]]);
            }
        };
        words(&mut r, &sig[..32]);
        words(&mut s, &sig[32..]);
        p256_cm4::verify(&x, &y, &hash, &r, &s)
    }
}

#[cortex_m_rt::entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().unwrap();
    let syst: &mut SYST = &mut cp.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    syst.enable_counter();
    let t0 = SYST::get_current();
    let good = verify(MESSAGE);
    let t1 = SYST::get_current();
    let mut tampered = [0u8; MESSAGE.len()];
    tampered.copy_from_slice(MESSAGE);
    tampered[100] ^= 1;
    let bad = verify(&tampered);
    let ticks = t0.wrapping_sub(t1) & 0x00FF_FFFF;
    println!(
        "verify instructions {} good {} tampered {}",
        u64::from(ticks) * 40,
        good,
        bad
    );
    semihosting::process::exit(if good && !bad { 0 } else { 1 })
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    semihosting::process::exit(2)
}

/// Prints where and why it faulted (the stacked PC and the fault status registers: CFSR
/// bit 16 is UNDEFINSTR, HFSR bit 30 FORCED, a UsageFault escalated since it is not
/// enabled), so that a candidate's fault names its instruction.
#[cortex_m_rt::exception]
unsafe fn HardFault(frame: &cortex_m_rt::ExceptionFrame) -> ! {
    let scb = unsafe { &*cortex_m::peripheral::SCB::PTR };
    println!(
        "HardFault pc {:#010x} cfsr {:#010x} hfsr {:#010x}",
        frame.pc(),
        scb.cfsr.read(),
        scb.hfsr.read()
    );
    semihosting::process::exit(3)
}
