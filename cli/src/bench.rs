//! `tendon bench [--json]`: the benchmark workloads (`tendon-bench`, the same code `cargo
//! bench` measures) timed in this release binary, so a user can measure their own machine:
//! median ns per call over 7 batches of about 40 ms each, after a warm-up; plus postures per
//! second of a full thesis PDM sweep.

use std::time::Instant;

use serde_json::json;

fn time_batches(mut f: impl FnMut() -> f64) -> (f64, f64, f64, u64) {
    let mut sink = 0.0;
    // Calibrate: calls per ~40 ms batch.
    let mut calls = 1u64;
    loop {
        let t = Instant::now();
        for _ in 0..calls {
            sink += f();
        }
        if t.elapsed().as_secs_f64() > 0.04 || calls > 1 << 30 {
            break;
        }
        calls *= 2;
    }
    let mut per_call: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..calls {
                sink += f();
            }
            t.elapsed().as_secs_f64() * 1e9 / calls as f64
        })
        .collect();
    std::hint::black_box(sink);
    per_call.sort_by(|a, b| a.total_cmp(b));
    (per_call[3], per_call[0], per_call[6], calls * 7)
}

fn machine() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

pub fn run(as_json: bool) -> Result<(), String> {
    let mut rows = Vec::new();
    for (name, description) in tendon_bench::NAMES {
        let mut w = tendon_bench::workload(name).ok_or_else(|| format!("no workload {name}"))?;
        let (median, min, max, calls) = time_batches(|| w.run());
        rows.push(json!({"name": name, "description": description, "ns_per_call": median, "min_ns": min, "max_ns": max, "calls": calls}));
    }
    let (sweep_ns, _, _, _) = time_batches(tendon_bench::thesis_sweep_once);
    let postures_per_second = 300.0 / (sweep_ns * 1e-9);
    let (median, worst, worst_iterations, median_iterations) = tendon_bench::pdm_sweep_spread(5);
    let report = json!({
        "machine": machine(),
        "build": if cfg!(debug_assertions) { "debug" } else { "release" },
        "workloads": rows,
        "thesis_pdm_sweep_postures_per_second": postures_per_second,
        "pdm_sweep_spread": {"median_ns": median, "worst_ns": worst, "worst_over_median": worst / median, "worst_iterations": worst_iterations, "median_iterations": median_iterations},
    });
    if as_json {
        println!("{report}");
    } else {
        println!(
            "{} ({} build)",
            report["machine"].as_str().unwrap_or(""),
            report["build"].as_str().unwrap_or("")
        );
        for r in report["workloads"].as_array().into_iter().flatten() {
            println!(
                "{:>26}  {:>10.0} ns/call  (min {:.0}, max {:.0})",
                r["name"].as_str().unwrap_or(""),
                r["ns_per_call"].as_f64().unwrap_or(0.0),
                r["min_ns"].as_f64().unwrap_or(0.0),
                r["max_ns"].as_f64().unwrap_or(0.0)
            );
        }
        println!(
            "{:>26}  {:>10.0} postures/s",
            "thesis PDM sweep", postures_per_second
        );
        println!(
            "{:>26}  worst {:.0} ns / median {:.0} ns = {:.2} ({} vs {} Newton iterations)",
            "nonlinear PDM sweep",
            worst,
            median,
            worst / median,
            worst_iterations,
            median_iterations
        );
    }
    Ok(())
}
