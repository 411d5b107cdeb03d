//! The nonlinear mode: static equilibrium of a tendon network at finite displacement.
//!
//! Unknowns: the positions `x` of the free nodes. Equilibrium is the minimum of the
//! total potential energy `Π(x) = Σₑ Uₑ(lₑ(x)) − Σₙ fₙ·(xₙ − xₙ⁰)` (tendons
//! tension-only with slack lengths fixed by anatomy, struts in tension and compression,
//! see [`crate::axial`]). Its gradient is minus the out-of-balance force
//! `r = f_ext + f_int`, its Hessian the tangent stiffness, per element
//! `Kₑ = k_m·n nᵀ + (T/l)·(I − n nᵀ)` — material plus geometric stiffness (e.g.
//! Crisfield, *Non-linear FE Analysis of Solids and Structures*, vol. 1, §3.3).
//!
//! Newton's method on `Π`:
//! - the step solves `(K + μI)·Δ = r` by an LDLᵀ (Cholesky) factorisation.
//!   `μ = 1e-10·max diag K` (at least twice the pivot floor `n·ε·max diag K`, under
//!   which a pivot counts as zero; that binds only in f32) so that zero-stiffness modes
//!   (an all-slack branch, the lateral mode of a straight stress-free cable, a floating
//!   node) give a finite step instead of a singular factorisation; the residual has no component along a truly
//!   free mode, so such a node does not move. A strut in compression adds negative
//!   geometric stiffness; if it makes `K` indefinite, that part is dropped (the rest is
//!   positive semidefinite, so `Δ` stays a descent direction), and only if that fails
//!   too does `μ` grow ×100 — a Levenberg–Marquardt shift;
//! - no node moves more than half the network's largest element length in one step
//!   (a slack tendon under load would otherwise ask for an unbounded step);
//! - a backtracking line search accepts the first `α ∈ {1, ½, ¼, …}` with
//!   `Π(x + αΔ) ≤ Π(x) + 10⁻⁴·α·∇Π·Δ` (Armijo), or, once `Π` changes by less than
//!   its rounding (64ε times the sum of its terms' magnitudes — near an equilibrium the
//!   load's work and the elements' energies nearly cancel), with a smaller residual;
//! - the tangent is assembled, factorised (block LDLᵀ by node, [`crate::linalg`])
//!   and solved over the free nodes only, so a step costs what the network needs, not
//!   what the capacity `N` allows;
//! - it stops when `max |rᵢ| ≤ tol·F`, `F` the largest load or element force (plus the
//!   residual's rounding floor where stiff elements put it above that, but never more
//!   than 1e-6·F in f64, 1e-3·F in f32: converged always means balanced relative to the
//!   forces acting; or, the residual within 256ε of the strongest muscle's F_max; or,
//!   Newton stalled or spent its iterations where every force and the residual lie within
//!   1e-6 (f64), 1e-3 (f32) of that F_max: an unloaded network), or
//!   after `max_iterations`, or after ten iterations with neither a residual 2⁻¹⁰ smaller
//!   nor a lower energy from a step cut less than 2¹⁰-fold (a creeping line search that
//!   will not converge); the result says which, with the residual.
//!
//! Convex energy + descent steps + line search converge from any start, including
//! starts with slack tendons or a toe moved closer. Fixed-size, no allocation,
//! deterministic (no randomness, a fixed operation order).

mod convergence;
mod evaluate;
mod line_search;
mod newton;
mod tangent;
mod work;

pub use work::Work;

use crate::dofs::DofVector;
use crate::error::finite;
use crate::error::Error;
use crate::network::Network;
use crate::real::Real;
use newton::newton_sized;

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings<T> {
    /// Newton iterations at most (each with its line search).
    pub max_iterations: usize,
    /// Converged when the largest residual component is at most
    /// `relative_tolerance · F` (`F`: the largest load or element force).
    pub relative_tolerance: T,
    /// Units of work at most in one call, all its solves together ([`Work`]: network
    /// evaluations, tangent factorisations and a simulator's fiber sub-steps), 1 to
    /// `u32::MAX` (the default: no limit beyond the loops' own). A call that spends it stops without an equilibrium.
    pub max_work: u32,
}

impl<T: Real> Settings<T> {
    /// The most Newton iterations a solve may be given.
    pub const MAX_ITERATIONS: usize = 10_000;

