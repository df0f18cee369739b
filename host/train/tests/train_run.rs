//! `myogrip train` as a library: same seed → same model bytes for any thread count, a
//! resumed run equals an uninterrupted one, and bad checkpoints are refused by name.
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use myogrip_shared::text::csv::Rows;
use myogrip_train::run::start::StartAgent;
use myogrip_train::run::{
    CHECKPOINT_FILE, Ending, LOG_FILE, MODEL_FILE, PLOT_FILE, Quiet, Resume, Run, SUMMARY_FILE,
    Settings, TrainState,
};
use myogrip_world::emg_data::Participant;
use myogrip_world::emg_data::source::EmgSource;

fn tiny(generations: u64) -> Settings {
    let mut s = Settings::paper(EmgSource::synthetic(Participant::A, 1), 3);
    s.population = 4;
    s.generations = generations;
    s.seed = 7;
    s
}

fn train(dir: &Path, settings: Settings, threads: usize) -> Ending {
    let run = Run::new(dir.to_path_buf(), threads, Arc::new(AtomicBool::new(false)));
    run.start(settings, &mut Quiet).expect("the run succeeds")
}

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("myogrip-train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn same_seed_same_model_bytes_with_one_or_two_threads() {
    let (a, b) = (tmp("t1"), tmp("t2"));
    assert_eq!(train(&a, tiny(2), 1), Ending::Finished);
    assert_eq!(train(&b, tiny(2), 2), Ending::Finished);
    let model_a = std::fs::read(a.join(MODEL_FILE)).unwrap();
    let model_b = std::fs::read(b.join(MODEL_FILE)).unwrap();
    assert_eq!(model_a, model_b);
    // The fitness of every generation too, not only the chosen agent.
    let rows = |d: &Path| TrainState::read(&d.join(CHECKPOINT_FILE)).unwrap().rows;
    let (ra, rb) = (rows(&a), rows(&b));
    assert_eq!(ra.len(), 2);
    for (x, y) in ra.iter().zip(&rb) {
        assert_eq!(x.best.to_bits(), y.best.to_bits());
        assert_eq!(x.mean.to_bits(), y.mean.to_bits());
    }
    for f in [LOG_FILE, PLOT_FILE, SUMMARY_FILE] {
        assert!(a.join(f).exists(), "{f} written");
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join(SUMMARY_FILE)).unwrap()).unwrap();
    assert_eq!(summary["threads"], 1);
    assert_eq!(summary["evaluations"], 8);
    // A different seed is a different run.
    let c = tmp("t3");
    let mut other = tiny(2);
    other.seed = 8;
    train(&c, other, 2);
    assert_ne!(std::fs::read(c.join(MODEL_FILE)).unwrap(), model_a);
    for d in [a, b, c] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_resumed_run_continues_bit_for_bit_and_the_log_has_one_row_per_generation() {
    let (whole, split) = (tmp("whole"), tmp("split"));
    train(&whole, tiny(3), 2);
    train(&split, tiny(2), 2);
    // A stop request before the next generation interrupts without a model…
    let stopped = Run::new(split.clone(), 2, Arc::new(AtomicBool::new(true)));
    assert_eq!(
        stopped.resume(Resume::generations(3), &mut Quiet).unwrap(),
        Ending::Interrupted
    );
    // …and resuming for real finishes the third generation.
    let run = Run::new(split.clone(), 1, Arc::new(AtomicBool::new(false)));
    assert_eq!(
        run.resume(Resume::generations(3), &mut Quiet).unwrap(),
        Ending::Finished
    );
    assert_eq!(
        std::fs::read(whole.join(MODEL_FILE)).unwrap(),
        std::fs::read(split.join(MODEL_FILE)).unwrap()
    );
    let log = std::fs::read_to_string(split.join(LOG_FILE)).unwrap();
    let mut rows = Rows::new(&log);
    let gens: Vec<&str> = std::iter::from_fn(|| rows.next_fields())
        .map(|mut f| f.next_str().unwrap())
        .collect();
    assert_eq!(gens, ["1", "2", "3"]);
    let _ = std::fs::remove_dir_all(whole);
    let _ = std::fs::remove_dir_all(split);
}

