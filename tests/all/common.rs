//! Shared helpers: the three backends, one test body per backend.

use hillbatch::backend::{cpu::CpuBackend, gpu::GpuBackend, Backend};
use std::sync::{Mutex, OnceLock};

/// Name of the opt-out variable for machines with no GPU adapter at all.
pub const SKIP_GPU: &str = "HILLBATCH_SKIP_GPU";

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
                if std::env::var(SKIP_GPU).as_deref() == Ok("1") {
                    eprintln!("\n!!!!! GPU TESTS SKIPPED: no adapter ({e}); {SKIP_GPU}=1 is set !!!!!\n");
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
            Some(f(&mut b))
        }
        None => {
            eprintln!("!!!!! GPU TEST BODY SKIPPED ({SKIP_GPU}=1) !!!!!");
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

/// Runs `f` once per backend (cpu-f64, cpu-f32, gpu).
pub fn each_backend(mut f: impl FnMut(&str, &mut dyn Backend)) {
    f("cpu-f64", &mut CpuBackend::<f64>::new());
    f("cpu-f32", &mut CpuBackend::<f32>::new());
    with_gpu(|b| f("gpu", b));
}
