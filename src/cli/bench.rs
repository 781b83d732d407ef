//! `hillbatch bench`: time backends on the model's workload (docs/workloads.md:
//! W-mujoco for `mujoco`, W1 otherwise) and compare
//! each with the cpu-f64 reference; `--sweep` times them over population
//! sizes instead (table, JSON lines, log–log PNG with the crossovers).

use super::run_with_bar;
use anyhow::{bail, Context, Result};
use hillbatch::backend::cpu;
use hillbatch::backend::Backend;
use hillbatch::{BackendKind, ModelId, Results};
use std::path::PathBuf;

/// Arguments of `hillbatch bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model id (see `hillbatch models`).
    #[arg(long, default_value = "martins1998")]
    model: String,
    /// Number of muscles.
    #[arg(long, default_value_t = 100_000)]
    muscles: usize,
    /// Number of 1 ms time steps.
    #[arg(long, default_value_t = 1000)]
    steps: u32,
    /// Comma-separated backends to time: cpu-f64, cpu-f32, gpu, and the
    /// scalar CPU paths cpu-f64-scalar, cpu-f32-scalar (cpu-f64 always
    /// runs first as the reference, but is only reported when listed).
    #[arg(long, default_value = "cpu-f64,cpu-f32,gpu")]
    backends: String,
    /// One JSON object per backend per line on stdout, nothing else.
    #[arg(long)]
    json: bool,
    /// Seed of the workload's parameter spread and lengths.
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Time every backend over population sizes (`--sizes`) instead of one
    /// `--muscles`: a table of muscle-steps/s (or JSON lines), the N where
    /// the GPU overtakes each CPU backend, and a thread-scaling row.
    #[arg(long)]
    sweep: bool,
    /// `--sweep`: comma-separated population sizes (`1000` or `1e3`)
    /// [default: 100,1000,10000,100000,1000000].
    #[arg(long)]
    sizes: Option<String>,
    /// `--sweep`: write a PNG figure (log–log muscle-steps/s against N).
    #[arg(long)]
    out: Option<PathBuf>,
    /// `--sweep`: a point whose run is estimated (from the previous size's
    /// slowest backend) to take longer than this many seconds runs fewer
    /// steps (said in the output; 0: always `--steps`).
    #[arg(long, default_value_t = 30.0)]
    max_seconds: f64,
    /// `--sweep`: N of the thread-scaling row (1 thread against all), capped
    /// at the largest size that ran.
    #[arg(long, default_value_t = 100_000)]
    scaling_muscles: usize,
}

/// Opens the backend named `name` in `--backends`; also returns why it was
/// chosen. The names are those of [`BackendKind`] (cpu-f64, cpu-f32, gpu,
/// auto); keep every backend name of `bench` in this one function.
fn open_named(name: &str) -> Result<(Box<dyn Backend>, String)> {
    match name {
        // the scalar CPU paths (one muscle at a time), beside the lane backends
        "cpu-f64-scalar" => Ok((
            cpu::boxed(true, false),
            "scalar f64 path, one muscle at a time".into(),
        )),
        "cpu-f32-scalar" => Ok((
            cpu::boxed(false, false),
            "scalar f32 path, one muscle at a time".into(),
        )),
        _ => {
            let kind: BackendKind = name.parse()?;
            Ok(hillbatch::backend::open(kind)?.into_parts())
        }
    }
}

/// The names of `--backends`, trimmed, empty ones left out.
fn backend_list(s: &str) -> Result<Vec<String>> {
    let names: Vec<String> = s
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    if names.is_empty() {
        bail!("--backends is empty: list some of cpu-f64, cpu-f32, gpu");
    }
    Ok(names)
}

