//! Finished statistics of a study and their files.
//!
//! `montecarlo.npz` arrays (float64 unless noted; `Q` quantile levels,
//! `R` records, `P` sampled parameters, `S` = 4 summaries in the order
//! `peak_force, time_of_peak, impulse, final_force`):
//!
//! | array | shape | meaning |
//! |---|---|---|
//! | `quantile_levels` | `(Q,)` | the levels, e.g. 0.05, 0.5, 0.95 |
//! | `time` | `(R,)` | record times \[s\] |
//! | `<channel>_mean`, `<channel>_sd` | `(R,)` | across the valid muscles |
//! | `<channel>_min`, `<channel>_max` | `(R,)` | exact extremes |
//! | `<channel>_quantiles` | `(Q, R)` | histogram quantiles |
//! | `<channel>_count` | `(R,)` int64 | valid muscles |
//! | `summary_mean`, `summary_sd`, `summary_min`, `summary_max` | `(S,)` | |
//! | `summary_quantiles` | `(S, Q)` | |
//! | `param_nominal`, `param_mean`, `param_sd` | `(P,)` | sampled parameters (order of `sensitivity.csv`) |
//! | `src`, `spearman` | `(S, P)` | sensitivities |
//! | `counts` | `(5,)` int64 | N done, ok, invalid, diverged, redraws |
//! | `subsample_index` | `(K,)` int64 | the muscles kept for the Spearman ranks (all of them when `subsample` ≥ N) |
//! | `subsample` | `(K, P + S)` | their sampled parameters, then their summaries |
//!
//! A Sobol' study (`[montecarlo.sobol]`, see [`super::saltelli`]) adds, with
//! `X` each of `S1`, `S1_conf`, `ST`, `ST_conf` (the `_conf` arrays are the
//! half-widths of the intervals; NaN where an output does not vary):
//!
//! | array | shape | meaning |
//! |---|---|---|
//! | `sobol_X` | `(S, P)` | indices of each summary |
//! | `<channel>_sobol_X` | `(R, P)` | time-resolved indices of each recorded channel |
//! | `sobol_S2`, `sobol_S2_conf` | `(S, P, P)` | second-order indices (option; `[s, i, j]` for `i < j`, NaN elsewhere) |
//! | `sobol_groups` | `(3,)` int64 | base samples N, run, and used (whole valid groups) |

use super::sensitivity;
use super::{Accum, SUMMARIES, SUMMARY_UNITS};
use crate::error::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

// the finished statistics' types, under their old paths (`report::Report`)
pub use super::finished::{Report, Series};

fn series(
    name: &str,
    ms: &[crate::stats::Moments],
    hs: &[crate::stats::Hist],
    levels: &[f64],
) -> Series {
    let nanify = |m: &crate::stats::Moments, v: f64| if m.n == 0 { f64::NAN } else { v };
    Series {
        name: name.to_string(),
        count: ms.iter().map(|m| m.n).collect(),
        mean: ms.iter().map(|m| nanify(m, m.mean)).collect(),
        sd: ms.iter().map(|m| nanify(m, m.sd())).collect(),
        min: ms.iter().map(|m| nanify(m, m.min)).collect(),
        max: ms.iter().map(|m| nanify(m, m.max)).collect(),
        quantiles: levels
            .iter()
            .map(|&q| {
                ms.iter()
                    .zip(hs)
                    .map(|(m, h)| h.quantile(q, m.min, m.max))
                    .collect()
            })
            .collect(),
        bin_width: hs.iter().map(|h| h.width()).collect(),
    }
}

