#!/usr/bin/env bash
# Mutation testing (cargo-mutants) of the core's lines that changed since BASE (default:
# the parent commit): every mutant there must be caught by a tendon-core test, or be
# listed in .cargo/mutants.toml with the reason it is equivalent. Time-bounded: at most
# CAP mutants (default 48, about four minutes on two cores); a larger change is tested
# one shard at a time, the shard chosen by the commit, so successive commits cover it.
#   tests/mutants.sh [BASE]        TENDON_MUTANTS_CAP=N to change the bound
set -euo pipefail
cd "$(dirname "$0")/.."
base="${1:-HEAD~1}"
cap="${TENDON_MUTANTS_CAP:-48}"
out=target/mutants
mkdir -p "$out"
if ! git rev-parse --verify --quiet "$base^{commit}" >/dev/null; then
  echo "mutants: SKIPPED, no commit $base to compare with (a shallow clone?)"
  exit 0
fi
git diff --no-ext-diff "$base" -- core-nostd/src > "$out/changed.diff"
if [ ! -s "$out/changed.diff" ]; then
  echo "mutants: no core source line changed since $base"
  exit 0
fi
args=(--package tendon-core --in-diff "$out/changed.diff" --jobs 2 --output "$out")
count=$(cargo mutants "${args[@]}" --list | wc -l)
if [ "$count" -eq 0 ]; then
  echo "mutants: the core lines changed since $base have no mutants"
  exit 0
fi
shards=$(( (count + cap - 1) / cap ))
if [ "$shards" -gt 1 ]; then
  shard=$(( $(git rev-parse --short=7 HEAD | tr -dc 0-9 | sed 's/^0*//;s/^$/0/' | cut -c1-6) % shards ))
  echo "mutants: $count in the lines changed since $base; testing shard $shard of $shards"
  args+=(--shard "$shard/$shards" --sharding round-robin)
else
  echo "mutants: $count in the lines changed since $base"
fi
status=0
# The unit and integration tests (the doctests, compiled one by one, would double the time).
cargo mutants "${args[@]}" -- --lib --tests || status=$?
# 0: every mutant caught; 3: some only by a timeout (an endless loop is caught too) — but
# cargo-mutants also answers 3 when some were missed besides, so the list of missed ones
# decides.
if [ "$status" = 3 ] && [ -s "$out/mutants.out/missed.txt" ]; then
  status=2
fi
case "$status" in
  0 | 3) ;;
  *)
    echo "mutants: not caught (add a test that fails for each, or list it as equivalent):"
    cat "$out/mutants.out/missed.txt" 2>/dev/null || true
    exit 1
    ;;
esac
