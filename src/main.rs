//! The `poekin` command-line tool; see `poekin --help`. Its modules live in `src/cli/` and are
//! part of this binary only, not of the library's API.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
