//! A simulator's state as data: [`Simulator::save`] and [`Simulator::load`] as numbers
//! of the simulator's precision, and [`Simulator::snapshot`] and [`Simulator::restore`]
//! as versioned bytes — the one format the FMU's FMU states and the C ABI's saved states
//! carry.
//!
//! The bytes: a 32-byte header, then the [`Simulator::SAVED_LEN`] numbers of
//! [`Simulator::save`], each little-endian. The header: `b"TNDN"`, the format version (6),
//! the precision (`size_of::<T>()`: 4 or 8), two zero bytes, the capacities `N`, `E`, `J`
//! as little-endian `u16`, two zero bytes, the model's fingerprint (64-bit FNV-1a of the
//! network as built: every node's drawn position, load and whether it is held, every
//! element's ends, slack length and law with its constants; every joint; the settings)
//! and a checksum (FNV-1a of everything
//! before and after it). A snapshot restores only into a simulator of the same precision,
//! capacities and model, and only undamaged.

use crate::continuation::Path;
use crate::dofs::DofVector;
use crate::error::Error;
use crate::muscle::fes::Stimulation;
use crate::muscle::fiber_step;
use crate::muscle::thelen2003::FiberMotion;
use crate::network::{Element, Law};
use crate::real::Real;

use super::{is_muscle, Drive, Simulator, Time};

/// The first four bytes of a snapshot.
const SNAPSHOT_MAGIC: [u8; 4] = *b"TNDN";
/// The snapshot format's version.
const SNAPSHOT_VERSION: u8 = 6;
/// Bytes before the numbers.
const SNAPSHOT_HEADER: usize = 32;
/// Where the header holds the model's fingerprint and the checksum.
const FINGERPRINT_AT: usize = 16;
const CHECKSUM_AT: usize = 24;

impl<T: Real, const N: usize, const E: usize, const J: usize> Simulator<T, N, E, J> {
    /// Length of the array [`Simulator::save`] fills.
    pub const SAVED_LEN: usize = 17 + J + 12 * E + 14 * N;

    /// Writes the simulator's state (time, posture, drives, activations, fiber motion and history,
    /// equilibrium positions and solver status) into `out` as numbers, for an importer's
    /// FMU-state snapshot. [`Simulator::load`] on a simulator built from the same
    /// network and settings restores it exactly. Returns the number of values written.
    pub fn save(&self, out: &mut [T]) -> Result<usize, Error> {
        if out.len() < Self::SAVED_LEN {
            return Err(Error::BufferTooSmall {
                field: "saved state buffer (values)",
                needed: Self::SAVED_LEN,
                given: out.len(),
            });
        }
        let mut w = Numbers { out, at: 0 };
        self.write_state(&mut w);
        Ok(w.at)
    }

