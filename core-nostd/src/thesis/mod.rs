//! *Thesis mode*: an exact replica of the seed's appendix code, quirks included.
//!
//! - [`ThesisNetwork::Parallel`]: F.2.1, one muscle, a bifurcation, two toes (the Y).
//! - [`ThesisNetwork::Pdm`]: F.2.2, the same with the strut-shaped implant forming a
//!   translating, pivoting triangle (the passive differential mechanism).
//!
//! A sweep is 3 Toe2 poses (outer) × 100 sweep indices (inner). At index `n` the muscle
//! length is `L_M(n) = linspace(0, 2, 100)(n)`, which chapter 4.3.1 maps to the Toe1 MTP
//! angle `−30 + 45·L` degrees; the muscle force is supplied by the caller (docs/cli.md:
//! `scale · pchip(angles, torques, −30 + 45·L)`, see [`muscle_force`]).
//!
//! Where the appendix code departs from its own prose (Tables 3.2.2/4.2.1) the code is
//! the reference; each such place is marked `THESIS QUIRK`.

mod pdm_kernel;
mod two_pass;

pub use two_pass::{solve as two_pass, FirstPassSign, TwoPassResult};

use crate::error::Error;
use crate::network::{ElementKind, Network};
use crate::octave::{linspace, linspace_flipped};
use crate::pchip::Pchip;
use crate::real::Real;

/// Sweep indices per Toe2 pose (`length(L_M)` in the appendix).
pub const SWEEP_POINTS: usize = 100;
/// Toe2 y positions `p4_pose = [2, 2.25, 4]`, ↔ −30°, 0°, 60° (seed §4.3.1).
pub const TOE2_POSES: [f64; 3] = [2.0, 2.25, 4.0];
/// Toe2 MTP angles (degrees) of [`TOE2_POSES`] (seed §4.3.1).
pub const TOE2_ANGLES_DEG: [f64; 3] = [-30.0, 0.0, 60.0];
/// Rows in a full sweep.
pub const SWEEP_ROWS: usize = SWEEP_POINTS * TOE2_POSES.len();
/// MTP moment arms measured post mortem (seed F.1.1: `lat_r`, `med_r`), metres.
/// Toe1 is digit IV, Toe2 digit II.
pub const MOMENT_ARM_TOE1_M: f64 = (57.37 + 61.11) / 2.0 / 1000.0;
/// Toe2's MTP moment arm (seed F.1.1), metres.
pub const MOMENT_ARM_TOE2_M: f64 = (53.83 + 55.96) / 2.0 / 1000.0;

/// The two networks of the appendix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThesisNetwork {
    /// F.2.1: two tendons coupled in parallel.
    Parallel,
    /// F.2.2: two tendons integrated into a passive differential mechanism.
    Pdm,
}

impl ThesisNetwork {
    /// docs/cli.md: the muscle curve is scaled by 1.0 in chapter 3 and by 1.2 in chapter 4
    /// (F.2.2: `init_FLR_CURVE = actFit(L_M) .* 1.2`).
    pub fn default_scale(self) -> f64 {
        match self {
            ThesisNetwork::Parallel => 1.0,
            ThesisNetwork::Pdm => 1.2,
        }
    }
    /// The network's name on the command line (`parallel`, `pdm`).
    pub fn name(self) -> &'static str {
        match self {
            ThesisNetwork::Parallel => "parallel",
            ThesisNetwork::Pdm => "pdm",
        }
    }
}

/// Toe forces of one posture: the magnitudes of the reactions at Node2 and Node3
/// (`F_T1 = sqrt(F34(1)^2 + F34(2)^2)`), in the units of the muscle force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToeForces<T> {
    /// Toe1 (digit IV).
    pub toe1: T,
    /// Toe2 (digit II).
    pub toe2: T,
}

