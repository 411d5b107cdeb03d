"""`tendon.plot`: every figure rendered (matplotlib's Agg) and read back — a legend entry per
curve and no other, no drawn point outside the axes, a legend outside them, every curve
showing a marker where no other curve has one — and its curves checked against the command
line that draws the same figure (`tendon thesis-sweep`, `compare-networks`, `grasp` CSVs).
"""

import csv
import os
import pathlib
import subprocess
import tempfile
import unittest

import numpy as np

import tendon

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover
    plt = None

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("TENDON_BIN", str(ROOT / "target" / "release" / "tendon"))
THESIS = ROOT / "models" / "thesis"
HUMAN = ROOT / "models" / "human"


def cli_csv(*args):
    """Runs the CLI with `--out FILE.csv` appended and returns the CSV's rows as dicts."""
    with tempfile.TemporaryDirectory() as d:
        out = pathlib.Path(d) / "out.csv"
        subprocess.run([BIN, *map(str, args), "--out", out], check=True, capture_output=True)
        with open(out) as f:
            return list(csv.DictReader(f))


def curves(ax):
    """The labelled data lines of `ax` (not the slack rings, not legend-only keys)."""
    return [l for l in ax.get_lines() if not l.get_label().startswith("_") and len(l.get_xdata())]


def curve(ax, label):
    (line,) = [l for l in curves(ax) if l.get_label() == label]
    return np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)


