//! `cargo xtask fmu [--model FILE.toml] [--out DIR]`: packages the FMI 2.0 and FMI 3.0
//! co-simulation FMUs `DIR/fmi2/TendonNetwork.fmu` and `DIR/fmi3/TendonNetwork.fmu` (DIR
//! defaults to `target/fmu`) from one
//! release build of `tendon-fmu` (the library exports both versions' symbols) and a model
//! file (default: `models/muscle/ecrl_to_two_tendons.toml`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use tendon_fmu::variables::{variables, Causality, Variable};

fn documentation(vars: &[Variable], model: &str) -> String {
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
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>TendonNetwork FMU</title></head><body>\n\
<h1>TendonNetwork</h1>\n<p>One muscle driving several tendons, from the <code>tendon</code> project: the model file <code>resources/model.toml</code> \
(packaged from <code>{model}</code>) is solved for its network equilibrium at every communication step, with Thelen 2003 muscles \
(OpenSim 4.6 defaults), exact first-order activation dynamics, fiber force–velocity (backward Euler) and an FES front end \
(Riener 1996 recruitment and force–frequency; its default constants are illustrative).</p>\n\
<p>Co-simulation only. Inputs are held over a step; outputs reflect inputs set before <code>DoStep</code> (the equilibrium is \
re-solved). A step without an equilibrium returns Discard and keeps the state. FMU state get/set/serialize is supported; \
instances share nothing. Units are SI; angles are shown in degrees.</p>\n\
<p>{inputs} inputs, {outputs} outputs.</p>\n<table border=\"1\"><tr><th>name</th><th>value reference</th><th>causality</th><th>type</th><th>unit</th><th>description</th></tr>\n{rows}</table>\n</body></html>\n"
    )
}

fn add(zip: &mut zip::ZipWriter<std::fs::File>, name: &str, data: &[u8]) -> Result<(), String> {
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file(name, opts).map_err(|e| e.to_string())?;
    zip.write_all(data).map_err(|e| e.to_string())
}

pub fn run(args: &[String]) -> Result<(), String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut model_path = root.join("models/muscle/ecrl_to_two_tendons.toml");
    let mut out_dir = root.join("target/fmu");
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--model" => model_path = PathBuf::from(it.next().ok_or("--model needs a file")?),
            "--out" => out_dir = PathBuf::from(it.next().ok_or("--out needs a directory")?),
            other => return Err(format!("unknown argument {other:?} (usage: cargo xtask fmu [--model FILE.toml] [--out DIR])")),
        }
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
    let status = Command::new("cargo")
        .args(["build", "--release", "--locked", "-p", "tendon-fmu"])
        .current_dir(&root)
        .status()
        .map_err(|e| e.to_string())?;
    if !status.success() {
        return Err("cargo build of tendon-fmu failed".into());
    }
    let so = root.join("target/release/libtendon_fmu.so");
    let binary = std::fs::read(&so).map_err(|e| format!("{}: {e}", so.display()))?;
    let name = model_path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .to_string();
    let docs = documentation(&vars, &model_path.display().to_string());
    for (version, platform, description) in [
        (
            "fmi2",
            "linux64",
            tendon_fmu::description::fmi2(&vars, &name),
        ),
        (
            "fmi3",
            "x86_64-linux",
            tendon_fmu::description::fmi3(&vars, &name),
        ),
    ] {
        let dir = out_dir.join(version);
        std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
        let path = dir.join("TendonNetwork.fmu");
        let file = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut zip = zip::ZipWriter::new(file);
        add(&mut zip, "modelDescription.xml", description.as_bytes())?;
        add(
            &mut zip,
            &format!("binaries/{platform}/TendonNetwork.so"),
            &binary,
        )?;
        add(&mut zip, "resources/model.toml", text.as_bytes())?;
        add(&mut zip, "documentation/index.html", docs.as_bytes())?;
        zip.finish().map_err(|e| e.to_string())?;
        eprintln!("xtask: wrote {} ({} variables)", path.display(), vars.len());
    }
    Ok(())
}
