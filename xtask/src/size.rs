//! `cargo xtask size-report`: flash, RAM, stack and state of both firmware examples,
//! measured: `arm-none-eabi-size` of the release images (flash = text + data, static
//! RAM = data + bss) and the firmware's own report under QEMU (painted-stack high-water
//! mark, simulator object size). Written to `size-report.md` in the cargo target directory
//! (`target/`, or `CARGO_TARGET_DIR`) and printed.
//!
//! With `--insns` it also counts the instructions per call of the firmware's measured entry
//! points under QEMU (`crate::insns`, its plugin built with the host's C compiler): the Rust
//! firmware's `thesis_pdm_posture` (one F.2.2 posture, f32) and `pdm_step_fitted` (one
//! nonlinear PDM posture, warm, in a simulator sized for the model), and the C firmware's
//! `pdm_step` (the same posture through the C ABI) and `muscle_step` (one 20 ms FES period).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::root;

pub(crate) fn output(cmd: &mut Command) -> Result<String, String> {
    let o = cmd.output().map_err(|e| format!("{cmd:?}: {e}"))?;
    if !o.status.success() {
        return Err(format!(
            "{cmd:?} failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ));
    }
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}

fn sizes(elf: &Path) -> Result<(u64, u64, u64), String> {
    let out = output(Command::new("arm-none-eabi-size").arg(elf))?;
    let line = out.lines().nth(1).ok_or("no size line")?;
    let v: Vec<u64> = line
        .split_whitespace()
        .take(3)
        .map(|x| x.parse().unwrap_or(0))
        .collect();
    Ok((v[0], v[1], v[2]))
}

fn qemu_report(elf: &Path, key: &str) -> Result<String, String> {
    let out = output(
        Command::new("timeout")
            .args([
                "120",
                "qemu-system-arm",
                "-machine",
                "mps2-an386",
                "-cpu",
                "cortex-m4",
                "-nographic",
                "-semihosting-config",
                "enable=on,target=native",
                "-kernel",
            ])
            .arg(elf),
    )?;
    out.lines()
        .find_map(|l| l.strip_prefix(key))
        .map(|s| s.trim().to_string())
        .ok_or(format!("{key} missing"))
}

/// Instructions per call of `function` in `elf`, over every call of the firmware's run:
/// the smallest, the median and the largest call, and the number of calls (the tool
/// prints each call's count after `per-window`). The largest is what a control period
/// must allow.
struct PerCall {
    min: u64,
    median: u64,
    max: u64,
    calls: usize,
}

/// QEMU's board and core for a Cortex-M4F image, and for a Cortex-M0 one (`mps2-an385`'s
/// Cortex-M3 runs ARMv6-M code as it is: the instructions counted are the M0's).
const M4F: [&str; 2] = ["mps2-an386", "cortex-m4"];
const M0: [&str; 2] = ["mps2-an385", "cortex-m3"];

fn instructions_per_call(
    so: &Path,
    board: [&str; 2],
    elf: &Path,
    function: &str,
) -> Result<PerCall, String> {
    let mut per = crate::insns::per_call(so, board, elf, function)?;
    per.sort_unstable();
    let (Some(&min), Some(&max)) = (per.first(), per.last()) else {
        return Err(format!("{function}: never called"));
    };
    Ok(PerCall {
        min,
        median: per[per.len() / 2],
        max,
        calls: per.len(),
    })
}

/// The C ABI's static library for the firmware (`single,small`, no std) built for
/// `target`; its path.
fn c_library(r: &Path, target: &str) -> Result<PathBuf, String> {
    output(
        Command::new("cargo")
            .args(["build", "--release", "--locked", "-p", "tendon-capi"])
            .args(["--no-default-features", "--features", "single,small"])
            .args(["--target", target])
            .current_dir(r),
    )?;
    Ok(crate::cargo_target(r).join(format!("{target}/release/libtendon.a")))
}

/// The C firmware for the Cortex-M0 (built by CMake with the toolchain file, against the
/// C ABI's `thumbv6m-none-eabi` library); its path.
fn cortex_m0_firmware(r: &Path) -> Result<PathBuf, String> {
    let library = c_library(r, "thumbv6m-none-eabi")?;
    let c = r.join("examples/firmware-cortex-m/c");
    let build = out_dir(r)?.join("size-report-cortex-m0");
    output(
        Command::new("cmake")
            .arg("-S")
            .arg(&c)
            .arg("-B")
            .arg(&build)
            .arg(format!(
                "-DCMAKE_TOOLCHAIN_FILE={}",
                c.join("arm-none-eabi.cmake").display()
            ))
            .arg("-DTENDON_CPU=cortex-m0")
            .arg(format!("-DTENDON_LIB={}", library.display())),
    )?;
    output(Command::new("cmake").arg("--build").arg(&build))?;
    Ok(build.join("tendon-firmware-c.elf"))
}

/// Where the report and its firmware images go: the workspace's cargo target directory
/// (`CARGO_TARGET_DIR` when set), made if it is not there yet.
fn out_dir(r: &Path) -> Result<PathBuf, String> {
    let out = crate::cargo_target(r);
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    Ok(out)
}

pub fn run(args: &[String]) -> Result<(), String> {
    let r = root();
    let fw = r.join("examples/firmware-cortex-m");
    output(
        Command::new("cargo")
            .args(["build", "--release", "--locked"])
            .current_dir(fw.join("rust")),
    )?;
    let m4_library = c_library(&r, "thumbv7em-none-eabihf")?;
    let out = out_dir(&r)?;
    let c_elf = out.join("tendon-firmware-c.elf");
    let controller_elf = out.join("tendon-controller.elf");
    output(
        Command::new("make")
            .arg("-C")
            .arg(fw.join("c"))
            .arg(format!("TENDON_LIB={}", m4_library.display()))
            .arg(format!("OUT={}", c_elf.display()))
            .arg(format!("CONTROLLER={}", controller_elf.display()))
            .arg("-B"),
    )?;
    let rust_elf =
        crate::cargo_target(&fw.join("rust")).join("thumbv7em-none-eabihf/release/tendon-firmware");
    let mut md = String::from("| firmware (Cortex-M4F, release) | flash (text + data) | static RAM (data + bss) | stack high-water | simulator state |\n|---|---|---|---|---|\n");
    for (label, elf) in [
        ("Rust (cortex-m-rt, core direct)", &rust_elf),
        ("C (newlib, C ABI static library)", &c_elf),
    ] {
        let (text, data, bss) = sizes(elf)?;
        let stack = qemu_report(elf, "stack_high_water_bytes=")?;
        let state = qemu_report(elf, "simulator_state_bytes=")?;
        md += &format!(
            "| {label} | {} B | {} B | {stack} B | {state} B |\n",
            text + data,
            data + bss
        );
    }
    md += &format!(
        "\nThe C firmware's stack: {} B for init (its deepest call), {} B for its 25 steps (each painted afresh).\n",
        qemu_report(&c_elf, "stack_init_bytes=")?,
        qemu_report(&c_elf, "stack_step_bytes=")?
    );
    md += "\nf32; model: ECRL to two tendons (a Thelen muscle, two Thelen tendons, two joints). Capacities: the Rust firmware's FES simulator 16 nodes, 24 elements, 6 joints; the C ABI's small build (`--features single,small`) 8 nodes, 8 elements, 2 joints; `cargo xtask size-report`.\n";
    if args.iter().any(|a| a == "--insns") {
        let so = crate::insns::plugin(&r, &out)?;
        let m0_elf = cortex_m0_firmware(&r)?;
        md += "\n| entry point (Cortex-M4F, f32, QEMU mps2-an386) | instructions: least call | median | worst call | calls |\n|---|---|---|---|---|\n";
        for (label, board, elf, function) in [
            ("thesis PDM posture (F.2.2, two-pass linear solve), Rust firmware", M4F, &rust_elf, "thesis_pdm_posture"),
            ("nonlinear PDM posture, warm-started (C firmware, `tendon_set_joint_angle` + `tendon_step`)", M4F, &c_elf, "pdm_step"),
            ("the same posture, Rust firmware, simulator sized for the model (8 nodes, 8 elements, 2 joints)", M4F, &rust_elf, "pdm_step_fitted"),
            ("muscle-driven FES period, 20 ms (C firmware, stimulation + angle + step)", M4F, &c_elf, "muscle_step"),
            ("the same period allowed one equilibrium solve per step (`max_fiber_substeps = 1`)", M4F, &c_elf, "muscle_step_one_solve"),
            ("full check of the model's constants (`tendon_check_constants`, C firmware, ECRL model)", M4F, &c_elf, "check_model_constants"),
            ("closed-loop FES control period, 20 ms (C controller: model inverse, at most 4 trial steps and a re-step)", M4F, &controller_elf, "control_period"),
            ("Cortex-M0 (thumbv6m-none-eabi, software floats, QEMU mps2-an385): the nonlinear PDM posture (C firmware)", M0, &m0_elf, "pdm_step"),
            ("Cortex-M0: the FES period, 20 ms", M0, &m0_elf, "muscle_step"),
            ("Cortex-M0: the FES period, one solve per step", M0, &m0_elf, "muscle_step_one_solve"),
        ] {
            let c = instructions_per_call(&so, board, elf, function)?;
            md += &format!(
                "| {label} | {} | {} | {} | {} |\n",
                c.min, c.median, c.max, c.calls
            );
        }
        md += "\n`cargo xtask size-report --insns` (QEMU's TCG plugin `xtask/plugin/insn_window.c`: each call from the function's entry to its return site).\n";
    }
    std::fs::write(out.join("size-report.md"), &md).map_err(|e| e.to_string())?;
    print!("{md}");
    Ok(())
}
