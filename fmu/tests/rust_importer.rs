//! Both FMUs (`cargo xtask fmu`) imported by the `fmi` crate (rust-fmi), an independent
//! FMI importer: a run with an excitation step and a moving joint must equal the core's
//! own simulator on the same model and inputs, bit for bit (the FMU is a thin shell), and
//! two instances in one process must not interfere.

use std::path::{Path, PathBuf};
use std::process::Command;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common as _};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
use tendon_core::simulator::{Simulator, SimulatorSettings};
use tendon_fmu::instance::{MAX_ELEMENTS, MAX_JOINTS, MAX_NODES};
use tendon_fmu::variables::variables;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

const STEPS: usize = 60;
const H: f64 = 1e-3;

fn angle(k: usize) -> f64 {
    0.4 * (k as f64 / 15.0).sin()
}

/// The core simulator itself on the packaged model: the reference.
fn reference() -> Vec<f64> {
    let text =
        std::fs::read_to_string(root().join("models/muscle/ecrl_to_two_tendons.toml")).unwrap();
    let model = tendon_model::Model::parse(&text, "ecrl", MAX_NODES, MAX_ELEMENTS).unwrap();
    let (net, joints) = model.build::<f64, MAX_NODES, MAX_ELEMENTS>().unwrap();
    let mut sim = Simulator::<f64, MAX_NODES, MAX_ELEMENTS, MAX_JOINTS>::new(
        net,
        &joints,
        SimulatorSettings {
            solver: model.solver.settings(),
            ..SimulatorSettings::default()
        },
    )
    .unwrap();
    sim.set_excitation(0, 1.0).unwrap();
    (0..STEPS)
        .map(|k| {
            sim.set_joint_angle(0, angle(k)).unwrap();
            sim.step(H).unwrap().solution.force[0]
        })
        .collect()
}

fn vr(name: &str) -> u32 {
    let text =
        std::fs::read_to_string(root().join("models/muscle/ecrl_to_two_tendons.toml")).unwrap();
    let model = tendon_model::Model::parse(&text, "ecrl", MAX_NODES, MAX_ELEMENTS).unwrap();
    variables(&model)
        .into_iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("{name}"))
        .vr
}

fn with_lowercase_base_units(fmu: &[u8]) -> Vec<u8> {
    use std::io::{Read, Write};
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(fmu)).unwrap();
    let mut out = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for i in 0..archive.len() {
        let mut f = archive.by_index(i).unwrap();
        let mut data = Vec::new();
        f.read_to_end(&mut data).unwrap();
        if f.name() == "modelDescription.xml" {
            let xml = String::from_utf8(data).unwrap();
            assert!(
                xml.contains(" A=\"1\""),
                "the description uses the standard's BaseUnit A"
            );
            data = xml
                .replace(" A=\"", " a=\"")
                .replace(" K=\"", " k=\"")
                .into_bytes();
        }
        out.start_file(f.name(), zip::write::SimpleFileOptions::default())
            .unwrap();
        out.write_all(&data).unwrap();
    }
    out.finish().unwrap().into_inner()
}

/// `cargo xtask fmu`, once for all the tests of this file: two of them building at once
/// rewrote the archive the other was reading.
fn build_fmus() {
    static BUILT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let built = BUILT.get_or_init(|| {
        Command::new(env!("CARGO"))
            .args(["xtask", "fmu"])
            .current_dir(root())
            .status()
            .is_ok_and(|s| s.success())
    });
    assert!(*built, "cargo xtask fmu failed");
}