    /// Refuses an iteration bound outside 1…[`Settings::MAX_ITERATIONS`] and a relative
    /// tolerance that is not finite or not in (0, 1).
    pub fn validate(&self) -> Result<(), Error> {
        if !(1..=Self::MAX_ITERATIONS).contains(&self.max_iterations) {
            return Err(Error::OutOfRange {
                field: "solver.max_iterations",
                value: self.max_iterations as f64,
                min: 1.0,
                max: Self::MAX_ITERATIONS as f64,
            });
        }
        if self.max_work == 0 {
            return Err(Error::OutOfRange {
                field: "solver.max_work",
                value: 0.0,
                min: 1.0,
                max: f64::from(u32::MAX),
            });
        }
        let t = finite("solver.relative_tolerance", self.relative_tolerance)?;
        if !(t > T::ZERO) || !(t < T::ONE) {
            return Err(Error::OutOfRange {
                field: "solver.relative_tolerance",
                value: t.to_f64(),
                min: f64::MIN_POSITIVE,
                max: 1.0,
            });
        }
        Ok(())
    }
}

impl<T: Real> Default for Settings<T> {
    fn default() -> Self {
        // 1e-11 in f64, 1e-5 in f32: about 10⁵ ε (f64) and 10² ε (f32) above the
        // rounding floor of the residual for stiffness ratios up to 10⁴, and tight
        // enough that positions and forces are good to ~1e-9 (f64). Newton converges
        // quadratically, so the last digits cost at most one more iteration.
        let tol = if T::EPSILON.to_f64() < 1e-10 {
            1e-11
        } else {
            1e-5
        };
        Settings {
            max_iterations: 100,
            relative_tolerance: T::from_f64(tol),
            max_work: u32::MAX,
        }
    }
}

/// An equilibrium (or the best state reached).
#[derive(Clone, Copy, Debug)]
pub struct Solution<T, const N: usize, const E: usize> {
    /// The force balance holds to the tolerance (the residual below it).
    pub converged: bool,
    /// Newton iterations used.
    pub iterations: usize,
    /// Units of work the solve spent ([`Work`]).
    pub work: u32,
    /// Largest out-of-balance force component at the free nodes.
    pub residual: T,
    /// Node positions (held nodes where they are held).
    pub positions: DofVector<T, N>,
    /// Axial force of each element, tension positive.
    pub force: [T; E],
    /// Length of each element.
    pub length: [T; E],
    /// Each tendon at or below its slack length (force 0).
    pub slack: [bool; E],
    /// Fiber length of muscle elements (0 for others).
    pub fiber_length: [T; E],
    /// Force the supports apply to the network at held nodes (zero at free nodes), so
    /// that loads plus reactions sum to zero.
    pub reaction: DofVector<T, N>,
    /// Total potential energy relative to the initial positions.
    pub energy: T,
    /// The solver balanced the network, but only with a strut triangle inverted (an
    /// implant passed through the node that pulls on it, see `network::Triangle`), which
    /// the model forbids: then `converged` is false.
    pub inverted: bool,
}

impl<T: Real, const N: usize, const E: usize> Solution<T, N, E> {
    /// Writes `other`'s values into `self` field by field: in a C ABI storage, unlike an
    /// assignment of the whole struct, this leaves the padding bytes as they are
    /// (`crate::layout`).
    pub fn assign(&mut self, other: &Self) {
        let Solution {
            converged,
            iterations,
            work,
            residual,
            positions,
            force,
            length,
            slack,
            fiber_length,
            reaction,
            energy,
            inverted,
        } = other;
        self.converged = *converged;
        self.iterations = *iterations;
        self.work = *work;
        self.residual = *residual;
        self.positions = *positions;
        self.force = *force;
        self.length = *length;
        self.slack = *slack;
        self.fiber_length = *fiber_length;
        self.reaction = *reaction;
        self.energy = *energy;
        self.inverted = *inverted;
    }

    /// All zero, not converged: a buffer for [`solve_into`].
    pub fn empty() -> Self {
        Solution {
            converged: false,
            iterations: 0,
            work: 0,
            residual: T::ZERO,
            positions: DofVector::filled(T::ZERO),
            force: [T::ZERO; E],
            length: [T::ZERO; E],
            slack: [false; E],
            fiber_length: [T::ZERO; E],
            reaction: DofVector::filled(T::ZERO),
            energy: T::ZERO,
            inverted: false,
        }
    }
}

