//! `hillbatch`: evaluate many Hill-type muscle models at once, from the
//! command line. The subcommands live in `src/cli/`.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    // before anything compiled for this build's CPU level runs
    if let Some(why) = hillbatch::backend::cpu::cpu_check() {
        eprintln!("error: {why}");
        return ExitCode::FAILURE;
    }
    run()
}

#[inline(never)]
fn run() -> ExitCode {
    cli::quiet_vulkan_runtime_dir();
    let args = cli::parse();
    let result = cli::dispatch(args);
    if std::env::var_os("HILLBATCH_ADAPTER_REQUESTS").is_some() {
        // checked by tests: one GPU context per command
        eprintln!(
            "adapter requests: {}",
            hillbatch::backend::gpu::adapter_requests()
        );
    }
    cli::report_peak_if_asked();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            let mut last = e.to_string();
            for cause in e.chain().skip(1) {
                let msg = cause.to_string();
                // some errors already print their cause in their message
                if !last.contains(&msg) {
                    eprintln!("  caused by: {msg}");
                }
                last = msg;
            }
            ExitCode::FAILURE
        }
    }
}
