//! A simulator's state as data: [`Simulator::save`] and [`Simulator::load`] as numbers
//! of the simulator's precision, and [`Simulator::snapshot`] and [`Simulator::restore`]
//! as versioned bytes — the one format the FMU's FMU states and the C ABI's saved states
//! carry.
//!
//! The bytes: a 16-byte header — `b"TNDN"`, the format version (1), the precision
//! (`size_of::<T>()`: 4 or 8), two zero bytes, the capacities `N`, `E`, `J` as
//! little-endian `u16`, two zero bytes — then the [`Simulator::SAVED_LEN`] numbers of
//! [`Simulator::save`], each little-endian. A snapshot restores only into a simulator of
//! the same precision, capacities and network.

use crate::continuation::Path;
use crate::dofs::DofVector;
use crate::equilibrium::Solution;
use crate::error::Error;
use crate::muscle::fes::Stimulation;
use crate::muscle::thelen2003::FiberMotion;
use crate::network::Law;
use crate::real::Real;

use super::{equilibrium, is_muscle, Drive, Simulator, Time};

/// The first four bytes of a snapshot.
const SNAPSHOT_MAGIC: [u8; 4] = *b"TNDN";
/// The snapshot format's version.
const SNAPSHOT_VERSION: u8 = 1;
/// Bytes before the numbers.
const SNAPSHOT_HEADER: usize = 16;

impl<T: Real, const N: usize, const E: usize, const J: usize> Simulator<T, N, E, J> {
    /// Length of the array [`Simulator::save`] fills.
    pub const SAVED_LEN: usize = 14 + J + 10 * E + 12 * N;

    /// Writes the simulator's state (time, posture, drives, activations, fiber motion,
    /// equilibrium positions and solver status) into `out` as numbers, for an importer's
    /// FMU-state snapshot. [`Simulator::load`] on a simulator built from the same
    /// network and settings restores it exactly. Returns the number of values written.
    pub fn save(&self, out: &mut [T]) -> Result<usize, Error> {
        if out.len() < Self::SAVED_LEN {
            return Err(Error::CapacityExceeded {
                field: "saved state buffer",
                count: Self::SAVED_LEN,
                capacity: out.len(),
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
        // The time in two values: its high part here, the low part last (below).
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
                let motion = match self.network.elements()[i].law {
                    Law::Thelen2003Muscle {
                        motion:
                            FiberMotion::BackwardEuler {
                                previous_fiber_length,
                                dt,
                            },
                        ..
                    } => [T::ONE, previous_fiber_length, dt],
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
    }

    /// Restores a state [`Simulator::save`] wrote, then the outputs by re-solving from the
    /// saved equilibrium (already balanced, so bit-identical). `Err` — a buffer from a
    /// different network, or values out of range — leaves the simulator unchanged.
    pub fn load(&mut self, data: &[T]) -> Result<(), Error> {
        if data.len() < Self::SAVED_LEN {
            return Err(Error::TooFewPoints {
                field: "saved state",
                count: data.len(),
                min: Self::SAVED_LEN,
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
            return Err(Error::OutOfRange {
                field: "saved state (made by a different network)",
                value: data.at(1).to_f64(),
                min: nodes as f64,
                max: nodes as f64,
            });
        }
        for i in 0..Self::SAVED_LEN {
            let v = data.at(i);
            if !v.is_finite() {
                return Err(Error::NotFinite {
                    field: "saved state",
                    index: i,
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
            if i >= elements {
                continue;
            }
            next.fiber_state[i] = fiber;
            if is_muscle(&next.network.elements()[i].law) {
                next.drive[i] = if d[0] == T::ONE {
                    let s = Stimulation {
                        amplitude: d[1],
                        pulse_width: d[2],
                        frequency: d[3],
                    };
                    next.settings.fes.excitation(&s)?;
                    Drive::Stimulation(s)
                } else {
                    if d[1] < T::ZERO || d[1] > T::ONE {
                        return Err(Error::OutOfRange {
                            field: "saved excitation",
                            value: d[1].to_f64(),
                            min: 0.0,
                            max: 1.0,
                        });
                    }
                    Drive::Excitation(d[1])
                };
                let motion = if m[0] == T::ONE {
                    FiberMotion::BackwardEuler {
                        previous_fiber_length: m[1],
                        dt: m[2],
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
        next.out_mut().time = Time::from_parts(time_high, take());
        let mut solution = Solution::empty();
        let torque = equilibrium(
            &next.settings,
            &next.joints,
            &next.network,
            Some(&positions),
            &mut solution,
        )?;
        solution.iterations = iterations;
        solution.residual = residual;
        next.out_mut().solution = solution;
        next.out_mut().joint_torque = torque;
        *self = next;
        Ok(())
    }

    /// Length of the bytes [`Simulator::snapshot`] writes.
    pub const SNAPSHOT_LEN: usize = SNAPSHOT_HEADER + Self::SAVED_LEN * T::BYTES;

    /// Writes the state as versioned bytes (the module documentation has the layout) into
    /// the front of `out`; returns their number, [`Simulator::SNAPSHOT_LEN`].
    pub fn snapshot(&self, out: &mut [u8]) -> Result<usize, Error> {
        let capacity = out.len();
        let Some(out) = out.get_mut(..Self::SNAPSHOT_LEN) else {
            return Err(Error::CapacityExceeded {
                field: "snapshot buffer",
                count: Self::SNAPSHOT_LEN,
                capacity,
            });
        };
        let (head, body) = out.split_at_mut(SNAPSHOT_HEADER);
        head.copy_from_slice(&Self::snapshot_header());
        self.write_state(&mut LeBytes { out: body, at: 0 });
        Ok(Self::SNAPSHOT_LEN)
    }

    /// Restores a state [`Simulator::snapshot`] wrote. `Err` (other bytes; another
    /// format version, precision, capacity or network; values out of range) leaves the
    /// simulator unchanged.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let Some(bytes) = bytes.get(..Self::SNAPSHOT_LEN) else {
            return Err(Error::TooFewPoints {
                field: "snapshot bytes",
                count: bytes.len(),
                min: Self::SNAPSHOT_LEN,
            });
        };
        let (head, body) = bytes.split_at(SNAPSHOT_HEADER);
        let expected = Self::snapshot_header();
        if let Some(k) = (0..SNAPSHOT_HEADER).find(|&k| head[k] != expected[k]) {
            return Err(Error::OutOfRange {
                field: match k {
                    0..=3 => "snapshot (not a tendon simulator state)",
                    4 => "snapshot format version",
                    5 => "snapshot precision (bytes per number)",
                    _ => "snapshot capacities (nodes, elements, joints)",
                },
                value: f64::from(head[k]),
                min: f64::from(expected[k]),
                max: f64::from(expected[k]),
            });
        }
        self.read_state(&LeBytesIn(body))
    }

    /// The header of this simulator type's snapshots.
    fn snapshot_header() -> [u8; SNAPSHOT_HEADER] {
        let mut h = [0u8; SNAPSHOT_HEADER];
        h[..4].copy_from_slice(&SNAPSHOT_MAGIC);
        h[4] = SNAPSHOT_VERSION;
        h[5] = T::BYTES as u8;
        for (k, n) in [N, E, J].into_iter().enumerate() {
            let n = u16::try_from(n).unwrap_or(u16::MAX).to_le_bytes();
            h[8 + 2 * k..10 + 2 * k].copy_from_slice(&n);
        }
        h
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

/// First value of a saved state, as a format check (7 464 110 before the continuation
/// path was saved).
const SAVE_MAGIC: f64 = 7_464_111.0;