/// Finds the equilibrium of `net` under its loads. `warm_start`: positions to start
/// from (e.g. the previous posture's solution); held nodes are always taken from `net`.
///
/// Tendon-only networks have a convex energy: one minimum, found from any start. With
/// struts in compression the energy may have several minima (a strut can snap through);
/// the solver returns the one its descent path from the start reaches, so a warm start
/// selects the branch (follow a posture sweep from a known state). If the direct solve
/// of a network with struts fails, the load is applied in increments from the drawn
/// configuration (λ = ¼, ½, …, 1, halving an increment that does not converge), as an
/// incremental finite-element analysis would. `max_iterations` bounds each of the two
/// attempts (so at most 2× in all). Settings outside [`Settings::validate`]'s ranges are
/// refused.
pub fn solve<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    warm_start: Option<&DofVector<T, N>>,
    settings: &Settings<T>,
) -> Result<Solution<T, N, E>, Error> {
    let mut out = Solution::empty();
    solve_into(net, warm_start, settings, &mut out)?;
    Ok(out)
}

/// [`solve`] into a caller's buffer: a solution is ~600 bytes at the firmware's
/// capacities (f32, 16 nodes, 24 elements), so returning it by value through the layers
/// (solver, simulator, C ABI) cost more instructions than a Newton iteration on the
/// Cortex-M4F. Every field of `out` is written except the per-element entries beyond the
/// network's element count, which are left as they were (zero in [`Solution::empty`]);
/// on `Err` it is unchanged.
///
/// Every equilibrium it reports keeps each strut triangle's drawn orientation (the implant
/// never passes through its tendons, `network::Triangle`): the planar energy also has the
/// mirrored minimum, which a warm start from a posture where the implant was free to turn
/// (both of an end's tendons slack) can reach. An equilibrium that inverts a triangle is
/// refused; from a warm start the solve is then made again from the drawn configuration
/// (a fresh solve, whose descent starts on the drawn side), and if that one inverts too,
/// `converged` is false with `inverted` set. Newton's iterates in between are not states
/// of the implant and may cross.
pub fn solve_into<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    warm_start: Option<&DofVector<T, N>>,
    settings: &Settings<T>,
    out: &mut Solution<T, N, E>,
) -> Result<(), Error> {
    let mut work = Work::new(settings.max_work);
    solve_within(net, warm_start, settings, &mut work, out)
}

/// [`solve_into`] spending from a caller's budget `work` (a simulator's step, all of whose
/// solves share `settings.max_work`) instead of a budget of its own. A solve that finds
/// the budget spent stops there, `converged` false; one spent before its start leaves
/// `out` as it was but for `converged`, `iterations` and `work`.
pub fn solve_within<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    warm_start: Option<&DofVector<T, N>>,
    settings: &Settings<T>,
    work: &mut Work,
    out: &mut Solution<T, N, E>,
) -> Result<(), Error> {
    settings.validate()?;
    let before = work.spent();
    solve_unchecked(net, warm_start, settings, work, out)?;
    out.inverted = false;
    if out.converged && !orientation_kept(net, &out.positions) {
        if warm_start.is_some() {
            solve_unchecked(net, None, settings, work, out)?;
        }
        if out.converged && !orientation_kept(net, &out.positions) {
            out.converged = false;
            out.inverted = true;
        }
    }
    out.work = work.spent() - before;
    Ok(())
}

/// The solution at `positions` (their free nodes; the held ones are `net`'s) as one
/// evaluation finds it, with no Newton step: what a solve that ended there wrote, its
/// `converged` the verdict of this one look. For a restored state, whose positions a solve
/// reached: solving from them again could step on from a point that solve accepted only
/// once stalled there (an unloaded network), and give other outputs.
pub fn evaluate_at<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    positions: &DofVector<T, N>,
    settings: &Settings<T>,
    work: &mut Work,
    out: &mut Solution<T, N, E>,
) {
    let before = work.spent();
    newton(net, positions, T::ONE, 0, settings, work, out);
    out.inverted = false;
    out.work = work.spent() - before;
}

