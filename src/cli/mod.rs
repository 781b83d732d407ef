//! The command line: argument definitions and one module per subcommand.

/// `println!` to stdout that ends the program quietly when stdout is a closed
/// pipe (`hillbatch curves ... | head`) instead of panicking.
macro_rules! outln {
    () => { $crate::cli::emit(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::cli::emit(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `print!` to stdout, as [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => { $crate::cli::emit(format_args!($($arg)*)) };
}

mod bench;
mod chain;
mod curves;
mod demo;
mod import;
mod info;
mod merge;
mod models;
mod montecarlo;
mod plot;
mod run;
mod shader;

use anyhow::Result;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};
use hillbatch::backend::{Backend, Progress};
use hillbatch::{BackendKind, Population, Protocol, Results};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;
use std::time::Duration;

/// Evaluate thousands to millions of Hill-type muscle models at once, on the
/// GPU (wgpu) or the CPU.
#[derive(Debug, Parser)]
#[command(name = "hillbatch", version, about, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Which backend to run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// A hardware GPU, else the software GPU adapter, else cpu-f32.
    Auto,
    /// Scalar f64 reference on the CPU.
    CpuF64,
    /// Multi-threaded f32 on the CPU.
    CpuF32,
    /// wgpu compute (any adapter, software included).
    Gpu,
}

impl From<BackendArg> for BackendKind {
    fn from(b: BackendArg) -> Self {
        match b {
            BackendArg::Auto => BackendKind::Auto,
            BackendArg::CpuF64 => BackendKind::CpuF64,
            BackendArg::CpuF32 => BackendKind::CpuF32,
            BackendArg::Gpu => BackendKind::Gpu,
        }
    }
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a spec file (TOML) and print a summary; write results with --out.
    Run(run::Args),
    /// Print a model's normalised curve as CSV (`x,y`).
    Curves(curves::Args),
    /// Benchmark backends on the model's workload (W-mujoco for mujoco, W-lifemod-pid for lifemod-pid, W1 otherwise) against cpu-f64.
    Bench(bench::Args),
    /// Show the GPU adapters wgpu sees and the CPU.
    Info,
    /// List the models, or describe one (parameters, states, channels, curves).
    Models(models::Args),
    /// Run 100 000 gastrocnemius-like twitches and print their statistics.
    Demo(demo::Args),
    /// Import the muscles of an OpenSim model (.osim) and show their parameters.
    Import(import::Args),
    /// Run a spec (any model, or the gunther2012-chain) and plot channels vs time as PNG.
    Plot(plot::Args),
    /// Monte Carlo parameter-uncertainty study: a spec with [montecarlo] and [distributions].
    Montecarlo(montecarlo::Args),
    /// Merge the shard (or merged) results (state.bin) of one Monte Carlo study.
    Merge(merge::Args),
    /// Print a model's WGSL generated from its Rust (the tracer; issue 25).
    Shader(shader::Args),
}

/// Parses the command line; `run --help` lists the model ids.
pub fn parse() -> Cli {
    let ids = hillbatch::model::MODEL_IDS.join(", ");
    let cmd = Cli::command()
        .mut_subcommand("run", |c| {
            c.after_help(format!(
                "Models (the spec's `model` key): {ids}, {chain} (its own engine)\n\
                 See `hillbatch models ID` for a model's parameters, states and channels,\n\
                 and the `hillbatch::spec` docs or examples/*.toml for the spec format.",
                chain = hillbatch::chain::CHAIN_ID
            ))
        })
        .mut_subcommand("curves", |c| {
            c.after_help(format!(
                "Models: {ids}\nSee `hillbatch models ID` for its curve names and parameters."
            ))
        })
        .mut_subcommand("bench", |c| c.after_help(format!("Models: {ids}")));
    let matches = match cmd.try_get_matches() {
        Ok(m) => m,
        Err(e) => {
            report_peak_if_asked();
            e.exit()
        }
    };
    match Cli::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => {
            report_peak_if_asked();
            e.exit()
        }
    }
}

/// Test hook (tests/all/hostile_suite.rs): with `HILLBATCH_REPORT_PEAK=1`,
/// prints this process's peak resident memory (`VmHWM` of
/// /proc/self/status, which counts this program only, not the image of the
/// process that started it) as `hillbatch peak resident: N KiB` on stderr.
pub fn report_peak_if_asked() {
    if std::env::var("HILLBATCH_REPORT_PEAK").as_deref() != Ok("1") {
        return;
    }
    let kib = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))?
                .split_whitespace()
                .nth(1)?
                .parse::<u64>()
                .ok()
        });
    match kib {
        Some(k) => eprintln!("hillbatch peak resident: {k} KiB"),
        None => eprintln!("hillbatch peak resident: unknown"),
    }
}

/// Writes to stdout and flushes; a closed pipe ends the program with success,
/// any other write error with failure.
pub fn emit(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    if let Err(e) = o.write_fmt(args).and_then(|()| o.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to stdout: {e}");
        std::process::exit(1);
    }
}

