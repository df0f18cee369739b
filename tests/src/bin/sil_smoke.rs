//! SIL smoke test: the protocol's frames cross a real `vcan0` through SocketCAN.
//!
//! Runs inside the vcan VM (`cargo xtask sil`), not on a host without CAN. A libtest-mimic
//! harness ([`myogrip_tests::run`]): the standard test output and arguments; exits
//! non-zero if anything failed.
#![forbid(unsafe_code)]
use std::process::ExitCode;
use std::time::Duration;

use myogrip_tests::Trial;

use myogrip_shared::protocol::{
    self, AbortReason, AckStatus, ControllerHeartbeat, DecodeError, Fault, FaultReason,
    HandHeartbeat, JointAngles, JointGroup, Message, ModelSlot, NodeState, PROTOCOL_VERSION, Touch,
    TouchMask, TransferAbort, TransferAck, TransferBegin, TransferData, TransferEnd,
};
use socketcan::{
    CanFilter, CanFrame, CanInterface, CanSocket, EmbeddedFrame, ExtendedId, Socket, SocketOptions,
    StandardId,
};

const IFACE: &str = "vcan0";
/// Long enough for a loaded emulated CPU, short enough that a lost frame fails fast.
const READ_TIMEOUT: Duration = Duration::from_secs(2);

/// The runner's own argument (xtask/src/sil/mod.rs registers it): taken out of the
/// command line before libtest's arguments are read.
const QUOTED_FLAG: &str = "--quoted";

