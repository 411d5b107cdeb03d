//! The bytes `Simulator::visit_restricted_bytes` lists are where it says: read from a live
//! simulator's memory (the only unsafe code here: single-byte reads of fields), each holds
//! what the simulator's typed value says — every node's held flag, every element's law
//! tag (and a muscle's tendon flag and fiber-motion tag) in both networks, each strut
//! triangle's orientation, each joint's action, each muscle's drive, the settings' fiber
//! dynamics, the solver's flags of the current outputs, the simulator's flags — in the
//! order it visits them; and `check_bytes` refuses each one set out of range.

use core::mem::{offset_of, size_of};
use tendon_core::bytes::ByteVisitor;
use tendon_core::equilibrium::Solution;
use tendon_core::muscle::fes::Stimulation;
use tendon_core::muscle::thelen2003::FiberMotion;
use tendon_core::network::{Element, Law, Network, Node, Triangle};
use tendon_core::posture::{Action, Joint};
use tendon_core::simulator::{Drive, Outputs};
use tendon_core::{Error, Real, Simulator, SimulatorSettings};

mod common;

type Sim<T> = Simulator<T, 12, 12, 4>;

/// Each visited byte: (offset, values, field, the byte in memory).
struct Read<'a, T>(&'a Sim<T>, Vec<(usize, u8, &'static str, u8)>);

impl<T> ByteVisitor for Read<'_, T> {
    fn restricted(&mut self, offset: usize, values: u8, field: &'static str) -> u8 {
        assert!(offset < size_of::<Sim<T>>(), "{field} at {offset}");
        // SAFETY: inside the simulator (asserted above), and every visited byte is a
        // field (a bool or an enum's tag), initialised like the rest of the value.
        let b = unsafe { (self.0 as *const Sim<T> as *const u8).add(offset).read() };
        self.1.push((offset, values, field, b));
        b
    }
}

fn law_tag<T>(law: &Law<T>) -> u8 {
    match law {
        Law::Tendon { .. } => 0,
        Law::Strut { .. } => 1,
        Law::Thelen2003Tendon { .. } => 2,
        Law::Thelen2003Muscle { .. } => 3,
    }
}

fn motion_tag<T>(motion: &FiberMotion<T>) -> u8 {
    match motion {
        FiberMotion::Isometric => 0,
        FiberMotion::Implicit { .. } => 1,
        FiberMotion::Steady { .. } => 2,
    }
}

/// What a network's bytes hold, in the order they are visited.
fn network_bytes<T: Real>(net: &Network<T, 12, 12>) -> Vec<(&'static str, u8)> {
    let mut v = Vec::new();
    for i in 0..12 {
        let held = net.nodes().get(i).is_some_and(|n| n.fixed);
        v.push(("node held flag", u8::from(held)));
    }
    for e in 0..12 {
        match net.elements().get(e).map(|e| e.law) {
            Some(
                law @ Law::Thelen2003Muscle {
                    with_tendon,
                    motion,
                    ..
                },
            ) => {
                v.push(("element law", law_tag(&law)));
                v.push(("muscle tendon flag", u8::from(with_tendon)));
                v.push(("muscle fiber motion", motion_tag(&motion)));
            }
            Some(law) => v.push(("element law", law_tag(&law))),
            None => v.push(("element law", 0)),
        }
    }
    for t in 0..12 {
        let ccw = net.triangles().get(t).is_some_and(|t| t.counter_clockwise);
        v.push(("strut triangle orientation", u8::from(ccw)));
    }
    v.push(("network nonlinear-law flag", 1));
    v.push(("network strut flag", 1));
    v
}

/// In both precisions: their layouts differ (an element's law is the first field of an f64
/// element, not of an f32 one), and the offsets must follow.
#[test]
fn every_restricted_byte_holds_what_the_simulator_says() -> Result<(), Error> {
    check::<f64>()?;
    check::<f32>()
}

