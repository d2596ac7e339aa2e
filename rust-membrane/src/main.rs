//! `capsule`: the command-line tool (check, mesh, run).

mod cli;

fn main() {
    eprintln!("capsule: not built yet");
    std::process::exit(2);
}
