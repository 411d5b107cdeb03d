//! The C library as a C user gets it (`cargo xtask capi-install`): the C and C++ posture
//! sweeps (`examples/c`, `examples/cpp`) built with `-Wall -Wextra -Werror` by gcc and g++
//! through pkg-config, the C one also through the CMake package (shared and static), all
//! run, the C and C++ ones under valgrind with no error, and every posture's forces and
//! torques compared with `tendon solve` on the same posture (independent of the C layer:
//! a model file with the toes moved by their joints).

use std::path::{Path, PathBuf};
use std::process::Command;
use tendon_crosscheck::*;
use tendon_crosscheck::{root, run};

fn pkg(prefix: &Path, args: &[&str]) -> Vec<String> {
    pkg_of("tendon", prefix, args)
}

fn pkg_of(package: &str, prefix: &Path, args: &[&str]) -> Vec<String> {
    let out = run(Command::new("pkg-config")
        .args(args)
        .arg(package)
        .env("PKG_CONFIG_PATH", prefix.join("lib/pkgconfig")));
    out.split_whitespace().map(String::from).collect()
}

/// The dynamic section's entries of `kind` (`NEEDED`, `SONAME`) of an ELF file (binutils'
/// readelf, installed with gcc).
fn dynamic(file: &Path, kind: &str) -> Vec<String> {
    run(Command::new("readelf").arg("-d").arg(file))
        .lines()
        .filter(|l| l.contains(&format!("({kind})")))
        .filter_map(|l| Some(l.split('[').nth(1)?.trim_end_matches(']').to_string()))
        .collect()
}

/// `pdm_anatomical.toml` with Toe1 and Toe2 moved along +y by their moment arm × angle.
fn posed(dir: &Path, k: usize, toe1_deg: f64, toe2_deg: f64) -> PathBuf {
    let text = std::fs::read_to_string(root().join("models/thesis/pdm_anatomical.toml")).unwrap();
    let arms = [2.5464790894703255, 2.3597057666521524];
    let angles = [toe1_deg, toe2_deg];
    let mut toe = 0;
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            if l == "y = 4.0" {
                let y = 4.0 + arms[toe] * angles[toe].to_radians();
                toe += 1;
                format!("y = {y:?}")
            } else {
                l.to_string()
            }
        })
        .collect();
    assert_eq!(toe, 2);
    let p = dir.join(format!("posture{k}.toml"));
    std::fs::write(&p, lines.join("\n")).unwrap();
    p
}

fn compare(csv: &str, dir: &Path, label: &str) -> f64 {
    let unit = 0.02326349359983242;
    let arms = [2.5464790894703255, 2.3597057666521524];
    let mut worst: f64 = 0.0;
    let mut rows = 0;
    for (k, line) in csv.lines().skip(1).enumerate() {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let reference = solve_json(&posed(dir, k, v[0], v[1]));
        assert_eq!(reference["converged"], true);
        for e in 0..6 {
            let theirs = reference["elements"][e]["force"].as_f64().unwrap();
            let d = (v[2 + e] - theirs).abs() / 100.0;
            worst = worst.max(d);
            assert!(
                d <= 1e-9,
                "{label} posture {k} element {e}: C {} vs tendon solve {theirs}",
                v[2 + e]
            );
        }
        for (j, toe) in ["toe1", "toe2"].iter().enumerate() {
            let fy = reference["reactions"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["node"] == *toe)
                .unwrap()["fy"]
                .as_f64()
                .unwrap();
            let theirs = arms[j] * fy * unit;
            let d = (v[8 + j] - theirs).abs() / (100.0 * arms[j] * unit);
            worst = worst.max(d);
            assert!(
                d <= 1e-9,
                "{label} posture {k} torque {j}: C {} vs {theirs}",
                v[8 + j]
            );
        }
        rows += 1;
    }
    assert_eq!(rows, 57, "{label}: 19 Toe1 angles × 3 Toe2 angles");
    worst
}

fn solve_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&run(Command::new(env!("CARGO_BIN_EXE_tendon"))
        .arg("solve")
        .arg(path)))
    .unwrap()
}

