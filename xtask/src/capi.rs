//! `cargo xtask header [--check]`: capi/include/tendon.h from cbindgen (`--check` fails if
//! the committed header differs from a fresh generation).
//! `cargo xtask capi-install --prefix DIR`: the hosted C library installed for C users:
//! DIR/lib/libtendon.a, DIR/lib/libtendon.so.VERSION with the links libtendon.so.ABI (its
//! SONAME, see capi/build.rs) and libtendon.so, DIR/include/tendon.h,
//! DIR/lib/pkgconfig/tendon.pc and tendon-static.pc, and
//! DIR/lib/cmake/tendon/tendonConfig.cmake and tendonConfigVersion.cmake. Every installed
//! file finds the others relative to itself, so the prefix can move.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::root;

fn generate(out: &Path) -> Result<(), String> {
    let r = root();
    let s = Command::new("cbindgen")
        .args(["--quiet", "--config"])
        .arg(r.join("capi/cbindgen.toml"))
        .args(["--crate", "tendon-capi", "--output"])
        .arg(out)
        .arg(r.join("capi"))
        .status()
        .map_err(|e| {
            format!("cannot run cbindgen ({e}); install it with `cargo install cbindgen --locked`")
        })?;
    if s.success() {
        Ok(())
    } else {
        Err("cbindgen failed".into())
    }
}

pub fn header(args: &[String]) -> Result<(), String> {
    let committed = root().join("capi/include/tendon.h");
    if args.iter().any(|a| a == "--check") {
        let fresh = std::env::temp_dir().join(format!("tendon-header-{}.h", std::process::id()));
        generate(&fresh)?;
        let (a, b) = (
            std::fs::read_to_string(&committed).map_err(|e| e.to_string())?,
            std::fs::read_to_string(&fresh).map_err(|e| e.to_string())?,
        );
        let _ = std::fs::remove_file(&fresh);
        if a != b {
            return Err("capi/include/tendon.h differs from a fresh cbindgen generation: run `cargo xtask header` and commit it".into());
        }
        eprintln!("xtask: capi/include/tendon.h is up to date");
        Ok(())
    } else {
        generate(&committed)
    }
}

pub fn install(args: &[String]) -> Result<(), String> {
    let prefix = match args {
        [flag, p] if flag == "--prefix" => PathBuf::from(p),
        _ => return Err("usage: cargo xtask capi-install --prefix DIR".into()),
    };
    let prefix = if prefix.is_absolute() {
        prefix
    } else {
        std::env::current_dir()
            .map_err(|e| e.to_string())?
            .join(prefix)
    };
    let r = root();
    let s = Command::new("cargo")
        .args(["build", "--release", "--locked", "-p", "tendon-capi"])
        .current_dir(&r)
        .status()
        .map_err(|e| e.to_string())?;
    if !s.success() {
        return Err("cargo build of tendon-capi failed".into());
    }
    let lib = prefix.join("lib");
    for d in [
        lib.join("pkgconfig"),
        lib.join("cmake/tendon"),
        prefix.join("include"),
    ] {
        std::fs::create_dir_all(&d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    let version = env!("CARGO_PKG_VERSION");
    let so = format!("libtendon.so.{version}");
    let copy = |from: PathBuf, to: PathBuf| {
        std::fs::copy(&from, &to)
            .map(|_| ())
            .map_err(|e| format!("{} → {}: {e}", from.display(), to.display()))
    };
    copy(
        crate::cargo_target(&r).join("release/libtendon.a"),
        lib.join("libtendon.a"),
    )?;
    strip_archive(&lib.join("libtendon.a"))?;
    copy(
        crate::cargo_target(&r).join("release/libtendon.so"),
        lib.join(&so),
    )?;
    for link in [
        format!("libtendon.so.{}", abi(version)),
        "libtendon.so".into(),
    ] {
        let path = lib.join(link);
        let _ = std::fs::remove_file(&path);
        std::os::unix::fs::symlink(&so, &path).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    copy(
        r.join("capi/include/tendon.h"),
        prefix.join("include/tendon.h"),
    )?;
    let templates = [
        (
            "capi/cmake/tendonConfig.cmake.in",
            "cmake/tendon/tendonConfig.cmake",
        ),
        (
            "capi/cmake/tendonConfigVersion.cmake.in",
            "cmake/tendon/tendonConfigVersion.cmake",
        ),
        ("capi/pkgconfig/tendon.pc.in", "pkgconfig/tendon.pc"),
        (
            "capi/pkgconfig/tendon-static.pc.in",
            "pkgconfig/tendon-static.pc",
        ),
    ];
    for (template, to) in templates {
        let text =
            std::fs::read_to_string(r.join(template)).map_err(|e| format!("{template}: {e}"))?;
        let text = text
            .replace("@VERSION@", version)
            .replace("@ABI@", &abi(version));
        std::fs::write(lib.join(to), text).map_err(|e| format!("{to}: {e}"))?;
    }
    eprintln!("xtask: installed the C library in {}", prefix.display());
    Ok(())
}

/// Drops from the installed archive what no C link reads: the debug sections (most of
/// them std's) and the LLVM bitcode cargo embeds in every object for a later LTO. A
/// linker sees the same code and symbols; the archive falls from about 28 MB to 6.5 MB
/// (`cli/tests/capi_examples.rs` checks that the sections are gone). `strip` is
/// binutils', installed with gcc.
fn strip_archive(archive: &Path) -> Result<(), String> {
    let s = Command::new("strip")
        .args(["--strip-debug", "-R", ".llvmbc", "-R", ".llvmcmd"])
        .arg(archive)
        .status()
        .map_err(|e| format!("cannot run strip ({e}); install binutils"))?;
    if s.success() {
        Ok(())
    } else {
        Err(format!("strip {} failed", archive.display()))
    }
}

/// The ABI part of the SONAME: the major version, or `0.MINOR` before 1.0 (the rule of
/// capi/build.rs, which sets the SONAME; the install test reads it back from the library).
fn abi(version: &str) -> String {
    let mut parts = version.split('.');
    match (parts.next(), parts.next()) {
        (Some("0"), Some(minor)) => format!("0.{minor}"),
        (Some(major), _) => major.to_string(),
        _ => version.to_string(),
    }
}
