//! `table3.md`: the table for people, beside the paper's numbers.
use std::fmt::Write as _;

use super::config::POSITIONS;
use super::table3::{MARKDOWN_FILE, SUCCESS_MIN_POSITIONS, Table3};
use crate::run::start::{REFERENCE_SOURCE, StartSpec};

/// Paper Table 3: every one of the 12 agents picked up and released both objects.
const PAPER_SUCCESS: &str = "12/12 (100 %)";
/// Paper §3.3: θsum at step 750 against step 1200, both objects.
const PAPER_P: &str = "0.0011";

pub fn markdown(t: &Table3) -> String {
    let names: Vec<&str> = t
        .agents
        .first()
        .map(|a| a.objects.iter().map(|o| o.name.as_str()).collect())
        .unwrap_or_default();
    let mut md = String::new();
    let _ = writeln!(md, "# Table 3 reproduced ({} scale)\n", t.scale.name());
    let _ = writeln!(
        md,
        "Positions picked up and released of {POSITIONS} per agent and object, on the \
         held-out dataset's sequence 2: by our rule (θsum < 360° at step 1200) / by the \
         paper's (no θsum bound). ✓ = at least {SUCCESS_MIN_POSITIONS} by our rule.\n"
    );
    if let Some(start) = &t.start_model {
        let what = if start.file == StartSpec::REFERENCE_WORD {
            format!("the built-in reference agent (`--start reference`, {REFERENCE_SOURCE})")
        } else {
            format!("`{}`", start.file)
        };
        let _ = writeln!(
            md,
            "Every agent was adapted from a trained agent: CMA-ES started at the weights of \
             {what} (CRC-32C {}), not at the paper's 0 (`--start none`).\n",
            start.crc32c
        );
    }
    let mut head = String::from("| agent |");
    let mut rule = String::from("| --- |");
    for n in &names {
        let _ = write!(head, " {n} ours | {n} paper rule |");
        rule += " --- | --- |";
    }
    let _ = writeln!(md, "{head}\n{rule}");
    for a in &t.agents {
        let _ = write!(md, "| {}-{} |", a.participant, a.dataset);
        for o in &a.objects {
            let tick = if o.success { " ✓" } else { "" };
            let (k, n) = (o.positions_succeeded, o.positions_tried);
            let _ = write!(
                md,
                " {k}/{n}{tick} | {}/{n} |",
                o.positions_succeeded_paper_rule
            );
        }
        md.push('\n');
    }
    let _ = writeln!(
        md,
        "\n| object | agents succeeding (ours) | paper |\n| --- | --- | --- |"
    );
    for (k, n) in names.iter().enumerate() {
        let ok = t.agents.iter().filter(|a| a.objects[k].success).count();
        let all = t.agents.len();
        let pct = 100.0 * ok as f64 / all.max(1) as f64;
        let _ = writeln!(md, "| {n} | {ok}/{all} ({pct:.0} %) | {PAPER_SUCCESS} |");
    }
    let _ = writeln!(
        md,
        "\nWilcoxon signed-rank test, two-sided, across agents (position 0): θsum at step \
         750 paired with step 1200 (the paper calls it rank-sum; its data are paired).\n\n\
         | object | n | statistic | p | paper p | mean θsum 750 (°) | mean θsum 1200 (°) |\n\
         | --- | --- | --- | --- | --- | --- | --- |"
    );
    for (name, w) in &t.wilcoxon {
        let p = if w.p.is_nan() {
            "—".to_string()
        } else {
            format!("{:.4}", w.p)
        };
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {p} | {PAPER_P} | {:.1} | {:.1} |",
            w.n, w.statistic, w.theta_sum_750_mean, w.theta_sum_1200_mean
        );
    }
    if let Some(w) = t.wilcoxon.values().next() {
        let _ = writeln!(md, "\nMethod: {}.\n", w.variant);
    }
    let _ = writeln!(md, "Fig. 4: {}.\n", figure_list(&names));
    let _ = writeln!(
        md,
        "Produced ({MARKDOWN_FILE}, table3.json) by:\n\n```sh\n{}\n```",
        t.commands.first().map_or("", |c| c.as_str())
    );
    md
}

fn figure_list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`fig4_{n}.png`, `fig4_hold_{n}.png`"))
        .collect::<Vec<_>>()
        .join(", ")
}
