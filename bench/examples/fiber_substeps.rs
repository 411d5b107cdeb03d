//! Cost of the fiber integrator's sub-steps on the host: a stimulator's muscle–tendon unit
//! (F_max 250 N, l_opt 7 cm, tendon slack 18 cm, pennation 0.2 rad, held at 25.2 cm) driven
//! from 0.05 to 0.9 and stepped over 0.4 s, and the ECRL transfer model under the firmware's
//! FES schedule for 1.5 s, at 20 ms and 1 ms steps, with the default budget (16 solves a
//! step) and with one BDF2 step per call: time per step, solves per step (mean and most).
//! `cargo run --release -p tendon-bench --example fiber_substeps` (BENCHMARKS.md).
use std::time::Instant;
use tendon_core::muscle::fes::Stimulation;
use tendon_core::muscle::thelen2003::Thelen2003;
use tendon_core::network::Network;
use tendon_core::real::Real;
use tendon_core::simulator::{Simulator, SimulatorSettings};

fn settings<T: Real>(max_count: u32) -> SimulatorSettings<T> {
    let mut s = SimulatorSettings::default();
    s.fiber_substeps.max_count = max_count;
    s
}

/// (ns per step, mean solves, most solves) over `repeats` runs of `run`, which returns the
/// solves of each step.
fn measure(repeats: usize, mut run: impl FnMut() -> Vec<u32>) -> (f64, f64, u32) {
    let mut solves = run();
    let start = Instant::now();
    for _ in 0..repeats {
        solves = run();
    }
    let ns = start.elapsed().as_nanos() as f64 / (repeats * solves.len()) as f64;
    let mean = solves.iter().sum::<u32>() as f64 / solves.len() as f64;
    (ns, mean, solves.iter().copied().max().unwrap_or(0))
}

fn unit(max_count: u32, dt: f64) -> Vec<u32> {
    let m = Thelen2003::new(250.0, 0.07, 0.18, 0.2).expect("muscle");
    let mut net = Network::<f64, 2, 1>::new();
    let o = net.add_node(0.0, 0.0, true).expect("node");
    let i = net.add_node(0.252, 0.0, true).expect("node");
    net.add_muscle(o, i, m, 0.05, true).expect("muscle");
    let mut sim = Simulator::<f64, 2, 1, 0>::new(net, &[], settings(max_count)).expect("sim");
    sim.set_excitation(0, 0.9).expect("excitation");
    let steps = (0.4 / dt).round() as usize;
    (0..steps)
        .map(|_| sim.step(dt).expect("step").solves)
        .collect()
}

/// The firmware's FES schedule (examples/firmware-cortex-m): 20 mA/s up to 6 mA, 300 µs,
/// 40 Hz, the index joint at 0.3 sin(6t) rad.
fn fes<T: Real>(max_count: u32, dt: f64) -> Vec<u32> {
    let spec = tendon_builtin::spec(tendon_builtin::ECRL_TO_TWO_TENDONS).expect("model");
    let mut s = settings::<T>(max_count);
    s.solver = spec.solver.settings();
    let mut sim = Simulator::<T, 8, 8, 2>::from_spec(spec, s).expect("sim");
    let steps = (1.5 / dt).round() as usize;
    (0..steps)
        .map(|k| {
            let t = k as f64 * dt;
            let amplitude = if t < 0.3 { 20.0 * t } else { 6.0 };
            let stimulation = Stimulation {
                amplitude: T::from_f64(amplitude),
                pulse_width: T::from_f64(300.0),
                frequency: T::from_f64(40.0),
            };
            sim.set_stimulation(0, stimulation).expect("stimulation");
            sim.set_joint_angle(0, T::from_f64(0.3 * (6.0 * t).sin()))
                .expect("angle");
            sim.step(T::from_f64(dt)).expect("step").solves
        })
        .collect()
}

fn main() {
    println!(
        "| workload | step | budget (solves) | time per step | solves per step, mean | most |"
    );
    println!("|---|---|---|---|---|---|");
    for (name, f) in [
        (
            "stimulator muscle, 0.05 → 0.9",
            unit as fn(u32, f64) -> Vec<u32>,
        ),
        ("ECRL transfer, FES schedule", fes::<f64>),
        ("ECRL transfer, FES schedule, f32", fes::<f32>),
    ] {
        for dt in [0.02, 0.001] {
            for budget in [16, 1] {
                let repeats = if dt > 0.01 { 200 } else { 10 };
                let (ns, mean, most) = measure(repeats, || f(budget, dt));
                println!(
                    "| {name} | {} ms | {budget} | {:.2} µs | {mean:.2} | {most} |",
                    dt * 1e3,
                    ns / 1e3
                );
            }
        }
    }
}
