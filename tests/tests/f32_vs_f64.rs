//! The core in `f32` (what a Cortex-M4F runs) against `f64`, on the thesis sweeps.
//!
//! Stated tolerances (README.md, "Precision"), relative to the largest toe force of the
//! sweep:
//! - libm `f32`: ≤ 1e-4 at every posture except PDM sweep indices 38–41, where Node1,
//!   Node_a and Node_b of the appendix's triangle are nearly collinear (exactly so at
//!   index 39.6), the free block is nearly singular and rounding is amplified; there
//!   ≤ 1e-2.
//! - `micromath` `f32` (run with `--features micromath`): the approximations themselves
//!   are checked (sin/cos ≤ 2e-3 abs, atan2 ≤ 5e-3 rad; sqrt stays libm's, exact), and the
//!   sweeps agree to 0.15 (measured: parallel 9.2e-2, PDM 3.6e-2, PDM near-collinear
//!   5.9e-2). The thesis' first pass turns angle errors of ~1e-3 rad into force errors
//!   of several percent, so thesis mode should use libm.

use tendon_core::pchip::Pchip;
use tendon_core::thesis::{self, ThesisNetwork};
use tendon_core::Real;
use tendon_crosscheck::*;

fn sweep<T: Real>(network: ThesisNetwork, table: &[(f64, f64)], scale: f64) -> Vec<[f64; 2]> {
    let x: Vec<T> = table.iter().map(|r| T::from_f64(r.0)).collect();
    let y: Vec<T> = table.iter().map(|r| T::from_f64(r.1)).collect();
    let curve: Pchip<T, 32> = Pchip::new(&x, &y).unwrap();
    let mut out = Vec::new();
    thesis::sweep(network, &curve, T::from_f64(scale), |r| {
        out.push([r.forces.toe1.to_f64(), r.forces.toe2.to_f64()])
    })
    .unwrap();
    out
}

/// Worst error (relative to the sweep's largest force) over [regular, near-collinear]
/// postures, for each network.
fn worst_errors() -> [[f64; 2]; 2] {
    let mut rng = Rng(0x0f32_f064);
    let mut worst = [[0.0f64; 2]; 2];
    for _ in 0..20 {
        let table = random_table(&mut rng);
        for (ni, network) in [ThesisNetwork::Parallel, ThesisNetwork::Pdm]
            .into_iter()
            .enumerate()
        {
            let scale = network.default_scale();
            let a = sweep::<f64>(network, &table, scale);
            let b = sweep::<f32>(network, &table, scale);
            let fmax = a
                .iter()
                .flat_map(|r| r.iter())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                let collinear = network == ThesisNetwork::Pdm && (38..=41).contains(&(i % 100));
                for k in 0..2 {
                    let d = (x[k] - y[k]).abs() / fmax;
                    let w = &mut worst[ni][collinear as usize];
                    *w = if d.is_nan() { f64::INFINITY } else { w.max(d) };
                }
            }
        }
    }
    eprintln!(
        "f32 vs f64 (micromath: {}): parallel {:.2e}; pdm {:.2e}, pdm near-collinear {:.2e} (of the sweep's largest toe force)",
        cfg!(feature = "micromath"),
        worst[0][0],
        worst[1][0],
        worst[1][1]
    );
    worst
}

#[cfg(not(feature = "micromath"))]
#[test]
fn f32_agrees_with_f64_within_stated_tolerance() {
    let w = worst_errors();
    assert!(w[0][0] <= 1e-4, "parallel: {:e}", w[0][0]);
    assert!(w[1][0] <= 1e-4, "pdm: {:e}", w[1][0]);
    assert!(w[1][1] <= 1e-2, "pdm near-collinear: {:e}", w[1][1]);
}

#[cfg(feature = "micromath")]
#[test]
fn micromath_approximation_errors_are_as_stated() {
    let (mut es, mut ec, mut ea, mut eq) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for i in 0..=20000 {
        let x = -10.0 + 20.0 * i as f64 / 20000.0;
        es = es.max((Real::sin(x as f32) as f64 - x.sin()).abs());
        ec = ec.max((Real::cos(x as f32) as f64 - x.cos()).abs());
        let y = (i as f64 * 0.37).sin() * 5.0;
        ea = ea.max((Real::atan2(y as f32, x as f32) as f64 - y.atan2(x)).abs());
        let z = 1e-3 + i as f64 * 0.5;
        eq = eq.max((Real::sqrt(z as f32) as f64 - z.sqrt()).abs() / z.sqrt());
    }
    eprintln!(
        "micromath max error: sin {es:.2e}, cos {ec:.2e}, atan2 {ea:.2e} rad, sqrt {eq:.2e} rel"
    );
    assert!(es <= 2e-3 && ec <= 2e-3 && ea <= 5e-3 && eq <= 1e-6);
    let w = worst_errors();
    assert!(w[0][0] <= 0.15, "parallel: {:e}", w[0][0]);
    assert!(w[1][0] <= 0.15 && w[1][1] <= 0.15, "pdm: {:?}", w[1]);
}
