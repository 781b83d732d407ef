//! The model zoo. Each model is a Rust module here and a WGSL twin in `shaders/`.

pub mod linear_hill;
pub mod lsdyna_mat15;
pub mod martins1998;
