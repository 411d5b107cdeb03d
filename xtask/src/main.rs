//! Project tasks: `cargo xtask <task>`:
//! - `embedded`: no_std builds (Cortex-M4F, Cortex-M0) of the core, the C ABI and the Rust
//!   firmware, and the core's embedded dependency check;
//! - `fmu [--model FILE.toml] [--identifier ID] [--platforms host|all]`: the FMI 2.0 and 3.0
//!   co-simulation FMUs under `target/fmu/`, with a binary for each platform it can build;
//! - `header [--check]`: the C header from cbindgen (or check the committed one);
//! - `capi-install --prefix DIR`: the C library, header, pkg-config and CMake files;
//! - `size-report [--insns]`: flash, RAM, stack and state of the firmware, and
//!   with `--insns` Cortex-M4F instructions per call of its measured entry points
//!   (target/size-report.md).

mod capi;
mod embedded;
mod fmu;
mod insns;
mod size;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The repository's root (the workspace this task belongs to).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Where cargo, run from the workspace at `workspace`, puts its builds: `CARGO_TARGET_DIR`
/// when set (a relative one from `workspace`, where the tasks run cargo), else
/// `workspace/target`. Every built file a task reads is found here, so that it never
/// packages an older build left in `target/` by another setting.
fn cargo_target(workspace: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) if !dir.is_empty() => workspace.join(dir),
        _ => workspace.join("target"),
    }
}

fn main() -> ExitCode {
    let task = std::env::args().nth(1).unwrap_or_default();
    let ok = match task.as_str() {
        "size-report" => match size::run(&std::env::args().skip(2).collect::<Vec<_>>()) {
            Ok(()) => true,
            Err(e) => {
                eprintln!("xtask size-report: {e}");
                false
            }
        },
        "embedded" => match embedded::run() {
            Ok(()) => true,
            Err(e) => {
                eprintln!("xtask embedded: {e}");
                false
            }
        },
        "header" | "capi-install" => {
            let args: Vec<String> = std::env::args().skip(2).collect();
            match if task == "header" {
                capi::header(&args)
            } else {
                capi::install(&args)
            } {
                Ok(()) => true,
                Err(e) => {
                    eprintln!("xtask {task}: {e}");
                    false
                }
            }
        }
        "fmu" => match fmu::run_task(&std::env::args().skip(2).collect::<Vec<_>>()) {
            Ok(()) => true,
            Err(e) => {
                eprintln!("xtask fmu: {e}");
                false
            }
        },
        _ => {
            eprintln!("usage: cargo xtask embedded | fmu [--model FILE.toml] [--platforms host|all] | header [--check] | capi-install --prefix DIR | size-report");
            false
        }
    };
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
