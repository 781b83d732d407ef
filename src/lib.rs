//! # hillbatch
//!
//! Evaluate thousands to millions of independent Hill-type muscle models at
//! once: WGSL compute shaders through wgpu on the GPU (f32), with a plain-Rust
//! CPU reference path (f64, and f32 multi-threaded) that the GPU results are
//! checked against.
//!
//! Units are SI everywhere (m, s, N, kg); velocities are positive when the
//! muscle lengthens; forces are positive in tension; excitation and
//! activation lie in [0, 1].
//!
//! ```
//! use hillbatch::{backend::{cpu::CpuBackend, Backend}, ModelId, Path, Population, Protocol};
//! // 4 Martins muscles held at their rest length, a 0.2 s full excitation pulse
//! let pop = Population::builder(ModelId::Martins1998, 4).build().unwrap();
//! let proto = Protocol::new(0.5, 1e-3, Path::Constant { value: 0.1 },
//!     Path::Pulse { low: 0.0, high: 1.0, t_on: 0.1, t_off: 0.3 });
//! let res = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
//! assert!(res.summary.peak_force[0] > 500.0); // N, most of F0 = 1000 N
//! ```
#![warn(missing_docs)]

pub mod atomic;
pub mod backend;
pub mod chain;
pub mod curves;
pub mod error;
pub mod hill;
pub mod integrate;
pub mod limits;
pub mod mjcf;
pub mod model;
pub mod models;
pub mod montecarlo;
pub mod osim;
pub mod output;
pub mod paths;
pub mod plan;
pub mod plot;
pub mod population;
pub mod protocol;
pub mod real;
pub mod results;
pub mod session;
pub mod shader;
pub mod spec;
pub mod sto;
pub mod workload;

pub use backend::{Backend, BackendKind};
pub use error::{Error, Result};
pub use model::{LoadCurve, ModelId};
pub use paths::{Path, PathSet};
pub use population::{Population, Values};
pub use protocol::{Integrator, Protocol, Record};
pub use results::{Results, Status};
