"""Posture sweep of the TendonNetwork FMU in fmpy: the index finger's MCP swept from -30 to
60 degrees for three middle-finger postures, muscle fully excited, then the two joint
torques plotted against the index angle (the FMU counterpart of the thesis' Figures 3.3.3
and 4.3.4).

    cargo xtask fmu
    .venv/bin/pip install fmpy matplotlib
    .venv/bin/python examples/python/posture_sweep.py [--fmu target/fmu/fmi2/TendonNetwork.fmu] [--out out/fmu_sweep]

Writes OUT.csv and OUT.png. With --check it also asserts that the figure has a legend entry per curve, no data
outside its axes and its legend outside them, that the sweep converged, and that
the index torque falls as the index finger flexes (the FDP is a flexor: flexing shortens its
tendon's path, so the held muscle pulls it less).
"""
import argparse
import os

import numpy as np
from fmpy import simulate_fmu


def sweep(fmu, middle_deg):
    t = np.linspace(0.0, 1.0, 91)
    signals = np.zeros(len(t), dtype=[("time", np.float64), ("joint.index_mcp.angle", np.float64), ("joint.middle_mcp.angle", np.float64)])
    signals["time"] = t
    signals["joint.index_mcp.angle"] = np.radians(-30.0 + 90.0 * t)
    signals["joint.middle_mcp.angle"] = np.radians(middle_deg)
    return simulate_fmu(
        fmu,
        stop_time=1.0,
        # The communication step: fmpy steps a co-simulation FMU at output_interval.
        output_interval=1e-2,
        input=signals,
        # Held at its initial, steady activation with isometric fibers: each posture's
        # outputs are its static equilibrium.
        start_values={"muscle.ecrl.excitation": 1.0, "muscle.ecrl.initial_activation": 1.0, "fibers.force_velocity": False},
        output=["joint.index_mcp.angle", "joint.index_mcp.torque", "joint.middle_mcp.torque", "tendon.tendon_index.slack", "solver.converged"],
    )


def check_figure(fig, ax, curves):
    """A legend entry per curve, no data outside the axes, a legend outside them."""
    fig.canvas.draw()
    lines = [l for l in ax.get_lines() if not l.get_label().startswith("_")]
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(lines) == curves and sorted(texts) == sorted(l.get_label() for l in lines), texts
    assert len(set(texts)) == len(texts), f"legend texts repeat: {texts}"
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    for l in lines:
        x, y = np.asarray(l.get_xdata()), np.asarray(l.get_ydata())
        assert ((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)).all(), f"{l.get_label()}: data outside the axes"
    r = fig.canvas.get_renderer()
    assert not ax.get_legend().get_window_extent(r).overlaps(ax.get_window_extent(r)), "the legend covers the axes"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu", default="target/fmu/fmi2/TendonNetwork.fmu")
    ap.add_argument("--out", default="out/fmu_sweep")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    runs = {m: sweep(a.fmu, m) for m in (-30.0, 0.0, 60.0)}
    with open(a.out + ".csv", "w") as f:
        f.write("middle_mcp_deg,index_mcp_deg,index_torque_Nm,middle_torque_Nm,index_tendon_slack\n")
        for m, r in runs.items():
            for row in r:
                f.write(f"{m},{np.degrees(row['joint.index_mcp.angle']):.4f},{row['joint.index_mcp.torque']:.9g},{row['joint.middle_mcp.torque']:.9g},{int(row['tendon.tendon_index.slack'])}\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    # One colour per middle-finger posture; the index finger's torque solid, the middle's
    # dashed; markers staggered so that curves lying on one another both show; the legend
    # outside the axes, covering nothing.
    fig, ax = plt.subplots(figsize=(8, 4.2), layout="constrained")
    colors = ["#0072BD", "#D95319", "#EDB120"]
    for k, (m, r) in enumerate(runs.items()):
        x = np.degrees(r["joint.index_mcp.angle"])
        for n, (name, style) in enumerate((("index", "-"), ("middle", "--"))):
            i = 2 * k + n
            ax.plot(x, r[f"joint.{name}_mcp.torque"], style, color=colors[k], marker="osD^v*"[i],
                    markevery=(i * 2, 12), mfc="white", ms=5, label=f"{name} MCP torque, middle at {m:g}°")
    ax.set_title("FMU posture sweep: joint torques against the index MCP angle")
    ax.set_xlabel("index MCP angle (deg, flexion positive)")
    ax.set_ylabel("flexion torque (N·m)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.savefig(a.out + ".png", dpi=120)
    print(f"wrote {a.out}.csv and {a.out}.png")
    if a.check:
        check_figure(fig, ax, 2 * len(runs))
        for m, r in runs.items():
            assert r["solver.converged"].all(), f"middle {m}: a posture did not converge"
            tau = r["joint.index_mcp.torque"]
            assert tau[-1] < tau[0], f"middle {m}: index torque does not fall with flexion ({tau[0]} -> {tau[-1]})"
        print("check: all postures converged; index torque falls with index flexion")


if __name__ == "__main__":
    main()
