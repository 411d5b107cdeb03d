#!/usr/bin/env bash
# `tendon design`'s cost (BENCHMARKS.md): the two worked examples of docs/design.md — the
# coupled transfer's four suture tensions and the hierarchical PDM's three implant values,
# each over five grasp scenarios, three starts. Prints each one's evaluations, objective
# before and after, and the fastest and median wall time of five runs.
#   cargo build --release -p tendon-cli && bash bench/design_bench.sh [path/to/tendon]
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-target/release/tendon}"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
for spec in human_coupled human_pdm; do
  times=()
  for run in 1 2 3 4 5; do
    start=$(date +%s.%N)
    "$bin" design "examples/design/$spec.toml" --out "$dir/$spec" 2>/dev/null
    end=$(date +%s.%N)
    times+=("$(awk "BEGIN{print ($end - $start) * 1000}")")
  done
  sorted=$(printf '%s\n' "${times[@]}" | sort -g)
  values=$(sed -n '/"values": {/,/}/p' "$dir/$spec/design.json" | grep -c ':')
  echo "$spec: $((values - 1)) values, 5 scenarios, 3 starts"
  grep -E '"objective_before"|"objective_after"|"evaluations"' "$dir/$spec/design.json"
  echo "  wall time, ms: fastest $(echo "$sorted" | head -1), median $(echo "$sorted" | sed -n 3p)"
done
