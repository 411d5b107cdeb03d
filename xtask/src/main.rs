//! Project tasks: `cargo xtask <task>`:
//! - `embedded`: the core builds for a Cortex-M4F with no std and no allocator;
//! - `fmu [--model FILE.toml]`: the FMI 2.0 and 3.0 co-simulation FMUs under `target/fmu/`.

mod fmu;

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
        "fmu" => match fmu::run(&std::env::args().skip(2).collect::<Vec<_>>()) {
            Ok(()) => true,
            Err(e) => {
                eprintln!("xtask fmu: {e}");
                false
            }
        },
        _ => {
            eprintln!("usage: cargo xtask embedded | cargo xtask fmu [--model FILE.toml]");
            false
        }
    };
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
