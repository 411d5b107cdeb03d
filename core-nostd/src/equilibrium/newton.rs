//! The Newton loop: from a start, the convergence test, the step, its bound and the line
//! search, until the network balances or the solve gives up.

use super::convergence::{Progress, Verdict};
use super::evaluate::{evaluate_into, Evaluation, Laws, Loads};
use super::line_search::LineSearch;
use super::tangent::newton_step;
use super::{orientation_kept, Settings, Solution, Work, STALL_LIMIT};
use crate::dofs::{DofMatrix, DofVector};
use crate::network::Network;
use crate::real::Real;

/// `equilibrium::newton` with the tangent in `M ≥ free` node blocks, positions and evaluations of
/// `P ≥ nodes` nodes and `F ≥ elements` elements.
///
/// Each iteration: the convergence test ([`Progress::verdict`]), the Newton step
/// ([`newton_step`]), bounded ([`bound_step`]), and a backtracking line search on the
/// energy ([`LineSearch::run`]). Each evaluation and each factorisation spends a unit of
/// `work`; the solve stops, unconverged, when one is wanted and none is left.
pub(super) fn newton_sized<
    T: Real,
    const N: usize,
    const E: usize,
    const M: usize,
    const P: usize,
    const F: usize,
>(
    net: &Network<T, N, E>,
    start: &DofVector<T, N>,
    lambda: T,
    max_iterations: usize,
    settings: &Settings<T>,
    work: &mut Work,
    out: &mut Solution<T, N, E>,
) {
    // The start's evaluation is the solve's first unit of work: without it there is no
    // state to report.
    if !work.take() {
        out.converged = false;
        out.iterations = 0;
        return;
    }
    let (slot, free_nodes, free) = free_slots::<T, N, E, P>(net);
    let free_nodes = free_nodes.get(..free).unwrap_or(&[]);
    // Positions: the current ones and the line search's trial, exchanged by reference on
    // acceptance like the evaluations (the held nodes are the same in both and never move).
    let mut current_x: DofVector<T, P> = start_positions(net, start, free_nodes);
    let mut spare_x = current_x;
    let mut x = &mut current_x;
    let mut trial = &mut spare_x;

    let mut iterations = 0;
    let mut converged = false;
    // One matrix per solve (the only capacity-sized fill); each iteration touches only
    // its leading `free × free` blocks.
    let mut k: DofMatrix<T, M> = DofMatrix::filled(T::ZERO);
    // Two evaluation buffers: the current state and the line search's trial; an accepted
    // trial becomes current by exchanging the references, not the (E-sized) contents.
    let mut current: Evaluation<T, P, F> = Evaluation::empty();
    let mut spare: Evaluation<T, P, F> = Evaluation::empty();
    let mut ev = &mut current;
    let mut trial_ev = &mut spare;
    let mut loads: Loads<T, P> = Loads {
        scaled: DofVector::filled(T::ZERO),
        loaded: [0; P],
        count: 0,
        largest: T::ZERO,
    };
    loads.scale(net, lambda);
    let laws = Laws::of(net);
    evaluate_into(net, x, &loads, laws, ev);
    // Step bound: half the largest element length, slack or at the start (the start's
    // lengths are the first evaluation's).
    let mut reach = T::ZERO;
    for (e, es) in net.elements().iter().zip(ev.elements.iter()) {
        reach = reach.max(e.slack_length).max(es.length);
    }
    let max_step = reach * T::from_f64(0.5);
    let mut progress = Progress::new();
    loop {
        match progress.verdict(net, ev, settings) {
            Verdict::Balanced => {
                // A muscle without an internal equilibrium (shorter than its tendon slack
                // length) makes the state no valid equilibrium, however small the
                // residual; and a NaN force (which `max` would let through the residual)
                // never is one.
                converged = ev.valid;
                break;
            }
            Verdict::Overflowed => break,
            Verdict::Unbalanced => {}
        }
        // No progress in ten iterations, away from any kink: the line search is only
        // creeping, which will not converge; stopping here bounds the work of a hopeless
        // solve (each iteration may cost a full line search, and a muscle element an inner
        // fiber solve per evaluation) instead of spending all of `max_iterations` on it.
        if iterations >= max_iterations || progress.idle >= STALL_LIMIT {
            // Still creeping among its kinks when the iterations are spent: an unloaded
            // network is balanced all the same (checked once, when the solve gives up).
            converged = ev.valid && progress.unloaded(ev);
            break;
        }
        iterations += 1;
        let Some((r, mut step)) = newton_step(net, ev, &slot, free_nodes, &mut k, work) else {
            break;
        };
        let Some(slope) = bound_step(&r, &mut step, free, max_step) else {
            break;
        };
        let search = LineSearch {
            net,
            loads: &loads,
            laws,
            free_nodes,
            step: &step,
            slope,
        };
        let Some(alpha) = search.run(x, ev, trial, trial_ev, work) else {
            break;
        };
        progress.last_alpha = alpha;
        core::mem::swap(&mut x, &mut trial);
        core::mem::swap(&mut ev, &mut trial_ev);
    }
    write_solution(net, x, ev, converged, iterations, out);
}

