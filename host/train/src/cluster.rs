//! The processes a training or a reproduction runs on (docs/cluster.md).
//!
//! One process ([`Solo`]) is the default. Under `mpirun` (the `myogrip` binary built with
//! its `mpi` feature, crate `myogrip-mpi`) rank 0 runs CMA-ES, the checkpoints and every
//! file, and spreads each generation's episodes over all ranks ([`crate::run::pool`]);
//! the other ranks serve it ([`crate::run::spread`]). The reproductions spread their
//! agents and pickups over the ranks ([`crate::reproduce`]). Every result depends only on
//! its own episode, so the bytes are the same for any number of ranks. This module imports
//! nothing else of the crate.
//!
//! The trait moves bytes; what they mean (postcard messages) stays in this crate, so an
//! engine's binding is a few collective calls.
use std::cell::Cell;

use anyhow::{Context, anyhow, bail};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// A group of processes that move bytes collectively. Every rank must make the same
/// calls in the same order (MPI's collective rule).
pub trait Cluster {
    fn rank(&self) -> usize;
    fn size(&self) -> usize;
    /// Rank 0's `bytes` on every rank (replaced in place elsewhere).
    fn broadcast(&self, bytes: &mut Vec<u8>) -> anyhow::Result<()>;
    /// Every rank's `mine`, in rank order, on rank 0; empty elsewhere.
    fn gather(&self, mine: &[u8]) -> anyhow::Result<Vec<Vec<u8>>>;
    /// What this rank has moved so far.
    fn traffic(&self) -> Traffic;
    /// Ends every rank at once with `code`: for an error on one rank, which the others
    /// may be waiting on in a collective call.
    fn abort(&self, code: i32) -> !;
    /// The ranks that give the same `color`, as their own cluster, in this one's rank
    /// order (collective: every rank calls it).
    fn split(&self, color: usize) -> anyhow::Result<Box<dyn Cluster>>;
}

/// Bytes moved and the wall time spent in collective calls (which includes waiting for
/// the slowest rank), counted by the rank that reads it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Traffic {
    /// Broadcast payload × the ranks it reached, plus what this rank gathered to others.
    pub bytes_sent: u64,
    /// Gathered from the other ranks, or received by broadcast.
    pub bytes_received: u64,
    pub comm_s: f64,
}

impl Traffic {
    /// Counts one collective call of `seconds` (for an engine's [`Cluster::traffic`]).
    pub fn add(cell: &Cell<Traffic>, sent: usize, received: usize, seconds: f64) {
        let mut t = cell.get();
        t.bytes_sent += sent as u64;
        t.bytes_received += received as u64;
        t.comm_s += seconds;
        cell.set(t);
    }

    /// What moved since `before`.
    pub fn since(self, before: Traffic) -> Traffic {
        Traffic {
            bytes_sent: self.bytes_sent - before.bytes_sent,
            bytes_received: self.bytes_received - before.bytes_received,
            comm_s: self.comm_s - before.comm_s,
        }
    }
}

/// One process: nothing moves.
#[derive(Debug, Default)]
pub struct Solo;

impl Cluster for Solo {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn broadcast(&self, _: &mut Vec<u8>) -> anyhow::Result<()> {
        Ok(())
    }
    fn gather(&self, mine: &[u8]) -> anyhow::Result<Vec<Vec<u8>>> {
        Ok(vec![mine.to_vec()])
    }
    fn traffic(&self) -> Traffic {
        Traffic::default()
    }
    fn abort(&self, code: i32) -> ! {
        std::process::exit(code)
    }
    fn split(&self, _: usize) -> anyhow::Result<Box<dyn Cluster>> {
        Ok(Box::new(Solo))
    }
}

/// The half-open range of `tasks` that `rank` of `size` computes: contiguous blocks in
/// rank order, sizes differing by at most one, so the gathered blocks are task order.
pub fn block(tasks: usize, rank: usize, size: usize) -> std::ops::Range<usize> {
    let start = tasks * rank / size;
    let end = tasks * (rank + 1) / size;
    start..end
}

/// Rank 0's `value` on every rank.
pub fn broadcast<T: Serialize + DeserializeOwned>(
    cluster: &dyn Cluster,
    value: Option<&T>,
) -> anyhow::Result<T> {
    let mut bytes = match value {
        Some(v) if cluster.rank() == 0 => postcard::to_stdvec(v).context("encoding a message")?,
        None if cluster.rank() == 0 => bail!("internal: rank 0 broadcasts a value"),
        _ => Vec::new(),
    };
    cluster.broadcast(&mut bytes)?;
    postcard::from_bytes(&bytes).context("decoding rank 0's message")
}

/// Every rank's outcome, in rank order, on rank 0 (an empty list elsewhere). A rank's
/// error travels as its message, so every rank reaches the call and none waits forever;
/// rank 0 then fails with the first error, naming its rank.
pub fn gather<T: Serialize + DeserializeOwned>(
    cluster: &dyn Cluster,
    mine: anyhow::Result<T>,
) -> anyhow::Result<Vec<T>> {
    let wire: Result<T, String> = mine.map_err(|e| format!("{e:#}"));
    let bytes = postcard::to_stdvec(&wire).context("encoding a result")?;
    let all = cluster.gather(&bytes)?;
    all.iter()
        .enumerate()
        .map(|(rank, b)| {
            let wire: Result<T, String> = postcard::from_bytes(b)
                .with_context(|| format!("decoding rank {rank}'s result"))?;
            wire.map_err(|e| anyhow!("rank {rank}: {e}"))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_cover_the_tasks_in_order_and_differ_by_at_most_one() {
        for tasks in [0, 1, 5, 120, 121] {
            for size in 1..=7 {
                let blocks: Vec<_> = (0..size).map(|r| block(tasks, r, size)).collect();
                assert_eq!(blocks[0].start, 0);
                assert_eq!(blocks[size - 1].end, tasks);
                for w in blocks.windows(2) {
                    assert_eq!(w[0].end, w[1].start);
                }
                let lens: Vec<usize> = blocks.iter().map(|b| b.len()).collect();
                let (min, max) = (lens.iter().min().unwrap(), lens.iter().max().unwrap());
                assert!(max - min <= 1, "{tasks} tasks on {size}: {lens:?}");
            }
        }
    }

    #[test]
    fn a_solo_gather_returns_its_own_result_and_an_error_names_rank_0() {
        let ok = gather(&Solo, Ok(vec![1.5f64, -2.0])).unwrap();
        assert_eq!(ok, vec![vec![1.5, -2.0]]);
        let err = gather::<u8>(&Solo, Err(anyhow!("no EMG file"))).unwrap_err();
        assert_eq!(err.to_string(), "rank 0: no EMG file");
        let echoed: (u32, String) = broadcast(&Solo, Some(&(7, "seven".to_string()))).unwrap();
        assert_eq!(echoed, (7, "seven".to_string()));
    }
}
