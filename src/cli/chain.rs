//! The chain (`gunther2012-chain`) on the command line: opening its backend
//! (`plot`), and its description (`models`); `run` runs it on the shared path.

use super::BackendArg;
use anyhow::{Context, Result};
use hillbatch::backend::Opened;
use hillbatch::chain::{self, spec::ChainSpec, ChainResults};
use hillbatch::BackendKind;
use std::path::Path;

/// Opens the command's backend for a chain run (one GPU context at most):
/// the chain path, what was opened, and why (for the terminal).
pub fn open(b: BackendArg) -> Result<(BackendKind, Opened, String)> {
    let o = hillbatch::backend::open(b.into())?;
    let cb = o.kind;
    let why = format!("{} ({})", chain::describe(cb), o.why);
    Ok((cb, o, why))
}

/// Runs a parsed chain spec on the opened backend.
pub fn run_spec(s: &ChainSpec, o: &Opened, label: &Path) -> Result<ChainResults> {
    chain::run_opened(&s.population, &s.protocol, o)
        .with_context(|| format!("running {}", label.display()))
}

/// `hillbatch models gunther2012-chain`.
pub fn describe() -> String {
    let mut o = format!(
        "{}: Günther et al. 2012 Hill-type CE chain with distributed mass (own engine)\n\
         source: seed 003_445530c3b5c0eda2.txt sections 2-3, appendix A; docs/models/gunther2012_chain.md\n\
         state: 2 I_M (CE length deviations, mass velocities); drive: none (q constant, force step at t = 0)\n\
         integrator: cpu-f64 adaptive ROS2 (rtol/atol), cpu-f32 and gpu fixed-step ROS2 (substeps per dt)\n\
         parameters:\n",
        chain::CHAIN_ID
    );
    for p in &chain::PARAMS {
        o.push_str(&format!(
            "  {:<10} [{:<3}] default {:<8} range [{}, {}]{}  {}\n",
            p.name,
            p.unit,
            p.default,
            p.min,
            p.max,
            if p.nonzero { " nonzero" } else { "" },
            p.doc
        ));
    }
    o.push_str("channels:\n");
    for c in chain::CHANNELS.iter().chain(&chain::CE_CHANNELS) {
        o.push_str(&format!("  {:<8} [{}]  {}\n", c.name, c.unit, c.doc));
    }
    o.push_str("presets:\n");
    for p in &chain::PRESETS {
        o.push_str(&format!("  {:<6} {}\n", p.name, p.doc));
    }
    o
}