/// Computes the statistics of an accumulator.
pub fn report(acc: &Accum) -> Report {
    let levels = acc.settings.quantiles.clone();
    let channels = acc
        .channels
        .iter()
        .enumerate()
        .map(|(c, name)| series(name, &acc.traj[c], &acc.traj_hist[c], &levels))
        .collect();
    let summaries = (0..SUMMARIES.len())
        .map(|s| {
            series(
                SUMMARIES[s],
                &acc.summary[s..s + 1],
                &acc.summary_hist[s..s + 1],
                &levels,
            )
        })
        .collect();
    let p = acc.params.len();
    let src = (0..SUMMARIES.len())
        .map(|s| sensitivity::src(&acc.co, p, p + s))
        .collect();
    let spearman = (0..SUMMARIES.len())
        .map(|s| {
            let y: Vec<f64> = acc.sub.iter().map(|(_, v)| v[p + s]).collect();
            (0..p)
                .map(|j| {
                    let x: Vec<f64> = acc.sub.iter().map(|(_, v)| v[j]).collect();
                    sensitivity::spearman(&x, &y)
                })
                .collect()
        })
        .collect();
    Report {
        times: acc.times.clone(),
        levels,
        channels,
        summaries,
        params: acc.params.clone(),
        src,
        spearman,
        sobol: match (&acc.sobol, &acc.settings.sobol) {
            (Some(sums), Some(so)) => Some(sums.report(so, acc.channels.len(), acc.times.len())),
            _ => None,
        },
    }
}

/// The Sobol' ranking: per summary, parameters by decreasing total index.
pub fn sobol_table(r: &Report) -> Option<String> {
    let so = r.sobol.as_ref()?;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Sobol' indices ({} base samples, {} in the estimators; {:.0} % intervals from {} bootstrap resamples):",
        so.base,
        so.groups_used,
        so.confidence * 100.0,
        so.bootstrap
    );
    if !so.overflow.is_empty() {
        let nrec = r.times.len().max(1);
        let names: Vec<String> = so
            .overflow
            .iter()
            .take(5)
            .map(|&q| match q.checked_sub(SUMMARIES.len()) {
                None => SUMMARIES[q].to_string(),
                Some(k) => format!("{} at {} s", r.channels[k / nrec].name, r.times[k % nrec]),
            })
            .collect();
        let _ = writeln!(
            s,
            "warning: {} quantities ({}{}) had outputs beyond 32 x the pilot's spread; their Sobol' indices are NaN: raise [montecarlo] pilot",
            so.overflow.len(),
            names.join(", "),
            if so.overflow.len() > 5 { ", ..." } else { "" }
        );
    }
    for (k, name) in SUMMARIES.iter().enumerate() {
        let ix = &so.summaries[k];
        let _ = writeln!(
            s,
            "  {name:<13} {:<14} {:>18} {:>18}",
            "parameter", "S1", "ST"
        );
        if ix.s1.iter().chain(&ix.st).all(|v| v.is_nan()) {
            let _ = writeln!(
                s,
                "  {:<13} (no index: the output does not vary, or no valid group)",
                ""
            );
            continue;
        }
        for &j in &sobol_order(ix) {
            let _ = writeln!(
                s,
                "  {:<13} {:<14} {:>8.4} ± {:<7.4} {:>8.4} ± {:<7.4}",
                "", r.params[j], ix.s1[j], ix.s1_conf[j], ix.st[j], ix.st_conf[j]
            );
        }
    }
    Some(s)
}

/// Parameters by decreasing total index (NaN last), ties by order.
fn sobol_order(ix: &super::saltelli::Indices) -> Vec<usize> {
    let key = |v: f64| if v.is_nan() { f64::NEG_INFINITY } else { v };
    let mut order: Vec<usize> = (0..ix.st.len()).collect();
    order.sort_by(|&a, &b| key(ix.st[b]).total_cmp(&key(ix.st[a])).then(a.cmp(&b)));
    order
}

