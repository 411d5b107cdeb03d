//! The FMU on every platform it carries, run by a C importer that knows only the FMI
//! standards' function signatures (`fmu/harness/fmu_harness.c`): compiled for x86-64
//! Linux and run natively, for aarch64 Linux and run under qemu-user, for Windows with
//! mingw-w64 and run under Wine. Each run must give the x86-64 run's outputs to rounding,
//! step for step, and pass the harness's own checks (two instances in lock step agree bit
//! for bit; a state saved half-way replays the second half bit for bit). The Linux
//! binaries must need no glibc symbol newer than 2.17 (read back with `readelf`); the
//! macOS binaries, which cannot run here, must be Mach-O libraries for their CPUs that
//! export the FMI functions.

use std::io::Read;
use std::path::Path;
use std::process::Command;

use tendon_crosscheck::{need, root, run, scratch, Tool};

fn unzip(fmu: &Path, into: &Path) {
    let file = std::fs::File::open(fmu).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
    let mut archive = zip::ZipArchive::new(file).unwrap();
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let Some(name) = entry.enclosed_name() else {
            panic!("{}: an entry outside the archive", fmu.display())
        };
        let path = into.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        let mut data = Vec::new();
        entry.read_to_end(&mut data).unwrap();
        std::fs::write(&path, data).unwrap();
    }
}

/// The rows of a harness run: the names line, then one row of numbers per step.
fn rows(out: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = out.lines();
    let names = lines
        .next()
        .and_then(|l| l.strip_prefix("# "))
        .expect("the names line")
        .split(' ')
        .map(String::from)
        .collect();
    let values = lines
        .map(|l| {
            l.trim_end_matches('\r')
                .split(' ')
                .map(|x| x.parse().unwrap_or_else(|_| panic!("not a number: {x:?}")))
                .collect()
        })
        .collect();
    (names, values)
}

/// The same outputs to rounding: every value within 1e-12 of the reference's, relative
/// to the larger of its magnitude and 1.
fn same_to_rounding(what: &str, reference: &str, run: &str) {
    let (names, want) = rows(reference);
    let (other_names, got) = rows(run);
    assert_eq!(names, other_names, "{what}: the outputs' names");
    assert_eq!(want.len(), got.len(), "{what}: the number of steps");
    for (k, (w, g)) in want.iter().zip(&got).enumerate() {
        assert_eq!(w.len(), g.len(), "{what}: step {k}'s values");
        for ((name, a), b) in names.iter().zip(w).zip(g) {
            assert!(
                (a - b).abs() <= 1e-12 * a.abs().max(1.0),
                "{what}: {name} at step {k} is {b}, the x86-64 run's {a}"
            );
        }
    }
}

/// The highest `GLIBC_x.y` a Linux binary needs, from `readelf -V`'s version needs.
fn highest_glibc(binary: &Path) -> (u32, u32) {
    let out = run(Command::new("readelf").arg("-V").arg("--wide").arg(binary));
    out.split(|c: char| c.is_whitespace())
        .filter_map(|w| w.strip_prefix("GLIBC_"))
        .filter_map(|v| {
            let mut parts = v.split('.').map(|p| p.parse::<u32>().ok());
            Some((parts.next()??, parts.next().flatten().unwrap_or(0)))
        })
        .max()
        .unwrap_or_else(|| panic!("{}: no GLIBC version needed", binary.display()))
}

/// The names a Linux library exports (`nm -D --defined-only`), sorted.
fn linux_exports(binary: &Path) -> Vec<String> {
    let out = run(Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(binary));
    let mut names: Vec<String> = out
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2).map(str::to_string))
        .collect();
    names.sort();
    names
}

/// The names a Windows DLL exports, from the export table `objdump -p` prints (its
/// `[Ordinal/Name Pointer] Table` rows, `[   n] name`), sorted.
fn windows_exports(dll: &Path) -> Vec<String> {
    let out = run(Command::new("x86_64-w64-mingw32-objdump")
        .arg("-p")
        .arg(dll));
    let table = out
        .split("[Ordinal/Name Pointer] Table")
        .nth(1)
        .unwrap_or_else(|| panic!("{}: no export name table in {out}", dll.display()));
    let mut names: Vec<String> = table
        .lines()
        .skip(1)
        .map_while(|l| {
            let (index, name) = l.trim().strip_prefix('[')?.split_once(']')?;
            index.trim().parse::<u32>().ok()?;
            Some(name.trim().to_string())
        })
        .collect();
    names.sort();
    names
}

/// A Mach-O 64-bit library for `cpu` (`CPU_TYPE_X86_64` or `CPU_TYPE_ARM64`) whose
/// symbols include the FMI entry points (Mach-O prefixes C names with `_`).
fn check_mach_o(binary: &Path, cpu: u32) {
    let data = std::fs::read(binary).unwrap_or_else(|e| panic!("{}: {e}", binary.display()));
    let word = |i: usize| u32::from_le_bytes(data[i..i + 4].try_into().unwrap());
    assert_eq!(
        word(0),
        0xfeed_facf,
        "{}: Mach-O 64-bit magic",
        binary.display()
    );
    assert_eq!(word(4), cpu, "{}: CPU type", binary.display());
    assert_eq!(word(12), 6, "{}: MH_DYLIB", binary.display());
    for f in [
        &b"_fmi2DoStep\0"[..],
        b"_fmi3DoStep\0",
        b"_fmi3InstantiateCoSimulation\0",
    ] {
        assert!(
            data.windows(f.len()).any(|w| w == f),
            "{}: exports {}",
            binary.display(),
            String::from_utf8_lossy(&f[..f.len() - 1])
        );
    }
}

