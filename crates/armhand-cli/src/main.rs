//! `armhand`: see `armhand --help`.

fn main() -> std::process::ExitCode {
    armhand_cli::main_with_args(std::env::args_os())
}
