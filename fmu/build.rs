//! Windows: the DLL exports the FMI entry points listed in `exports.def`, nothing else.
//! The MinGW link (GNU ld, or zig's lld through cargo-zigbuild) exports every global
//! symbol of a DLL that marks none `dllexport`, which a Rust `cdylib` does not, and zig's
//! link drops the export list rustc writes: 2 500 Rust symbols besides the 119 FMI ones.
//! A module-definition file given as an input is honoured by both linkers.

fn main() {
    println!("cargo:rerun-if-changed=exports.def");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    if os == "windows" && env == "gnu" {
        let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
        println!("cargo:rustc-cdylib-link-arg={dir}/exports.def");
    }
}