fn compile(compiler: &str, out: &Path, extra: &[&str]) {
    let source = root().join("fmu/harness/fmu_harness.c");
    run(Command::new(compiler)
        .args(["-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(out)
        .arg(&source)
        .args(extra));
}

/// The physics ran: forces positive and changing, every step balanced.
fn plausible(out: &str) {
    let (names, values) = rows(out);
    let col = |n: &str| {
        names
            .iter()
            .position(|x| x == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (force, residual) = (col("muscle.ecrl.force"), col("solver.residual"));
    let forces: Vec<f64> = values.iter().map(|r| r[force]).collect();
    assert!(
        forces.iter().all(|f| *f > 0.0 && f.is_finite()),
        "{forces:?}"
    );
    let (lo, hi) = forces
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), f| (l.min(*f), h.max(*f)));
    assert!(
        hi - lo > 10.0,
        "the muscle force moves with the inputs: {lo}…{hi} N"
    );
    assert!(
        values.iter().all(|r| r[residual] <= 1e-6),
        "every step converged"
    );
}

#[test]
fn every_packaged_binary_runs_and_agrees_with_x86_64() {
    if !need(
        Tool::CrossFmu,
        "every_packaged_binary_runs_and_agrees_with_x86_64",
    ) {
        return;
    }
    let dir = scratch("fmu-platforms");
    let packages = dir.join("fmu");
    run(Command::new(env!("CARGO"))
        .args(["xtask", "fmu", "--platforms", "all", "--out"])
        .arg(&packages)
        .current_dir(root()));
    let host = dir.join("harness");
    let aarch64 = dir.join("harness-aarch64");
    let windows = dir.join("harness.exe");
    compile("gcc", &host, &["-ldl", "-lm"]);
    compile("aarch64-linux-gnu-gcc", &aarch64, &["-ldl", "-lm"]);
    compile("x86_64-w64-mingw32-gcc", &windows, &["-lm"]);
    run(Command::new("x86_64-w64-mingw32-gcc")
        .args(["-shared", "-O1", "-Wall", "-Werror", "-o"])
        .arg(dir.join("bcryptprimitives.dll"))
        .arg(root().join("fmu/harness/wine_bcryptprimitives.c"))
        .arg("-lbcrypt"));
    for version in ["fmi2", "fmi3"] {
        let unzipped = dir.join(version);
        unzip(&packages.join(version).join("TendonNetwork.fmu"), &unzipped);
        let binaries = unzipped.join("binaries");
        let (linux, arm, mac, mac_arm) = if version == "fmi2" {
            ("linux64", "aarch64-linux", "darwin64", "aarch64-darwin")
        } else {
            (
                "x86_64-linux",
                "aarch64-linux",
                "x86_64-darwin",
                "aarch64-darwin",
            )
        };
        for folder in [linux, arm] {
            let so = binaries.join(folder).join("TendonNetwork.so");
            let glibc = highest_glibc(&so);
            eprintln!(
                "{version} {folder}: highest glibc symbol GLIBC_{}.{}",
                glibc.0, glibc.1
            );
            assert!(
                glibc <= (2, 17),
                "{}: needs GLIBC_{}.{}",
                so.display(),
                glibc.0,
                glibc.1
            );
        }
        // The DLL exports the FMI entry points and nothing else: the names the Linux
        // library exports (its link keeps only the C ABI's; one library serves both
        // versions, so both versions' names).
        let win = if version == "fmi2" {
            "win64"
        } else {
            "x86_64-windows"
        };
        let fmi = linux_exports(&binaries.join(linux).join("TendonNetwork.so"));
        assert!(
            fmi.iter()
                .all(|n| n.starts_with("fmi2") || n.starts_with("fmi3"))
                && fmi.iter().any(|n| n == "fmi2DoStep")
                && fmi.iter().any(|n| n == "fmi3DoStep"),
            "{version} {linux}: exports {fmi:?}"
        );
        assert_eq!(
            windows_exports(&binaries.join(win).join("TendonNetwork.dll")),
            fmi,
            "{version} {win}: the DLL's exports"
        );
        check_mach_o(&binaries.join(mac).join("TendonNetwork.dylib"), 0x0100_0007);
        check_mach_o(
            &binaries.join(mac_arm).join("TendonNetwork.dylib"),
            0x0100_000c,
        );

        let reference = run(Command::new(&host).arg(&unzipped).arg(version));
        plausible(&reference);
        let on_arm = run(Command::new("qemu-aarch64")
            .args(["-L", "/usr/aarch64-linux-gnu"])
            .arg(&aarch64)
            .arg(&unzipped)
            .arg(version));
        same_to_rounding(
            &format!("{version} aarch64 under qemu-user"),
            &reference,
            &on_arm,
        );
        let on_windows = run(Command::new("wine")
            .arg(&windows)
            .arg(&unzipped)
            .arg(version)
            .env("WINEPREFIX", dir.join("wineprefix"))
            .env("WINEDEBUG", "-all"));
        same_to_rounding(
            &format!("{version} win64 under Wine"),
            &reference,
            &on_windows,
        );
    }
}
