//! Shared helpers: the three backends, one test body per backend.

use hillbatch::backend::{cpu::CpuBackend, gpu::GpuBackend, Backend};
use std::sync::{Mutex, OnceLock};

/// Name of the opt-out variable for machines with no GPU adapter at all.
pub const SKIP_GPU: &str = "HILLBATCH_SKIP_GPU";

/// The tally of GPU legs: one line per leg, `run <test>` or `skipped <test>`,
/// appended by every test that runs (or skips) a GPU leg. scripts/test.sh
/// empties it before `cargo test` and prints the counts after it (and fails
/// in CI when a leg skipped).
pub fn gpu_tally_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("gpu_legs.txt")
}

/// Records one GPU leg in the tally; a skipped leg is also announced on the
/// process's stderr directly (not through `eprintln!`, which the harness
/// captures and hides for a passing test), so it shows in CI output.
pub fn record_gpu_leg(ran: bool, what: &str) {
    use std::io::Write;
    let test = std::thread::current()
        .name()
        .unwrap_or("(unnamed)")
        .to_string();
    let line = format!("{} {test}{what}\n", if ran { "run" } else { "skipped" });
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(gpu_tally_path())
    {
        let _ = f.write_all(line.as_bytes());
    }
    if !ran {
        let _ = writeln!(
            std::io::stderr(),
            "!!!!! GPU LEG SKIPPED in {test}{what} ({SKIP_GPU}=1, no adapter) !!!!!"
        );
    }
}

/// Whether the GPU may be skipped: `HILLBATCH_SKIP_GPU=1` is set and `err`
/// is the library's missing-adapter error (any other GPU failure is a test
/// failure, with or without the variable).
pub fn may_skip_gpu(err: &str) -> bool {
    std::env::var(SKIP_GPU).as_deref() == Ok("1") && err.contains("no GPU adapter found")
}

static GPU: OnceLock<Option<Mutex<GpuBackend>>> = OnceLock::new();

/// The context of the shared GPU backend (call inside `with_gpu`).
pub fn shared_gpu_context() -> std::sync::Arc<hillbatch::backend::gpu::GpuContext> {
    let g = GPU
        .get()
        .and_then(|g| g.as_ref())
        .expect("shared_gpu_context called outside with_gpu");
    let b = g.lock().unwrap_or_else(|p| p.into_inner());
    b.context().clone()
}

/// Runs `f` with the shared GPU backend. With no adapter this fails, unless
/// `HILLBATCH_SKIP_GPU=1`, and then it says loudly that it skipped.
pub fn with_gpu<R>(f: impl FnOnce(&mut dyn Backend) -> R) -> Option<R> {
    let g = GPU.get_or_init(|| {
        std::env::set_var("XDG_RUNTIME_DIR", xdg());
        match GpuBackend::new() {
            Ok(b) => Some(Mutex::new(b)),
            Err(e) => {
                // only a missing adapter may be skipped
                if matches!(e, hillbatch::Error::NoAdapter(_))
                    && std::env::var(SKIP_GPU).as_deref() == Ok("1")
                {
                    use std::io::Write;
                    let _ = writeln!(
                        std::io::stderr(),
                        "\n!!!!! GPU TESTS SKIPPED: no adapter ({e}); {SKIP_GPU}=1 is set !!!!!\n"
                    );
                    None
                } else {
                    panic!("no GPU adapter: {e}\n(install mesa-vulkan-drivers, or set {SKIP_GPU}=1 to skip GPU tests loudly)");
                }
            }
        }
    });
    match g {
        Some(m) => {
            // run on a backend sharing the context, so `f` may itself ask for the context
            let ctx = m
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .context()
                .clone();
            let mut b = GpuBackend::with_context(ctx);
            record_gpu_leg(true, "");
            Some(f(&mut b))
        }
        None => {
            record_gpu_leg(false, "");
            None
        }
    }
}

fn xdg() -> String {
    let d = std::env::temp_dir().join(format!("hillbatch-xdg-{}", unsafe_uid()));
    let _ = std::fs::create_dir_all(&d);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o700));
    }
    d.display().to_string()
}

fn unsafe_uid() -> String {
    std::env::var("USER").unwrap_or_else(|_| "user".into())
}

/// The reference of a parity body: the scalar cpu-f64 path (one muscle at a
/// time, `cpu-f64-scalar`). [`each_backend`]'s cpu-f64 leg runs the lanes
/// path, so a parity body's cpu-f64 leg compares two code paths, not a run
/// with a second run of itself.
pub fn parity_reference() -> CpuBackend<f64> {
    CpuBackend::<f64>::with_lanes(false)
}

/// Runs `f` once per backend (cpu-f64, cpu-f32, gpu).
pub fn each_backend(mut f: impl FnMut(&str, &mut dyn Backend)) {
    f("cpu-f64", &mut CpuBackend::<f64>::new());
    f("cpu-f32", &mut CpuBackend::<f32>::new());
    with_gpu(|b| f("gpu", b));
}