/// One row of the sweep CSV (the CLI contract, docs/cli.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepRow<T> {
    /// Row number.
    pub index: usize,
    /// The muscle-length sample `L_M`.
    pub muscle_length: T,
    /// Toe2's pose (MTP angle, degrees).
    pub toe2_pose: T,
    /// The toe forces there.
    pub forces: ToeForces<T>,
}

/// `L_M(index) = linspace(0, 2, 100)(index)`.
pub fn muscle_length<T: Real>(index: usize) -> T {
    linspace(T::ZERO, T::from_f64(2.0), SWEEP_POINTS, index)
}

/// Toe1 MTP angle (degrees) of model coordinate `L` (seed §4.3.1: 0…2 ↔ −30°…60°).
pub fn toe1_angle_deg<T: Real>(l: T) -> T {
    T::from_f64(-30.0) + T::from_f64(45.0) * l
}

/// `scale · pchip(angles, torques, −30 + 45·L)` (the thesis-sweep contract, docs/cli.md).
pub fn muscle_force<T: Real, const M: usize>(curve: &Pchip<T, M>, scale: T, l: T) -> T {
    scale * curve.eval(toe1_angle_deg(l))
}

fn check_posture(index: usize, pose: usize) -> Result<(), Error> {
    if index >= SWEEP_POINTS {
        return Err(Error::IndexOutOfRange {
            field: "sweep index",
            index,
            limit: SWEEP_POINTS,
        });
    }
    if pose >= TOE2_POSES.len() {
        return Err(Error::IndexOutOfRange {
            field: "toe2 pose",
            index: pose,
            limit: TOE2_POSES.len(),
        });
    }
    Ok(())
}

/// The F.2.1 network at sweep `index`, Toe2 pose `pose`, muscle force `force`.
///
/// Nodes: 0 = Node0 (muscle attachment), 1 = Node1 (bifurcation), 2 = Toe1, 3 = Toe2.
pub fn parallel_network<T: Real>(
    index: usize,
    pose: usize,
    force: T,
) -> Result<Network<T, 4, 3>, Error> {
    let mut net = Network::new();
    build_parallel(&mut net, index, pose, force)?;
    Ok(net)
}

/// [`parallel_network`] into an empty network, in place (see [`build_pdm`]).
fn build_parallel<T: Real>(
    net: &mut Network<T, 4, 3>,
    index: usize,
    pose: usize,
    force: T,
) -> Result<(), Error> {
    check_posture(index, pose)?;
    let n = SWEEP_POINTS;
    let l_m: T = muscle_length(index);
    // THESIS QUIRK: Toe1's y position is P_T1 = linspace(2, 6, 100), not the 0…2 of the
    // prose (Table 3.2.2 lists Toe1(i) without values).
    let p_t1 = linspace(T::from_f64(2.0), T::from_f64(6.0), n, index);
    // THESIS QUIRK: the stiffnesses ramp with the sweep index, k0 = 300 + D_K0,
    // D_K0 = linspace(0, 600, 100), k1 = k2 = 300 + linspace(0, 300, 100), although
    // Table 3.2.2 gives k = 300 for all three.
    let k0 = T::from_f64(300.0) + linspace(T::ZERO, T::from_f64(600.0), n, index);
    let k1 = T::from_f64(300.0) + linspace(T::ZERO, T::from_f64(300.0), n, index);
    let k2 = T::from_f64(300.0) + linspace(T::ZERO, T::from_f64(300.0), n, index);

    let node0 = net.add_node(T::ZERO, T::from_f64(-5.0) - l_m, false)?;
    let node1 = net.add_node(T::ZERO, T::ZERO, false)?;
    let toe1 = net.add_node(T::from_f64(-0.5), p_t1, true)?;
    let toe2 = net.add_node(T::from_f64(0.5), T::from_f64(TOE2_POSES[pose]), true)?;
    net.add_element(node0, node1, k0, ElementKind::Tendon)?;
    net.add_element(node1, toe1, k1, ElementKind::Tendon)?;
    net.add_element(node1, toe2, k2, ElementKind::Tendon)?;
    net.set_load(node0, T::ZERO, -force)
}

