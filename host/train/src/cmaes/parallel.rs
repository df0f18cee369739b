//! Evaluating a population on a fixed number of threads, results in population order.
//!
//! Each result depends only on its own individual, so the output is the same for any
//! thread count; nothing is reduced across threads.

use rayon::prelude::*;

use super::CmaError;

/// A rayon pool with a fixed number of threads, kept across generations.
pub struct ParallelEvaluator {
    pool: rayon::ThreadPool,
}

impl ParallelEvaluator {
    /// `threads == 0` means one per available core.
    pub fn new(threads: usize) -> Result<Self, CmaError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("cma-eval-{i}"))
            .build()
            .map_err(|e| CmaError::ThreadPool(e.to_string()))?;
        Ok(Self { pool })
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// `f(index, item)` for every item, in item order.
    pub fn map<T, R, F>(&self, items: &[T], f: F) -> Vec<R>
    where
        T: Sync,
        R: Send,
        F: Fn(usize, &T) -> R + Sync + Send,
    {
        self.pool.install(|| {
            items
                .par_iter()
                .enumerate()
                .with_max_len(1)
                .map(|(i, item)| f(i, item))
                .collect()
        })
    }

    /// The fitness of every individual, in population order.
    pub fn evaluate<F>(&self, population: &[Vec<f64>], f: F) -> Vec<f64>
    where
        F: Fn(&[f64]) -> f64 + Sync + Send,
    {
        self.map(population, |_, x| f(x))
    }
}

/// One-shot [`ParallelEvaluator::evaluate`] on a new pool of `threads` threads.
pub fn evaluate_parallel<F>(
    population: &[Vec<f64>],
    threads: usize,
    f: F,
) -> Result<Vec<f64>, CmaError>
where
    F: Fn(&[f64]) -> f64 + Sync + Send,
{
    Ok(ParallelEvaluator::new(threads)?.evaluate(population, f))
}
