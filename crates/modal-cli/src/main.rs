//! The `modalspace` binary: a thin `main` over [`modal_cli::run`].

fn main() {
    std::process::exit(modal_cli::run(std::env::args_os()));
}