    /// The state, value by value, into `w` (the layout [`Simulator::load`] reads).
    fn write_state(&self, w: &mut impl Sink<T>) {
        let nodes = self.network.nodes().len();
        let elements = self.network.elements().len();
        w.put(T::from_f64(SAVE_MAGIC));
        w.put(T::from_usize(nodes));
        w.put(T::from_usize(elements));
        w.put(T::from_usize(self.joint_count()));
        // The time in two values: its high part here, the low part near the end (below).
        w.put(self.out().time.high);
        w.put(T::from_usize(self.out().solution.iterations));
        w.put(self.out().solution.residual);
        w.put(T::from_usize(J));
        w.put(if self.stepped { T::ONE } else { T::ZERO });
        for a in self.joint_angle {
            w.put(a);
        }
        for i in 0..E {
            let (drive, motion) = if i < elements {
                // Between calls a fiber is isometric or in an implicit step (a refresh's
                // steady motion lasts only for its solve).
                let motion = match self.network.elements()[i].law {
                    Law::Thelen2003Muscle {
                        motion:
                            FiberMotion::Implicit {
                                anchor_length,
                                step: dt,
                            },
                        ..
                    } => [T::ONE, anchor_length, dt],
                    _ => [T::ZERO; 3],
                };
                let drive = match self.drive[i] {
                    Drive::Excitation(u) => [T::ZERO, u, T::ZERO, T::ZERO],
                    Drive::Stimulation(s) => [T::ONE, s.amplitude, s.pulse_width, s.frequency],
                };
                (drive, motion)
            } else {
                ([T::ZERO; 4], [T::ZERO; 3])
            };
            for v in drive.iter().chain(motion.iter()) {
                w.put(*v);
            }
            w.put(self.out().activation[i]);
            w.put(self.out().excitation[i]);
            w.put(self.fiber_state[i]);
            w.put(self.fiber_before[i]);
        }
        for i in 0..N {
            let held = if i < nodes {
                self.network.position(i)
            } else {
                [T::ZERO; 2]
            };
            let solved = self.out().solution.positions.node(i);
            let state = self.path.point(0).map_or([T::ZERO; 2], |p| p.1.node(i));
            for v in held.iter().chain(solved.iter()).chain(state.iter()) {
                w.put(*v);
            }
        }
        // The path the next step's start is extrapolated from: without it a restored
        // simulator would start its next solve elsewhere and end it in other rounding.
        w.put(T::from_usize(self.path.len()));
        for k in 0..3 {
            let (s, x) = self
                .path
                .point(k)
                .copied()
                .unwrap_or((T::ZERO, DofVector::filled(T::ZERO)));
            w.put(s);
            for i in 0..N {
                let p = x.node(i);
                w.put(p[0]);
                w.put(p[1]);
            }
        }
        w.put(self.out().time.low);
        w.put(self.fiber_dt);
        // The posture's sample before the last (the held nodes at the last step's start).
        w.put(self.posture_dt);
        for i in 0..N {
            let p = self.posture_before.node(i);
            w.put(p[0]);
            w.put(p[1]);
        }
        // Whether the outputs are a refresh's (solved with each fiber moving steadily, at
        // inputs set since the last step), and which elements were slack at the path's
        // newest point (the last step's outputs, which a refresh does not replace there).
        w.put(if self.current != self.path_outputs {
            T::ONE
        } else {
            T::ZERO
        });
        for slack in self.path_slack() {
            w.put(if slack { T::ONE } else { T::ZERO });
        }
    }

    /// Restores a state [`Simulator::save`] wrote — any inputs set since its last step
    /// pending, as they were — then its outputs by one evaluation at the saved equilibrium
    /// (a refresh's as the refresh solved it), so bit-identical. `Err` — a buffer from a
    /// different network, values out of range, positions that are no equilibrium — leaves
    /// the simulator unchanged.
    pub fn load(&mut self, data: &[T]) -> Result<(), Error> {
        if data.len() < Self::SAVED_LEN {
            return Err(Error::BufferTooSmall {
                field: "saved state (values)",
                needed: Self::SAVED_LEN,
                given: data.len(),
            });
        }
        self.read_state(&data)
    }