#[test]
fn a_directory_with_a_run_is_not_overwritten_and_bad_checkpoints_are_named() {
    let dir = tmp("guard");
    train(&dir, tiny(1), 2);
    let model = std::fs::read(dir.join(MODEL_FILE)).unwrap();
    let again = Run::new(dir.clone(), 2, Arc::new(AtomicBool::new(false)));
    let err = again.start(tiny(1), &mut Quiet).unwrap_err().to_string();
    assert!(err.contains("already holds a run"), "{err}");
    assert_eq!(std::fs::read(dir.join(MODEL_FILE)).unwrap(), model);

    let cp = dir.join(CHECKPOINT_FILE);
    let mut bytes = std::fs::read(&cp).unwrap();
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&cp, &bytes).unwrap();
    let err = format!("{:#}", TrainState::read(&cp).unwrap_err());
    assert!(
        err.contains("checkpoint.bin") && err.contains("corrupt"),
        "{err}"
    );
    std::fs::write(&cp, b"not a checkpoint").unwrap();
    let err = format!("{:#}", TrainState::read(&cp).unwrap_err());
    assert!(err.contains("not a myogrip training checkpoint"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_finished_run_chooses_its_agent_again_on_more_placements_without_training() {
    let dir = tmp("reselect");
    train(&dir, tiny(1), 2);
    let first = std::fs::read(dir.join(MODEL_FILE)).unwrap();
    let rows = TrainState::read(&dir.join(CHECKPOINT_FILE)).unwrap().rows;
    let run = Run::new(dir.clone(), 2, Arc::new(AtomicBool::new(false)));
    let summary = |d: &Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(d.join(SUMMARY_FILE)).unwrap()).unwrap()
    };
    let wider = Resume {
        selection_placements: Some(3),
        ..Resume::default()
    };
    assert_eq!(run.resume(wider, &mut Quiet).unwrap(), Ending::Finished);
    let s = summary(&dir);
    assert_eq!(s["selection_placements"], 3);
    // No generation was added; the agent's score now sums three placements.
    assert_eq!(
        TrainState::read(&dir.join(CHECKPOINT_FILE)).unwrap().rows,
        rows
    );
    let heldout = |s: &serde_json::Value| s["agent_heldout_env2_fitness"].as_f64().unwrap();
    let one = Resume {
        selection_placements: Some(1),
        ..Resume::default()
    };
    run.resume(one, &mut Quiet).unwrap();
    assert_eq!(std::fs::read(dir.join(MODEL_FILE)).unwrap(), first);
    let s1 = summary(&dir);
    assert_eq!(s1["selection_placements"], 1);
    assert_ne!(heldout(&s), heldout(&s1));
    let _ = std::fs::remove_dir_all(dir);
}

/// `--start`: a run searches around the trained agent it starts at. With a vanishing step
/// size every individual is that agent, so the agent chosen is the same model, byte for
/// byte, and the summary names where it started.
#[test]
fn a_run_started_at_a_trained_agent_searches_around_it() {
    let (a, b) = (tmp("start-a"), tmp("start-b"));
    train(&a, tiny(1), 2);
    let reference = std::fs::read(a.join(MODEL_FILE)).unwrap();
    let mut adapt = tiny(1);
    adapt.seed = 99;
    adapt.sigma0 = 1e-12;
    let topology = myogrip_shared::network::Topology {
        hidden: adapt.hidden,
        wiring: adapt.wiring,
        ..myogrip_shared::network::Topology::for_channels(3)
    };
    adapt.start = Some(StartAgent::from_model("reference", &reference, topology).unwrap());
    train(&b, adapt, 2);
    assert_eq!(std::fs::read(b.join(MODEL_FILE)).unwrap(), reference);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(b.join(SUMMARY_FILE)).unwrap()).unwrap();
    assert_eq!(summary["start_model"]["file"], "reference");
    assert_eq!(
        summary["start_model"]["crc32c"],
        format!("{:08x}", myogrip_shared::protocol::image_crc32(&reference))
    );
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// An adaptation that finds nothing better hands back the agent it started at: here the
/// shipped agent, with a step size so large that every individual is noise.
#[test]
fn an_adaptation_that_finds_nothing_better_keeps_its_starting_agent() {
    let dir = tmp("start-kept");
    let reference = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/agent-A1.myogrip"
    ))
    .unwrap();
    let mut s = Settings::recipe(
        myogrip_train::run::Scale::Paper,
        EmgSource::synthetic(Participant::A, 1),
        3,
    );
    let topology = myogrip_shared::network::Topology {
        hidden: s.hidden,
        wiring: s.wiring,
        ..myogrip_shared::network::Topology::for_channels(3)
    };
    s.start_at(
        StartAgent::from_model("agent-A1", &reference, topology).unwrap(),
        myogrip_train::run::Scale::Paper,
    );
    s.population = 4;
    s.generations = 1;
    s.sigma0 = 5.0;
    s.selection_placements = 1;
    train(&dir, s, 2);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(SUMMARY_FILE)).unwrap()).unwrap();
    assert_eq!(
        summary["agent_index"], 4,
        "the starting agent, after the 4 individuals"
    );
    let _ = std::fs::remove_dir_all(dir);
}
