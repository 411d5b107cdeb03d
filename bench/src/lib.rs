//! Benchmark workloads: each is built once and then called repeatedly, one call = the unit
//! the figure is reported for. Shared by `cargo bench -p tendon-bench` (criterion) and
//! `tendon bench --json`, so both measure the same code.

use tendon_core::dofs::DofVector;
use tendon_core::equilibrium::{solve, solve_into, Settings, Solution};
use tendon_core::muscle::fes::Stimulation;
use tendon_core::network::Network;
use tendon_core::posture::Joint;
use tendon_core::simulator::{Simulator, SimulatorSettings};
use tendon_core::thesis::{posture, ThesisNetwork};

pub const NAMES: [(&str, &str); 9] = [
    ("thesis_y_posture", "thesis Y network (F.2.1), one posture: two-pass linear solve with pinv"),
    ("thesis_pdm_posture", "thesis PDM network (F.2.2), one posture"),
    ("pdm_warm_step", "nonlinear PDM (anatomical slack lengths), Toe1 moved 1°, warm-started from the previous posture"),
    ("pdm_simulator_step", "nonlinear PDM through the per-timestep simulator (what the FMU, the C ABI and firmware call): Toe1 moved 1° per 1 ms step, the start extrapolated along the path"),
    ("pdm_cold_solve", "nonlinear PDM, one posture solved from the drawn configuration"),
    ("muscle_step", "per-timestep step of the ECRL muscle driving two tendons (FES input, force-velocity, 1 ms)"),
    ("four_endpoint_pdm_step", "human ECRL to four fingers through the hierarchical PDM, one finger moved 1°, warm-started"),
    ("pdm_sweep_rows", "nonlinear PDM, the sweep's 270 postures (Toe1 −29…60° for Toe2 −30°, 0°, 60°) in turn, each warm-started from the one before, as Python's Model.sweep does: one call = one posture"),
    ("pdm_drawn_solve", "nonlinear PDM at its drawn posture solved from the drawn configuration, as Python's Model.solve() does"),
];

/// The postures of the nonlinear PDM sweep, degrees: Toe1 −29…60° for each Toe2 posture
/// (−30°, 0°, 60°), in order.
pub fn pdm_sweep_postures() -> Vec<(f64, f64)> {
    [-30.0, 0.0, 60.0]
        .iter()
        .flat_map(|&t2| (1..=90).map(move |i| (-30.0 + i as f64, t2)))
        .collect()
}

const N: usize = 16;
const E: usize = 24;
const J: usize = 6;

fn builtin(id: u32) -> (Network<f64, N, E>, Vec<Joint<f64>>, Settings<f64>) {
    let mut net = Network::new();
    let mut joints = [None; J];
    let built = tendon_builtin::build(id, &mut net, &mut joints).expect("built-in model");
    (
        net,
        joints.iter().flatten().copied().collect(),
        built.solver,
    )
}

/// A workload: call `run` repeatedly; it returns a value to keep the optimiser honest.
pub struct Workload {
    pub name: &'static str,
    run: Box<dyn FnMut() -> f64>,
}

impl Workload {
    pub fn run(&mut self) -> f64 {
        (self.run)()
    }
}

/// Sweeps a joint back and forth through ±30° in 1° steps, warm-starting each solve.
fn warm_sweep(id: u32, joint: usize) -> Box<dyn FnMut() -> f64> {
    let (mut net, joints, settings) = builtin(id);
    let mut warm: DofVector<f64, N> = solve(&net, None, &settings).expect("solve").positions;
    // Into one reused buffer (`solve_into`), as a control loop would call it.
    let mut s = Solution::empty();
    let mut k: i64 = 0;
    Box::new(move || {
        k += 1;
        let angle = ((k % 120) - 60).abs() as f64 - 30.0;
        joints[joint]
            .place(&mut net, angle.to_radians())
            .expect("place");
        solve_into(&net, Some(&warm), &settings, &mut s).expect("solve");
        warm = s.positions;
        s.force[0]
    })
}

