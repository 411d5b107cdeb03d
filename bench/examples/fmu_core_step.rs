//! The core simulator's share of the FMU's set–step–get loop: the default FMU model
//! (`models/muscle/ecrl_to_two_tendons.toml`) in a simulator of the FMU's capacities and
//! settings, at 1 ms steps and an excitation of 0.5 after 0.5 s to settle, the two joint
//! angles set (moving at 1 Hz, as `fmu/harness/fmu_harness.c --time` moves them), stepped,
//! and the outputs read: the median of 7 runs of 5000 steps, ns per step. Compare with the
//! harness's figures (BENCHMARKS.md):
//! `cargo run --release -p tendon-bench --example fmu_core_step`.
use std::time::Instant;
use tendon_core::simulator::{Simulator, SimulatorSettings};
use tendon_fmu::instance::{MAX_ELEMENTS, MAX_JOINTS, MAX_NODES};

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/muscle/ecrl_to_two_tendons.toml"
    );
    let text = std::fs::read_to_string(path).expect("the default model");
    let model = tendon_model::Model::parse(&text, path, MAX_NODES, MAX_ELEMENTS).expect("model");
    let (net, joints) = model
        .build::<f64, MAX_NODES, MAX_ELEMENTS>()
        .expect("network");
    let settings = SimulatorSettings {
        solver: model.solver.settings(),
        ..SimulatorSettings::default()
    };
    let mut sim =
        Simulator::<f64, MAX_NODES, MAX_ELEMENTS, MAX_JOINTS>::new(net, &joints, settings)
            .expect("simulator");
    sim.set_excitation(0, 0.5).expect("excitation");
    let (h, mut t) = (1e-3, 0.0);
    for _ in 0..500 {
        sim.step(h).expect("step");
        t += h;
    }
    let mut samples = Vec::new();
    let mut sink = 0.0;
    for _ in 0..7 {
        let start = Instant::now();
        for _ in 0..5000 {
            for j in 0..sim.joint_count() {
                let angle = 0.3 * (std::f64::consts::TAU * t + j as f64).sin();
                sim.set_joint_angle(j, angle).expect("angle");
            }
            let o = sim.step(h).expect("step");
            sink += o.solution.force.iter().sum::<f64>() + o.joint_torque.iter().sum::<f64>();
            t += h;
        }
        samples.push(start.elapsed().as_nanos() as f64 / 5000.0);
    }
    samples.sort_by(f64::total_cmp);
    println!(
        "core simulator: set {} joint angles + step + outputs, moving: {:.0} ns (checksum {sink:.3e})",
        sim.joint_count(),
        samples[3]
    );
}
