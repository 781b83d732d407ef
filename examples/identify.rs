//! Parameter identification with a session: a noisy force trace from a
//! martins1998 muscle with known F0, L0, tau_rise and tau_fall (fixed seed),
//! then 64 L-BFGS restarts (argmin) in ONE batch recover them.
//!
//! `cargo run --release --example identify [-- --backend cpu-f64|cpu-f32|gpu|auto]`
//! (default `auto`: the GPU if an adapter opens, else cpu-f64).

use hillbatch::session::identify::{identify, IdentifyConfig, NAMES};
use hillbatch::BackendKind;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let backend: BackendKind = match args.iter().position(|a| a == "--backend") {
        Some(i) => args
            .get(i + 1)
            .map(|s| s.as_str())
            .unwrap_or("auto")
            .parse()?,
        None => BackendKind::Auto,
    };
    let cfg = IdentifyConfig {
        backend,
        ..IdentifyConfig::default()
    };
    println!(
        "martins1998, {} s sine stretch under a pulse train, noise {:.0} % of peak (seed {}), {} restarts in one batch",
        cfg.duration,
        cfg.noise * 100.0,
        cfg.seed,
        cfg.restarts
    );
    let r = identify(&cfg)?;
    println!(
        "backend {}: {} batched calls, {:.2} s, best cost {:.3e}, {} of {} restarts within 1 % of it",
        r.backend, r.calls, r.seconds, r.cost, r.converged, cfg.restarts
    );
    println!(
        "{:<10} {:>12} {:>12} {:>10}",
        "parameter", "truth", "recovered", "rel. error"
    );
    for (q, name) in NAMES.iter().enumerate() {
        println!(
            "{:<10} {:>12.6} {:>12.6} {:>+9.3}%",
            name,
            r.truth[q],
            r.recovered[q],
            100.0 * r.rel_err[q]
        );
    }
    Ok(())
}
