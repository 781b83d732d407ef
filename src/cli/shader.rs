//! `hillbatch shader MODEL`: print the model's WGSL generated from its Rust
//! (`hillbatch::trace`, issue 25).

use anyhow::{bail, Result};
use hillbatch::model::ModelId;

/// Arguments of `hillbatch shader`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A model id (see `hillbatch models`).
    model: String,
    /// Print the whole module the GPU backend compiles (prelude, paths,
    /// integrators, driver) around it.
    #[arg(long)]
    module: bool,
    /// Print the session's gradient functions (forward-mode tangents of the
    /// same traces), for the parameters `--vary` names (with `--module`: the
    /// whole gradient module the GPU session compiles).
    #[arg(long)]
    gradient: bool,
    /// The varied parameters of `--gradient`, comma-separated (default: the
    /// model's force and length parameters).
    #[arg(long, requires = "gradient", value_delimiter = ',')]
    vary: Vec<String>,
    /// With `--gradient`: the module for a protocol with a mechanical load
    /// (the length and velocity inputs carry tangents).
    #[arg(long, requires = "gradient")]
    load: bool,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    let m: ModelId = a.model.parse()?;
    if a.gradient {
        let info = m.info();
        let names: Vec<String> = if a.vary.is_empty() {
            vec![info.force_param.to_string(), info.length_param.to_string()]
        } else {
            a.vary.clone()
        };
        let mut vary = vec![];
        for n in &names {
            let Some(k) = info.param_index(n) else {
                let all: Vec<&str> = info.params.iter().map(|p| p.name).collect();
                bail!(
                    "--vary: `{m}` has no parameter `{n}` (it has: {})",
                    all.join(", ")
                );
            };
            vary.push(k);
        }
        if vary.len() > hillbatch::session::GPU_MAX_GRAD {
            bail!(
                "--vary: {} parameters; the GPU carries at most {}",
                vary.len(),
                hillbatch::session::GPU_MAX_GRAD
            );
        }
        let text = if a.module {
            hillbatch::session::grad_source(m, &vary, a.load)
        } else {
            hillbatch::trace::gradient::gradient_wgsl(m, &vary, a.load)
        };
        out!("{text}");
        return Ok(());
    }
    // the module the GPU backend compiles, or the model's own part of it
    let text = if a.module {
        hillbatch::shader::module_source(m)
    } else {
        hillbatch::trace::generated_wgsl(m)
    };
    out!("{text}");
    Ok(())
}
