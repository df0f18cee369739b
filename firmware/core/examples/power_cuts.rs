//! A random sample of power cuts and corrupted writes over many model transfers (issue
//! 15, docs/safety.md H5): each sample boots a device that runs a signed model (in one
//! slot, or one in each), sends it a newer signed model with the flash set to cut the
//! power at a random byte of a random write or erase of the transfer, or to corrupt a
//! random write, reboots it, and checks that it runs a model it ran or was sent, signed
//! by the clinic's key (the reference check), with that model's counter as its floor,
//! never none; after a cut that left the old model, the same update goes through.
//!
//! `cargo run --release -p myogrip-firmware --example power_cuts -- --samples N [--seed S]`
//! (CI runs a small N; the lab note docs/lab-notes/2026-12-21-signing.md has the 10^6 run).
use std::process::ExitCode;

use ed25519_dalek::SigningKey;
use myogrip_firmware::controller::sim::flasher::{Flasher, Outcome, Seg};
use myogrip_firmware::controller::sim::{SimBus, SimFlash, SimWatchdog};
use myogrip_firmware::controller::{Controller, DeviceConfig};
use myogrip_shared::model::{MAX_MODEL_BYTES, Model};
use myogrip_shared::network::{QuantWeights, Topology};
use myogrip_shared::protocol::{ModelSlot, image_crc32};

type Flash = SimFlash<16384, 8, 2048>;
type Device = Controller<SimBus, Flash, SimWatchdog>;

/// Models of the pool: small (4 hidden neurons, as the shipped agent), so a sample is fast.
const POOL: u64 = 8;
/// Samples of one set-up (a pair of models) before the next.
const PER_SETUP: u64 = 64;

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Model `i` of the pool, signed with the test key at counter `10 + i`.
fn model(i: u64, key: &SigningKey) -> Vec<u8> {
    let topology = Topology {
        hidden: 4,
        ..Topology::for_channels(3)
    };
    let mut state = i;
    let weights: Vec<u8> = (0..topology.param_count())
        .flat_map(|_| ((splitmix(&mut state) >> 52) as i16 - 2048).to_le_bytes())
        .collect();
    let quant = QuantWeights {
        hidden_shift: 12,
        output_shift: 12,
        bytes: &weights,
    };
    let mut m = Model::with_defaults(3, quant);
    m.topology = topology;
    let mut file = vec![0u8; MAX_MODEL_BYTES];
    let n = m.encode(&mut file).expect("a valid model");
    file.truncate(n);
    myogrip_keys::sign(&mut file, key, 10 + i).expect("signing");
    file
}

fn boot(flash: Flash) -> Device {
    Controller::new(
        SimBus::new(),
        flash,
        SimWatchdog::default(),
        DeviceConfig::PAPER,
        0,
    )
}

fn send(dev: &mut Device, image: &[u8]) -> Outcome {
    let mut now = 0;
    Flasher::new(image).run(dev, &mut now, |_, _| Seg::Send)
}

struct Counts {
    samples: u64,
    cuts: u64,
    corruptions: u64,
    new_after: u64,
    retried: u64,
}

fn main() -> ExitCode {
    let mut samples = 1000u64;
    let mut seed = 15u64;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let value = args.next().and_then(|v| v.parse().ok());
        match (arg.as_str(), value) {
            ("--samples", Some(v)) => samples = v,
            ("--seed", Some(v)) => seed = v,
            _ => {
                eprintln!("usage: power_cuts [--samples N] [--seed S]");
                return ExitCode::FAILURE;
            }
        }
    }
    let key = myogrip_keys::test_key();
    let public = key.verifying_key();
    let pool: Vec<Vec<u8>> = (0..POOL).map(|i| model(i, &key)).collect();
    let mut rng = seed;
    let mut c = Counts {
        samples: 0,
        cuts: 0,
        corruptions: 0,
        new_after: 0,
        retried: 0,
    };
    let started = std::time::Instant::now();
    while c.samples < samples {
        // A set-up: the running model (and maybe an older one in the other slot), and a
        // newer model to send.
        let a = (splitmix(&mut rng) % (POOL - 2)) as usize;
        let old = a + 1 + (splitmix(&mut rng) % (POOL - 2 - a as u64)) as usize;
        let new = old + 1 + (splitmix(&mut rng) % (POOL - 1 - old as u64)) as usize;
        let two_slots = splitmix(&mut rng) & 1 == 1;
        let mut dev = boot(Flash::new());
        if two_slots {
            assert_eq!(dev.provision(&pool[a]), Ok(ModelSlot::A));
        }
        assert!(dev.provision(&pool[old]).is_ok());
        let (_, base, _) = dev.into_parts();
        let ops = {
            let mut dev = boot(base.reboot());
            let before = dev.flash().ops();
            assert!(matches!(
                send(&mut dev, &pool[new]),
                Outcome::Complete { .. }
            ));
            dev.flash().ops() - before
        };
        for _ in 0..PER_SETUP.min(samples - c.samples) {
            let mut dev = boot(base.reboot());
            let op = (splitmix(&mut rng) % u64::from(ops)) as u32;
            let corrupt = splitmix(&mut rng).is_multiple_of(4);
            if corrupt {
                dev.flash_mut().corrupt_write_at(op);
                c.corruptions += 1;
            } else {
                let byte = (splitmix(&mut rng) % 97) as usize;
                dev.flash_mut().cut_power_at_byte(op, byte);
                c.cuts += 1;
            }
            send(&mut dev, &pool[new]);
            let (_, flash, _) = dev.into_parts();
            let mut dev = boot(flash.reboot());
            let crc = dev.active_model_crc();
            let runs = [old, new]
                .into_iter()
                .find(|&i| image_crc32(&pool[i]) == crc);
            let Some(runs) = runs else {
                eprintln!(
                    "sample {}: runs {crc:08x}, neither the old nor the new model (op {op}, corrupt {corrupt})",
                    c.samples
                );
                return ExitCode::FAILURE;
            };
            let signed = myogrip_keys::check(&pool[runs], &public).is_some_and(|k| k.verified);
            if !signed || dev.active_counter() != 10 + runs as u64 {
                eprintln!(
                    "sample {}: the running model is not the signed one or its floor is wrong",
                    c.samples
                );
                return ExitCode::FAILURE;
            }
            if runs == new {
                c.new_after += 1;
            } else if splitmix(&mut rng).is_multiple_of(16) {
                // The old model runs: the floor never refuses the update.
                c.retried += 1;
                if !matches!(send(&mut dev, &pool[new]), Outcome::Complete { .. }) {
                    eprintln!("sample {}: the update is refused after the cut", c.samples);
                    return ExitCode::FAILURE;
                }
            }
            c.samples += 1;
        }
    }
    println!(
        "power_cuts: {} transfers, each cut ({} power cuts at a random byte of a random write or erase, {} corrupted writes), from {} set-ups, seed {seed}: every reboot ran a signed model it ran or was sent ({} the new one); {} retried updates all completed; {:.1} s",
        c.samples,
        c.cuts,
        c.corruptions,
        c.samples.div_ceil(PER_SETUP),
        c.new_after,
        c.retried,
        started.elapsed().as_secs_f64()
    );
    ExitCode::SUCCESS
}
