//! Names the shared library's ABI on ELF systems: the SONAME `libtendon.so.<abi>`, where
//! `<abi>` is the major version, or `0.<minor>` before 1.0 (Cargo's rule: each 0.x minor
//! version may break the last). A program records this name, not the path it was linked
//! against, so an installation can move (`cargo xtask capi-install` installs the library
//! as `libtendon.so.<version>` with the links `libtendon.so.<abi>` and `libtendon.so`).

fn main() {
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let elf = matches!(
        os.as_str(),
        "linux" | "android" | "freebsd" | "netbsd" | "openbsd" | "dragonfly" | "illumos"
    );
    if elf {
        let major = env!("CARGO_PKG_VERSION_MAJOR");
        let minor = env!("CARGO_PKG_VERSION_MINOR");
        let abi = if major == "0" {
            format!("0.{minor}")
        } else {
            major.to_string()
        };
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libtendon.so.{abi}");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