/// [`solve_into`] without the orientation guarantee. Out of line, so that its second call
/// (the re-solve from the drawn configuration) does not inline a second copy of the solver.
#[inline(never)]
fn solve_unchecked<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    warm_start: Option<&DofVector<T, N>>,
    settings: &Settings<T>,
    work: &mut Work,
    out: &mut Solution<T, N, E>,
) -> Result<(), Error> {
    // The start: the warm start's free nodes (checked), or the drawn configuration; the
    // held nodes are always taken from `net` (by `newton`).
    let mut drawn: DofVector<T, N> = DofVector::filled(T::ZERO);
    let x = match warm_start {
        Some(w) => {
            for (i, node) in net.nodes().iter().enumerate() {
                if node.fixed {
                    continue;
                }
                for (c, v) in w.node(i).iter().enumerate() {
                    if !v.is_finite() {
                        return Err(Error::NotFinite {
                            field: "warm start position",
                            index: Some(2 * i + c),
                            value: v.to_f64(),
                        });
                    }
                }
            }
            w
        }
        None => {
            for i in 0..net.nodes().len() {
                drawn.set_node(i, net.position(i));
            }
            &drawn
        }
    };
    newton(net, x, T::ONE, settings.max_iterations, settings, work, out);
    if out.converged || warm_start.is_some() || !net.has_strut() || work.is_spent() {
        return Ok(());
    }
    let direct_iterations = out.iterations;
    let mut lambda = T::ZERO;
    let mut increment = T::from_f64(0.25);
    let smallest = T::from_f64(1.0 / 1024.0);
    let mut used = 0;
    let mut s = Solution::empty();
    newton(net, x, lambda, 0, settings, work, &mut s);
    s.converged = true; // λ = 0: the drawn configuration is the start of the path.
    let mut trial = Solution::empty();
    while s.converged && lambda < T::ONE && !work.is_spent() {
        let target = (lambda + increment).min(T::ONE);
        newton(
            net,
            &s.positions,
            target,
            settings.max_iterations - used.min(settings.max_iterations),
            settings,
            work,
            &mut trial,
        );
        used += trial.iterations;
        if trial.converged {
            lambda = target;
            s = trial;
            increment = (increment + increment).min(T::ONE);
        } else if increment > smallest && used < settings.max_iterations {
            increment *= T::from_f64(0.5);
        } else {
            s = trial;
            break;
        }
    }
    if lambda < T::ONE {
        // Report the state reached, judged under the full load.
        newton(net, &s.positions, T::ONE, 0, settings, work, out);
        out.converged = false;
        out.iterations = direct_iterations + used;
        return Ok(());
    }
    s.iterations = direct_iterations + used;
    *out = s;
    Ok(())
}

/// The largest residual, relative to the largest load or element force, that a converged
/// f64 solve may have where the rounding floor (stiff elements: a fiber stepped at 1 ns, a
/// 1e6 N/m strut) lies above the tolerance.
pub const FLOOR_CAP_F64: f64 = 1e-6;
/// The same for f32 (about 8 000 ε).
pub const FLOOR_CAP_F32: f64 = 1e-3;
/// A muscle's resolution, in units of ε times the strongest muscle's maximum isometric
/// force: a network with a residual within it is balanced, whatever its forces (every
/// tendon slack: all of them at this level). 4× the tolerance a fiber balance is solved
/// to (64ε·F_max, `Thelen2003`), so about 1.7e-11 N for a 300 N muscle in f64, 9.3e-3 N
/// in f32.
pub const MUSCLE_FLOOR: f64 = 256.0;

/// Whether the positions `x` keep every strut triangle's drawn orientation.
#[inline]
fn orientation_kept<T: Real, const N: usize, const E: usize, const P: usize>(
    net: &Network<T, N, E>,
    x: &DofVector<T, P>,
) -> bool {
    net.triangles().iter().all(|t| {
        let (p, q, r) = t.nodes();
        t.kept(x.node(p), x.node(q), x.node(r))
    })
}

/// Iterations without a smaller residual or a lower energy after which a solve is given
/// up (see `newton`).
const STALL_LIMIT: usize = 10;

