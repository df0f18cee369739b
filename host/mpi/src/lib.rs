//! The trainer's [`Cluster`] over MPI (rsmpi on the system's Open MPI): `mpirun -n N
//! myogrip train …` spreads each generation's episodes over N processes
//! (docs/cluster.md). Every call is a collective on `MPI_COMM_WORLD`, made from the main
//! thread only (the worker threads never call MPI: `MPI_THREAD_FUNNELED`).
use std::cell::Cell;
use std::time::Instant;

use anyhow::{Context, bail};
use mpi::datatype::PartitionMut;
use mpi::environment::Universe;
use mpi::topology::{Color, SimpleCommunicator};
use mpi::traits::*;
use mpi::{Count, Threading};
use myogrip_train::cluster::{Cluster, Traffic};

/// A communicator: `MPI_COMM_WORLD` (kept with the universe that finalises MPI when
/// dropped) or a part of it ([`Cluster::split`]).
pub struct MpiCluster {
    world: SimpleCommunicator,
    traffic: Cell<Traffic>,
    // Dropped last: MPI_Finalize (world only).
    _universe: Option<Universe>,
}

impl MpiCluster {
    /// Initialises MPI (once per process).
    pub fn init() -> anyhow::Result<MpiCluster> {
        let (universe, threading) = mpi::initialize_with_threading(Threading::Funneled)
            .context("MPI was already initialised")?;
        if threading < Threading::Funneled {
            bail!("the MPI library offers {threading:?}, the trainer needs Funneled");
        }
        Ok(MpiCluster {
            world: universe.world(),
            traffic: Cell::new(Traffic::default()),
            _universe: Some(universe),
        })
    }
}

fn count(len: usize) -> anyhow::Result<Count> {
    Count::try_from(len).with_context(|| format!("a message of {len} bytes exceeds MPI's count"))
}

impl Cluster for MpiCluster {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn broadcast(&self, bytes: &mut Vec<u8>) -> anyhow::Result<()> {
        let started = Instant::now();
        let root = self.world.process_at_rank(0);
        let mut len = bytes.len() as u64;
        root.broadcast_into(&mut len);
        let len = usize::try_from(len).context("a broadcast longer than memory")?;
        count(len)?;
        if self.rank() != 0 {
            bytes.clear();
            bytes.resize(len, 0);
        }
        root.broadcast_into(&mut bytes[..]);
        let s = started.elapsed().as_secs_f64();
        if self.rank() == 0 {
            Traffic::add(&self.traffic, len * (self.size() - 1), 0, s);
        } else {
            Traffic::add(&self.traffic, 0, len, s);
        }
        Ok(())
    }

    fn gather(&self, mine: &[u8]) -> anyhow::Result<Vec<Vec<u8>>> {
        let started = Instant::now();
        let root = self.world.process_at_rank(0);
        let len = count(mine.len())?;
        if self.rank() != 0 {
            root.gather_into(&len);
            root.gather_varcount_into(mine);
            Traffic::add(
                &self.traffic,
                mine.len(),
                0,
                started.elapsed().as_secs_f64(),
            );
            return Ok(Vec::new());
        }
        let mut counts: Vec<Count> = vec![0; self.size()];
        root.gather_into_root(&len, &mut counts[..]);
        let displs: Vec<Count> = counts
            .iter()
            .scan(0, |at, &c| {
                let d = *at;
                *at += c;
                Some(d)
            })
            .collect();
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        count(total)?;
        let mut buf = vec![0u8; total];
        {
            let mut partition = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
            root.gather_varcount_into_root(mine, &mut partition);
        }
        let parts = counts
            .iter()
            .zip(&displs)
            .map(|(&c, &d)| buf[d as usize..(d + c) as usize].to_vec())
            .collect();
        Traffic::add(
            &self.traffic,
            0,
            total - mine.len(),
            started.elapsed().as_secs_f64(),
        );
        Ok(parts)
    }

    fn traffic(&self) -> Traffic {
        self.traffic.get()
    }

    fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }

    fn split(&self, color: usize) -> anyhow::Result<Box<dyn Cluster>> {
        let value = i32::try_from(color).context("a split color beyond MPI's int")?;
        let part = self
            .world
            .split_by_color(Color::with_value(value))
            .context("MPI_Comm_split gave no communicator for a defined color")?;
        Ok(Box::new(MpiCluster {
            world: part,
            traffic: Cell::new(Traffic::default()),
            _universe: None,
        }))
    }
}
