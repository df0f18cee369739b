//! Software-in-the-loop over a real `vcan0` (inside the VM, `cargo xtask sil sil`): the
//! simulated hand (`myogrip-hand`), the firmware core (`myogrip-controller`) and the real
//! `myogrip flash` as separate processes. docs/sil.md describes the timing contract.
//!
//! `sil [--model FILE] [libtest arguments]` (default model `tests/data/agent-A1.myogrip`:
//! participant A, trained on dataset 1; how it was made: tests/data/README.md). A
//! libtest-mimic harness ([`myogrip_tests::run`]): the standard test output, with one
//! JSON line of numbers per measurement among it; exits non-zero on failure.
#![forbid(unsafe_code)]
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail, ensure};
use myogrip_can::link::{CanLink, SocketLink};
use myogrip_shared::model::{Model, TimeBase};
use myogrip_shared::protocol::{self, Message, NodeState, RawFrame, image_crc32};
use myogrip_tests::Trial;
use myogrip_world::emg_data::{Dataset, Participant, synthetic};
use myogrip_world::episode::{Outcome, Trace, run_episode, trace_csv};
use myogrip_world::physics::{HandWorld, WorldConfig, objects};
use myogrip_world::schedule::Env;

const IFACE: &str = "vcan0";
const DEFAULT_MODEL: &str = "tests/data/agent-A1.myogrip";
const WORK: &str = "/tmp/sil";
/// A whole episode under emulation: generous, the runner's boot timeout is the real bound.
const EPISODE_WALL: Duration = Duration::from_secs(400);
/// From spawning the hand or the controller to its readiness line, under emulation (the
/// hand builds its rapier world, the controller its EMG stream, before opening the bus).
const READY_WAIT: Duration = Duration::from_secs(60);

