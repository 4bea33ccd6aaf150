//! The floatsim binary: parse the command line, run it, print the error chain.

mod cli;

use clap::Parser;

fn main() {
    // Mesa's llvmpipe rasterizes on a thread pool by default; one run per core is faster
    // (5 vs 8 ms a frame here) and keeps each run on one thread, as `reproduce` assumes.
    if std::env::var_os("LP_NUM_THREADS").is_none() {
        std::env::set_var("LP_NUM_THREADS", "0");
    }
    let cli = cli::Cli::parse();
    if let Err(err) = cli::run(cli) {
        if let Some(code) = err.downcast_ref::<cli::ExitCode>() {
            // The message was printed where the code was chosen.
            std::process::exit(code.0);
        }
        eprintln!("floatsim: error: {err}");
        for cause in err.chain().skip(1) {
            eprintln!("  caused by: {cause}");
        }
        std::process::exit(1);
    }
}
