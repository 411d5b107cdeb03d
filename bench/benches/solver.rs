//! `cargo bench -p tendon-bench`: ns per call of each workload (criterion).
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn benches(c: &mut Criterion) {
    for (name, _) in tendon_bench::NAMES {
        let mut w = tendon_bench::workload(name).expect("workload");
        c.bench_function(name, |b| b.iter(|| black_box(w.run())));
    }
    c.bench_function("thesis_pdm_sweep_300", |b| {
        b.iter(|| black_box(tendon_bench::thesis_sweep_once()))
    });
}

criterion_group!(solver, benches);
criterion_main!(solver);
