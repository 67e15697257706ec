//! `rotordx` — the command-line front end. It only parses arguments, calls one library
//! function per subcommand and prints; all the work lives in the `rotordx` library.

#![forbid(unsafe_code)]

mod cli;

/// mimalloc instead of glibc's allocator: a twin keeps its records in memory while each
/// signal allocates and frees its buffers, and under glibc the freed space around the kept
/// records was never reused, so the process grew by about 250 KB a signal (517 MiB for a
/// 2,000-signal twin) with about 3 MB live (valgrind massif).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(e.exit_code())
        }
    }
}
