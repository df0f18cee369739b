//! `myogrip reproduce all`: Table 3 with Fig. 4 and the Wilcoxon test, then Table 4 with the
//! grasp taxonomies, in one directory, and one report of both (`report.md`, and
//! `report.html` with every picture inside it) beside the paper's numbers, with the
//! commands, the versions and the wall time of every part.
//!
//! Table 4 flies Table 3's C-1 agent when Table 3 trained one (the same agent the paper
//! uses), so nothing is trained twice.
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::Context;
use base64::Engine as _;

use super::config::{Config, StartFile};
use super::table3::{self, Ending};
use super::table4::{self, AGENT, Table4Config};
use crate::cluster::Cluster;
use crate::run::{MODEL_FILE, Scale, write_atomic};

pub const MARKDOWN_FILE: &str = "report.md";
pub const HTML_FILE: &str = "report.html";
/// The parts, each in its own subdirectory.
pub const TABLE3_DIR: &str = "table3";
pub const TABLE4_DIR: &str = "table4";

/// What to reproduce: `table3` and `table4` name the output directory `DIR` in their
/// `out` (each part writes under it).
#[derive(Clone, Debug)]
pub struct AllConfig {
    pub table3: Config,
    pub table4: Table4Config,
}

/// Runs both parts (each skips what it finished before) and writes the report. Under
/// several ranks every rank calls this: Table 3's agents and Table 4's episodes are spread
/// over them, and rank 0 writes the report (docs/cluster.md).
pub fn run(
    config: &AllConfig,
    stop: Arc<AtomicBool>,
    cluster: &dyn Cluster,
) -> anyhow::Result<Ending> {
    let wall = Instant::now();
    let out = config.table3.out.clone();
    let mut t3 = config.table3.clone();
    t3.out = out.join(TABLE3_DIR);
    // Every rank goes on to Table 4 (its episodes are spread too); rank 0 writes.
    if let e @ Ending::Interrupted { .. } = table3::run(&t3, stop.clone(), cluster)? {
        return Ok(e);
    }
    let mut t4 = config.table4.clone();
    t4.agent.out = out.join(TABLE4_DIR);
    if t4.model.is_none() && t3.agents().contains(&AGENT) {
        let path = t3.out.join(AGENT.dir()).join(MODEL_FILE);
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        t4.model = Some(StartFile {
            name: Path::new(TABLE3_DIR)
                .join(AGENT.dir())
                .join(MODEL_FILE)
                .to_string_lossy()
                .replace('\\', "/"),
            bytes,
        });
    }
    match table4::run(&t4, stop, cluster)? {
        Ending::Written => {}
        other => return Ok(other),
    }
    let read = |path: &Path| -> anyhow::Result<String> {
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
    };
    let json = |path: &Path| -> anyhow::Result<serde_json::Value> {
        serde_json::from_str(&read(path)?).with_context(|| format!("reading {}", path.display()))
    };
    let table3 = json(&t3.out.join(table3::JSON_FILE))?;
    let table4 = json(&t4.agent.out.join(table4::JSON_FILE))?;
    let budget = match t3.agents().first() {
        Some(&id) => {
            let s = t3.settings(id)?;
            (s.population, s.generations)
        }
        None => (0, 0),
    };
    let parts = Parts {
        budget,
        table3: &table3,
        table3_md: &read(&t3.out.join(table3::MARKDOWN_FILE))?,
        table4: &table4,
        table4_md: &read(&t4.agent.out.join(table4::MARKDOWN_FILE))?,
        command_line: &config.table3.command_line,
        scale: config.table3.scale,
        wall_s: wall.elapsed().as_secs_f64(),
    };
    let md = markdown(&parts);
    write_atomic(&out.join(MARKDOWN_FILE), md.as_bytes())?;
    write_atomic(&out.join(HTML_FILE), html(&md, &out)?.as_bytes())?;
    Ok(Ending::Written)
}

/// What the report is made of: each part's JSON and markdown.
pub struct Parts<'a> {
    /// Table 3's λ and generations per agent (of its first agent).
    pub budget: (usize, u64),
    pub table3: &'a serde_json::Value,
    pub table3_md: &'a str,
    pub table4: &'a serde_json::Value,
    pub table4_md: &'a str,
    pub command_line: &'a str,
    pub scale: Scale,
    /// This invocation's wall time (a part finished before counts only its reading).
    pub wall_s: f64,
}

