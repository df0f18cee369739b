//! The payload types of the messages: wire enums with explicit `u8` values and the small
//! structs that make up [`super::Message`].

use core::ops::Range;

use crate::joints::{JOINT_COUNT, TOUCH_COUNT};
use crate::units::Centidegrees;

/// A `u8` wire enum: explicit values, `from_u8` refusing undefined ones, and the value
/// table the DBC's `VAL_` lines must match.
macro_rules! wire_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $value:literal, )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[cfg_attr(feature = "defmt", derive(defmt::Format))]
        #[repr(u8)]
        pub enum $name {
            $( $(#[$vmeta])* $variant = $value, )+
        }

        impl $name {
            /// Every variant, in value order.
            pub const ALL: &'static [$name] = &[$($name::$variant,)+];
            /// `(wire value, name)` of every variant: the DBC value table.
            pub const VALUES: &'static [(u8, &'static str)] =
                &[$(($value, stringify!($variant)),)+];

            /// The variant with wire value `raw`, if defined.
            pub const fn from_u8(raw: u8) -> Option<$name> {
                match raw {
                    $( $value => Some($name::$variant), )+
                    _ => None,
                }
            }

            /// The wire value.
            pub const fn to_u8(self) -> u8 {
                self as u8
            }
        }
    };
}

wire_enum! {
    /// A node on the bus (DBC `BU_`); also the detail byte of [`FaultReason::HeartbeatLost`].
    pub enum Node {
        /// The prosthesis MCU running the network.
        Controller = 1,
        /// The hand: joint motor nodes and fingertip touch sensors (or hil-sim).
        Hand = 2,
        /// The host tool that transfers models.
        Flasher = 3,
    }
}

wire_enum! {
    /// What a node is doing, sent in its heartbeat and in its fault frames.
    pub enum NodeState {
        /// Starting up; not yet sending or obeying targets.
        Booting = 0,
        /// Normal control.
        Operational = 1,
        /// Holding the hand still after a fault that may clear (e.g. lost heartbeat).
        SafeHold = 2,
        /// Stopped after a fault that needs a reset or a new model.
        Fault = 3,
        /// Receiving a model, or holding a stored one until a safe moment (controller);
        /// the running model still controls the hand.
        Updating = 4,
    }
}

wire_enum! {
    /// Which flash slot of the A/B model store the controller runs.
    pub enum ModelSlot {
        /// No valid model: the controller stays in safe-hold.
        None = 0,
        /// Slot A.
        A = 1,
        /// Slot B.
        B = 2,
    }
}

wire_enum! {
    /// Why a fault frame was sent. The detail byte and value word of [`Fault`] mean what
    /// each variant says; where none is named the detail is [`DETAIL_NONE`] and the value 0.
    pub enum FaultReason {
        /// Every fault this node signalled before has cleared.
        Cleared = 0x00,
        /// No valid model in either slot.
        NoModel = 0x01,
        /// The stored model does not decode; detail: the model decoder's reason code.
        ModelRejected = 0x02,
        /// The model decodes but this firmware cannot run it (e.g. its control period or
        /// time base); detail: a firmware-defined sub-code.
        ModelIncompatible = 0x03,
        /// A new model's trial failed (a fault before it was confirmed): the controller
        /// went back to the other slot; detail: the reverted slot (1 A, 2 B).
        ModelReverted = 0x04,
        /// An EMG channel is flat (electrode off); detail: channel; value: ms flat.
        EmgFlat = 0x10,
        /// An EMG channel is saturated; detail: channel; value: ms saturated.
        EmgSaturated = 0x11,
        /// Joint-state frames stopped (controller); detail: joint group; value: ms since last.
        JointStateTimeout = 0x20,
        /// Touch frames stopped (controller); value: ms since last.
        TouchTimeout = 0x21,
        /// Joint-target frames stopped (hand); detail: joint group; value: ms since last.
        JointTargetTimeout = 0x22,
        /// A joint motor failed or stalled (hand); detail: joint index.
        MotorFault = 0x23,
        /// The hand reports that it is not operational (controller): detail: the hand's
        /// [`NodeState`] from its heartbeat, or 0xFF after a fault frame of the hand.
        HandNotOperational = 0x24,
        /// A peer's heartbeat stopped; detail: its [`Node`] value; value: ms since last.
        HeartbeatLost = 0x30,
        /// The CAN controller went bus-off and recovered; value: bus-off count since boot.
        BusOffRecovered = 0x40,
        /// Received frames were lost to a full queue; value: frames lost (saturating).
        RxOverrun = 0x41,
        /// The node restarted from its watchdog.
        WatchdogReset = 0x50,
        /// A control tick missed its deadline; value: µs late (saturating).
        TickOverrun = 0x51,
        /// The network step failed (controller): the targets are held.
        NetworkStepFailed = 0x52,
        /// A stored update waits for a safe moment to run (controller, informational,
        /// repeated every second while it waits); detail: its slot (1 A, 2 B).
        UpdatePending = 0x60,
    }
}

