//! The `deltatwin` command line: parses arguments and calls the library. Nothing else lives here.

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