    /// Restores the state from the values of [`Simulator::write_state`]'s layout (at
    /// least [`Simulator::SAVED_LEN`] of them).
    fn read_state(&mut self, data: &impl Source<T>) -> Result<(), Error> {
        let nodes = self.network.nodes().len();
        let elements = self.network.elements().len();
        let header = [
            T::from_f64(SAVE_MAGIC),
            T::from_usize(nodes),
            T::from_usize(elements),
            T::from_usize(self.joint_count()),
        ];
        if (0..4).any(|i| data.at(i) != header[i]) || data.at(7) != T::from_usize(J) {
            return Err(Error::StateMismatch {
                field: "made by another network (nodes, elements or joints)",
            });
        }
        for i in 0..Self::SAVED_LEN {
            let v = data.at(i);
            if !v.is_finite() {
                return Err(Error::NotFinite {
                    field: "saved state",
                    index: Some(i),
                    value: v.to_f64(),
                });
            }
        }
        let mut next = *self;
        let mut r = 4;
        let mut take = || {
            let v = data.at(r);
            r += 1;
            v
        };
        let time_high = take();
        let iterations = take().to_f64() as usize;
        let residual = take();
        take();
        next.stepped = take() == T::ONE;
        for j in 0..J {
            next.joint_angle[j] = take();
        }
        for i in 0..E {
            let d = [take(), take(), take(), take()];
            let m = [take(), take(), take()];
            let a = take();
            let u = take();
            let fiber = take();
            let before = take();
            if i >= elements {
                continue;
            }
            next.fiber_state[i] = fiber;
            next.fiber_before[i] = before;
            if is_muscle(&next.network.elements()[i].law) {
                // Set in place, as the setters do (`Drive::set_excitation`).
                if d[0] == T::ONE {
                    let s = Stimulation {
                        amplitude: d[1],
                        pulse_width: d[2],
                        frequency: d[3],
                    };
                    next.settings.fes.excitation(&s)?;
                    next.drive[i].set_stimulation(s);
                } else {
                    if d[1] < T::ZERO || d[1] > T::ONE {
                        return Err(Error::OutOfRange {
                            field: "saved excitation",
                            value: d[1].to_f64(),
                            min: 0.0,
                            max: 1.0,
                        });
                    }
                    next.drive[i].set_excitation(d[1]);
                }
                let motion = if m[0] == T::ONE {
                    FiberMotion::Implicit {
                        anchor_length: m[1],
                        step: m[2],
                    }
                } else {
                    FiberMotion::Isometric
                };
                next.network.set_fiber_motion(i, motion)?;
                next.network.set_activation(i, a)?;
            }
            next.out_mut().activation[i] = a;
            next.out_mut().excitation[i] = u;
        }
        let mut positions = self.out().solution.positions;
        let mut position_state = DofVector::filled(T::ZERO);
        for i in 0..N {
            let held = [take(), take()];
            let solved = [take(), take()];
            let state = [take(), take()];
            if i < nodes {
                position_state.set_node(i, state);
                if self.network.nodes()[i].fixed {
                    next.network.set_position(i, held[0], held[1])?;
                }
                positions.set_node(i, solved);
            }
        }
        // The held nodes where the inputs set them: an input set since the last solve is
        // pending (the next step takes it). The outputs are solved again where they were
        // solved, the held nodes at their solved positions, and the pending ones set back.
        let pending = next.network.held_positions();
        for i in 0..nodes {
            if self.network.nodes()[i].fixed {
                let [x, y] = positions.node(i);
                next.network.set_position(i, x, y)?;
            }
        }
        let count = take();
        if !(count >= T::ZERO && count <= T::from_f64(3.0)) {
            return Err(Error::OutOfRange {
                field: "saved path length",
                value: count.to_f64(),
                min: 0.0,
                max: 3.0,
            });
        }
        let mut saved_path = [(T::ZERO, DofVector::filled(T::ZERO)); 3];
        for point in saved_path.iter_mut() {
            point.0 = take();
            for i in 0..N {
                point.1.set_node(i, [take(), take()]);
            }
        }
        next.path = Path::new();
        for point in saved_path.iter().take(count.to_f64() as usize).rev() {
            next.path.push(point.0, &point.1);
        }
        if next.path.is_empty() {
            next.path = Path::starting_at(T::ZERO, &position_state);
        }
        let time = Time::from_parts(time_high, take());
        if !(time.seconds() >= 0.0 && time.seconds() <= super::MAX_TIME) {
            return Err(Error::OutOfRange {
                field: "saved time (s)",
                value: time.seconds(),
                min: 0.0,
                max: super::MAX_TIME,
            });
        }
        next.out_mut().time = time;
        let fiber_dt = take();
        if !(fiber_dt == T::from_f64(fiber_step::NO_HISTORY)
            || fiber_dt >= T::ZERO && fiber_dt <= T::from_f64(super::MAX_DT))
        {
            return Err(Error::OutOfRange {
                field: "saved fiber step (s)",
                value: fiber_dt.to_f64(),
                min: fiber_step::NO_HISTORY,
                max: super::MAX_DT,
            });
        }
        next.fiber_dt = fiber_dt;
        let posture_dt = take();
        if !(posture_dt >= T::ZERO && posture_dt <= T::from_f64(super::MAX_DT)) {
            return Err(Error::OutOfRange {
                field: "saved posture step (s)",
                value: posture_dt.to_f64(),
                min: 0.0,
                max: super::MAX_DT,
            });
        }
        next.posture_dt = posture_dt;
        for i in 0..N {
            next.posture_before.set_node(i, [take(), take()]);
        }
        let refreshed = take() == T::ONE;
        let mut path_slack = [false; E];
        for slack in path_slack.iter_mut() {
            *slack = take() == T::ONE;
        }
        // The path's newest point is the loaded equilibrium, or after a refresh the last
        // step's, whose slack flags the spare outputs then keep (`Simulator::path_slack`).
        let current = next.current;
        next.path_outputs = if refreshed {
            let spare = next.spare();
            next.outputs[spare].solution.slack = path_slack;
            spare
        } else {
            current
        };
        // The outputs again as the solve (or the refresh) that reached them wrote them: one
        // evaluation where it ended, whose verdict is that solve's. Only where that look
        // finds no balance (a state not reached so, or a verdict that took the solve's
        // history) is the equilibrium solved from there, as a refused state is.
        let (mut torque, mut work) = next.evaluate_into(&positions, current, refreshed);
        if !next.outputs[current].solution.converged {
            let (solved, spent) = next.solve_into(&positions, current, refreshed);
            (torque, work) = (solved?, spent);
        }
        next.network.set_held_positions(&pending)?;
        let solution = &mut next.outputs[current].solution;
        solution.iterations = iterations;
        solution.residual = residual;
        next.out_mut().joint_torque = torque;
        next.out_mut().solves = 1;
        next.out_mut().work = work.spent();
        // A number no valid history leaves (a joint angle beyond half a turn, an output
        // excitation above 1) is refused here, as the check of a live simulator would find
        // it damaged.
        next.check_numbers()
            .map_err(|e| Error::StateMismatch { field: e.field() })?;
        *self = next;
        Ok(())
    }

