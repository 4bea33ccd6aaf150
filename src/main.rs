//! The floatsim binary: parse the command line, run it, print the error chain.

mod cli;

use clap::Parser;

fn main() {
    let cli = cli::Cli::parse();
    if let Err(err) = cli::run(cli) {
        eprintln!("floatsim: error: {err}");
        for cause in err.chain().skip(1) {
            eprintln!("  caused by: {cause}");
        }
        let code = err.downcast_ref::<cli::ExitCode>().map_or(1, |c| c.0);
        std::process::exit(code);
    }
}
