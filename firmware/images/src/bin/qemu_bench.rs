//! The benchmark image (`cargo xtask fw bench`): the controller of the QEMU board calls
//! `on_sample` between two marker functions whose addresses the host reads from this ELF;
//! QEMU's exec trace (`-singlestep -d exec,nochain`) counts the instructions executed
//! between them. Each measured call's kind is printed at the end, in call order.
//!
//! Kinds: 0 a sample (feature chain only), 1 a sample that completes a TEMG window,
//! 2 a sample with a control tick (features + network + targets + frame packing + queue),
//! then the parts alone: 3 `FeatureExtractor::push` (7 when it completes a window),
//! 4 `PackedNet::step_with` the controller's `DspLayer` kernel (its network step), 8 the same
//! for the layered wiring (`model-layered.myogrip`), 5 Eq. 19 targets and packing the four
//! joint-target frames, 9 one step of the signature check of the vectors' model (what a
//! poll runs during a transfer's check), 10 the whole check in one call. The
//! host subtracts the markers' own cost, measured by kind 6 (an empty measurement).
#![no_std]
#![no_main]

use heapless::Vec;
use myogrip_firmware::boards::qemu::adc::VectorAdc;
use myogrip_firmware::boards::qemu::hand::ScriptedHand;
use myogrip_firmware::boards::qemu::{self, QemuController, QemuFlash, boot, sample_time_us};
use myogrip_firmware::controller::CLINIC_KEY;
use myogrip_firmware::controller::ports::EmgAdc;
use myogrip_firmware::kernels::DspLayer;
use myogrip_shared::emg::FeatureExtractor;
use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::model::Model;
use myogrip_shared::model::verify::{TrustedKey, Verification};
use myogrip_shared::network::{NetState, PACK_LANES, PackedNet, Topology, targets_centideg};
use myogrip_shared::protocol::{JointAngles, Message, RawFrame, encode_raw};

const MODEL: &[u8] = include_bytes!("../../../../shared/vectors/model.myogrip");
const MODEL_LAYERED: &[u8] = include_bytes!("../../../../shared/vectors/model-layered.myogrip");
/// Samples run before measuring, so filters, windows and the hand are in steady state.
const WARM_UP: u32 = 100;
/// Samples measured: about 15 ticks.
const MEASURED: u32 = 400;
/// Measurements of each part alone.
const PART_RUNS: usize = 8;

// The markers' bodies are `nop`s: inline assembly is an effect LLVM keeps, so the calls
// stay; different bodies, so that LLVM's function merging cannot fold them into one.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn myogrip_bench_start() {
    cortex_m::asm::nop();
}

#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn myogrip_bench_end() {
    cortex_m::asm::nop();
    cortex_m::asm::nop();
}

/// `f` between the markers.
#[inline(always)]
fn measured<T>(f: impl FnOnce() -> T) -> T {
    myogrip_bench_start();
    let out = f();
    myogrip_bench_end();
    out
}

