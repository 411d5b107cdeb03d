//! Thelen 2003 muscle against OpenSim 4.6 itself (`tests/python/opensim_thelen.py`):
//! curves on a model state, force–velocity both ways (≤ 1e-9), isometric equilibria (≤ 1e-6 relative), and the
//! activation derivative (≤ 1e-9).

use tendon_core::muscle::activation::ActivationDynamics;
use tendon_core::muscle::thelen2003::Thelen2003;
use tendon_crosscheck::*;

struct Muscle {
    fmax: f64,
    lopt: f64,
    lts: f64,
    pennation: f64,
}

fn muscles() -> Vec<Muscle> {
    vec![
        // Holzbaur et al. 2005 ECRL and FDP (index) parameters, and two generic ones.
        Muscle {
            fmax: 304.9,
            lopt: 0.081,
            lts: 0.224,
            pennation: 0.0,
        },
        Muscle {
            fmax: 81.2,
            lopt: 0.0749,
            lts: 0.2724,
            pennation: 0.1222,
        },
        Muscle {
            fmax: 1000.0,
            lopt: 0.1,
            lts: 0.2,
            pennation: 0.3,
        },
        Muscle {
            fmax: 20.0,
            lopt: 0.02,
            lts: 0.05,
            pennation: 0.45,
        },
    ]
}

fn json_muscle(m: &Muscle) -> String {
    format!(
        "{{\"fmax\":{:?},\"lopt\":{:?},\"lts\":{:?},\"pennation\":{:?}}}",
        m.fmax, m.lopt, m.lts, m.pennation
    )
}

fn rel(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / b.abs().max(floor)
}

