//! `hillbatch curves`: print one of a model's normalised curves as CSV.

use anyhow::{bail, Context, Result};
use hillbatch::integrate::PlanT;
use hillbatch::model::Curves;
use hillbatch::plan::Plan;
use hillbatch::{ModelId, Path, Population, Protocol};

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
    #[arg(long, default_value_t = 101)]
    points: usize,
    /// Set a model parameter, e.g. `--set F0=1500` (SI units; repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    let model: ModelId = a.model.parse()?;
    if a.points == 0 {
        bail!("--points must be at least 1");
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
    let xs: Vec<f64> = (0..a.points)
        .map(|k| {
            if a.points == 1 {
                a.from
            } else {
                a.from + (a.to - a.from) * k as f64 / (a.points - 1) as f64
            }
        })
        .collect();
    // evaluate everything first so that an unknown curve prints nothing
    let ys = xs
        .iter()
        .map(|&x| model.curve(&a.curve, x, &p, &cv))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = String::with_capacity(32 * xs.len());
    out.push_str("x,y\n");
    for (x, y) in xs.iter().zip(&ys) {
        out.push_str(&format!(
            "{},{}\n",
            hillbatch::output::fmt_f64(*x),
            hillbatch::output::fmt_f64(*y)
        ));
    }
    out!("{out}");
    // say so when part of the range lies outside the curve's domain
    let undefined = ys.iter().filter(|y| !y.is_finite()).count();
    if undefined > 0 {
        eprintln!(
            "note: {undefined} of {} points lie outside the domain of `{}` and are written as NaN",
            ys.len(),
            a.curve
        );
    }
    Ok(())
}
