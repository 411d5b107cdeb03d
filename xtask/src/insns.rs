//! Instructions per call of a firmware function under QEMU: the TCG plugin in
//! `xtask/plugin/insn_window.c`, built here with the host's C compiler, counts the
//! instructions from the function's entry to the return site of each of its calls
//! (`bl FUNCTION` in the image; the measured functions are not inlined, and called from one
//! place each).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::size::output;

/// The plugin, compiled into `out` (`CC`, else `cc`).
pub fn plugin(r: &Path, out: &Path) -> Result<PathBuf, String> {
    let so = out.join("libinsn_window.so");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    output(
        Command::new(cc)
            .args([
                "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", "-o",
            ])
            .arg(&so)
            .arg(r.join("xtask/plugin/insn_window.c")),
    )?;
    Ok(so)
}

/// The instructions of every call of `function` in `elf`, run on QEMU's `machine` and
/// `cpu` with the plugin `so`, in the order of the calls.
pub fn per_call(
    so: &Path,
    [machine, cpu]: [&str; 2],
    elf: &Path,
    function: &str,
) -> Result<Vec<u64>, String> {
    let start = entry(elf, function)?;
    let ends = return_sites(elf, function)?;
    let mut spec = format!("{},start={start:#x}", so.display());
    for e in &ends {
        spec += &format!(",end={e:#x}");
    }
    let run = Command::new("qemu-system-arm")
        .args(["-M", machine, "-cpu", cpu, "-nographic"])
        .args(["-semihosting-config", "enable=on,target=native"])
        .args(["-plugin", &spec, "-d", "plugin", "-kernel"])
        .arg(elf)
        .output()
        .map_err(|e| format!("qemu-system-arm: {e}"))?;
    // The plugin writes to QEMU's log, stderr.
    let log = String::from_utf8_lossy(&run.stderr);
    let counts = log
        .lines()
        .find_map(|l| l.strip_prefix("insn_window: "))
        .and_then(|l| l.split(" counts").nth(1))
        .ok_or(format!("{function}: no counts from the plugin in {log}"))?;
    counts
        .split_whitespace()
        .map(|w| w.parse().map_err(|e| format!("{function}: {w}: {e}")))
        .collect()
}

/// The address of `function`'s symbol in `elf` (its Thumb bit cleared).
fn entry(elf: &Path, function: &str) -> Result<u64, String> {
    let nm = output(Command::new("arm-none-eabi-nm").arg(elf))?;
    nm.lines()
        .find_map(|l| {
            let mut f = l.split_whitespace();
            let (address, _, name) = (f.next()?, f.next()?, f.next()?);
            (name == function).then(|| u64::from_str_radix(address, 16).ok())?
        })
        .map(|a| a & !1)
        .ok_or(format!("{function}: no such symbol in {}", elf.display()))
}

/// The return sites of `function`'s calls in `elf`: the address after each `bl` to it.
fn return_sites(elf: &Path, function: &str) -> Result<Vec<u64>, String> {
    let dis = output(Command::new("arm-none-eabi-objdump").arg("-d").arg(elf))?;
    let target = format!("<{function}>");
    let sites: Vec<u64> = dis
        .lines()
        .filter(|l| l.contains("\tbl\t") && l.trim_end().ends_with(&target))
        .filter_map(|l| u64::from_str_radix(l.split(':').next()?.trim(), 16).ok())
        // A 32-bit `bl`: the call returns 4 bytes on.
        .map(|a| a + 4)
        .collect();
    if sites.is_empty() {
        return Err(format!(
            "{function}: no `bl {function}` in {} (is it inlined?)",
            elf.display()
        ));
    }
    Ok(sites)
}
