//! What the built-in models' tests share: "balanced" re-derived from outside the solver.

use tendon_core::equilibrium::FLOOR_CAP_F64;
use tendon_core::network::Network;
use tendon_core::simulator::{Outputs, Simulator, SimulatorSettings};
use tendon_core::Real;

/// Built-in model `model` as a simulator in precision `T` at rest: its model file's solver
/// settings, the rest default.
#[allow(dead_code)] // (each test file includes this module; not every one steps a model)
pub fn built<T: Real, const N: usize, const E: usize, const J: usize>(
    model: u32,
) -> Simulator<T, N, E, J> {
    let mut net = Network::<T, N, E>::new();
    let mut joints = [None; J];
    let built = tendon_builtin::build(model, &mut net, &mut joints).unwrap();
    let joints: Vec<_> = joints.iter().flatten().copied().collect();
    let settings = SimulatorSettings {
        solver: built.solver,
        ..SimulatorSettings::default()
    };
    Simulator::new(net, &joints, settings).unwrap()
}

/// The largest out-of-balance force at a free node of `net` (loads and the reported element
/// forces along the reported positions), and the largest force acting.
#[allow(dead_code)]
pub fn imbalance<T: Real, const N: usize, const E: usize, const J: usize>(
    net: &Network<T, N, E>,
    o: &Outputs<T, N, E, J>,
) -> (f64, f64) {
    let mut f: Vec<[f64; 2]> = net
        .loads()
        .iter()
        .map(|l| [l[0].to_f64(), l[1].to_f64()])
        .collect();
    let mut largest = f
        .iter()
        .fold(0.0f64, |m, l| m.max(l[0].abs()).max(l[1].abs()));
    for (k, e) in net.elements().iter().enumerate() {
        let (a, b) = (
            o.solution.positions.node(e.from),
            o.solution.positions.node(e.to),
        );
        let (dx, dy) = ((b[0] - a[0]).to_f64(), (b[1] - a[1]).to_f64());
        let l = dx.hypot(dy);
        let t = o.solution.force[k].to_f64();
        largest = largest.max(t.abs());
        if l > 0.0 {
            f[e.from] = [f[e.from][0] + t * dx / l, f[e.from][1] + t * dy / l];
            f[e.to] = [f[e.to][0] - t * dx / l, f[e.to][1] - t * dy / l];
        }
    }
    let worst = net
        .nodes()
        .iter()
        .enumerate()
        .filter(|(_, n)| !n.fixed)
        .fold(0.0f64, |m, (i, _)| m.max(f[i][0].abs()).max(f[i][1].abs()));
    (worst, largest)
}

/// The convergence test's promise in f64, restated from docs/nonlinear-mode.md: each free
/// node balanced within `FLOOR_CAP_F64` (1e-6) of the largest force acting or, where that is
/// larger, of the strongest muscle's F_max (a network whose forces fell to the rounding of
/// its stiff elements); the tolerance, 1e-11 of the forces, lies within the 1 % the callers
/// allow on top.
#[allow(dead_code)]
pub fn promise(largest: f64, f_max: f64) -> f64 {
    FLOOR_CAP_F64 * largest.max(f_max)
}
