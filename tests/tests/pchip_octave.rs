//! PCHIP against GNU Octave's `pchip` (SLATEC DPCHIM slopes) on random data, including
//! two-point tables, flat runs (zero slopes), sign changes of the secant, uneven spacing
//! and extrapolation beyond both ends.

use tendon_core::pchip::Pchip;
use tendon_crosscheck::*;

#[test]
fn pchip_matches_octave_on_random_data() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Octave,
        "pchip_matches_octave_on_random_data",
    ) {
        return;
    }
    let dir = scratch("pchip");
    let mut rng = Rng(0x9c41_7e57);
    let mut tables = Vec::new();
    let mut lines = String::from("set,x,y\n");
    let mut queries = String::from("set,xi\n");
    for set in 0..40 {
        let mut t = random_table(&mut rng);
        if set % 10 == 0 {
            t.truncate(2);
        }
        for (x, y) in &t {
            lines.push_str(&format!("{set},{x:?},{y:?}\n"));
        }
        let (lo, hi) = (t[0].0, t[t.len() - 1].0);
        let mut xi: Vec<f64> = (0..50).map(|_| rng.range(lo - 10.0, hi + 10.0)).collect();
        xi.extend(t.iter().map(|r| r.0));
        for x in &xi {
            queries.push_str(&format!("{set},{x:?}\n"));
        }
        tables.push((t, xi));
    }
    std::fs::write(dir.join("data.csv"), lines).unwrap();
    std::fs::write(dir.join("query.csv"), queries).unwrap();
    let out = dir.join("octave.csv");
    octave(
        "pchip_eval.m",
        &[
            dir.join("data.csv").to_str().unwrap(),
            dir.join("query.csv").to_str().unwrap(),
            out.to_str().unwrap(),
        ],
    );
    let (_, reference) = read_csv(&out);
    let mut k = 0;
    let mut worst: f64 = 0.0;
    for (set, (t, xi)) in tables.iter().enumerate() {
        let x: Vec<f64> = t.iter().map(|r| r.0).collect();
        let y: Vec<f64> = t.iter().map(|r| r.1).collect();
        let p: Pchip<f64, 16> = Pchip::new(&x, &y).unwrap();
        let scale = y.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for &q in xi {
            let r = &reference[k];
            assert_eq!(r[0] as usize, set);
            assert_eq!(r[1], q, "query order");
            let d = (p.eval(q) - r[2]).abs() / scale;
            worst = worst.max(d);
            assert!(
                d <= 1e-12,
                "set {set} x {q}: ours {} Octave {} (table {t:?})",
                p.eval(q),
                r[2]
            );
            k += 1;
        }
    }
    assert_eq!(k, reference.len());
    eprintln!("pchip: {k} points, max error {worst:.2e} of the table's largest |torque|");
}

/// The core's PCHIP test vectors (core-nostd/tests/data) are Octave's: Octave, run again on
/// the committed tables and query points, gives the committed values digit for digit.
#[test]
fn committed_pchip_vectors_are_octaves() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Octave,
        "committed_pchip_vectors_are_octaves",
    ) {
        return;
    }
    let data = root().join("core-nostd/tests/data");
    let committed = std::fs::read_to_string(data.join("pchip_octave.csv")).unwrap();
    let dir = scratch("pchip_vectors");
    let queries: String = committed
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect();
    std::fs::write(dir.join("query.csv"), queries).unwrap();
    let out = dir.join("octave.csv");
    octave(
        "pchip_eval.m",
        &[
            data.join("pchip_tables.csv").to_str().unwrap(),
            dir.join("query.csv").to_str().unwrap(),
            out.to_str().unwrap(),
        ],
    );
    let fresh = std::fs::read_to_string(&out).unwrap();
    assert_eq!(fresh.lines().count(), committed.lines().count());
    for (a, b) in fresh.lines().zip(committed.lines()) {
        assert_eq!(a, b, "Octave now gives {a}, committed {b}");
    }
}
