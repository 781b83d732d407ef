//! `hillbatch shader MODEL`: print the model's WGSL generated from its Rust
//! (`hillbatch::trace`, issue 25).

use anyhow::{bail, Result};
use hillbatch::model::ModelId;

/// Arguments of `hillbatch shader`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A model id (see `hillbatch models`).
    model: String,
    /// Print the whole module (prelude, paths, integrators, driver) around it.
    #[arg(long)]
    module: bool,
    /// Print the module the GPU backend compiles for the model here: the
    /// hand-written one, or the generated one under HILLBATCH_WGSL=generated.
    #[arg(long, conflicts_with = "module")]
    active: bool,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    let m: ModelId = a.model.parse()?;
    if a.active {
        out!("{}", hillbatch::shader::module_source(m));
        return Ok(());
    }
    let text = if a.module {
        hillbatch::shader::generated_module_source(m)
    } else {
        hillbatch::trace::generated_wgsl(m)
    };
    let Some(text) = text else {
        let ids: Vec<&str> = hillbatch::trace::GENERATED.iter().map(|g| g.id()).collect();
        bail!(
            "model `{m}` is not generated from its Rust yet (its WGSL is hand-written, {}); \
             generated: {}",
            m.shader_file(),
            ids.join(", ")
        );
    };
    out!("{text}");
    Ok(())
}