    /// Length of the bytes [`Simulator::snapshot`] writes.
    pub const SNAPSHOT_LEN: usize = SNAPSHOT_HEADER + Self::SAVED_LEN * T::BYTES;

    /// Writes the state as versioned bytes (the module documentation has the layout) into
    /// the front of `out`; returns their number, [`Simulator::SNAPSHOT_LEN`].
    pub fn snapshot(&self, out: &mut [u8]) -> Result<usize, Error> {
        let given = out.len();
        let Some(out) = out.get_mut(..Self::SNAPSHOT_LEN) else {
            return Err(Error::BufferTooSmall {
                field: "snapshot buffer (bytes)",
                needed: Self::SNAPSHOT_LEN,
                given,
            });
        };
        let (head, body) = out.split_at_mut(SNAPSHOT_HEADER);
        head.copy_from_slice(&self.snapshot_header());
        self.write_state(&mut LeBytes { out: body, at: 0 });
        let sum = checksum(out).to_le_bytes();
        out[CHECKSUM_AT..CHECKSUM_AT + 8].copy_from_slice(&sum);
        Ok(Self::SNAPSHOT_LEN)
    }

    /// Restores a state [`Simulator::snapshot`] wrote. `Err` (other bytes; another
    /// format version, precision, capacity or network; values out of range) leaves the
    /// simulator unchanged.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let mismatch = |field| Err(Error::StateMismatch { field });
        if bytes.get(..4) != Some(&SNAPSHOT_MAGIC[..]) {
            return mismatch("not a tendon simulator state");
        }
        // The header first, so that a state of another build or model says so whatever its
        // length; then the length, then the checksum.
        let expected = self.snapshot_header();
        let head = bytes.get(..CHECKSUM_AT).unwrap_or(bytes);
        if let Some(k) = (0..head.len()).find(|&k| head[k] != expected[k]) {
            return mismatch(match k {
                4 => "another format version",
                5 => "another precision (bytes per number)",
                FINGERPRINT_AT.. => "another model (its network, joints or settings differ)",
                _ => "another capacity (nodes, elements, joints)",
            });
        }
        let Some(bytes) = bytes.get(..Self::SNAPSHOT_LEN) else {
            return Err(Error::BufferTooSmall {
                field: "snapshot bytes",
                needed: Self::SNAPSHOT_LEN,
                given: bytes.len(),
            });
        };
        let (head, body) = bytes.split_at(SNAPSHOT_HEADER);
        let stored = u64::from_le_bytes(head[CHECKSUM_AT..].try_into().unwrap_or([0; 8]));
        if stored != checksum(bytes) {
            return mismatch("damaged bytes (the checksum differs)");
        }
        self.read_state(&LeBytesIn(body))
    }

    /// The header of this simulator's snapshots, up to the checksum.
    fn snapshot_header(&self) -> [u8; SNAPSHOT_HEADER] {
        let mut h = [0u8; SNAPSHOT_HEADER];
        h[..4].copy_from_slice(&SNAPSHOT_MAGIC);
        h[4] = SNAPSHOT_VERSION;
        h[5] = T::BYTES as u8;
        for (k, n) in [N, E, J].into_iter().enumerate() {
            let n = u16::try_from(n).unwrap_or(u16::MAX).to_le_bytes();
            h[8 + 2 * k..10 + 2 * k].copy_from_slice(&n);
        }
        h[FINGERPRINT_AT..CHECKSUM_AT].copy_from_slice(&self.fingerprint().to_le_bytes());
        h
    }

    /// 64-bit FNV-1a of the model as built and simulated: every node's drawn position, load
    /// and whether it is held, every element's ends, slack length and law with its
    /// constants (and a muscle's initial drive), every joint, and every setting but the work
    /// budget, an input like the posture ([`Simulator::set_max_work`]; not the current
    /// activation or fiber state, which a saved state carries either): a state steps on bit
    /// for bit only where all of these are the same, and the budget does not bind.
    fn fingerprint(&self) -> u64 {
        let mut h = self.network_fingerprint();
        for j in self.joints.held() {
            h.word(j.node as u64);
            for x in [
                j.neutral[0],
                j.neutral[1],
                j.direction[0],
                j.direction[1],
                j.moment_arm,
            ] {
                h.number(x);
            }
            h.byte(j.action as u8);
        }
        let s = &self.settings;
        h.word(s.solver.max_iterations as u64);
        let a = &s.activation;
        let f = &s.fes;
        for x in [
            s.solver.relative_tolerance,
            a.activation_time_constant,
            a.deactivation_time_constant,
            a.minimum_activation,
            f.threshold_charge,
            f.saturation_charge,
            f.frequency_constant,
        ] {
            h.number(x);
        }
        h.byte(s.fiber_dynamics as u8);
        let sub = &s.fiber_substeps;
        h.word(u64::from(sub.max_count));
        for x in [
            sub.max_activation_change,
            sub.max_posture_change,
            sub.max_force_error,
        ] {
            h.number(x);
        }
        h.0
    }

    /// The network part of [`Simulator::fingerprint`].
    fn network_fingerprint(&self) -> Fnv {
        let mut h = Fnv::new();
        for n in self.initial.nodes() {
            h.number(n.x);
            h.number(n.y);
            h.byte(u8::from(n.fixed));
        }
        for l in self.initial.loads() {
            h.number(l[0]);
            h.number(l[1]);
        }
        for e in self.initial.elements() {
            element_constants(e, &mut h);
            // The network as built keeps its muscles' initial drive: a constant there,
            // which a reset starts from.
            if let Law::Thelen2003Muscle {
                activation, motion, ..
            } = e.law
            {
                h.number(activation);
                if let FiberMotion::Implicit {
                    anchor_length,
                    step,
                } = motion
                {
                    h.number(anchor_length);
                    h.number(step);
                }
            }
        }
        h
    }

    /// FNV-1a of every constant the simulator holds: [`Simulator::fingerprint`] (the
    /// initial network, the joints, the settings) and the constants of the network it
    /// solves (which nodes are held, the loads, each element's ends, slack length and
    /// law), which no method changes once built — only a stray write does.
    pub(super) fn constants_checksum(&self) -> u64 {
        let mut h = Fnv(self.fingerprint());
        for n in self.network.nodes() {
            h.byte(u8::from(n.fixed));
            // A free node's coordinates are where it is drawn, what a solve may start from;
            // a held node's move with the posture ([`Simulator::check_numbers`]).
            if !n.fixed {
                h.number(n.x);
                h.number(n.y);
            }
        }
        for net in [&self.initial, &self.network] {
            for t in net.triangles() {
                for corner in [t.p, t.q, t.r] {
                    h.word(u64::from(corner));
                }
                h.byte(u8::from(t.counter_clockwise));
            }
        }
        for l in self.network.loads() {
            h.number(l[0]);
            h.number(l[1]);
        }
        for e in self.network.elements() {
            element_constants(e, &mut h);
        }
        h.0
    }
}

