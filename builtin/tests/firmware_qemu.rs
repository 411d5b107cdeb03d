//! Both firmware examples (`examples/firmware-cortex-m/`) built for the Cortex-M4F and run
//! under QEMU (`qemu-system-arm -machine mps2-an386 -cpu cortex-m4`, semihosting): they
//! exit with status 0, report their stack high-water mark and state size, and print the
//! schedule's outputs, which must equal the host f32 build of the same simulator — bit for
//! bit for the Rust firmware (same code, IEEE single, libm's functions but the square root,
//! the FPU's, which is correctly rounded as libm's is), to the C firmware's printed
//! precision otherwise (its schedule uses newlib's sinf).

use std::path::Path;
use std::process::Command;

use tendon_core::muscle::fes::Stimulation;
use tendon_core::network::Network;
use tendon_core::posture::Joint;
use tendon_core::simulator::{Simulator, SimulatorSettings};
use tendon_core::spec::Quantity;
use tendon_crosscheck::{root, run};

include!("../../examples/firmware-cortex-m/schedule.rs");

fn qemu(elf: &Path) -> String {
    qemu_on(elf, &["-machine", "mps2-an386", "-cpu", "cortex-m4"])
}

/// `elf` under QEMU on `machine` (semihosting, 120 s at most).
fn qemu_on(elf: &Path, machine: &[&str]) -> String {
    run(Command::new("timeout")
        .args(["120", "qemu-system-arm"])
        .args(machine)
        .args([
            "-nographic",
            "-semihosting-config",
            "enable=on,target=native",
            "-kernel",
        ])
        .arg(elf))
}

/// The C ABI's static library for `target` as the firmware links it (no_std, single
/// precision, the small capacity), built; its path.
fn c_library(target: &str) -> std::path::PathBuf {
    run(Command::new(env!("CARGO"))
        .args(["build", "--release", "--locked", "-p", "tendon-capi"])
        .args([
            "--no-default-features",
            "--features",
            "single,small",
            "--target",
            target,
        ])
        .current_dir(root()));
    root().join(format!("target/{target}/release/libtendon.a"))
}

/// One program of the C firmware examples, the Makefile's target `target` (its variable)
/// built as `target/<name>` against the Cortex-M4F library; its path.
fn c_example(target: &str, name: &str) -> std::path::PathBuf {
    let lib = c_library("thumbv7em-none-eabihf");
    let elf = root().join("target").join(name);
    run(Command::new("make")
        .arg("-C")
        .arg(root().join("examples/firmware-cortex-m/c"))
        .arg(format!("TENDON_LIB={}", lib.display()))
        .arg(format!("{target}={}", elf.display()))
        .arg(elf.display().to_string())
        .arg("-B"));
    elf
}

/// The C firmware built by CMake with the toolchain file for `cpu`, linking `lib`.
fn cmake_firmware(cpu: &str, lib: &Path) -> std::path::PathBuf {
    let fw = root().join("examples/firmware-cortex-m/c");
    let build = root().join(format!("target/firmware-cmake-{cpu}"));
    let _ = std::fs::remove_dir_all(&build);
    run(Command::new("cmake")
        .arg("-S")
        .arg(&fw)
        .arg("-B")
        .arg(&build)
        .arg(format!(
            "-DCMAKE_TOOLCHAIN_FILE={}",
            fw.join("arm-none-eabi.cmake").display()
        ))
        .arg(format!("-DTENDON_CPU={cpu}"))
        .arg(format!("-DTENDON_LIB={}", lib.display())));
    run(Command::new("cmake").arg("--build").arg(&build));
    build.join("tendon-firmware-c.elf")
}

/// A firmware's output without its stack figures (which depend on the code generated).
fn results(out: &str) -> Vec<&str> {
    out.lines().filter(|l| !l.starts_with("stack_")).collect()
}

