//! Reading files is safe at every entry point of the CLI: a path that is not a model file or
//! muscle table (`/dev/zero`, a directory, a 1 GB file, `/proc/self/environ`, a text file
//! that is not a model) is refused at once, with a message that quotes none of its content.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tendon_crosscheck::*;

const SECRET: &str = "TENDON_SECRET_CONTENT";

/// The paths to refuse: (label, path).
fn hostile_paths(dir: &Path) -> Vec<(&'static str, PathBuf)> {
    let big = dir.join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(1 << 30)
        .unwrap(); // sparse
    let folder = dir.join("folder.toml");
    std::fs::create_dir_all(&folder).unwrap();
    let secret = dir.join("shadow");
    std::fs::write(&secret, format!("root:{SECRET}:19000:0:99999:7:::\n")).unwrap();
    let mut paths = vec![
        ("a directory", folder),
        ("a 1 GB file", big),
        ("a text file that is not a model", secret),
    ];
    for (label, p) in [
        ("/dev/zero", "/dev/zero"),
        ("/proc/self/environ", "/proc/self/environ"),
    ] {
        if Path::new(p).exists() {
            paths.push((label, PathBuf::from(p)));
        } else {
            eprintln!("skipped: {p} does not exist on this system");
        }
    }
    paths
}

/// Runs `tendon args…` with a marker in its environment; it must fail within 10 s.
fn refused(args: &[&std::ffi::OsStr]) -> String {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args(args)
        .env("TENDON_ENV_MARKER", SECRET)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("{args:?}: still running after 10 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "{args:?}: accepted");
    assert!(
        !stderr.contains(SECRET) && !String::from_utf8_lossy(&o.stdout).contains(SECRET),
        "{args:?}: the message quotes the file: {stderr}"
    );
    stderr
}

#[test]
fn every_entry_point_refuses_what_is_not_a_model_file_or_table() {
    let dir = scratch("reading");
    let out = dir.join("out.csv");
    for (label, p) in hostile_paths(&dir) {
        let p = p.as_os_str();
        let runs: Vec<Vec<&std::ffi::OsStr>> = vec![
            vec!["solve".as_ref(), p],
            vec![
                "thesis-sweep".as_ref(),
                "--network".as_ref(),
                "pdm".as_ref(),
                "--muscle-csv".as_ref(),
                p,
                "--out".as_ref(),
                out.as_os_str(),
            ],
            vec![
                "grasp".as_ref(),
                "--coupled".as_ref(),
                p,
                "--out".as_ref(),
                out.as_os_str(),
            ],
            vec![
                "compare-networks".as_ref(),
                "--pdm".as_ref(),
                p,
                "--out".as_ref(),
                out.as_os_str(),
            ],
        ];
        for args in runs {
            let message = refused(&args);
            assert!(
                message.lines().count() <= 2 && message.len() < 400,
                "{label}: {args:?}: {message}"
            );
            eprintln!("{label}: {}", message.trim());
        }
        assert!(!out.exists(), "{label}: an output was written");
    }
}

#[test]
fn a_model_file_error_quotes_at_most_a_short_excerpt() {
    let dir = scratch("reading-excerpt");
    let p = dir.join("m.toml");
    let long = "z".repeat(500);
    std::fs::write(
        &p,
        format!("[[node]]\nid = \"a\"\nx = 0.0\ny = 0.0\n{long} = oops\n"),
    )
    .unwrap();
    let message = refused(&[OsStr::new("solve"), p.as_os_str()]);
    assert!(message.contains(":5:"), "names the line: {message}");
    assert!(
        message.len() < 400 && !message.contains(&"z".repeat(50)),
        "quotes too much: {message}"
    );
}

use std::ffi::OsStr;

/// A table whose header is not the documented `toe1_angle_deg,torque` may be any file that
/// happens to have commas: its errors quote none of it. A documented table's do, briefly.
#[test]
fn a_muscle_table_error_quotes_only_a_recognised_table() {
    let dir = scratch("reading-table");
    let out = dir.join("out.csv");
    let other = dir.join("other.csv");
    std::fs::write(&other, format!("user,password\nalice,{SECRET}\n")).unwrap();
    let m = refused(&[
        OsStr::new("thesis-sweep"),
        OsStr::new("--network"),
        OsStr::new("pdm"),
        OsStr::new("--muscle-csv"),
        other.as_os_str(),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    assert!(
        m.contains("other.csv:2") && m.contains("not a number"),
        "{m}"
    );
    let table = dir.join("table.csv");
    std::fs::write(&table, "toe1_angle_deg,torque\n-30,1\n0,abc\n").unwrap();
    let m = refused(&[
        OsStr::new("thesis-sweep"),
        OsStr::new("--network"),
        OsStr::new("pdm"),
        OsStr::new("--muscle-csv"),
        table.as_os_str(),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    assert!(m.contains("table.csv:3") && m.contains("\"abc\""), "{m}");
}