/// An element's ends, slack length and law with its constants (not its activation or
/// fiber motion, which are state), into `h`.
fn element_constants<T: Real>(e: &Element<T>, h: &mut Fnv) {
    h.word(e.from as u64);
    h.word(e.to as u64);
    h.number(e.slack_length);
    match e.law {
        Law::Tendon { stiffness } => {
            h.byte(1);
            h.number(stiffness);
        }
        Law::Strut { stiffness } => {
            h.byte(2);
            h.number(stiffness);
        }
        Law::Thelen2003Tendon {
            max_isometric_force,
        } => {
            h.byte(3);
            h.number(max_isometric_force);
        }
        Law::Thelen2003Muscle {
            muscle,
            with_tendon,
            ..
        } => {
            h.byte(4);
            for c in muscle.constants() {
                h.number(c);
            }
            h.byte(u8::from(with_tendon));
        }
    }
}

/// Where [`Simulator::write_state`] puts its values.
trait Sink<T> {
    fn put(&mut self, v: T);
}

/// Values into a slice of numbers (past its end: dropped; the callers size it).
struct Numbers<'a, T> {
    out: &'a mut [T],
    at: usize,
}

impl<T: Copy> Sink<T> for Numbers<'_, T> {
    fn put(&mut self, v: T) {
        if let Some(slot) = self.out.get_mut(self.at) {
            *slot = v;
        }
        self.at += 1;
    }
}