/// The host f32 reference: per step (time, activation, force, torque0, torque1).
fn host() -> Vec<[f32; 5]> {
    let mut net = Network::<f32, 16, 24>::new();
    let mut joints = [None; 6];
    let built =
        tendon_builtin::build(tendon_builtin::ECRL_TO_TWO_TENDONS, &mut net, &mut joints).unwrap();
    let units = tendon_builtin::spec(tendon_builtin::ECRL_TO_TWO_TENDONS)
        .unwrap()
        .units;
    let list: Vec<Joint<f32>> = joints.iter().flatten().copied().collect();
    let mut sim = Simulator::<f32, 16, 24, 6>::new(
        net,
        &list,
        SimulatorSettings {
            solver: built.solver,
            ..SimulatorSettings::default()
        },
    )
    .unwrap();
    (0..STEPS)
        .map(|k| {
            let (amplitude, pulse_width, frequency, angle) = schedule(k);
            sim.set_stimulation(
                0,
                Stimulation {
                    amplitude,
                    pulse_width,
                    frequency,
                },
            )
            .unwrap();
            sim.set_joint_angle(0, angle).unwrap();
            let o = sim.step(DT).unwrap();
            [
                o.time.seconds() as f32,
                o.activation[0],
                o.solution.force[0],
                units.to_si(Quantity::Torque, o.joint_torque[0]),
                units.to_si(Quantity::Torque, o.joint_torque[1]),
            ]
        })
        .collect()
}

/// The host f32 reference of the Rust firmware's PDM sweep at fitted capacities: the sum
/// of the Toe1 torques (model units) over Toe1 = 0°…30°, warm-started posture to posture,
/// and the model's metres per length unit.
fn host_pdm_fitted() -> (f32, f32) {
    let mut net = Network::<f32, 8, 8>::new();
    let mut joints = [None; 2];
    let built = tendon_builtin::build(tendon_builtin::THESIS_PDM, &mut net, &mut joints).unwrap();
    let list: Vec<Joint<f32>> = joints.iter().flatten().copied().collect();
    let mut sim = Simulator::<f32, 8, 8, 2>::new(
        net,
        &list,
        SimulatorSettings {
            solver: built.solver,
            ..SimulatorSettings::default()
        },
    )
    .unwrap();
    let mut sum = 0.0f32;
    // Toe1 0° → 30° → 0° in 1° steps, as both firmware.
    for k in 0..61u8 {
        let degrees = if k <= 30 { k } else { 60 - k };
        sim.set_joint_angle(0, f32::from(degrees).to_radians())
            .unwrap();
        sum += sim.step(DT).unwrap().joint_torque[0];
    }
    let units = tendon_builtin::spec(tendon_builtin::THESIS_PDM)
        .unwrap()
        .units;
    (sum, units.length_m as f32)
}

fn report(out: &str, key: &str) -> usize {
    out.lines()
        .find_map(|l| l.strip_prefix(key))
        .unwrap_or_else(|| panic!("no {key} in:\n{out}"))
        .trim()
        .parse()
        .unwrap()
}

