//! `Simulator::visit_value_bytes` lists where a live simulator's value lies, checked from
//! the memory itself (the only unsafe code here: byte reads of tags and byte writes into
//! the bytes it calls padding): its ranges come in order without overlap inside the
//! simulator; every byte `visit_restricted_bytes` names lies in one; and writing any bytes
//! into all the rest changes nothing — the scribbled simulator prints every field as an
//! untouched copy does, passes `check_bytes`, saves the same state and steps on bit for
//! bit as the copy. A range it missed (a
//! field taken for padding, a variant walked as another) would be scribbled over and show.
//! In both precisions, with every element law, both muscle drives and every fiber motion.

use core::mem::size_of;
use tendon_core::bytes::ByteVisitor;
use tendon_core::layout::ValueVisitor;
use tendon_core::muscle::fes::Stimulation;
use tendon_core::simulator::FiberDynamics;
use tendon_core::{Error, Real, Simulator, SimulatorSettings};

mod common;

type Sim<T> = Simulator<T, 12, 12, 4>;

/// The offsets `visit_restricted_bytes` names.
struct Restricted(Vec<usize>);

impl ByteVisitor for Restricted {
    fn restricted(&mut self, offset: usize, _values: u8, _field: &'static str) -> u8 {
        self.0.push(offset);
        0
    }
}

fn ranges<T: Real>(sim: &Sim<T>) -> Vec<(usize, usize)> {
    common::value_ranges(sim)
}

/// The ranges `visit_state_value_bytes` visits, read from `sim`.
fn state_ranges<T: Real>(sim: &Sim<T>) -> Vec<(usize, usize)> {
    struct Ranges(*const u8, Vec<(usize, usize)>);
    impl ValueVisitor for Ranges {
        fn value(&mut self, offset: usize, len: usize) {
            self.1.push((offset, len));
        }
        fn tag(&mut self, offset: usize) -> u8 {
            // SAFETY: as in `common::value_ranges`.
            unsafe { self.0.add(offset).read() }
        }
    }
    let mut r = Ranges(sim as *const Sim<T> as *const u8, Vec::new());
    Sim::<T>::visit_state_value_bytes(&mut r);
    r.1
}

/// A walk's ranges (offset, length) of a simulator's value.
type Walk<T> = fn(&Sim<T>) -> Vec<(usize, usize)>;

/// Writes `byte` into every byte of `sim` outside the ranges `walk` gives; returns how many.
fn scribble<T: Real>(sim: &mut Sim<T>, byte: u8, walk: Walk<T>) -> usize {
    let value = walk(sim);
    let base = sim as *mut Sim<T> as *mut u8;
    let mut cursor = 0;
    let mut written = 0;
    for (offset, len) in value.into_iter().chain([(size_of::<Sim<T>>(), 0)]) {
        for i in cursor..offset {
            // SAFETY: `i` is inside the simulator and in no value range: padding, which
            // may hold any byte without changing the value.
            unsafe { base.add(i).write(byte) };
            written += 1;
        }
        cursor = offset + len;
    }
    written
}

/// The mixed model stepped into a state where the two output buffers differ, with one
/// muscle stimulated and the other excited (both drives), fiber motions implicit (after a
/// step) or steady (after a refresh), or isometric (quasistatic fibers).
fn live<T: Real>(dynamics: FiberDynamics, refresh: bool) -> Result<Sim<T>, Error> {
    let r = T::from_f64;
    let (net, joints) = common::mixed::<T>();
    let settings = SimulatorSettings {
        fiber_dynamics: dynamics,
        ..SimulatorSettings::default()
    };
    let mut sim = Sim::<T>::new(net, &joints, settings)?;
    sim.set_stimulation(
        6,
        Stimulation {
            amplitude: r(20.0),
            pulse_width: r(300.0),
            frequency: r(40.0),
        },
    )?;
    sim.set_excitation(8, r(0.6))?;
    for degrees in [0.0, 30.0, 20.0] {
        sim.set_joint_angle(0, r(f64::to_radians(degrees)))?;
        sim.step(r(0.005))?;
    }
    if refresh {
        sim.set_joint_angle(0, r(f64::to_radians(22.0)))?;
        sim.refresh()?;
    }
    Ok(sim)
}