/// Newton iterations at load factor `lambda` from the free nodes of `x` (held nodes where
/// `net` holds them).
///
/// The solve's buffers are sized by a tier, not by the capacity: the tangent holds the
/// free nodes in the smallest of 4, 8 or `N` node blocks, and a network of at most 8
/// nodes, 8 elements and 4 free nodes (the thesis PDM) gets positions and evaluations of
/// 8 nodes and 8 elements. Buffers sized by the capacity would cost their fill in every
/// solve, whatever the network's size (the tangent 4·N² scalars, 8 KB at N = 16 in f64;
/// the two evaluations, zeroed and copied, a fifth of a warm PDM step on the Cortex-M4F
/// at the C ABI's 16 nodes and 24 elements).
fn newton<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    x: &DofVector<T, N>,
    lambda: T,
    max_iterations: usize,
    settings: &Settings<T>,
    work: &mut Work,
    out: &mut Solution<T, N, E>,
) {
    let (nodes, elements) = (net.nodes().len(), net.elements().len());
    match tier(N, E, nodes, elements, net.free_node_count()) {
        Tier::Small => {
            newton_sized::<T, N, E, 4, 8, 8>(net, x, lambda, max_iterations, settings, work, out)
        }
        Tier::Blocks8 => {
            newton_sized::<T, N, E, 8, N, E>(net, x, lambda, max_iterations, settings, work, out)
        }
        Tier::Blocks4 => {
            newton_sized::<T, N, E, 4, N, E>(net, x, lambda, max_iterations, settings, work, out)
        }
        Tier::Full => {
            newton_sized::<T, N, E, N, N, E>(net, x, lambda, max_iterations, settings, work, out)
        }
    }
}

/// The buffers a solve uses, by (free-node blocks of the tangent, nodes, elements).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tier {
    /// (4, 8, 8): the thesis PDM at any capacity of at least 8 nodes and 8 elements.
    Small,
    /// (8, `N`, `E`).
    Blocks8,
    /// (4, `N`, `E`), for capacities of 5 to 8 nodes.
    Blocks4,
    /// (`N`, `N`, `E`): the capacity.
    Full,
}

/// The smallest tier that holds a network of `nodes`, `elements` and `free` nodes at the
/// capacities `n` and `e`. Each tier is a copy of the solver in flash (~8 KB on the
/// Cortex-M4F): four at most, three at the C ABI's capacities (a network of ≤ 4 free nodes
/// that is not small takes the 8-block tier there).
#[inline]
const fn tier(n: usize, e: usize, nodes: usize, elements: usize, free: usize) -> Tier {
    let small = nodes <= 8 && elements <= 8;
    if n >= 8 && e >= 8 && small && free <= 4 {
        Tier::Small
    } else if n > 8 && free <= 8 {
        Tier::Blocks8
    } else if n > 4 && n <= 8 && free <= 4 {
        Tier::Blocks4
    } else {
        Tier::Full
    }
}

#[cfg(test)]
mod tests {
    use super::{tier, Tier};

    #[test]
    fn each_network_gets_the_smallest_tier_that_holds_it() {
        // (capacity N, E; nodes, elements, free nodes) → tier.
        for (n, e, nodes, elements, free, expected) in [
            // The C ABI's capacities: the thesis PDM, one node or element more, up to
            // eight free nodes, then the capacity.
            (16, 24, 8, 8, 4, Tier::Small),
            (16, 24, 9, 8, 4, Tier::Blocks8),
            (16, 24, 8, 9, 4, Tier::Blocks8),
            (16, 24, 8, 8, 5, Tier::Blocks8),
            (16, 24, 16, 24, 8, Tier::Blocks8),
            (16, 24, 16, 24, 9, Tier::Full),
            // Exactly the small tier's capacity.
            (8, 8, 8, 8, 4, Tier::Small),
            (8, 8, 8, 8, 5, Tier::Full),
            (8, 7, 8, 7, 4, Tier::Blocks4),
            (7, 8, 7, 8, 4, Tier::Blocks4),
            // Between 5 and 8 nodes: 4 blocks while 4 free nodes fit.
            (5, 6, 5, 6, 4, Tier::Blocks4),
            (6, 6, 6, 6, 5, Tier::Full),
            (4, 8, 4, 8, 4, Tier::Full),
        ] {
            assert_eq!(
                tier(n, e, nodes, elements, free),
                expected,
                "{n} {e} {nodes} {elements} {free}"
            );
        }
    }
}
