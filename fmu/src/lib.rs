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

/// FMI 2 passes the resources folder as a `file:` URI (RFC 8089): `file:///abs`,
/// `file://localhost/abs`, `file:/abs`, and on Windows `file:///C:/abs`. Percent-escapes
/// are decoded, as in every URI. Some FMI 2 importers pass a bare absolute path instead:
/// it is taken as it is. `None` for other schemes and for relative paths.
pub fn resource_dir_from_uri(location: &str) -> Option<std::path::PathBuf> {
    // The scheme and the host are case-insensitive (RFC 3986 §3.1, §3.2.2).
    let scheme = location
        .get(..5)
        .filter(|s| s.eq_ignore_ascii_case("file:"));
    let Some(r) = scheme.and_then(|_| location.get(5..)) else {
        return absolute(location);
    };
    let rest = match r.strip_prefix("//") {
        Some(r) => match r.get(..9) {
            Some(host) if host.eq_ignore_ascii_case("localhost") => &r[9..],
            _ => r,
        },
        None => r,
    };
    let decoded = percent_decoded(rest)?;
    // `/C:/dir` names the drive on Windows: the slash belongs to the URI, not the path.
    let path = match decoded.as_bytes() {
        [b'/', drive, b':', ..] if cfg!(windows) && drive.is_ascii_alphabetic() => &decoded[1..],
        _ => &decoded[..],
    };
    absolute(path)
}

/// FMI 3 passes the resources folder as an absolute path, not a URI (FMI 3.0 §2.3.1,
/// `resourcePath`): it is taken as it is, `%` included.
pub fn resource_dir_from_path(path: &str) -> Option<std::path::PathBuf> {
    absolute(path)
}

fn absolute(path: &str) -> Option<std::path::PathBuf> {
    let p = std::path::PathBuf::from(path);
    p.is_absolute().then_some(p)
}

fn percent_decoded(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok());
        match (bytes[i], hex.and_then(|h| u8::from_str_radix(h, 16).ok())) {
            (b'%', Some(b)) => {
                out.push(b);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}

fn token_ok(t: Option<&str>) -> bool {
    t.is_some_and(|t| !t.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    #[test]
    fn an_fmi2_uri_is_decoded_and_an_fmi3_path_is_not() {
        let uri = |u: &str| resource_dir_from_uri(u);
        assert_eq!(
            uri("file:///tmp/pct%41dir/"),
            Some(PathBuf::from("/tmp/pctAdir/"))
        );
        assert_eq!(
            uri("file://localhost/tmp/a%20b"),
            Some(PathBuf::from("/tmp/a b"))
        );
        assert_eq!(uri("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(uri("FILE:///tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(uri("File://LocalHost/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(uri("/tmp/pct%41dir"), Some(PathBuf::from("/tmp/pct%41dir")));
        assert_eq!(uri("file:///tmp/100%"), Some(PathBuf::from("/tmp/100%")));
        assert_eq!(uri("file:///tmp/%zz"), Some(PathBuf::from("/tmp/%zz")));
        assert_eq!(uri("http://example/x"), None);
        assert_eq!(uri("file:relative/dir"), None);
        let path = |p: &str| resource_dir_from_path(p);
        assert_eq!(
            path("/tmp/pct%41dir/"),
            Some(PathBuf::from("/tmp/pct%41dir/"))
        );
        assert_eq!(path("relative/dir"), None);
    }
}
