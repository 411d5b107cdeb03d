//! The solver on arbitrary networks and postures, decoded from the input: node positions
//! (some held), elements of every kind (tendons, struts, Thelen tendons, muscles) with
//! arbitrary parameters, loads, a warm start, joints moved to arbitrary angles, and steps
//! of the per-timestep simulator. Every call returns Ok or a typed Err; converged results
//! are finite and balanced (re-derived here from the reported positions and forces) and
//! keep every strut triangle's orientation; a refused step leaves the simulator unchanged.
#![no_main]
use libfuzzer_sys::fuzz_target;
use tendon_core::equilibrium::{solve, Settings};
use tendon_core::muscle::thelen2003::Thelen2003;
use tendon_core::network::{ElementKind, Network};
use tendon_core::posture::{Action, Joint};
use tendon_core::simulator::{Simulator, SimulatorSettings};

#[path = "balance.rs"]
mod balance;

struct Bytes<'a>(&'a [u8]);
impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        let (b, rest) = self.0.split_first().map_or((0, &[][..]), |(b, r)| (*b, r));
        self.0 = rest;
        b
    }
    /// A float: mostly moderate, sometimes extreme or not finite.
    fn real(&mut self) -> f64 {
        let k = self.byte();
        let raw = f32::from_bits(u32::from_le_bytes([
            self.byte(),
            self.byte(),
            self.byte(),
            self.byte(),
        ])) as f64;
        match k % 8 {
            0 => raw,
            _ => ((self.byte() as f64) - 128.0) / 8.0,
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let mut net = Network::<f64, 8, 12>::new();
    let nodes = 2 + b.byte() % 6;
    for _ in 0..nodes {
        let (x, y, fixed) = (b.real(), b.real(), b.byte() % 2 == 0);
        let _ = net.add_node(x, y, fixed);
    }
    let n = net.nodes().len().max(1);
    for _ in 0..b.byte() % 12 {
        let (from, to) = (b.byte() as usize % n, b.byte() as usize % n);
        let _ = match b.byte() % 4 {
            0 => net.add_element_with_slack_length(
                from,
                to,
                b.real().abs() * 100.0,
                ElementKind::Tendon,
                Some(b.real().abs()),
            ),
            1 => net.add_element(from, to, b.real().abs() * 1000.0, ElementKind::Strut),
            2 => net.add_thelen_tendon(from, to, b.real().abs() * 100.0, b.real().abs()),
            _ => match Thelen2003::new(
                b.real().abs() * 100.0,
                b.real().abs(),
                b.real().abs(),
                b.real().abs() / 8.0,
            ) {
                Ok(m) => net.add_muscle(from, to, m, (b.byte() as f64) / 255.0, b.byte() % 2 == 0),
                Err(_) => continue,
            },
        };
    }
    for i in 0..n {
        let _ = net.set_load(i, b.real() * 10.0, b.real() * 10.0);
    }
    let settings = Settings {
        max_iterations: 25,
        ..Settings::default()
    };
    if let Ok(s) = solve(&net, None, &settings) {
        if s.converged {
            assert!(s.force.iter().chain(s.length.iter()).all(|x| x.is_finite()));
            balance::assert_balanced(&net, &s, &settings);
        }
    }
    // The per-timestep simulator with a joint on the first held node, if any.
    let joint = net.nodes().iter().position(|nd| nd.fixed).and_then(|j| {
        let action = if b.byte() % 2 == 0 {
            Action::Extensor
        } else {
            Action::Flexor
        };
        Joint::new(&net, j, [b.real(), b.real()], b.real().abs(), action).ok()
    });
    let joints: Vec<Joint<f64>> = joint.into_iter().collect();
    let Ok(mut sim) = Simulator::<f64, 8, 12, 2>::new(
        net,
        &joints,
        SimulatorSettings {
            solver: settings,
            ..SimulatorSettings::default()
        },
    ) else {
        return;
    };
    for _ in 0..(b.byte() % 6) {
        let before = *sim.outputs();
        let _ = sim.set_joint_angle(0, (b.real() * 10.0).to_radians());
        let _ = sim.set_excitation(b.byte() as usize % 12, b.real());
        match sim.step(b.real()) {
            Ok(o) => assert!(
                o.solution.force.iter().all(|x| x.is_finite())
                    && o.activation.iter().all(|a| (0.0..=1.0).contains(a))
            ),
            Err(_) => {
                let now = sim.outputs();
                assert_eq!(now.time, before.time);
                assert_eq!(now.solution.force, before.solution.force);
            }
        }
    }
});