/// The F.2.2 network at sweep `index`, Toe2 pose `pose`, muscle force `force`.
///
/// Nodes: 0 = Node0, 1 = Node1, 2 = Node_a, 3 = Node_b, 4 = Toe1, 5 = Toe2. Elements:
/// Tendon0, Tendon1a, Tendon2a, the implant (strut), Tendon1b, Tendon2b.
pub fn pdm_network<T: Real>(
    index: usize,
    pose: usize,
    force: T,
) -> Result<Network<T, 6, 6>, Error> {
    let mut net = Network::new();
    build_pdm(&mut net, index, pose, force)?;
    Ok(net)
}

/// The thesis PDM at one posture (index and pose checked by the caller): node positions
/// (Node0, Node1, NodeA, NodeB free; Toe1, Toe2 held) and element stiffnesses in the
/// order of [`PDM_ELEMENTS`]. Shared by [`build_pdm`] and the PDM kernel, so both see the
/// same numbers.
pub(crate) struct PdmPosture<T> {
    pub(crate) positions: [[T; 2]; 6],
    pub(crate) stiffness: [T; 6],
}

/// The PDM's elements: ends (node indices as in [`PdmPosture::positions`]) and kind.
pub(crate) const PDM_ELEMENTS: [(usize, usize, ElementKind); 6] = [
    (0, 1, ElementKind::Tendon), // Tendon0
    (1, 2, ElementKind::Tendon), // Tendon1a
    (1, 3, ElementKind::Tendon), // Tendon2a
    (2, 3, ElementKind::Strut),  // the implant
    (2, 4, ElementKind::Tendon), // Tendon1b, to Toe1
    (3, 5, ElementKind::Tendon), // Tendon2b, to Toe2
];

pub(crate) fn pdm_posture<T: Real>(index: usize, pose: usize) -> PdmPosture<T> {
    let n = SWEEP_POINTS;
    let l_m: T = muscle_length(index);
    let p_t1 = linspace(T::from_f64(2.0), T::from_f64(6.0), n, index);
    let p_i2 = linspace_flipped(T::ZERO, T::ONE, n, index);
    // THESIS QUIRK: `pa = [-0.5, implant_h + P_I1(n)]` is immediately overwritten by
    // `pa = [-0.5, implant_h + del_tri(n)]`, del_tri = linspace(-2, 2, 100); P_I1 is
    // never used. Node_a therefore sweeps from −1.5 to 2.5 while Node_b falls from 1.5
    // to 0.5, and the "triangle" is far from the horizontal strut of Figure 4.2.2.
    let del_tri = linspace(T::from_f64(-2.0), T::from_f64(2.0), n, index);
    let implant_h = T::from_f64(0.5);
    // THESIS QUIRK: Table 4.2.1 gives k0 = 300, k1a = k1b = 900, k2a = k2b = 300; the
    // code uses k0 = 300 + linspace(0, 600), ka = kb = 900 (the two triangle tendons
    // 1a and 2a), k1 = 300 + linspace(0, 600) for Tendon1b and
    // k2 = 300 + t2_stiff(pose), t2_stiff = [-100, -75, 100], for Tendon2b.
    let k0 = T::from_f64(300.0) + linspace(T::ZERO, T::from_f64(600.0), n, index);
    let ka = T::from_f64(900.0);
    let kb = T::from_f64(900.0);
    let kc = T::from_f64(5000.0);
    let k1 = T::from_f64(300.0) + linspace(T::ZERO, T::from_f64(600.0), n, index);
    let k2 =
        T::from_f64(300.0) + T::from_f64([-100.0, -75.0, 100.0].get(pose).copied().unwrap_or(0.0));
    PdmPosture {
        positions: [
            [T::ZERO, T::from_f64(-5.0) - l_m],
            [T::ZERO, T::ZERO + p_i2],
            [T::from_f64(-0.5), implant_h + del_tri],
            [T::from_f64(0.5), implant_h + p_i2],
            [T::from_f64(-0.5), p_t1],
            [
                T::from_f64(0.5),
                T::from_f64(TOE2_POSES.get(pose).copied().unwrap_or(0.0)),
            ],
        ],
        stiffness: [k0, ka, kb, kc, k1, k2],
    }
}