wire_enum! {
    /// What a [`TransferAck`] acknowledges.
    pub enum AckStatus {
        /// `Begin` accepted, slot erased: send from `next_seq` (0).
        Ready = 1,
        /// Segments before `next_seq` are stored; send from `next_seq` on.
        Progress = 2,
        /// `End` accepted: the image is stored, its CRC (in `crc32`) and its signature
        /// verified, and the model decoder accepted it.
        Complete = 3,
    }
}

wire_enum! {
    /// Why a model transfer was aborted (by either side). The detail byte and value word
    /// of [`TransferAbort`] mean what each variant says; otherwise they are
    /// [`DETAIL_NONE`] and 0.
    pub enum AbortReason {
        /// The announced size exceeds the slot; value: the largest size accepted.
        SizeTooLarge = 0x01,
        /// The announced size is 0.
        EmptyImage = 0x02,
        /// The CRC of the received image differs from the announced one; value: the CRC
        /// computed.
        CrcMismatch = 0x03,
        /// `End` announced a different size or CRC than `Begin`.
        EndMismatch = 0x04,
        /// A segment outside the image or the granted window, or too many retransmissions.
        OutOfOrder = 0x05,
        /// The peer went silent for longer than the transfer timeout.
        Timeout = 0x06,
        /// Erasing, writing or reading back flash failed; value: byte offset in the slot.
        FlashWriteFailed = 0x07,
        /// The model decoder refused the image; detail: the decoder's reason code.
        ModelInvalid = 0x08,
        /// The model is valid but this firmware cannot run it; detail: firmware sub-code.
        Incompatible = 0x09,
        /// The controller cannot take a transfer now (e.g. still booting, or its flash is
        /// in use).
        Busy = 0x0A,
        /// `Data` or `End` without a transfer in progress.
        NotInTransfer = 0x0B,
        /// The sender gave up (e.g. the user cancelled).
        Cancelled = 0x0C,
        /// The model is not signed (a version-3 file without a signer, or an older format
        /// version, which has no signature; detail: its version).
        Unsigned = 0x0D,
        /// The model is signed by another key than the clinic's this firmware trusts.
        WrongKey = 0x0E,
        /// The signature, in the trusted key's name, does not verify over the model (a
        /// forgery or a changed byte).
        BadSignature = 0x0F,
        /// The model's counter is not above the running model's (a replayed older model);
        /// value: the running model's counter (its low 32 bits).
        Rollback = 0x10,
    }
}

/// Detail byte meaning "not applicable".
pub const DETAIL_NONE: u8 = 0xFF;

/// Joint angles per joint frame.
pub const JOINTS_PER_FRAME: usize = 4;
/// Joint frames per direction (`JOINT_COUNT / JOINTS_PER_FRAME`).
pub const JOINT_GROUPS: usize = JOINT_COUNT / JOINTS_PER_FRAME;
const _: () = assert!(JOINT_GROUPS * JOINTS_PER_FRAME == JOINT_COUNT);

/// One of the four joint frames: group `g` carries joints `4g..4g+4` in the joint order
/// of `shared::joints`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct JointGroup(u8);

impl JointGroup {
    /// All groups in order.
    pub const ALL: [JointGroup; JOINT_GROUPS] =
        [JointGroup(0), JointGroup(1), JointGroup(2), JointGroup(3)];

