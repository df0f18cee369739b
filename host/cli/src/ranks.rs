//! Running under `mpirun` (the `mpi` feature, docs/cluster.md): this process's place in the
//! job, and which commands spread over the ranks.
use std::rc::Rc;

use anyhow::bail;
use myogrip_train::cluster::Cluster;

/// The job this process belongs to: MPI's world with the `mpi` feature, else this process.
pub fn join() -> anyhow::Result<Rc<dyn Cluster>> {
    #[cfg(feature = "mpi")]
    {
        Ok(Rc::new(myogrip_mpi::MpiCluster::init()?))
    }
    #[cfg(not(feature = "mpi"))]
    {
        if let Some(size) = launched_size().filter(|&n| n > 1) {
            bail!(
                "started as one of {size} MPI processes, but this myogrip was built without \
                 MPI: every process would run the whole command; build it with `cargo build \
                 --release -p myogrip --features mpi` (docs/cluster.md)"
            );
        }
        Ok(Rc::new(myogrip_train::cluster::Solo))
    }
}

/// The process count an MPI launcher (Open MPI, MPICH/Hydra, Slurm) announces, if any.
#[cfg(not(feature = "mpi"))]
fn launched_size() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse().ok())
}

/// Refuses a command that does not spread over ranks when there are several (each rank
/// would write the same files).
pub fn refuse(command: &str, cluster: &dyn Cluster) -> anyhow::Result<()> {
    if cluster.size() > 1 {
        bail!(
            "`myogrip {command}` runs as one process; only `train` and `reproduce` spread over \
             the {} MPI ranks (docs/cluster.md)",
            cluster.size()
        );
    }
    Ok(())
}
