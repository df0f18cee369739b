//! The fitness of individuals on every core: each worker thread owns its own set of
//! simulated worlds (environment 1 and one environment-2 world per training object),
//! built once and reset before every episode, so a generation rebuilds nothing.
//!
//! Determinism: an individual's fitness depends only on its weights and on worlds in the
//! state `HandWorld::new` built (`reset` restores the same bits), so any thread may
//! evaluate any individual and the results are the same for every thread count.
use std::sync::Mutex;

use anyhow::anyhow;
use myogrip_shared::network::Topology;
use myogrip_world::agent::QuantizedAgent;
use myogrip_world::emg_data::PreparedEmg;
use myogrip_world::episode::{ResetWorld, run_episode};
use myogrip_world::physics::objects::ObjectSpec;
use myogrip_world::physics::{HandWorld, WorldConfig};
use myogrip_world::schedule::Env;
use myogrip_world::target_loss::TargetLoss;

use super::encoding::Encoding;
use super::spread::Job;
use crate::cluster::{self, Cluster, Solo};
use crate::cmaes::ParallelEvaluator;

/// One worker's worlds.
struct Worlds {
    env1: HandWorld,
    /// Object-major: every placement of the first object, then of the next.
    env2: Vec<TargetLoss<HandWorld>>,
}

impl Worlds {
    fn new(
        cfg: &WorldConfig,
        env1: &WorldConfig,
        objects: &[ObjectSpec],
        placements: &[u32],
        target_loss_per_mille: u16,
    ) -> Worlds {
        Worlds {
            env1: HandWorld::new(env1, None, 0),
            env2: env2_worlds(cfg, objects, placements, target_loss_per_mille),
        }
    }
}

/// Every object at every placement, each pickup with its own seeded target-loss pattern
/// (seeded by its index, so the same in every worker and generation).
fn env2_worlds(
    cfg: &WorldConfig,
    objects: &[ObjectSpec],
    placements: &[u32],
    target_loss_per_mille: u16,
) -> Vec<TargetLoss<HandWorld>> {
    objects
        .iter()
        .flat_map(|o| placements.iter().map(|&p| HandWorld::new(cfg, Some(o), p)))
        .enumerate()
        .map(|(k, w)| TargetLoss::new(w, target_loss_per_mille, TARGET_LOSS_SEED + k as u64))
        .collect()
}

/// The first seed of the training pickups' target-loss patterns.
const TARGET_LOSS_SEED: u64 = 4_000_000;

/// The fitness of one individual, split as the log reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct Scored {
    /// Σ f1 + Σ over objects Σ f2 (docs/method.md §4.4), higher is better.
    pub total: f64,
    pub env1: f64,
    /// Per training object: the mean over its training placements.
    pub env2: Vec<f64>,
}

/// One rank's share of a job: [`FitnessPool::training_block`] or
/// [`FitnessPool::heldout_block`].
type Block = fn(&FitnessPool, &[Vec<f64>], &dyn Cluster) -> anyhow::Result<Vec<f64>>;

/// Evaluates individuals of one topology on a fixed thread pool.
pub struct FitnessPool {
    topology: Topology,
    cfg: WorldConfig,
    objects: Vec<ObjectSpec>,
    /// The placements every object is tried at per episode batch; the first is the one
    /// [`FitnessPool::place_objects`] moves.
    placements: Vec<u32>,
    /// Joint-target frames lost per thousand in every pickup (0: none).
    target_loss_per_mille: u16,
    encoding: Encoding,
    emg: PreparedEmg,
    workers: ParallelEvaluator,
    /// One per pool thread (indexed by rayon's thread index), plus one for a caller
    /// outside the pool.
    worlds: Vec<Mutex<Worlds>>,
}