#[test]
fn c_and_cpp_examples_build_run_clean_and_match_tendon_solve() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::CToolchain,
        "c_and_cpp_examples_build_run_clean_and_match_tendon_solve",
    ) {
        return;
    }
    let dir = scratch("capi-examples");
    let prefix = dir.join("prefix");
    run(Command::new(env!("CARGO"))
        .args(["xtask", "capi-install", "--prefix"])
        .arg(&prefix)
        .current_dir(root()));
    let cflags = pkg(&prefix, &["--cflags"]);
    let libs = pkg(&prefix, &["--libs"]);
    let c_bin = dir.join("posture_sweep_c");
    run(Command::new("gcc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic"])
        .args(&cflags)
        .arg(root().join("examples/c/posture_sweep.c"))
        .args(&libs)
        .arg("-o")
        .arg(&c_bin));
    let cpp_bin = dir.join("posture_sweep_cpp");
    run(Command::new("g++")
        .args(["-std=c++17", "-Wall", "-Wextra", "-Werror"])
        .args(&cflags)
        .arg(root().join("examples/cpp/posture_sweep.cpp"))
        .args(&libs)
        .arg("-o")
        .arg(&cpp_bin));
    // The shared library names its ABI (0.MINOR before 1.0), and the links lead to it.
    let lib = prefix.join("lib");
    let version = env!("CARGO_PKG_VERSION");
    let abi = format!("0.{}", env!("CARGO_PKG_VERSION_MINOR"));
    assert_eq!(
        dynamic(&lib.join(format!("libtendon.so.{version}")), "SONAME"),
        [format!("libtendon.so.{abi}")]
    );
    for link in [format!("libtendon.so.{abi}"), "libtendon.so".into()] {
        let target = std::fs::read_link(lib.join(&link)).unwrap();
        assert_eq!(
            target,
            Path::new(&format!("libtendon.so.{version}")),
            "{link}"
        );
    }
    // The installed archive carries no debug sections and no embedded LLVM bitcode (what a
    // C link never reads: they made it 28 MB).
    let sections = run(Command::new("objdump")
        .arg("-h")
        .arg(lib.join("libtendon.a")));
    let stray: Vec<&str> = sections
        .lines()
        .filter_map(|l| l.split_whitespace().nth(1))
        .filter(|name| name.starts_with(".debug") || name.starts_with(".llvmbc"))
        .collect();
    assert!(stray.is_empty(), "in the installed libtendon.a: {stray:?}");
    let archive_bytes = std::fs::metadata(lib.join("libtendon.a")).unwrap().len();
    assert!(
        archive_bytes < 10 << 20,
        "libtendon.a: {archive_bytes} bytes"
    );
    // tendon-static links the archive: the program needs no libtendon.so.
    let static_bin = dir.join("posture_sweep_pkg_static");
    run(Command::new("gcc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror"])
        .args(pkg_of("tendon-static", &prefix, &["--cflags"]))
        .arg(root().join("examples/c/posture_sweep.c"))
        .args(pkg_of("tendon-static", &prefix, &["--libs"]))
        .arg("-o")
        .arg(&static_bin));
    // With -static, no shared library at all (the unwinder is libgcc_eh, not libgcc_s).
    let fully_static = dir.join("posture_sweep_fully_static");
    run(Command::new("gcc")
        .args(["-std=c11", "-static"])
        .args(pkg_of("tendon-static", &prefix, &["--cflags"]))
        .arg(root().join("examples/c/posture_sweep.c"))
        .args(pkg_of("tendon-static", &prefix, &["--libs"]))
        .arg("-o")
        .arg(&fully_static));
    assert_eq!(dynamic(&fully_static, "NEEDED"), Vec::<String>::new());
    let needed = dynamic(&static_bin, "NEEDED");
    assert!(
        !needed.iter().any(|n| n.starts_with("libtendon")),
        "{needed:?}"
    );
    assert_eq!(
        dynamic(&c_bin, "NEEDED")
            .iter()
            .filter(|n| n.starts_with("libtendon"))
            .collect::<Vec<_>>(),
        [&format!("libtendon.so.{abi}")]
    );
    let build = dir.join("cmake-build");
    run(Command::new("cmake")
        .arg("-S")
        .arg(root().join("examples/c"))
        .arg("-B")
        .arg(&build)
        .arg(format!("-DCMAKE_PREFIX_PATH={}", prefix.display())));
    run(Command::new("cmake").arg("--build").arg(&build));

    // pkg-config's tendon sets no run path (a relative one would depend on the current
    // directory): programs linked through it find libtendon.so on the library path.
    let on_path = |bin: &Path, lib: &Path| {
        let mut c = Command::new(bin);
        c.env("LD_LIBRARY_PATH", lib);
        c
    };
    let c = run(&mut on_path(&c_bin, &lib));
    let worst = compare(&c, &dir, "C");
    eprintln!("C posture sweep: 57 postures, worst difference from tendon solve {worst:.1e} (of the 100 N muscle)");
    for (label, mut command) in [
        ("C++", on_path(&cpp_bin, &lib)),
        ("CMake shared", Command::new(build.join("posture_sweep"))),
        (
            "CMake static",
            Command::new(build.join("posture_sweep_static")),
        ),
        ("pkg-config tendon-static", Command::new(&static_bin)),
        (
            "pkg-config tendon-static, -static",
            Command::new(&fully_static),
        ),
    ] {
        assert_eq!(
            run(&mut command),
            c,
            "{label} output differs from the C example's"
        );
    }
    // A model file through the hosted entry point gives the same sweep.
    assert_eq!(
        run(on_path(&c_bin, &lib).arg(root().join("models/thesis/pdm_anatomical.toml"))),
        c
    );
    for (label, bin) in [("C", &c_bin), ("C++", &cpp_bin)] {
        let out = Command::new("valgrind")
            .args([
                "--error-exitcode=97",
                "--leak-check=full",
                "--errors-for-leak-kinds=definite,indirect",
                "-q",
            ])
            .arg(bin)
            .env("LD_LIBRARY_PATH", &lib)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{label} under valgrind: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    storage_bytes_are_all_defined(&prefix, &dir);
    versions_are_checked_by_find_package(&prefix, &dir);
    // The installation moved: the programs linked against it find the library by its
    // SONAME on the library path, and the moved pkg-config files name the new place.
    let moved = dir.join("moved-prefix");
    std::fs::rename(&prefix, &moved).unwrap();
    for (label, bin) in [
        ("C", &c_bin),
        ("CMake shared", &build.join("posture_sweep")),
    ] {
        let out = run(Command::new(bin).env("LD_LIBRARY_PATH", moved.join("lib")));
        assert_eq!(out, c, "{label} after the prefix moved");
    }
    assert_eq!(run(&mut Command::new(&static_bin)), c);
    let cflags = pkg(&moved, &["--cflags"]);
    assert!(
        cflags
            .iter()
            .any(|f| f.starts_with("-I") && f.contains("moved-prefix")),
        "{cflags:?}"
    );
    let rebuilt = dir.join("posture_sweep_moved");
    run(Command::new("gcc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror"])
        .args(&cflags)
        .arg(root().join("examples/c/posture_sweep.c"))
        .args(pkg(&moved, &["--libs"]))
        .arg("-o")
        .arg(&rebuilt));
    assert_eq!(
        run(&mut on_path(&rebuilt, &moved.join("lib"))),
        c,
        "built from the moved prefix"
    );
}