fn check<T: Real>() -> Result<(), Error> {
    let r = T::from_f64;
    let (net, joints) = common::mixed::<T>();
    let mut sim = Sim::<T>::new(net, &joints, SimulatorSettings::default())?;
    assert_eq!(sim.joint_count(), 3);
    let pulses = Stimulation {
        amplitude: r(20.0),
        pulse_width: r(300.0),
        frequency: r(40.0),
    };
    sim.set_stimulation(6, pulses)?;
    sim.set_excitation(8, r(0.6))?;
    // Toe1 far enough that a tendon goes slack in the last step but not the one before:
    // the two output buffers then differ.
    for degrees in [0.0, 30.0, 20.0] {
        sim.set_joint_angle(0, r(f64::to_radians(degrees)))?;
        sim.step(r(0.005))?;
    }
    let mut read = Read(&sim, Vec::new());
    Sim::<T>::visit_restricted_bytes(&mut read);
    let got = read.1;
    let mut offsets: Vec<usize> = got.iter().map(|g| g.0).collect();
    offsets.sort_unstable();
    offsets.dedup();
    assert_eq!(offsets.len(), got.len(), "two fields at one offset");

    let mut want = network_bytes(sim.network());
    want.extend(network_bytes(&net));
    for j in 0..4 {
        let action = joints.get(j).map_or(Action::Extensor, |j| j.action);
        want.push(("joint action", action as u8));
    }
    for e in 0..12 {
        want.push(("muscle drive", u8::from(e == 6)));
    }
    want.push((
        "fiber dynamics setting",
        sim.settings().fiber_dynamics as u8,
    ));
    let head = want.len();
    let named: Vec<(&str, u8)> = got.iter().map(|g| (g.2, g.3)).collect();
    assert_eq!(named[..head], want[..], "the bytes before the outputs");

    // The two output buffers: one is the current outputs, and they differ.
    let out = &sim.outputs().solution;
    let mut current = vec![
        ("output converged flag", u8::from(out.converged)),
        ("output inverted flag", u8::from(out.inverted)),
    ];
    current.extend(
        out.slack
            .iter()
            .map(|s| ("output slack flag", u8::from(*s))),
    );
    let buffers = [&named[head..][..14], &named[head + 14..][..14]];
    assert!(
        buffers.contains(&&current[..]),
        "outputs {current:?} in neither {buffers:?}"
    );
    assert_ne!(
        buffers[0], buffers[1],
        "the last two steps' flags are the same"
    );
    assert_eq!(
        named[head + 28..],
        [
            ("stepped flag", u8::from(sim.has_stepped())),
            ("muscle flag", 1)
        ]
    );
    for (offset, values, field, b) in &got {
        assert!(b < values, "{field} at {offset}: {b}");
    }
    // The layout from the public types' own offsets and sizes: each array's bytes a stride
    // of its element apart, the two networks' bytes one shift apart, and each output
    // buffer's flags at their `Solution` offsets from one base, a buffer apart.
    let at =
        |field: &str| -> Vec<usize> { got.iter().filter(|g| g.2 == field).map(|g| g.0).collect() };
    let strided = |field: &str, stride: usize, per_copy: usize| {
        let a = at(field);
        for copy in a.chunks(per_copy) {
            for w in copy.windows(2) {
                assert_eq!(w[1] - w[0], stride, "{field}: {a:?}");
            }
        }
    };
    strided("node held flag", size_of::<Node<T>>(), 12);
    strided("element law", size_of::<Element<T>>(), 12);
    strided("strut triangle orientation", size_of::<Triangle>(), 12);
    strided("joint action", size_of::<Joint<T>>(), 4);
    strided("muscle drive", size_of::<Drive<T>>(), 12);
    let copies = network_bytes(&net).len();
    let shift = got[copies].0 - got[0].0;
    for k in 0..copies {
        assert_eq!(got[copies + k].0 - got[k].0, shift, "{}", got[k].2);
    }
    let solution = |k: usize, field: &str, offset: usize| at(field)[k] - offset;
    for k in 0..2 {
        let base = solution(
            k,
            "output converged flag",
            offset_of!(Solution<T, 12, 12>, converged),
        );
        assert_eq!(
            base,
            solution(
                k,
                "output inverted flag",
                offset_of!(Solution<T, 12, 12>, inverted)
            )
        );
        for e in 0..12 {
            let slack = at("output slack flag")[k * 12 + e];
            assert_eq!(slack, base + offset_of!(Solution<T, 12, 12>, slack) + e);
        }
    }
    let bases: Vec<usize> = at("output converged flag")
        .iter()
        .map(|o| o - offset_of!(Solution<T, 12, 12>, converged))
        .collect();
    assert_eq!(bases[1] - bases[0], size_of::<Outputs<T, 12, 12, 4>>());

    // Each one out of range is refused by name; in range, the memory passes.
    let bytes = |poke: Option<(usize, u8)>| {
        move |i: usize| match poke {
            Some((at, b)) if at == i => b,
            // SAFETY: as in `Read`: the check asks only for listed bytes.
            _ => unsafe { (&sim as *const Sim<T> as *const u8).add(i).read() },
        }
    };
    assert_eq!(Sim::<T>::check_bytes(bytes(None)), Ok(()));
    for &(offset, values, field, _) in &got {
        assert_eq!(
            Sim::<T>::check_bytes(bytes(Some((offset, values)))),
            Err(Error::Damaged { field }),
            "{field} at {offset}"
        );
        // The largest valid value passes too (a law tag is left out: 3 on another law's
        // element reads its payload as a muscle's flags).
        if field != "element law" {
            assert_eq!(
                Sim::<T>::check_bytes(bytes(Some((offset, values - 1)))),
                Ok(())
            );
        }
    }
    Ok(())
}