#[test]
fn firmware_runs_under_qemu_and_matches_the_host_f32_build() {
    use tendon_crosscheck::{need, Tool};
    if !need(
        Tool::Qemu,
        "firmware_runs_under_qemu_and_matches_the_host_f32_build",
    ) {
        return;
    }
    let reference = host();
    let fw = root().join("examples/firmware-cortex-m");

    // Rust firmware (cortex-m-rt), the core used directly.
    run(Command::new(env!("CARGO"))
        .args(["build", "--release", "--locked"])
        .current_dir(fw.join("rust")));
    let rust_out = qemu(&fw.join("rust/target/thumbv7em-none-eabihf/release/tendon-firmware"));
    let rows: Vec<Vec<&str>> = rust_out
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), STEPS, "{rust_out}");
    for (k, (row, want)) in rows.iter().zip(&reference).enumerate() {
        let bits = |i: usize| f32::from_bits(u32::from_str_radix(row[i], 16).unwrap());
        let got = [bits(1), bits(4), bits(5), bits(6), bits(7)];
        assert_eq!(got, *want, "Rust firmware step {k}");
    }

    // Its square root, the FPU's `vsqrt.f32`, is libm's `sqrtf` bit for bit (both
    // correctly rounded) on 2¹⁷ values across the whole range.
    assert_eq!(
        report(&rust_out, "sqrt_differ="),
        0,
        "vsqrt.f32 against libm"
    );

    // Its PDM sweep in a simulator sized for the model: bit for bit the host's.
    let key = "pdm_fitted_torque_sum_bits=";
    let bits = rust_out
        .lines()
        .find_map(|l| l.strip_prefix(key))
        .unwrap_or_else(|| panic!("no {key} in:\n{rust_out}"));
    let fitted = f32::from_bits(u32::from_str_radix(bits.trim(), 16).unwrap());
    let (host_fitted, length_unit) = host_pdm_fitted();
    assert_eq!(
        fitted, host_fitted,
        "Rust firmware PDM sweep (8 nodes, 8 elements)"
    );

    // C firmware: the C ABI's static library built no_std for the same target.
    let m4_lib = c_library("thumbv7em-none-eabihf");
    let elf = root().join("target/tendon-firmware-c.elf");
    run(Command::new("make")
        .arg("-C")
        .arg(fw.join("c"))
        .arg(format!("TENDON_LIB={}", m4_lib.display()))
        .arg(format!("OUT={}", elf.display()))
        .arg(format!(
            "CONTROLLER={}",
            root().join("target/tendon-controller.elf").display()
        ))
        .arg("-B"));
    let c_out = qemu(&elf);
    let rows: Vec<Vec<f64>> = c_out
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), STEPS, "{c_out}");
    let mut worst: f64 = 0.0;
    for (k, (row, want)) in rows.iter().zip(&reference).enumerate() {
        for (i, (g, w)) in [row[1], row[4], row[5], row[6], row[7]]
            .iter()
            .zip(want)
            .enumerate()
        {
            let d = (g - *w as f64).abs() / (*w as f64).abs().max(1e-3);
            worst = worst.max(d);
            assert!(
                d <= 1e-5,
                "C firmware step {k} quantity {i}: {g} vs host f32 {w}"
            );
        }
    }
    // The same PDM sweep through the C ABI (its small build: 8 nodes, 8 elements; torques in
    // N·m): the result must be the Rust firmware's to the printed precision.
    let c_pdm: f64 = c_out
        .lines()
        .filter_map(|l| l.strip_prefix("pdm,"))
        .map(|l| l.split(',').nth(2).unwrap().parse::<f64>().unwrap())
        .sum();
    let want = fitted as f64 * length_unit as f64;
    assert!(
        (c_pdm - want).abs() <= 1e-5 * want.abs(),
        "C firmware PDM sweep {c_pdm} N·m vs Rust firmware {want} N·m"
    );

    // The same firmware built by CMake with the toolchain file prints the same; so does
    // the Cortex-M0 build (thumbv6m-none-eabi, soft float: no FPU instruction), run on
    // QEMU's Cortex-M3 board (which executes ARMv6-M code), bit for bit: IEEE single
    // arithmetic in software and in the FPU round alike.
    let m4 = qemu(&cmake_firmware("cortex-m4", &m4_lib));
    assert_eq!(results(&m4), results(&c_out), "CMake build");
    let m0_elf = cmake_firmware("cortex-m0", &c_library("thumbv6m-none-eabi"));
    let disassembly = run(Command::new("arm-none-eabi-objdump").arg("-d").arg(&m0_elf));
    assert!(
        !disassembly
            .lines()
            .any(|l| l.contains("\tv") && l.contains(".f32")),
        "the Cortex-M0 image holds FPU instructions"
    );
    let m0 = qemu_on(&m0_elf, &["-machine", "mps2-an385"]);
    assert_eq!(results(&m0), results(&c_out), "Cortex-M0 build");

    for (label, out) in [("Rust", &rust_out), ("C", &c_out)] {
        eprintln!(
            "{label} firmware: stack high-water {} bytes, simulator state {} bytes",
            report(out, "stack_high_water_bytes="),
            report(out, "simulator_state_bytes=")
        );
    }
    eprintln!("C firmware vs host f32: worst relative difference {worst:.1e}");
}

/// The ECRL model as the C firmware's small single-precision build holds it, at rest: with
/// the C ABI's default settings, or with the FES threshold and saturation charges scaled
/// (the controller's plant: an electrode that recruits less), after `settle` steps without
/// stimulation.
fn ecrl_at_rest(fes_scale: f64, settle: usize) -> Simulator<f32, 8, 8, 2> {
    let spec = tendon_builtin::spec(tendon_builtin::ECRL_TO_TWO_TENDONS).unwrap();
    let mut settings = SimulatorSettings::<f32> {
        solver: spec.solver.settings(),
        ..SimulatorSettings::default()
    };
    // As the C program does: the default (a double) scaled, then narrowed.
    let d = SimulatorSettings::<f64>::default().fes;
    settings.fes.threshold_charge = (d.threshold_charge * fes_scale) as f32;
    settings.fes.saturation_charge = (d.saturation_charge * fes_scale) as f32;
    let mut sim = Simulator::<f32, 8, 8, 2>::from_spec(spec, settings).unwrap();
    for _ in 0..settle {
        drive(&mut sim, 0.0, 0.0);
    }
    sim
}