    /// Group `index`, if `index < JOINT_GROUPS`.
    pub const fn new(index: u8) -> Option<JointGroup> {
        if (index as usize) < JOINT_GROUPS {
            Some(JointGroup(index))
        } else {
            None
        }
    }

    /// 0..JOINT_GROUPS.
    pub const fn index(self) -> u8 {
        self.0
    }

    /// Indices into the joint table of this group's joints.
    pub const fn joints(self) -> Range<usize> {
        let first = self.0 as usize * JOINTS_PER_FRAME;
        first..first + JOINTS_PER_FRAME
    }
}

/// Four joint angles in centidegrees (0.01°, `i16`: -327.68°..327.67°), for
/// [`super::Message::JointTargets`] and [`super::Message::JointStates`].
///
/// Any `i16` is carried; a receiver clamps to the joint's range (shared::joints), so a
/// corrupt or hostile target cannot drive a joint past its limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct JointAngles {
    /// Which four joints: the frame's ID.
    pub group: JointGroup,
    /// The group's angles in joint order.
    pub angles: [Centidegrees; JOINTS_PER_FRAME],
}

impl JointAngles {
    /// The group's angles from raw centidegrees in joint order.
    pub const fn from_centideg(group: JointGroup, centideg: [i16; JOINTS_PER_FRAME]) -> Self {
        let mut angles = [Centidegrees::new(0); JOINTS_PER_FRAME];
        let mut k = 0;
        while k < JOINTS_PER_FRAME {
            angles[k] = Centidegrees::new(centideg[k]);
            k += 1;
        }
        JointAngles { group, angles }
    }

    /// The group's angles as raw centidegrees in joint order.
    pub const fn centideg(&self) -> [i16; JOINTS_PER_FRAME] {
        let mut out = [0; JOINTS_PER_FRAME];
        let mut k = 0;
        while k < JOINTS_PER_FRAME {
            out[k] = self.angles[k].get();
            k += 1;
        }
        out
    }

    /// The four frames' contents for all 16 joints, in group order.
    pub fn split(all: &[i16; JOINT_COUNT]) -> [JointAngles; JOINT_GROUPS] {
        JointGroup::ALL.map(|group| {
            let mut angles = [Centidegrees::new(0); JOINTS_PER_FRAME];
            for (dst, src) in angles.iter_mut().zip(all.iter().skip(group.joints().start)) {
                *dst = Centidegrees::new(*src);
            }
            JointAngles { group, angles }
        })
    }

    /// Writes this group's angles into their places of a full joint array.
    pub fn write_into(&self, all: &mut [i16; JOINT_COUNT]) {
        for (dst, src) in all
            .iter_mut()
            .skip(self.group.joints().start)
            .zip(self.angles)
        {
            *dst = src.get();
        }
    }
}

/// A set of the five fingertip sensors (bit `i` = sensor `i` of `shared::joints::TOUCH_NAMES`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TouchMask(u8);

impl TouchMask {
    /// Bits that name a sensor.
    pub const VALID_BITS: u8 = (1 << TOUCH_COUNT) - 1;
    /// No sensor.
    pub const EMPTY: TouchMask = TouchMask(0);

    /// The set with these bits, if no bit above the fifth is set.
    pub const fn from_bits(bits: u8) -> Option<TouchMask> {
        if bits & !Self::VALID_BITS == 0 {
            Some(TouchMask(bits))
        } else {
            None
        }
    }

    /// The set of the sensors that are `true`.
    pub fn from_array(sensors: [bool; TOUCH_COUNT]) -> TouchMask {
        let bits = sensors
            .iter()
            .enumerate()
            .fold(0u8, |acc, (i, &on)| acc | (u8::from(on) << i));
        TouchMask(bits)
    }

    /// The raw bits (only the low five may be set).
    pub const fn bits(self) -> u8 {
        self.0
    }

    /// Whether sensor `index` is in the set (false for an index past the sensors).
    pub const fn contains(self, index: usize) -> bool {
        index < TOUCH_COUNT && (self.0 >> index) & 1 == 1
    }