/// Each node's slot among the free ones (`usize::MAX` if held), the free nodes in slot
/// order (so that loops over free nodes skip no held ones), and how many are free.
#[inline]
pub(super) fn free_slots<T: Real, const N: usize, const E: usize, const P: usize>(
    net: &Network<T, N, E>,
) -> ([usize; P], [usize; P], usize) {
    let mut slot = [usize::MAX; P];
    let mut free_nodes = [0usize; P];
    let mut free = 0;
    for (i, (s, node)) in slot.iter_mut().zip(net.nodes()).enumerate() {
        if !node.fixed {
            *s = free;
            if let Some(f) = free_nodes.get_mut(free) {
                *f = i;
            }
            free += 1;
        }
    }
    (slot, free_nodes, free)
}

/// The positions a solve starts from: held nodes where `net` holds them, free ones from
/// `start`, unless that inverts a strut triangle (a warm start or a prediction from
/// another branch): then the drawn configuration, which keeps every one, since an
/// equilibrium reached from the inverted start would be refused anyway (`solve_into`,
/// `network::Triangle`).
#[inline]
pub(super) fn start_positions<T: Real, const N: usize, const E: usize, const P: usize>(
    net: &Network<T, N, E>,
    start: &DofVector<T, N>,
    free_nodes: &[usize],
) -> DofVector<T, P> {
    let mut x: DofVector<T, P> = DofVector::filled(T::ZERO);
    for (i, node) in net.nodes().iter().enumerate() {
        x.set_node(
            i,
            if node.fixed {
                net.position(i)
            } else {
                start.node(i)
            },
        );
    }
    if !orientation_kept(net, &x) {
        for &i in free_nodes {
            x.set_node(i, net.position(i));
        }
    }
    x
}

/// Bounds the largest nodal move of `step` to `max_step` and returns the slope
/// `∇Π·Δ = −r·Δ` of the energy along the bounded step (negative: a descent direction);
/// `None` for an overflowed or NaN step.
#[inline]
pub(super) fn bound_step<T: Real, const M: usize>(
    r: &DofVector<T, M>,
    step: &mut DofVector<T, M>,
    free: usize,
    max_step: T,
) -> Option<T> {
    // Compared squared: one square root, not one per node, and only when the step is cut.
    let mut largest_sq = T::ZERO;
    let mut slope = T::ZERO;
    for j in 0..free {
        let s = step.node(j);
        let rj = r.node(j);
        slope -= rj[0] * s[0] + rj[1] * s[1];
        let d = s[0] * s[0] + s[1] * s[1];
        if !d.is_finite() {
            // Overflow or NaN (`max` would drop a NaN).
            return None;
        }
        largest_sq = largest_sq.max(d);
    }
    if largest_sq > max_step * max_step {
        let f = max_step / largest_sq.sqrt();
        for i in 0..2 * free {
            step.set(i, step.get(i) * f);
        }
        slope *= f;
    }
    Some(slope)
}

