//! `cargo xtask fmu [--model FILE.toml] [--out DIR] [--identifier ID] [--platforms host|all]`:
//! packages the FMI 2.0 and FMI 3.0 co-simulation FMUs `DIR/fmi2/ID.fmu` and
//! `DIR/fmi3/ID.fmu` (DIR defaults to `target/fmu`) from release builds of `tendon-fmu`
//! (one library exports both versions' symbols) and a model file (default:
//! `models/muscle/ecrl_to_two_tendons.toml`, whose identifier is `TendonNetwork`; another
//! file's is `Tendon` and its stem in CamelCase, so no model overwrites another's FMU).
//!
//! The binaries: with `cargo-zigbuild` (PyPI `cargo-zigbuild` and `ziglang`, found on the
//! PATH or in the project's `.venv`), every platform of [`PLATFORMS`], Linux against glibc
//! 2.17; without it, only this machine's (`--platforms all` then fails, `host` asks for
//! just this one).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use tendon_fmu::variables::{variables, Causality, Variable};

fn documentation(vars: &[Variable], identifier: &str, model: &str, platforms: &[&str]) -> String {
    let mut rows = String::new();
    for v in vars {
        rows += &format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{:?}</td><td>{:?}</td><td>{}</td><td>{}</td></tr>\n",
            v.name,
            v.vr,
            v.causality,
            v.ty,
            v.unit.unwrap_or("") .to_string() + &v.display_unit.map(|d| format!(" (shown in {d})")).unwrap_or_default(),
            v.description.replace('<', "&lt;")
        );
    }
    let inputs = vars
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .count();
    let outputs = vars
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .count();
    let binaries = platforms.join(", ")
        + if platforms.len() == 1 {
            " only: packaged without cargo-zigbuild, so linked against the build machine's glibc"
        } else {
            " (the Linux ones need glibc 2.17 or later; Windows 10 or later)"
        };
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{identifier} FMU</title></head><body>\n\
<h1>{identifier}</h1>\n<p>One muscle driving several tendons, from the <code>tendon</code> project: the model file <code>resources/model.toml</code> \
(packaged from <code>{model}</code>) is solved for its network equilibrium at every communication step, with Thelen 2003 muscles \
(OpenSim 4.6 defaults), exact first-order activation dynamics, fiber force–velocity (variable-step BDF2 sub-steps) and an FES front end \
(Riener 1996 recruitment and force–frequency; its default constants are illustrative).</p>\n\
<p>Co-simulation only. Inputs set before <code>DoStep</code> are the posture at the end of the step. Outputs read after an \
input change are the instant response at the new inputs (each muscle keeps its activation and fiber velocity); they never change \
the trajectory. A step without an equilibrium, or a refused input value, returns Discard and keeps the state. FMU state get/set/serialize is supported; \
instances share nothing. Units are SI; angles are shown in degrees.</p>\n\
<p>Binaries (FMI 3 platform names): {binaries}.</p>\n<p>{inputs} inputs, {outputs} outputs.</p>\n<table border=\"1\"><tr><th>name</th><th>value reference</th><th>causality</th><th>type</th><th>unit</th><th>description</th></tr>\n{rows}</table>\n</body></html>\n"
    )
}

fn add(zip: &mut zip::ZipWriter<std::fs::File>, name: &str, data: &[u8]) -> Result<(), String> {
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file(name, opts).map_err(|e| e.to_string())?;
    zip.write_all(data).map_err(|e| e.to_string())
}

/// A platform an FMU carries a binary for.
pub struct Platform {
    /// The Rust target (with cargo-zigbuild's glibc suffix for Linux).
    pub target: &'static str,
    /// The FMI 2.0 folder under `binaries/` (the standard names only x86-64 ones; the
    /// others use the FMI 3.0 tuple, which importers that know them look for).
    pub fmi2: &'static str,
    /// The FMI 3.0 platform tuple.
    pub fmi3: &'static str,
    /// The library's file name as cargo writes it, and the extension in the FMU.
    pub built: &'static str,
    /// The shared library's extension in the FMU.
    pub extension: &'static str,
}