/// One 20 ms period of `sim` at `amplitude` mA (300 µs, 40 Hz) with the index MCP at
/// `angle`; the index tendon's force after it (N).
fn drive(sim: &mut Simulator<f32, 8, 8, 2>, amplitude: f64, angle: f64) -> f32 {
    let stimulation = Stimulation {
        amplitude: amplitude as f32,
        pulse_width: 300.0,
        frequency: 40.0,
    };
    sim.set_stimulation(0, stimulation).unwrap();
    sim.set_joint_angle(0, angle as f32).unwrap();
    sim.step(0.02).unwrap().solution.force[1]
}

/// The closed-loop FES controller (`examples/firmware-cortex-m/c/controller.c`) under QEMU.
/// Checked from outside, by replaying its printed inputs in the host f32 simulator:
/// - its two plants (the moved electrode) give exactly the forces it prints, so the
///   tracking it reports is the plant's;
/// - the open loop's amplitudes drive the nominal model to its target within the
///   controller's 0.25 N tolerance wherever its trials converged (the model inverse works);
/// - closed loop, the plant tracks the profile: RMS error below a fifth of the open loop's,
///   and within 1 N over the last 10 periods of each hold, where the open loop is far off.
#[test]
fn the_closed_loop_controller_tracks_a_force_profile_on_a_mismatched_plant() {
    use tendon_crosscheck::{need, Tool};
    if !need(
        Tool::Qemu,
        "the_closed_loop_controller_tracks_a_force_profile_on_a_mismatched_plant",
    ) {
        return;
    }
    let elf = c_example("CONTROLLER", "tendon-controller-test.elf");
    let out = qemu(&elf);
    let rows: Vec<Vec<f64>> = out
        .lines()
        .filter_map(|l| l.strip_prefix("ctl,"))
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 75, "{out}");
    const SETTLE: usize = 25;
    let (mut closed, mut open) = (ecrl_at_rest(1.3, SETTLE), ecrl_at_rest(1.3, SETTLE));
    let mut model = ecrl_at_rest(1.0, SETTLE);
    let (mut sq_closed, mut sq_open) = (0.0, 0.0);
    for row in &rows {
        let [k, target, f_closed, f_open, a_closed, a_open, trials, angle] = row[..] else {
            panic!("{row:?}")
        };
        let plant_closed = drive(&mut closed, a_closed, angle);
        let plant_open = drive(&mut open, a_open, angle);
        assert_eq!(
            plant_closed, f_closed as f32,
            "period {k}: the closed-loop plant"
        );
        assert_eq!(plant_open, f_open as f32, "period {k}: the open-loop plant");
        let nominal = drive(&mut model, a_open, angle) as f64;
        if trials < 4.0 && a_open > 0.0 && a_open < 20.0 {
            assert!(
                (nominal - target).abs() <= 0.25 + 1e-4,
                "period {k}: the model at the open loop's amplitude gives {nominal} N for {target} N"
            );
        }
        sq_closed += (f_closed - target).powi(2);
        sq_open += (f_open - target).powi(2);
        // The last 10 periods of each hold (30 N until period 49, 15 N from 60 on).
        if (40..50).contains(&(k as usize)) || (65..75).contains(&(k as usize)) {
            assert!(
                (f_closed - target).abs() <= 1.0,
                "period {k}: closed loop {f_closed} N for {target} N"
            );
            assert!(
                (f_open - target).abs() > 5.0,
                "period {k}: open loop {f_open} N"
            );
        }
    }
    let (rms_closed, rms_open) = ((sq_closed / 75.0).sqrt(), (sq_open / 75.0).sqrt());
    eprintln!("closed-loop FES: RMS tracking error {rms_closed:.2} N closed loop, {rms_open:.2} N open loop");
    assert!(rms_closed < 0.2 * rms_open, "{rms_closed} vs {rms_open}");
}

/// Instructions per SysTick tick under `-icount shift=0`: one instruction per nanosecond of
/// virtual time, SysTick at the mps2-an386's 25 MHz.
const PER_TICK: i64 = 40;

/// `TENDON_WORK_SPENT` (capi/include/tendon.h).
const TENDON_WORK_SPENT: i64 = 18;

/// One measured `tendon_step` of `work_bound.c`.
#[derive(Clone, Copy, Debug)]
struct Call {
    model: i64,
    calibration: bool,
    budget: i64,
    call: i64,
    accepted: bool,
    work: i64,
    /// Instructions, to within a tick.
    instructions: i64,
}

