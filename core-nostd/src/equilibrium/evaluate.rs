//! The state of the network at trial positions: element lengths, forces and stiffnesses,
//! the out-of-balance force and the energy — what every Newton iteration and line-search
//! trial evaluates.

use crate::axial::{evaluate, evaluate_linear, AxialState};
use crate::dofs::DofVector;
use crate::network::Network;
use crate::real::Real;

/// Forces, energy and element states at positions `x`, for up to `P` nodes and `F`
/// elements (the solve's tier, see `equilibrium::newton`).
pub(super) struct Evaluation<T, const P: usize, const F: usize> {
    /// Out-of-balance force `f_ext + f_int` at every node.
    pub(super) out_of_balance: DofVector<T, P>,
    pub(super) energy: T,
    /// Sum of the magnitudes of the terms of `energy`: its rounding is ε times this, not
    /// ε·|energy| (the load's work and the elements' energies nearly cancel near an
    /// equilibrium, so the total can be far smaller than its parts).
    pub(super) energy_magnitude: T,
    /// Per element, in one record each (one stream to walk, not four).
    pub(super) elements: [ElementState<T>; F],
    pub(super) largest_force: T,
    /// Some strut is in compression: its geometric stiffness `T/l < 0` makes the
    /// consistent tangent possibly indefinite.
    pub(super) compression: bool,
    /// Largest out-of-balance component at the free nodes (the residual).
    pub(super) residual: T,
    /// Every element has a valid state with a finite force (an equilibrium needs both: a
    /// muscle without an internal equilibrium, or a NaN that `max` let through the
    /// residual, is none).
    pub(super) valid: bool,
    /// `Σₑ max(|k_m|, T⁺/l)`: an upper bound of every diagonal entry of the
    /// positive-semidefinite tangent, one add per element. The convergence test's rounding
    /// floor needs the largest entry itself ([`stiffest_diagonal`]) only when the bound
    /// cannot decide it, which the scatter per node it costs is then spent on.
    pub(super) stiffness_bound: T,
    /// Largest coordinate magnitude of any node (the positions' rounding scale).
    pub(super) size: T,
}

/// One element at the evaluated positions.
#[derive(Clone, Copy)]
pub(super) struct ElementState<T> {
    pub(super) state: AxialState<T>,
    pub(super) length: T,
    /// Unit vector `from` → `to` (zero if the ends coincide).
    pub(super) direction: [T; 2],
    /// Geometric stiffness `T/l` (zero if the ends coincide): kept for the tangent, which
    /// would otherwise divide again.
    pub(super) geometric: T,
}

impl<T: Real, const P: usize, const F: usize> Evaluation<T, P, F> {
    pub(super) fn empty() -> Self {
        let zero = ElementState {
            state: AxialState::slack(),
            length: T::ZERO,
            direction: [T::ZERO; 2],
            geometric: T::ZERO,
        };
        Evaluation {
            out_of_balance: DofVector::filled(T::ZERO),
            energy: T::ZERO,
            energy_magnitude: T::ZERO,
            elements: [zero; F],
            largest_force: T::ZERO,
            compression: false,
            residual: T::ZERO,
            valid: false,
            stiffness_bound: T::ZERO,
            size: T::ZERO,
        }
    }
}

/// The loads at one load factor, scaled once per solve: every evaluation starts its
/// out-of-balance forces from them, and only the loaded nodes (one, where a muscle pulls)
/// add work to the energy.
pub(super) struct Loads<T, const P: usize> {
    pub(super) scaled: DofVector<T, P>,
    pub(super) loaded: [usize; P],
    pub(super) count: usize,
    pub(super) largest: T,
}

impl<T: Real, const P: usize> Loads<T, P> {
    /// `net`'s loads times `load_factor`, written into `self` (built in place: returned
    /// by value, its 200 bytes were copied once more).
    pub(super) fn scale<const N: usize, const E: usize>(
        &mut self,
        net: &Network<T, N, E>,
        load_factor: T,
    ) {
        self.scaled = DofVector::filled(T::ZERO);
        let (mut count, mut largest) = (0, T::ZERO);
        for (i, (full, load)) in net.loads().iter().zip(self.scaled.nodes_mut()).enumerate() {
            *load = [full[0] * load_factor, full[1] * load_factor];
            if load[0] != T::ZERO || load[1] != T::ZERO {
                if let Some(slot) = self.loaded.get_mut(count) {
                    *slot = i;
                    count += 1;
                }
                largest = largest.max(load[0].abs()).max(load[1].abs());
            }
        }
        self.count = count;
        self.largest = largest;
    }
}

/// Forces, energy and element states at `x`, into an existing buffer: the entries of the
/// network's nodes and elements are overwritten, the rest (beyond the counts) stay as
/// `empty()` left them.
pub(super) fn evaluate_into<
    T: Real,
    const N: usize,
    const E: usize,
    const P: usize,
    const F: usize,
>(
    net: &Network<T, N, E>,
    x: &DofVector<T, P>,
    loads: &Loads<T, P>,
    laws: Laws,
    ev: &mut Evaluation<T, P, F>,
) {
    match laws {
        Laws::Linear => evaluate_laws::<T, N, E, P, F, true>(net, x, loads, ev),
        Laws::Any => evaluate_laws::<T, N, E, P, F, false>(net, x, loads, ev),
    }
}

/// Which constitutive laws a network's elements use, found once per solve.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Laws {
    /// Every element linear (every thesis network): the evaluation's element loop then has
    /// no call in it (the Thelen laws are out of line), so its sums and pointers stay in
    /// registers across elements instead of being spilled around the call.
    Linear,
    Any,
}