#[test]
fn curves_equilibria_and_activation_match_opensim() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "opensim"]),
        "curves_equilibria_and_activation_match_opensim",
    ) {
        return;
    }
    let dir = scratch("thelen-opensim");
    let mut rng = Rng(0x7e1e_2003);
    let ms = muscles();
    let mut curves = Vec::new();
    let mut eqs = Vec::new();
    for (i, m) in ms.iter().enumerate() {
        let h = m.lopt * m.pennation.sin();
        for _ in 0..12 {
            let lm = m.lopt * rng.range(0.45, 1.7);
            let cos = (1.0 - (h / lm).powi(2)).sqrt();
            let lt = m.lts * rng.range(0.97, 1.08);
            curves.push((i, lt + lm * cos, lm, rng.range(0.0, 1.0)));
        }
        // Near equilibrium: a tendon force a little off the fiber's isometric force, so
        // the curved concentric and eccentric branches are sampled, not only the
        // linear extrapolations. (The tendon strain is found by bisection on the curve.)
        let t = Thelen2003::new(m.fmax, m.lopt, m.lts, m.pennation).unwrap();
        for _ in 0..12 {
            let lm = m.lopt * rng.range(0.7, 1.3);
            let cos = (1.0 - (h / lm).powi(2)).sqrt();
            let a = rng.range(0.05, 1.0);
            let target_fv = rng.range(-0.1, 1.45);
            let ln = lm / m.lopt;
            let fse =
                (a * t.active_force_length(ln) * target_fv + t.passive_force_length(ln)) * cos;
            let (mut lo, mut hi) = (0.0, 0.2);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if t.tendon_force_length(mid) < fse {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            curves.push((i, m.lts * (1.0 + 0.5 * (lo + hi)) + lm * cos, lm, a));
        }
        for _ in 0..10 {
            let l_mt = m.lts * 1.01 + m.lopt * rng.range(0.6, 1.5);
            eqs.push((i, l_mt, rng.range(0.02, 1.0)));
        }
    }
    let acts: Vec<(f64, f64)> = (0..30)
        .map(|_| (rng.range(0.01, 1.0), rng.range(0.0, 1.0)))
        .collect();
    let q = format!(
        "{{\"curves\":[{}],\"equilibria\":[{}],\"activation\":[{}]}}",
        curves.iter().map(|(i, l, lm, a)| format!("{{\"muscle\":{},\"mtu_length\":{l:?},\"fiber_length\":{lm:?},\"activation\":{a:?}}}", json_muscle(&ms[*i]))).collect::<Vec<_>>().join(","),
        eqs.iter().map(|(i, l, a)| format!("{{\"muscle\":{},\"mtu_length\":{l:?},\"activation\":{a:?}}}", json_muscle(&ms[*i]))).collect::<Vec<_>>().join(","),
        acts.iter().map(|(a, u)| format!("{{\"activation\":{a:?},\"excitation\":{u:?}}}")).collect::<Vec<_>>().join(","),
    );
    std::fs::write(dir.join("q.json"), q).unwrap();
    python(
        "opensim_thelen.py",
        &[
            dir.join("q.json").to_str().unwrap(),
            dir.join("out.json").to_str().unwrap(),
        ],
    );
    let out: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out.json")).unwrap()).unwrap();

    let mut worst_curve: f64 = 0.0;
    let mut worst_fv: f64 = 0.0;
    let mut fv_range = (f64::MAX, f64::MIN);
    let mut branches = [0usize; 4];
    for (k, (i, l_mt, lm, _a)) in curves.iter().enumerate() {
        let m = &ms[*i];
        let t = Thelen2003::new(m.fmax, m.lopt, m.lts, m.pennation).unwrap();
        let r = &out["curves"][k];
        let h = m.lopt * m.pennation.sin();
        let phi = (h / lm).asin();
        let lt = l_mt - lm * phi.cos();
        let strain = lt / m.lts - 1.0;
        let checks = [
            (
                t.active_force_length(lm / m.lopt),
                r["fal"].as_f64().unwrap(),
                1e-3,
            ),
            (
                t.passive_force_length(lm / m.lopt),
                r["fpe"].as_f64().unwrap(),
                1e-3,
            ),
            (strain, r["tendon_strain"].as_f64().unwrap(), 1e-3),
            (
                m.fmax * t.tendon_force_length(strain),
                r["tendon_force"].as_f64().unwrap(),
                1e-3 * m.fmax,
            ),
            (phi, r["pennation"].as_f64().unwrap(), 1e-3),
        ];
        for (j, (ours, theirs, floor)) in checks.iter().enumerate() {
            let d = rel(*ours, *theirs, *floor);
            worst_curve = worst_curve.max(d);
            assert!(
                d <= 1e-9,
                "curve {k} quantity {j}: ours {ours} OpenSim {theirs}"
            );
        }
        // Force–velocity: away from equilibrium OpenSim moves the fiber at the velocity
        // whose f_v balances the tendon; both directions of the relation must agree.
        let a_os = r["activation"].as_f64().unwrap();
        let v_os = r["norm_fiber_velocity"].as_f64().unwrap();
        let fv_os = r["fv"].as_f64().unwrap();
        let fal = t.active_force_length(lm / m.lopt);
        let afalfv =
            t.tendon_force_length(strain) / phi.cos() - t.passive_force_length(lm / m.lopt);
        let fv = &t.force_velocity;
        for (j, (ours, theirs)) in [
            (fv.multiplier(a_os, v_os), fv_os),
            (fv.velocity(a_os, fal, afalfv), v_os),
        ]
        .iter()
        .enumerate()
        {
            let d = rel(*ours, *theirs, 1e-3);
            worst_fv = worst_fv.max(d);
            assert!(
                d <= 1e-9,
                "curve {k} force-velocity {j}: ours {ours} OpenSim {theirs} (a {a_os}, v {v_os})"
            );
        }
        fv_range = (fv_range.0.min(fv_os), fv_range.1.max(fv_os));
        branches[[fv_os <= 0.0, fv_os <= 1.0, fv_os < 0.95 * 1.4, true]
            .iter()
            .position(|&b| b)
            .unwrap()] += 1;
    }
    assert!(
        branches.iter().all(|&n| n >= 3),
        "force-velocity branches sampled (below 0, concentric, eccentric, linear): {branches:?}"
    );
    // The samples must reach every branch: below zero force, concentric, eccentric, linear.
    assert!(
        fv_range.0 < 0.0 && fv_range.1 > 0.95 * 1.4,
        "force-velocity samples cover only {fv_range:?}"
    );
    let mut worst_eq: f64 = 0.0;
    let mut compared = 0;
    for (k, (i, l_mt, a)) in eqs.iter().enumerate() {
        let m = &ms[*i];
        let t = Thelen2003::new(m.fmax, m.lopt, m.lts, m.pennation).unwrap();
        let r = &out["equilibria"][k];
        let ours = t.equilibrium(*l_mt, *a);
        if r["ok"] != true {
            assert!(
                ours.is_err(),
                "equilibrium {k}: OpenSim found none ({}), we found {ours:?}",
                r["error"]
            );
            continue;
        }
        let s =
            ours.unwrap_or_else(|e| panic!("equilibrium {k}: OpenSim found one, we failed: {e}"));
        let df = rel(s.force, r["tendon_force"].as_f64().unwrap(), 1e-3 * m.fmax);
        let dl = rel(s.fiber_length, r["fiber_length"].as_f64().unwrap(), 1e-9);
        worst_eq = worst_eq.max(df).max(dl);
        assert!(
            df <= 1e-6 && dl <= 1e-6,
            "equilibrium {k} (l_mt {l_mt}, a {a}): ours F {} lm {}, OpenSim F {} lm {}",
            s.force,
            s.fiber_length,
            r["tendon_force"],
            r["fiber_length"]
        );
        compared += 1;
    }
    let dynamics = ActivationDynamics::<f64>::default();
    let mut worst_act: f64 = 0.0;
    for (k, (a, u)) in acts.iter().enumerate() {
        let theirs = out["activation"][k]["derivative"].as_f64().unwrap();
        let d = rel(dynamics.derivative(*a, *u), theirs, 1e-6);
        worst_act = worst_act.max(d);
        assert!(
            d <= 1e-9,
            "activation {k}: ours {} OpenSim {theirs}",
            dynamics.derivative(*a, *u)
        );
    }
    eprintln!("OpenSim: curves worst {worst_curve:.1e}; force-velocity worst {worst_fv:.1e} over f_v in {fv_range:?}, branches {branches:?}; {compared} equilibria worst {worst_eq:.1e}; activation derivative worst {worst_act:.1e}");
    assert!(compared >= eqs.len() * 3 / 4);
}

