//! The bench tools: the paper's pickup with a scripted hand instead of a network
//! ([`pickup`], timed by `myogrip bench sim` and checked by the golden physics hash) and the
//! same hand written as MuJoCo MJCF ([`mjcf`], for `myogrip export-mjcf` and
//! `bench/mujoco_ratio.sh`, which replays the scripted pickup in MuJoCo).
pub mod mjcf;
pub mod pickup;
