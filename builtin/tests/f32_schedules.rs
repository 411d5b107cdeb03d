//! The simulator in f32 (what the firmware runs; the firmware equals the host f32 build bit
//! for bit, `firmware_qemu.rs`) against f64, on an FES schedule for every built-in: 100
//! steps of 10 ms, the stimulation ramped 0 → 8 mA (300 µs, 40 Hz) on every muscle, all
//! joints closing 0 → 0.6 rad with joint 0 blocked at 0.2 rad. Every f32 step must converge,
//! and "converged" is re-derived outside the solver (each free node's balance from the
//! reported positions and forces, within 1e-3 of the largest force, the f32 promise);
//! joint torques and element forces agree with f64 within 1e-3 of the run's largest.

mod common;

use common::imbalance;
use tendon_core::muscle::fes::Stimulation;
use tendon_core::network::Network;
use tendon_core::posture::Joint;
use tendon_core::simulator::{Simulator, SimulatorSettings};
use tendon_core::Real;

const N: usize = 16;
const E: usize = 24;
const J: usize = 4;
const STEPS: usize = 100;

/// (element forces, joint torques) per step.
type Run = Vec<(Vec<f64>, Vec<f64>)>;

fn run<T: Real>(id: u32) -> Option<Run> {
    let mut net = Network::<T, N, E>::new();
    let mut joints = [None; J];
    let built = tendon_builtin::build(id, &mut net, &mut joints).unwrap();
    let joints: Vec<Joint<T>> = joints.iter().flatten().copied().collect();
    if joints.is_empty() {
        return None;
    }
    let settings = SimulatorSettings {
        solver: built.solver,
        ..SimulatorSettings::default()
    };
    let mut sim = Simulator::<T, N, E, J>::new(net, &joints, settings).unwrap();
    let muscles: Vec<usize> = (0..sim.network().elements().len())
        .filter(|&e| sim.is_muscle(e))
        .collect();
    let mut out = Vec::new();
    for k in 0..STEPS {
        let s = k as f64 / (STEPS - 1) as f64;
        for &m in &muscles {
            let stim = Stimulation {
                amplitude: T::from_f64(8.0 * s),
                pulse_width: T::from_f64(300.0),
                frequency: T::from_f64(40.0),
            };
            sim.set_stimulation(m, stim).unwrap();
        }
        for j in 0..joints.len() {
            let rad = if j == 0 { (0.6 * s).min(0.2) } else { 0.6 * s };
            sim.set_joint_angle(j, T::from_f64(rad)).unwrap();
        }
        let o = *sim.step(T::from_f64(0.01)).unwrap_or_else(|e| {
            panic!("model {id} ({}) step {k}: {e}", core::any::type_name::<T>())
        });
        assert!(
            o.solution.converged,
            "model {id} ({}) step {k}: not converged",
            core::any::type_name::<T>()
        );
        let (worst, largest) = imbalance(sim.network(), &o);
        let promise = if T::EPSILON.to_f64() < 1e-10 {
            1e-6
        } else {
            1e-3
        };
        assert!(worst <= 1.01 * promise * largest, "model {id} ({}) step {k}: reported converged, but a node is out of balance by {worst} N of {largest} N", core::any::type_name::<T>());
        let forces = o.solution.force[..sim.network().elements().len()]
            .iter()
            .map(|f| f.to_f64())
            .collect();
        let torques = o.joint_torque[..joints.len()]
            .iter()
            .map(|t| t.to_f64())
            .collect();
        out.push((forces, torques));
    }
    Some(out)
}

#[test]
fn f32_follows_f64_on_every_builtin_schedule() {
    for id in 0..tendon_builtin::COUNT {
        let (Some(a), Some(b)) = (run::<f64>(id), run::<f32>(id)) else {
            continue;
        };
        let largest = |i: usize| {
            a.iter()
                .flat_map(|r| if i == 0 { r.0.iter() } else { r.1.iter() })
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let (fmax, tmax) = (largest(0), largest(1));
        let (mut df, mut dt) = (0.0f64, 0.0f64);
        for (x, y) in a.iter().zip(&b) {
            df =
                x.0.iter()
                    .zip(&y.0)
                    .fold(df, |m, (p, q)| m.max((p - q).abs() / fmax));
            dt = x.1.iter().zip(&y.1).fold(dt, |m, (p, q)| {
                m.max((p - q).abs() / tmax.max(f64::MIN_POSITIVE))
            });
        }
        eprintln!("model {id}: f32 vs f64 over {STEPS} steps: forces {df:.2e} of {fmax:.1} N, torques {dt:.2e} of {tmax:.3}");
        assert!(
            df <= 1e-3 && dt <= 1e-3,
            "model {id}: forces {df:.2e}, torques {dt:.2e} of the largest"
        );
    }
}
