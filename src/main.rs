//! The `gaitlab` command-line tool.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    let mut out = std::io::stdout().lock();
    match cli.command.run(&mut out) {
        // An interrupted study has written what was done (its manifest says `complete: false`);
        // exit as a process killed by SIGINT would, so that scripts notice.
        Ok(()) if gaitlab::study::interrupted() => {
            eprintln!("gaitlab: interrupted: the outputs hold the tasks that were done");
            ExitCode::from(130)
        }
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gaitlab: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
