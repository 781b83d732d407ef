//! `hillbatch demo`: a population of gastrocnemius-like Martins muscles, one
//! isometric twitch each, with population statistics.

use super::{mean_sd, open_backend, percentile, run_with_bar, BackendArg};
use anyhow::{bail, Context, Result};
use hillbatch::Status;

/// Peak isometric force [N]: about the medial gastrocnemius' F_max in
/// Arnold et al. (2010), 1558 N, rounded (illustrative).
const F0: f64 = 1600.0;
/// Rest length [m]: about the medial gastrocnemius' optimal fibre length in
/// Arnold et al. (2010), 5.1 cm (illustrative).
const L0: f64 = 0.05;

/// Arguments of `hillbatch demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of muscles.
    #[arg(long, default_value_t = 100_000)]
    muscles: usize,
    /// Backend to run on.
    #[arg(long, value_enum, default_value = "auto")]
    backend: BackendArg,
    /// Seed of the ±20 % parameter spread.
    #[arg(long, default_value_t = 42)]
    seed: u64,
}

/// The demo as a spec file.
fn spec_text(n: usize, seed: u64) -> String {
    format!(
        r#"model = "martins1998"
muscles = {n}
seed = {seed}
[params]
F0 = {F0:?}
L0 = {L0:?}
[spread]
fraction = 0.2
[protocol]
duration = 0.5
dt = 0.001
[protocol.length]
kind = "constant"
value = 1.0
relative = true
[protocol.excitation]
kind = "pulse"
low = 0.0
high = 1.0
t_on = 0.1
t_off = 0.15
"#
    )
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    if a.muscles == 0 {
        bail!("--muscles must be at least 1");
    }
    let spec = hillbatch::spec::from_toml_str(&spec_text(a.muscles, a.seed))
        .context("building the demo population")?;
    outln!("hillbatch demo: {} gastrocnemius-like muscles (Martins et al. 1998 three-element Hill model)", a.muscles);
    outln!(
        "  F0 = {F0} N (about a human medial gastrocnemius' peak isometric force), L0 = {L0} m (about its optimal fibre length);"
    );
    outln!("  illustrative values, not a fit to any subject; every parameter x uniform(0.8, 1.2), seed {}", a.seed);
    outln!("  isometric at each muscle's L0; excitation 0 -> 1 on [0.1 s, 0.15 s) -> 0; 0.5 s at 1 ms, RK4");
    let (mut b, why) = open_backend(a.backend)?;
    outln!("backend: {} ({why})", b.name());
    outln!("device: {}", b.device());
    let r =
        run_with_bar(b.as_mut(), &spec.population, &spec.protocol).context("running the demo")?;

    let ok: Vec<usize> = (0..r.n).filter(|&i| r.status[i] == Status::Ok).collect();
    let pick = |xs: &[f64]| -> Vec<f64> {
        ok.iter()
            .map(|&i| xs[i])
            .filter(|x| x.is_finite())
            .collect()
    };
    outln!();
    outln!(
        "{:<18} {:>12} {:>12} {:>12} {:>12} {:>12}",
        format!("over {} ok", ok.len()),
        "mean",
        "sd",
        "5 %",
        "50 %",
        "95 %"
    );
    let s = &r.summary;
    for (name, xs) in [
        ("peak force [N]", &s.peak_force),
        ("time of peak [s]", &s.time_of_peak),
        ("impulse [N s]", &s.impulse),
    ] {
        let mut v = pick(xs);
        let (m, sd) = mean_sd(&v);
        v.sort_by(|x, y| x.total_cmp(y));
        outln!(
            "{name:<18} {m:>12.4} {sd:>12.4} {:>12.4} {:>12.4} {:>12.4}",
            percentile(&v, 5.0),
            percentile(&v, 50.0),
            percentile(&v, 95.0)
        );
    }
    outln!();
    outln!(
        "flagged (diverged or invalid): {} of {}",
        r.n_flagged(),
        r.n
    );
    outln!(
        "wall time: {:.3} s ({} steps), {:.3e} muscle-steps/s",
        r.seconds,
        r.steps,
        r.muscle_steps_per_s()
    );
    Ok(())
}
