//! `cargo run --release -p tendon-bench --example profile -- <workload> [calls]`: calls one
//! workload repeatedly, for a profiler. Instructions per call, repeatably:
//! `valgrind --tool=callgrind target/release/examples/profile thesis_pdm_posture 1000`
//! and divide the total by the calls (the set-up is the same for every count, so the
//! difference of two counts divided by the difference of calls strips it).
fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "thesis_pdm_posture".into());
    let calls: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let Some(mut w) = tendon_bench::workload(&name) else {
        eprintln!(
            "unknown workload {name}; one of: {:?}",
            tendon_bench::NAMES.iter().map(|n| n.0).collect::<Vec<_>>()
        );
        std::process::exit(2);
    };
    let mut acc = 0.0;
    for _ in 0..calls {
        acc += w.run();
    }
    println!("{name}: {calls} calls, checksum {acc:e}");
}
