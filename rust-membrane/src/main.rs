//! `capsule`: the command-line tool (check, mesh, run).
fn main() {
    eprintln!("capsule: not built yet");
    std::process::exit(2);
}