impl FitnessPool {
    /// `threads == 0`: one per core. Environment 1 runs in `env1` (it may differ from
    /// the pickups' `cfg`, e.g. without a floor), environment 2 in `cfg`, every object at
    /// each of `placements` (at least one; an object's fitness is its mean over them), with
    /// `target_loss_per_mille` of the pickups' joint-target frames lost.
    pub fn new(
        topology: Topology,
        encoding: Encoding,
        emg: PreparedEmg,
        (cfg, env1): (&WorldConfig, &WorldConfig),
        (objects, placements, target_loss_per_mille): (&[ObjectSpec], &[u32], u16),
        threads: usize,
    ) -> anyhow::Result<FitnessPool> {
        if placements.is_empty() {
            return Err(anyhow!("a fitness pool needs at least one placement"));
        }
        let workers = ParallelEvaluator::new(threads)?;
        let worlds = (0..=workers.threads())
            .map(|_| {
                Mutex::new(Worlds::new(
                    cfg,
                    env1,
                    objects,
                    placements,
                    target_loss_per_mille,
                ))
            })
            .collect();
        Ok(FitnessPool {
            topology,
            cfg: *cfg,
            objects: objects.to_vec(),
            placements: placements.to_vec(),
            target_loss_per_mille,
            encoding,
            emg,
            workers,
            worlds,
        })
    }

    pub fn threads(&self) -> usize {
        self.workers.threads()
    }

    pub fn topology(&self) -> Topology {
        self.topology
    }

    pub fn emg(&self) -> &PreparedEmg {
        &self.emg
    }

    /// Rebuilds every worker's environment-2 worlds with the objects' first placement at
    /// `position_index` (0 = nominal, see `physics::objects`; the other placements stay):
    /// the episodes that follow, of any individual on any thread, all see that placement.
    pub fn place_objects(&self, position_index: u32) {
        let mut placements = self.placements.clone();
        placements[0] = position_index;
        for worlds in &self.worlds {
            let mut w = worlds.lock().unwrap_or_else(|poison| poison.into_inner());
            w.env2 = env2_worlds(
                &self.cfg,
                &self.objects,
                &placements,
                self.target_loss_per_mille,
            );
        }
    }

    /// [`FitnessPool::place_objects`] here and on every other rank of `cluster` (rank 0).
    pub fn place_objects_on(
        &self,
        cluster: &dyn Cluster,
        position_index: u32,
    ) -> anyhow::Result<()> {
        if cluster.size() > 1 {
            cluster::broadcast(cluster, Some(&Job::Place(position_index)))?;
        }
        self.place_objects(position_index);
        Ok(())
    }

    /// The training fitness of every individual, in population order.
    pub fn training(&self, population: &[Vec<f64>]) -> anyhow::Result<Vec<Scored>> {
        self.training_on(&Solo, population)
    }

    /// [`FitnessPool::training`] with the episodes spread over `cluster`'s ranks (rank 0;
    /// the others [`super::spread::serve`]).
    pub fn training_on(
        &self,
        cluster: &dyn Cluster,
        population: &[Vec<f64>],
    ) -> anyhow::Result<Vec<Scored>> {
        let values = self.spread(cluster, population, Job::Training, Self::training_block)?;
        let per = self.training_episodes();
        Ok(values
            .chunks(per)
            .map(|v| {
                let env2: Vec<f64> = v[1..].chunks(self.placements.len()).map(mean).collect();
                Scored {
                    total: v[0] + env2.iter().sum::<f64>(),
                    env1: v[0],
                    env2,
                }
            })
            .collect())
    }

    /// Σ over the training objects of the environment-2 fitness on the held-out dataset's
    /// sequence 2: how the final agent is chosen (docs/method.md §6.11).
    pub fn heldout(&self, population: &[Vec<f64>]) -> anyhow::Result<Vec<f64>> {
        self.heldout_on(&Solo, population)
    }

    /// [`FitnessPool::heldout`] spread over `cluster`'s ranks, as [`FitnessPool::training_on`].
    pub fn heldout_on(
        &self,
        cluster: &dyn Cluster,
        population: &[Vec<f64>],
    ) -> anyhow::Result<Vec<f64>> {
        let values = self.spread(cluster, population, Job::Heldout, Self::heldout_block)?;
        let per = self.heldout_episodes();
        Ok(values
            .chunks(per)
            .map(|v| v.iter().fold(0.0, |sum, f| sum + f) / self.placements.len() as f64)
            .collect())
    }