/// The per-timestep simulator with force–velocity (backward Euler on the fiber) against
/// OpenSim's forward dynamics of the same unit held at a constant length after an
/// excitation step: the difference must shrink faster than the step
/// and be small at 0.1 ms.
#[test]
fn simulator_fiber_dynamics_converge_to_opensim_forward_dynamics() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "opensim"]),
        "simulator_fiber_dynamics_converge_to_opensim_forward_dynamics",
    ) {
        return;
    }
    use tendon_core::network::Network;
    use tendon_core::simulator::{Simulator, SimulatorSettings};
    let dir = scratch("thelen-opensim-forward");
    // (muscle, MTU length, a0, u): a step up on a stiff-tendon muscle, a step up on a
    // pennate compliant one, and a step down.
    let cases = [
        (
            Muscle {
                fmax: 304.9,
                lopt: 0.081,
                lts: 0.224,
                pennation: 0.0,
            },
            0.224 * 1.01 + 0.081 * 1.1,
            0.01,
            1.0,
        ),
        (
            Muscle {
                fmax: 1000.0,
                lopt: 0.1,
                lts: 0.2,
                pennation: 0.3,
            },
            0.2 * 1.02 + 0.1 * 0.9,
            0.05,
            0.8,
        ),
        (
            Muscle {
                fmax: 81.2,
                lopt: 0.0749,
                lts: 0.2724,
                pennation: 0.1222,
            },
            0.2724 * 1.01 + 0.0749 * 1.2,
            0.9,
            0.1,
        ),
    ];
    let times = [0.005, 0.01, 0.02, 0.04, 0.08];
    let q = format!(
        "{{\"forward\":[{}]}}",
        cases
            .iter()
            .map(|(m, l, a0, u)| format!("{{\"muscle\":{},\"mtu_length\":{l:?},\"a0\":{a0:?},\"excitation\":{u:?},\"times\":{times:?}}}", json_muscle(m)))
            .collect::<Vec<_>>()
            .join(",")
    );
    std::fs::write(dir.join("q.json"), q).unwrap();
    python(
        "opensim_thelen.py",
        &[
            dir.join("q.json").to_str().unwrap(),
            dir.join("out.json").to_str().unwrap(),
        ],
    );
    let out: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out.json")).unwrap()).unwrap();
    for (c, (m, l, a0, u)) in cases.iter().enumerate() {
        let run = |dt: f64| -> Vec<f64> {
            let t = Thelen2003::new(m.fmax, m.lopt, m.lts, m.pennation).unwrap();
            let mut net = Network::<f64, 2, 1>::new();
            let o = net.add_node(0.0, 0.0, true).unwrap();
            let i = net.add_node(*l, 0.0, true).unwrap();
            net.add_muscle(o, i, t, *a0, true).unwrap();
            let mut sim =
                Simulator::<f64, 2, 1, 0>::new(net, &[], SimulatorSettings::default()).unwrap();
            sim.set_excitation(0, *u).unwrap();
            let mut forces = Vec::new();
            let mut k = 0usize;
            for &target in &times {
                while (k as f64 + 0.5) * dt < target {
                    sim.step(dt).unwrap();
                    k += 1;
                }
                forces.push(sim.outputs().solution.force[0]);
            }
            forces
        };
        let reference: Vec<f64> = (0..times.len())
            .map(|j| out["forward"][c][j]["tendon_force"].as_f64().unwrap())
            .collect();
        let err = |f: &[f64]| {
            f.iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                / m.fmax
        };
        let (coarse, fine) = (err(&run(4e-4)), err(&run(1e-4)));
        eprintln!("forward case {c}: worst |F − F_OpenSim|/F_max: dt 0.4 ms {coarse:.2e}, dt 0.1 ms {fine:.2e} (ratio {:.1})", coarse / fine);
        assert!(
            fine <= 5e-3,
            "case {c}: {fine:.2e} of F_max off OpenSim at dt = 0.1 ms"
        );
        assert!(
            coarse / fine > 2.5,
            "case {c}: error does not shrink with the step ({coarse:.2e} → {fine:.2e})"
        );
    }
}

