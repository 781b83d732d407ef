//! hillbatch's integration tests: one binary, a module per topic.
mod bad_input;
mod cli;
mod closed_form;
mod common;
mod degroote2016;
mod gpu;
mod haeufle2014;
mod loads;
mod mujoco;
mod osim;
mod parity;
mod properties;
mod shaders;
mod thelen2003;
mod w_mujoco;
