//! `cargo xtask header [--check]`: capi/include/tendon.h from cbindgen (`--check` fails if
//! the committed header differs from a fresh generation).
//! `cargo xtask capi-install --prefix DIR`: the hosted C library installed for C users:
//! DIR/lib/libtendon.{a,so}, DIR/include/tendon.h, DIR/lib/pkgconfig/tendon.pc,
//! DIR/lib/cmake/tendon/tendonConfig.cmake.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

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
    for f in ["libtendon.a", "libtendon.so"] {
        std::fs::copy(r.join("target/release").join(f), lib.join(f))
            .map_err(|e| format!("{f}: {e}"))?;
    }
    std::fs::copy(
        r.join("capi/include/tendon.h"),
        prefix.join("include/tendon.h"),
    )
    .map_err(|e| e.to_string())?;
    std::fs::copy(
        r.join("capi/cmake/tendonConfig.cmake"),
        lib.join("cmake/tendon/tendonConfig.cmake"),
    )
    .map_err(|e| e.to_string())?;
    let pc = std::fs::read_to_string(r.join("capi/pkgconfig/tendon.pc.in"))
        .map_err(|e| e.to_string())?;
    let pc = pc
        .replace("@PREFIX@", &prefix.display().to_string())
        .replace("@VERSION@", env!("CARGO_PKG_VERSION"));
    std::fs::write(lib.join("pkgconfig/tendon.pc"), pc).map_err(|e| e.to_string())?;
    eprintln!("xtask: installed the C library in {}", prefix.display());
    Ok(())
}