/// Values into bytes, little-endian, `T::BYTES` each.
struct LeBytes<'a> {
    out: &'a mut [u8],
    at: usize,
}

impl<T: Real> Sink<T> for LeBytes<'_> {
    fn put(&mut self, v: T) {
        if let Some(b) = self.out.get_mut(self.at..self.at + T::BYTES) {
            v.write_le(b);
        }
        self.at += T::BYTES;
    }
}

/// Where [`Simulator::read_state`] reads its values (by index: it checks them all before
/// it takes any).
trait Source<T> {
    fn at(&self, i: usize) -> T;
}

impl<T: Real> Source<T> for &[T] {
    fn at(&self, i: usize) -> T {
        self.get(i).copied().unwrap_or(T::ZERO)
    }
}

/// Values from little-endian bytes.
struct LeBytesIn<'a>(&'a [u8]);

impl<T: Real> Source<T> for LeBytesIn<'_> {
    fn at(&self, i: usize) -> T {
        self.0
            .get(i * T::BYTES..(i + 1) * T::BYTES)
            .map_or(T::ZERO, T::read_le)
    }
}

/// 64-bit FNV-1a (Fowler–Noll–Vo): a fingerprint and a checksum against accidental damage,
/// not against tampering.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn byte(&mut self, b: u8) {
        self.0 ^= u64::from(b);
        self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.byte(b);
        }
    }
    fn number<T: Real>(&mut self, x: T) {
        self.word(x.to_f64().to_bits());
    }
}

/// The checksum of a snapshot: FNV-1a of all its bytes but the checksum's own eight.
fn checksum(snapshot: &[u8]) -> u64 {
    let mut h = Fnv::new();
    for (i, b) in snapshot.iter().enumerate() {
        if !(CHECKSUM_AT..CHECKSUM_AT + 8).contains(&i) {
            h.byte(*b);
        }
    }
    h.0
}

/// First value of a saved state, as a format check (7 464 110 before the continuation
/// path was saved).
const SAVE_MAGIC: f64 = 7_464_111.0;
