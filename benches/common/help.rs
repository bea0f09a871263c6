//! `--help` for the bench harnesses. Cargo passes arguments of its own to a harness (`--bench`),
//! so the harnesses pass over what they do not know; `--help` (or `-h`) prints what they do
//! take and ends the process before anything is measured.

/// Prints `usage` and exits 0 when the command line asks for help.
pub fn exit_if_asked(usage: &str) {
    if std::env::args().skip(1).any(|a| a == "--help" || a == "-h") {
        print!("{usage}");
        std::process::exit(0);
    }
}