/// Largest relative deviation of per-muscle peak force, impulse and final
/// force from the reference: `|x − x64| / max(|x64|, 1e-6 · F_scale)`, with
/// `F_scale` the muscle's force parameter. Non-finite deviations count as
/// infinite.
fn max_rel_err(r: &Results, reference: &Results, f_scale: &[f64]) -> f64 {
    let (s, s64) = (&r.summary, &reference.summary);
    let mut worst = 0.0f64;
    for (x, x64) in [
        (&s.peak_force, &s64.peak_force),
        (&s.impulse, &s64.impulse),
        (&s.final_force, &s64.final_force),
    ] {
        for i in 0..r.n.min(reference.n) {
            let den = x64[i].abs().max(1e-6 * f_scale[i].abs());
            let e = (x[i] - x64[i]).abs() / den;
            worst = if e.is_finite() {
                worst.max(e)
            } else {
                f64::INFINITY
            };
            if worst.is_infinite() {
                return worst;
            }
        }
    }
    worst
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    let model: ModelId = a.model.parse()?;
    if a.sweep {
        return sweep(&a, model);
    }
    if a.sizes.is_some() || a.out.is_some() {
        bail!("--sizes and --out belong to --sweep");
    }
    if a.muscles == 0 {
        bail!("--muscles must be at least 1");
    }
    if a.steps == 0 {
        bail!("--steps must be at least 1");
    }
    let names = backend_list(&a.backends)?;
    // open every backend before the (long) reference run
    let mut opened: Vec<(String, Option<Box<dyn Backend>>)> = Vec::new();
    for name in &names {
        if name == "cpu-f64" {
            opened.push((name.clone(), None));
        } else {
            let (b, why) = open_named(name)
                .with_context(|| format!("opening backend {name} (--backends {})", a.backends))?;
            eprintln!("backend {}: {why}", b.name());
            opened.push((name.clone(), Some(b)));
        }
    }
    let (wname, pop, proto) = hillbatch::workload::default_for(model, a.muscles, a.steps, a.seed)?;
    let info = model.info();
    let f_scale = pop
        .param(info.force_param)
        .context("the model's force parameter")?
        .to_vec();
    eprintln!(
        "{wname}: {model}, {} muscles, {} steps of 1 ms (seed {}); reference cpu-f64 ...",
        a.muscles, a.steps, a.seed
    );
    let mut ref_backend = cpu::boxed(true, true);
    let reference = run_with_bar(ref_backend.as_mut(), &pop, &proto)
        .context("running the cpu-f64 reference")?;
    // a tiny warm-up so that pipeline builds are not timed
    let (_, wpop, wproto) = hillbatch::workload::default_for(model, a.muscles.min(64), 1, a.seed)?;

    let mut rows: Vec<(String, String, f64, f64, f64)> = Vec::new();
    for (name, b) in opened.iter_mut() {
        let (res, dev) = match b {
            None => (reference.clone(), ref_backend.device()),
            Some(b) => {
                b.run(&wpop, &wproto)
                    .with_context(|| format!("warming up {name}"))?;
                eprintln!("running {name} ...");
                let r = run_with_bar(b.as_mut(), &pop, &proto)
                    .with_context(|| format!("running {name}"))?;
                (r, b.device())
            }
        };
        let err = max_rel_err(&res, &reference, &f_scale);
        let row = (
            res.backend.clone(),
            dev,
            res.seconds,
            res.muscle_steps_per_s(),
            err,
        );
        if a.json {
            let j = serde_json::json!({
                "backend": row.0,
                "device": row.1,
                "muscles": a.muscles,
                "steps": a.steps,
                "seconds": row.2,
                "muscle_steps_per_s": row.3,
                "max_rel_err_vs_f64": row.4,
            });
            outln!("{j}");
        }
        rows.push(row);
    }
    if !a.json {
        outln!(
            "workload {wname}: {model}, {} muscles x {} steps of 1 ms, seed {}",
            a.muscles,
            a.steps,
            a.seed
        );
        let head = [
            "backend",
            "device",
            "seconds",
            "muscle-steps/s",
            "max rel err vs cpu-f64",
        ];
        let cells: Vec<[String; 5]> = rows
            .iter()
            .map(|r| {
                [
                    r.0.clone(),
                    r.1.clone(),
                    format!("{:.3}", r.2),
                    format!("{:.3e}", r.3),
                    format!("{:.2e}", r.4),
                ]
            })
            .collect();
        let mut w = head.map(|h| h.len());
        for c in &cells {
            for k in 0..5 {
                w[k] = w[k].max(c[k].chars().count());
            }
        }
        // backend and device left-aligned, the numbers right-aligned
        let line = |c: &[String; 5]| {
            format!(
                "{:<w0$}  {:<w1$}  {:>w2$}  {:>w3$}  {:>w4$}",
                c[0],
                c[1],
                c[2],
                c[3],
                c[4],
                w0 = w[0],
                w1 = w[1],
                w2 = w[2],
                w3 = w[3],
                w4 = w[4]
            )
        };
        outln!("{}", line(&head.map(String::from)));
        for c in &cells {
            outln!("{}", line(c));
        }
    }
    Ok(())
}