/// Every platform `cargo xtask fmu` builds with cargo-zigbuild.
pub const PLATFORMS: [Platform; 5] = [
    Platform {
        target: "x86_64-unknown-linux-gnu.2.17",
        fmi2: "linux64",
        fmi3: "x86_64-linux",
        built: "libtendon_fmu.so",
        extension: "so",
    },
    Platform {
        target: "aarch64-unknown-linux-gnu.2.17",
        fmi2: "aarch64-linux",
        fmi3: "aarch64-linux",
        built: "libtendon_fmu.so",
        extension: "so",
    },
    Platform {
        target: "x86_64-pc-windows-gnu",
        fmi2: "win64",
        fmi3: "x86_64-windows",
        built: "tendon_fmu.dll",
        extension: "dll",
    },
    Platform {
        target: "x86_64-apple-darwin",
        fmi2: "darwin64",
        fmi3: "x86_64-darwin",
        built: "libtendon_fmu.dylib",
        extension: "dylib",
    },
    Platform {
        target: "aarch64-apple-darwin",
        fmi2: "aarch64-darwin",
        fmi3: "aarch64-darwin",
        built: "libtendon_fmu.dylib",
        extension: "dylib",
    },
];

/// The identifier of a model file's FMU: `TendonNetwork` for the default model, else
/// `Tendon` and the file's stem in CamelCase (`ecrl_fdp_pdm` → `TendonEcrlFdpPdm`).
fn identifier_of(model: &Path, default_model: &Path) -> String {
    if model.canonicalize().ok() == default_model.canonicalize().ok() {
        return "TendonNetwork".into();
    }
    let stem = model
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model");
    let camel: String = stem
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(|w| w[..1].to_ascii_uppercase() + &w[1..])
        .collect();
    format!("Tendon{camel}")
}

/// cargo-zigbuild, from the PATH or the project's venv, and the PATH it runs with (the
/// venv's `python3` has the `ziglang` module that supplies zig).
fn zigbuild(root: &Path) -> Option<(PathBuf, String)> {
    let venv = root.join(".venv/bin");
    let path = format!(
        "{}:{}",
        venv.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let found = std::env::split_paths(&path)
        .map(|d| d.join("cargo-zigbuild"))
        .find(|p| p.is_file())?;
    Some((found, path))
}

/// Release builds of the library: every platform with cargo-zigbuild, else this machine's.
/// Returns (platform, binary) pairs.
fn build(root: &Path, all: Option<bool>) -> Result<Vec<(&'static Platform, Vec<u8>)>, String> {
    let zig = if all == Some(false) {
        None
    } else {
        zigbuild(root)
    };
    let Some((zig, path)) = zig else {
        if all == Some(true) {
            return Err("--platforms all needs cargo-zigbuild and zig: .venv/bin/python -m pip install cargo-zigbuild ziglang, and rustup target add for each target".into());
        }
        if all.is_none() {
            eprintln!("xtask fmu: cargo-zigbuild not found; packaging only this machine's x86_64-linux binary, linked against this machine's glibc (install cargo-zigbuild and ziglang for every platform)");
        }
        run(Command::new("cargo")
            .args(["build", "--release", "--locked", "-p", "tendon-fmu"])
            .current_dir(root))?;
        let so = crate::cargo_target(root).join("release/libtendon_fmu.so");
        let binary = std::fs::read(&so).map_err(|e| format!("{}: {e}", so.display()))?;
        return Ok(vec![(&PLATFORMS[0], binary)]);
    };
    let mut out = Vec::new();
    for p in &PLATFORMS {
        run(Command::new(&zig)
            .args([
                "zigbuild",
                "--release",
                "--locked",
                "-p",
                "tendon-fmu",
                "--target",
                p.target,
            ])
            .env("PATH", &path)
            .current_dir(root))?;
        let triple = p.target.split(".2.").next().unwrap_or(p.target);
        let file = crate::cargo_target(root)
            .join(triple)
            .join("release")
            .join(p.built);
        let binary = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        out.push((p, binary));
    }
    Ok(out)
}

fn run(cmd: &mut Command) -> Result<(), String> {
    let status = cmd.status().map_err(|e| format!("{cmd:?}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed"))
    }
}

