//! Newton's convergence on the nonlinear PDM warm sweep (the `pdm_warm_step` workload's
//! postures: Toe1 moved 1° at a time, each solve warm-started from the previous
//! equilibrium): the relative residual after 1, 2, 3 and 4 iterations, and the iterations
//! the default solver takes. `cargo run --release -p tendon-bench --example convergence`
//! (BENCHMARKS.md, "what limits it").
use tendon_core::equilibrium::{solve, solve_into, Solution};
use tendon_core::network::Network;

fn main() {
    let mut net = Network::<f64, 16, 24>::new();
    let mut joints = [None; 6];
    let built = tendon_builtin::build(tendon_builtin::THESIS_PDM, &mut net, &mut joints)
        .expect("built-in model");
    let joints: Vec<_> = joints.iter().flatten().copied().collect();
    let mut warm = solve(&net, None, &built.solver)
        .expect("initial solve")
        .positions;
    let mut s = Solution::empty();
    println!(
        "toe1_deg,residual_after_1,residual_after_2,residual_after_3,residual_after_4,iterations"
    );
    for k in 1..=60i64 {
        let angle = ((k % 120) - 60).abs() as f64 - 30.0;
        joints[0]
            .place(&mut net, angle.to_radians())
            .expect("place");
        let mut row = format!("{angle}");
        for limit in 1..=4 {
            let mut settings = built.solver;
            settings.max_iterations = limit;
            // Not converging within `limit` is the point here: the residual is what is read.
            let _ = solve_into(&net, Some(&warm), &settings, &mut s);
            let largest = s.force.iter().fold(0.0f64, |a, f| a.max(f.abs()));
            row += &format!(",{:.2e}", s.residual / largest);
        }
        let full = solve(&net, Some(&warm), &built.solver).expect("solve");
        println!("{row},{}", full.iterations);
        warm = full.positions;
    }
}
