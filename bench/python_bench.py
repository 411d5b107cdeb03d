"""Python's `import tendon` against the Rust workloads it wraps, timed in one run on one
machine (BENCHMARKS.md): `Model.sweep` per posture against `pdm_sweep_rows` (the same 270
postures, each warm-started from the one before), and `Model.solve()`'s overhead over
`pdm_drawn_solve` (the same cold solve at the drawn posture). Both sides' figures are the
fastest batch (`tendon bench --json`'s `min_ns`, and the fastest of seven timeit batches),
so scheduler noise on either side does not enter the ratio.

    cargo build --release -p tendon-cli && .venv/bin/python -m pip install ./python
    .venv/bin/python bench/python_bench.py [path/to/tendon]

`--calls SWEEPS SOLVES` only makes the calls (for callgrind: instructions per call are the
difference of two runs divided by the calls added, as BENCHMARKS.md does).
"""

import os

# One BLAS thread: NumPy's OpenBLAS workers otherwise spin after each NumPy call and take the
# second core from the timed calls (a quarter of a sweep's instructions under callgrind).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import pathlib
import subprocess  # noqa: E402
import sys  # noqa: E402
import timeit  # noqa: E402

import numpy as np  # noqa: E402

import tendon  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "release" / "tendon")


def best(call, number, repeat=7):
    """The fastest of `repeat` batches of `number` calls, seconds per call."""
    return min(timeit.repeat(call, number=number, repeat=repeat)) / number


def calls(sweeps, solves):
    """Only the calls, for an instruction count."""
    model = tendon.Model.from_toml(ROOT / "models/thesis/pdm_anatomical.toml")
    postures = np.radians([(-30.0 + i, toe2) for toe2 in (-30.0, 0.0, 60.0) for i in range(1, 91)])
    for _ in range(sweeps):
        model.sweep(postures)
    for _ in range(solves):
        model.solve()


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--calls":
        calls(int(sys.argv[2]), int(sys.argv[3]))
        return
    rust = {
        w["name"]: w["min_ns"]
        for w in json.loads(subprocess.run([BIN, "bench", "--json"], capture_output=True, text=True, check=True).stdout)["workloads"]
    }
    model = tendon.Model.from_toml(ROOT / "models/thesis/pdm_anatomical.toml")
    postures = np.radians([(-30.0 + i, toe2) for toe2 in (-30.0, 0.0, 60.0) for i in range(1, 91)])
    sweep = best(lambda: model.sweep(postures), number=50) / len(postures) * 1e9
    solve = best(model.solve, number=5000) * 1e9
    print("| call | Python | Rust workload | Rust | ratio / overhead | target |")
    print("|---|---|---|---|---|---|")
    r = rust["pdm_sweep_rows"]
    print(f"| `Model.sweep`, per posture (270) | {sweep:.0f} ns | `pdm_sweep_rows` | {r:.0f} ns | {sweep / r:.2f}× | ≤ 1.25× |")
    r = rust["pdm_drawn_solve"]
    print(f"| `Model.solve()` | {solve:.0f} ns | `pdm_drawn_solve` | {r:.0f} ns | {solve - r:.0f} ns more | ≤ 2 000 ns |")


if __name__ == "__main__":
    main()
