//! The `poekin` command-line tool; see `poekin --help`.

fn main() -> std::process::ExitCode {
    poekin::cli::main()
}
