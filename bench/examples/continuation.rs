//! Newton iterations per posture on the nonlinear PDM sweep of the `pdm_warm_step` and
//! `pdm_simulator_step` workloads (Toe1 swept ±30° in 1° steps, 240 postures), each solve
//! started from the last equilibrium (`solve_into` with a warm start) or from the
//! simulator's extrapolation along the path (`core-nostd/src/continuation.rs`), in f64 and
//! f32 (the firmware's).
//! `cargo run --release -p tendon-bench --example continuation` (BENCHMARKS.md).
use tendon_core::dofs::DofVector;
use tendon_core::equilibrium::solve;
use tendon_core::network::Network;
use tendon_core::real::Real;
use tendon_core::simulator::{Simulator, SimulatorSettings};

fn sweep<T: Real>(label: &str) {
    let mut net = Network::<T, 16, 24>::new();
    let mut joints = [None; 6];
    let built = tendon_builtin::build(tendon_builtin::THESIS_PDM, &mut net, &mut joints)
        .expect("built-in model");
    let joints: Vec<_> = joints.iter().flatten().copied().collect();
    let mut sim = Simulator::<T, 16, 24, 6>::new(
        net,
        &joints,
        SimulatorSettings {
            solver: built.solver,
            ..SimulatorSettings::default()
        },
    )
    .expect("simulator");
    let mut warm: DofVector<T, 16> = solve(&net, None, &built.solver).expect("solve").positions;
    let (mut plain, mut path, mut postures) = (0usize, 0usize, 0usize);
    for k in 1..=240i64 {
        let angle = T::from_f64((((k % 120) - 60).abs() as f64 - 30.0).to_radians());
        joints[0].place(&mut net, angle).expect("place");
        let s = solve(&net, Some(&warm), &built.solver).expect("solve");
        sim.set_joint_angle(0, angle).expect("angle");
        let out = *sim.step(T::from_f64(1e-3)).expect("step");
        plain += s.iterations;
        path += out.solution.iterations;
        postures += 1;
        warm = s.positions;
    }
    println!(
        "{label}: {postures} postures, Newton iterations per posture {:.2} from the last equilibrium, {:.2} from the path's extrapolation",
        plain as f64 / postures as f64,
        path as f64 / postures as f64
    );
}

fn main() {
    sweep::<f64>("f64 (tolerance 1e-11)");
    sweep::<f32>("f32 (tolerance 1e-5)");
}
