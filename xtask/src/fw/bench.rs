//! `cargo xtask fw bench`: executed instructions of the controller on Cortex-M4F, counted
//! by QEMU, and the firmware's flash and RAM, as one JSON line on stdout:
//! `{"sample_instructions":…,"tick_instructions":…,"flash_bytes":…,"qemu_flash_bytes":…,`
//! `"ram_bytes":…,"verify_instructions":…,"verify_step_instructions":…}`.
//!
//! - Instructions: `qemu_bench` calls `Controller::on_sample` between two marker functions
//!   (`myogrip_bench_start` / `_end`); QEMU runs it with one instruction per translation
//!   block and logs every block executed (`-singlestep -d exec,nochain`), so the trace
//!   lines between the markers' addresses are the instructions executed, less the markers'
//!   own (measured by an empty measurement). DWT's cycle counter reads 0 in QEMU.
//!   `sample_instructions` is the worst sample without a tick (one that completes a TEMG
//!   window), `tick_instructions` the worst sample with a tick (its features, the network
//!   step, targets, clamp and rate limit, frame packing and queueing).
//! - `flash_bytes`: the product image's (the STM32F446 board's `stm32`, size-optimised
//!   release) allocated sections outside RAM, plus `.data`'s initial values.
//!   `qemu_flash_bytes`: the QEMU image's, which also holds the simulated ports and the
//!   semihosting log (less the board's test input, `.test_data`: the EMG vector and the
//!   test models).
//! - `verify_instructions`: the signature check of the vectors' model in one call;
//!   `verify_step_instructions`: the longest of its steps, one of which a poll runs while
//!   a transfer's model is checked (the tick waits at most that long).
//! - `ram_bytes`: its statics + the controller (held by `main`; less the simulated NOR
//!   flash inside it, which is flash on a real board) + the deepest stack the measured
//!   calls and polls used.
//!
//! Details (means, the parts alone) go to stderr. The same line is written to
//! `target/fw/bench.json`. The command fails when a number exceeds its budget
//! ([`BUDGETS`]; `--budget NAME=VALUE` overrides one, to try the check).
use std::collections::BTreeMap;
use std::time::Duration;

use anyhow::{Context, Result, bail};

use super::{board, build, decode_defmt, run_qemu};
use crate::size;

const START: &str = "myogrip_bench_start";
const END: &str = "myogrip_bench_end";

/// Kinds of measurement (see firmware/images/src/bin/qemu_bench.rs).
const SAMPLE: u8 = 0;
const WINDOW: u8 = 1;
const TICK: u8 = 2;
const PARTS: &[(u8, &str)] = &[
    (3, "FeatureExtractor::push, 3 channels"),
    (7, "FeatureExtractor::push completing a window"),
    (4, "PackedNet::step_with(DspLayer), 8-30-16 full wiring"),
    (8, "PackedNet::step_with(DspLayer), 8-30-16 layered wiring"),
    (5, "Eq. 19 targets + 4 joint-target frames"),
];
const EMPTY: u8 = 6;
/// One step of the signature check, and the whole check.
const VERIFY_STEP: u8 = 9;
const VERIFY: u8 = 10;

/// The firmware's budgets, one per JSON field: the tick must fit 4000 instructions (the
/// 10 ms control period's share of the MCU the product reserves for the controller), a
/// sample without a tick 150, the product image 80 KiB of flash with the signature check
/// (the QEMU image, with the simulated ports and the semihosting log, 96 KiB) and the
/// controller 16 KiB of RAM (the product's part budget; firmware/README.md); a model's
/// signature check 10 M instructions in all (≈ 55 ms at 180 MHz, once per model), and one
/// of its steps, which one poll runs, 150 000 (≈ 0.8 ms at 180 MHz: less than the 1.6 ms
/// of flash programming a poll may already take, so the tick stays as late as it was).
pub const BUDGETS: [(&str, u64); 7] = [
    ("sample_instructions", 150),
    ("tick_instructions", 4000),
    ("flash_bytes", 81920),
    ("qemu_flash_bytes", 98304),
    ("ram_bytes", 16384),
    ("verify_instructions", 10_000_000),
    ("verify_step_instructions", 150_000),
];

/// One bench run's numbers, in [`BUDGETS`]' order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Measured {
    pub sample_instructions: u64,
    pub tick_instructions: u64,
    pub flash_bytes: u64,
    pub qemu_flash_bytes: u64,
    pub ram_bytes: u64,
    pub verify_instructions: u64,
    pub verify_step_instructions: u64,
}

