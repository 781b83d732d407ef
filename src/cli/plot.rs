//! `hillbatch plot SPEC.toml --channel NAME[,NAME] --out FIG.png`: runs a
//! spec (the chain or any model) and draws the chosen channels against time
//! for its muscles (one line per muscle, the first `--max-lines`). With
//! several channels, one PNG per channel: `FIG-<channel>.png`.

use super::{open_backend, run_with_bar, BackendArg};
use anyhow::{bail, Context, Result};
use hillbatch::plot::{lines_png_ylim, Line};
use std::path::{Path, PathBuf};

/// Arguments of `hillbatch plot`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file (TOML), of any model.
    spec: PathBuf,
    /// Channels to plot, comma-separated (see `hillbatch models ID`).
    #[arg(long, value_delimiter = ',', required = true)]
    channel: Vec<String>,
    /// The PNG to write (several channels: FIG-<channel>.png).
    #[arg(long, value_name = "FIG.png")]
    out: PathBuf,
    /// Backend to run on.
    #[arg(long, value_enum, default_value = "auto")]
    backend: BackendArg,
    /// Plot at most this many muscles (the first ones).
    #[arg(long, default_value_t = 12)]
    max_lines: usize,
    /// Clip the y axis to LO,HI (values outside are not drawn).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    ylim: Option<Vec<f64>>,
    /// Image size WIDTH,HEIGHT in pixels.
    #[arg(long, value_delimiter = ',', default_values_t = [900u32, 600u32])]
    size: Vec<u32>,
}

fn out_path(out: &Path, ch: &str, several: bool) -> PathBuf {
    if !several {
        return out.to_path_buf();
    }
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("plot");
    out.with_file_name(format!("{stem}-{ch}.png"))
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    if !a
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        bail!("--out {}: the file name must end in .png", a.out.display());
    }
    // a missing directory is made, an unwritable one fails before the run
    hillbatch::atomic::refuse_input("--out", &a.out, &[&a.spec])?;
    hillbatch::atomic::check_writable_file("--out", &a.out)?;
    super::interrupt_removes_partial_files();
    if a.ylim
        .as_ref()
        .is_some_and(|l| l.len() != 2 || !(l[0] < l[1]))
    {
        bail!("--ylim takes LO,HI with LO < HI");
    }
    if a.size.len() != 2 || a.size.iter().any(|&p| !(16..=8192).contains(&p)) {
        bail!("--size takes WIDTH,HEIGHT in pixels (16..8192)");
    }
    let spec = hillbatch::spec::load(&a.spec)
        .with_context(|| format!("reading spec {}", a.spec.display()))?;
    // (label, times, per channel: per muscle values), with units
    let (title, labels, times, series, units): (
        String,
        Vec<String>,
        Vec<f64>,
        Vec<Vec<Vec<f64>>>,
        Vec<String>,
    ) = match spec {
        hillbatch::spec::AnySpec::Chain(mut s) => {
            s.protocol.channels = a.channel.clone();
            let (_, o, why) = super::chain::open(a.backend)?;
            eprintln!("backend: {why}");
            let r = super::chain::run_spec(&s, &o, &a.spec)?;
            let n = r.n.min(a.max_lines);
            let labels = (0..n)
                .map(|i| format!("I_M = {}", s.population.n_ce(i)))
                .collect();
            let mut series = vec![];
            let mut units = vec![];
            for c in &a.channel {
                let unit = hillbatch::chain::CHANNELS
                    .iter()
                    .chain(&hillbatch::chain::CE_CHANNELS)
                    .find(|x| c.starts_with(x.name))
                    .map(|x| x.unit)
                    .unwrap_or("");
                units.push(unit.to_string());
                series.push(
                    (0..n)
                        .map(|i| r.channel(c, i).with_context(|| format!("no channel `{c}`")))
                        .collect::<Result<Vec<_>>>()?,
                );
            }
            (
                format!(
                    "{} ({}, {})",
                    hillbatch::chain::CHAIN_ID,
                    a.spec.display(),
                    r.backend
                ),
                labels,
                r.times().to_vec(),
                series,
                units,
            )
        }
        hillbatch::spec::AnySpec::Muscle(mut s) => {
            s.protocol.record.channels = a.channel.clone();
            if s.protocol.record.every == 0 {
                s.protocol.record.every = 1;
            }
            let model = s.population.model();
            let info = model.info();
            let mut units = vec![];
            for c in &a.channel {
                let k = info.channel_index(c)?;
                units.push(info.channel(k).unit.to_string());
            }
            let (mut b, why) = open_backend(a.backend)?;
            eprintln!("backend: {} ({why})", b.name());
            let r = run_with_bar(b.as_mut(), &s.population, &s.protocol)?;
            let tr = r
                .trajectories
                .as_ref()
                .context("the run recorded no trajectories")?;
            let n = r.n.min(a.max_lines);
            let labels = (0..n).map(|i| r.name(i)).collect();
            let series = (0..a.channel.len())
                .map(|c| {
                    (0..n)
                        .map(|i| (0..tr.times.len()).map(|k| tr.get(c, k, i)).collect())
                        .collect()
                })
                .collect();
            (
                format!("{model} ({}, {})", a.spec.display(), r.backend),
                labels,
                tr.times.clone(),
                series,
                units,
            )
        }
    };
    let several = a.channel.len() > 1;
    let t_max = times.last().copied().unwrap_or(0.0);
    let (scale, t_unit) = if t_max < 0.1 { (1e3, "ms") } else { (1.0, "s") };
    let x: Vec<f64> = times.iter().map(|t| t * scale).collect();
    for (c, name) in a.channel.iter().enumerate() {
        let lines: Vec<Line> = labels
            .iter()
            .zip(&series[c])
            .map(|(l, y)| Line {
                label: l.clone(),
                x: x.clone(),
                y: y.iter()
                    .map(|&v| match &a.ylim {
                        Some(lim) if v < lim[0] || v > lim[1] => f64::NAN,
                        _ => v,
                    })
                    .collect(),
            })
            .collect();
        let path = out_path(&a.out, name, several);
        lines_png_ylim(
            &path,
            &format!("{name}: {title}"),
            &format!("t [{t_unit}]"),
            &format!("{name} [{}]", units[c]),
            &lines,
            (a.size[0], a.size[1]),
            a.ylim.as_ref().map(|l| (l[0], l[1])),
        )
        .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
