//! The `modalspace` binary: a thin `main` over [`modal_cli::run`], with the
//! interrupt handler ([`modal_cli::handle_interrupts`]).

fn main() {
    modal_cli::handle_interrupts();
    std::process::exit(modal_cli::run(std::env::args_os()));
}