    /// One `bool` per sensor.
    pub fn to_array(self) -> [bool; TOUCH_COUNT] {
        core::array::from_fn(|i| self.contains(i))
    }
}

/// Fingertip contacts, from the hand every control cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Touch {
    /// Sensors in contact (the network's input `c`).
    pub touched: TouchMask,
    /// Sensors the hand knows to be broken: their `touched` bit is meaningless.
    pub faulty: TouchMask,
    /// Increments (wrapping) with every touch frame, so a stale repeat is detectable.
    pub counter: u8,
}

/// The controller's heartbeat.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ControllerHeartbeat {
    /// What the controller is doing.
    pub state: NodeState,
    /// Increments (wrapping) with every heartbeat.
    pub counter: u8,
    /// The slot whose model the controller runs ([`ModelSlot::None`] without one).
    pub active_slot: ModelSlot,
    /// [`super::PROTOCOL_VERSION`] of the sender.
    pub protocol_version: u8,
    /// [`super::IMAGE_CRC`] of the image in the active slot (0 with no model): the value
    /// a flasher compares with the CRC of the file it sent.
    pub model_crc32: u32,
}

/// The hand's heartbeat.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct HandHeartbeat {
    /// What the hand is doing.
    pub state: NodeState,
    /// Increments (wrapping) with every heartbeat.
    pub counter: u8,
    /// [`super::PROTOCOL_VERSION`] of the sender.
    pub protocol_version: u8,
}

/// An emergency/fault report (from the controller or from the hand).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Fault {
    /// What happened; it says what `detail` and `value` hold.
    pub reason: FaultReason,
    /// Channel, joint, group, node or sub-code as the reason says; else [`DETAIL_NONE`].
    pub detail: u8,
    /// The state the sender is in after the fault (e.g. safe-hold).
    pub state: NodeState,
    /// Increments (wrapping) with every fault frame of this sender, so a lost one shows.
    pub counter: u8,
    /// Reason-specific quantity (ms since the last frame for timeouts, ...), else 0.
    pub value: u16,
}

/// Flasher → controller: start a transfer of an image into the inactive slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TransferBegin {
    /// Image length in bytes.
    pub size: u32,
    /// [`super::IMAGE_CRC`] of the whole image.
    pub crc32: u32,
}

/// Flasher → controller: segment `seq` carries image bytes `6·seq .. 6·seq + 6`; past
/// the end of the image the sender writes zeros and the receiver ignores them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TransferData {
    /// The segment's number; a valid one is below [`segment_count`](super::segment_count) of the
    /// image.
    pub seq: u16,
    /// Image bytes `6·seq .. 6·seq + 6` (zeros past the end of the image).
    pub bytes: [u8; super::SEGMENT_BYTES],
}

/// Flasher → controller: all segments sent; verify and commit. Repeats `Begin`'s fields
/// so that it cannot finish a different transfer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TransferEnd {
    /// Image length in bytes, as in `Begin`.
    pub size: u32,
    /// [`super::IMAGE_CRC`] of the whole image, as in `Begin`.
    pub crc32: u32,
}

/// Controller → flasher: flow control and completion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TransferAck {
    /// What is acknowledged.
    pub status: AckStatus,
    /// Segments the flasher may send from `next_seq` on before it waits for the next
    /// ack; 0 = wait (the controller is busy, e.g. writing flash).
    pub window: u8,
    /// The first segment not yet stored (everything before it is). After a gap the
    /// controller sends `Progress` with the missing segment here: the flasher resends
    /// from there.
    pub next_seq: u16,
    /// `Ready`, `Progress`: the CRC announced in `Begin` (which transfer this is).
    /// `Complete`: the CRC the controller computed over the stored image.
    pub crc32: u32,
}

/// Either side: the transfer is over and failed. The controller keeps running (or
/// booting) the model in its active slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TransferAbort {
    /// Why; it says what `detail` and `value` hold.
    pub reason: AbortReason,
    /// Sub-code as the reason says, else [`DETAIL_NONE`].
    pub detail: u8,
    /// The sender's next expected (controller) or next unsent (flasher) segment.
    pub next_seq: u16,
    /// Reason-specific (computed CRC, size limit, flash offset), else 0.
    pub value: u32,
}
