//! The floatsim binary: parse the command line, run it, print the error chain.

mod cli;

fn main() {
    // Mesa's llvmpipe rasterizes on a thread pool by default; one run per core is faster
    // (5 vs 8 ms a frame here) and keeps each run on one thread, as `reproduce` assumes.
    if std::env::var_os("LP_NUM_THREADS").is_none() {
        std::env::set_var("LP_NUM_THREADS", "0");
    }
    // A panic is a bug in floatsim, never the user's input: say so (the status stays Rust's 101).
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        cli::warn(format_args!(
            "floatsim: internal error (a bug in floatsim, not in your input; please report it with the command line):"
        ));
        default_hook(info);
    }));
    let cli = match cli::parse() {
        Ok(cli) => cli,
        // Help and version go to stdout (status 0), usage errors to stderr (status 2); a closed
        // or full stdout must not panic either.
        Err(e) => {
            if let Err(write) = e.print() {
                if write.kind() == std::io::ErrorKind::BrokenPipe {
                    std::process::exit(cli::CLOSED_PIPE);
                }
                cli::warn(format_args!(
                    "floatsim: error: cannot write to standard output: {write}"
                ));
                std::process::exit(1);
            }
            std::process::exit(e.exit_code());
        }
    };
    if let Err(err) = cli::run(cli) {
        if let Some(code) = err.downcast_ref::<cli::ExitCode>() {
            // The message was printed where the code was chosen.
            std::process::exit(code.0);
        }
        cli::warn(format_args!("floatsim: error: {err}"));
        // Many of our messages already end with their cause's text ("...: No such file or
        // directory (os error 2)"); printing it again as "caused by" only adds noise.
        let mut shown = err.to_string();
        for cause in err.chain().skip(1) {
            let text = cause.to_string();
            if !shown.contains(&text) {
                cli::warn(format_args!("  caused by: {text}"));
            }
            shown = text;
        }
        std::process::exit(1);
    }
}
