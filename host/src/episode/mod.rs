//! Episodes of the paper's tasks (docs/method.md §4.3, §4.4): the interface between the tasks and
//! the simulated hand. The physics lives in `crate::sim`; the tasks, fitness and EMG
//! sequences in `crate::tasks` and `crate::emg_data`.
pub mod world;