#[test]
fn fmi_crate_runs_both_fmus_like_the_core() {
    build_fmus();
    let expected = reference();
    let (exc, ang, force) = (
        vr("muscle.ecrl.excitation"),
        vr("joint.index_mcp.angle"),
        vr("muscle.ecrl.force"),
    );

    // FMI 2.0, two instances stepped interleaved.
    let import: Fmi2Import =
        fmi::import::from_path(root().join("target/fmu/fmi2/TendonNetwork.fmu")).unwrap();
    let mut a = import.instantiate_cs("a", false, true).unwrap();
    let mut b = import.instantiate_cs("b", false, true).unwrap();
    for i in [&mut a, &mut b] {
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
    }
    a.set_real(&[exc], &[1.0]).unwrap();
    b.set_real(&[exc], &[0.02]).unwrap();
    let mut got = Vec::new();
    for k in 0..STEPS {
        let t = k as f64 * H;
        a.set_real(&[ang], &[angle(k)]).unwrap();
        b.set_real(&[ang], &[-angle(k)]).unwrap();
        a.do_step(t, H, true).unwrap();
        b.do_step(t, H, true).unwrap();
        let mut f = [0.0];
        a.get_real(&[force], &mut f).unwrap();
        got.push(f[0]);
    }
    assert_eq!(
        got, expected,
        "FMI 2 via the fmi crate differs from the core simulator"
    );

    // FMI 3.0. rust-fmi's schema (fmi-schema 0.7/0.8) spells BaseUnit's `A` and `K`
    // attributes in lower case and rejects the standard's (fmi3Unit.xsd: "A", "K"), so the
    // importer gets the packaged FMU with only those attribute names lowered; binary,
    // resources and every variable are the FMU's own. (fmpy validates the original.)
    let fmu = std::fs::read(root().join("target/fmu/fmi3/TendonNetwork.fmu")).unwrap();
    let import: Fmi3Import =
        fmi::import::new(std::io::Cursor::new(with_lowercase_base_units(&fmu))).unwrap();
    let mut c = import
        .instantiate_cs("c", false, true, false, false, &[])
        .unwrap();
    c.enter_initialization_mode(None, 0.0, None).unwrap();
    c.exit_initialization_mode().unwrap();
    c.set_float64(&[exc], &[1.0]).unwrap();
    let mut got = Vec::new();
    for k in 0..STEPS {
        c.set_float64(&[ang], &[angle(k)]).unwrap();
        let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
        c.do_step(
            k as f64 * H,
            H,
            true,
            &mut ev,
            &mut term,
            &mut early,
            &mut last,
        )
        .unwrap();
        assert!(!ev && !term && !early && (last - (k + 1) as f64 * H).abs() < 1e-12);
        let mut f = [0.0];
        c.get_float64(&[force], &mut f).unwrap();
        got.push(f[0]);
    }
    assert_eq!(
        got, expected,
        "FMI 3 via the fmi crate differs from the core simulator"
    );
    // A bad step is refused with an error, not a crash.
    let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
    assert!(c
        .do_step(
            STEPS as f64 * H,
            -1.0,
            true,
            &mut ev,
            &mut term,
            &mut early,
            &mut last
        )
        .is_err());
}

/// Outputs read after an input change do not depend on the size of the steps before it
/// (the instant response of the state: each fiber keeps its velocity and activation). Two
/// instances driven alike, one with 20 ms steps and one with 1 ms steps, then bent to the
/// same new angle, read the same torque to within 1 %; the torque responds to the bend.
#[test]
fn outputs_after_an_input_change_do_not_depend_on_the_step_size() {
    build_fmus();
    let (exc, ang, torque) = (
        vr("muscle.ecrl.excitation"),
        vr("joint.index_mcp.angle"),
        vr("joint.index_mcp.torque"),
    );
    let import: Fmi2Import =
        fmi::import::from_path(root().join("target/fmu/fmi2/TendonNetwork.fmu")).unwrap();
    let read = |h: f64| {
        let mut i = import.instantiate_cs("step", false, true).unwrap();
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        i.set_real(&[exc], &[1.0]).unwrap();
        let steps = (0.2 / h).round() as usize;
        for k in 0..steps {
            let t = k as f64 * h;
            i.set_real(&[ang], &[0.3 * (t + h) / 0.2]).unwrap();
            i.do_step(t, h, true).unwrap();
        }
        let (mut before, mut after) = ([0.0], [0.0]);
        i.get_real(&[torque], &mut before).unwrap();
        i.set_real(&[ang], &[-0.2]).unwrap();
        i.get_real(&[torque], &mut after).unwrap();
        (before[0], after[0])
    };
    let (coarse_before, coarse) = read(0.02);
    let (fine_before, fine) = read(0.001);
    eprintln!("torque after the bend: {coarse} N·m (20 ms steps) and {fine} N·m (1 ms); before it {coarse_before} and {fine_before}");
    assert!(
        (coarse - fine).abs() <= 0.01 * fine.abs(),
        "{coarse} vs {fine} N·m"
    );
    assert!(
        (coarse - coarse_before).abs() > 0.05 * coarse_before.abs(),
        "the bend changes the torque: {coarse_before} → {coarse}"
    );
}