/// Writes `sobol.csv`: `summary,parameter,S1,S1_conf,ST,ST_conf,rank_ST`
/// (and `sobol_s2.csv`: `summary,parameter_i,parameter_j,S2,S2_conf` with
/// second-order indices). The `_conf` columns are half-widths.
pub fn write_sobol_csv(dir: &Path, r: &Report) -> Result<Vec<PathBuf>> {
    let Some(so) = &r.sobol else {
        return Ok(vec![]);
    };
    let mut s = String::from("summary,parameter,S1,S1_conf,ST,ST_conf,rank_ST\n");
    let mut s2 = String::from("summary,parameter_i,parameter_j,S2,S2_conf\n");
    let p = r.params.len();
    for (k, name) in SUMMARIES.iter().enumerate() {
        let ix = &so.summaries[k];
        let order = sobol_order(ix);
        for (j, pn) in r.params.iter().enumerate() {
            let rank = order.iter().position(|&o| o == j).unwrap_or(0) + 1;
            let _ = writeln!(
                s,
                "{name},{pn},{},{},{},{},{rank}",
                csv_num(ix.s1[j]),
                csv_num(ix.s1_conf[j]),
                csv_num(ix.st[j]),
                csv_num(ix.st_conf[j])
            );
        }
        for i in 0..p {
            for j in i + 1..p {
                if let Some(v) = ix.s2.get(super::saltelli::pair_index(i, j, p)) {
                    let c = ix.s2_conf[super::saltelli::pair_index(i, j, p)];
                    let _ = writeln!(
                        s2,
                        "{name},{},{},{},{}",
                        r.params[i],
                        r.params[j],
                        csv_num(*v),
                        csv_num(c)
                    );
                }
            }
        }
    }
    let f = dir.join("sobol.csv");
    crate::atomic::write_bytes(&f, s.as_bytes())?;
    let mut files = vec![f];
    if so.second_order {
        let f = dir.join("sobol_s2.csv");
        crate::atomic::write_bytes(&f, s2.as_bytes())?;
        files.push(f);
    }
    Ok(files)
}

/// The sensitivity table: per summary, parameters by decreasing |SRC|.
pub fn sensitivity_table(r: &Report) -> String {
    let mut s = String::new();
    for (k, name) in SUMMARIES.iter().enumerate() {
        let _ = writeln!(s, "{name} [{}]:", SUMMARY_UNITS[k]);
        let _ = writeln!(
            s,
            "  {:<4} {:<16} {:>9} {:>9}",
            "rank", "parameter", "SRC", "Spearman"
        );
        let mut order: Vec<usize> = (0..r.params.len()).collect();
        order.sort_by(|&a, &b| {
            let v = |j: usize| r.src[k][j].abs();
            v(b).total_cmp(&v(a)).then(a.cmp(&b))
        });
        for (rank, &j) in order.iter().enumerate() {
            let f = |v: f64| {
                if v.is_finite() {
                    format!("{v:>9.4}")
                } else {
                    format!("{:>9}", "no spread")
                }
            };
            let _ = writeln!(
                s,
                "  {:<4} {:<16} {} {}",
                rank + 1,
                r.params[j],
                f(r.src[k][j]),
                f(r.spearman[k][j])
            );
        }
    }
    s
}