/// `find_package(tendon X.Y)` accepts the installed version and its earlier patch levels
/// of the same 0.MINOR, and refuses a newer or another minor version.
fn versions_are_checked_by_find_package(prefix: &Path, dir: &Path) {
    let minor: u32 = env!("CARGO_PKG_VERSION_MINOR").parse().unwrap();
    let version = env!("CARGO_PKG_VERSION");
    for (requested, found) in [
        (format!("0.{minor}"), true),
        (version.to_string(), true),
        (format!("0.{}", minor + 1), false),
        (format!("{version}.1"), false),
        ("1.0".to_string(), false),
        ("0".to_string(), false),
        (format!("0.0...0.{minor}"), true),
        (format!("0.0...<0.{minor}"), false),
        (format!("0.{}...0.{}", minor + 1, minor + 2), false),
    ] {
        let project = dir.join(format!("find-{requested}"));
        std::fs::create_dir_all(&project).unwrap();
        std::fs::write(
            project.join("CMakeLists.txt"),
            format!("cmake_minimum_required(VERSION 3.19)\nproject(probe C)\nfind_package(tendon {requested} REQUIRED)\n"),
        )
        .unwrap();
        let out = Command::new("cmake")
            .arg("-S")
            .arg(&project)
            .arg("-B")
            .arg(project.join("build"))
            .arg(format!("-DCMAKE_PREFIX_PATH={}", prefix.display()))
            .output()
            .unwrap();
        assert_eq!(
            out.status.success(),
            found,
            "find_package(tendon {requested}): {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// `capi/tests/c/storage_bytes.c` built against the installed shared library and run
/// under valgrind: every byte of a storage after init and after each call (steps, a
/// refresh, refused calls, a load, a reset) is defined — memcmp and a CRC-32 over it raise
/// no error — and two storages filled differently before init stay equal.
fn storage_bytes_are_all_defined(prefix: &Path, dir: &Path) {
    let bin = dir.join("storage_bytes");
    run(Command::new("gcc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic"])
        .args(pkg(prefix, &["--cflags"]))
        .arg(root().join("capi/tests/c/storage_bytes.c"))
        .args(pkg(prefix, &["--libs"]))
        .arg("-o")
        .arg(&bin));
    let out = Command::new("valgrind")
        .args(["--error-exitcode=97", "-q"])
        .arg(&bin)
        .arg(root().join("models/thesis/pdm_anatomical.toml"))
        .env("LD_LIBRARY_PATH", prefix.join("lib"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "storage_bytes under valgrind: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