type Test = (&'static str, fn(&Ctx) -> Result<()>);

struct Ctx {
    model: PathBuf,
    image: Vec<u8>,
}

fn main() -> ExitCode {
    let tests: &[Test] = &[
        ("flash_then_pickup_cuboid0_is_the_trainers_episode", |c| {
            pickup(c, "Cuboid0")
        }),
        ("flash_then_pickup_sphere2_is_the_trainers_episode", |c| {
            pickup(c, "Sphere2")
        }),
        ("bad_models_are_refused_with_their_reason", rejections),
        (
            "untrusted_models_are_refused_while_the_hand_keeps_grasping",
            untrusted_models,
        ),
        (
            "an_update_during_a_grasp_waits_until_the_hand_has_let_go",
            update_during_grasp,
        ),
        (
            "five_percent_frame_loss_keeps_the_loop_grasping_cuboid0",
            |c| lossy(c, "Cuboid0"),
        ),
        (
            "five_percent_frame_loss_keeps_the_loop_grasping_sphere2",
            |c| lossy(c, "Sphere2"),
        ),
        (
            "silent_motors_lead_to_safe_hold_and_a_fault_frame",
            silent_motors,
        ),
        (
            "a_flat_emg_channel_leads_to_safe_hold_and_a_fault_frame",
            flat_emg,
        ),
        ("bus_off_leads_to_safe_hold_and_a_fault_frame", bus_off),
        (
            "latency_from_an_emg_step_to_the_first_changed_target",
            latency,
        ),
    ];
    let _ = std::fs::create_dir_all(WORK);
    myogrip_tests::run(&["--model"], |own| {
        let model = own
            .iter()
            .rev()
            .find(|(flag, _)| flag == "--model")
            .map_or_else(|| PathBuf::from(DEFAULT_MODEL), |(_, v)| PathBuf::from(v));
        let ctx = std::fs::read(&model)
            .map(|image| {
                Arc::new(Ctx {
                    model: model.clone(),
                    image,
                })
            })
            .map_err(|e| format!("{}: {e}", model.display()));
        tests
            .iter()
            .map(|&(name, run)| {
                let ctx = ctx.clone();
                Trial::test(name, move || {
                    let ctx = ctx?;
                    let started = Instant::now();
                    run(&ctx).map_err(|e| format!("{e:#}"))?;
                    println!("  ({:.1} s)", started.elapsed().as_secs_f64());
                    Ok(())
                })
            })
            .collect()
    })
}

// ---- processes -------------------------------------------------------------------------------

/// A child process that is killed (by its id) if the test lets go of it early.
struct Proc {
    name: &'static str,
    child: Child,
}

impl Proc {
    /// Starts `name` and returns once it has printed its readiness line on stderr
    /// (`NAME: on IFACE, …`, printed after its CAN socket is open, so no frame sent from
    /// then on is missed). Its stderr is passed through to ours.
    fn spawn(name: &'static str, args: &[&str]) -> Result<Proc> {
        let mut child = Command::new(name)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .with_context(|| format!("starting {name}"))?;
        let stderr = child.stderr.take().context("a piped stderr")?;
        let (ready_tx, ready_rx) = std::sync::mpsc::channel::<()>();
        let marker = format!("{name}: on ");
        std::thread::spawn(move || {
            use std::io::BufRead;
            let mut ready = Some(ready_tx);
            for line in std::io::BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                eprintln!("{line}");
                if line.starts_with(&marker)
                    && let Some(tx) = ready.take()
                {
                    let _ = tx.send(());
                }
            }
        });
        let mut proc = Proc { name, child };
        if ready_rx.recv_timeout(READY_WAIT).is_err() {
            let status = proc.child.try_wait()?;
            bail!(
                "{name} did not report ready within {READY_WAIT:?} (exit status so far: {status:?})"
            );
        }
        Ok(proc)
    }

    /// Waits for the exit; kills after `limit`.
    fn wait(&mut self, limit: Duration) -> Result<(ExitStatus, String)> {
        let end = Instant::now() + limit;
        loop {
            if let Some(status) = self.child.try_wait()? {
                let mut out = String::new();
                if let Some(mut s) = self.child.stdout.take() {
                    use std::io::Read;
                    let _ = s.read_to_string(&mut out);
                }
                return Ok((status, out));
            }
            if Instant::now() >= end {
                let _ = self.child.kill();
                let _ = self.child.wait();
                bail!("{} did not finish within {:?}", self.name, limit);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

fn path(name: &str) -> String {
    format!("{WORK}/{name}")
}

/// A hand listening on vcan0.
fn hand(args: &[&str]) -> Result<Proc> {
    let mut all = vec!["--iface", IFACE, "--lockstep", "--episodes", "1"];
    all.extend_from_slice(args);
    Proc::spawn("myogrip-hand", &all)
}

/// The firmware core listening on vcan0.
fn controller(args: &[&str]) -> Result<Proc> {
    let mut all = vec!["--iface", IFACE, "--participant", "A", "--dataset", "1"];
    all.extend_from_slice(args);
    Proc::spawn("myogrip-controller", &all)
}

/// `myogrip flash`: status and stderr.
fn flash(model: &Path, extra: &[&str]) -> Result<(ExitStatus, String)> {
    let out = Command::new("myogrip")
        .args(["flash", "--iface", IFACE, "--quiet", "--model"])
        .arg(model)
        .args(extra)
        .output()
        .context("running myogrip flash")?;
    Ok((
        out.status,
        String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout),
    ))
}

/// A listener on vcan0 collecting every frame in a thread.
struct Monitor {
    frames: Arc<Mutex<Vec<(Instant, RawFrame)>>>,
    stop: Arc<AtomicBool>,
}

impl Monitor {
    fn start() -> Result<Monitor> {
        let mut link = SocketLink::open(IFACE)?;
        let frames = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (f, s) = (frames.clone(), stop.clone());
        std::thread::spawn(move || {
            while !s.load(Ordering::SeqCst) {
                if let Ok(Some(frame)) = link.recv(Duration::from_millis(50)) {
                    f.lock().unwrap().push((Instant::now(), frame));
                }
            }
        });
        Ok(Monitor { frames, stop })
    }

    /// The last controller heartbeat seen.
    fn last_heartbeat(&self) -> Option<protocol::ControllerHeartbeat> {
        self.frames
            .lock()
            .unwrap()
            .iter()
            .rev()
            .find_map(|(_, f)| match protocol::decode(f) {
                Ok(Message::ControllerHeartbeat(h)) => Some(h),
                _ => None,
            })
    }

    /// Waits until a heartbeat newer than `since` arrives.
    fn heartbeat_after(&self, since: Instant) -> Result<protocol::ControllerHeartbeat> {
        let end = Instant::now() + Duration::from_secs(5);
        while Instant::now() < end {
            let found = self
                .frames
                .lock()
                .unwrap()
                .iter()
                .rev()
                .take_while(|(t, _)| *t > since)
                .find_map(|(_, f)| match protocol::decode(f) {
                    Ok(Message::ControllerHeartbeat(h)) => Some(h),
                    _ => None,
                });
            if let Some(h) = found {
                return Ok(h);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        bail!("no controller heartbeat within 5 s")
    }
}

impl Monitor {
    /// Every frame seen so far that decodes, with its arrival time.
    fn messages(&self) -> Vec<(Instant, Message)> {
        self.frames
            .lock()
            .unwrap()
            .iter()
            .filter_map(|(t, f)| Some((*t, protocol::decode(f).ok()?)))
            .collect()
    }

    /// Waits up to `limit` for a message that `pred` accepts; returns its arrival time.
    fn wait_for(&self, limit: Duration, pred: impl Fn(&Message) -> bool) -> Result<Instant> {
        let end = Instant::now() + limit;
        while Instant::now() < end {
            if let Some((t, _)) = self.messages().into_iter().find(|(_, m)| pred(m)) {
                return Ok(t);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        bail!("no such frame within {} s", limit.as_secs())
    }
}

impl Drop for Monitor {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}

// ---- references ------------------------------------------------------------------------------

/// The trainer's episode of the model on the held-out stream (what `myogrip eval` runs).
fn reference(image: &[u8], object: &str) -> Result<Trace> {
    let model = Model::decode(image).map_err(|e| anyhow::anyhow!("{e}"))?;
    let rec = synthetic::recording(
        Participant::A,
        myogrip_world::emg_data::source::DEFAULT_EMG_SEED,
    );
    let emg = myogrip_world::emg_data::heldout_inputs(&model, &rec, Dataset::One)?;
    let controller = myogrip_world::agent::QuantizedAgent::from_model(&model);
    let mut network = controller.network().map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let set = objects::builtin();
    let mut world = HandWorld::new(&WorldConfig::default(), set.get(object), 0);
    run_episode(&mut world, &mut network, &emg, Env::Two, true)?
        .trace
        .context("no trace")
}

/// The first step where two traces differ, in words.
fn first_difference(got: &Trace, want: &Trace) -> Option<String> {
    if got.initial != want.initial {
        return Some("the initial sensors differ".into());
    }
    if got.steps.len() != want.steps.len() {
        return Some(format!(
            "{} steps, expected {}",
            got.steps.len(),
            want.steps.len()
        ));
    }
    for (g, w) in got.steps.iter().zip(&want.steps) {
        if g.targets_centideg != w.targets_centideg {
            return Some(format!(
                "step {}: targets {:?} vs {:?}",
                w.step, g.targets_centideg, w.targets_centideg
            ));
        }
        if g.sensors.touch != w.sensors.touch {
            return Some(format!(
                "step {}: touch {:?} vs {:?}",
                w.step, g.sensors.touch, w.sensors.touch
            ));
        }
        let bits = |a: &[f32; 16]| a.map(f32::to_bits);
        if bits(&g.sensors.joint_angles_deg) != bits(&w.sensors.joint_angles_deg) {
            return Some(format!("step {}: joint angles differ", w.step));
        }
        if g != w {
            return Some(format!("step {}: {g:?} vs {w:?}", w.step));
        }
    }
    None
}

// ---- tests -------------------------------------------------------------------------------------

/// Flash over CAN, then one lock-step pickup; checks the lift and bit-exactness.
fn pickup(ctx: &Ctx, object: &str) -> Result<()> {
    let trace_path = path(&format!("pickup-{object}.csv"));
    let _ = std::fs::remove_file(&trace_path);
    let started = Instant::now();
    let mut hand = hand(&["--object", object, "--trace", &trace_path, "--json"])?;
    let mut ctrl = controller(&[
        "--lockstep",
        "--exit-after-episode",
        "5",
        "--max-wall-s",
        "600",
    ])?;
    let (status, text) = flash(&ctx.model, &[])?;
    ensure!(status.success(), "myogrip flash failed: {text}");
    let (status, _) = hand.wait(EPISODE_WALL)?;
    ensure!(status.success(), "myogrip-hand exited with {status}");
    let _ = ctrl.wait(Duration::from_secs(60));
    let wall = started.elapsed().as_secs_f64();
    let got = trace_csv::read_file(Path::new(&trace_path))?;
    let want = reference(&ctx.image, object)?;
    let diff = first_difference(&got, &want);
    let o = got.outcome();
    println!(
        "{}",
        serde_json::json!({"sil_pickup": object, "lifted": o.lifted, "released": o.released,
            "success": o.success, "max_height_m": o.max_height_m, "steps": got.steps.len(),
            "bit_exact": diff.is_none(), "trainer_success": want.outcome().success,
            "wall_s": wall})
    );
    if let Some(d) = diff {
        bail!("the SIL episode differs from the trainer's: {d}");
    }
    // The success rule (docs/method.md §6.12): held off the floor through steps 551–650 and
    // released by step 1200 (on the floor, untouched, the hand open below 360°).
    ensure!(o.success, "{object}: the pickup did not succeed: {o:?}");
    Ok(())
}

/// A model file edited as `edit` says, re-encoded and signed with the test key (the one
/// the firmware core is built with) at `counter`.
fn edited(image: &[u8], counter: u64, edit: impl FnOnce(&mut Model<'_>)) -> Result<Vec<u8>> {
    let mut model = Model::decode(image).map_err(|e| anyhow::anyhow!("{e}"))?;
    edit(&mut model);
    let mut out = vec![0u8; image.len() + 64];
    let n = model
        .encode(&mut out)
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    out.truncate(n);
    myogrip_keys::sign(&mut out, &myogrip_keys::test_key(), counter)?;
    Ok(out)
}

/// The anti-rollback counter of a signed model file.
fn counter_of(image: &[u8]) -> Result<u64> {
    Ok(myogrip_shared::model::SignatureBlock::of(image)
        .context("the model has no signature block")?
        .counter)
}

/// The second test clinic's key (firmware/keys): a signer the firmware does not trust.
const OTHER_CLINIC_KEY: &str = include_str!("../../../firmware/keys/other-clinic.key");

/// Models the controller must refuse by their signature, each sent with `myogrip flash`
/// once the hand holds Cuboid0: a forged signature, another clinic's key, and an older
/// model replayed (a counter below the running one's). Each is refused with its reason,
/// the heartbeat names the running model throughout, and the hand goes on with the model
/// it had: the pickup lifts the object.
fn untrusted_models(ctx: &Ctx) -> Result<()> {
    use ed25519_dalek::pkcs8::DecodePrivateKey as _;
    let good_crc = image_crc32(&ctx.image);
    let running = counter_of(&ctx.image)?;
    let monitor = Monitor::start()?;
    let trace_path = path("untrusted-Cuboid0.csv");
    let mut hand = hand(&["--object", "Cuboid0", "--trace", &trace_path])?;
    let model_arg = ctx.model.to_string_lossy().into_owned();
    let _ctrl = controller(&[
        "--model",
        &model_arg,
        "--lockstep",
        "--exit-after-episode",
        "5",
        "--max-wall-s",
        "300",
    ])?;
    monitor.wait_for(Duration::from_secs(60), in_contact)?;
    let tweak = |m: &mut Model<'_>| m.features.iemgmax[0] *= 0.999;
    let mut forged = edited(&ctx.image, running + 1, tweak)?;
    let n = forged.len();
    forged[n - 1] ^= 0x01; // the signature's last byte
    let mut other_clinic = edited(&ctx.image, running + 1, tweak)?;
    let other = ed25519_dalek::SigningKey::from_pkcs8_pem(OTHER_CLINIC_KEY)
        .map_err(|e| anyhow::anyhow!("other-clinic.key: {e}"))?;
    myogrip_keys::sign(&mut other_clinic, &other, running + 1)?;
    let replayed = edited(&ctx.image, running.saturating_sub(1), tweak)?;
    let cases: [(&str, &[u8], &str); 3] = [
        ("forged signature", &forged, "BadSignature"),
        ("another clinic's key", &other_clinic, "WrongKey"),
        ("older model replayed", &replayed, "Rollback"),
    ];
    for (name, bytes, word) in cases {
        let file = path(&format!("untrusted-{}.myogrip", name.replace(' ', "-")));
        std::fs::write(&file, bytes)?;
        let (status, text) = flash(Path::new(&file), &[])?;
        ensure!(!status.success(), "{name}: myogrip flash succeeded: {text}");
        ensure!(
            text.contains(word),
            "{name}: the error does not say `{word}`: {text}"
        );
        println!("{}", serde_json::json!({"refused": name, "reason": word}));
    }
    let (status, _) = hand.wait(EPISODE_WALL)?;
    ensure!(status.success(), "myogrip-hand exited with {status}");
    let o = trace_csv::read_file(Path::new(&trace_path))?.outcome();
    let only_old = monitor.messages().iter().all(|(_, m)| match m {
        Message::ControllerHeartbeat(h) => h.model_crc32 == good_crc,
        _ => true,
    });
    println!(
        "{}",
        serde_json::json!({"untrusted_models_refused": 3, "lifted": o.lifted,
            "released": o.released, "success": o.success, "max_height_m": o.max_height_m})
    );
    ensure!(only_old, "another model ran");
    ensure!(
        o.lifted,
        "the hand did not lift Cuboid0 with the model it had: {o:?}"
    );
    Ok(())
}

fn rejections(ctx: &Ctx) -> Result<()> {
    let good_crc = image_crc32(&ctx.image);
    let monitor = Monitor::start()?;
    let model_arg = ctx.model.to_string_lossy().into_owned();
    let _ctrl = controller(&["--model", &model_arg, "--max-wall-s", "120"])?;
    let hb = monitor.heartbeat_after(Instant::now())?;
    ensure!(
        hb.model_crc32 == good_crc,
        "running model CRC {:08x}",
        hb.model_crc32
    );
    let mut corrupt = ctx.image.clone();
    let mid = corrupt.len() / 2;
    corrupt[mid] ^= 0x40;
    let truncated = ctx.image[..ctx.image.len() / 2].to_vec();
    let paper = edited(&ctx.image, counter_of(&ctx.image)? + 1, |m| {
        m.time_base = TimeBase::Paper
    })?;
    let cases: [RejectCase; 3] = [
        (
            "corrupt",
            &corrupt,
            &["--force"],
            &["ModelInvalid", "corrupt"],
        ),
        (
            "truncated",
            &truncated,
            &["--force"],
            &["ModelInvalid", "truncated"],
        ),
        (
            "incompatible",
            &paper,
            &[],
            &["Incompatible", "paper time base"],
        ),
    ];
    // Without --force a file that does not decode is refused before anything is sent.
    let file = path("corrupt.myogrip");
    std::fs::write(&file, &corrupt)?;
    let (status, text) = flash(Path::new(&file), &[])?;
    ensure!(
        !status.success() && text.contains("nothing sent"),
        "local check: {text}"
    );
    for (name, bytes, extra, words) in cases {
        let file = path(&format!("{name}.myogrip"));
        std::fs::write(&file, bytes)?;
        let (status, text) = flash(Path::new(&file), extra)?;
        ensure!(!status.success(), "{name}: myogrip flash succeeded: {text}");
        for w in words {
            ensure!(
                text.contains(w),
                "{name}: the error does not say `{w}`: {text}"
            );
        }
        let hb = monitor.heartbeat_after(Instant::now())?;
        ensure!(
            hb.model_crc32 == good_crc && hb.state != NodeState::Fault,
            "{name}: after the refusal the controller runs {:08x} in {:?}",
            hb.model_crc32,
            hb.state
        );
        println!(
            "{}",
            serde_json::json!({"rejected": name, "reason": text.lines().rev().find(|l| l.contains("refused")).unwrap_or(""),
                "crc_after": format!("{:08x}", hb.model_crc32)})
        );
    }
    let _ = monitor.last_heartbeat();
    Ok(())
}

fn in_contact(m: &Message) -> bool {
    matches!(m, Message::Touch(t) if t.touched.bits() != 0)
}

/// A model flashed while the hand holds Cuboid0 (fingertips in contact) is stored and
/// announced (`UpdatePending`) but does not run until no fingertip has touched anything for
/// a second; then the controller switches and its heartbeat names the new model.
fn update_during_grasp(ctx: &Ctx) -> Result<()> {
    let old_crc = image_crc32(&ctx.image);
    let monitor = Monitor::start()?;
    let mut hand = hand(&["--object", "Cuboid0"])?;
    let model_arg = ctx.model.to_string_lossy().into_owned();
    let _ctrl = controller(&[
        "--model",
        &model_arg,
        "--lockstep",
        "--exit-after-episode",
        "5",
        "--max-wall-s",
        "120",
    ])?;
    monitor.wait_for(Duration::from_secs(60), in_contact)?;
    // Another compatible model (one channel's calibration a little different).
    let new = edited(&ctx.image, counter_of(&ctx.image)? + 1, |m| {
        m.features.iemgmax[0] *= 0.999
    })?;
    let new_crc = image_crc32(&new);
    ensure!(new_crc != old_crc, "the edited model is the same file");
    let file = path("during-grasp.myogrip");
    std::fs::write(&file, &new)?;
    let (status, text) = flash(Path::new(&file), &["--confirm-ms", "0"])?;
    ensure!(status.success(), "myogrip flash failed: {text}");
    let stored = Instant::now();
    let switched = monitor.wait_for(
        Duration::from_secs(60),
        |m| matches!(m, Message::ControllerHeartbeat(h) if h.model_crc32 == new_crc),
    )?;
    let _ = hand.wait(Duration::from_secs(30));
    let msgs = monitor.messages();
    let between = |t: &Instant| *t > stored && *t < switched;
    let pending = msgs
        .iter()
        .filter(|(t, m)| {
            between(t)
                && matches!(m, Message::ControllerFault(f)
                    if f.reason == protocol::FaultReason::UpdatePending)
        })
        .count();
    let held_after_store = msgs.iter().any(|(t, m)| between(t) && in_contact(m));
    let last_contact = msgs
        .iter()
        .filter(|(t, m)| *t < switched && in_contact(m))
        .map(|(t, _)| *t)
        .max()
        .context("no contact before the switch")?;
    let old_while_held = msgs.iter().all(|(t, m)| match m {
        Message::ControllerHeartbeat(h) if *t < last_contact && *t > stored => {
            h.model_crc32 == old_crc
        }
        _ => true,
    });
    let quiet_ms = switched.duration_since(last_contact).as_millis();
    let waited_ms = switched.duration_since(stored).as_millis();
    println!(
        "{}",
        serde_json::json!({"update_during_grasp": true, "pending_frames": pending,
            "waited_ms": waited_ms, "quiet_before_switch_ms": quiet_ms,
            "contact_after_store": held_after_store})
    );
    ensure!(
        held_after_store,
        "the hand let go before the update was stored"
    );
    ensure!(
        pending >= 1,
        "no UpdatePending frame while the hand held the object"
    );
    ensure!(
        old_while_held,
        "the new model ran while the hand held the object"
    );
    // SWITCH_QUIET_MS of controller time, paced at wall time while an update waits.
    ensure!(
        quiet_ms >= 900,
        "switched {quiet_ms} ms after the last contact"
    );
    Ok(())
}

/// The loss seeds of the 5 % frame-loss test: a grasp in rapier is a chaotic contact
/// problem, and one seed's loss pattern says little about the loop, so the test runs
/// several loss patterns and asks for a lift under every one of them (docs/sil.md gives
/// the shipped agent's counts).
const LOSS_SEEDS: std::ops::RangeInclusive<u64> = 1..=8;

fn lossy(ctx: &Ctx, object: &str) -> Result<()> {
    let mut lifted = Vec::new();
    for seed in LOSS_SEEDS {
        if lossy_episode(ctx, object, seed)?.lifted {
            lifted.push(seed);
        }
    }
    println!(
        "{}",
        serde_json::json!({"lossy_pickups": object, "loss_seeds": LOSS_SEEDS.clone().count(),
            "lifted_with_seeds": lifted})
    );
    ensure!(
        lifted.len() == LOSS_SEEDS.clone().count(),
        "{object}: lifted with 5 % frame loss under only {} of {} loss seeds ({lifted:?})",
        lifted.len(),
        LOSS_SEEDS.clone().count()
    );
    Ok(())
}

/// One pickup with ≈ 5 % of the target frames lost in the hand's receive path (loss seed
/// `seed`), the model provisioned at boot: the episode runs to its end with that loss; the
/// outcome is returned for [`lossy`] to count.
fn lossy_episode(ctx: &Ctx, object: &str, seed: u64) -> Result<Outcome> {
    let trace_path = path(&format!("lossy-{object}-{seed}.csv"));
    let seed_arg = seed.to_string();
    let mut hand = hand(&[
        "--object",
        object,
        "--trace",
        &trace_path,
        "--drop-targets",
        "5",
        "--seed",
        &seed_arg,
        "--json",
    ])?;
    let model_arg = ctx.model.to_string_lossy().into_owned();
    let mut ctrl = controller(&[
        "--model",
        &model_arg,
        "--lockstep",
        "--exit-after-episode",
        "5",
        "--max-wall-s",
        "600",
    ])?;
    let (status, out) = hand.wait(EPISODE_WALL)?;
    ensure!(status.success(), "myogrip-hand exited with {status}");
    let _ = ctrl.wait(Duration::from_secs(60));
    let got = trace_csv::read_file(Path::new(&trace_path))?;
    let o = got.outcome();
    println!(
        "{}",
        serde_json::json!({"lossy_pickup": object, "loss_seed": seed, "lifted": o.lifted,
            "released": o.released, "success": o.success, "max_height_m": o.max_height_m,
            "hand": out.trim()})
    );
    let hand: serde_json::Value = serde_json::from_str(out.trim().lines().last().unwrap_or("{}"))
        .with_context(|| format!("the hand's summary: {out}"))?;
    let steps = hand["episode_steps"].as_u64().unwrap_or(0);
    let (sent, dropped) = (
        hand["target_frames"].as_u64().unwrap_or(0),
        hand["target_frames_dropped"].as_u64().unwrap_or(0),
    );
    ensure!(
        steps == 1200,
        "{object}, loss seed {seed}: the episode stopped at step {steps}"
    );
    ensure!(
        sent > 0 && (3..=7).contains(&(dropped * 100 / sent)),
        "{object}, loss seed {seed}: {dropped} of {sent} target frames dropped, not ≈ 5 %"
    );
    Ok(o)
}

/// Reads the controller's events file.
fn events(path: &str) -> Result<Vec<serde_json::Value>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {path}"))?;
    text.lines()
        .map(|l| serde_json::from_str(l).with_context(|| format!("event `{l}`")))
        .collect()
}

fn first(
    evs: &[serde_json::Value],
    pred: impl Fn(&serde_json::Value) -> bool,
) -> Option<&serde_json::Value> {
    evs.iter().find(|e| pred(e))
}

fn t_us(e: &serde_json::Value) -> u64 {
    e["t_us"].as_u64().unwrap_or(0)
}

/// Runs a short episode (400 steps) with the model and the given fault arguments; returns
/// the controller's events and bus log.
fn fault_run(
    ctx: &Ctx,
    name: &str,
    hand_args: &[&str],
    ctrl_args: &[&str],
) -> Result<(Vec<serde_json::Value>, String)> {
    let ev = path(&format!("{name}.events"));
    let log = path(&format!("{name}.log"));
    let mut h = vec!["--object", "Cuboid0", "--steps", "400"];
    h.extend_from_slice(hand_args);
    let mut hand = hand(&h)?;
    let model_arg = ctx.model.to_string_lossy().into_owned();
    let mut c = vec![
        "--model",
        model_arg.as_str(),
        "--lockstep",
        "--episode-ticks",
        "400",
        "--exit-after-episode",
        "40",
        "--max-wall-s",
        "300",
        "--events",
        &ev,
        "--log",
        &log,
    ];
    c.extend_from_slice(ctrl_args);
    let mut ctrl = controller(&c)?;
    let (status, _) = ctrl.wait(EPISODE_WALL)?;
    ensure!(status.success(), "myogrip-controller exited with {status}");
    let _ = hand.wait(Duration::from_secs(5));
    Ok((events(&ev)?, std::fs::read_to_string(&log)?))
}

/// Bus-time stamps of the frames with `id` in a controller log.
fn times_of(log: &str, pred: impl Fn(u16) -> bool) -> Vec<u64> {
    log.lines()
        .zip(1..)
        .filter_map(|(l, n)| myogrip_can::candump::parse_line(l, n).ok())
        .filter(|l| pred(l.frame.raw_id() as u16))
        .map(|l| l.time_us)
        .collect()
}

fn safe_state_after(evs: &[serde_json::Value], t: u64) -> Option<u64> {
    first(evs, |e| {
        e["event"] == "state" && e["state"] == "SafeHold" && t_us(e) >= t
    })
    .map(t_us)
}

fn silent_motors(ctx: &Ctx) -> Result<()> {
    let (evs, log) = fault_run(ctx, "silent", &["--silence-motors-at", "300"], &[])?;
    let fault = first(&evs, |e| {
        e["event"] == "fault_frame" && e["reason"] == "JointStateTimeout"
    })
    .context("no JointStateTimeout fault frame")?;
    let t_fault = t_us(fault);
    let last_js = times_of(&log, |id| (0x110..0x114).contains(&id))
        .into_iter()
        .filter(|&t| t < t_fault)
        .max()
        .context("no joint states before the fault")?;
    // The first report the motors missed was due one tick after the last one.
    let missed = last_js + 10_000;
    let safe = safe_state_after(&evs, missed).context("no SafeHold")?;
    let (dt_fault, dt_safe) = (t_fault.saturating_sub(missed), safe.saturating_sub(missed));
    println!(
        "{}",
        serde_json::json!({"fault": "motors_silent", "fault_frame_ms_after_first_missed": dt_fault as f64 / 1000.0,
            "safe_hold_ms_after_first_missed": dt_safe as f64 / 1000.0,
            "fault_frame_ms_after_last_frame": (t_fault - last_js) as f64 / 1000.0})
    );
    ensure!(
        dt_fault <= 50_000 && dt_safe <= 50_000,
        "fault {dt_fault} µs, safe state {dt_safe} µs after the first missed report"
    );
    Ok(())
}

fn flat_emg(ctx: &Ctx) -> Result<()> {
    let (evs, _) = fault_run(ctx, "flat", &[], &["--flat-channel", "0:300"])?;
    let start = t_us(first(&evs, |e| e["event"] == "flat_start").context("no flat_start")?);
    let fault = first(&evs, |e| {
        e["event"] == "fault_frame" && e["reason"] == "EmgFlat"
    })
    .context("no EmgFlat fault frame")?;
    let t_fault = t_us(fault);
    let safe = safe_state_after(&evs, start).context("no SafeHold")?;
    // The firmware's debounce: flat for EMG_FLAT_MS before it is a fault.
    let debounce = u64::from(myogrip_firmware::controller::safety::EMG_FLAT_MS) * 1000;
    let due = start + debounce;
    println!(
        "{}",
        serde_json::json!({"fault": "emg_flat", "fault_frame_ms_after_flat": (t_fault - start) as f64 / 1000.0,
            "debounce_ms": debounce / 1000, "fault_frame_ms_after_debounce": t_fault.saturating_sub(due) as f64 / 1000.0,
            "safe_hold_ms_after_flat": safe.saturating_sub(start) as f64 / 1000.0})
    );
    // Not before the debounce (a live channel is never flagged early), and the safe state
    // and the fault frame within 50 ms of bus time of the channel going flat.
    ensure!(
        t_fault >= due && t_fault - start <= 50_000,
        "EmgFlat {} µs after the flat start",
        t_fault - start
    );
    ensure!(
        safe.saturating_sub(start) <= 50_000 && safe <= t_fault + 1_000,
        "SafeHold at {safe}, the fault at {t_fault}, the flat start at {start}"
    );
    Ok(())
}

fn bus_off(ctx: &Ctx) -> Result<()> {
    let (evs, log) = fault_run(ctx, "busoff", &[], &["--bus-off", "300:200"])?;
    let off = t_us(first(&evs, |e| e["event"] == "bus_off").context("no bus_off")?);
    let on = t_us(first(&evs, |e| e["event"] == "bus_on").context("no bus_on")?);
    let safe = safe_state_after(&evs, off).context("no SafeHold")?;
    let recovered = first(&evs, |e| {
        e["event"] == "fault_frame" && e["reason"] == "BusOffRecovered"
    })
    .context("no BusOffRecovered fault frame")?;
    let t_rec = t_us(recovered);
    // The first frame the controller put on the bus after the bus-off.
    let first_after = times_of(&log, |_| true).into_iter().find(|&t| t >= on);
    println!(
        "{}",
        serde_json::json!({"fault": "bus_off", "bus_off_ms": (on - off) as f64 / 1000.0,
            "safe_hold_ms_after_bus_off": (safe - off) as f64 / 1000.0,
            "bus_off_recovered_frame_ms_after_recovery": t_rec.saturating_sub(on) as f64 / 1000.0,
            "first_frame_after_recovery_ms": first_after.map(|t| (t - on) as f64 / 1000.0)})
    );
    ensure!(
        safe - off <= 50_000,
        "SafeHold {} µs after bus-off",
        safe - off
    );
    ensure!(
        t_rec >= on && t_rec - on <= 50_000,
        "BusOffRecovered {} µs after recovery",
        t_rec.saturating_sub(on)
    );
    Ok(())
}

/// A frame's bus time (µs) and data.
type TimedFrame = (u64, Vec<u8>);

/// A rejected-model case: name, image, extra `myogrip flash` flags, words the reason names.
type RejectCase<'a> = (&'a str, &'a [u8], &'a [&'a str], &'a [&'a str]);

/// One lock-step run with `prelude_ms` of rest EMG before the grasp stream; returns the
/// EMG step's bus time and the target frames (time, data) in bus order.
fn rest_then_grasp(ctx: &Ctx, prelude_ms: &str) -> Result<(u64, Vec<TimedFrame>)> {
    let ev = path(&format!("latency-{prelude_ms}.events"));
    let log = path(&format!("latency-{prelude_ms}.log"));
    let mut hand = hand(&["--steps", "250"])?;
    let model_arg = ctx.model.to_string_lossy().into_owned();
    let mut ctrl = controller(&[
        "--model",
        &model_arg,
        "--lockstep",
        "--rest-prelude-ms",
        prelude_ms,
        "--episode-ticks",
        "250",
        "--exit-after-episode",
        "5",
        "--max-wall-s",
        "300",
        "--events",
        &ev,
        "--log",
        &log,
    ])?;
    let (status, _) = ctrl.wait(EPISODE_WALL)?;
    ensure!(status.success(), "myogrip-controller exited with {status}");
    let _ = hand.wait(Duration::from_secs(5));
    let evs = events(&ev)?;
    let step = t_us(first(&evs, |e| e["event"] == "emg_step").context("no emg_step")?);
    let text = std::fs::read_to_string(&log)?;
    let targets = text
        .lines()
        .zip(1..)
        .filter_map(|(l, n)| myogrip_can::candump::parse_line(l, n).ok())
        .filter(|l| (0x100..0x104).contains(&(l.frame.raw_id() as u16)))
        .map(|l| {
            use embedded_can::Frame;
            (l.time_us, l.frame.data().to_vec())
        })
        .collect();
    Ok((step, targets))
}

/// The EMG step's effect: the same lock-step run twice, the grasp starting after 1.5 s of
/// rest in one and after 2.5 s in the other. Until the step both runs are identical (same
/// seeds, same physics); the first joint-target frame that differs is the first one the
/// step changed. (The network's targets move at rest too, so "the first frame that changed"
/// within one run would not single out the step.)
fn latency(ctx: &Ctx) -> Result<()> {
    let (step, with_step) = rest_then_grasp(ctx, "1500")?;
    let (_, without) = rest_then_grasp(ctx, "2500")?;
    let before = with_step.iter().take_while(|(t, _)| *t < step).count();
    ensure!(
        with_step[..before] == without[..before],
        "the two runs differ before the EMG step"
    );
    let (t_first, _) = with_step
        .iter()
        .zip(&without)
        .find(|(a, b)| a.1 != b.1)
        .map(|(a, _)| a.clone())
        .context("the EMG step changed no target")?;
    let latency_ms = (t_first - step) as f64 / 1000.0;
    println!(
        "{}",
        serde_json::json!({"latency_ms": latency_ms, "emg_step_t_us": step,
            "first_changed_target_t_us": t_first, "clock": "bus time (sample clock)"})
    );
    ensure!(t_first >= step, "a target changed before the EMG step");
    ensure!(latency_ms <= 50.0, "latency {latency_ms} ms");
    Ok(())
}