/// Default population sizes of `--sweep`.
const DEFAULT_SIZES: &str = "100,1000,10000,100000,1000000";

/// Fewest steps a shortened `--sweep` point runs (W1's drive switches on at
/// 0.1 s: fewer steps would time passive muscles only).
const MIN_SWEEP_STEPS: u32 = 100;

/// Parses `--sizes`: whole numbers ≥ 1, plain or in `1e5` notation; sorted,
/// duplicates dropped.
fn parse_sizes(s: &str) -> Result<Vec<usize>> {
    let mut v = Vec::new();
    for tok in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        let n = match tok.parse::<u64>() {
            Ok(n) => n as f64,
            Err(_) => tok.parse::<f64>().map_err(|_| {
                anyhow::anyhow!("--sizes: `{tok}` is not a population size (use e.g. 100,1e4)")
            })?,
        };
        if !(n.is_finite() && n >= 1.0 && n.fract() == 0.0 && n <= 1e15) {
            bail!("--sizes: `{tok}` must be a whole number of muscles >= 1");
        }
        v.push(n as usize);
    }
    if v.is_empty() {
        bail!("--sizes is empty: list population sizes, e.g. 100,1000,10000");
    }
    v.sort_unstable();
    v.dedup();
    Ok(v)
}

/// Host bytes one muscle of the workload `proto` takes through a run:
/// [`hillbatch::limits::bytes_per_muscle`] (no recorded values) plus its
/// per-muscle paths and loads, each held twice (protocol and packed plan).
fn sweep_bytes_per_muscle(model: ModelId, proto: &hillbatch::Protocol) -> u64 {
    use hillbatch::protocol::LoadSet;
    use hillbatch::PathSet;
    let info = model.info();
    let mut per = hillbatch::limits::bytes_per_muscle(info.params.len(), info.states.len(), 0);
    for set in [&proto.length, &proto.drive] {
        if let PathSet::PerMuscle(_) = set {
            per += 2 * std::mem::size_of::<hillbatch::Path>() as u64;
        }
    }
    if let Some(LoadSet::PerMuscle(_)) = &proto.load {
        per += 2 * std::mem::size_of::<hillbatch::protocol::Load>() as u64;
    }
    per
}