/// Short statistics of the summaries.
pub fn summary_table(acc: &Accum, r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} muscles: {} ok, {} invalid (flagged, not in the statistics), {} diverged (not in the statistics){}",
        acc.n_done(),
        acc.n_ok,
        acc.n_invalid,
        acc.n_diverged,
        if acc.redraws > 0 { format!(", {} redraws", acc.redraws) } else { String::new() }
    );
    let qh: String = r
        .levels
        .iter()
        .map(|q| format!(" {:>11}", format!("q{:.0}%", q * 100.0)))
        .collect();
    let _ = writeln!(s, "{:<14} {:>12} {:>12}{qh}", "summary", "mean", "sd");
    for (k, se) in r.summaries.iter().enumerate() {
        let qs: String = se
            .quantiles
            .iter()
            .map(|q| format!(" {:>11.5}", q[0]))
            .collect();
        let _ = writeln!(
            s,
            "{:<14} {:>12.5} {:>12.5}{qs}   [{}]",
            se.name, se.mean[0], se.sd[0], SUMMARY_UNITS[k]
        );
    }
    s
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Writes `montecarlo.npz`.
pub fn write_npz(path: &Path, acc: &Accum, r: &Report) -> Result<()> {
    let e = io(path);
    let af = crate::atomic::AtomicFile::create(path)?;
    let mut z = crate::output::NpzWriter::new(af.writer()?);
    let nq = r.levels.len() as u64;
    let nr = r.times.len() as u64;
    let ns = SUMMARIES.len() as u64;
    let np = r.params.len() as u64;
    crate::output::npz_put(&mut z, "quantile_levels", &[nq], r.levels.iter().copied())
        .map_err(&e)?;
    crate::output::npz_put(&mut z, "time", &[nr], r.times.iter().copied()).map_err(&e)?;
    for c in &r.channels {
        let n = &c.name;
        for (k, col) in c.moments() {
            crate::output::npz_put(&mut z, &format!("{n}_{k}"), &[nr], col.iter().copied())
                .map_err(&e)?;
        }
        crate::output::npz_put(
            &mut z,
            &format!("{n}_quantiles"),
            &[nq, nr],
            c.quantiles.iter().flatten().copied(),
        )
        .map_err(&e)?;
        crate::output::npz_put(
            &mut z,
            &format!("{n}_count"),
            &[nr],
            c.count.iter().map(|&v| v as i64),
        )
        .map_err(&e)?;
    }
    for (m, k) in Series::MOMENTS.iter().enumerate() {
        let col = r.summaries.iter().map(|s| s.moments()[m].1[0]);
        crate::output::npz_put(&mut z, &format!("summary_{k}"), &[ns], col).map_err(&e)?;
    }
    crate::output::npz_put(
        &mut z,
        "summary_quantiles",
        &[ns, nq],
        r.summaries
            .iter()
            .flat_map(|s| s.quantiles.iter().map(|q| q[0])),
    )
    .map_err(&e)?;
    crate::output::npz_put(&mut z, "param_nominal", &[np], acc.nominal.iter().copied())
        .map_err(&e)?;
    crate::output::npz_put(
        &mut z,
        "param_mean",
        &[np],
        acc.param_moments.iter().map(|m| m.mean),
    )
    .map_err(&e)?;
    crate::output::npz_put(
        &mut z,
        "param_sd",
        &[np],
        acc.param_moments.iter().map(|m| m.sd()),
    )
    .map_err(&e)?;
    crate::output::npz_put(&mut z, "src", &[ns, np], r.src.iter().flatten().copied())
        .map_err(&e)?;
    crate::output::npz_put(
        &mut z,
        "spearman",
        &[ns, np],
        r.spearman.iter().flatten().copied(),
    )
    .map_err(&e)?;
    crate::output::npz_put(
        &mut z,
        "counts",
        &[5],
        [
            acc.n_done(),
            acc.n_ok,
            acc.n_invalid,
            acc.n_diverged,
            acc.redraws,
        ]
        .map(|v| v as i64),
    )
    .map_err(&e)?;
    let width = np as usize + SUMMARIES.len();
    crate::output::npz_put(
        &mut z,
        "subsample_index",
        &[acc.sub.len() as u64],
        acc.sub.iter().map(|(i, _)| *i as i64),
    )
    .map_err(&e)?;
    crate::output::npz_put(
        &mut z,
        "subsample",
        &[acc.sub.len() as u64, width as u64],
        acc.sub.iter().flat_map(|(_, v)| v.iter().copied()),
    )
    .map_err(&e)?;
    if let Some(so) = &r.sobol {
        for (k, name) in super::saltelli::NAMES.iter().enumerate() {
            crate::output::npz_put(
                &mut z,
                &format!("sobol_{name}"),
                &[ns, np],
                so.summaries
                    .iter()
                    .flat_map(|x| x.named()[k].1.iter().copied()),
            )
            .map_err(&e)?;
            for (c, ch) in r.channels.iter().enumerate() {
                crate::output::npz_put(
                    &mut z,
                    &format!("{}_sobol_{name}", ch.name),
                    &[nr, np],
                    so.channels[c]
                        .iter()
                        .flat_map(|x| x.named()[k].1.iter().copied()),
                )
                .map_err(&e)?;
            }
        }
        if so.second_order {
            for (name, conf) in [("S2", false), ("S2_conf", true)] {
                let v = so.s2_dense(np as usize, conf);
                crate::output::npz_put(&mut z, &format!("sobol_{name}"), &[ns, np, np], v)
                    .map_err(&e)?;
            }
        }
        crate::output::npz_put(
            &mut z,
            "sobol_groups",
            &[3],
            [so.base, so.groups, so.groups_used].map(|v| v as i64),
        )
        .map_err(&e)?;
    }
    let mut w = z.zip_writer().finish().map_err(|x| Error::Io {
        path: path.display().to_string(),
        source: x.into(),
    })?;
    std::io::Write::flush(&mut w).map_err(&e)?;
    drop(w);
    af.commit().map(|_| ())
}