type TestResult = Result<(), String>;
/// A test: its name and its body.
type Test = (&'static str, fn() -> TestResult);

fn main() -> ExitCode {
    let tests: &[Test] = &[
        (
            "the_runner_passes_files_args_and_env",
            the_runner_passes_files_args_and_env,
        ),
        ("vcan0_is_up", vcan0_is_up),
        (
            "every_message_kind_crosses_the_bus",
            every_message_kind_crosses_the_bus,
        ),
        (
            "a_burst_arrives_in_order_with_clean_counters",
            a_burst_arrives_in_order_with_clean_counters,
        ),
        ("a_filter_passes_only_its_id", a_filter_passes_only_its_id),
        (
            "foreign_frames_are_rejected_with_their_reason",
            foreign_frames_are_rejected_with_their_reason,
        ),
        (
            "a_second_vcan_can_be_created_and_is_separate",
            a_second_vcan_can_be_created_and_is_separate,
        ),
    ];
    myogrip_tests::run(&[QUOTED_FLAG], |_| {
        tests
            .iter()
            .map(|&(name, test)| Trial::test(name, move || test().map_err(Into::into)))
            .collect()
    })
}

fn open(iface: &str) -> Result<CanSocket, String> {
    let socket = CanSocket::open(iface).map_err(|e| format!("open {iface}: {e}"))?;
    socket
        .set_read_timeout(READ_TIMEOUT)
        .map_err(|e| format!("read timeout on {iface}: {e}"))?;
    Ok(socket)
}

fn send(socket: &CanSocket, msg: &Message) -> TestResult {
    let frame: CanFrame = protocol::encode(msg).ok_or_else(|| format!("cannot encode {msg:?}"))?;
    socket
        .write_frame(&frame)
        .map_err(|e| format!("write {msg:?}: {e}"))
}

fn receive(socket: &CanSocket) -> Result<CanFrame, String> {
    socket.read_frame().map_err(|e| format!("read: {e}"))
}

/// A counter of the interface from sysfs (`/sys/class/net/IFACE/statistics/NAME`).
fn counter(iface: &str, name: &str) -> Result<u64, String> {
    let path = format!("/sys/class/net/{iface}/statistics/{name}");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
    text.trim().parse().map_err(|e| format!("{path}: {e}"))
}

const ERROR_COUNTERS: &[&str] = &["tx_errors", "rx_errors", "tx_dropped", "rx_dropped"];

/// What `xtask/src/sil/mod.rs` registers for this binary (args, env, files), and the
/// guest layout its docs promise.
fn the_runner_passes_files_args_and_env() -> TestResult {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args != ["--quoted", "it's a test"] {
        return Err(format!("arguments {args:?}"));
    }
    let env = |key: &str| std::env::var(key).map_err(|e| format!("${key}: {e}"));
    if env("MYOGRIP_SIL_SMOKE")? != "from the runner" {
        return Err("MYOGRIP_SIL_SMOKE has the wrong value".to_owned());
    }
    let root = env("MYOGRIP_SIL_ROOT")?;
    let cwd = std::env::current_dir().map_err(|e| e.to_string())?;
    if cwd != std::path::Path::new(&root) {
        return Err(format!(
            "working folder {} instead of {root}",
            cwd.display()
        ));
    }
    let manifest = std::fs::read_to_string("tests/Cargo.toml")
        .map_err(|e| format!("tests/Cargo.toml below {root}: {e}"))?;
    if !manifest.contains("name = \"myogrip-tests\"") {
        return Err("tests/Cargo.toml is not this crate's manifest".to_owned());
    }
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    if exe.parent() != Some(std::path::Path::new(&env("MYOGRIP_SIL_BIN")?)) {
        return Err(format!("running from {}", exe.display()));
    }
    Ok(())
}

fn vcan0_is_up() -> TestResult {
    let details = CanInterface::open(IFACE)
        .and_then(|i| i.details())
        .map_err(|e| format!("netlink details of {IFACE}: {e}"))?;
    if !details.is_up {
        return Err(format!("{IFACE} is down: {details:?}"));
    }
    let kind = std::fs::read_to_string(format!("/sys/class/net/{IFACE}/type"))
        .map_err(|e| e.to_string())?;
    // ARPHRD_CAN = 280.
    if kind.trim() != "280" {
        return Err(format!(
            "{IFACE} has link type {} instead of CAN (280)",
            kind.trim()
        ));
    }
    Ok(())
}

/// One message of every kind, with fields away from zero so a dropped byte shows.
fn one_of_each() -> Vec<Message> {
    let fault = Fault {
        reason: FaultReason::JointStateTimeout,
        detail: 3,
        state: NodeState::SafeHold,
        counter: 7,
        value: 0xBEEF,
    };
    let abort = TransferAbort {
        reason: AbortReason::CrcMismatch,
        detail: 0x12,
        next_seq: 0x0304,
        value: 0xDEAD_BEEF,
    };
    let mut messages = vec![
        Message::ControllerFault(fault),
        Message::HandFault(Fault {
            reason: FaultReason::MotorFault,
            ..fault
        }),
        Message::ControllerHeartbeat(ControllerHeartbeat {
            state: NodeState::Operational,
            counter: 200,
            active_slot: ModelSlot::B,
            protocol_version: PROTOCOL_VERSION,
            model_crc32: 0x1234_5678,
        }),
        Message::HandHeartbeat(HandHeartbeat {
            state: NodeState::Operational,
            counter: 255,
            protocol_version: PROTOCOL_VERSION,
        }),
        Message::Touch(Touch {
            touched: TouchMask::from_array([true, false, true, false, true]),
            faulty: TouchMask::from_array([false, true, false, false, false]),
            counter: 42,
        }),
        Message::TransferBegin(TransferBegin {
            size: 4_321,
            crc32: 0xCAFE_F00D,
        }),
        Message::TransferData(TransferData {
            seq: 513,
            bytes: [1, 2, 3, 250, 251, 252],
        }),
        Message::TransferEnd(TransferEnd {
            size: 4_321,
            crc32: 0xCAFE_F00D,
        }),
        Message::TransferAbortFromFlasher(abort),
        Message::TransferAck(TransferAck {
            status: AckStatus::Progress,
            window: 16,
            next_seq: 77,
            crc32: 0x0BAD_C0DE,
        }),
        Message::TransferAbortFromController(abort),
    ];
    for group in JointGroup::ALL {
        let base = i16::from(group.index()) * 1000;
        let centideg = [base - 4500, base + 1, base + 9999, -base - 1];
        let angles = JointAngles::from_centideg(group, centideg);
        messages.push(Message::JointTargets(angles));
        messages.push(Message::JointStates(angles));
    }
    messages
}

fn every_message_kind_crosses_the_bus() -> TestResult {
    let (tx, rx) = (open(IFACE)?, open(IFACE)?);
    for msg in one_of_each() {
        send(&tx, &msg)?;
        let frame = receive(&rx)?;
        let expected = protocol::encode_raw(&msg);
        let id = match frame.id() {
            socketcan::Id::Standard(id) => u32::from(id.as_raw()),
            socketcan::Id::Extended(id) => return Err(format!("extended ID {id:?}")),
        };
        if id != expected.raw_id() || frame.data() != expected.data() {
            return Err(format!(
                "sent {msg:?} as {:#x} {:02x?}, received {id:#x} {:02x?}",
                expected.raw_id(),
                expected.data(),
                frame.data()
            ));
        }
        let decoded = protocol::decode(&frame).map_err(|e| format!("decode: {e:?}"))?;
        if decoded != msg {
            return Err(format!("sent {msg:?}, decoded {decoded:?}"));
        }
    }
    Ok(())
}

fn a_burst_arrives_in_order_with_clean_counters() -> TestResult {
    // A receiving socket buffers ~270 frames (default rmem); a reader keeps up by
    // draining after each window, as the model transfer does.
    const FRAMES: u16 = 1000;
    const WINDOW: u16 = 50;
    let (tx, rx) = (open(IFACE)?, open(IFACE)?);
    let tx_before = counter(IFACE, "tx_packets")?;
    let errors_before: Vec<u64> = ERROR_COUNTERS
        .iter()
        .map(|c| counter(IFACE, c))
        .collect::<Result<_, _>>()?;
    for start in (0..FRAMES).step_by(usize::from(WINDOW)) {
        let window = start..FRAMES.min(start + WINDOW);
        for seq in window.clone() {
            let mut bytes = [0u8; protocol::SEGMENT_BYTES];
            bytes[0] = (seq & 0xFF) as u8;
            bytes[5] = (seq >> 8) as u8;
            send(&tx, &Message::TransferData(TransferData { seq, bytes }))?;
        }
        for seq in window {
            let frame = receive(&rx).map_err(|e| format!("frame {seq} of {FRAMES}: {e}"))?;
            match protocol::decode(&frame) {
                Ok(Message::TransferData(data))
                    if data.seq == seq && data.bytes[0] == (seq & 0xFF) as u8 => {}
                other => {
                    return Err(format!(
                        "frame {seq}: expected TransferData {seq}, got {other:?}"
                    ));
                }
            }
        }
    }
    let sent = counter(IFACE, "tx_packets")? - tx_before;
    if sent != u64::from(FRAMES) {
        return Err(format!(
            "tx_packets grew by {sent}, {FRAMES} frames were sent"
        ));
    }
    for (name, before) in ERROR_COUNTERS.iter().zip(errors_before) {
        let now = counter(IFACE, name)?;
        if now != before {
            return Err(format!("{name} went from {before} to {now}"));
        }
    }
    Ok(())
}

fn a_filter_passes_only_its_id() -> TestResult {
    let touch_id = u32::from(protocol::id::TOUCH);
    let (tx, rx) = (open(IFACE)?, open(IFACE)?);
    rx.set_filters(&[CanFilter::new(touch_id, 0x7FF)])
        .map_err(|e| format!("set_filters: {e}"))?;
    let targets = one_of_each()
        .into_iter()
        .find(|m| matches!(m, Message::JointTargets(_)))
        .ok_or("no joint targets message")?;
    for counter in 0..5u8 {
        send(&tx, &targets)?;
        send(
            &tx,
            &Message::Touch(Touch {
                touched: TouchMask::EMPTY,
                faulty: TouchMask::EMPTY,
                counter,
            }),
        )?;
    }
    for expected in 0..5u8 {
        match protocol::decode(&receive(&rx)?) {
            Ok(Message::Touch(t)) if t.counter == expected => {}
            other => return Err(format!("expected Touch {expected}, got {other:?}")),
        }
    }
    // Nothing else may be queued: a short read must time out.
    rx.set_read_timeout(Duration::from_millis(200))
        .map_err(|e| e.to_string())?;
    match rx.read_frame() {
        Err(_) => Ok(()),
        Ok(frame) => Err(format!("the filter let {:?} through", frame.id())),
    }
}

fn foreign_frames_are_rejected_with_their_reason() -> TestResult {
    let (tx, rx) = (open(IFACE)?, open(IFACE)?);
    let unknown = StandardId::new(0x7FF).ok_or("0x7FF")?;
    let extended = ExtendedId::new(0x1234_5678).ok_or("extended id")?;
    let short_touch = StandardId::new(protocol::id::TOUCH).ok_or("touch id")?;
    let cases: [(CanFrame, DecodeError); 3] = [
        (
            CanFrame::new(unknown, &[1, 2]).ok_or("frame")?,
            DecodeError::UnknownId { id: 0x7FF },
        ),
        (
            CanFrame::new(extended, &[0; 8]).ok_or("frame")?,
            DecodeError::ExtendedId { id: 0x1234_5678 },
        ),
        (
            CanFrame::new(short_touch, &[0; 2]).ok_or("frame")?,
            DecodeError::WrongLength {
                id: protocol::id::TOUCH,
                expected: 3,
                found: 2,
            },
        ),
    ];
    for (frame, expected) in cases {
        tx.write_frame(&frame).map_err(|e| format!("write: {e}"))?;
        let got = protocol::decode(&receive(&rx)?);
        if got != Err(expected) {
            return Err(format!("expected {expected:?}, got {got:?}"));
        }
    }
    Ok(())
}

fn a_second_vcan_can_be_created_and_is_separate() -> TestResult {
    const NAME: &str = "vcan1";
    let iface = CanInterface::create_vcan(NAME, None).map_err(|e| format!("create {NAME}: {e}"))?;
    let result = (|| {
        iface
            .bring_up()
            .map_err(|e| format!("bring up {NAME}: {e}"))?;
        let (tx, rx, other) = (open(NAME)?, open(NAME)?, open(IFACE)?);
        let msg = one_of_each()[0];
        send(&tx, &msg)?;
        let got = protocol::decode(&receive(&rx)?);
        if got != Ok(msg) {
            return Err(format!("on {NAME}: sent {msg:?}, got {got:?}"));
        }
        other
            .set_read_timeout(Duration::from_millis(200))
            .map_err(|e| e.to_string())?;
        match other.read_frame() {
            Err(_) => Ok(()),
            Ok(frame) => Err(format!("{IFACE} saw {NAME}'s frame {:?}", frame.id())),
        }
    })();
    iface
        .delete()
        .map_err(|(_, e)| format!("delete {NAME}: {e}"))?;
    result
}
