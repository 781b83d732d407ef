#[test]
fn probe_limits() {
    std::env::set_var("XDG_RUNTIME_DIR", "/tmp/xdg");
    let g = hillbatch::backend::gpu::GpuBackend::new().unwrap();
    let l = g.context().device().limits();
    eprintln!("{} binding {} maxbuf {} wg {}", g.context().adapter_summary(), l.max_storage_buffer_binding_size, l.max_buffer_size, l.max_compute_workgroups_per_dimension);
}