/// The slots a shell re-zeroes after a call that switches an enum between variants
/// (`Simulator::drive_slot`, `Simulator::fiber_motion_slot`) are those enums: each starts
/// at the tag byte the restricted-byte walk finds for it in a live simulator (element e's
/// drive; muscle e's fiber motion in the current network, not the initial one), and its
/// walk, through every variant, stays inside it.
#[test]
fn the_switched_slots_are_each_drive_and_each_muscle_s_fiber_motion() -> Result<(), Error> {
    slots::<f64>()?;
    slots::<f32>()
}

fn slots<T: Real>() -> Result<(), Error> {
    use tendon_core::layout::ValueVisitor;
    use tendon_core::network::ElementKind;
    let (net, joints) = common::mixed::<T>();
    let sim = Sim::<T>::new(net, &joints, SimulatorSettings::default())?;
    // A shell re-zeroes the fiber motions only where there are muscles.
    assert!(sim.has_muscles());
    let (pdm, pdm_joints) = common::pdm();
    let tendons_only =
        Simulator::<f64, 8, 8, 2>::new(pdm, &pdm_joints, SimulatorSettings::default())?;
    assert!(!tendons_only.has_muscles());
    let mut read = Read(&sim, Vec::new());
    Sim::<T>::visit_restricted_bytes(&mut read);
    let at = |field: &str| -> Vec<usize> {
        read.1
            .iter()
            .filter(|g| g.2 == field)
            .map(|g| g.0)
            .collect()
    };
    let drives = at("muscle drive");
    assert_eq!(drives.len(), 12);
    for (e, d) in drives.iter().enumerate() {
        assert_eq!(Sim::<T>::drive_slot(e).offset, *d, "drive {e}");
    }
    let elements = sim.network().elements();
    let muscles: Vec<usize> = (0..elements.len())
        .filter(|&e| elements[e].kind() == ElementKind::Muscle)
        .collect();
    assert!(muscles.len() >= 2, "{muscles:?}");
    let motions = at("muscle fiber motion");
    assert_eq!(motions.len(), 2 * muscles.len(), "both networks' motions");
    for (k, e) in muscles.iter().enumerate() {
        assert_eq!(
            Sim::<T>::fiber_motion_slot(*e).offset,
            motions[k],
            "muscle {e}"
        );
    }
    /// Asserts every visited byte lies in `start..end`, reading each tag as `tag`.
    struct Inside(usize, usize, u8);
    impl ValueVisitor for Inside {
        fn value(&mut self, offset: usize, len: usize) {
            assert!(offset >= self.0 && offset + len <= self.1, "{offset}+{len}");
        }
        fn tag(&mut self, offset: usize) -> u8 {
            assert_eq!(offset, self.0, "the tag is the slot's first byte");
            self.2
        }
    }
    for slot in [
        Sim::<T>::drive_slot(11),
        Sim::<T>::fiber_motion_slot(muscles[1]),
    ] {
        for tag in 0..4 {
            let end = slot.offset + slot.size;
            (slot.walk)(&mut Inside(slot.offset, end, tag), slot.offset);
        }
    }
    Ok(())
}
