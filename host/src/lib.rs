//! myogrip host: the trainer library and the pieces of the `myogrip` command line.
pub mod cli;
pub mod cmaes;
pub mod emg_data;
pub mod episode;
pub mod evaluate;
pub mod models;
pub mod reproduce;
pub mod sim;
pub mod tasks;
pub mod train;
pub mod vectors;
