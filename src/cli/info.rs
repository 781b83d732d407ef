//! `hillbatch info`: the GPU adapters wgpu sees, and the CPU.

use anyhow::Result;

/// Runs the subcommand.
pub fn main() -> Result<()> {
    let adapters = hillbatch::backend::gpu::list_adapters();
    if adapters.is_empty() {
        outln!(
            "GPU adapters: none found (the gpu backend is unavailable; auto falls back to cpu-f32)"
        );
    } else {
        outln!("GPU adapters ({}):", adapters.len());
        for (k, a) in adapters.iter().enumerate() {
            let driver = if a.driver.is_empty() {
                String::new()
            } else {
                format!(", driver {}", a.driver)
            };
            outln!(
                "  [{k}] {} ({}, {}{driver})",
                a.name,
                a.backend,
                a.device_type
            );
        }
    }
    outln!("CPU: {}", hillbatch::backend::cpu::cpu_name());
    outln!("rayon threads: {}", rayon::current_num_threads());
    Ok(())
}
