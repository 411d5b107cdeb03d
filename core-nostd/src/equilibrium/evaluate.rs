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
    /// `net`'s loads times `load_factor`, in a new buffer: for the tests (the solver builds
    /// its own in place, [`Loads::scale`]).
    #[cfg(test)]
    pub(super) fn of<const N: usize, const E: usize>(
        net: &Network<T, N, E>,
        load_factor: T,
    ) -> Self {
        let mut loads = Loads {
            scaled: DofVector::filled(T::ZERO),
            loaded: [0; P],
            count: 0,
            largest: T::ZERO,
        };
        loads.scale(net, load_factor);
        loads
    }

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

#[cfg(test)]
mod tests {
    //! One evaluation worked by hand: a taut tendon and a compressed strut meeting at a
    //! loaded node moved off its drawn position.
    use super::*;
    use crate::network::ElementKind;

    /// A held at (0, 0), B drawn at (3, 3.5) and evaluated at (3, 4), C held at (3, 0);
    /// tendon A–B (k 10, L₀ 4: l 5, T = 10), strut B–C (k 2, L₀ 5: l 4, T = −2), and a stiff
    /// tendon A–C between the held nodes at its slack length (k 100, T = 0); loads (1, 2) on
    /// B and (3, 0) on A.
    fn case() -> (Network<f64, 3, 3>, DofVector<f64, 3>) {
        let mut net = Network::new();
        net.add_node(0.0, 0.0, true).unwrap();
        net.add_node(3.0, 3.5, false).unwrap();
        net.add_node(3.0, 0.0, true).unwrap();
        net.add_element_with_slack_length(0, 1, 10.0, ElementKind::Tendon, Some(4.0))
            .unwrap();
        net.add_element_with_slack_length(1, 2, 2.0, ElementKind::Strut, Some(5.0))
            .unwrap();
        net.add_element(0, 2, 100.0, ElementKind::Tendon).unwrap();
        net.set_load(1, 1.0, 2.0).unwrap();
        net.set_load(0, 3.0, 0.0).unwrap();
        let mut x = DofVector::filled(0.0);
        x.set_node(1, [3.0, 4.0]);
        x.set_node(2, [3.0, 0.0]);
        (net, x)
    }

    fn loads(net: &Network<f64, 3, 3>, factor: f64) -> Loads<f64, 3> {
        Loads::of(net, factor)
    }

    #[test]
    fn loads_are_scaled_and_every_loaded_node_listed() {
        let (net, _) = case();
        let l = loads(&net, 0.5);
        // A's load has no y component: listed all the same.
        assert_eq!((l.count, &l.loaded[..2]), (2, &[0, 1][..]));
        assert_eq!(
            (l.scaled.node(0), l.scaled.node(1)),
            ([1.5, 0.0], [0.5, 1.0])
        );
        assert_eq!(l.largest, 1.5);
    }