/// Runs the chosen subcommand.
pub fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => run::main(a),
        Command::Curves(a) => curves::main(a),
        Command::Bench(a) => bench::main(a),
        Command::Info => info::main(),
        Command::Models(a) => models::main(a),
        Command::Demo(a) => demo::main(a),
        Command::Import(a) => import::main(a),
        Command::Plot(a) => plot::main(a),
        Command::Montecarlo(a) => montecarlo::main(a),
        Command::Merge(a) => merge::main(a),
        Command::Shader(a) => shader::main(a),
    }
}

/// Points `XDG_RUNTIME_DIR` at a private 0700 directory under the temp dir
/// when it is unset (silences a harmless Vulkan loader warning).
pub fn quiet_vulkan_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    let user = std::env::var("USER").unwrap_or_else(|_| "user".into());
    let dir: PathBuf = std::env::temp_dir().join(format!("hillbatch-xdg-{user}"));
    if std::fs::create_dir_all(&dir).is_err() {
        return;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        if std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_err() {
            return;
        }
    }
    // single-threaded here: called first thing in main
    std::env::set_var("XDG_RUNTIME_DIR", &dir);
}

/// The last of SIGINT, SIGTERM and SIGHUP this process received (SIGINT
/// until one arrives).
static LAST_SIGNAL: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(2);

#[cfg(unix)]
extern "C" fn forward_to_sigint(sig: libc::c_int) {
    // async-signal-safe: an atomic store and raise()
    LAST_SIGNAL.store(sig, std::sync::atomic::Ordering::SeqCst);
    unsafe {
        libc::raise(libc::SIGINT);
    }
}

/// Installs `handler` for Ctrl-C (SIGINT), and makes SIGTERM and SIGHUP (what
/// Slurm sends at wall-time and on preemption, and a closed terminal) act as
/// Ctrl-C: each is recorded ([`interrupt_status`]) and forwarded as SIGINT.
pub fn on_interrupt(handler: impl FnMut() + Send + 'static) {
    let _ = ctrlc::set_handler(handler);
    #[cfg(unix)]
    unsafe {
        let f = forward_to_sigint as extern "C" fn(libc::c_int) as libc::sighandler_t;
        libc::signal(libc::SIGTERM, f);
        libc::signal(libc::SIGHUP, f);
    }
}

/// The exit status of a process ended by the last interrupting signal:
/// 128 + its number (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP).
pub fn interrupt_status() -> i32 {
    128 + LAST_SIGNAL.load(std::sync::atomic::Ordering::SeqCst)
}

/// The name of the last interrupting signal, for messages.
pub fn interrupt_name() -> &'static str {
    match LAST_SIGNAL.load(std::sync::atomic::Ordering::SeqCst) {
        15 => "SIGTERM",
        1 => "SIGHUP",
        _ => "Ctrl-C",
    }
}

/// Installs an interrupt handler ([`on_interrupt`]: Ctrl-C, SIGTERM, SIGHUP)
/// that removes the partial output files of this process (see
/// `hillbatch::atomic`) and exits at once with 128 + the signal's number.
pub fn interrupt_removes_partial_files() {
    on_interrupt(|| {
        let k = hillbatch::atomic::remove_partial_files();
        let sig = interrupt_name();
        if k > 0 {
            eprintln!(
                "\ninterrupted ({sig}): removed {k} partial output file(s); nothing was written"
            );
        } else {
            eprintln!("\ninterrupted ({sig})");
        }
        std::process::exit(interrupt_status());
    });
}

/// Opens a backend; also returns why it was chosen.
pub fn open_backend(kind: BackendArg) -> Result<(Box<dyn Backend>, String)> {
    Ok(hillbatch::backend::open(kind.into())?.into_parts())
}

/// Runs with a progress bar on stderr that appears only once the run has
/// lasted more than 1 s.
pub fn run_with_bar(b: &mut dyn Backend, pop: &Population, proto: &Protocol) -> Result<Results> {
    let bar = ProgressBar::with_draw_target(Some(pop.len() as u64), ProgressDrawTarget::hidden());
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} muscles {msg}",
    ) {
        bar.set_style(style);
    }
    let (tx, rx) = std::sync::mpsc::channel::<()>();
    let res = std::thread::scope(|s| {
        let shower = bar.clone();
        s.spawn(move || {
            // reveal the bar after 1 s, unless the run has ended
            if let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                rx.recv_timeout(Duration::from_secs(1))
            {
                shower.set_draw_target(ProgressDrawTarget::stderr());
                shower.enable_steady_tick(Duration::from_millis(200));
            }
        });
        let cb = |done: usize, _total: usize| bar.set_position(done as u64);
        let progress: Progress = &cb;
        let r = b.run_with_progress(pop, proto, progress);
        let _ = tx.send(());
        r
    });
    bar.finish_and_clear();
    Ok(res?)
}

/// Mean and (sample) standard deviation of the finite values.
pub fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64
    } else {
        0.0
    };
    (m, var.sqrt())
}

/// Percentile `p` in [0, 100] of sorted finite values, linear between ranks.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let r = (p / 100.0) * (sorted.len() - 1) as f64;
    let lo = r.floor() as usize;
    let hi = r.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (r - lo as f64)
}