/// One muscle–tendon unit after an excitation step, as OpenSim integrates it and as the
/// simulator steps it: fixed or moving (`L + A (1 − cos 2πft)`), the stimulator
/// case first.
struct Forward {
    muscle: Muscle,
    length: f64,
    a0: f64,
    u: f64,
    /// (amplitude m, frequency Hz) of the length's motion, or none.
    motion: Option<(f64, f64)>,
}

impl Forward {
    fn length_at(&self, t: f64) -> f64 {
        match self.motion {
            Some((amp, f)) => {
                self.length + amp * (1.0 - (2.0 * std::f64::consts::PI * f * t).cos())
            }
            None => self.length,
        }
    }

    /// Tendon force after each of `steps` steps of `dt`, the insertion moved to the
    /// length at each step's end before the step (the posture the step ends in).
    fn run<T: tendon_core::real::Real>(&self, dt: f64, steps: usize) -> Vec<f64> {
        self.run_with::<T>(dt, steps, 16).0
    }

    /// [`Forward::run`] with at most `substeps` fiber sub-steps per step (1: one BDF2 step
    /// per call); also the equilibrium solves of each step.
    fn run_with<T: tendon_core::real::Real>(
        &self,
        dt: f64,
        steps: usize,
        substeps: u32,
    ) -> (Vec<f64>, Vec<u32>) {
        use tendon_core::network::Network;
        use tendon_core::simulator::{Simulator, SimulatorSettings};
        let m = &self.muscle;
        let t = T::from_f64;
        let unit = Thelen2003::new(t(m.fmax), t(m.lopt), t(m.lts), t(m.pennation)).unwrap();
        let mut net = Network::<T, 2, 1>::new();
        let o = net.add_node(T::ZERO, T::ZERO, true).unwrap();
        let i = net.add_node(t(self.length), T::ZERO, true).unwrap();
        net.add_muscle(o, i, unit, t(self.a0), true).unwrap();
        let mut settings = SimulatorSettings::<T>::default();
        settings.fiber_substeps.max_count = substeps;
        if substeps == 1 {
            // One BDF2 step per call whatever changes: limits that never ask for more.
            settings.fiber_substeps.max_activation_change = T::from_f64(1e9);
            settings.fiber_substeps.max_posture_change = T::from_f64(1e9);
        }
        let mut sim = Simulator::<T, 2, 1, 0>::new(net, &[], settings).unwrap();
        sim.set_excitation(0, t(self.u)).unwrap();
        (1..=steps)
            .map(|k| {
                sim.set_endpoint_position(i, t(self.length_at(k as f64 * dt)), T::ZERO)
                    .unwrap();
                let o = sim.step(t(dt)).unwrap();
                (o.solution.force[0].to_f64(), o.solves)
            })
            .unzip()
    }
}

