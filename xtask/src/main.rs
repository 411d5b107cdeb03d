//! Project tasks: `cargo xtask <task>`:
//! - `embedded`: the core builds for a Cortex-M4F with no std and no allocator;
//! - `fmu [--model FILE.toml]`: the FMI 2.0 and 3.0 co-simulation FMUs under `target/fmu/`;
//! - `header [--check]`: the C header from cbindgen (or check the committed one);
//! - `capi-install --prefix DIR`: the C library, header, pkg-config and CMake files.

mod capi;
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
        "header" | "capi-install" => {
            let args: Vec<String> = std::env::args().skip(2).collect();
            match if task == "header" { capi::header(&args) } else { capi::install(&args) } {
                Ok(()) => true,
                Err(e) => {
                    eprintln!("xtask {task}: {e}");
                    false
                }
            }
        }
        "fmu" => match fmu::run(&std::env::args().skip(2).collect::<Vec<_>>()) {
            Ok(()) => true,
            Err(e) => {
                eprintln!("xtask fmu: {e}");
                false
            }
        },
        _ => {
            eprintln!("usage: cargo xtask embedded | fmu [--model FILE.toml] | header [--check] | capi-install --prefix DIR");
            false
        }
    };
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
