//! A stepped sweep through the simulator ends, at every posture, where a fresh solve of that
//! posture from the drawn configuration does: the same element forces within 1e-6 of the
//! largest. Every built-in with joints: joint 0 from −30° to 60° by 5° while the other
//! joints are held at −30°, 0°, 30°, 60° in turn, in one continuous run, with 1 and with 10
//! steps per posture (quasi-static fibers, activations held, so each step is a statics
//! problem whose answer a fresh solve gives independently of the path).

use tendon_core::equilibrium::{self, Settings};
use tendon_core::network::Network;
use tendon_core::posture::Joint;
use tendon_core::simulator::{FiberDynamics, Simulator, SimulatorSettings};

const N: usize = 16;
const E: usize = 24;
const J: usize = 4;

fn builtin(id: u32) -> (Network<f64, N, E>, Vec<Joint<f64>>, Settings<f64>) {
    let mut net = Network::new();
    let mut joints = [None; J];
    let built = tendon_builtin::build(id, &mut net, &mut joints).unwrap();
    (
        net,
        joints.iter().flatten().copied().collect(),
        built.solver,
    )
}

/// Element forces of a fresh solve of `net` with the joints at `angles` (degrees).
fn fresh(
    net: &Network<f64, N, E>,
    joints: &[Joint<f64>],
    angles: &[f64],
    settings: &Settings<f64>,
) -> Vec<f64> {
    let mut posed = *net;
    for (j, a) in joints.iter().zip(angles) {
        j.place(&mut posed, a.to_radians()).unwrap();
    }
    let s = equilibrium::solve(&posed, None, settings).unwrap();
    assert!(s.converged, "fresh solve at {angles:?} did not converge");
    s.force[..net.elements().len()].to_vec()
}

#[test]
fn every_stepped_sweep_equals_fresh_solves() {
    let mut worst_overall = 0.0f64;
    for id in 0..tendon_builtin::COUNT {
        let (net, joints, solver) = builtin(id);
        if joints.is_empty() {
            continue;
        }
        for steps in [1, 10] {
            let settings = SimulatorSettings {
                solver,
                fiber_dynamics: FiberDynamics::Quasistatic,
                ..SimulatorSettings::default()
            };
            let mut sim = Simulator::<f64, N, E, J>::new(net, &joints, settings).unwrap();
            let (mut worst, mut postures, mut off) = (0.0f64, 0, Vec::new());
            let others: &[f64] = if joints.len() > 1 {
                &[-30.0, 0.0, 30.0, 60.0]
            } else {
                &[0.0]
            };
            for &other in others {
                for k in 0..=18 {
                    let mut angles = vec![other; joints.len()];
                    angles[0] = -30.0 + 5.0 * k as f64;
                    for (j, a) in angles.iter().enumerate() {
                        sim.set_joint_angle(j, a.to_radians()).unwrap();
                    }
                    for _ in 0..steps {
                        sim.step(0.01)
                            .unwrap_or_else(|e| panic!("model {id}, {angles:?}: {e}"));
                    }
                    let o = sim.outputs();
                    assert!(
                        o.solution.converged,
                        "model {id}, {angles:?}: the step did not converge"
                    );
                    // The guarantee itself: every strut triangle as drawn (the implant never
                    // passes through the node that pulls on it).
                    let x = &o.solution.positions;
                    for t in sim.network().triangles() {
                        assert!(
                            {
                                let (p, q, r) = t.nodes();
                                t.kept(x.node(p), x.node(q), x.node(r))
                            },
                            "model {id}, {angles:?}: triangle {t:?} inverted"
                        );
                    }
                    let want = fresh(&net, &joints, &angles, &solver);
                    let scale = want.iter().fold(0.0f64, |m, f| m.max(f.abs()));
                    let d = want
                        .iter()
                        .zip(&o.solution.force)
                        .fold(0.0f64, |m, (w, g)| m.max((w - g).abs()))
                        / scale;
                    if d > 1e-6 {
                        off.push(format!("{angles:?}: {d:.2e}"));
                    }
                    worst = worst.max(d);
                    postures += 1;
                }
            }
            eprintln!("model {id}, {steps} step(s) per posture: {postures} postures, worst {worst:.2e} of the largest force, {} off", off.len());
            assert!(off.is_empty(), "model {id}, {steps} step(s) per posture: stepped ≠ fresh at {} of {postures} postures: {off:?}", off.len());
            worst_overall = worst_overall.max(worst);
        }
    }
    eprintln!("worst difference over all built-ins: {worst_overall:.2e} of the largest force");
}