/// What a step of `model` costs, derived from its calibration: `unit`, the dearest unit of
/// work (two consecutive refused tries of a call differ by one unit), and `fixed`, what a
/// call costs beyond its units, both rounded up by the tick's quantisation.
fn cost_model(calls: &[Call], model: i64) -> (i64, i64) {
    let tries: Vec<&Call> = calls
        .iter()
        .filter(|c| c.model == model && c.calibration)
        .collect();
    let unit = tries
        .windows(2)
        .filter(|w| w[0].call == w[1].call && !w[0].accepted && !w[1].accepted)
        .map(|w| w[1].instructions - w[0].instructions + 2 * PER_TICK)
        .max()
        .unwrap_or_else(|| panic!("model {model}: no two refused tries"));
    let fixed = tries
        .iter()
        .map(|c| c.instructions + PER_TICK - c.work * unit)
        .max()
        .unwrap();
    (unit, fixed)
}

/// The work budget makes a step's worst case a number (`examples/firmware-cortex-m/c/
/// work_bound.c` under QEMU, `-icount shift=0`, each step timed by the firmware's own
/// SysTick): for each model of the small build, the dearest unit and the fixed part a
/// calibration measures bound every step of the runs with the default settings, at
/// budgets from 4 units to none, accepted or refused — the ECRL transfer's sub-stepped
/// FES periods (up to 16 solves, one more unit each), random stimulation and postures.
/// Every refused call was refused by its budget, with the whole budget spent; a call
/// accepted within it spent no more. The table is docs/c-abi-and-firmware.md's.
#[test]
fn a_step_costs_at_most_its_fixed_part_and_its_units_of_work() {
    use tendon_crosscheck::{need, Tool};
    if !need(
        Tool::Qemu,
        "a_step_costs_at_most_its_fixed_part_and_its_units_of_work",
    ) {
        return;
    }
    let elf = c_example("WORK_BOUND", "tendon-work-bound.elf");
    let out = qemu_on(
        &elf,
        &[
            "-machine",
            "mps2-an386",
            "-cpu",
            "cortex-m4",
            "-icount",
            "shift=0",
        ],
    );
    assert!(out.contains("work_bound_done"), "{out}");
    let calls: Vec<Call> = out
        .lines()
        .filter_map(|l| l.strip_prefix("work,"))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let n = |i: usize| f[i].parse::<i64>().unwrap();
            assert!(n(4) == 0 || n(4) == TENDON_WORK_SPENT, "{l}");
            Call {
                model: n(0),
                calibration: f[1] == "cal",
                budget: n(2),
                call: n(3),
                accepted: n(4) == 0,
                work: n(5),
                instructions: n(6) * PER_TICK,
            }
        })
        .collect();
    eprintln!("| model | dearest unit | fixed part | most units an unbudgeted step spent | its worst step | least budget run that accepted every step | its worst step | the bound there |");
    eprintln!("|---|---|---|---|---|---|---|---|");
    for (model, name) in [
        (0, "ECRL transfer"),
        (1, "thesis single"),
        (2, "thesis parallel"),
        (3, "thesis PDM"),
    ] {
        let (unit, fixed) = cost_model(&calls, model);
        let runs: Vec<&Call> = calls
            .iter()
            .filter(|c| c.model == model && !c.calibration)
            .collect();
        assert!(runs.len() >= 1000, "model {model}: {} runs", runs.len());
        for c in &runs {
            assert!(c.work <= c.budget && c.work >= 1, "{c:?}");
            let bound = fixed + c.work * unit;
            assert!(
                c.instructions <= bound,
                "model {model}: {c:?} costs more than {fixed} + {} × {unit} = {bound}",
                c.work
            );
        }
        let free: Vec<&&Call> = runs
            .iter()
            .filter(|c| c.budget == u32::MAX as i64)
            .collect();
        assert!(free.iter().all(|c| c.accepted), "model {model}");
        let most = free.iter().map(|c| c.work).max().unwrap();
        let worst = free.iter().map(|c| c.instructions).max().unwrap();
        // The least budget of the runs under which every step was accepted.
        let least = runs
            .iter()
            .map(|c| c.budget)
            .filter(|&b| runs.iter().all(|c| c.budget != b || c.accepted))
            .min()
            .unwrap();
        let within = runs
            .iter()
            .filter(|c| c.budget == least)
            .map(|c| c.instructions)
            .max()
            .unwrap();
        eprintln!(
            "| {name} | {unit} | {fixed} | {most} | {worst} | {least} | {within} | {} |",
            fixed + least * unit
        );
    }
}