impl Measured {
    fn fields(&self) -> [(&'static str, u64); 7] {
        [
            ("sample_instructions", self.sample_instructions),
            ("tick_instructions", self.tick_instructions),
            ("flash_bytes", self.flash_bytes),
            ("qemu_flash_bytes", self.qemu_flash_bytes),
            ("ram_bytes", self.ram_bytes),
            ("verify_instructions", self.verify_instructions),
            ("verify_step_instructions", self.verify_step_instructions),
        ]
    }

    /// The JSON line `fw bench` prints.
    pub fn json(&self) -> String {
        let body: Vec<String> = self
            .fields()
            .iter()
            .map(|(name, value)| format!("\"{name}\":{value}"))
            .collect();
        format!("{{{}}}", body.join(","))
    }
}

/// `--budget NAME=VALUE` flags applied over [`BUDGETS`].
pub fn budgets_from_args(args: &[String]) -> Result<Vec<(&'static str, u64)>> {
    let mut budgets = BUDGETS.to_vec();
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        if arg != "--budget" {
            bail!("unknown fw bench argument `{arg}` (expected `--budget NAME=VALUE`)");
        }
        let setting = it.next().context("`--budget` needs NAME=VALUE")?;
        let (name, value) = setting
            .split_once('=')
            .with_context(|| format!("`--budget {setting}`: expected NAME=VALUE"))?;
        let value: u64 = value
            .parse()
            .with_context(|| format!("`--budget {setting}`: VALUE is not a whole number"))?;
        let slot = budgets
            .iter_mut()
            .find(|(known, _)| *known == name)
            .with_context(|| {
                let names: Vec<&str> = BUDGETS.iter().map(|(n, _)| *n).collect();
                format!(
                    "`--budget {setting}`: no budget `{name}` (one of {})",
                    names.join(", ")
                )
            })?;
        slot.1 = value;
    }
    Ok(budgets)
}

/// Every number over its budget, each with both values; `Ok` when all fit.
pub fn check_budgets(measured: &Measured, budgets: &[(&str, u64)]) -> Result<()> {
    let over: Vec<String> = measured
        .fields()
        .iter()
        .filter_map(|&(name, value)| {
            let (_, budget) = budgets.iter().find(|(n, _)| *n == name)?;
            (value > *budget).then(|| format!("{name} {value} > budget {budget}"))
        })
        .collect();
    if over.is_empty() {
        Ok(())
    } else {
        bail!("fw bench: over budget: {}", over.join("; "))
    }
}

