//! myogrip host: the trainer library and the pieces of the `myogrip` command line.
pub mod cli;
pub mod cmaes;
pub mod evaluate;
pub mod reproduce;
pub mod train;
pub mod vectors;
