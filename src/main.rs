//! The `serpens` command line; see `serpens --help`.

fn main() -> std::process::ExitCode {
    serpens_cli::main()
}
