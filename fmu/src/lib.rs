#![deny(unsafe_op_in_unsafe_fn, missing_docs)]
//! FMI 2.0 and FMI 3.0 co-simulation FMU over `tendon-core`'s per-timestep simulator.
//!
//! `cargo xtask fmu` packages this library with a model file (`resources/model.toml`) and
//! the modelDescription.xml generated from the same variable table ([`variables`]) that
//! the runtime uses. No physics lives here: [`instance`] maps value references to the
//! simulator's inputs and outputs, and [`fmi2`]/[`fmi3`] are the C entry points.

pub mod description;
mod ffi;
pub mod fmi2;
pub mod fmi3;
pub mod instance;
mod state;
pub mod variables;

/// FMI 2 passes the resources folder as a `file:` URI; FMI 3 as a path. Percent-escapes
/// are decoded. `None` for other schemes.
pub fn resource_dir(location: &str) -> Option<std::path::PathBuf> {
    let rest = if let Some(r) = location.strip_prefix("file://") {
        // file:///abs or file://localhost/abs
        r.strip_prefix("localhost").unwrap_or(r)
    } else if let Some(r) = location.strip_prefix("file:") {
        r
    } else if location.starts_with('/') {
        location
    } else {
        return None;
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let Ok(b) = u8::from_str_radix(std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?, 16) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    Some(std::path::PathBuf::from(String::from_utf8(out).ok()?))
}

fn token_ok(t: Option<&str>) -> bool {
    t.is_some_and(|t| !t.is_empty())
}
