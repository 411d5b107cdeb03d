use tendon_core::network::Network;
use tendon_core::simulator::{Simulator, SimulatorSettings};
fn main() {
    let mut net = Network::<f64, 16, 24>::new();
    let mut joints = [None; 6];
    let built = tendon_builtin::build(tendon_builtin::THESIS_PDM, &mut net, &mut joints).unwrap();
    let joints: Vec<_> = joints.iter().flatten().copied().collect();
    let mut sim = Simulator::<f64, 16, 24, 6>::new(net, &joints, SimulatorSettings { solver: built.solver, ..SimulatorSettings::default() }).unwrap();
    let mut total = 0; let mut hist = [0usize; 12];
    for k in 1..=240i64 {
        let angle = ((k % 120) - 60).abs() as f64 - 30.0;
        sim.set_joint_angle(0, angle).unwrap();
        let it = sim.step(1e-3).unwrap().solution.iterations;
        total += it; hist[it.min(11)] += 1;
        if k < 70 { print!("{angle}:{it} "); }
    }
    println!("\ntotal {total} hist {hist:?}");
}