pub fn run(args: &[String]) -> Result<()> {
    let budgets = budgets_from_args(args)?;
    let dir = build(board("qemu")?, true)?;
    let bench = dir.join("qemu_bench");
    let start = size::symbol_address(&bench, START)?.with_context(|| format!("no {START}"))?;
    let end = size::symbol_address(&bench, END)?.with_context(|| format!("no {END}"))?;
    let trace = dir.join("qemu_bench.trace");
    let trace_arg = trace.to_string_lossy().into_owned();
    let run = run_qemu(
        &bench,
        &["-singlestep", "-d", "exec,nochain", "-D", &trace_arg],
        Duration::from_secs(120),
    )?;
    let log = decode_defmt(&bench, &run.stream)?;
    if run.code != Some(0) {
        bail!("qemu_bench failed (exit {:?}):\n{log}", run.code);
    }
    // Streamed: the signature check alone is millions of trace lines.
    let file =
        std::fs::File::open(&trace).with_context(|| format!("opening {}", trace.display()))?;
    let counts = count_between(std::io::BufReader::new(file), start, end)?;
    std::fs::remove_file(&trace).ok();
    let kinds = parse_kinds(&log)?;
    if kinds.len() != counts.len() {
        bail!(
            "{} measurements traced, {} reported",
            counts.len(),
            kinds.len()
        );
    }
    let mut by_kind: BTreeMap<u8, Vec<u64>> = BTreeMap::new();
    for (&k, &c) in kinds.iter().zip(&counts) {
        by_kind.entry(k).or_default().push(c);
    }
    let overhead = by_kind
        .get(&EMPTY)
        .and_then(|v| v.iter().min())
        .copied()
        .unwrap_or(0);
    let stats = |k: u8| -> Option<(u64, u64, f64)> {
        let v = by_kind.get(&k)?;
        let net: Vec<u64> = v.iter().map(|c| c.saturating_sub(overhead)).collect();
        let mean = net.iter().sum::<u64>() as f64 / net.len() as f64;
        Some((*net.iter().min()?, *net.iter().max()?, mean))
    };
    for (k, name) in [
        (SAMPLE, "sample"),
        (WINDOW, "sample + window"),
        (TICK, "sample + tick"),
        (VERIFY_STEP, "signature check, one step (one poll)"),
        (VERIFY, "signature check, whole"),
    ]
    .iter()
    .copied()
    .chain(PARTS.iter().copied())
    {
        if let Some((min, max, mean)) = stats(k) {
            let n = by_kind[&k].len();
            eprintln!("fw bench: {name:<45} min {min:>6} max {max:>6} mean {mean:>9.1} ({n} runs)");
        }
    }
    let sample = stats(WINDOW)
        .into_iter()
        .chain(stats(SAMPLE))
        .map(|(_, max, _)| max)
        .max()
        .context("no sample measured")?;
    let tick = stats(TICK).context("no tick measured")?.1;
    let verify = stats(VERIFY).context("no signature check measured")?.1;
    let (_, verify_step, _) = stats(VERIFY_STEP).context("no signature check step measured")?;
    let steps = by_kind.get(&VERIFY_STEP).map_or(0, Vec::len);
    let steps_total: u64 = by_kind
        .get(&VERIFY_STEP)
        .map_or(0, |v| v.iter().map(|c| c.saturating_sub(overhead)).sum());
    eprintln!(
        "fw bench: signature check: {verify} instructions in one call, {steps_total} in {steps} \
         steps of at most {verify_step} (one per poll: {:.2} ms at 180 MHz, one instruction a \
         cycle)",
        verify_step as f64 / 180_000.0
    );

    let sizes = parse_sizes(&log)?;
    let image = size::firmware_memory(&dir.join("qemu"))?;
    let product = size::firmware_memory(&build(board("stm32")?, true)?.join("stm32"))?;
    let controller = sizes.controller.saturating_sub(sizes.simulated_flash);
    // A poll that runs a signature check step: the deepest of both (counted in full).
    let stack = sizes.stack_peak + sizes.verify_stack_peak;
    let ram = image.ram_static + controller + stack;
    eprintln!(
        "fw bench: flash {} B (the STM32F446 image; the QEMU image {} B without {} B of test \
         EMG); RAM {} B = statics {} + controller {} (without its {} B simulated NOR) + stack \
         peak {} + {} of a signature check step",
        product.flash,
        image.flash,
        image.test_data,
        ram,
        image.ram_static,
        controller,
        sizes.simulated_flash,
        sizes.stack_peak,
        sizes.verify_stack_peak
    );
    let budget_text: Vec<String> = budgets.iter().map(|(n, b)| format!("{n} <= {b}")).collect();
    eprintln!(
        "fw bench: budgets: {} (markers' own {overhead} instructions subtracted)",
        budget_text.join(", ")
    );
    let measured = Measured {
        sample_instructions: sample,
        tick_instructions: tick,
        flash_bytes: product.flash,
        qemu_flash_bytes: image.flash,
        ram_bytes: ram,
        verify_instructions: verify,
        verify_step_instructions: verify_step,
    };
    let line = measured.json();
    println!("{line}");
    let json_path = super::target_dir().join("bench.json");
    std::fs::write(&json_path, format!("{line}\n"))
        .with_context(|| format!("writing {}", json_path.display()))?;
    check_budgets(&measured, &budgets)
}

/// Instructions between each execution of `start` and the next of `end` in a
/// `-d exec` trace (one instruction per line with `-singlestep`): lines look like
/// `Trace 0: 0x7f… [00800408/00000400/00000110/ff000201] symbol`, the pc second.
pub fn count_between(trace: impl std::io::BufRead, start: u64, end: u64) -> Result<Vec<u64>> {
    let mut counts = Vec::new();
    let mut current: Option<u64> = None;
    for line in trace.lines() {
        let line = line.context("reading the trace")?;
        let Some(fields) = line.split_once('[').map(|(_, rest)| rest) else {
            continue;
        };
        let pc = fields
            .split('/')
            .nth(1)
            .and_then(|pc| u64::from_str_radix(pc, 16).ok())
            .with_context(|| format!("unreadable trace line `{line}`"))?;
        if pc == start {
            current = Some(0);
        } else if pc == end {
            if let Some(n) = current.take() {
                counts.push(n);
            }
        } else if let Some(n) = current.as_mut() {
            *n += 1;
        }
    }
    Ok(counts)
}

fn parse_kinds(log: &str) -> Result<Vec<u8>> {
    let list = log
        .lines()
        .find_map(|l| l.trim().strip_prefix("bench kinds "))
        .context("qemu_bench printed no `bench kinds` line")?;
    list.trim_matches(|c| c == '[' || c == ']')
        .split(',')
        .map(|k| k.trim().parse::<u8>().context("a kind"))
        .collect()
}

