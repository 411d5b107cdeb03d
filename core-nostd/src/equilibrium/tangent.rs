//! The tangent stiffness `Kₑ = k_m·n nᵀ + (T/l)(I − n nᵀ)` per element (material plus
//! geometric), assembled over the free nodes, and the Newton step it gives.

use super::evaluate::Evaluation;
use super::Work;
use crate::dofs::{DofMatrix, DofVector};
use crate::linalg::{ldlt_blocks, ldlt_blocks_solve};
use crate::network::Network;
use crate::real::Real;

/// Which part of the tangent [`assemble_tangent`] builds.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum TangentPart {
    /// The consistent tangent (quadratic convergence), indefinite if a strut is
    /// compressed enough.
    Consistent,
    /// Without the negative geometric stiffness of struts in compression: positive
    /// semidefinite, so the step is a descent direction.
    PositiveSemidefinite,
}

/// Assembles the tangent of the evaluated state `ev` into the leading
/// `free × free` node blocks of `k`; the rest of `k` is not touched, so the cost
/// follows the network, not the capacity. Per element `Kₑ = k_m·n nᵀ + (T/l)(I − n nᵀ)`.
pub(super) fn assemble_tangent<
    T: Real,
    const N: usize,
    const E: usize,
    const P: usize,
    const F: usize,
    const M: usize,
>(
    net: &Network<T, N, E>,
    ev: &Evaluation<T, P, F>,
    slot: &[usize; P],
    free: usize,
    part: TangentPart,
    k: &mut DofMatrix<T, M>,
) {
    // The lower block triangle only: the factorisation reads nothing else.
    k.clear_lower_leading(free);
    for (e, es) in net.elements().iter().zip(ev.elements.iter()) {
        let (st, g, n) = (&es.state, es.geometric, es.direction);
        if n == [T::ZERO; 2] {
            continue; // coincident ends
        }
        let (sa, sb) = (
            slot.get(e.from).copied().unwrap_or(usize::MAX),
            slot.get(e.to).copied().unwrap_or(usize::MAX),
        );
        if sa == usize::MAX && sb == usize::MAX {
            continue;
        }
        let mut g = g;
        if part == TangentPart::PositiveSemidefinite && g < T::ZERO {
            g = T::ZERO;
        }
        let km = st.material_stiffness;
        // The element's symmetric 2×2 block [[b00, b01], [b01, b11]].
        let b00 = km * (n[0] * n[0]) + g * (T::ONE - n[0] * n[0]);
        let b01 = (km - g) * (n[0] * n[1]);
        let b11 = km * (n[1] * n[1]) + g * (T::ONE - n[1] * n[1]);
        for p in [sa, sb] {
            if let Some(d) = k.block_mut(p, p) {
                d[0][0] += b00;
                d[1][0] += b01;
                d[1][1] += b11;
            }
        }
        if sa != usize::MAX && sb != usize::MAX {
            // −block at (larger slot, smaller slot): symmetric, so no transpose.
            let (p, q) = if sa > sb { (sa, sb) } else { (sb, sa) };
            if let Some(o) = k.block_mut(p, q) {
                o[0][0] -= b00;
                o[0][1] -= b01;
                o[1][0] -= b01;
                o[1][1] -= b11;
            }
        }
    }
}

/// The Newton step `(K + μI) Δ = r` on the free DOFs of the evaluated state `ev`, with its
/// right-hand side `r`; `None` if no shift makes the tangent factorisable.
///
/// The consistent tangent first (quadratic convergence). If compression makes it
/// indefinite, drop the negative geometric part: the rest is positive semidefinite, so the
/// step stays a descent direction at the price of a linear rate while struts are
/// compressed; only then grow the shift (Levenberg–Marquardt). A failed factorisation
/// overwrote `k`, so each retry reassembles it (only on these paths). Each assembly and
/// factorisation spends a unit of `work`; `None` when one is wanted and none is left.
#[inline]
#[allow(clippy::type_complexity)]
pub(super) fn newton_step<
    T: Real,
    const N: usize,
    const E: usize,
    const M: usize,
    const P: usize,
    const F: usize,
