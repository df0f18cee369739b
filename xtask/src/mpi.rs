//! `cargo xtask mpi check|bench`: `myogrip` over MPI (docs/cluster.md) on the system's
//! Open MPI, as root (`--allow-run-as-root --oversubscribe`: three ranks on two cores).
//!
//! `check` (a CI step) builds the `mpi` feature and compares bytes: a short
//! training, Table 3 and Table 4 under `mpirun -n 3` against one process, and a training
//! whose rank 2 is killed mid-run, which must fail naming the rank and then resume from its
//! checkpoint to the same model. `bench` measures a short training at 1, 2 and 3 ranks of
//! one thread each and at one rank of two (one JSON line each).
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail, ensure};

use crate::sh;

/// The ranks of every comparison (the issue's `mpirun -n 3`).
const RANKS: usize = 3;
/// Training arguments of the comparisons: the quick recipe, cut to two generations.
const TRAIN: &[&str] = &[
    "train",
    "--participant",
    "A",
    "--preset",
    "quick",
    "--seed",
    "1",
    "--generations",
    "2",
    "--quiet",
];
/// A short Table 4: C-1 trained for two generations of λ 6 (spread over the ranks), then
/// both methods at two positions of three objects (the episodes spread).
const TABLE4: &[&str] = &[
    "reproduce",
    "table4",
    "--scale",
    "quick",
    "--generations",
    "2",
    "--population",
    "6",
    "--positions",
    "2",
    "--object",
    "Cuboid0",
    "Sphere0",
    "Capsule3",
    "--no-pictures",
];
/// A short Table 3: two agents of λ 6 and two generations, evaluated as usual.
const TABLE3: &[&str] = &[
    "reproduce",
    "table3",
    "--scale",
    "quick",
    "--participants",
    "A,B",
    "--datasets",
    "1",
    "--generations",
    "2",
    "--population",
    "6",
];

pub fn run(args: &[String]) -> Result<()> {
    match args.first().map(String::as_str) {
        Some("check") => check(),
        Some("bench") => {
            let generations = match args.get(1).map(String::as_str) {
                Some("--generations") => args
                    .get(2)
                    .context("--generations needs a number")?
                    .parse()
                    .context("--generations")?,
                None => 6,
                Some(other) => {
                    bail!("unknown argument `{other}` (usage: mpi bench [--generations N])")
                }
            };
            bench(generations)
        }
        _ => bail!("usage: cargo xtask mpi check | bench [--generations N]"),
    }
}

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.current_dir(sh::root());
    cmd
}

/// Builds `myogrip` with the `mpi` feature (the dev profile: the test step's dependencies,
/// optimised as in every profile here) and returns it. CI's clippy step lints the feature.
fn build() -> Result<PathBuf> {
    sh::run(cargo().args(["build", "-p", "myogrip", "--features", "mpi"]))?;
    Ok(sh::root().join("target/debug/myogrip"))
}

/// `mpirun -n ranks` as root on this machine.
fn mpirun(ranks: usize) -> Command {
    let mut cmd = Command::new("mpirun");
    cmd.args(["--allow-run-as-root", "--oversubscribe", "-n"])
        .arg(ranks.to_string())
        // Idle ranks yield the core instead of spinning (two cores, three ranks).
        .args(["--mca", "mpi_yield_when_idle", "1"])
        // Open MPI binds each of up to two ranks to one core by default, which would put
        // all of a rank's threads on that core.
        .args(["--bind-to", "none"]);
    cmd
}

fn scratch(name: &str) -> Result<PathBuf> {
    let dir = sh::root().join("target/mpi").join(name);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    std::fs::create_dir_all(dir.parent().expect("under target")).context("creating target/mpi")?;
    Ok(dir)
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).with_context(|| format!("reading {}", path.display()))
}

fn same_file(a: &Path, b: &Path) -> Result<()> {
    ensure!(
        read(a)? == read(b)?,
        "{} and {} differ: the MPI run is not the single-process run",
        a.display(),
        b.display()
    );
    println!("mpi: {} = {}", a.display(), b.display());
    Ok(())
}

fn check() -> Result<()> {
    let myogrip = build()?;
    let bin = myogrip.to_str().context("a UTF-8 target path")?;

    let one = scratch("train-1")?;
    sh::run(Command::new(bin).args(TRAIN).arg("--out").arg(&one))?;
    let many = scratch("train-3")?;
    sh::run(mpirun(RANKS).arg(bin).args(TRAIN).arg("--out").arg(&many))?;
    same_file(&one.join("model.myogrip"), &many.join("model.myogrip"))?;

    killed_rank_resumes(bin, &one.join("model.myogrip"))?;
    refuses_a_one_process_command(bin)?;

    let t1 = scratch("table3-1")?;
    sh::run(Command::new(bin).args(TABLE3).arg("--out").arg(&t1))?;
    let t3 = scratch("table3-3")?;
    sh::run(mpirun(RANKS).arg(bin).args(TABLE3).arg("--out").arg(&t3))?;
    for agent in ["A-1", "B-1"] {
        let model = Path::new("agents").join(agent).join("model.myogrip");
        same_file(&t1.join(&model), &t3.join(&model))?;
    }
    for figure in ["fig4_Cuboid0.png", "fig4_Sphere2.png"] {
        same_file(&t1.join(figure), &t3.join(figure))?;
    }
    same_table(&t1, &t3, "table3.json")?;

    let t1 = scratch("table4-1")?;
    sh::run(Command::new(bin).args(TABLE4).arg("--out").arg(&t1))?;
    let t3 = scratch("table4-3")?;
    sh::run(mpirun(RANKS).arg(bin).args(TABLE4).arg("--out").arg(&t3))?;
    for file in ["agents/C-1/model.myogrip", "conventional/classifier.json"] {
        same_file(&t1.join(file), &t3.join(file))?;
    }
    same_table(&t1, &t3, "table4.json")
}

