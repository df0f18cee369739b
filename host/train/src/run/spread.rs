//! The jobs of a training spread over a [`Cluster`] (docs/cluster.md): rank 0's
//! [`crate::run::Run`] sends them through the fitness pool, every other rank [`serve`]s.
use anyhow::{anyhow, bail};
use serde::{Deserialize, Serialize};

use super::{FitnessPool, Prepared, Settings};
use crate::cluster::{Cluster, broadcast, gather};

/// What rank 0 asks the other ranks of a training to do ([`serve`]).
#[derive(Debug, Serialize, Deserialize)]
pub enum Job {
    /// Build the worlds of a run with these settings (the run's [`Prepared`]).
    Prepare(Box<Settings>),
    /// [`FitnessPool::place_objects`].
    Place(u32),
    /// Each rank's block of the episodes of [`FitnessPool::training`].
    Training(Vec<Vec<f64>>),
    /// The same for [`FitnessPool::heldout`].
    Heldout(Vec<Vec<f64>>),
    /// The run is over (finished, interrupted or failed on rank 0).
    End,
}

/// Tells the other ranks that rank 0's work is done; they return from [`serve`].
pub fn end(cluster: &dyn Cluster) -> anyhow::Result<()> {
    if cluster.size() > 1 {
        broadcast(cluster, Some(&Job::End))?;
    }
    Ok(())
}

/// A rank other than 0 of a training: computes its share of every job rank 0 sends
/// until [`Job::End`], each worker thread of `threads` (0: one per core) its own worlds.
pub fn serve(cluster: &dyn Cluster, threads: usize) -> anyhow::Result<()> {
    if cluster.rank() == 0 {
        bail!("internal: rank 0 drives the run, it does not serve");
    }
    let mut pool: Option<FitnessPool> = None;
    loop {
        let job: Job = broadcast(cluster, None)?;
        match job {
            Job::End => return Ok(()),
            Job::Prepare(settings) => {
                let built = Prepared::new(&settings, threads);
                let ack = built.as_ref().map(|_| ()).map_err(|e| anyhow!("{e:#}"));
                pool = built.ok().map(|p| p.pool);
                gather(cluster, ack)?;
            }
            Job::Place(p) => {
                if let Some(pool) = &pool {
                    pool.place_objects(p);
                }
            }
            Job::Training(population) => {
                let mine = prepared(&pool).and_then(|p| p.training_block(&population, cluster));
                gather(cluster, mine)?;
            }
            Job::Heldout(population) => {
                let mine = prepared(&pool).and_then(|p| p.heldout_block(&population, cluster));
                gather(cluster, mine)?;
            }
        }
    }
}

/// The worlds of the last [`Job::Prepare`], or why there are none.
fn prepared(pool: &Option<FitnessPool>) -> anyhow::Result<&FitnessPool> {
    pool.as_ref()
        .ok_or_else(|| anyhow!("no run was prepared on this rank"))
}
