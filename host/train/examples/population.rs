//! Writes a run's last population as model files, `OUT/individual-NN.myogrip` in
//! population order, for studying the agent's choice (`myogrip eval` on each):
//!
//! ```sh
//! cargo run --release -p myogrip-train --example population -- RUN OUT
//! ```
use std::path::PathBuf;

use anyhow::Context;
use myogrip_train::run::Run;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args_os().skip(1).map(PathBuf::from);
    let (Some(dir), Some(out)) = (args.next(), args.next()) else {
        anyhow::bail!("usage: population RUN OUT");
    };
    let run = Run::new(dir, 1, Default::default());
    let models = run.population_models()?;
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    for (i, bytes) in models.iter().enumerate() {
        std::fs::write(out.join(format!("individual-{i:02}.myogrip")), bytes)?;
    }
    println!("{} models in {}", models.len(), out.display());
    Ok(())
}