/// The commit being benchmarked: `HILLBATCH_COMMIT` if set, else
/// `git rev-parse --short HEAD` in the source tree this binary was built
/// from or in the current directory (`-dirty` when tracked files differ),
/// else `unknown`.
fn commit_id() -> String {
    if let Ok(c) = std::env::var("HILLBATCH_COMMIT") {
        if !c.trim().is_empty() {
            return c.trim().to_string();
        }
    }
    let git = |dir: &std::path::Path, args: &[&str]| -> Option<String> {
        let o = std::process::Command::new("git")
            .arg("-C")
            .arg(dir)
            .args(args)
            .stderr(std::process::Stdio::null())
            .output()
            .ok()?;
        o.status
            .success()
            .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let dirs = [
        PathBuf::from(env!("CARGO_MANIFEST_DIR")),
        std::env::current_dir().unwrap_or_else(|_| PathBuf::from(".")),
    ];
    for d in &dirs {
        if let Some(h) = git(d, &["rev-parse", "--short", "HEAD"]).filter(|h| !h.is_empty()) {
            let dirty = git(d, &["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            return if dirty { format!("{h}-dirty") } else { h };
        }
    }
    "unknown".into()
}

/// One timed (backend, N) point of a sweep.
#[derive(Debug, Clone)]
struct Point {
    n: usize,
    seconds: f64,
    rate: f64,
}

/// One backend of a sweep.
struct Swept {
    /// Name as listed in `--backends` (the resolved name for `auto`).
    label: String,
    device: String,
    backend: Box<dyn Backend>,
    points: Vec<Point>,
    /// Sizes skipped, with the reason.
    skipped: Vec<(usize, String)>,
}

impl Swept {
    fn is_cpu(&self) -> bool {
        self.label.starts_with("cpu-")
    }
    fn rate_at(&self, n: usize) -> Option<f64> {
        self.points.iter().find(|p| p.n == n).map(|p| p.rate)
    }
}

/// Where the GPU overtakes a CPU backend, from their rates at the sizes
/// both ran (ascending): the last size where the GPU is not faster and the
/// next, with the crossing interpolated in log N – log rate.
#[derive(Debug, Clone, PartialEq)]
enum Crossover {
    /// Faster from the smallest common size on.
    Always(usize),
    /// Not faster at the largest common size.
    Never(usize),
    /// Overtakes between sizes `lo` and `hi`, at about `n` (rate `rate`).
    At {
        lo: usize,
        hi: usize,
        n: f64,
        rate: f64,
    },
}

/// See [`Crossover`]; `gpu` and `cpu` are `(n, rate)` pairs; `None` when
/// they share no size.
fn crossover(gpu: &[(usize, f64)], cpu: &[(usize, f64)]) -> Option<Crossover> {
    let common: Vec<(usize, f64, f64)> = gpu
        .iter()
        .filter_map(|&(n, g)| cpu.iter().find(|c| c.0 == n).map(|c| (n, g, c.1)))
        .collect();
    let last = common.last()?;
    let Some(k) = common.iter().rposition(|&(_, g, c)| g <= c) else {
        return Some(Crossover::Always(common[0].0));
    };
    if k + 1 == common.len() {
        return Some(Crossover::Never(last.0));
    }
    let (n0, g0, c0) = common[k];
    let (n1, g1, c1) = common[k + 1];
    let (x0, x1) = ((n0 as f64).ln(), (n1 as f64).ln());
    let (d0, d1) = ((g0 / c0).ln(), (g1 / c1).ln());
    // d0 <= 0 < d1
    let t = if d1 > d0 { -d0 / (d1 - d0) } else { 0.0 };
    let x = x0 + t * (x1 - x0);
    let y = g0.ln() + t * (g1.ln() - g0.ln());
    Some(Crossover::At {
        lo: n0,
        hi: n1,
        n: x.exp(),
        rate: y.exp(),
    })
}

/// Runs `b` once untimed on `proto` cut to one step (pipelines, buffers of
/// this size), then times the full run.
fn timed_run(
    b: &mut dyn Backend,
    pop: &hillbatch::Population,
    proto: &hillbatch::Protocol,
) -> Result<Results> {
    let mut warm = proto.clone();
    warm.duration = proto.dt;
    b.run(pop, &warm)?;
    run_with_bar(b, pop, proto)
}

/// Whether an error is a backend's size limit (skip that size), not a fault.
fn is_too_large(e: &anyhow::Error) -> Option<String> {
    e.chain()
        .find_map(|c| match c.downcast_ref::<hillbatch::Error>() {
            Some(hillbatch::Error::TooLarge(m)) => Some(m.clone()),
            _ => None,
        })
}

/// Steps for a point of `n` muscles: `--steps`, or fewer (at least
/// [`MIN_SWEEP_STEPS`]) when a run at `rate` muscle-steps/s would take
/// longer than `max_seconds`.
fn point_steps(steps: u32, n: usize, rate: Option<f64>, max_seconds: f64) -> u32 {
    match rate {
        Some(r) if max_seconds > 0.0 && r > 0.0 => {
            let fit = (max_seconds * r / n as f64).floor();
            if fit >= steps as f64 {
                steps
            } else {
                (fit as u32).max(MIN_SWEEP_STEPS).min(steps)
            }
        }
        _ => steps,
    }
}

/// `--sweep`: every backend over every size.
fn sweep(a: &Args, model: ModelId) -> Result<()> {
    if a.steps == 0 {
        bail!("--steps must be at least 1");
    }
    if !(a.max_seconds.is_finite() && a.max_seconds >= 0.0) {
        bail!("--max-seconds must be a number >= 0");
    }
    if a.scaling_muscles == 0 {
        bail!("--scaling-muscles must be at least 1");
    }
    let sizes = parse_sizes(a.sizes.as_deref().unwrap_or(DEFAULT_SIZES))?;
    let names = backend_list(&a.backends)?;
    let mut swept: Vec<Swept> = Vec::new();
    for name in &names {
        let (b, why) = open_named(name)
            .with_context(|| format!("opening backend {name} (--backends {})", a.backends))?;
        eprintln!("backend {}: {why}", b.name());
        let label = if name == "auto" {
            b.name().to_string()
        } else {
            name.clone()
        };
        if swept.iter().any(|s| s.label == label) {
            bail!("--backends lists {label} twice");
        }
        swept.push(Swept {
            label,
            device: b.device(),
            backend: b,
            points: Vec::new(),
            skipped: Vec::new(),
        });
    }
    let (wname, _, probe) = hillbatch::workload::default_for(model, 1, a.steps, a.seed)?;
    let per = sweep_bytes_per_muscle(model, &probe);
    let threads = rayon::current_num_threads();
    let commit = commit_id();
    let cpu = hillbatch::backend::cpu::cpu_name();
    let mut notes: Vec<String> = Vec::new();
    let mut ran: Vec<(usize, u32)> = Vec::new();
    eprintln!(
        "sweep {wname}: {model}, sizes {sizes:?}, {} steps of 1 ms, seed {}",
        a.steps, a.seed
    );
    for (k, &n) in sizes.iter().enumerate() {
        if let Err(e) = hillbatch::limits::check_population("--sizes", n as u64, per) {
            let rest: Vec<String> = sizes[k..].iter().map(|n| n.to_string()).collect();
            notes.push(format!(
                "N = {} skipped on every backend, the memory limit: {e}",
                rest.join(", ")
            ));
            break;
        }
        // the slowest rate at the previous size sets this size's steps
        let prev = ran.last().map(|r| r.0);
        let slowest = prev.and_then(|p| {
            swept
                .iter()
                .filter_map(|s| s.rate_at(p))
                .min_by(|x, y| x.total_cmp(y))
        });
        let steps = point_steps(a.steps, n, slowest, a.max_seconds);
        if steps < a.steps {
            notes.push(format!(
                "N = {n}: {steps} steps instead of {} (a full run at the slowest backend's rate at N = {} would take over --max-seconds {})",
                a.steps,
                prev.unwrap_or(0),
                a.max_seconds
            ));
        }
        let (_, pop, proto) = hillbatch::workload::default_for(model, n, steps, a.seed)?;
        for s in swept.iter_mut() {
            eprintln!("N = {n}: running {} ...", s.label);
            match timed_run(s.backend.as_mut(), &pop, &proto) {
                Ok(r) => {
                    let p = Point {
                        n,
                        seconds: r.seconds,
                        rate: r.muscle_steps_per_s(),
                    };
                    if a.json {
                        let j = serde_json::json!({
                            "kind": "point",
                            "backend": s.label,
                            "device": s.device,
                            "muscles": n,
                            "n": n,
                            "steps": steps,
                            "threads": threads,
                            "seconds": p.seconds,
                            "muscle_steps_per_s": p.rate,
                        });
                        outln!("{j}");
                    }
                    s.points.push(p);
                }
                Err(e) => match is_too_large(&e) {
                    Some(why) => {
                        notes.push(format!("{} skipped N = {n}: {why}", s.label));
                        s.skipped.push((n, why));
                    }
                    None => return Err(e.context(format!("{} at N = {n}", s.label))),
                },
            }
        }
        ran.push((n, steps));
    }
    if ran.is_empty() {
        bail!("no size of --sizes fits in memory: {}", notes.join("; "));
    }

    // crossovers: each non-CPU backend against each CPU backend
    let mut markers: Vec<hillbatch::plot::Marker> = Vec::new();
    let mut cross_lines: Vec<String> = Vec::new();
    for g in swept.iter().filter(|s| !s.is_cpu()) {
        let gp: Vec<(usize, f64)> = g.points.iter().map(|p| (p.n, p.rate)).collect();
        for c in swept.iter().filter(|s| s.is_cpu()) {
            let cp: Vec<(usize, f64)> = c.points.iter().map(|p| (p.n, p.rate)).collect();
            let Some(x) = crossover(&gp, &cp) else {
                continue;
            };
            let text = match &x {
                Crossover::Always(n) => {
                    format!("{} is faster than {} at every N from {n}", g.label, c.label)
                }
                Crossover::Never(n) => {
                    format!("{} does not overtake {} up to N = {n}", g.label, c.label)
                }
                Crossover::At { lo, hi, n, rate } => {
                    markers.push(hillbatch::plot::Marker {
                        label: format!("{} > {} from N ≈ {:.2e}", g.label, c.label, n),
                        x: *n,
                        y: *rate,
                    });
                    format!(
                        "{} overtakes {} at N ≈ {n:.3e} (between {lo} and {hi}, log–log interpolated)",
                        g.label, c.label
                    )
                }
            };
            if a.json {
                let (kind, n) = match &x {
                    Crossover::Always(n) => ("always", *n as f64),
                    Crossover::Never(n) => ("never", *n as f64),
                    Crossover::At { n, .. } => ("at", *n),
                };
                let j = serde_json::json!({
                    "kind": "crossover",
                    "backend": g.label,
                    "over": c.label,
                    "crossover": kind,
                    "n": n,
                });
                outln!("{j}");
            }
            cross_lines.push(text);
        }
    }

    // thread scaling of the CPU backends
    let largest = ran.last().map(|r| r.0).unwrap_or(1);
    let ns = a.scaling_muscles.min(largest);
    let mut scaling: Vec<String> = Vec::new();
    let pool1 = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("building a one-thread pool")?;
    for s in swept.iter().filter(|s| s.is_cpu()) {
        // one thread is at best `threads` times slower than the sweep's rate
        // at the nearest size at or below ns
        let near = s
            .points
            .iter()
            .rev()
            .find(|p| p.n <= ns)
            .or(s.points.first())
            .map(|p| p.rate / threads as f64);
        let Some(_) = near else { continue };
        let steps = point_steps(a.steps, ns, near, a.max_seconds);
        let (_, pop, proto) = hillbatch::workload::default_for(model, ns, steps, a.seed)?;
        let label = s.label.clone();
        eprintln!("threads: {label} at N = {ns}, {steps} steps, 1 thread ...");
        let one = |pop: &hillbatch::Population, proto: &hillbatch::Protocol| -> Result<Results> {
            let (mut b, _) = open_named(&label)?;
            timed_run(b.as_mut(), pop, proto)
        };
        let r1 = pool1.install(|| one(&pop, &proto))?;
        eprintln!("threads: {label} at N = {ns}, {steps} steps, {threads} threads ...");
        let rall = one(&pop, &proto)?;
        let (v1, vall) = (r1.muscle_steps_per_s(), rall.muscle_steps_per_s());
        let ratio = vall / v1;
        if a.json {
            for (t, r) in [(1, &r1), (threads, &rall)] {
                let j = serde_json::json!({
                    "kind": "threads",
                    "backend": label,
                    "device": s.device,
                    "muscles": ns,
                    "n": ns,
                    "steps": steps,
                    "threads": t,
                    "seconds": r.seconds,
                    "muscle_steps_per_s": r.muscle_steps_per_s(),
                });
                outln!("{j}");
            }
        }
        scaling.push(format!(
            "threads: {label} at N = {ns}, {steps} steps: 1 thread {v1:.3e}, {threads} threads {vall:.3e} muscle-steps/s, ratio {ratio:.2}"
        ));
    }

    let gpu_dev = swept.iter().find(|s| !s.is_cpu()).map(|s| s.device.clone());
    let machine = match &gpu_dev {
        Some(g) => format!("CPU {cpu}; GPU {g}"),
        None => format!("CPU {cpu}"),
    };
    if !a.json {
        outln!(
            "sweep {wname}: {model}, {} steps of 1 ms, seed {}, commit {commit}",
            a.steps,
            a.seed
        );
        outln!("machine: {machine}");
        let mut head = vec!["N".to_string(), "steps".to_string()];
        head.extend(swept.iter().map(|s| s.label.clone()));
        let mut rows: Vec<Vec<String>> = Vec::new();
        for &(n, steps) in &ran {
            let mut r = vec![n.to_string(), steps.to_string()];
            for s in &swept {
                r.push(match s.rate_at(n) {
                    Some(v) => format!("{v:.3e}"),
                    None => "skipped".into(),
                });
            }
            rows.push(r);
        }
        let mut w: Vec<usize> = head.iter().map(|h| h.len()).collect();
        for r in &rows {
            for (k, c) in r.iter().enumerate() {
                w[k] = w[k].max(c.chars().count());
            }
        }
        let line = |cells: &[String]| {
            cells
                .iter()
                .enumerate()
                .map(|(k, c)| format!("{c:>w$}", w = w[k]))
                .collect::<Vec<_>>()
                .join("  ")
        };
        outln!("muscle-steps/s:");
        outln!("{}", line(&head));
        for r in &rows {
            outln!("{}", line(r));
        }
        for t in &cross_lines {
            outln!("crossover: {t}");
        }
        for t in &scaling {
            outln!("{t}");
        }
        for t in &notes {
            outln!("note: {t}");
        }
        for s in &swept {
            outln!("device {}: {}", s.label, s.device);
        }
    } else {
        for t in &scaling {
            eprintln!("{t}");
        }
        for t in &notes {
            eprintln!("note: {t}");
        }
    }
    if let Some(path) = &a.out {
        let lines: Vec<hillbatch::plot::Line> = swept
            .iter()
            .map(|s| hillbatch::plot::Line {
                label: s.label.clone(),
                x: s.points.iter().map(|p| p.n as f64).collect(),
                y: s.points.iter().map(|p| p.rate).collect(),
            })
            .collect();
        let shortened = if ran.iter().any(|r| r.1 < a.steps) {
            " (fewer at the largest N)"
        } else {
            ""
        };
        hillbatch::plot::loglog_png(
            path,
            &format!(
                "hillbatch bench --sweep: {model} on {wname}, {} steps of 1 ms{shortened}, commit {commit}",
                a.steps
            ),
            &machine,
            "muscles N",
            "muscle-steps/s",
            &lines,
            &markers,
            (1100, 700),
        )
        .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_reject() {
        assert_eq!(parse_sizes("1e3, 100,100").unwrap(), vec![100, 1000]);
        for bad in ["0", "abc", "", "1.5", "-3", "1e99"] {
            assert!(parse_sizes(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn crossover_cases() {
        // gpu 10x per decade, cpu flat at 100: equal at N = 100 exactly
        let gpu = [(10, 10.0), (1000, 1000.0)];
        let cpu = [(10, 100.0), (1000, 100.0)];
        match crossover(&gpu, &cpu).unwrap() {
            Crossover::At { lo, hi, n, rate } => {
                assert_eq!((lo, hi), (10, 1000));
                assert!(
                    (n - 100.0).abs() < 1e-9 && (rate - 100.0).abs() < 1e-9,
                    "{n} {rate}"
                );
            }
            x => panic!("{x:?}"),
        }
        assert_eq!(
            crossover(&[(10, 5.0), (100, 6.0)], &[(10, 1.0), (100, 1.0)]),
            Some(Crossover::Always(10))
        );
        assert_eq!(
            crossover(&[(10, 5.0), (100, 6.0)], &[(10, 1.0), (100, 7.0)]),
            Some(Crossover::Never(100))
        );
        assert_eq!(crossover(&[(10, 5.0)], &[(20, 1.0)]), None);
    }

    #[test]
    fn shortened_steps() {
        assert_eq!(point_steps(1000, 1000, Some(1e9), 30.0), 1000);
        // 1e6 muscles at 1e6 muscle-steps/s, 30 s: 30 steps, raised to the floor
        assert_eq!(
            point_steps(1000, 1_000_000, Some(1e6), 30.0),
            MIN_SWEEP_STEPS
        );
        assert_eq!(point_steps(1000, 1_000_000, Some(1e8), 30.0), 1000);
        assert_eq!(point_steps(1000, 1_000_000, Some(1e7), 30.0), 300);
        assert_eq!(point_steps(1000, 1_000_000, Some(1e6), 0.0), 1000);
    }
}