/// The fiber integrator at a stimulator's control period, against OpenSim 4.6's forward
/// dynamics (its Manager at accuracy 1e-10, `opensim_thelen.py`) over 0.4 s: at most 1e-2 of
/// F_max off at 20 ms steps and 1e-3 at 1 ms, BDF2 second order between 2 ms and 1 ms, and
/// f32 within 1e-3 of F_max of f64 at the same steps. Muscles with pennation 0–0.4 rad,
/// excitation rising and falling, held and moving. Prints the solves per step too.
#[test]
fn fiber_dynamics_at_control_periods_match_opensim_forward_dynamics() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "opensim"]),
        "fiber_dynamics_at_control_periods_match_opensim_forward_dynamics",
    ) {
        return;
    }
    let muscle = |fmax, lopt, lts, pennation| Muscle {
        fmax,
        lopt,
        lts,
        pennation,
    };
    let cases = [
        // A stimulator's muscle: F_max 250 N, l_opt 7 cm, tendon slack 18 cm, 0.2 rad.
        Forward {
            muscle: muscle(250.0, 0.07, 0.18, 0.2),
            length: 0.252,
            a0: 0.05,
            u: 0.9,
            motion: None,
        },
        Forward {
            muscle: muscle(250.0, 0.07, 0.18, 0.2),
            length: 0.252,
            a0: 0.9,
            u: 0.05,
            motion: None,
        },
        // ECRL (Holzbaur 2005), stiff relative to its fibers, from rest to full.
        Forward {
            muscle: muscle(304.9, 0.081, 0.224, 0.0),
            length: 0.224 * 1.01 + 0.081 * 1.1,
            a0: 0.01,
            u: 1.0,
            motion: None,
        },
        // FDP (index), falling while it is stretched and released at 2 Hz.
        Forward {
            muscle: muscle(81.2, 0.0749, 0.2724, 0.1222),
            length: 0.2724 * 1.01 + 0.0749 * 1.0,
            a0: 0.9,
            u: 0.1,
            motion: Some((0.01, 2.0)),
        },
        // Generic: pennate 0.3 rad rising; pennate 0.4 rad, short, moving fast.
        Forward {
            muscle: muscle(1000.0, 0.1, 0.2, 0.3),
            length: 0.2 * 1.02 + 0.1 * 0.9,
            a0: 0.05,
            u: 0.8,
            motion: None,
        },
        Forward {
            muscle: muscle(50.0, 0.03, 0.09, 0.4),
            length: 0.09 * 1.01 + 0.03 * 0.95,
            a0: 0.1,
            u: 0.7,
            motion: Some((0.004, 3.0)),
        },
        Forward {
            muscle: muscle(250.0, 0.07, 0.18, 0.2),
            length: 0.252,
            a0: 0.05,
            u: 0.9,
            motion: Some((0.01, 2.0)),
        },
    ];
    const MS: usize = 400; // 0.4 s at 1 ms
    let times: Vec<f64> = (1..=MS).map(|k| k as f64 * 1e-3).collect();
    let q = format!(
        "{{\"forward\":[{}]}}",
        cases
            .iter()
            .map(|c| {
                let motion = c.motion.map_or(String::new(), |(a, f)| {
                    format!(",\"motion\":{{\"amplitude\":{a:?},\"frequency\":{f:?}}}")
                });
                format!(
                    "{{\"muscle\":{},\"mtu_length\":{:?},\"a0\":{:?},\"excitation\":{:?},\"times\":{times:?}{motion}}}",
                    json_muscle(&c.muscle), c.length, c.a0, c.u
                )
            })
            .collect::<Vec<_>>()
            .join(",")
    );
    let dir = scratch("thelen-opensim-periods");
    std::fs::write(dir.join("q.json"), q).unwrap();
    python(
        "opensim_thelen.py",
        &[
            dir.join("q.json").to_str().unwrap(),
            dir.join("out.json").to_str().unwrap(),
        ],
    );
    let out: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out.json")).unwrap()).unwrap();
    eprintln!("case | worst |F − F_OpenSim|/F_max at dt = 20, 10, 5, 2, 1 ms | order of one BDF2 step per dt (2→1 ms) | f32 − f64 at 20 ms, 1 ms | solves per step, mean (most), at 20 ms, 1 ms");
    for (c, case) in cases.iter().enumerate() {
        let reference: Vec<f64> = (0..MS)
            .map(|j| {
                let row = &out["forward"][c][j];
                let l = row["mtu_length"].as_f64().unwrap();
                assert!(
                    (l - case.length_at(times[j])).abs() < 1e-12,
                    "case {c}: OpenSim's length {l} at {}",
                    times[j]
                );
                row["tendon_force"].as_f64().unwrap()
            })
            .collect();
        // Worst error over the steps, each compared at its end time (k·dt on the 1 ms grid).
        let solves_with = |per_ms: usize, substeps: u32| -> (f64, Vec<u32>) {
            let (forces, solves) =
                case.run_with::<f64>(per_ms as f64 * 1e-3, MS / per_ms, substeps);
            let worst = forces
                .iter()
                .enumerate()
                .map(|(k, f)| (f - reference[(k + 1) * per_ms - 1]).abs())
                .fold(0.0, f64::max)
                / case.muscle.fmax;
            (worst, solves)
        };
        let error_with = |per_ms: usize, substeps: u32| solves_with(per_ms, substeps).0;
        let e: Vec<f64> = [20, 10, 5, 2, 1]
            .iter()
            .map(|&p| error_with(p, 16))
            .collect();
        // The order of BDF2 itself: one solve per step, no sub-steps.
        let order = (error_with(2, 1) / error_with(1, 1)).log2();
        let per_step = |per_ms: usize| {
            let s = solves_with(per_ms, 16).1;
            let mean = s.iter().sum::<u32>() as f64 / s.len() as f64;
            (mean, *s.iter().max().unwrap())
        };
        let ((m20, x20), (m1, x1)) = (per_step(20), per_step(1));
        // The most a step may take: 16 sub-steps after tries of 1, 2, 4 and 8.
        assert!(
            x20 <= 31 && x1 <= 31,
            "case {c}: {x20}, {x1} solves in one step"
        );
        let f32_gap = |per_ms: usize| -> f64 {
            let (dt, n) = (per_ms as f64 * 1e-3, MS / per_ms);
            let (a, b) = (case.run::<f64>(dt, n), case.run::<f32>(dt, n));
            a.iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
                / case.muscle.fmax
        };
        let (g20, g1) = (f32_gap(20), f32_gap(1));
        eprintln!(
            "{c} | {} | {order:.2} | {g20:.1e}, {g1:.1e} | {m20:.2} ({x20}), {m1:.2} ({x1})",
            e.iter()
                .map(|x| format!("{x:.2e}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        assert!(
            e[0] <= 1e-2,
            "case {c}: {:.2e} of F_max off OpenSim at 20 ms steps",
            e[0]
        );
        assert!(
            e[4] <= 1e-3,
            "case {c}: {:.2e} of F_max off OpenSim at 1 ms steps",
            e[4]
        );
        assert!(
            order > 1.6,
            "case {c}: order {order:.2} between 2 ms and 1 ms ({:.2e} → {:.2e})",
            e[3],
            e[4]
        );
        assert!(
            g20 <= 1e-3 && g1 <= 1e-3,
            "case {c}: f32 off f64 by {g20:.1e} (20 ms), {g1:.1e} (1 ms) of F_max"
        );
    }
}