/// The solver's result in `out`: status, positions, energy, reactions and element states of
/// the last accepted state.
#[inline]
pub(super) fn write_solution<
    T: Real,
    const N: usize,
    const E: usize,
    const P: usize,
    const F: usize,
>(
    net: &Network<T, N, E>,
    x: &DofVector<T, P>,
    ev: &Evaluation<T, P, F>,
    converged: bool,
    iterations: usize,
    out: &mut Solution<T, N, E>,
) {
    let nodes = net.nodes();
    out.converged = converged;
    out.iterations = iterations;
    out.residual = ev.residual;
    for i in 0..N {
        out.positions.set_node(
            i,
            if i < nodes.len() {
                x.node(i)
            } else {
                [T::ZERO; 2]
            },
        );
    }
    out.energy = ev.energy;

    for (i, node) in nodes.iter().enumerate() {
        let r = ev.out_of_balance.node(i);
        let reaction = if node.fixed {
            [-r[0], -r[1]]
        } else {
            [T::ZERO; 2]
        };
        out.reaction.set_node(i, reaction);
    }
    for ((((f, s), l), len), es) in out
        .force
        .iter_mut()
        .zip(out.slack.iter_mut())
        .zip(out.fiber_length.iter_mut())
        .zip(out.length.iter_mut())
        .zip(ev.elements.iter())
        .take(net.elements().len())
    {
        *f = es.state.tension;
        *s = es.state.slack;
        *l = es.state.fiber_length;
        *len = es.length;
    }
}

#[cfg(test)]
mod tests {
    use super::bound_step;
    use crate::dofs::DofVector;

    fn vector(nodes: &[[f64; 2]]) -> DofVector<f64, 2> {
        let mut v = DofVector::filled(0.0);
        for (i, p) in nodes.iter().enumerate() {
            v.set_node(i, *p);
        }
        v
    }

    #[test]
    fn a_step_within_the_bound_is_kept_and_its_slope_is_minus_r_dot_step() {
        let r = vector(&[[10.0, 0.0], [0.0, -4.0]]);
        let mut step = vector(&[[1.0, 2.0], [0.5, 1.0]]);
        // −(10·1 + 0·2) − (0·0.5 − 4·1) = −6.
        assert_eq!(bound_step(&r, &mut step, 2, 10.0), Some(-6.0));
        assert_eq!(step, vector(&[[1.0, 2.0], [0.5, 1.0]]));
        // Only the free nodes count.
        let mut step = vector(&[[1.0, 2.0], [0.5, 1.0]]);
        assert_eq!(bound_step(&r, &mut step, 1, 10.0), Some(-10.0));
    }

    #[test]
    fn a_longer_step_is_cut_to_the_bound_and_its_slope_with_it() {
        // The largest nodal move, (30, 40) = 50 long, is cut to 10: all of it by 1/5.
        let r = vector(&[[1.0, 1.0], [2.0, 0.0]]);
        let mut step = vector(&[[30.0, 40.0], [5.0, 0.0]]);
        let slope = bound_step(&r, &mut step, 2, 10.0).unwrap();
        assert_eq!(step, vector(&[[6.0, 8.0], [1.0, 0.0]]));
        assert!((slope - (-(70.0 + 10.0) / 5.0)).abs() < 1e-12, "{slope}");
    }

    #[test]
    fn an_overflowed_or_nan_step_is_refused() {
        let r = vector(&[[1.0, 1.0], [0.0, 0.0]]);
        for bad in [f64::NAN, f64::INFINITY, 1e200] {
            let mut step = vector(&[[1.0, bad], [0.0, 0.0]]);
            assert_eq!(bound_step(&r, &mut step, 2, 10.0), None, "{bad}");
        }
    }
}
