//! Table drives at the integrator's order (issue 30): self-convergence of
//! table-driven runs against the same protocol given analytically, and the
//! arm26 replay against OpenSim, on cpu-f64.
//!
//! Protocol (the issue's): one muscle at the model's defaults, 1 s, the MTU
//! length `0.30 + 0.01 sin(2π·2t)` m and the excitation
//! `0.5 + 0.45 sin(2π·3t)`, the excitation always a 1 ms table (linear).
//! The length is given as `kind = "sine"`, or as a 1 ms table with
//! `interpolation = "linear"` or `"cubic"`. Each row is the largest force
//! difference over the 1 ms records, in F_max, against the same protocol at
//! 512 substeps; the last column is the cubic table against the analytic
//! sine at 512 substeps (the interpolation error itself).
//!
//! The arm26 part runs `examples/arm26_trial.toml` (lengths from the `.sto`,
//! cubic by default; excitations linear) at 2, 8 (default), 32 and 512
//! substeps and prints the largest force difference over F_max against
//! OpenSim's forces (`tests/data/arm26_trial_forces.sto`) and against the
//! 512-substep run, and the same with the lengths read linearly.
//!
//! Usage: `cargo run --profile test --example table_drive [-- model ...]`
//! (default thelen2003 degroote2016 millard2012).

use anyhow::{Context, Result};
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::curves::Interpolation;
use hillbatch::{ModelId, Path, Population, Protocol, Record};

const SUBSTEPS: [u32; 4] = [2, 8, 32, 128];
const REF: u32 = 512;

fn samples(f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
    let v = t.iter().map(|&t| f(t)).collect();
    (t, v)
}

fn table(f: impl Fn(f64) -> f64, interpolation: Interpolation) -> Path {
    let (t, values) = samples(f);
    Path::Table {
        t,
        values,
        interpolation,
    }
}

fn forces(pop: &Population, proto: &Protocol, sub: u32) -> Result<Vec<f64>> {
    let mut p = proto.clone();
    p.substeps = Some(sub);
    p.record = Record {
        channels: vec!["force".into()],
        every: 1,
    };
    let r = CpuBackend::<f64>::new().run(pop, &p)?;
    let t = r.trajectories.as_ref().context("trajectories")?;
    let n = pop.len();
    let mut out = Vec::with_capacity(n * t.times.len());
    for i in 0..n {
        for k in 0..t.times.len() {
            out.push(t.get(0, k, i));
        }
    }
    Ok(out)
}

fn max_diff(a: &[f64], b: &[f64], scale: f64) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / scale)
        .fold(
            0.0,
            |m, d| if d.is_nan() { f64::INFINITY } else { m.max(d) },
        )
}

fn convergence(model: ModelId) -> Result<()> {
    let pop = Population::builder(model, 1).build()?;
    let fmax = pop.param(model.info().force_param).unwrap()[0];
    let w = 2.0 * std::f64::consts::PI;
    let len = |t: f64| 0.30 + 0.01 * (w * 2.0 * t).sin();
    let exc = table(|t| 0.5 + 0.45 * (w * 3.0 * t).sin(), Interpolation::Linear);
    let sine = Path::Sine {
        offset: 0.30,
        amplitude: 0.01,
        frequency: 2.0,
        phase: 0.0,
    };
    let cases = [
        ("length as `sine`", sine),
        (
            "length as `table`, linear",
            table(len, Interpolation::Linear),
        ),
        ("length as `table`, cubic", table(len, Interpolation::Cubic)),
    ];
    println!(
        "\n{}: max |F - F(512 substeps)| / F_max, cpu-f64",
        model.info().id
    );
    println!(
        "| length | {} | cubic vs sine at 512 |",
        SUBSTEPS.map(|s| format!("{s}")).join(" | ")
    );
    println!("|---|{}---|", "---|".repeat(SUBSTEPS.len()));
    let mut sine_ref = vec![];
    for (k, (name, path)) in cases.iter().enumerate() {
        let proto = Protocol::new(1.0, 1e-3, path.clone(), exc.clone());
        let r = forces(&pop, &proto, REF)?;
        let mut row = format!("| {name} |");
        for sub in SUBSTEPS {
            let f = forces(&pop, &proto, sub)?;
            row += &format!(" {:.1e} |", max_diff(&f, &r, fmax));
        }
        if k == 0 {
            sine_ref = r;
            row += " |";
        } else if k == 2 {
            row += &format!(" {:.1e} |", max_diff(&r, &sine_ref, fmax));
        } else {
            row += " |";
        }
        println!("{row}");
    }
    Ok(())
}

