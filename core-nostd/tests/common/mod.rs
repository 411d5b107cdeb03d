//! Helpers shared by the integration tests.

use tendon_core::network::{ElementKind, Network};
use tendon_core::posture::{Action, Joint};

/// Deterministic pseudo-random numbers in [-1, 1) (xorshift), so tests need no crate.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// An index in `0..n`.
    #[allow(dead_code)]
    pub fn below(&mut self, n: usize) -> usize {
        (((self.next() + 1.0) / 2.0) * n as f64) as usize % n
    }
}

/// The thesis PDM with anatomical slack lengths (`models/thesis/pdm_anatomical.toml`):
/// Node0, Node1, NodeA, NodeB free, the toes held.
#[allow(dead_code)]
pub fn pdm() -> (Network<f64, 8, 8>, [Joint<f64>; 2]) {
    let mut net = Network::new();
    for (x, y, held) in [
        (0.0, -5.0, false),
        (0.0, 0.0, false),
        (-0.5, 0.5, false),
        (0.5, 0.5, false),
        (-0.5, 4.0, true),
        (0.5, 4.0, true),
    ] {
        net.add_node(x, y, held).unwrap();
    }
    let diagonal = std::f64::consts::FRAC_1_SQRT_2;
    for (a, b, k, kind, slack) in [
        (0, 1, 300.0, ElementKind::Tendon, 5.0),
        (1, 2, 900.0, ElementKind::Tendon, diagonal),
        (1, 3, 900.0, ElementKind::Tendon, diagonal),
        (2, 3, 5000.0, ElementKind::Strut, 1.0),
        (2, 4, 300.0, ElementKind::Tendon, 3.5),
        (3, 5, 300.0, ElementKind::Tendon, 3.5),
    ] {
        net.add_element_with_slack_length(a, b, k, kind, Some(slack))
            .unwrap();
    }
    net.set_load(0, 0.0, -100.0).unwrap();
    let toe1 = Joint::new(
        &net,
        4,
        [0.0, 1.0],
        2.546_479_089_470_325_4,
        Action::Extensor,
    )
    .unwrap();
    let toe2 = Joint::new(
        &net,
        5,
        [0.0, 1.0],
        2.359_705_766_652_152_4,
        Action::Extensor,
    )
    .unwrap();
    (net, [toe1, toe2])
}
