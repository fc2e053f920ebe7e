//! `vpt`: the park shuttle's command (see `vpt --help`).

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = controller::cli::Cli::parse();
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    match controller::cli::run(cli, &mut stdin.lock(), &mut stdout.lock()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("vpt: {e}");
            ExitCode::from(1)
        }
    }
}
