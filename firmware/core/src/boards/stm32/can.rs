//! The joint bus: bxCAN1 at 1 Mbit/s on PB9 (TX) / PB8 (RX), through a 3.3 V transceiver.
//!
//! # Bit timing
//!
//! bxCAN counts time quanta of the APB1 clock (45 MHz): prescaler 3 → tq = 66.7 ns;
//! 15 tq per bit = sync 1 + BS1 12 + BS2 2 → 45 MHz / (3 × 15) = 1 000 000 bit/s exactly;
//! sample point (1 + 12) / 15 = 86.7 % (CiA 301 recommends 87.5 %, 85–90 % is the usual
//! window); SJW 1 tq. BTR = 0x001B_0002 (RM0390 §30.9.2: SJW−1 at 24, BS2−1 at 20, BS1−1
//! at 16, BRP−1 at 0).
//!
//! `embedded_can::nb::Can` is bxcan's own implementation (the controller's `CanBus`
//! port), frames are `bxcan::Frame`. All frames are accepted into FIFO 0 (filter bank 0
//! matches everything: the controller decodes and counts unknown frames itself).
//! Bus-off: automatic bus-off management (ABOM, which bxcan sets when it enables the
//! peripheral) starts the recovery in hardware — 128 × 11 recessive bits — so
//! [`BusHealth::start_recovery`] has nothing to do and [`BusHealth::is_bus_off`] reads
//! the hardware's state.
use bxcan::{Fifo, filter::Mask32};
use stm32f4xx_hal::{
    can::Can as HalCan,
    gpio::{PB8, PB9},
    pac,
    rcc::Rcc,
};

use super::clocks::PCLK1_HZ;
use crate::controller::ports::BusHealth;

pub const BITRATE: u32 = 1_000_000;
/// Baud-rate prescaler: APB1 clocks per time quantum.
pub const PRESCALER: u32 = 3;
/// Time quanta of bit segment 1 (propagation + phase 1).
pub const BS1_TQ: u32 = 12;
/// Time quanta of bit segment 2 (phase 2).
pub const BS2_TQ: u32 = 2;
/// Resynchronisation jump width.
pub const SJW_TQ: u32 = 1;
/// Quanta per bit: the sync segment is always one.
pub const TQ_PER_BIT: u32 = 1 + BS1_TQ + BS2_TQ;
/// Sample point in per mille of the bit.
pub const SAMPLE_POINT_PERMILLE: u32 = (1 + BS1_TQ) * 1000 / TQ_PER_BIT;

/// The BTR register value (RM0390 §30.9.2).
pub const BTR: u32 =
    ((SJW_TQ - 1) << 24) | ((BS2_TQ - 1) << 20) | ((BS1_TQ - 1) << 16) | (PRESCALER - 1);

const _: () = assert!(PCLK1_HZ % (PRESCALER * TQ_PER_BIT) == 0);
const _: () = assert!(PCLK1_HZ / (PRESCALER * TQ_PER_BIT) == BITRATE);
const _: () = assert!(SAMPLE_POINT_PERMILLE >= 850 && SAMPLE_POINT_PERMILLE <= 900);
const _: () = assert!(BS1_TQ <= 16 && BS2_TQ <= 8 && SJW_TQ <= 4 && SJW_TQ <= BS2_TQ);
const _: () = assert!(BTR == 0x001B_0002);

/// The bus the controller gets: bxcan on CAN1.
pub type JointBus = bxcan::Can<HalCan<pac::CAN1>>;

/// Configures CAN1 and starts it joining the bus. Does not wait: the peripheral
/// synchronises (11 recessive bits) in the background, and frames queued before that
/// wait in its mailboxes.
pub fn start(can: pac::CAN1, tx: PB9, rx: PB8, rcc: &mut Rcc) -> JointBus {
    let can = HalCan::new(can, (tx, rx), rcc);
    let mut bus = bxcan::Can::builder(can)
        .set_bit_timing(BTR)
        .set_loopback(false)
        .set_silent(false)
        .set_automatic_retransmit(true)
        .leave_disabled();
    bus.modify_filters()
        .enable_bank(0, Fifo::Fifo0, Mask32::accept_all());
    // WouldBlock is the expected answer: the peripheral enables itself once it has seen
    // the bus idle. The error type is `Infallible`.
    let _ = bus.enable_non_blocking();
    bus
}

impl BusHealth for JointBus {
    fn is_bus_off(&mut self) -> bool {
        // SAFETY: a read of the error status register, which has no side effects.
        let can = unsafe { &*pac::CAN1::ptr() };
        can.esr().read().boff().bit_is_set()
    }

    fn start_recovery(&mut self) {
        // ABOM: the hardware recovers on its own (module docs).
    }
}