pub fn workload(name: &str) -> Option<Workload> {
    let run: Box<dyn FnMut() -> f64> = match name {
        "thesis_y_posture" | "thesis_pdm_posture" => {
            let network = if name == "thesis_y_posture" {
                ThesisNetwork::Parallel
            } else {
                ThesisNetwork::Pdm
            };
            let mut k = 0usize;
            Box::new(move || {
                k += 1;
                posture::<f64>(network, k % 100, (k / 100) % 3, 100.0).map_or(f64::NAN, |f| f.toe1)
            })
        }
        "pdm_warm_step" => warm_sweep(tendon_builtin::THESIS_PDM, 0),
        "pdm_simulator_step" => {
            let (net, joints, solver) = builtin(tendon_builtin::THESIS_PDM);
            let mut sim = Simulator::<f64, N, E, J>::new(
                net,
                &joints,
                SimulatorSettings {
                    solver,
                    ..SimulatorSettings::default()
                },
            )
            .expect("simulator");
            let mut k: i64 = 0;
            Box::new(move || {
                k += 1;
                let angle = ((k % 120) - 60).abs() as f64 - 30.0;
                sim.set_joint_angle(0, angle.to_radians()).expect("angle");
                sim.step(1e-3).map_or(f64::NAN, |o| o.solution.force[0])
            })
        }
        "pdm_sweep_rows" => {
            let (mut net, joints, settings) = builtin(tendon_builtin::THESIS_PDM);
            let rows = pdm_sweep_postures();
            let mut s = Solution::empty();
            let mut warm: Option<DofVector<f64, N>> = None;
            let mut k = 0usize;
            Box::new(move || {
                let (t1, t2) = rows[k % rows.len()];
                k += 1;
                joints[0].place(&mut net, t1.to_radians()).expect("place");
                joints[1].place(&mut net, t2.to_radians()).expect("place");
                solve_into(&net, warm.as_ref(), &settings, &mut s).expect("solve");
                warm = Some(s.positions);
                s.force[0]
            })
        }
        "pdm_drawn_solve" => {
            let (net, _, settings) = builtin(tendon_builtin::THESIS_PDM);
            let mut s = Solution::empty();
            Box::new(move || {
                solve_into(&net, None, &settings, &mut s).expect("solve");
                s.force[0]
            })
        }
        "pdm_cold_solve" => {
            let (mut net, joints, settings) = builtin(tendon_builtin::THESIS_PDM);
            let mut s = Solution::empty();
            let mut k: i64 = 0;
            Box::new(move || {
                k += 1;
                joints[0]
                    .place(&mut net, ((k % 90) as f64 - 30.0).to_radians())
                    .expect("place");
                solve_into(&net, None, &settings, &mut s).expect("solve");
                s.force[0]
            })
        }
        "muscle_step" => {
            let (net, joints, solver) = builtin(tendon_builtin::ECRL_TO_TWO_TENDONS);
            let mut sim = Simulator::<f64, N, E, J>::new(
                net,
                &joints,
                SimulatorSettings {
                    solver,
                    ..SimulatorSettings::default()
                },
            )
            .expect("simulator");
            let mut k = 0usize;
            Box::new(move || {
                k += 1;
                let t = (k % 1000) as f64 * 1e-3;
                let amp = 3.0 + 3.0 * (6.0 * t).sin();
                sim.set_stimulation(
                    0,
                    Stimulation {
                        amplitude: amp,
                        pulse_width: 300.0,
                        frequency: 40.0,
                    },
                )
                .expect("stimulation");
                sim.set_joint_angle(0, (20.0 * (3.0 * t).sin()).to_radians())
                    .expect("angle");
                sim.step(1e-3).map_or(f64::NAN, |o| o.solution.force[0])
            })
        }
        "four_endpoint_pdm_step" => warm_sweep(tendon_builtin::HUMAN_PDM, 0),
        _ => return None,
    };
    let name = NAMES.iter().find(|(n, _)| *n == name)?.0;
    Some(Workload { name, run })
}

/// Postures per second of a full thesis PDM sweep (300 postures), as `tendon thesis-sweep`
/// computes them (the sweep itself, not file I/O).
pub fn thesis_sweep_once() -> f64 {
    let mut acc = 0.0;
    for pose in 0..3 {
        for index in 0..100 {
            let l = tendon_core::thesis::muscle_length::<f64>(index);
            acc += posture::<f64>(ThesisNetwork::Pdm, index, pose, 100.0 * (1.0 + l))
                .map_or(0.0, |f| f.toe1 + f.toe2);
        }
    }
    acc
}

/// Worst case against median over posture sweeps of the nonlinear PDM: for each Toe2
/// posture (−30°, 0°, 60°) Toe1 is swept −30…60° in 1° steps, each solve warm-started from
/// the previous posture. Each sweep starts from the equilibrium at its first posture
/// (solved cold beforehand and not counted: that is the `pdm_cold_solve` workload, and the
/// jump from one sweep's end to the next one's start is not a posture step). Each solve is
/// timed alone, the minimum of `repeats` sweeps kept per posture (to strip scheduler noise),
/// then (median ns, worst ns, worst posture's Newton iterations, median iterations).
pub fn pdm_sweep_spread(repeats: usize) -> (f64, f64, usize, usize) {
    let (mut net, joints, settings) = builtin(tendon_builtin::THESIS_PDM);
    let steps = pdm_sweep_postures();
    let mut best = vec![f64::INFINITY; steps.len()];
    let mut iterations = vec![0usize; steps.len()];
    for _ in 0..repeats.max(1) {
        let mut warm: Option<DofVector<f64, N>> = None;
        for (k, (t1, t2)) in steps.iter().enumerate() {
            if k % 90 == 0 {
                joints[0]
                    .place(&mut net, -30.0_f64.to_radians())
                    .expect("place");
                joints[1].place(&mut net, t2.to_radians()).expect("place");
                warm = Some(solve(&net, None, &settings).expect("solve").positions);
            }
            joints[0].place(&mut net, t1.to_radians()).expect("place");
            joints[1].place(&mut net, t2.to_radians()).expect("place");
            let start = std::time::Instant::now();
            let s = solve(&net, warm.as_ref(), &settings).expect("solve");
            best[k] = best[k].min(start.elapsed().as_secs_f64() * 1e9);
            iterations[k] = s.iterations;
            warm = Some(s.positions);
        }
    }
    let mut sorted = best.clone();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let median = sorted[sorted.len() / 2];
    let (worst_k, worst) =
        best.iter().enumerate().fold(
            (0, 0.0),
            |(wk, w), (k, &t)| if t > w { (k, t) } else { (wk, w) },
        );
    let mut its = iterations.clone();
    its.sort_unstable();
    (median, worst, iterations[worst_k], its[its.len() / 2])
}