/// `report.md`: both parts' tables with their figures, under one heading each; links into
/// the parts' directories.
pub fn markdown(p: &Parts<'_>) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# myogrip: the paper's results reproduced ({} scale)\n",
        p.scale.name()
    );
    let _ = writeln!(
        md,
        "myogrip {}, model file format {}. Produced by:\n\n```sh\n{}\n```\n",
        env!("CARGO_PKG_VERSION"),
        myogrip_shared::model::FORMAT_VERSION,
        p.command_line
    );
    let _ = writeln!(
        md,
        "| part | wall time |\n| --- | --- |\n| Table 3, Fig. 4, Wilcoxon | {:.0} s |\n\
         | Table 4, taxonomies | {:.0} s |\n| this invocation | {:.0} s |\n",
        p.table3["wall_s"].as_f64().unwrap_or(f64::NAN),
        p.table4["wall_s"].as_f64().unwrap_or(f64::NAN),
        p.wall_s
    );
    if p.scale == Scale::Quick {
        let _ = writeln!(
            md,
            "The quick scale is scaled down from the paper: each agent trains with λ {} for {} \
             generations (the paper: λ 50, 250 or 300; docs/training.md, \"The recipe\"), and \
             Table 4 tries {} positions per object (the paper: 100).\n",
            p.budget.0, p.budget.1, p.table4["positions"]
        );
    }
    md += &demote(p.table3_md, TABLE3_DIR);
    let _ = writeln!(md);
    let objects = p.table3["agents"][0]["objects"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    for o in &objects {
        let n = o["name"].as_str().unwrap_or("");
        let _ = writeln!(
            md,
            "![Fig. 4, {n}]({TABLE3_DIR}/fig4_{n}.png) ![Fig. 4 hold, {n}]({TABLE3_DIR}/fig4_hold_{n}.png)\n"
        );
    }
    md += &demote(p.table4_md, TABLE4_DIR);
    md
}

/// A part's markdown one heading level down, its relative links into its directory.
fn demote(md: &str, dir: &str) -> String {
    md.lines()
        .map(|line| {
            let line = if line.starts_with('#') {
                format!("#{line}")
            } else {
                line.to_string()
            };
            line.replace("](grasps/", &format!("]({dir}/grasps/"))
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// `report.html`: the markdown rendered, every local PNG inside the page as a data: URL so
/// the one file shows everything.
pub fn html(md: &str, dir: &Path) -> anyhow::Result<String> {
    use pulldown_cmark::{Event, Options, Parser, Tag};
    let mut images = Vec::new();
    let events: Vec<Event> = Parser::new_ext(md, Options::ENABLE_TABLES)
        .map(|e| match e {
            Event::Start(Tag::Image {
                link_type,
                dest_url,
                title,
                id,
            }) if dest_url.ends_with(".png") && !dest_url.contains(':') => {
                images.push(dest_url.to_string());
                let url = match std::fs::read(dir.join(dest_url.as_ref())) {
                    Ok(bytes) => format!(
                        "data:image/png;base64,{}",
                        base64::engine::general_purpose::STANDARD.encode(bytes)
                    ),
                    Err(_) => dest_url.to_string(),
                };
                Event::Start(Tag::Image {
                    link_type,
                    dest_url: url.into(),
                    title,
                    id,
                })
            }
            e => e,
        })
        .collect();
    let missing: Vec<&String> = images.iter().filter(|i| !dir.join(i).is_file()).collect();
    anyhow::ensure!(
        missing.is_empty(),
        "the report's pictures are missing: {missing:?}"
    );
    let mut body = String::new();
    pulldown_cmark::html::push_html(&mut body, events.into_iter());
    Ok(format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>myogrip: the paper's results reproduced</title><style>\
         body{{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:.2em .5em}}\
         img{{max-width:32em;vertical-align:top}}</style></head><body>\n{body}</body></html>\n"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_part_goes_one_level_down_and_its_pictures_into_its_directory() {
        let md = "# Table 4\n\n| a | ![x](grasps/Cuboid0-1.png) |\n";
        assert_eq!(
            demote(md, "table4"),
            "## Table 4\n\n| a | ![x](table4/grasps/Cuboid0-1.png) |\n"
        );
    }

    #[test]
    fn the_html_carries_its_pictures_and_refuses_a_missing_one() {
        let dir = tempfile::tempdir().unwrap();
        let png = b"\x89PNG\r\n\x1a\nfake";
        std::fs::write(dir.path().join("a.png"), png).unwrap();
        let page = html("| t |\n| --- |\n| ![a](a.png) |\n", dir.path()).unwrap();
        let b64 = base64::engine::general_purpose::STANDARD.encode(png);
        assert!(
            page.contains(&format!("src=\"data:image/png;base64,{b64}\"")),
            "{page}"
        );
        assert!(page.contains("<table>"), "{page}");
        let err = html("![b](b.png)", dir.path()).unwrap_err().to_string();
        assert!(err.contains("b.png"), "{err}");
    }
}
