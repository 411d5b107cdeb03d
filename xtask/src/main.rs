//! Project tasks: `cargo xtask <task>`. Packaging tasks (FMU, C headers) land with their
//! issues; for now it offers the embedded build check used by the test script.

use std::process::{Command, ExitCode};

fn run(cmd: &mut Command) -> bool {
    eprintln!("xtask: {cmd:?}");
    matches!(cmd.status(), Ok(s) if s.success())
}

fn main() -> ExitCode {
    let task = std::env::args().nth(1).unwrap_or_default();
    let ok = match task.as_str() {
        // The core must build for a Cortex-M4F with no std and no allocator.
        "embedded" => ["thumbv7em-none-eabihf"].iter().all(|t| {
            run(Command::new("cargo").args(["build", "--release", "-p", "tendon-core", "--target", t]))
                && run(Command::new("cargo").args(["build", "--release", "-p", "tendon-core", "--features", "micromath", "--target", t]))
        }),
        _ => {
            eprintln!("usage: cargo xtask embedded");
            false
        }
    };
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