>(
    net: &Network<T, N, E>,
    ev: &Evaluation<T, P, F>,
    slot: &[usize; P],
    free_nodes: &[usize],
    k: &mut DofMatrix<T, M>,
    work: &mut Work,
) -> Option<(DofVector<T, M>, DofVector<T, M>)> {
    let free = free_nodes.len();
    let n = 2 * free;
    let mut r: DofVector<T, M> = DofVector::filled(T::ZERO);
    for (r, &i) in r.nodes_mut().iter_mut().zip(free_nodes) {
        *r = ev.out_of_balance.node(i);
    }
    let first = if ev.compression {
        TangentPart::Consistent
    } else {
        TangentPart::PositiveSemidefinite
    };
    if !work.take() {
        return None;
    }
    assemble_tangent(net, ev, slot, free, first, k);
    // The shift and the pivot floor scale with the largest diagonal entry, read off the
    // assembled tangent.
    let mut maxdiag = T::ZERO;
    for j in 0..free {
        if let Some(d) = k.block(j, j) {
            maxdiag = maxdiag.max(d[0][0].abs()).max(d[1][1].abs());
        }
    }
    if maxdiag == T::ZERO {
        // Nothing is taut: a pure stiffness-free start. Move along the load.
        maxdiag = T::ONE;
    }
    let floor = T::from_usize(n) * T::EPSILON * maxdiag;
    // At least twice the pivot floor: a smaller shift cannot make a singular tangent's
    // pivots pass the floor, so it would only spend a factorisation. That decides in f32
    // (floor ~1e-6·maxdiag at 4 free nodes); in f64 the floor is far below 1e-10·maxdiag.
    let mu0 = (maxdiag * T::from_f64(1e-10)).max(floor + floor);
    let mut ok = ldlt_blocks(k, free, mu0, floor);
    // Then the positive-semidefinite part with μ₀, 100μ₀, … (twelve shifts in all).
    let (mut mu, retries) = if first == TangentPart::Consistent {
        (mu0, 12)
    } else {
        (mu0 * T::from_f64(100.0), 11)
    };
    for _ in 0..retries {
        if ok || !work.take() {
            break;
        }
        assemble_tangent(net, ev, slot, free, TangentPart::PositiveSemidefinite, k);
        ok = ldlt_blocks(k, free, mu, floor);
        mu *= T::from_f64(100.0);
    }
    if !ok {
        return None;
    }
    let mut step = r;
    ldlt_blocks_solve(k, &mut step, free);
    Some((r, step))
}

#[cfg(test)]
mod tests {
    //! The assembled tangent against the derivative of the out-of-balance force, taken by
    //! central differences of the evaluation (an independent route to `−∂r/∂x`).
    use super::super::evaluate::{evaluate_into, Laws, Loads};
    use super::*;
    use crate::network::ElementKind;

    type Net = Network<f64, 4, 3>;

    /// A held at (0, 0), D held at (6, −3); free B at (3, 4) and C at (6, 1). Tendon A–B
    /// taut (l 5, L₀ 4), strut C–B compressed (l √18, L₀ 5), tendon C–D taut (l 4, L₀ 3).
    /// The strut is drawn from C to B, so one element runs from a later free slot to an
    /// earlier one (its coupling block still lands in the lower triangle).
    fn case() -> (Net, DofVector<f64, 4>, [usize; 4]) {
        let mut net = Net::new();
        for (x, y, fixed) in [
            (0.0, 0.0, true),
            (3.0, 4.0, false),
            (6.0, 1.0, false),
            (6.0, -3.0, true),
        ] {
            net.add_node(x, y, fixed).unwrap();
        }
        for (a, b, k, kind, l0) in [
            (0, 1, 10.0, ElementKind::Tendon, 4.0),
            (2, 1, 20.0, ElementKind::Strut, 5.0),
            (2, 3, 7.0, ElementKind::Tendon, 3.0),
        ] {
            net.add_element_with_slack_length(a, b, k, kind, Some(l0))
                .unwrap();
        }
        let mut x = DofVector::filled(0.0);
        for i in 0..4 {
            x.set_node(i, net.position(i));
        }
        (net, x, [usize::MAX, 0, 1, usize::MAX])
    }

