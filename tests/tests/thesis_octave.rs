//! Thesis mode against GNU Octave running a transcription of the seed's appendix code
//! (`tests/octave/thesis_sweep.m`: F.2.1 and F.2.2 with Octave's own pinv, atan2d,
//! cosd/sind and pchip). Requirement (issue 2): ≤ 1e-9 relative on every value of the
//! 300-row sweep, for muscle tables the code was not tuned on, including non-monotone
//! ones, several scales, and both networks.

use tendon_core::pchip::Pchip;
use tendon_core::thesis::{self, ThesisNetwork};
use tendon_crosscheck::*;

const TOL: f64 = 1e-9;

fn ours(network: ThesisNetwork, table: &[(f64, f64)], scale: f64) -> Vec<Vec<f64>> {
    let x: Vec<f64> = table.iter().map(|r| r.0).collect();
    let y: Vec<f64> = table.iter().map(|r| r.1).collect();
    let curve: Pchip<f64, 64> = Pchip::new(&x, &y).unwrap();
    let mut rows = Vec::new();
    thesis::sweep(network, &curve, scale, |r| {
        rows.push(vec![
            r.index as f64,
            r.muscle_length,
            r.toe2_pose,
            r.forces.toe1,
            r.forces.toe2,
        ]);
    })
    .unwrap();
    rows
}

fn check(network: ThesisNetwork, seed: u64, cases: usize) {
    let dir = scratch(&format!("thesis-{}-{seed}", network.name()));
    let mut rng = Rng(seed);
    for case in 0..cases {
        let table = if case == 0 {
            // The illustrative table of the CLI, at the thesis scale.
            vec![
                (-30.0, 70.0),
                (-15.0, 95.0),
                (0.0, 85.0),
                (15.0, 60.0),
                (30.0, 35.0),
                (45.0, 40.0),
                (60.0, 45.0),
            ]
        } else {
            random_table(&mut rng)
        };
        let scale = if case == 0 {
            network.default_scale()
        } else {
            rng.range(0.2, 3.0)
        };
        let csv = dir.join(format!("muscle{case}.csv"));
        let out = dir.join(format!("octave{case}.csv"));
        write_table(&csv, &table);
        octave(
            "thesis_sweep.m",
            &[
                network.name(),
                csv.to_str().unwrap(),
                &format!("{scale:?}"),
                out.to_str().unwrap(),
            ],
        );
        let (header, reference) = read_csv(&out);
        assert_eq!(
            header,
            "index,muscle_length,toe2_pose,force_toe1,force_toe2"
        );
        assert_eq!(reference.len(), 300);
        let mine = ours(network, &table, scale);
        let (d, row, col) = max_rel_diff(&mine, &reference);
        eprintln!(
            "{} case {case}: {} rows, scale {scale:.3}: max rel diff {d:.2e}",
            network.name(),
            table.len()
        );
        assert!(
            d <= TOL,
            "{} case {case} (table {table:?}, scale {scale}): row {row} col {col}: ours {} vs Octave {} (rel {d:e})",
            network.name(),
            mine[row][col],
            reference[row][col]
        );
    }
}

#[test]
fn parallel_network_matches_octave_appendix_f21() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Octave,
        "parallel_network_matches_octave_appendix_f21",
    ) {
        return;
    }
    check(ThesisNetwork::Parallel, 0x5eed_0001, 6);
}

#[test]
fn pdm_network_matches_octave_appendix_f22() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Octave,
        "pdm_network_matches_octave_appendix_f22",
    ) {
        return;
    }
    check(ThesisNetwork::Pdm, 0x5eed_0002, 6);
}
