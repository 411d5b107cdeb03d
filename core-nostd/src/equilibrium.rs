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
//!   `μ = 1e-10·max diag K` so that zero-stiffness modes (an all-slack branch, the
//!   lateral mode of a straight stress-free cable, a floating node) give a finite step
//!   instead of a singular factorisation; the residual has no component along a truly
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
//!   forces acting), or
//!   after `max_iterations`, or after ten iterations with neither a residual 2⁻¹⁰ smaller
//!   nor a lower energy from a step cut less than 2¹⁰-fold (a creeping line search that
//!   will not converge); the result says which, with the residual.
//!
//! Convex energy + descent steps + line search converge from any start, including
//! starts with slack tendons or a toe moved closer. Fixed-size, no allocation,
//! deterministic (no randomness, a fixed operation order).

use crate::axial::{evaluate, linear, AxialState};
use crate::dofs::{DofMatrix, DofVector};
use crate::error::Error;
use crate::linalg::{ldlt_blocks, ldlt_blocks_solve};
use crate::network::Network;
use crate::real::Real;

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings<T> {
    /// Newton iterations at most (each with its line search).
    pub max_iterations: usize,
    /// Converged when the largest residual component is at most
    /// `relative_tolerance · F` (`F`: the largest load or element force).
    pub relative_tolerance: T,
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
    /// Largest out-of-balance force component at the free nodes.
    pub residual: T,
    /// Node positions (held nodes where they are held).
    pub positions: DofVector<T, N>,
    /// Axial force of each element, tension positive.
    pub force: [T; E],
    /// Length of each element.
    pub length: [T; E],
    /// Each tendon shorter than its slack length (force 0).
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
    /// All zero, not converged: a buffer for [`solve_into`].
    pub fn empty() -> Self {
        Solution {
            converged: false,
            iterations: 0,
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

/// Forces, energy and element states at positions `x`, for up to `P` nodes and `F`
/// elements (the solve's tier, see [`newton`]).
struct Evaluation<T, const P: usize, const F: usize> {
    /// Out-of-balance force `f_ext + f_int` at every node.
    out_of_balance: DofVector<T, P>,
    energy: T,
    /// Sum of the magnitudes of the terms of `energy`: its rounding is ε times this, not
    /// ε·|energy| (the load's work and the elements' energies nearly cancel near an
    /// equilibrium, so the total can be far smaller than its parts).
    energy_magnitude: T,
    /// Per element, in one record each (one stream to walk, not four).
    elements: [ElementState<T>; F],
    largest_force: T,
    /// Some strut is in compression: its geometric stiffness `T/l < 0` makes the
    /// consistent tangent possibly indefinite.
    compression: bool,
    /// Largest out-of-balance component at the free nodes (the residual).
    residual: T,
    /// Every element has a valid state with a finite force (an equilibrium needs both: a
    /// muscle without an internal equilibrium, or a NaN that `max` let through the
    /// residual, is none).
    valid: bool,
    /// `Σₑ max(|k_m|, T⁺/l)`: an upper bound of every diagonal entry of the
    /// positive-semidefinite tangent, one add per element. The convergence test's rounding
    /// floor needs the largest entry itself ([`stiffest_diagonal`]) only when the bound
    /// cannot decide it, which the scatter per node it costs is then spent on.
    stiffness_bound: T,
    /// Largest coordinate magnitude of any node (the positions' rounding scale).
    size: T,
}

/// One element at the evaluated positions.
#[derive(Clone, Copy)]
struct ElementState<T> {
    state: AxialState<T>,
    length: T,
    /// Unit vector `from` → `to` (zero if the ends coincide).
    direction: [T; 2],
    /// Geometric stiffness `T/l` (zero if the ends coincide): kept for the tangent, which
    /// would otherwise divide again.
    geometric: T,
}

impl<T: Real, const P: usize, const F: usize> Evaluation<T, P, F> {
    fn empty() -> Self {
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
struct Loads<T, const P: usize> {
    scaled: DofVector<T, P>,
    loaded: [usize; P],
    count: usize,
    largest: T,
}

impl<T: Real, const P: usize> Loads<T, P> {
    /// `net`'s loads times `load_factor`, written into `self` (built in place: returned
    /// by value, its 200 bytes were copied once more).
    fn scale<const N: usize, const E: usize>(&mut self, net: &Network<T, N, E>, load_factor: T) {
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
fn evaluate_into<T: Real, const N: usize, const E: usize, const P: usize, const F: usize>(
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
enum Laws {
    /// Every element linear (every thesis network): the evaluation's element loop then has
    /// no call in it (the Thelen laws are out of line), so its sums and pointers stay in
    /// registers across elements instead of being spilled around the call.
    Linear,
    Any,
}

impl Laws {
    fn of<T: Real, const N: usize, const E: usize>(net: &Network<T, N, E>) -> Self {
        if net.all_linear() {
            Laws::Linear
        } else {
            Laws::Any
        }
    }
}

/// [`evaluate_into`] for networks whose laws are all linear (`LINEAR`) or any.
#[inline(always)]
fn evaluate_laws<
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
        let st = if LINEAR { linear(e, l) } else { evaluate(e, l) };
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
fn stiffest_diagonal<T: Real, const N: usize, const E: usize, const P: usize, const F: usize>(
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

/// Which part of the tangent [`assemble_tangent`] builds.
#[derive(Clone, Copy, PartialEq, Eq)]
enum TangentPart {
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
fn assemble_tangent<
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
/// attempts (so at most 2× in all).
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
    solve_unchecked(net, warm_start, settings, out)?;
    out.inverted = false;
    if out.converged && !orientation_kept(net, &out.positions) {
        if warm_start.is_some() {
            solve_unchecked(net, None, settings, out)?;
        }
        if out.converged && !orientation_kept(net, &out.positions) {
            out.converged = false;
            out.inverted = true;
        }
    }
    Ok(())
}

/// [`solve_into`] without the orientation guarantee. Out of line, so that its second call
/// (the re-solve from the drawn configuration) does not inline a second copy of the solver.
#[inline(never)]
fn solve_unchecked<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    warm_start: Option<&DofVector<T, N>>,
    settings: &Settings<T>,
    out: &mut Solution<T, N, E>,
) -> Result<(), Error> {
    if !(settings.relative_tolerance > T::ZERO) || !settings.relative_tolerance.is_finite() {
        return Err(Error::OutOfRange {
            field: "relative_tolerance",
            value: settings.relative_tolerance.to_f64(),
            min: f64::MIN_POSITIVE,
            max: 1.0,
        });
    }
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
                            index: 2 * i + c,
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
    newton(net, x, T::ONE, settings.max_iterations, settings, out);
    if out.converged || warm_start.is_some() || !net.has_strut() {
        return Ok(());
    }
    let direct_iterations = out.iterations;
    let mut lambda = T::ZERO;
    let mut increment = T::from_f64(0.25);
    let smallest = T::from_f64(1.0 / 1024.0);
    let mut used = 0;
    let mut s = Solution::empty();
    newton(net, x, lambda, 0, settings, &mut s);
    s.converged = true; // λ = 0: the drawn configuration is the start of the path.
    let mut trial = Solution::empty();
    while s.converged && lambda < T::ONE {
        let target = (lambda + increment).min(T::ONE);
        newton(
            net,
            &s.positions,
            target,
            settings.max_iterations - used.min(settings.max_iterations),
            settings,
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
        newton(net, &s.positions, T::ONE, 0, settings, out);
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
    out: &mut Solution<T, N, E>,
) {
    let free = net.free_node_count();
    let small = net.nodes().len() <= 8 && net.elements().len() <= 8;
    // Each tier is a copy of the solver in flash (~8 KB on the Cortex-M4F): four at most,
    // three at the C ABI's capacities (a network of ≤ 4 free nodes that is not small takes
    // the 8-block tier there).
    if N >= 8 && E >= 8 && small && free <= 4 {
        newton_sized::<T, N, E, 4, 8, 8>(net, x, lambda, max_iterations, settings, out)
    } else if N > 8 && free <= 8 {
        newton_sized::<T, N, E, 8, N, E>(net, x, lambda, max_iterations, settings, out)
    } else if N > 4 && N <= 8 && free <= 4 {
        newton_sized::<T, N, E, 4, N, E>(net, x, lambda, max_iterations, settings, out)
    } else {
        newton_sized::<T, N, E, N, N, E>(net, x, lambda, max_iterations, settings, out)
    }
}

/// [`newton`] with the tangent in `M ≥ free` node blocks, positions and evaluations of
/// `P ≥ nodes` nodes and `F ≥ elements` elements.
fn newton_sized<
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
    out: &mut Solution<T, N, E>,
) {
    let nodes = net.nodes();
    // Each node's slot among the free ones (`usize::MAX` if held), and the free nodes in
    // slot order (the loops over free nodes then skip no held ones).
    let mut slot = [usize::MAX; P];
    let mut free_nodes = [0usize; P];
    let mut free = 0;
    for (i, (s, node)) in slot.iter_mut().zip(nodes).enumerate() {
        if !node.fixed {
            *s = free;
            if let Some(f) = free_nodes.get_mut(free) {
                *f = i;
            }
            free += 1;
        }
    }
    let free_nodes = free_nodes.get(..free).unwrap_or(&[]);
    let n = 2 * free;
    // Positions: the current ones and the line search's trial, exchanged by reference on
    // acceptance like the evaluations (the held nodes are the same in both and never move).
    let mut current_x: DofVector<T, P> = DofVector::filled(T::ZERO);
    for (i, node) in nodes.iter().enumerate() {
        current_x.set_node(
            i,
            if node.fixed {
                net.position(i)
            } else {
                start.node(i)
            },
        );
    }
    // A start that inverts a strut triangle (a warm start or a prediction from another
    // branch) is replaced by the drawn configuration, which keeps every one: an equilibrium
    // reached from it would be refused anyway (`solve_into`, `network::Triangle`).
    if !orientation_kept(net, &current_x) {
        for &i in free_nodes {
            current_x.set_node(i, net.position(i));
        }
    }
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
    let mut best_residual = T::MAX_FINITE;
    let mut stalled = 0usize;
    // Iterations without progress (neither the residual nor the energy, beyond its rounding,
    // went down enough): the energy is what the line search lowers, the residual need not
    // fall with it.
    let mut best_energy = T::MAX_FINITE;
    let mut idle = 0usize;
    // The line search's accepted step factor of the last iteration, and the residual the
    // last iteration that counted as progress reached.
    let mut last_alpha = T::ONE;
    let mut progress_residual = T::MAX_FINITE;
    // The rounding floor may excuse a residual above the tolerance only up to a fixed
    // fraction of the forces acting, `FLOOR_CAP_F64`/`FLOOR_CAP_F32` of the largest load or
    // element force: "converged" always means balanced to that, never to a quantity that
    // grows with stiffness (a 1e308 N/m tendon would otherwise excuse any residual).
    let floor_cap = T::from_f64(if T::EPSILON.to_f64() < 1e-10 {
        FLOOR_CAP_F64
    } else {
        FLOOR_CAP_F32
    });
    loop {
        let res = ev.residual;
        let scale = ev.largest_force;
        // The rounding floor of the residual: one unit of roundoff in a coordinate of
        // size X moves a node by ε·X, which a stiffness k answers with ε·k·X. Stiff
        // elements at small forces (a fiber resisting fast motion, a strut) can put the
        // floor above the relative tolerance in f32; no iteration can go below it.
        let size = ev.size;
        let sixteen_eps = T::from_f64(16.0) * T::EPSILON;
        let tolerance = settings.relative_tolerance * scale;
        // Stagnation at a kink: an equilibrium where a tendon ends within roundoff of its
        // slack length makes Newton flip between the taut and slack tangents; the steps
        // shrink to roundoff and the residual stays at stiffness × roundoff. Three
        // iterations without progress with the residual within 10× the tolerance (plus the
        // roundoff floor): that is the equilibrium, resolved as far as the kink allows.
        let lower_energy = ev.energy
            < best_energy - T::from_f64(64.0) * T::EPSILON * (ev.energy_magnitude + T::ONE);
        if res < best_residual {
            best_residual = res;
            stalled = 0;
        } else {
            stalled += 1;
        }
        // Progress, for giving up: a residual at least 2⁻¹⁰ of itself below the last
        // progress, or a lower energy from a step the line search cut by less than 2¹⁰.
        // Anything less is creeping: a network pulled towards a node 10⁶⁰ m away lowers its
        // energy and its residual by parts per million at every iteration of a line search
        // 20 halvings deep, and would spend all of `max_iterations` on it (2 450
        // evaluations, 45 ms per failing step of the human PDM; found by the `capi` fuzz
        // target).
        let creeping = last_alpha < T::from_f64(1.0 / 1024.0);
        let smaller_residual = res < progress_residual * T::from_f64(1.0 - 1.0 / 1024.0);
        if smaller_residual {
            progress_residual = res;
        }
        if smaller_residual || (lower_energy && !creeping) {
            idle = 0;
        } else {
            idle += 1;
        }
        best_energy = best_energy.min(ev.energy);
        // The rounding floor from the bound decides the test below unless the residual lies
        // between the tolerance and the tolerance plus that floor, or the kink test needs
        // it: only then is the largest diagonal entry summed (same decisions, less work).
        let mut rounding = sixteen_eps * ev.stiffness_bound * size;
        if stalled >= 3 || !rounding.is_finite() || (res > tolerance && res <= tolerance + rounding)
        {
            rounding = sixteen_eps * stiffest_diagonal(net, ev) * size;
        }
        let cap = floor_cap * scale;
        let kink_limited = stalled >= 3
            && res <= T::from_f64(10.0) * tolerance + (T::from_f64(64.0) * rounding).min(cap);
        let rounding = rounding.min(cap);
        // A force or residual that overflowed (coordinates near the float range) is never an
        // equilibrium, however the comparison below would read.
        if !res.is_finite() || !scale.is_finite() || !rounding.is_finite() {
            break;
        }
        if res <= tolerance + rounding || scale == T::ZERO || kink_limited {
            // A muscle without an internal equilibrium (shorter than its tendon slack
            // length) makes the state no valid equilibrium, however small the residual.
            // ... and a NaN force (which `max` would let through the residual) never is one.
            converged = ev.valid;
            break;
        }
        // No progress (above) in ten iterations, away from any kink: the line search is
        // only creeping, which will not converge; stopping here bounds the work of a
        // hopeless solve (each iteration may cost a full line search, and a muscle element
        // an inner fiber solve per evaluation) instead of spending all of `max_iterations`
        // on it.
        if iterations >= max_iterations || idle >= STALL_LIMIT {
            break;
        }
        iterations += 1;

        // Newton step (K + μI) Δ = r on the free DOFs.
        let mut r: DofVector<T, M> = DofVector::filled(T::ZERO);
        for (r, &i) in r.nodes_mut().iter_mut().zip(free_nodes) {
            *r = ev.out_of_balance.node(i);
        }
        // The consistent tangent first (quadratic convergence). If compression makes it
        // indefinite, drop the negative geometric part: the rest is positive
        // semidefinite, so the step stays a descent direction at the price of a linear
        // rate while struts are compressed; only then grow the shift. A failed
        // factorisation overwrote `k`, so each retry reassembles it (only on these paths).
        let first = if ev.compression {
            TangentPart::Consistent
        } else {
            TangentPart::PositiveSemidefinite
        };
        assemble_tangent(net, ev, &slot, free, first, &mut k);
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
        let mu0 = maxdiag * T::from_f64(1e-10);
        let mut ok = ldlt_blocks(&mut k, free, mu0, floor);
        // Then the positive-semidefinite part with μ₀, 100μ₀, … (twelve shifts in all).
        let (mut mu, retries) = if first == TangentPart::Consistent {
            (mu0, 12)
        } else {
            (mu0 * T::from_f64(100.0), 11)
        };
        for _ in 0..retries {
            if ok {
                break;
            }
            assemble_tangent(
                net,
                ev,
                &slot,
                free,
                TangentPart::PositiveSemidefinite,
                &mut k,
            );
            ok = ldlt_blocks(&mut k, free, mu, floor);
            mu *= T::from_f64(100.0);
        }
        if !ok {
            break;
        }
        let mut step = r;
        ldlt_blocks_solve(&k, &mut step, free);
        // Bound the largest nodal move (compared squared: one square root, not one per node);
        // in the same pass ∇Π·Δ = −r·Δ < 0 (descent), scaled below with the step.
        let mut largest_sq = T::ZERO;
        let mut slope = T::ZERO;
        for j in 0..free {
            let s = step.node(j);
            let rj = r.node(j);
            slope -= rj[0] * s[0] + rj[1] * s[1];
            let d = s[0] * s[0] + s[1] * s[1];
            if !d.is_finite() {
                // Overflow or NaN: stop the solve below (`max` would drop a NaN).
                largest_sq = d;
                break;
            }
            largest_sq = largest_sq.max(d);
        }
        if !largest_sq.is_finite() {
            break;
        }
        // Compared squared: the square root (on the iteration's critical path) only when
        // the step is cut.
        if largest_sq > max_step * max_step {
            let f = max_step / largest_sq.sqrt();
            for i in 0..n {
                step.set(i, step.get(i) * f);
            }
            slope *= f;
        }
        // Line search.
        let mut alpha = T::ONE;
        let mut accepted = false;
        for _ in 0..40 {
            for (s, &i) in step.nodes().iter().zip(free_nodes) {
                let p = x.node(i);
                trial.set_node(i, [p[0] + alpha * s[0], p[1] + alpha * s[1]]);
            }
            evaluate_into(net, trial, &loads, laws, trial_ev);
            let armijo = trial_ev.energy <= ev.energy + T::from_f64(1e-4) * alpha * slope;
            let energy_noise = T::from_f64(64.0)
                * T::EPSILON
                * (ev.energy_magnitude + trial_ev.energy_magnitude + T::ONE);
            let flat = (trial_ev.energy - ev.energy).abs() <= energy_noise;
            let smaller = trial_ev.residual < res;
            if armijo || (flat && smaller) {
                accepted = true;
                break;
            }
            alpha *= T::from_f64(0.5);
        }
        if !accepted {
            break;
        }
        last_alpha = alpha;
        core::mem::swap(&mut x, &mut trial);
        core::mem::swap(&mut ev, &mut trial_ev);
    }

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