#[cortex_m_rt::entry]
fn main() -> ! {
    let mut kinds: Vec<u8, 640> = Vec::new();
    let mut dev: QemuController = boot(QemuFlash::new(), 0);
    if dev.provision(MODEL).is_err() {
        defmt::error!("the vectors' model was refused");
        qemu::exit(1);
    }
    let mut adc = VectorAdc::new(qemu::EMG_VECTOR.rows(), 3);
    let mut hand = ScriptedHand::default();
    let mut sample = [0i16; 3];
    let painted = qemu::stack::paint();
    let mut n = 0u32;
    while n < WARM_UP + MEASURED && adc.read(&mut sample) {
        n += 1;
        let now = sample_time_us(u64::from(n));
        let frames_before = dev.counters().feature_frames;
        let ticked = if n > WARM_UP {
            measured(|| dev.on_sample(&sample, now))
        } else {
            dev.on_sample(&sample, now)
        };
        if n > WARM_UP {
            let window = dev.counters().feature_frames != frames_before;
            let kind = if ticked { 2 } else { u8::from(window) };
            kinds.push(kind).ok();
        }
        if ticked {
            hand.cycle(&mut dev, 0);
        }
        hand.heartbeat(&mut dev, now);
        dev.poll(now);
        while dev.bus_mut().pop_sent().is_some() {}
    }
    let stack_peak = painted.peak();
    let ok = dev.faults().is_empty() && hand.dropped == 0;

    // The parts alone, on the same model.
    let Ok(model) = Model::decode(MODEL) else {
        qemu::exit(1)
    };
    let Ok(mut extractor) = FeatureExtractor::new(&model.features) else {
        qemu::exit(1)
    };
    // The network as the controller runs it: packed weights in RAM on a word boundary, the
    // firmware's layer kernel.
    #[repr(C, align(4))]
    struct Packed([[i16; PACK_LANES]; PackedNet::groups(Topology::DEFAULT)]);
    let mut packed = Packed([[0; PACK_LANES]; PackedNet::groups(Topology::DEFAULT)]);
    let Ok(network) = PackedNet::pack(model.topology, model.quant_weights(), &mut packed.0) else {
        qemu::exit(1)
    };
    let mut state = NetState::new();
    let mut adc = VectorAdc::new(qemu::EMG_VECTOR.rows(), 3);
    for _ in 0..PART_RUNS {
        adc.read(&mut sample);
        let window = measured(|| extractor.push(&sample).is_some());
        kinds.push(if window { 7 } else { 3 }).ok();
    }
    let inputs = [1200i16, -300, 4000, 16384, 0, 0, 16384, 0];
    let mut outputs = [0i16; JOINT_COUNT];
    for _ in 0..PART_RUNS {
        let ok = measured(
            || match network.step_with(&DspLayer, &packed.0, &mut state, &inputs) {
                Ok(y) => {
                    outputs.copy_from_slice(y);
                    true
                }
                Err(_) => false,
            },
        );
        kinds.push(if ok { 4 } else { 255 }).ok();
    }
    // The layered wiring's step, packed into the same buffer.
    let Ok(layered) = Model::decode(MODEL_LAYERED) else {
        qemu::exit(1)
    };
    let Ok(layered_net) = PackedNet::pack(layered.topology, layered.quant_weights(), &mut packed.0)
    else {
        qemu::exit(1)
    };
    let mut layered_state = NetState::new();
    for _ in 0..PART_RUNS {
        let ok = measured(|| {
            layered_net
                .step_with(&DspLayer, &packed.0, &mut layered_state, &inputs)
                .is_ok()
        });
        kinds.push(if ok { 8 } else { 255 }).ok();
    }
    let mut frames = [RawFrame::default(); 4];
    for _ in 0..PART_RUNS {
        measured(|| {
            let targets = targets_centideg(&outputs);
            for (frame, group) in frames.iter_mut().zip(JointAngles::split(&targets)) {
                *frame = encode_raw(&Message::JointTargets(group));
            }
        });
        kinds.push(5).ok();
    }
    for _ in 0..PART_RUNS {
        measured(|| ());
        kinds.push(6).ok();
    }
    core::hint::black_box(&frames);
    // The signature check of the vectors' model: each step as a transfer runs it (one per
    // poll), then the whole check in one call.
    let Some(key) = TrustedKey::new(&CLINIC_KEY) else {
        qemu::exit(1)
    };
    let painted = qemu::stack::paint();
    let Ok(mut check) = Verification::start(MODEL, &key) else {
        defmt::error!("the vectors' model is not signed with the build's key");
        qemu::exit(1)
    };
    loop {
        let outcome = measured(|| check.step(MODEL, &key));
        kinds.push(9).ok();
        match outcome {
            None => {}
            Some(Ok(())) => break,
            Some(Err(_)) => qemu::exit(1),
        }
    }
    // What a poll's step needs beyond the poll itself (in `transfer_work`).
    let verify_stack_peak = painted.peak();
    let verified = measured(|| Verification::run(MODEL, &key).is_ok());
    kinds.push(if verified { 10 } else { 255 }).ok();
    defmt::println!("bench kinds {=[u8]}", &kinds[..]);
    defmt::println!(
        "bench controller_bytes {=usize} flash_model_bytes {=usize} stack_peak {=usize} verify_stack_peak {=usize}",
        core::mem::size_of::<QemuController>(),
        core::mem::size_of::<QemuFlash>(),
        stack_peak,
        verify_stack_peak
    );
    qemu::exit(i32::from(!ok))
}