struct Sizes {
    controller: u64,
    simulated_flash: u64,
    stack_peak: u64,
    /// The signature check's steps: a poll runs one on top of its own stack.
    verify_stack_peak: u64,
}

fn parse_sizes(log: &str) -> Result<Sizes> {
    let line = log
        .lines()
        .find_map(|l| l.trim().strip_prefix("bench controller_bytes "))
        .context("qemu_bench printed no sizes")?;
    let words: Vec<&str> = line.split_whitespace().collect();
    let get = |key: &str| -> Result<u64> {
        let at = words
            .iter()
            .position(|w| *w == key)
            .with_context(|| key.to_owned())?;
        words
            .get(at + 1)
            .context("value")?
            .parse()
            .context("a number")
    };
    Ok(Sizes {
        controller: words.first().context("controller_bytes")?.parse()?,
        simulated_flash: get("flash_model_bytes")?,
        stack_peak: get("stack_peak")?,
        verify_stack_peak: get("verify_stack_peak")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_the_instructions_between_the_markers() {
        let trace = "\
Trace 0: 0x1 [00800408/00000100/00000110/ff000201] main
Trace 0: 0x1 [00800408/00000200/00000110/ff000201] myogrip_bench_start
Trace 0: 0x1 [00800408/00000202/00000110/ff000201] myogrip_bench_start
Trace 0: 0x1 [00800408/00000104/00000110/ff000201] main
Trace 0: 0x1 [00800408/00000300/00000110/ff000201] myogrip_bench_end
Trace 0: 0x1 [00800408/00000104/00000110/ff000201] main
Trace 0: 0x1 [00800408/00000200/00000110/ff000201] myogrip_bench_start
Trace 0: 0x1 [00800408/00000300/00000110/ff000201] myogrip_bench_end
";
        assert_eq!(
            count_between(trace.as_bytes(), 0x200, 0x300).unwrap(),
            vec![2, 0]
        );
    }

    #[test]
    fn reads_the_reports() {
        let log = " bench kinds [0, 1, 2, 6]\n bench controller_bytes 100 flash_model_bytes 40 stack_peak 8 verify_stack_peak 16\n";
        assert_eq!(parse_kinds(log).unwrap(), vec![0, 1, 2, 6]);
        let s = parse_sizes(log).unwrap();
        assert_eq!(
            (
                s.controller,
                s.simulated_flash,
                s.stack_peak,
                s.verify_stack_peak
            ),
            (100, 40, 8, 16)
        );
    }

    /// Made-up numbers within the budgets (the measured ones are `fw bench`'s output).
    fn measured() -> Measured {
        Measured {
            sample_instructions: 120,
            tick_instructions: 3500,
            flash_bytes: 60000,
            qemu_flash_bytes: 90000,
            ram_bytes: 12000,
            verify_instructions: 3_000_000,
            verify_step_instructions: 90_000,
        }
    }

    fn args(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn numbers_within_their_budgets_pass() {
        check_budgets(&measured(), &BUDGETS).unwrap();
    }

    #[test]
    fn a_lowered_budget_fails_and_names_the_number() {
        let budgets = budgets_from_args(&args(&["--budget", "tick_instructions=3000"])).unwrap();
        let err = check_budgets(&measured(), &budgets)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("tick_instructions 3500 > budget 3000"),
            "{err}"
        );
        assert!(!err.contains("ram_bytes"), "{err}");
    }

    #[test]
    fn every_number_over_budget_is_reported_together() {
        let budgets = budgets_from_args(&args(&[
            "--budget",
            "sample_instructions=100",
            "--budget",
            "ram_bytes=1",
        ]))
        .unwrap();
        let err = check_budgets(&measured(), &budgets)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("sample_instructions 120 > budget 100"),
            "{err}"
        );
        assert!(err.contains("ram_bytes 12000 > budget 1"), "{err}");
    }

    #[test]
    fn an_unknown_budget_or_value_is_refused() {
        assert!(budgets_from_args(&args(&["--budget", "ticks=1"])).is_err());
        assert!(budgets_from_args(&args(&["--budget", "ram_bytes=lots"])).is_err());
        assert!(budgets_from_args(&args(&["--budget"])).is_err());
        assert!(budgets_from_args(&args(&["--fast"])).is_err());
    }

    #[test]
    fn the_json_line_keeps_its_field_order() {
        assert_eq!(
            measured().json(),
            "{\"sample_instructions\":120,\"tick_instructions\":3500,\"flash_bytes\":60000,\"qemu_flash_bytes\":90000,\"ram_bytes\":12000,\"verify_instructions\":3000000,\"verify_step_instructions\":90000}"
        );
    }
}