/// `file` of two reproductions is the same but for its wall time and output directory.
fn same_table(one: &Path, many: &Path, file: &str) -> Result<()> {
    ensure!(
        table_without_wall_time(one, file)? == table_without_wall_time(many, file)?,
        "{file} differs between one process and {RANKS} ranks"
    );
    println!("mpi: {file} is the same (but its wall time) on 1 and {RANKS} ranks");
    Ok(())
}

/// `dir/file` (JSON) without its wall time, the output directory (in the commands) as `DIR`.
fn table_without_wall_time(dir: &Path, file: &str) -> Result<serde_json::Value> {
    let text = String::from_utf8(read(&dir.join(file))?).context("UTF-8")?;
    let text = text.replace(dir.to_str().context("a UTF-8 path")?, "DIR");
    let mut json: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{file} is JSON"))?;
    json.as_object_mut()
        .with_context(|| format!("{file} is an object"))?
        .remove("wall_s");
    Ok(json)
}

/// Kills rank 2 once the first generation is on disk: mpirun must fail naming that rank,
/// and resuming the checkpoint (on one process) must give `expected`'s bytes.
fn killed_rank_resumes(bin: &str, expected: &Path) -> Result<()> {
    let dir = scratch("train-killed")?;
    let mut cmd = mpirun(RANKS);
    cmd.arg(bin).args(TRAIN).arg("--out").arg(&dir);
    println!("$ {cmd:?} (rank 2 killed after generation 1)");
    let mut job = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .context("starting mpirun")?;
    let log = dir.join("log.csv");
    let started = Instant::now();
    // The header and generation 1's row.
    while std::fs::read_to_string(&log).map_or(0, |t| t.lines().count()) < 2 {
        if started.elapsed() > Duration::from_secs(120) || job.try_wait()?.is_some() {
            bail!("the run ended or hung before its first generation");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let victim = rank_pid(2, &dir)?.context("no process of rank 2 found")?;
    sh::run(Command::new("kill").args(["-9", &victim.to_string()]))?;
    let out = job.wait_with_output().context("waiting for mpirun")?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    ensure!(!out.status.success(), "mpirun succeeded with a killed rank");
    ensure!(
        stderr.contains("rank 2") && stderr.contains("signal 9"),
        "mpirun's error does not name the killed rank:\n{stderr}"
    );
    println!(
        "mpi: rank 2 killed, mpirun failed and said so ({})",
        out.status
    );
    sh::run(
        Command::new(bin)
            .args(["train", "--quiet", "--resume"])
            .arg(&dir),
    )?;
    same_file(expected, &dir.join("model.myogrip"))
}

/// A command that does not spread (here `model init`) fails on several ranks, saying so,
/// and writes nothing.
fn refuses_a_one_process_command(bin: &str) -> Result<()> {
    let dir = scratch("refused")?;
    let model = dir.join("model.myogrip");
    let mut cmd = mpirun(2);
    cmd.arg(bin)
        .args(["model", "init", "--seed", "1", "--out"])
        .arg(&model);
    println!("$ {cmd:?} (must be refused)");
    let out = cmd.output().context("starting mpirun")?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    ensure!(
        !out.status.success() && stderr.contains("runs as one process") && !model.exists(),
        "`model init` on 2 ranks was not refused ({}):\n{stderr}",
        out.status
    );
    println!("mpi: `model init` on 2 ranks refused");
    Ok(())
}

/// The process of MPI rank `rank` whose command line names `dir`.
fn rank_pid(rank: usize, dir: &Path) -> Result<Option<u32>> {
    let want = format!("OMPI_COMM_WORLD_RANK={rank}");
    let dir = dir.to_string_lossy().into_owned();
    for entry in std::fs::read_dir("/proc").context("listing /proc")? {
        let entry = entry?;
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<u32>().ok())
        else {
            continue;
        };
        let (Ok(environ), Ok(cmdline)) = (
            std::fs::read(entry.path().join("environ")),
            std::fs::read(entry.path().join("cmdline")),
        ) else {
            continue;
        };
        let has = |bytes: &[u8], text: &str| bytes.split(|&b| b == 0).any(|w| w == text.as_bytes());
        if has(&environ, &want) && has(&cmdline, &dir) && !has(&cmdline, "mpirun") {
            return Ok(Some(pid));
        }
    }
    Ok(None)
}

/// A training of `generations` at 1, 2 and 3 ranks of one thread each, then on one rank
/// of two threads (the same two cores without MPI's messages): the JSON line each run
/// prints, with its wall time.
fn bench(generations: u64) -> Result<()> {
    let myogrip = build()?;
    let g = generations.to_string();
    for (ranks, threads) in [(1, 1), (2, 1), (RANKS, 1), (1, 2)] {
        let dir = scratch(&format!("bench-{ranks}x{threads}"))?;
        let mut cmd = mpirun(ranks);
        cmd.arg(&myogrip)
            .args(&TRAIN[..TRAIN.len() - 3])
            .args(["--generations", &g, "--quiet", "--threads"])
            .arg(threads.to_string())
            .arg("--out")
            .arg(&dir);
        let started = Instant::now();
        let out = sh::stdout_of(&mut cmd)?;
        let line = out
            .lines()
            .find(|l| l.starts_with("{\"cluster\""))
            .context("the run printed no cluster line")?;
        let mut json: serde_json::Value = serde_json::from_str(line).context("the cluster line")?;
        json["cluster"]["wall_s"] = started.elapsed().as_secs_f64().into();
        json["bench"] = "mpi".into();
        println!("{json}");
    }
    Ok(())
}
