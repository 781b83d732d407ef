//! The model zoo. Each model is a Rust module here and a WGSL twin in `shaders/`.

pub mod degroote2016;
pub mod haeufle2014;
pub mod lifemod_common;
pub mod lifemod_hill;
pub mod lifemod_pid;
pub mod lifemod_simple;
pub mod linear_hill;
pub mod lsdyna_mat15;
pub mod martins1998;
pub mod millard2012;
pub mod mujoco;
pub mod thelen2003;