    /// Equal to the hand values but for a few roundings (1/l is taken once, then
    /// multiplied).
    fn near(got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g - w).abs() <= 1e-14 * (1.0 + w.abs()),
                "{got:?} vs {want:?}"
            );
        }
    }

    #[test]
    fn an_evaluation_is_the_hand_worked_one() {
        let (net, x) = case();
        for laws in [Laws::Any, Laws::Linear] {
            let mut ev: Evaluation<f64, 3, 3> = Evaluation::empty();
            evaluate_into(&net, &x, &loads(&net, 1.0), laws, &mut ev);
            let (t, s) = (ev.elements[0], ev.elements[1]);
            let (tn, sn) = (t.direction, s.direction);
            near(
                &[t.length, t.state.tension, tn[0], tn[1], t.geometric],
                &[5.0, 10.0, 0.6, 0.8, 2.0],
            );
            near(
                &[s.length, s.state.tension, sn[0], sn[1], s.geometric],
                &[4.0, -2.0, 0.0, -1.0, -0.5],
            );
            // B: its load (1, 2), the tendon's pull towards A −10·(0.6, 0.8), the strut's push
            // away from C (0, 2). A: its load (3, 0) and the tendon's pull towards B. C: the
            // strut's push (0, −2).
            let oob = |i: usize| ev.out_of_balance.node(i);
            near(
                &[
                    oob(1)[0],
                    oob(1)[1],
                    oob(0)[0],
                    oob(0)[1],
                    oob(2)[0],
                    oob(2)[1],
                ],
                &[-5.0, -4.0, 9.0, 8.0, 0.0, -2.0],
            );
            // The residual: free nodes only (B). Strain energies 5 and 1, minus the work
            // (1, 2)·(0, 0.5) = 1 of B's load (A's does none: A is where it was drawn).
            near(
                &[ev.residual, ev.energy, ev.energy_magnitude],
                &[5.0, 5.0, 7.0],
            );
            assert!(ev.compression && ev.valid);
            // Largest force: the tendon's; max(|k_m|, T/l) per element: 10, 2 and 100 (at
            // its slack length a tendon has its taut stiffness); the largest coordinate:
            // B's y.
            near(
                &[ev.largest_force, ev.stiffness_bound, ev.size],
                &[10.0, 112.0, 4.0],
            );
            // The largest diagonal entry at a free node, B's y: the tendon's
            // 10·0.8² + 2·(1 − 0.8²) and the strut's 2·1² (its compression adds nothing);
            // the held nodes' 100 does not count.
            near(&[stiffest_diagonal(&net, &ev)], &[7.12 + 2.0]);
        }
    }

    #[test]
    fn a_tension_that_overflows_makes_the_state_invalid() {
        let mut net: Network<f64, 2, 1> = Network::new();
        net.add_node(0.0, 0.0, true).unwrap();
        net.add_node(0.0, -20.0, false).unwrap();
        net.add_element_with_slack_length(0, 1, 1e308, ElementKind::Tendon, Some(10.0))
            .unwrap();
        let mut x = DofVector::filled(0.0);
        x.set_node(1, [0.0, -20.0]);
        let l = Loads::of(&net, 1.0);
        let mut ev: Evaluation<f64, 2, 1> = Evaluation::empty();
        evaluate_into(&net, &x, &l, Laws::Linear, &mut ev);
        assert!(ev.elements[0].state.tension.is_infinite() && !ev.valid);
    }

    #[test]
    fn coincident_ends_have_no_direction_and_pull_nothing() {
        let (net, mut x) = case();
        x.set_node(1, [0.0, 0.0]);
        let mut ev: Evaluation<f64, 3, 3> = Evaluation::empty();
        evaluate_into(&net, &x, &loads(&net, 1.0), Laws::Linear, &mut ev);
        let t = ev.elements[0];
        assert_eq!((t.length, t.direction, t.geometric), (0.0, [0.0; 2], 0.0));
        assert!(t.state.slack && ev.valid);
        // A and B feel their loads and the strut only.
        assert_eq!(ev.out_of_balance.node(0)[0], 3.0);
    }

    #[test]
    fn tension_only_states_are_not_compression_and_the_diagonal_is_per_component() {
        // B at (4, 3) on a tendon from A (k 10, L₀ 1: T = 40, T/l = 8), and a slack tendon
        // to C (l 3 < L₀ 3.5: T = 0, no stiffness): no compression. B's diagonal: x 10·0.8² + 8·0.6² = 9.28 (the
        // largest), y 10·0.6² + 8·0.8² = 8.72.
        let mut net: Network<f64, 3, 2> = Network::new();
        net.add_node(0.0, 0.0, true).unwrap();
        net.add_node(4.0, 3.0, false).unwrap();
        net.add_node(4.0, 0.0, true).unwrap();
        net.add_element_with_slack_length(0, 1, 10.0, ElementKind::Tendon, Some(1.0))
            .unwrap();
        net.add_element_with_slack_length(1, 2, 10.0, ElementKind::Tendon, Some(3.5))
            .unwrap();
        let mut x = DofVector::filled(0.0);
        for i in 0..3 {
            x.set_node(i, net.position(i));
        }
        let l = Loads::of(&net, 1.0);
        let mut ev: Evaluation<f64, 3, 2> = Evaluation::empty();
        evaluate_into(&net, &x, &l, Laws::Linear, &mut ev);
        assert!(!ev.compression);
        near(&[stiffest_diagonal(&net, &ev)], &[9.28]);
    }
}
