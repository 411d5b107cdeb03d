#!/usr/bin/env bash
# The FMU's cost per call (BENCHMARKS.md): the C importer fmu/harness/fmu_harness.c on the
# default FMU's x86-64 Linux binary, FMI 2 and FMI 3, at 1 ms steps: a DoStep at constant
# inputs against the importer's loop (two joint angles set, moving at 1 Hz; DoStep; the 14
# outputs read). Prints the median time of each over three runs of the harness, and the
# instructions per call under callgrind (deterministic), with the core simulator's own
# step on the same model and inputs (bench/examples/fmu_core_step.rs).
#   cargo xtask fmu && bash bench/fmu_calls.sh
set -euo pipefail
cd "$(dirname "$0")/.."
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
gcc -std=c99 -O2 -o "$dir/harness" fmu/harness/fmu_harness.c -ldl -lm
cargo build -q --release -p tendon-bench --example fmu_core_step
per_call() { # callgrind output, function, calls → instructions per call
  callgrind_annotate --inclusive=yes "$1" 2>/dev/null |
    awk -v f="$2" -v n="$3" '$0 ~ ("\\?\\?\\?:" f " ") { gsub(",", "", $1); printf "%.0f", $1 / n; exit }'
}
for v in 2 3; do
  mkdir -p "$dir/fmi$v"
  (cd "$dir/fmi$v" && python3 -c "import zipfile,sys; zipfile.ZipFile(sys.argv[1]).extractall()" "$OLDPWD/target/fmu/fmi$v/TendonNetwork.fmu")
  echo "FMI $v, wall time (three runs):"
  for run in 1 2 3; do "$dir/harness" "$dir/fmi$v" "fmi$v" --time | sed 's/^/  /'; done
  calls=$((7 * 5000))
  for mode in constant moving; do
    valgrind --tool=callgrind --callgrind-out-file="$dir/$mode.out" "$dir/harness" "$dir/fmi$v" "fmi$v" --time "$mode" >/dev/null 2>&1
  done
  step="fmi${v}DoStep"
  [ "$v" = 3 ] && set_fn=fmi3SetFloat64 get_fn=fmi3GetFloat64 || { set_fn=fmi2SetReal; get_fn=fmi2GetReal; }
  echo "FMI $v, instructions per call (callgrind):"
  awk -v c="$(per_call "$dir/constant.out" "$step" $((calls + 500)))" \
      -v m="$(per_call "$dir/moving.out" "$step" $((calls + 500)))" \
      -v s="$(per_call "$dir/moving.out" "$set_fn" "$calls")" \
      -v g="$(per_call "$dir/moving.out" "$get_fn" "$calls")" 'BEGIN {
    printf "  DoStep, constant inputs: %d\n  DoStep, moving: %d; set: %d; get: %d; the loop: %d (%.2f x the constant DoStep)\n", c, m, s, g, m + s + g, (m + s + g) / c }'
done
valgrind --tool=callgrind --callgrind-out-file="$dir/core.out" target/release/examples/fmu_core_step >/dev/null 2>&1
echo "core simulator (the same loop in Rust), instructions per step: $(per_call "$dir/core.out" 'tendon_core::simulator::Simulator<T,_,_,_>::step' $((7 * 5000 + 500)))"
for run in 1 2 3; do target/release/examples/fmu_core_step; done
