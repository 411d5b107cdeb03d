//! The nonlinear solver against closed forms and manufactured equilibria.
//!
//! "Manufactured": pick an equilibrium geometry and member forces that satisfy statics
//! by hand, derive the slack lengths `L₀ = l − T/k`, start the solver somewhere else
//! and require it to come back. That makes exact references for large displacements.

use tendon_core::dofs::DofVector;
use tendon_core::equilibrium::{solve, Settings, Solution};
use tendon_core::network::{ElementKind, Network};

type Net = Network<f64, 8, 8>;
const TENDON: ElementKind = ElementKind::Tendon;
const STRUT: ElementKind = ElementKind::Strut;

fn solved(net: &Net) -> Solution<f64, 8, 8> {
    let s = solve(net, None, &Settings::default()).unwrap();
    assert!(
        s.converged,
        "not converged: {} iterations, residual {}",
        s.iterations, s.residual
    );
    s
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

fn balance(net: &Net, s: &Solution<f64, 8, 8>) {
    // Newton's third law globally: loads + reactions = 0, and no moment either.
    let (mut fx, mut fy, mut m) = (0.0, 0.0, 0.0);
    for i in 0..net.nodes().len() {
        let p = s.positions.node(i);
        let f = net.loads()[i];
        let r = s.reaction.node(i);
        fx += f[0] + r[0];
        fy += f[1] + r[1];
        m += p[0] * (f[1] + r[1]) - p[1] * (f[0] + r[0]);
    }
    let scale = 1.0
        + net
            .loads()
            .iter()
            .map(|l| l[0].abs() + l[1].abs())
            .sum::<f64>();
    assert!(
        fx.abs() < 1e-8 * scale && fy.abs() < 1e-8 * scale,
        "force balance {fx} {fy}"
    );
    assert!(m.abs() < 1e-7 * scale * 10.0, "moment balance {m}");
}

#[test]
fn single_tendon_from_taut_slack_and_sideways_starts() {
    // Closed form: T = F, extension F/k along the load.
    let (k, l0, f) = (300.0, 2.0, 45.0);
    for start in [[0.0, -2.0], [0.0, -0.5], [0.7, -1.2], [-1.5, -3.5]] {
        let mut net = Net::new();
        let origin = net.add_node(0.0, 0.0, true).unwrap();
        let tip = net.add_node(start[0], start[1], false).unwrap();
        net.add_element_with_slack_length(origin, tip, k, TENDON, Some(l0))
            .unwrap();
        net.set_load(tip, 0.0, -f).unwrap();
        let s = solved(&net);
        assert!(close(s.force[0], f, 1e-9), "{start:?}: {}", s.force[0]);
        let p = s.positions.node(tip);
        assert!(
            p[0].abs() < 1e-9 && close(p[1], -(l0 + f / k), 1e-9),
            "{start:?}: {p:?}"
        );
        assert!(!s.slack[0]);
        balance(&net, &s);
    }
}

#[test]
fn two_springs_rigidly_joined_split_by_stiffness() {
    // Closed form: parallel springs with one join share the extension: F_i = F·k_i/Σk.
    let (k1, k2, f) = (300.0, 900.0, 120.0);
    let mut net = Net::new();
    let muscle = net.add_node(0.0, -6.0, false).unwrap();
    let join = net.add_node(0.0, 0.0, false).unwrap();
    let t1 = net.add_node(0.0, 4.0, true).unwrap();
    let t2 = net.add_node(0.0, 4.0, true).unwrap();
    net.add_element(muscle, join, 500.0, TENDON).unwrap();
    net.add_element(join, t1, k1, TENDON).unwrap();
    net.add_element(join, t2, k2, TENDON).unwrap();
    net.set_load(muscle, 0.0, -f).unwrap();
    let s = solved(&net);
    assert!(
        close(s.force[1], f * k1 / (k1 + k2), 1e-9),
        "{}",
        s.force[1]
    );
    assert!(
        close(s.force[2], f * k2 / (k1 + k2), 1e-9),
        "{}",
        s.force[2]
    );
    assert!(close(s.reaction.node(t1)[1], f * k1 / (k1 + k2), 1e-9));
    balance(&net, &s);
}

/// Solves `g(y) = 0` on [lo, hi] by bisection (independent of the solver under test).
fn bisect(mut lo: f64, mut hi: f64, g: impl Fn(f64) -> f64) -> f64 {
    let glo = g(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (g(mid) > 0.0) == (glo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn symmetric_y_matches_its_scalar_closed_form() {
    // Toes at (±a, h), bifurcation on the axis at y1: 2·k(l − L)·(h − y1)/l = F with
    // l = √(a² + (h − y1)²); the muscle node hangs F/k0 + L0 below.
    let (a, h, k, kl, f) = (0.5, 4.0, 300.0, 2.9, 150.0);
    let (k0, l00) = (600.0, 5.0);
    let y1 = bisect(-3.0, h - 1e-9, |y| {
        let l = (a * a + (h - y) * (h - y)).sqrt();
        2.0 * k * (l - kl).max(0.0) * (h - y) / l - f
    });
    for start_y1 in [0.0, 2.0, -1.0] {
        let mut net = Net::new();
        let m = net.add_node(0.0, start_y1 - 5.0, false).unwrap();
        let b = net.add_node(0.0, start_y1, false).unwrap();
        let t1 = net.add_node(-a, h, true).unwrap();
        let t2 = net.add_node(a, h, true).unwrap();
        net.add_element_with_slack_length(m, b, k0, TENDON, Some(l00))
            .unwrap();
        net.add_element_with_slack_length(b, t1, k, TENDON, Some(kl))
            .unwrap();
        net.add_element_with_slack_length(b, t2, k, TENDON, Some(kl))
            .unwrap();
        net.set_load(m, 0.0, -f).unwrap();
        let s = solved(&net);
        let pb = s.positions.node(b);
        assert!(
            pb[0].abs() < 1e-9 && close(pb[1], y1, 1e-9),
            "start {start_y1}: {pb:?} vs {y1}"
        );
        assert!(close(s.positions.node(m)[1], y1 - l00 - f / k0, 1e-9));
        assert!(close(s.force[1], s.force[2], 1e-9));
        balance(&net, &s);
    }
}

#[test]
fn a_toe_moved_closer_slackens_its_tendon_and_the_other_takes_all() {
    // Y with Toe2 brought down far enough that its tendon is slack at equilibrium:
    // exactly zero force there, and Toe1 carries the whole muscle force.
    let f = 100.0;
    let mut net = Net::new();
    let m = net.add_node(0.0, -5.0, false).unwrap();
    let b = net.add_node(0.0, 0.0, false).unwrap();
    let t1 = net.add_node(0.0, 4.0, true).unwrap();
    let t2 = net.add_node(0.5, 4.0, true).unwrap();
    net.add_element(m, b, 300.0, TENDON).unwrap();
    net.add_element(b, t1, 300.0, TENDON).unwrap();
    net.add_element(b, t2, 300.0, TENDON).unwrap();
    net.set_load(m, 0.0, -f).unwrap();
    net.set_position(t2, 0.5, 2.0).unwrap(); // toe moved 2 closer: slack
    let s = solved(&net);
    assert!(s.slack[2]);
    assert_eq!(s.force[2], 0.0);
    assert!(close(s.force[1], f, 1e-9));
    assert!(close(s.reaction.node(t1)[1], f, 1e-9));
    assert_eq!(s.reaction.node(t2), [0.0, 0.0]);
    balance(&net, &s);
}

#[test]
fn sagging_cable_from_a_straight_stress_free_start() {
    // Two tendons from (±a, 0) to a middle node, straight and stress-free at the start
    // (no lateral stiffness: the classic singular start). Manufactured equilibrium at
    // sag d: P = 2k(l − a)·d/l, l = √(a² + d²).
    let (a, k) = (1.0f64, 400.0);
    for d in [0.05, 0.3, 0.8] {
        let l = (a * a + d * d).sqrt();
        let p = 2.0 * k * (l - a) * d / l;
        let mut net = Net::new();
        let left = net.add_node(-a, 0.0, true).unwrap();
        let mid = net.add_node(0.0, 0.0, false).unwrap();
        let right = net.add_node(a, 0.0, true).unwrap();
        net.add_element(left, mid, k, TENDON).unwrap();
        net.add_element(mid, right, k, TENDON).unwrap();
        net.set_load(mid, 0.0, -p).unwrap();
        let s = solved(&net);
        let q = s.positions.node(mid);
        assert!(q[0].abs() < 1e-9 && close(q[1], -d, 1e-8), "sag {d}: {q:?}");
        assert!(close(s.force[0], k * (l - a), 1e-8));
        balance(&net, &s);
    }
}

#[test]
fn two_bar_truss_at_large_displacement() {
    // Von Mises truss: struts from (±a, 0) to an apex at height h, pushed down by P.
    // Manufactured: apex at y (40% lower), N = k(l − L0) (compression), 2N·y/l = −P.
    let (a, h, k) = (1.0f64, 1.0f64, 1000.0);
    let l0 = (a * a + h * h).sqrt();
    for y in [0.9, 0.75, 0.6] {
        let l = (a * a + y * y).sqrt();
        let n = k * (l - l0);
        let p = -2.0 * n * y / l;
        let mut net = Net::new();
        let left = net.add_node(-a, 0.0, true).unwrap();
        let apex = net.add_node(0.0, h, false).unwrap();
        let right = net.add_node(a, 0.0, true).unwrap();
        net.add_element(left, apex, k, STRUT).unwrap();
        net.add_element(right, apex, k, STRUT).unwrap();
        net.set_load(apex, 0.0, -p).unwrap();
        let s = solved(&net);
        let q = s.positions.node(apex);
        assert!(q[0].abs() < 1e-9 && close(q[1], y, 1e-8), "y {y}: {q:?}");
        assert!(close(s.force[0], n, 1e-8) && s.force[0] < 0.0);
        balance(&net, &s);
    }
}

/// The PDM triangle as an ideal differential: a stiff strut a–b, triangle tendons to
/// the bifurcation, Toe tendons vertical. Manufactured equilibrium with the toes at
/// different heights (the differential at work): moment balance about the bifurcation
/// makes each toe take exactly F/2.
#[test]
fn pdm_triangle_is_an_ideal_differential() {
    let f = 80.0;
    let (k, ks) = (300.0, 5000.0);
    for tilt in [0.0, 0.15, -0.3] {
        // Equilibrium geometry.
        let p1 = [0.0, 0.0];
        let pa = [-0.5, 0.5 + tilt];
        let pb = [0.5, 0.5 - tilt];
        let toe1 = [-0.5, 4.0 + tilt];
        let toe2 = [0.5, 3.0 - tilt];
        let p0 = [0.0, -5.0];
        // Statics at node a: toe tendon up f/2, member a→1 (S1a), strut a→b (Sab).
        let u = |p: [f64; 2], q: [f64; 2]| {
            let d = [q[0] - p[0], q[1] - p[1]];
            let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
            ([d[0] / l, d[1] / l], l)
        };
        let (ua1, la1) = u(pa, p1);
        let (uab, lab) = u(pa, pb);
        let (ub1, lb1) = u(pb, p1);
        // a: S1a·ua1 + Sab·uab + (0, f/2) = 0.
        let det = ua1[0] * uab[1] - ua1[1] * uab[0];
        let s1a = (-(0.0) * uab[1] + (f / 2.0) * uab[0]) / det;
        let sab = (ua1[0] * (-(f / 2.0)) - ua1[1] * 0.0) / det;
        // b: S1b·ub1 − Sab·uab + (0, f/2) = 0 → from x: S1b = Sab·uab_x/ub1_x.
        let s1b = sab * uab[0] / ub1[0];
        assert!(s1a > 0.0 && s1b > 0.0 && sab < 0.0, "{s1a} {s1b} {sab}");
        assert!((s1b * ub1[1] - sab * uab[1] + f / 2.0).abs() < 1e-9);
        let mut net = Net::new();
        // Start: the untilted, unloaded neutral geometry.
        let n0 = net.add_node(p0[0], p0[1] + 0.3, false).unwrap();
        let n1 = net.add_node(0.0, 0.2, false).unwrap();
        let na = net.add_node(-0.5, 0.7, false).unwrap();
        let nb = net.add_node(0.5, 0.7, false).unwrap();
        let nt1 = net.add_node(toe1[0], toe1[1], true).unwrap();
        let nt2 = net.add_node(toe2[0], toe2[1], true).unwrap();
        let lt1 = toe1[1] - pa[1];
        let lt2 = toe2[1] - pb[1];
        net.add_element_with_slack_length(n0, n1, k, TENDON, Some(5.0 - f / k))
            .unwrap();
        net.add_element_with_slack_length(n1, na, ks, TENDON, Some(la1 - s1a / ks))
            .unwrap();
        net.add_element_with_slack_length(n1, nb, ks, TENDON, Some(lb1 - s1b / ks))
            .unwrap();
        net.add_element_with_slack_length(na, nb, ks, STRUT, Some(lab - sab / ks))
            .unwrap();
        net.add_element_with_slack_length(na, nt1, k, TENDON, Some(lt1 - f / 2.0 / k))
            .unwrap();
        net.add_element_with_slack_length(nb, nt2, k, TENDON, Some(lt2 - f / 2.0 / k))
            .unwrap();
        net.set_load(n0, 0.0, -f).unwrap();
        let s = solved(&net);
        for (node, p) in [(n1, p1), (na, pa), (nb, pb), (n0, p0)] {
            let q = s.positions.node(node);
            assert!(
                close(q[0], p[0], 1e-8) && close(q[1], p[1], 1e-8),
                "tilt {tilt}: node {node} at {q:?}, expected {p:?}"
            );
        }
        assert!(
            close(s.reaction.node(nt1)[1], f / 2.0, 1e-8),
            "tilt {tilt}: {:?}",
            s.reaction.node(nt1)
        );
        assert!(close(s.reaction.node(nt2)[1], f / 2.0, 1e-8));
        balance(&net, &s);
    }
}

#[test]
fn rigid_motion_of_the_whole_model_moves_the_solution_with_it() {
    let build = |angle: f64, shift: [f64; 2]| {
        let (c, s) = (angle.cos(), angle.sin());
        let tr = move |p: [f64; 2]| {
            [
                c * p[0] - s * p[1] + shift[0],
                s * p[0] + c * p[1] + shift[1],
            ]
        };
        let mut net = Net::new();
        let pts = [[0.0, -5.0], [0.0, 0.0], [-0.5, 4.0], [0.5, 2.5]];
        for (i, p) in pts.iter().enumerate() {
            let q = tr(*p);
            net.add_node(q[0], q[1], i >= 2).unwrap();
        }
        net.add_element_with_slack_length(0, 1, 600.0, TENDON, Some(4.9))
            .unwrap();
        net.add_element_with_slack_length(1, 2, 300.0, TENDON, Some(3.9))
            .unwrap();
        net.add_element_with_slack_length(1, 3, 450.0, TENDON, Some(2.45))
            .unwrap();
        let f = [0.0, -90.0];
        net.set_load(0, c * f[0] - s * f[1], s * f[0] + c * f[1])
            .unwrap();
        (net, tr)
    };
    let (net0, _) = build(0.0, [0.0, 0.0]);
    let s0 = solved(&net0);
    for (angle, shift) in [
        (0.7, [3.0, -2.0]),
        (-2.1, [-10.0, 5.0]),
        (3.0, [0.0, 100.0]),
    ] {
        let (net, tr) = build(angle, shift);
        let s = solved(&net);
        for i in 0..4 {
            let want = tr(s0.positions.node(i));
            let got = s.positions.node(i);
            assert!(
                close(got[0], want[0], 1e-8) && close(got[1], want[1], 1e-8),
                "{angle}: node {i} {got:?} vs {want:?}"
            );
        }
        for e in 0..3 {
            assert!(close(s.force[e], s0.force[e], 1e-8));
            assert_eq!(s.slack[e], s0.slack[e]);
        }
    }
}

/// A muscle node pulling a branch node that two tendons hold (the parallel network's Y);
/// returns it with the index of the first tendon's held end.
fn tendon_y() -> (Net, usize) {
    let mut net = Net::new();
    let m = net.add_node(0.0, -5.0, false).unwrap();
    let b = net.add_node(0.0, 0.0, false).unwrap();
    let t1 = net.add_node(-0.5, 4.0, true).unwrap();
    let t2 = net.add_node(0.5, 4.0, true).unwrap();
    net.add_element(m, b, 600.0, TENDON).unwrap();
    net.add_element(b, t1, 300.0, TENDON).unwrap();
    net.add_element(b, t2, 300.0, TENDON).unwrap();
    net.set_load(m, 0.0, -100.0).unwrap();
    (net, t1)
}

#[test]
fn warm_and_cold_starts_reach_the_same_equilibrium_and_warm_is_faster() {
    let (mut net, t1) = tendon_y();
    let mut prev: Option<DofVector<f64, 8>> = None;
    for step in 0..20 {
        net.set_position(t1, -0.5, 4.0 + 0.05 * step as f64)
            .unwrap();
        let cold = solve(&net, None, &Settings::default()).unwrap();
        let warm = solve(&net, prev.as_ref(), &Settings::default()).unwrap();
        assert!(cold.converged && warm.converged);
        for i in 0..2 {
            let (p, q) = (cold.positions.node(i), warm.positions.node(i));
            assert!(close(p[0], q[0], 1e-8) && close(p[1], q[1], 1e-8));
        }
        if step > 0 {
            assert!(
                warm.iterations <= cold.iterations,
                "step {step}: warm {} cold {}",
                warm.iterations,
                cold.iterations
            );
        }
        prev = Some(warm.positions);
    }
}

#[test]
fn floating_and_unloaded_nodes_stay_finite() {
    // A node whose only tendon is slack and which carries no load has no stiffness at
    // all: the solve must stay finite and leave it where it is.
    let mut net = Net::new();
    let o = net.add_node(0.0, 0.0, true).unwrap();
    let p = net.add_node(0.0, -1.0, false).unwrap();
    let q = net.add_node(3.0, 0.0, false).unwrap();
    net.add_element_with_slack_length(o, p, 100.0, TENDON, Some(1.0))
        .unwrap();
    net.add_element_with_slack_length(o, q, 100.0, TENDON, Some(5.0))
        .unwrap();
    net.set_load(p, 0.0, -10.0).unwrap();
    let s = solved(&net);
    assert_eq!(s.positions.node(q), [3.0, 0.0]);
    assert!(s.slack[1] && s.force[1] == 0.0);
    assert!(close(s.force[0], 10.0, 1e-9));
}

/// Regression (found by the property test `warm_and_cold_starts_agree`): the equilibrium
/// has a tendon ending within roundoff of its slack length; warm-started a little off it,
/// Newton flipped between the taut and slack tangents and never met the tolerance (1000
/// iterations at a residual of 7.7e-10 N). It now reports convergence at the kink, at the
/// cold start's equilibrium.
#[test]
fn warm_start_converges_at_a_slack_kink() {
    use tendon_core::equilibrium::{solve, Settings};
    use tendon_core::network::{ElementKind, Network};
    let anchors = [
        [10.0, 0.0],
        [3.0901699437494745, 9.510565162951535],
        [-8.090169943749473, 5.877852522924733],
        [-8.090169943749476, -5.87785252292473],
        [3.0901699437494723, -9.510565162951536],
    ];
    let free = [
        [-3.9971619413729935, -1.4128930357297718],
        [-2.2024411278288443, 2.357760587348123],
        [-0.5161705967780109, 1.1985365004256379],
    ];
    let els = [
        (5, 2, 684.8396925611379, 1.097632673054918),
        (5, 3, 929.7732964361401, 1.1090085657657254),
        (6, 0, 10.0, 1.03053606492288),
        (6, 4, 919.7853589335477, 0.9058067268677993),
        (7, 4, 339.6269091056343, 1.0780971927555756),
        (7, 1, 707.333038437541, 0.9220775746911984),
        (5, 6, 10.0, 1.0255143612860858),
        (6, 7, 630.9080833089192, 0.9685596078126313),
    ];
    let loads = [
        [36.95022568736574, 27.668396876255194],
        [-16.78956617914789, 49.8196694727783],
        [-32.91399164657564, 14.65987038464825],
    ];
    let jitter = [
        [-0.43589900984454294, 0.28893662547985743],
        [-0.44077443364936414, -0.10642162618771805],
        [0.18883293832889553, 0.148000853347893],
    ];
    let mut net = Network::<f64, 12, 24>::new();
    let all: Vec<([f64; 2], bool)> = anchors
        .iter()
        .map(|p| (*p, true))
        .chain(free.iter().map(|p| (*p, false)))
        .collect();
    for (p, f) in &all {
        net.add_node(p[0], p[1], *f).unwrap();
    }
    for (a, b, k, f) in els {
        let (pa, pb) = (all[a].0, all[b].0);
        let d = ((pb[0] - pa[0]).powi(2) + (pb[1] - pa[1]).powi(2)).sqrt();
        net.add_element_with_slack_length(a, b, k, ElementKind::Tendon, Some(d * f))
            .unwrap();
    }
    for (i, l) in loads.iter().enumerate() {
        net.set_load(5 + i, l[0], l[1]).unwrap();
    }
    let cold = solve(&net, None, &Settings::default()).unwrap();
    assert!(
        cold.converged,
        "cold: {} iterations, residual {}",
        cold.iterations, cold.residual
    );
    let mut w = cold.positions;
    for (k, j) in jitter.iter().enumerate() {
        let p = w.node(5 + k);
        w.set_node(5 + k, [p[0] + j[0], p[1] + j[1]]);
    }
    let warm = solve(&net, Some(&w), &Settings::default()).unwrap();
    assert!(
        warm.converged,
        "{} iterations, residual {}",
        warm.iterations, warm.residual
    );
    for i in 0..8 {
        assert!(
            (warm.force[i] - cold.force[i]).abs() <= 1e-7 * 53.0,
            "element {i}"
        );
    }
}

/// Regression (found by the `solver` fuzz target): nodes 2e38 apart make lengths and
/// forces overflow to infinity, and `inf ≤ tol·inf` read as converged. Overflow is now
/// never an equilibrium.
#[test]
fn overflowing_forces_are_not_an_equilibrium() {
    use tendon_core::equilibrium::{solve, Settings};
    use tendon_core::muscle::thelen2003::Thelen2003;
    use tendon_core::network::Network;
    let mut net = Network::<f64, 4, 4>::new();
    let a = net
        .add_node(-11.125, 1.7724250758492304e-38, false)
        .unwrap();
    let b = net
        .add_node(-8.0625, -2.3150437648933154e38, false)
        .unwrap();
    let m = Thelen2003::new(125.0, 0.75, 3.875, 1.34375).unwrap();
    net.add_muscle(b, a, m, 0.18, false).unwrap();
    let s = solve(&net, None, &Settings::default()).unwrap();
    assert!(
        !s.converged,
        "reported converged with force {} and residual {}",
        s.force[0], s.residual
    );
}

/// One tendon from a held origin to a loaded tip drawn at its slack length.
fn hanging_tendon() -> Net {
    let mut net = Net::new();
    let origin = net.add_node(0.0, 0.0, true).unwrap();
    let tip = net.add_node(0.0, -2.0, false).unwrap();
    net.add_element_with_slack_length(origin, tip, 300.0, TENDON, Some(2.0))
        .unwrap();
    net.set_load(tip, 0.0, -45.0).unwrap();
    net
}

#[test]
fn a_warm_start_at_the_equilibrium_takes_no_newton_step() {
    // A cold solve of the Y takes several steps; from its own answer, none.
    let (net, _) = tendon_y();
    let cold = solved(&net);
    assert!(cold.iterations > 1, "{}", cold.iterations);
    let warm = solve(&net, Some(&cold.positions), &Settings::default()).unwrap();
    assert!(warm.converged);
    assert_eq!(warm.iterations, 0);
}

#[test]
fn an_unconverged_warm_solve_reports_the_state_its_own_start_reached() {
    // Warm-started 100 length units down with one iteration allowed: the step is capped
    // (half the largest element length), so the tip is still far below the equilibrium
    // at y = −2.15 — and the solver says so rather than answering from another start.
    let net = hanging_tendon();
    let settings = Settings {
        max_iterations: 1,
        ..Settings::default()
    };
    let mut far = DofVector::<f64, 8>::filled(0.0);
    far.set_node(1, [0.0, -100.0]);
    let s = solve(&net, Some(&far), &settings).unwrap();
    assert!(!s.converged);
    assert_eq!(s.iterations, 1);
    // The step, cut to half the largest element length (the tendon's 100 at the start),
    // leaves the tip exactly at y = −50.
    let tip = s.positions.node(1);
    assert!(tip[0] == 0.0 && (tip[1] + 50.0).abs() < 1e-9, "{tip:?}");
}

#[test]
fn settings_outside_their_ranges_are_refused_and_their_limits_accepted() {
    let net = hanging_tendon();
    let with = |max_iterations, relative_tolerance| Settings {
        max_iterations,
        relative_tolerance,
        ..Settings::default()
    };
    for (settings, field) in [
        (with(0, 1e-11), "solver.max_iterations"),
        (with(10_001, 1e-11), "solver.max_iterations"),
        (with(100, 0.0), "solver.relative_tolerance"),
        (with(100, -1e-6), "solver.relative_tolerance"),
        (with(100, 1.0), "solver.relative_tolerance"),
        (with(100, f64::NAN), "solver.relative_tolerance"),
        (with(100, f64::INFINITY), "solver.relative_tolerance"),
        (
            Settings {
                max_work: 0,
                ..Settings::default()
            },
            "solver.max_work",
        ),
    ] {
        // NaN and ∞ are reported as not finite, the rest as out of range.
        match solve(&net, None, &settings) {
            Err(tendon_core::Error::OutOfRange {
                field: f, value, ..
            }) if value.is_finite() => {
                assert_eq!(f, field)
            }
            Err(tendon_core::Error::NotFinite {
                field: f, value, ..
            }) if !value.is_finite() => {
                assert_eq!(f, field)
            }
            other => panic!("{settings:?}: {other:?}"),
        }
    }
    // One iteration is a valid bound (not enough here: the step lands, its check is the
    // next iteration's).
    assert!(!solve(&net, None, &with(1, 1e-11)).unwrap().converged);
    assert!(solve(&net, None, &with(2, 1e-11)).unwrap().converged);
    for settings in [with(10_000, 0.999), with(100, 1e-300)] {
        assert!(
            solve(&net, None, &settings).unwrap().converged,
            "{settings:?}"
        );
    }
}

/// A double pendulum of struts: node 1 hangs off the held origin by a stiff strut, node 2
/// off node 1 by a soft one, and the loads swing both up and stretch the soft strut
/// ~110-fold. Closed form: each strut lines up with the load it carries (node 2's, then
/// the sum), its force that load's magnitude and its length `L₀ + T/k`.
fn swinging_struts() -> (Net, [[f64; 2]; 2]) {
    let mut net = Net::new();
    let o = net.add_node(0.0, 0.0, true).unwrap();
    let a = net.add_node(-0.5, -0.1, false).unwrap();
    let b = net.add_node(0.1, 0.6, false).unwrap();
    net.add_element_with_slack_length(a, b, 10.0, STRUT, Some(0.9))
        .unwrap();
    net.add_element_with_slack_length(a, o, 900.0, STRUT, Some(0.5))
        .unwrap();
    let (fa, fb) = ([500.0, -900.0], [50.0, 1000.0]);
    net.set_load(a, fa[0], fa[1]).unwrap();
    net.set_load(b, fb[0], fb[1]).unwrap();
    let along = |f: [f64; 2], l0: f64, k: f64| {
        let t = f[0].hypot(f[1]);
        let l = l0 + t / k;
        [l * f[0] / t, l * f[1] / t]
    };
    let pa = along([fa[0] + fb[0], fa[1] + fb[1]], 0.5, 900.0);
    let d = along(fb, 0.9, 10.0);
    (net, [pa, [pa[0] + d[0], pa[1] + d[1]]])
}

/// The largest out-of-balance force at the free nodes, re-derived from the positions
/// alone (element forces `k·(l − L₀)` along the elements, plus the loads).
fn residual_of(net: &Net, x: &DofVector<f64, 8>) -> f64 {
    let mut r = [[0.0f64; 2]; 8];
    for (i, f) in net.loads().iter().enumerate() {
        r[i] = *f;
    }
    for e in net.elements() {
        let (p, q) = (x.node(e.from), x.node(e.to));
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let l = dx.hypot(dy);
        let t = e.stiffness() * (l - e.slack_length);
        let (ux, uy) = (t * dx / l, t * dy / l);
        r[e.from][0] += ux;
        r[e.from][1] += uy;
        r[e.to][0] -= ux;
        r[e.to][1] -= uy;
    }
    (0..net.nodes().len())
        .filter(|&i| !net.nodes()[i].fixed)
        .flat_map(|i| r[i])
        .fold(0.0, |m, v| m.max(v.abs()))
}

#[test]
fn struts_the_direct_solve_cannot_reach_are_reached_by_load_increments() {
    let (net, exact) = swinging_struts();
    let settings = Settings::default();
    let s = solve(&net, None, &settings).unwrap();
    assert!(s.converged);
    // More than the direct attempt's 100 iterations: the load was applied in increments
    // (pinned, with the schedule λ = ¼, then doubling steps, halving a failed one).
    assert_eq!(s.iterations, 167);
    for (i, p) in exact.iter().enumerate() {
        let q = s.positions.node(i + 1);
        assert!(
            close(q[0], p[0], 1e-9) && close(q[1], p[1], 1e-9),
            "{q:?} vs {p:?}"
        );
    }
    assert!(residual_of(&net, &s.positions) <= s.residual.max(1e-9 * 1000.0));
    balance(&net, &s);
    // Given iterations enough, the direct solve creeps there too (the same equilibrium).
    let direct = solve(
        &net,
        None,
        &Settings {
            max_iterations: 1000,
            ..settings
        },
    )
    .unwrap();
    assert!(direct.converged && direct.iterations > 100 && direct.iterations <= 1000);
    assert!(close(direct.positions.node(2)[1], exact[1][1], 1e-9));
}

#[test]
fn a_failed_incremental_solve_reports_its_state_under_the_full_load() {
    // 30 iterations: too few for the direct solve and for the increments. The state
    // reached is reported with its residual under the whole load, not the increment's.
    let (net, _) = swinging_struts();
    let settings = Settings {
        max_iterations: 30,
        ..Settings::default()
    };
    let s = solve(&net, None, &settings).unwrap();
    assert!(!s.converged);
    assert!(s.iterations > 30 && s.iterations <= 60, "{}", s.iterations);
    let r = residual_of(&net, &s.positions);
    assert!((s.residual - r).abs() <= 1e-9 * r, "{} vs {r}", s.residual);
    // Its forces are the positions' forces.
    for (i, e) in net.elements().iter().enumerate() {
        let (p, q) = (s.positions.node(e.from), s.positions.node(e.to));
        let l = (q[0] - p[0]).hypot(q[1] - p[1]);
        assert!(close(s.length[i], l, 1e-12));
        assert!(close(
            s.force[i],
            e.stiffness() * (l - e.slack_length),
            1e-9
        ));
    }
}

#[test]
fn a_warm_start_from_the_mirrored_implant_comes_back_to_its_drawn_side() {
    // A strut P–Q hung from a held node R by two tendons, loaded down. The energy's
    // mirror image (P and Q swapped, the triangle inverted) is an equilibrium as good;
    // a warm start there is not taken (the implant cannot pass through its tendons): the
    // solve starts from the drawn configuration and reports the drawn side's equilibrium.
    let mut net = Net::new();
    let r = net.add_node(0.0, 0.0, true).unwrap();
    let p = net.add_node(-1.0, -2.0, false).unwrap();
    let q = net.add_node(1.0, -2.0, false).unwrap();
    net.add_element(p, q, 1000.0, STRUT).unwrap();
    net.add_element(r, p, 500.0, TENDON).unwrap();
    net.add_element(r, q, 500.0, TENDON).unwrap();
    net.set_load(p, 0.0, -10.0).unwrap();
    net.set_load(q, 0.0, -10.0).unwrap();
    let cold = solved(&net);
    let mut mirrored = cold.positions;
    mirrored.set_node(p, cold.positions.node(q));
    mirrored.set_node(q, cold.positions.node(p));
    let s = solve(&net, Some(&mirrored), &Settings::default()).unwrap();
    assert!(s.converged && !s.inverted);
    assert_eq!(s.iterations, cold.iterations);
    assert!(s.positions.node(p)[0] < 0.0 && s.positions.node(q)[0] > 0.0);
    for i in [p, q] {
        let (a, b) = (s.positions.node(i), cold.positions.node(i));
        assert!(close(a[0], b[0], 1e-9) && close(a[1], b[1], 1e-9));
    }
}

#[test]
fn networks_just_past_the_small_tier_solve_as_their_closed_forms() {
    // The solver sizes its buffers by tier (≤ 8 nodes and ≤ 8 elements with ≤ 4 free
    // nodes is "small"); a network one element or one node past it must take a larger
    // tier. Nine parallel tendons on one loaded node share the load by stiffness; one
    // hanging tendon beside eight unused held nodes stretches by F/k.
    type Wide = Network<f64, 16, 24>;
    let f = 90.0;
    let mut parallel = Wide::new();
    let o = parallel.add_node(0.0, 0.0, true).unwrap();
    let tip = parallel.add_node(0.0, -1.0, false).unwrap();
    for i in 0..9 {
        parallel
            .add_element(o, tip, 100.0 * (i + 1) as f64, TENDON)
            .unwrap();
    }
    parallel.set_load(tip, 0.0, -f).unwrap();
    let s = solve(&parallel, None, &Settings::default()).unwrap();
    assert!(s.converged);
    let total: f64 = (1..=9).map(|i| 100.0 * i as f64).sum();
    for i in 0..9 {
        assert!(close(s.force[i], f * 100.0 * (i + 1) as f64 / total, 1e-9));
    }
    assert!(close(s.positions.node(tip)[1], -1.0 - f / total, 1e-12));

    let mut spread = Wide::new();
    for i in 0..8 {
        spread.add_node(10.0 + i as f64, 5.0, true).unwrap();
    }
    let o = spread.add_node(0.0, 0.0, true).unwrap();
    let tip = spread.add_node(0.0, -1.0, false).unwrap();
    spread.add_element(o, tip, 300.0, TENDON).unwrap();
    spread.set_load(tip, 0.0, -f).unwrap();
    let s = solve(&spread, None, &Settings::default()).unwrap();
    assert!(s.converged);
    assert!(close(s.positions.node(tip)[1], -1.0 - f / 300.0, 1e-12));
}

#[test]
fn a_warm_start_that_is_not_finite_is_refused_naming_its_coordinate() {
    // Coordinate 2·node + axis: node 2's x is coordinate 4.
    let (struts, _) = swinging_struts();
    let mut bad = DofVector::<f64, 8>::filled(0.0);
    bad.set_node(2, [f64::NAN, 0.0]);
    match solve(&struts, Some(&bad), &Settings::default()) {
        Err(tendon_core::Error::NotFinite { field, index, .. }) => {
            assert_eq!((field, index), ("warm start position", Some(4)));
        }
        other => panic!("{other:?}"),
    }
    let net = hanging_tendon();
    // A held node's warm-start entry is not read (held nodes stay where the network holds
    // them).
    let mut held = DofVector::<f64, 8>::filled(0.0);
    held.set_node(0, [f64::NAN, f64::NAN]);
    held.set_node(1, [0.0, -2.0]);
    assert!(
        solve(&net, Some(&held), &Settings::default())
            .unwrap()
            .converged
    );
}

/// The work budget (`Settings::max_work`) on the solve with the longest loop nest, the
/// cold solve of the swinging struts (the direct attempt, then load increments, halved
/// where one fails): a budget below what the unbounded solve spends stops it there,
/// unconverged, having spent exactly the budget; one at least as large finds the unbounded
/// solve's equilibrium bit for bit. The count is re-derived from the iterations: each
/// costs at least a factorisation and a line-search trial, at most 13 factorisations (the
/// consistent tangent and twelve shifts) and 40 trials, and each Newton run one start.
#[test]
fn a_solve_spends_at_most_its_work_budget() {
    let (net, _) = swinging_struts();
    let free = solve(&net, None, &Settings::default()).unwrap();
    assert!(free.converged);
    let (needed, iterations) = (free.work, free.iterations as u32);
    assert!(
        needed > 2 * iterations && needed <= 53 * iterations + 64,
        "{needed} units for {iterations} iterations"
    );
    let budget = |max_work| Settings {
        max_work,
        ..Settings::default()
    };
    for b in [1, 2, 3, 10, needed / 2, needed - 1] {
        let s = solve(&net, None, &budget(b)).unwrap();
        assert!(!s.converged && s.work == b, "budget {b}: {} spent", s.work);
    }
    for b in [needed, needed + 1, u32::MAX] {
        let s = solve(&net, None, &budget(b)).unwrap();
        assert!(s.converged && s.work == needed && s.iterations == free.iterations);
        assert_eq!(
            s.positions.nodes(),
            free.positions.nodes(),
            "budget {b}: another equilibrium"
        );
    }
    balance(&net, &free);
}