/// OpenSim's tendon forces of arm26, one vector per muscle (columns in the
/// file's order), with the muscles' names.
fn opensim_forces() -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/arm26_trial_forces.sto"
    );
    let text = std::fs::read_to_string(p)?;
    let mut lines = text
        .lines()
        .skip_while(|l| !l.starts_with("endheader"))
        .skip(1);
    let labels: Vec<&str> = lines.next().context("labels")?.split('\t').collect();
    let cols: Vec<(usize, String)> = labels
        .iter()
        .enumerate()
        .filter_map(|(c, l)| {
            l.strip_suffix("|tendon_force")
                .map(|m| (c, m.trim_start_matches("/forceset/").to_string()))
        })
        .collect();
    let mut f = vec![vec![]; cols.len()];
    for l in lines {
        let v: Vec<f64> = l.split('\t').map(|x| x.parse().unwrap()).collect();
        for (j, (c, _)) in cols.iter().enumerate() {
            f[j].push(v[*c]);
        }
    }
    Ok((cols.into_iter().map(|(_, n)| n).collect(), f))
}

fn arm26() -> Result<()> {
    let (names, want) = opensim_forces()?;
    println!("\narm26 trial replay (examples/arm26_trial.toml), cpu-f64: max |F - F_ref| / F_max");
    // (the excitations are linear unless the row says otherwise)
    println!("| lengths | substeps | vs OpenSim | vs OpenSim, BRA's wrap event [0.130, 0.160] s left out | vs 512 substeps |");
    println!("|---|---|---|---|---|");
    for (interp, drive) in [
        (Interpolation::Cubic, None),
        (Interpolation::Linear, None),
        (Interpolation::Cubic, Some(Interpolation::Cubic)),
        (Interpolation::Pchip, None),
    ] {
        let mut s = hillbatch::spec::from_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/arm26_trial.toml"
        ))?;
        if let hillbatch::paths::PathSet::PerMuscle(ps) = &mut s.protocol.length {
            for p in ps.iter_mut() {
                if let Path::Table { interpolation, .. } = p {
                    *interpolation = interp;
                }
            }
        }
        if let (Some(d), hillbatch::paths::PathSet::PerMuscle(ps)) = (drive, &mut s.protocol.drive)
        {
            for p in ps.iter_mut() {
                if let Path::Table { interpolation, .. } = p {
                    *interpolation = d;
                }
            }
        }
        let pop = &s.population;
        let pnames = pop.names().context("names")?.to_vec();
        let fmax = pop.param("F_max").unwrap().to_vec();
        let n = pop.len();
        let run = |sub: u32| forces(pop, &s.protocol, sub);
        let r = run(REF)?;
        let n_rec = r.len() / n;
        for sub in [2, 8, 32, REF] {
            let f = if sub == REF { r.clone() } else { run(sub)? };
            let (mut e_os, mut e_ref) = (0.0f64, 0.0f64);
            let mut at = (0usize, 0usize);
            for i in 0..n {
                let j = names
                    .iter()
                    .position(|m| *m == pnames[i])
                    .context("muscle")?;
                let fi = &f[i * n_rec..(i + 1) * n_rec];
                let ri = &r[i * n_rec..(i + 1) * n_rec];
                for k in 0..n_rec {
                    let d = (fi[k] - want[j][k]).abs() / fmax[i];
                    if d > e_os {
                        e_os = d;
                        at = (i, k);
                    }
                }
                e_ref = e_ref.max(max_diff(fi, ri, fmax[i]));
            }
            // the same without BRA's wrap-contact event (its length's rate
            // jumps inside the sample interval [0.132, 0.133] s)
            let mut e_quiet = 0.0f64;
            for i in 0..n {
                let j = names
                    .iter()
                    .position(|m| *m == pnames[i])
                    .context("muscle")?;
                for k in 0..n_rec {
                    let t = k as f64 * 1e-3;
                    if pnames[i] == "BRA" && (0.130..=0.160).contains(&t) {
                        continue;
                    }
                    e_quiet = e_quiet.max((f[i * n_rec + k] - want[j][k]).abs() / fmax[i]);
                }
            }
            if sub == 8 {
                println!(
                    "(largest difference from OpenSim: {} at t = {} s)",
                    pnames[at.0],
                    at.1 as f64 * 1e-3
                );
            }
            let label = match drive {
                None => interp.name().to_string(),
                Some(d) => format!("{} (excitations {} too)", interp.name(), d.name()),
            };
            println!("| {label} | {sub} | {e_os:.2e} | {e_quiet:.2e} | {e_ref:.1e} |");
        }
    }
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let models: Vec<String> = if args.is_empty() {
        vec![
            "thelen2003".into(),
            "degroote2016".into(),
            "millard2012".into(),
        ]
    } else {
        args
    };
    for m in &models {
        let model: ModelId = m.parse().map_err(|e| anyhow::anyhow!("{e}"))?;
        convergence(model)?;
    }
    arm26()?;
    Ok(())
}
