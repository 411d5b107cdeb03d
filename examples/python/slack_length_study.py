"""A slack-length study with `import tendon`: how Toe1's share of the muscle force over its
flexion range depends on the slack length of Toe1's distal tendon (Tendon1b) in the thesis
PDM with anatomical slack lengths — the number a surgeon sets when tensioning the transfer.

    .venv/bin/python -m pip install ./python
    .venv/bin/python examples/python/slack_length_study.py [--out out/slack_study.csv] [--plot out/slack_study.png] [--check]

For each slack length (0.85…1.15 times the model's 3.5 units) the model is changed with
`Model.with_values` and swept over Toe1 −30…60° (Toe2 at 0°) with `Model.sweep`. The CSV
has one row per (slack length, Toe1 angle): both distal tendons' forces and Toe1's share
Toe1/(Toe1 + Toe2). `--check` asserts what the mechanism must do: every posture balances;
the muscle's tendon carries the 100 N load; with equal slack lengths at the drawn posture
the PDM splits the force evenly; Toe1's share grows as Toe1 flexes; and a longer Tendon1b
(slack sooner) never gives Toe1 a larger share.
"""

import argparse
import pathlib

import numpy as np

import tendon

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODEL = ROOT / "models" / "thesis" / "pdm_anatomical.toml"
FACTORS = [0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15]


def study():
    model = tendon.Model.from_toml(MODEL)
    ids = model.element_ids
    t0, t1b, t2b = ids.index("tendon0"), ids.index("tendon1b"), ids.index("tendon2b")
    drawn = 3.5  # Tendon1b's slack length in the model file
    toe1 = np.arange(-30.0, 61.0, 2.5)
    postures = np.column_stack([np.radians(toe1), np.zeros_like(toe1)])
    results = []
    for f in FACTORS:
        changed = model.with_values({"element.tendon1b.slack_length": drawn * f})
        sw = changed.sweep(postures)
        toe1_force, toe2_force = sw.forces[:, t1b], sw.forces[:, t2b]
        share = toe1_force / (toe1_force + toe2_force)
        results.append((f, drawn * f, sw, share))
    return toe1, results, (t0, t1b, t2b)


def check(toe1, results, columns):
    t0 = columns[0]
    for f, slack, sw, share in results:
        assert sw.converged.all(), f"slack {slack}: a posture without equilibrium"
        assert np.allclose(sw.forces[:, t0], 100.0, rtol=1e-9), f"slack {slack}: Tendon0 is not the load"
        assert np.all(np.diff(share) >= -1e-12), f"slack {slack}: Toe1's share falls as Toe1 flexes"
        if f == 1.0:
            zero = int(np.argmin(np.abs(toe1)))
            assert abs(share[zero] - 0.5) < 1e-9, f"equal slack lengths, drawn posture: share {share[zero]}"
    for (_, a, _, sa), (_, b, _, sb) in zip(results, results[1:]):
        assert np.all(sb <= sa + 1e-12), f"Tendon1b {b} gives Toe1 more than {a}"
    print(f"check: {len(results)} slack lengths × {len(toe1)} postures balance; Toe1's share rises with flexion and falls with Tendon1b's slack length")


def write_csv(path, toe1, results, columns):
    _, t1b, t2b = columns
    lines = ["tendon1b_slack_length,toe1_deg,force_toe1_N,force_toe2_N,share_toe1"]
    for _, slack, sw, share in results:
        for k, a in enumerate(toe1):
            row = (slack, a, sw.forces[k, t1b], sw.forces[k, t2b], share[k])
            lines.append(",".join(repr(float(x)) for x in row))  # shortest exact, not np.float64(...)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path}: {len(lines) - 1} rows")


def plot(path, toe1, results):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    colors = plt.cm.viridis(np.linspace(0, 1, len(results)))
    for (f, slack, _, share), c in zip(results, colors):
        ax.plot(toe1, share, color=c, label=f"Tendon1b slack {slack:.2f} ({f:.2f}×)")
    ax.set_xlabel("Toe1 angle (°), Toe2 at 0°")
    ax.set_ylabel("Toe1 / (Toe1 + Toe2)")
    ax.set_title("Toe1's share of the muscle force,\nby Tendon1b's slack length (thesis PDM, anatomical)")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    print(f"wrote {path}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=pathlib.Path, default=ROOT / "out" / "slack_study.csv")
    p.add_argument("--plot", type=pathlib.Path)
    p.add_argument("--check", action="store_true")
    a = p.parse_args()
    toe1, results, columns = study()
    write_csv(a.out, toe1, results, columns)
    if a.plot:
        plot(a.plot, toe1, results)
    if a.check:
        check(toe1, results, columns)


if __name__ == "__main__":
    main()