pub fn run_task(args: &[String]) -> Result<(), String> {
    let root = crate::root();
    let default_model = root.join("models/muscle/ecrl_to_two_tendons.toml");
    let mut model_path = default_model.clone();
    let mut out_dir = crate::cargo_target(&root).join("fmu");
    let mut identifier = None;
    let mut all = None;
    let usage = "usage: cargo xtask fmu [--model FILE.toml] [--out DIR] [--identifier ID] [--platforms host|all]";
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or(format!("{a} needs a value ({usage})"));
        match a.as_str() {
            "--model" => model_path = PathBuf::from(value()?),
            "--out" => out_dir = PathBuf::from(value()?),
            "--identifier" => identifier = Some(value()?.clone()),
            "--platforms" => {
                all = Some(match value()?.as_str() {
                    "all" => true,
                    "host" => false,
                    other => return Err(format!("--platforms {other:?}: host or all")),
                })
            }
            other => return Err(format!("unknown argument {other:?} ({usage})")),
        }
    }
    let identifier = identifier.unwrap_or_else(|| identifier_of(&model_path, &default_model));
    if !tendon_fmu::description::is_model_identifier(&identifier) {
        return Err(format!("--identifier {identifier:?}: a modelIdentifier must be a C identifier (letters, digits, _; not starting with a digit)"));
    }
    let text = std::fs::read_to_string(&model_path)
        .map_err(|e| format!("{}: {e}", model_path.display()))?;
    let model = tendon_model::Model::parse(
        &text,
        &model_path.display().to_string(),
        tendon_fmu::instance::MAX_NODES,
        tendon_fmu::instance::MAX_ELEMENTS,
    )
    .map_err(|e| e.to_string())?;
    let vars = variables(&model);
    let binaries = build(&root, all)?;
    let name = model_path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .to_string();
    let id = tendon_fmu::description::Identity {
        model_identifier: &identifier,
        model_name: &name,
    };
    // The model as the repository names it, not the build machine's path.
    let shown = model_path
        .canonicalize()
        .ok()
        .zip(root.canonicalize().ok())
        .and_then(|(m, r)| m.strip_prefix(r).ok().map(|p| p.display().to_string()))
        .unwrap_or_else(|| {
            model_path
                .file_name()
                .map_or(String::new(), |f| f.to_string_lossy().into_owned())
        });
    let platforms: Vec<&str> = binaries.iter().map(|(p, _)| p.fmi3).collect();
    let docs = documentation(&vars, &identifier, &shown, &platforms);
    for (version, description) in [
        ("fmi2", tendon_fmu::description::fmi2(&vars, id)),
        ("fmi3", tendon_fmu::description::fmi3(&vars, id)),
    ] {
        let dir = out_dir.join(version);
        std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
        let path = dir.join(format!("{identifier}.fmu"));
        let file = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut zip = zip::ZipWriter::new(file);
        add(&mut zip, "modelDescription.xml", description.as_bytes())?;
        for (p, binary) in &binaries {
            let folder = if version == "fmi2" { p.fmi2 } else { p.fmi3 };
            add(
                &mut zip,
                &format!("binaries/{folder}/{identifier}.{}", p.extension),
                binary,
            )?;
        }
        add(&mut zip, "resources/model.toml", text.as_bytes())?;
        add(&mut zip, "documentation/index.html", docs.as_bytes())?;
        zip.finish().map_err(|e| e.to_string())?;
        eprintln!(
            "xtask: wrote {} ({} variables; binaries for {})",
            path.display(),
            vars.len(),
            binaries
                .iter()
                .map(|(p, _)| if version == "fmi2" { p.fmi2 } else { p.fmi3 })
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}