    fn evaluated(net: &Net, x: &DofVector<f64, 4>) -> Evaluation<f64, 4, 3> {
        let loads = Loads::of(net, 1.0);
        let mut ev = Evaluation::empty();
        evaluate_into(net, x, &loads, Laws::Linear, &mut ev);
        ev
    }

    fn assembled(part: TangentPart) -> DofMatrix<f64, 2> {
        let (net, x, slot) = case();
        let mut k = DofMatrix::filled(f64::NAN);
        assemble_tangent(&net, &evaluated(&net, &x), &slot, 2, part, &mut k);
        k
    }

    #[test]
    fn the_consistent_tangent_is_the_derivative_of_the_out_of_balance_force() {
        let (net, x, _) = case();
        let k = assembled(TangentPart::Consistent);
        let (free, h) = ([1usize, 2], 1e-6);
        for j in 0..4 {
            let (node, c) = (free[j / 2], j % 2);
            let moved = |d: f64| {
                let mut y = x;
                let mut p = y.node(node);
                p[c] += d;
                y.set_node(node, p);
                evaluated(&net, &y).out_of_balance
            };
            let (plus, minus) = (moved(h), moved(-h));
            // The lower triangle is what is assembled (the factorisation reads only it).
            for i in j..4 {
                let (ni, ci) = (free[i / 2], i % 2);
                let fd = -(plus.node(ni)[ci] - minus.node(ni)[ci]) / (2.0 * h);
                let got = k.get(i, j);
                assert!(
                    (got - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "K[{i}][{j}] = {got}, by differences {fd}"
                );
            }
        }
    }

    #[test]
    fn the_semidefinite_part_drops_only_the_compressed_struts_geometric_stiffness() {
        let (net, x, _) = case();
        let ev = evaluated(&net, &x);
        let strut = ev.elements[1];
        assert!(strut.geometric < 0.0);
        // −(T/l)·(I − n nᵀ) comes off the diagonal blocks and goes onto the coupling.
        let (g, n) = (strut.geometric, strut.direction);
        let lateral = [
            [1.0 - n[0] * n[0], -n[0] * n[1]],
            [-n[0] * n[1], 1.0 - n[1] * n[1]],
        ];
        let (full, part) = (
            assembled(TangentPart::Consistent),
            assembled(TangentPart::PositiveSemidefinite),
        );
        for i in 0..4 {
            for j in 0..=i {
                let sign = if i / 2 == j / 2 { 1.0 } else { -1.0 };
                let want = full.get(i, j) - sign * g * lateral[i % 2][j % 2];
                assert!((part.get(i, j) - want).abs() < 1e-12, "[{i}][{j}]");
            }
        }
    }

    /// A straight stress-free chain, held at its first node, loaded across at its last:
    /// every free node's lateral mode is a zero pivot, so the step across at the loaded
    /// node is the load over the shift taken. `free` nodes after the held one, tendons of
    /// stiffness 300; `soften` makes the first tendon's material stiffness that (negative:
    /// a muscle on the descending limb of its force–length curve, which makes even the
    /// semidefinite part indefinite); `strut` makes the last element a compressed strut.
    fn chain_step<T: Real, const N: usize, const E: usize>(
        free: usize,
        soften: Option<f64>,
        strut: bool,
    ) -> Result<T, crate::Error> {
        let mut net: Network<T, N, E> = Network::new();
        net.add_node(T::ZERO, T::ZERO, true)?;
        let k = T::from_f64(300.0);
        let mut x = DofVector::filled(T::ZERO);
        for i in 1..=free {
            let at = T::from_usize(i);
            net.add_node(at, T::ZERO, false)?;
            x.set_node(i, [at, T::ZERO]);
            let (kind, slack) = if strut && i == free {
                (ElementKind::Strut, T::from_f64(1.01))
            } else {
                (ElementKind::Tendon, T::ONE)
            };
            net.add_element_with_slack_length(i - 1, i, k, kind, Some(slack))?;
        }
        net.set_load(free, T::ZERO, T::ONE)?;
        let mut ev: Evaluation<T, N, E> = Evaluation::empty();
        evaluate_into(&net, &x, &Loads::of(&net, T::ONE), Laws::Linear, &mut ev);
        if let Some(km) = soften {
            ev.elements[0].state.material_stiffness = T::from_f64(km);
        }
        let mut slot = [usize::MAX; N];
        let mut nodes = [0usize; N];
        for i in 1..=free {
            slot[i] = i - 1;
            nodes[i - 1] = i;
        }
        let mut m: DofMatrix<T, N> = DofMatrix::filled(T::ZERO);
        let (_, step) = newton_step(
            &net,
            &ev,
            &slot,
            &nodes[..free],
            &mut m,
            &mut Work::new(u32::MAX),
        )
        .ok_or(crate::Error::Damaged { field: "no step" })?;
        Ok(step.get(2 * (free - 1) + 1))
    }

    /// The shift a zero pivot takes: 1e-10 of the largest diagonal entry in f64, and in
    /// f32 twice the pivot floor `n·ε·max diag` (n DOFs), the first shift that can pass it
    /// (1e-10 and 1e-8 of the diagonal cannot). One free node's diagonal is `k`; with two,
    /// the middle node's is `2k`.
    #[test]
    fn a_zero_pivot_takes_the_smallest_shift_that_passes_the_floor() -> Result<(), crate::Error> {
        let close = |got: f64, want: f64, tol: f64, what: &str| {
            assert!((got - want).abs() <= tol * want, "{what}: {got} vs {want}")
        };
        let eps = f64::from(f32::EPSILON);
        close(
            chain_step::<f64, 2, 1>(1, None, false)?,
            1e10 / 300.0,
            1e-9,
            "f64, one node",
        );
        close(
            chain_step::<f64, 3, 2>(2, None, false)?,
            1e10 / 600.0,
            1e-9,
            "f64, two nodes",
        );
        let one = f64::from(chain_step::<f32, 2, 1>(1, None, false)?);
        close(one, 1.0 / (2.0 * 2.0 * eps * 300.0), 1e-5, "f32, one node");
        let two = f64::from(chain_step::<f32, 3, 2>(2, None, false)?);
        close(two, 1.0 / (2.0 * 4.0 * eps * 600.0), 1e-5, "f32, two nodes");
        Ok(())
    }

    /// Where even the semidefinite part is indefinite (the first tendon softened to −5:
    /// its x-block `[[295, −300], [−300, 300]]` has a negative determinant), the shift grows
    /// ×100 from 100·μ₀ (μ₀ = 1e-10·300) until the factorisation passes: 3e-6, 3e-4, 3e-2
    /// fail, 3 passes (it needs μ > 2.51). Where only the consistent tangent is indefinite
    /// (a compressed strut's negative lateral stiffness), the semidefinite part is
    /// factorised at μ₀ itself (μ₀ = 1e-10·600, the middle node's diagonal). Either way
    /// the step across at the last node is the load over the shift, the lateral modes
    /// having no other stiffness.
    #[test]
    fn an_indefinite_tangent_takes_the_shift_schedule() -> Result<(), crate::Error> {
        let softened = chain_step::<f64, 3, 2>(2, Some(-5.0), false)?;
        assert!((softened - 1.0 / 3.0).abs() <= 1e-12, "{softened}");
        let strut = chain_step::<f64, 3, 2>(2, None, true)?;
        let want = 1.0 / (1e-10 * 600.0);
        assert!((strut - want).abs() <= 1e-9 * want, "{strut} vs {want}");
        Ok(())
    }
}
