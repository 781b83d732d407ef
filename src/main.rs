//! `hillbatch`: evaluate many Hill-type muscle models at once, from the
//! command line. The subcommands live in `src/cli/`.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::quiet_vulkan_runtime_dir();
    let args = cli::parse();
    match cli::dispatch(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
