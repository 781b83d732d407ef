//! `hillbatch curves`: print one of a model's normalised curves as CSV.

use anyhow::{bail, Context, Result};
use hillbatch::integrate::PlanT;
use hillbatch::model::Curves;
use hillbatch::plan::Plan;
use hillbatch::{ModelId, Path, Population, Protocol};

/// Most points `--points` may ask for (about 0.4 GB of CSV).
pub const MAX_POINTS: usize = 10_000_000;

/// Arguments of `hillbatch curves`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model id (see `hillbatch models`).
    #[arg(long)]
    model: String,
    /// Curve name (see `hillbatch models ID`).
    #[arg(long)]
    curve: String,
    /// First x.
    #[arg(long, allow_negative_numbers = true)]
    from: f64,
    /// Last x.
    #[arg(long, allow_negative_numbers = true)]
    to: f64,
    /// Number of points, evenly spaced from --from to --to.
    #[arg(long, default_value_t = 101, allow_negative_numbers = true)]
    points: usize,
    /// Set a model parameter, e.g. `--set F0=1500` (SI units; repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    let model: ModelId = a.model.parse()?;
    if a.points == 0 || a.points > MAX_POINTS {
        bail!(
            "--points must be between 1 and {MAX_POINTS} (a curve sampled finer than 1e-8 of its range \
             shows nothing new; the output is written as it is computed), got {}",
            a.points
        );
    }
    if !a.from.is_finite() || !a.to.is_finite() {
        bail!("--from and --to must be finite numbers");
    }
    let mut b = Population::builder(model, 1);
    for kv in &a.set {
        let (k, v) = kv
            .split_once('=')
            .with_context(|| format!("--set `{kv}`: write KEY=VALUE, e.g. --set F0=1500"))?;
        let v: f64 = v
            .trim()
            .parse()
            .with_context(|| format!("--set `{kv}`: `{}` is not a number", v.trim()))?;
        b = b.set(k.trim(), v);
    }
    let pop = b.build().context("invalid --set")?;
    // a trivial protocol packs the population's load curves into slots and tables
    let lref = pop.reference_lengths()[0];
    let proto = Protocol::new(
        1e-3,
        1e-3,
        Path::Constant { value: lref },
        Path::Constant { value: 0.0 },
    );
    let plan = Plan::new(&pop, &proto)?;
    let pt = PlanT::<f64>::new(&plan);
    let cv = Curves {
        slots: pt.slots,
        tables: &pt.tables,
    };
    let p = pop.muscle_params(0);
    let x_at = |k: usize| {
        if a.points == 1 {
            a.from
        } else {
            a.from + (a.to - a.from) * k as f64 / (a.points - 1) as f64
        }
    };
    // an unknown curve prints nothing: the first point is tried first
    model.curve(&a.curve, x_at(0), &p, &cv)?;
    // streamed in blocks: memory stays at one block whatever --points
    const BLOCK: usize = 1 << 16;
    let mut undefined = 0usize;
    let mut out = String::with_capacity(32 * BLOCK.min(a.points) + 8);
    out.push_str("x,y\n");
    let mut k = 0;
    while k < a.points {
        let end = (k + BLOCK).min(a.points);
        for j in k..end {
            let x = x_at(j);
            let y = model.curve(&a.curve, x, &p, &cv)?;
            undefined += usize::from(!y.is_finite());
            out.push_str(&hillbatch::output::fmt_f64(x));
            out.push(',');
            out.push_str(&hillbatch::output::fmt_f64(y));
            out.push('\n');
        }
        out!("{out}");
        out.clear();
        k = end;
    }
    // say so when part of the range lies outside the curve's domain
    if undefined > 0 {
        eprintln!(
            "note: {undefined} of {} points lie outside the domain of `{}` and are written as NaN",
            a.points, a.curve
        );
    }
    Ok(())
}
