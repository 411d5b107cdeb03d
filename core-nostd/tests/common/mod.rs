//! Helpers shared by the integration tests.

use tendon_core::layout::ValueVisitor;
use tendon_core::muscle::thelen2003::Thelen2003;
use tendon_core::network::{ElementKind, Network};
use tendon_core::posture::{Action, Joint};
use tendon_core::{Real, Simulator};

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

/// Adds the thesis PDM with anatomical slack lengths to `net` (empty): nodes 0–5 (the toes,
/// 4 and 5, held), elements 0–5 (element 3 the strut), 100 N down on node 0.
#[allow(dead_code)]
pub fn add_pdm<T: Real, const N: usize, const E: usize>(net: &mut Network<T, N, E>) {
    let r = T::from_f64;
    for (x, y, held) in [
        (0.0, -5.0, false),
        (0.0, 0.0, false),
        (-0.5, 0.5, false),
        (0.5, 0.5, false),
        (-0.5, 4.0, true),
        (0.5, 4.0, true),
    ] {
        net.add_node(r(x), r(y), held).unwrap();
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
        net.add_element_with_slack_length(a, b, r(k), kind, Some(r(slack)))
            .unwrap();
    }
    net.set_load(0, r(0.0), r(-100.0)).unwrap();
}

/// The thesis PDM with anatomical slack lengths (`models/thesis/pdm_anatomical.toml`):
/// Node0, Node1, NodeA, NodeB free, the toes held.
#[allow(dead_code)]
pub fn pdm() -> (Network<f64, 8, 8>, [Joint<f64>; 2]) {
    let mut net = Network::new();
    add_pdm(&mut net);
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

/// The thesis PDM (a strut, its triangles; toes as an extensor and a flexor joint) beside a
/// fibers-alone muscle pulling a Thelen tendon to a held toe, and a muscle with its own
/// tendon between two held nodes.
#[allow(dead_code)]
pub fn mixed<T: Real>() -> (Network<T, 12, 12>, [Joint<T>; 3]) {
    let r = T::from_f64;
    let mut net = Network::new();
    add_pdm(&mut net);
    for (x, y, held) in [
        (1.0, 0.0, true),
        (1.08, 0.0, false),
        (1.29, 0.0, true),
        (2.0, 0.0, true),
        (2.29, 0.0, true),
    ] {
        net.add_node(r(x), r(y), held).unwrap();
    }
    let m = Thelen2003::new(r(300.0), r(0.08), r(0.2), r(0.0)).unwrap();
    net.add_muscle(6, 7, m, r(0.05), false).unwrap();
    net.add_thelen_tendon(7, 8, r(300.0), r(0.2)).unwrap();
    net.add_muscle(9, 10, m, r(0.3), true).unwrap();
    let joint = |node, along: [f64; 2], arm, action| {
        Joint::new(&net, node, [r(along[0]), r(along[1])], r(arm), action).unwrap()
    };
    let joints = [
        joint(4, [0.0, 1.0], 2.546_479_089_470_325_4, Action::Extensor),
        joint(5, [0.0, -1.0], 2.359_705_766_652_152_4, Action::Flexor),
        joint(8, [1.0, 0.0], 0.01, Action::Extensor),
    ];
    (net, joints)
}

/// The byte ranges (offset, length) of `sim`'s memory that hold its value, in order
/// (`Simulator::visit_value_bytes`, its tags read from `sim`): every other byte is padding,
/// which holds no value and may hold any bytes.
#[allow(dead_code)]
pub fn value_ranges<T: Real, const N: usize, const E: usize, const J: usize>(
    sim: &Simulator<T, N, E, J>,
) -> Vec<(usize, usize)> {
    struct Ranges {
        base: *const u8,
        ranges: Vec<(usize, usize)>,
    }
    impl ValueVisitor for Ranges {
        fn value(&mut self, offset: usize, len: usize) {
            self.ranges.push((offset, len));
        }
        fn tag(&mut self, offset: usize) -> u8 {
            // SAFETY: the walk reads tags inside the simulator, each the initialised first
            // byte of an enum.
            unsafe { self.base.add(offset).read() }
        }
    }
    let mut r = Ranges {
        base: sim as *const Simulator<T, N, E, J> as *const u8,
        ranges: Vec::new(),
    };
    Simulator::<T, N, E, J>::visit_value_bytes(&mut r);
    r.ranges
}

/// The offsets of every `width`-aligned word of `sim`'s memory that lies wholly in its value
/// ([`value_ranges`]): where a number of that width may lie, never in padding.
#[allow(dead_code)]
pub fn value_words<T: Real, const N: usize, const E: usize, const J: usize>(
    sim: &Simulator<T, N, E, J>,
    width: usize,
) -> Vec<usize> {
    let value = value_ranges(sim);
    (0..core::mem::size_of::<Simulator<T, N, E, J>>() / width)
        .map(|k| width * k)
        .filter(|&at| value.iter().any(|&(o, l)| o <= at && at + width <= o + l))
        .collect()
}
