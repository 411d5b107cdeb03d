//! `cargo xtask embedded`: the no_std builds and their proofs.
//! - the core for `thumbv7em-none-eabihf` (with and without micromath) and
//!   `thumbv6m-none-eabi` (Cortex-M0, no FPU);
//! - the C ABI's static library, `no_std` and single precision, for both targets;
//! - the Rust firmware, which has no global allocator: it links only because nothing in it
//!   allocates; and with `panic-never` (release), which links only if no panic path remains;
//! - the core's dependency tree for the embedded target holds only allowed crates.

use std::path::Path;
use std::process::Command;

use crate::root;

fn cargo(args: &[&str], dir: &Path) -> Result<String, String> {
    eprintln!("xtask: cargo {}", args.join(" "));
    let o = Command::new("cargo")
        .args(args)
        .current_dir(dir)
        .output()
        .map_err(|e| e.to_string())?;
    if !o.status.success() {
        return Err(format!(
            "cargo {} failed:\n{}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr)
        ));
    }
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}

/// Crates the core may pull in on a microcontroller: itself, libm, and micromath (feature).
const ALLOWED: [&str; 3] = ["tendon-core", "libm", "micromath"];

pub fn run() -> Result<(), String> {
    let r = root();
    for target in ["thumbv7em-none-eabihf", "thumbv6m-none-eabi"] {
        cargo(
            &[
                "build",
                "--release",
                "--locked",
                "-p",
                "tendon-core",
                "--target",
                target,
            ],
            &r,
        )?;
        cargo(
            &[
                "build",
                "--release",
                "--locked",
                "-p",
                "tendon-core",
                "--features",
                "micromath",
                "--target",
                target,
            ],
            &r,
        )?;
        cargo(
            &[
                "build",
                "--release",
                "--locked",
                "-p",
                "tendon-capi",
                "--no-default-features",
                "--features",
                "single",
                "--target",
                target,
            ],
            &r,
        )?;
        let tree = cargo(
            &[
                "tree",
                "--locked",
                "-p",
                "tendon-core",
                "--features",
                "micromath",
                "--target",
                target,
                "-e",
                "normal",
                "--prefix",
                "none",
            ],
            &r,
        )?;
        for line in tree.lines() {
            let name = line.split_whitespace().next().unwrap_or("");
            if !name.is_empty() && !ALLOWED.contains(&name) {
                return Err(format!(
                    "the core depends on {name} for {target}; allowed: {ALLOWED:?}"
                ));
            }
        }
        eprintln!("xtask: {target}: core dependencies ⊆ {ALLOWED:?}");
    }
    let fw = r.join("examples/firmware-cortex-m/rust");
    cargo(&["build", "--release", "--locked"], &fw)?;
    eprintln!("xtask: the Rust firmware links with no global allocator");
    cargo(
        &[
            "build",
            "--release",
            "--locked",
            "--features",
            "panic-never",
        ],
        &fw,
    )?;
    eprintln!("xtask: the Rust firmware links with panic-never: no panic path is left in the core's simulator, solver or muscle");
    Ok(())
}
