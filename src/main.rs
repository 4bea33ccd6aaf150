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
        // Many of our messages already end with their cause's text ("...: No such file or
        // directory (os error 2)"); printing it again as "caused by" only adds noise.
        let mut shown = err.to_string();
        for cause in err.chain().skip(1) {
            let text = cause.to_string();
            if !shown.contains(&text) {
                eprintln!("  caused by: {text}");
            }
            shown = text;
        }
        std::process::exit(1);
    }
}