    /// This rank's block of the training episodes of `population`: individual-major,
    /// environment 1 first, then every environment-2 world in order.
    pub fn training_block(
        &self,
        population: &[Vec<f64>],
        cluster: &dyn Cluster,
    ) -> anyhow::Result<Vec<f64>> {
        let per = self.training_episodes();
        self.episodes(population, per, cluster, |w, x, e| {
            let controller = self.controller(x)?;
            let mut network = controller
                .network()
                .map_err(|e| anyhow!("the network: {e:?}"))?;
            let episode = if e == 0 {
                w.env1.reset_world();
                run_episode(&mut w.env1, &mut network, &self.emg.env1, Env::One, false)?
            } else {
                let world = &mut w.env2[e - 1];
                world.reset_world();
                run_episode(world, &mut network, &self.emg.env2, Env::Two, false)?
            };
            Ok(episode.fitness)
        })
    }

    /// This rank's block of the held-out episodes of `population` (individual-major).
    pub fn heldout_block(
        &self,
        population: &[Vec<f64>],
        cluster: &dyn Cluster,
    ) -> anyhow::Result<Vec<f64>> {
        let per = self.heldout_episodes();
        self.episodes(population, per, cluster, |w, x, e| {
            let controller = self.controller(x)?;
            let mut network = controller
                .network()
                .map_err(|e| anyhow!("the network: {e:?}"))?;
            let world = &mut w.env2[e];
            world.reset_world();
            Ok(run_episode(world, &mut network, &self.emg.heldout_env2, Env::Two, false)?.fitness)
        })
    }

    /// Episodes per individual in training: environment 1 and every pickup.
    fn training_episodes(&self) -> usize {
        1 + self.heldout_episodes()
    }

    /// Episodes per individual in choosing the agent: every pickup.
    fn heldout_episodes(&self) -> usize {
        self.objects.len() * self.placements.len()
    }

    /// Rank 0 sends `job(population)` to the other ranks, computes its own block and
    /// gathers theirs: every episode's value, in task order.
    fn spread(
        &self,
        cluster: &dyn Cluster,
        population: &[Vec<f64>],
        job: fn(Vec<Vec<f64>>) -> Job,
        block: Block,
    ) -> anyhow::Result<Vec<f64>> {
        if cluster.size() > 1 {
            cluster::broadcast(cluster, Some(&job(population.to_vec())))?;
        }
        let mine = block(self, population, cluster);
        Ok(cluster::gather(cluster, mine)?.concat())
    }

    /// The shipped controller of CMA-ES's point `x`.
    fn controller(&self, x: &[f64]) -> anyhow::Result<QuantizedAgent> {
        QuantizedAgent::from_weights(self.topology, &self.encoding.decode(x))
            .map_err(|e| anyhow!("quantising an individual: {e:?}"))
    }

    /// `f(worlds, individual, episode)` for this rank's block of the `population.len() ×
    /// per` tasks (task t: individual t / per, episode t % per), on the pool's threads,
    /// in task order.
    fn episodes(
        &self,
        population: &[Vec<f64>],
        per: usize,
        cluster: &dyn Cluster,
        f: impl Fn(&mut Worlds, &[f64], usize) -> anyhow::Result<f64> + Sync + Send,
    ) -> anyhow::Result<Vec<f64>> {
        let tasks: Vec<usize> =
            cluster::block(population.len() * per, cluster.rank(), cluster.size()).collect();
        let outside = self.worlds.len() - 1;
        self.workers
            .map(&tasks, |_, &t| {
                let slot = rayon::current_thread_index()
                    .unwrap_or(outside)
                    .min(outside);
                // A poisoned lock means another evaluation panicked; its worlds are reset
                // before every episode, so they are still usable.
                let mut worlds = self.worlds[slot]
                    .lock()
                    .unwrap_or_else(|poison| poison.into_inner());
                f(&mut worlds, &population[t / per], t % per)
            })
            .into_iter()
            .collect()
    }
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}
