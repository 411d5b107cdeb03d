#!/usr/bin/env bash
# `tendon fit`'s cost (BENCHMARKS.md): a 3-parameter fit (both distal slack lengths and the
# muscle force of models/thesis/pdm_anatomical.toml) to 51 measured postures (Toe1 -30…60° in
# 17 steps for Toe2 at -30°, 0° and 60°; both toes' torques, made by `tendon solve --set …
# --postures` at hidden values), three starts. Prints the evaluations, the recovered values
# and the fastest and median wall time of five runs.
#   cargo build --release -p tendon-cli && bash bench/fit_bench.sh [path/to/tendon]
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-target/release/tendon}"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
{
  echo "toe1_mtp,toe2_mtp"
  for toe2 in -30 0 60; do
    for i in $(seq 0 16); do echo "$(awk "BEGIN{print -30 + 90 * $i / 16}"),$toe2"; done
  done
} > "$dir/postures.csv"
model=models/thesis/pdm_anatomical.toml
"$bin" solve "$model" --postures "$dir/postures.csv" \
  --set element.tendon1b.slack_length=3.57 --set element.tendon2b.slack_length=3.44 --set load.node0.fy=-92 \
  | awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; print "angle:toe1_mtp,angle:toe2_mtp,torque:toe1_mtp,torque:toe2_mtp"; next }
             { print $c["toe1_mtp_deg"] "," $c["toe2_mtp_deg"] "," $c["torque_toe1_mtp"] "," $c["torque_toe2_mtp"] }' > "$dir/data.csv"
times=()
for run in 1 2 3 4 5; do
  start=$(date +%s.%N)
  "$bin" fit "$model" --data "$dir/data.csv" --out "$dir/fit" \
    --param element.tendon1b.slack_length=3:4 --param element.tendon2b.slack_length=3:4 --param load.node0.fy=-150:-50
  end=$(date +%s.%N)
  times+=("$(awk "BEGIN{print ($end - $start) * 1000}")")
done
sorted=$(printf '%s\n' "${times[@]}" | sort -g)
echo "postures: $(($(wc -l < "$dir/data.csv") - 1)), parameters: 3, starts: 3"
grep -A3 '"parameters"' "$dir/fit/fit.json" | tail -3
grep -E '"evaluations"|"converged"' "$dir/fit/fit.json"
echo "wall time, ms: fastest $(echo "$sorted" | head -1), median $(echo "$sorted" | sed -n 3p)"