/// Every output of `a` and `b` the same, bit for bit (compared as their debug text, which
/// prints each number exactly).
fn same<T: Real>(a: &Sim<T>, b: &Sim<T>) {
    assert_eq!(format!("{:?}", a.outputs()), format!("{:?}", b.outputs()));
}

fn check<T: Real>(dynamics: FiberDynamics, refresh: bool) -> Result<(), Error> {
    let mut sim = live::<T>(dynamics, refresh)?;
    let value = ranges(&sim);
    let mut end = 0;
    for &(offset, len) in &value {
        assert!(offset >= end, "range {offset}+{len} after {end}");
        end = offset + len;
    }
    assert!(end <= size_of::<Sim<T>>());
    let mut restricted = Restricted(Vec::new());
    Sim::<T>::visit_restricted_bytes(&mut restricted);
    for at in restricted.0 {
        assert!(
            value.iter().any(|&(o, l)| (o..o + l).contains(&at)),
            "restricted byte {at} in padding"
        );
    }

    let untouched = sim;
    let mut state = vec![0u8; Sim::<T>::SNAPSHOT_LEN];
    let mut scribbled_state = state.clone();
    untouched.snapshot(&mut state)?;
    // The state walk takes the constants whole: each of its ranges ordered, and every
    // range of the whole walk inside one of them (so it never calls a value padding).
    let coarse = state_ranges(&sim);
    let mut end = 0;
    for &(offset, len) in &coarse {
        assert!(offset >= end, "state range {offset}+{len} after {end}");
        end = offset + len;
    }
    for &(o, l) in &value {
        assert!(
            coarse.iter().any(|&(so, sl)| so <= o && o + l <= so + sl),
            "range {o}+{l} in no state range"
        );
    }
    assert!(
        3 * coarse.len() < 2 * value.len(),
        "{} of {}",
        coarse.len(),
        value.len()
    );
    let walks: [Walk<T>; 2] = [ranges, state_ranges];
    for (byte, walk) in [0x00, 0xff, 0xa5]
        .into_iter()
        .zip(walks.into_iter().cycle())
    {
        let padding = scribble(&mut sim, byte, walk);
        assert!(padding > 0, "no padding found");
        let base = &sim as *const Sim<T> as *const u8;
        // SAFETY: every offset below the simulator's size is inside it; the bytes are
        // initialised (fields, or padding just written).
        Sim::<T>::check_bytes(|i| unsafe { base.add(i).read() })?;
        sim.check_constants()?;
        // Every field as its type prints it (numbers exactly), reachable by a call or not.
        assert_eq!(
            format!("{sim:?}"),
            format!("{untouched:?}"),
            "a value changed"
        );
        sim.snapshot(&mut scribbled_state)?;
        let changed = state.iter().zip(&scribbled_state).position(|(a, b)| a != b);
        assert_eq!(changed, None, "the saved state changed (at that byte)");
    }
    same(&sim, &untouched);
    let mut untouched = untouched;
    let r = T::from_f64;
    for degrees in [25.0, 10.0, 28.0] {
        for s in [&mut sim, &mut untouched] {
            s.set_joint_angle(0, r(f64::to_radians(degrees)))?;
            s.step(r(0.01))?;
        }
        same(&sim, &untouched);
    }
    Ok(())
}

#[test]
fn the_value_ranges_hold_the_whole_value_and_the_rest_is_padding() -> Result<(), Error> {
    for (dynamics, refresh) in [
        (FiberDynamics::ForceVelocity, false),
        (FiberDynamics::ForceVelocity, true),
        (FiberDynamics::Quasistatic, false),
    ] {
        check::<f64>(dynamics, refresh)?;
        check::<f32>(dynamics, refresh)?;
    }
    Ok(())
}
