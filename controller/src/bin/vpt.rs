//! `vpt`: the park shuttle's command (see `vpt --help`).

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = controller::cli::Cli::parse();
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    match controller::cli::run(cli, &mut stdin.lock(), &mut stdout.lock()) {
        Ok(code) => code,
        Err(e) => {
            // Not `eprintln!`, which panics when stderr is a closed pipe (`vpt ... 2>&1 |
            // head -1`): the error is then lost, and the exit status still says it.
            let _ = writeln!(std::io::stderr(), "vpt: {e}");
            ExitCode::from(1)
        }
    }
}