fn csv_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.10e}")
    } else {
        "nan".into()
    }
}

/// Writes `stats.csv`: `quantity,time_s,count,mean,sd,min,max,q<level>...,bin_width`
/// (summaries have an empty `time_s`).
pub fn write_stats_csv(path: &Path, r: &Report) -> Result<()> {
    let mut s = String::from("quantity,time_s,count");
    for k in Series::MOMENTS {
        let _ = write!(s, ",{k}");
    }
    for q in &r.levels {
        let _ = write!(s, ",q{}", q * 100.0);
    }
    s.push_str(",bin_width\n");
    let row = |s: &mut String, name: &str, t: String, se: &Series, k: usize| {
        let _ = write!(s, "{name},{t},{}", se.count[k]);
        for col in se
            .moments()
            .map(|(_, col)| col)
            .into_iter()
            .chain(&se.quantiles)
            .chain([&se.bin_width])
        {
            let _ = write!(s, ",{}", csv_num(col[k]));
        }
        s.push('\n');
    };
    for se in &r.summaries {
        row(&mut s, &se.name, String::new(), se, 0);
    }
    for se in &r.channels {
        for (k, t) in r.times.iter().enumerate() {
            row(&mut s, &se.name, format!("{t}"), se, k);
        }
    }
    crate::atomic::write_bytes(path, s.as_bytes()).map(|_| ())
}

/// Writes `sensitivity.csv`: `summary,parameter,src,spearman,rank_src`.
pub fn write_sensitivity_csv(path: &Path, r: &Report) -> Result<()> {
    let mut s = String::from("summary,parameter,src,spearman,rank_src\n");
    for (k, name) in SUMMARIES.iter().enumerate() {
        let mut order: Vec<usize> = (0..r.params.len()).collect();
        order.sort_by(|&a, &b| {
            r.src[k][b]
                .abs()
                .total_cmp(&r.src[k][a].abs())
                .then(a.cmp(&b))
        });
        for (j, p) in r.params.iter().enumerate() {
            let rank = order.iter().position(|&o| o == j).unwrap_or(0) + 1;
            let _ = writeln!(
                s,
                "{name},{p},{},{},{rank}",
                csv_num(r.src[k][j]),
                csv_num(r.spearman[k][j])
            );
        }
    }
    crate::atomic::write_bytes(path, s.as_bytes()).map(|_| ())
}

/// Writes every output into `dir`: `montecarlo.npz`, `stats.csv`,
/// `sensitivity.csv`, `state.bin` (for `hillbatch merge` and `--resume`), one
/// `band_<channel>.png` per recorded channel and `tornado.png`.
pub fn write_all(dir: &Path, acc: &Accum) -> Result<(Report, Vec<PathBuf>)> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let r = report(acc);
    let mut files = Vec::new();
    let f = dir.join("montecarlo.npz");
    write_npz(&f, acc, &r)?;
    files.push(f);
    let f = dir.join("stats.csv");
    write_stats_csv(&f, &r)?;
    files.push(f);
    let f = dir.join("sensitivity.csv");
    write_sensitivity_csv(&f, &r)?;
    files.push(f);
    files.extend(write_sobol_csv(dir, &r)?);
    let f = dir.join(super::shard::STATE_FILE);
    super::shard::save_state(&f, acc)?;
    files.push(f);
    for c in &r.channels {
        let f = dir.join(format!("band_{}.png", c.name));
        super::figures::band_png(&f, &r, c, acc)?;
        files.push(f);
    }
    if !r.params.is_empty() {
        let f = dir.join("tornado.png");
        super::figures::tornado_png(&f, &r)?;
        files.push(f);
    }
    if r.sobol.is_some() {
        let f = dir.join("sobol.png");
        super::figures::sobol_png(&f, &r)?;
        files.push(f);
        for c in &r.channels {
            let f = dir.join(format!("sobol_{}.png", c.name));
            super::figures::sobol_time_png(&f, &r, c, acc)?;
            files.push(f);
        }
    }
    Ok((r, files))
}
