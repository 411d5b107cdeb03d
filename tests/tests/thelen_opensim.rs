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
/// excitation step: the difference must shrink in proportion to the step (first order)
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