@unittest.skipIf(plt is None, "matplotlib is not installed: pip install matplotlib")
class Figures(unittest.TestCase):
    def tearDown(self):
        plt.close("all")

    def check(self, ax):
        """What every figure must hold."""
        fig = ax.figure
        fig.canvas.draw()
        legend = ax.get_legend()
        self.assertIsNotNone(legend, "a legend")
        texts = [t.get_text() for t in legend.get_texts()]
        self.assertEqual(len(texts), len(set(texts)), f"legend texts repeat: {texts}")
        drawn = [l.get_label() for l in curves(ax)]
        self.assertEqual(len(drawn), len(set(drawn)), f"two curves share a label: {drawn}")
        for label in drawn:
            self.assertIn(label, texts, "a legend entry per curve")
        keys = [l.get_label() for l in ax.get_lines() if not l.get_label().startswith("_")]
        keys += [p.get_label() for p in ax.patches if not p.get_label().startswith("_")]
        self.assertEqual(sorted(texts), sorted(keys), "a legend entry per curve, band and key, and no other")
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        for line in ax.get_lines():
            x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
            ok = np.isfinite(y)
            self.assertTrue(np.all((x[ok] >= x0) & (x[ok] <= x1) & (y[ok] >= y0) & (y[ok] <= y1)), f"{line.get_label()}: data outside the axes")
        renderer = fig.canvas.get_renderer()
        self.assertFalse(legend.get_window_extent(renderer).overlaps(ax.get_window_extent(renderer)), "the legend covers the axes")
        # Every curve shows a marker at a place (in pixels) no other curve has one.
        marks = {}
        for line in curves(ax):
            x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
            start, stride = line.get_markevery()
            at = np.arange(start, len(x), stride)
            at = at[np.isfinite(y[at])]
            marks[line.get_label()] = ax.transData.transform(np.column_stack([x[at], y[at]]))
        for label, mine in marks.items():
            others = [p for o, v in marks.items() if o != label for p in v]
            free = [p for p in mine if all(np.hypot(*(p - q)) >= 4.0 for q in others)]
            self.assertTrue(free, f"every marker of {label!r} lies on another curve's marker")

    def test_thesis_figures_leave_the_near_collinear_spike_out_and_say_so(self):
        for network, bands in (("parallel", 0), ("pdm", 1)):
            ax = tendon.plot.thesis(network)
            self.check(ax)
            rows = cli_csv("thesis-sweep", "--network", network)
            muscle = tendon.thesis_muscle(network)
            cap = 3.0 * np.abs(muscle[:, 1]).max()
            for k, toe2 in enumerate((-30, 0, 60)):
                x, y = curve(ax, f"Toe2 at {toe2}°")
                want = np.array([float(r["force_toe1"]) for r in rows[100 * k : 100 * (k + 1)]])
                drawn = np.isfinite(y)
                np.testing.assert_allclose(y[drawn], want[drawn], rtol=1e-12)
                # Left out exactly where the CLI's force is beyond the cap.
                np.testing.assert_array_equal(~drawn, np.abs(want) > cap)
            band = [p.get_label() for p in ax.patches if not p.get_label().startswith("_")]
            self.assertEqual(len(band), bands, band)
            if bands:
                worst = max(abs(float(r["force_toe1"])) for r in rows)
                self.assertIn(f"{worst:.0f}", band[0])
                self.assertIn("not drawn", band[0])

    def test_network_comparison_is_compare_networks(self):
        coupled = tendon.Model.from_toml(THESIS / "parallel_anatomical.toml")
        pdm = tendon.Model.from_toml(THESIS / "pdm_anatomical.toml")
        ax = tendon.plot.network_comparison(coupled, pdm)
        self.check(ax)
        rows = cli_csv("compare-networks")
        for net, name in (("parallel", "coupled (Y)"), ("pdm", "PDM")):
            for toe2 in (-30, 0, 60):
                x, y = curve(ax, f"{name}, Toe2 {toe2}°")
                sel = [r for r in rows if r["network"] == net and float(r["toe2_angle_deg"]) == toe2]
                np.testing.assert_allclose(x, [float(r["toe1_angle_deg"]) for r in sel], atol=1e-12)
                np.testing.assert_allclose(y, [float(r["share_toe1"]) for r in sel], rtol=1e-9, atol=1e-12, equal_nan=True)
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        self.assertIn("Toe1's tendon slack", texts)
        self.assertIn("Toe2's tendon slack", texts)

    def test_torque_angle_is_figure_4_3_4s_form_and_compare_networks_torque(self):
        pdm = tendon.Model.from_toml(THESIS / "pdm_anatomical.toml")
        ax = tendon.plot.torque_angle(pdm, "toe1_mtp", "toe2_mtp")
        self.check(ax)
        rows = [r for r in cli_csv("compare-networks") if r["network"] == "pdm"]
        for toe2 in (-30, 0, 60):
            x, y = curve(ax, f"toe2_mtp {toe2}°")
            sel = [r for r in rows if float(r["toe2_angle_deg"]) == toe2]
            np.testing.assert_allclose(y, [float(r["torque_toe1_nm"]) for r in sel], rtol=1e-9, atol=1e-12)

    def test_grasp_is_tendon_grasp_and_shows_overlapping_fingers(self):
        coupled = tendon.Model.from_toml(HUMAN / "ecrl_fdp_coupled.toml")
        pdm = tendon.Model.from_toml(HUMAN / "ecrl_fdp_pdm.toml")
        ax = tendon.plot.grasp(coupled, pdm, blocked="ring", block_at_deg=30)
        self.check(ax)  # the PDM's ring and little lie close: both must show
        rows = cli_csv("grasp", "--blocked", "ring", "--block-at", "30")
        for net, name in (("coupled", "coupled"), ("pdm", "PDM")):
            sel = [r for r in rows if r["network"] == net]
            for f in tendon.plot.FINGERS:
                tag = " (blocked)" if f == "ring" else ""
                x, y = curve(ax, f"{name}: {f}{tag}")
                np.testing.assert_allclose(x, [float(r["closing_deg"]) for r in sel], atol=1e-12)
                np.testing.assert_allclose(y, [float(r[f"force_{f}_N"]) for r in sel], rtol=1e-9, atol=1e-9)

    def test_a_curve_over_another_says_so_and_the_keys_come_last(self):
        pdm = tendon.Model.from_toml(THESIS / "pdm_anatomical.toml")
        ax = tendon.plot.torque_angle(pdm, label="A", other_angles_deg=(0,), count=2)
        tendon.plot.torque_angle(pdm, label="B", other_angles_deg=(0,), first=1, count=2, dashed=True, ax=ax)
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        self.assertIn("B, toe2_mtp 0° (on top of A, toe2_mtp 0°)", texts)
        self.assertEqual(texts[:2], ["A, toe2_mtp 0°", "B, toe2_mtp 0° (on top of A, toe2_mtp 0°)"], "curves first, then the keys")

    def test_bad_arguments_raise_value_error(self):
        pdm = tendon.Model.from_toml(THESIS / "pdm_anatomical.toml")
        with self.assertRaisesRegex(ValueError, "not a joint"):
            tendon.plot.torque_angle(pdm, "knee")
        with self.assertRaisesRegex(ValueError, "same joint"):
            tendon.plot.torque_angle(pdm, 0, 0)
        with self.assertRaisesRegex(ValueError, "needs exactly two joints"):
            tendon.plot.network_comparison(tendon.Model.from_toml(HUMAN / "ecrl_fdp_pdm.toml"), pdm)
        with self.assertRaisesRegex(ValueError, "blocked"):
            tendon.plot.grasp(pdm, pdm, blocked="thumb")
        coupled = tendon.Model.from_toml(THESIS / "parallel_anatomical.toml")
        for step in (0, -5, float("nan"), 200):
            with self.assertRaisesRegex(ValueError, "step_deg"):
                tendon.plot.network_comparison(coupled, pdm, step_deg=step)
        for limit in (float("nan"), 0, 0.5):
            with self.assertRaisesRegex(ValueError, "limit"):
                tendon.plot.thesis("parallel", limit=limit)
        self.assertEqual(plt.get_fignums(), [], "a refused call opens no figure")


if __name__ == "__main__":
    unittest.main()
