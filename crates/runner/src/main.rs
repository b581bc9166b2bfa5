//! The `grdf` command: see `grdf --help`.

fn main() {
    std::process::exit(runner::cli::main());
}