impl Laws {
    pub(super) fn of<T: Real, const N: usize, const E: usize>(net: &Network<T, N, E>) -> Self {
        if net.all_linear() {
            Laws::Linear
        } else {
            Laws::Any
        }
    }
}

/// [`evaluate_into`] for networks whose laws are all linear (`LINEAR`) or any.
#[inline(always)]
pub(super) fn evaluate_laws<
    T: Real,
    const N: usize,
    const E: usize,
    const P: usize,
    const F: usize,
    const LINEAR: bool,
>(
    net: &Network<T, N, E>,
    x: &DofVector<T, P>,
    loads: &Loads<T, P>,
    ev: &mut Evaluation<T, P, F>,
) {
    // Sums in locals, stored once at the end (through `ev` they would be stored back at
    // every element).
    let (mut energy, mut energy_magnitude, mut largest_force) = (T::ZERO, T::ZERO, loads.largest);
    let (mut compression, mut stiffness_bound, mut size) = (false, T::ZERO, T::ZERO);
    let (mut valid, mut poison) = (true, T::ZERO);
    ev.out_of_balance = loads.scaled;
    for &i in loads.loaded.iter().take(loads.count) {
        let (load, p, p0) = (loads.scaled.node(i), x.node(i), net.position(i));
        let work = load[0] * (p[0] - p0[0]) + load[1] * (p[1] - p0[1]);
        energy -= work;
        energy_magnitude += work.abs();
    }
    let xs = x.nodes();
    for (e, es) in net.elements().iter().zip(ev.elements.iter_mut()) {
        // (Ends beyond the positions cannot occur: the tier holds every node.)
        let (Some(a), Some(b)) = (xs.get(e.from), xs.get(e.to)) else {
            continue;
        };
        let d = [b[0] - a[0], b[1] - a[1]];
        let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let st = if LINEAR {
            evaluate_linear(e, l)
        } else {
            evaluate(e, l)
        };
        es.state = st;
        es.length = l;
        valid &= st.valid;
        // NaN exactly when some tension is not finite (∞·0 and NaN·0 are NaN), in a
        // multiply-add instead of a compare and branch per element.
        poison += st.tension * T::ZERO;
        energy += st.energy;
        energy_magnitude += st.energy.abs();
        largest_force = largest_force.max(st.tension.abs());
        if !(l > T::ZERO) {
            // Coincident ends: no direction, so no force vector (a tendon there is slack).
            es.direction = [T::ZERO; 2];
            es.geometric = T::ZERO;
            continue;
        }
        compression |= st.tension < T::ZERO;
        // One division, not three (a 14-cycle `vdiv` each on the Cortex-M4F).
        let inv_l = T::ONE / l;
        let n = [d[0] * inv_l, d[1] * inv_l];
        let g = st.tension * inv_l;
        es.direction = n;
        es.geometric = g;
        stiffness_bound += st.material_stiffness.abs().max(g);
        // The element pulls `from` towards `to` and `to` towards `from` with T.
        let f = [st.tension * n[0], st.tension * n[1]];
        let oob = ev.out_of_balance.nodes_mut();
        if let Some(fa) = oob.get_mut(e.from) {
            *fa = [fa[0] + f[0], fa[1] + f[1]];
        }
        if let Some(fb) = oob.get_mut(e.to) {
            *fb = [fb[0] - f[0], fb[1] - f[1]];
        }
    }
    // The positions' scale and the residual in one pass over the nodes.
    let mut residual = T::ZERO;
    for ((node, r), p) in net.nodes().iter().zip(ev.out_of_balance.nodes()).zip(xs) {
        size = size.max(p[0].abs()).max(p[1].abs());
        if !node.fixed {
            residual = residual.max(r[0].abs()).max(r[1].abs());
        }
    }
    ev.energy = energy;
    ev.energy_magnitude = energy_magnitude;
    ev.largest_force = largest_force;
    ev.compression = compression;
    ev.residual = residual;
    ev.valid = valid && poison == T::ZERO;
    ev.stiffness_bound = stiffness_bound;
    ev.size = size;
}

/// The largest diagonal entry of the positive-semidefinite tangent at the free nodes:
/// per element `k_m·n_c² + (T⁺/l)(1 − n_c²)` summed at both ends (the scatter
/// [`evaluate_into`] leaves out; see `stiffness_bound`).
pub(super) fn stiffest_diagonal<
    T: Real,
    const N: usize,
    const E: usize,
    const P: usize,
    const F: usize,
>(
    net: &Network<T, N, E>,
    ev: &Evaluation<T, P, F>,
) -> T {
    let mut diagonal: DofVector<T, P> = DofVector::filled(T::ZERO);
    for (e, es) in net.elements().iter().zip(ev.elements.iter()) {
        let (km, g, n) = (
            es.state.material_stiffness,
            es.geometric.max(T::ZERO),
            es.direction,
        );
        let add = [
            km * (n[0] * n[0]) + g * (T::ONE - n[0] * n[0]),
            km * (n[1] * n[1]) + g * (T::ONE - n[1] * n[1]),
        ];
        if n == [T::ZERO; 2] {
            continue; // coincident ends: no direction, no stiffness (as in the tangent)
        }
        for node in [e.from, e.to] {
            let d = diagonal.node(node);
            diagonal.set_node(node, [d[0] + add[0], d[1] + add[1]]);
        }
    }
    let mut stiffest = T::ZERO;
    for (i, node) in net.nodes().iter().enumerate() {
        if !node.fixed {
            let d = diagonal.node(i);
            stiffest = stiffest.max(d[0].abs()).max(d[1].abs());
        }
    }
    stiffest
}
