//! The `lucent` command line: a thin layer over the library, one module per subcommand.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return command_line_error(e),
    };
    match cli.command.run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("lucent: error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Help and version go out as clap writes them; a usage error becomes lucent's one-line error
/// (what is wrong, and the fix), with clap's exit status 2.
fn command_line_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        let _ = e.print();
        return ExitCode::SUCCESS;
    }
    let text = e.render().to_string();
    let problem = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("the command line is not understood")
        .trim_start_matches("error: ");
    let tip = text
        .lines()
        .map(str::trim)
        .find_map(|l| l.strip_prefix("tip: "))
        .map_or(String::new(), |t| format!("{t}; or "));
    eprintln!("lucent: error: command line: {problem}; fix: {tip}see `lucent --help`");
    ExitCode::from(2)
}
