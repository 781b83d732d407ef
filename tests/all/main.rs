//! hillbatch's integration tests: one binary, a module per topic.
mod bad_input;
mod cli;
mod closed_form;
mod common;
mod gpu;
mod parity;
mod properties;
mod shaders;