/// [`pdm_network`] into an empty network, in place: the network is 1.4 KB at f64 (each
/// element has room for a muscle's parameters), and returning it by value cost two copies,
/// a tenth of the posture.
fn build_pdm<T: Real>(
    net: &mut Network<T, 6, 6>,
    index: usize,
    pose: usize,
    force: T,
) -> Result<(), Error> {
    check_posture(index, pose)?;
    let p = pdm_posture::<T>(index, pose);
    for (i, q) in p.positions.iter().enumerate() {
        net.add_node(q[0], q[1], i >= 4)?;
    }
    for (&(a, b, kind), &k) in PDM_ELEMENTS.iter().zip(p.stiffness.iter()) {
        net.add_element(a, b, k, kind)?;
    }
    net.set_load(0, T::ZERO, -force)
}

fn magnitude<T: Real>(v: [T; 2]) -> T {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// The thesis PDM posture by its dedicated kernel alone ([`posture`] uses it and takes the
/// generic two-pass path where it returns `None`): for checking the one against the other.
pub fn pdm_kernel_posture<T: Real>(index: usize, pose: usize, force: T) -> Option<ToeForces<T>> {
    check_posture(index, pose).ok()?;
    pdm_kernel::posture(index, pose, force)
}

/// Toe forces of one posture of `network` under muscle force `force`.
pub fn posture<T: Real>(
    network: ThesisNetwork,
    index: usize,
    pose: usize,
    force: T,
) -> Result<ToeForces<T>, Error> {
    if !force.is_finite() {
        return Err(Error::NotFinite {
            field: "muscle force",
            index: Some(index),
            value: force.to_f64(),
        });
    }
    match network {
        ThesisNetwork::Parallel => {
            let mut net = Network::new();
            build_parallel(&mut net, index, pose, force)?;
            let r = two_pass(&net, FirstPassSign::Negated)?;
            Ok(ToeForces {
                toe1: magnitude(r.reaction.node(2)),
                toe2: magnitude(r.reaction.node(3)),
            })
        }
        ThesisNetwork::Pdm => {
            check_posture(index, pose)?;
            if let Some(forces) = pdm_kernel::posture(index, pose, force) {
                return Ok(forces);
            }
            let mut net = Network::new();
            build_pdm(&mut net, index, pose, force)?;
            let r = two_pass(&net, FirstPassSign::Usual)?;
            Ok(ToeForces {
                toe1: magnitude(r.reaction.node(4)),
                toe2: magnitude(r.reaction.node(5)),
            })
        }
    }
}

/// The full 300-row sweep (Toe2 pose outer, index inner), each row handed to `sink`.
/// Stops at the first error; rows already handed over stay valid.
pub fn sweep<T: Real, const M: usize>(
    network: ThesisNetwork,
    curve: &Pchip<T, M>,
    scale: T,
    mut sink: impl FnMut(SweepRow<T>),
) -> Result<(), Error> {
    if !scale.is_finite() {
        return Err(Error::NotFinite {
            field: "scale",
            index: None,
            value: scale.to_f64(),
        });
    }
    for (pose, &toe2) in TOE2_POSES.iter().enumerate() {
        for index in 0..SWEEP_POINTS {
            let l = muscle_length::<T>(index);
            let forces = posture(network, index, pose, muscle_force(curve, scale, l))?;
            sink(SweepRow {
                index,
                muscle_length: l,
                toe2_pose: T::from_f64(toe2),
                forces,
            });
        }
    }
    Ok(())
}
