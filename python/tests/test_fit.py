"""`tendon.fit` against `tendon fit` (the same numbers from a mapping as from the CLI's CSV),
against SciPy's `least_squares` (an independent optimiser over the module's own sweep), and
its standard errors against NumPy's linearised estimate from an independent Jacobian.
"""

import json
import os
import pathlib
import subprocess
import tempfile
import unittest

import numpy as np

import tendon

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("TENDON_BIN", str(ROOT / "target" / "release" / "tendon"))
PDM = ROOT / "models" / "thesis" / "pdm_anatomical.toml"
NAMES = ["element.tendon1b.slack_length", "element.tendon2b.slack_length", "load.node0.fy"]
BOUNDS = {"element.tendon1b.slack_length": (3.0, 4.0), "element.tendon2b.slack_length": (3.0, 4.0), "load.node0.fy": (-150.0, -50.0)}
TOE1 = np.linspace(-30.0, 60.0, 17)
POSTURES = np.array([(a, b) for b in (-30.0, 0.0, 60.0) for a in TOE1])


def torques(model, values):
    """Both toes' torques at POSTURES, for the model with `values` (the module's sweep)."""
    sw = model.with_values(dict(zip(NAMES, values))).sweep(np.radians(POSTURES))
    assert sw.converged.all()
    return sw.torques


def synthetic(hidden, sigma, seed):
    rng = np.random.default_rng(seed)
    t = torques(tendon.Model.from_toml(PDM), hidden) + sigma * rng.standard_normal((len(POSTURES), 2))
    return {"angle:toe1_mtp": POSTURES[:, 0], "angle:toe2_mtp": POSTURES[:, 1], "torque:toe1_mtp": t[:, 0], "torque:toe2_mtp": t[:, 1]}


class FitAgreesWithTheCommandLineAndSciPy(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.model = tendon.Model.from_toml(PDM)
        cls.hidden = [3.57, 3.44, -92.0]
        cls.data = synthetic(cls.hidden, 0.01, 7)
        cls.result = tendon.fit(cls.model, cls.data, BOUNDS)

    def test_the_mapping_fit_is_the_command_lines_fit_of_the_same_csv(self):
        with tempfile.TemporaryDirectory() as d:
            csv = pathlib.Path(d) / "data.csv"
            cols = list(self.data)
            rows = zip(*(self.data[c] for c in cols))
            csv.write_text(",".join(cols) + "\n" + "".join(",".join(repr(float(x)) for x in r) + "\n" for r in rows))
            args = [BIN, "fit", PDM, "--data", csv, "--out", pathlib.Path(d) / "out"]
            for n, (lo, hi) in BOUNDS.items():
                args += ["--param", f"{n}={lo!r}:{hi!r}"]
            subprocess.run(list(map(str, args)), check=True, capture_output=True)
            cli = json.loads((pathlib.Path(d) / "out" / "fit.json").read_text())
            from_file = tendon.fit(self.model, csv, BOUNDS)
        self.assertEqual(cli["parameters"], self.result.parameters)
        self.assertEqual(cli["standard_errors"], self.result.standard_errors)
        self.assertEqual(cli["rms_residual"], self.result.rms_residual)
        self.assertEqual(from_file.parameters, self.result.parameters)
        self.assertEqual(self.result.model.to_toml(), tendon.Model.from_str(self.result.model.to_toml()).to_toml())

    def test_scipys_least_squares_finds_the_same_optimum(self):
        from scipy.optimize import least_squares

        measured = np.column_stack([self.data["torque:toe1_mtp"], self.data["torque:toe2_mtp"]])
        lo, hi = zip(*BOUNDS.values())
        x0 = [3.5, 3.5, -100.0]  # the model file's values
        ref = least_squares(lambda x: (torques(self.model, x) - measured).ravel(), x0, bounds=(lo, hi), x_scale=[1, 1, 100], xtol=1e-12, ftol=1e-12, gtol=1e-12)
        got = [self.result.parameters[n] for n in NAMES]
        se = [self.result.standard_errors[n] for n in NAMES]
        for n, g, r, s in zip(NAMES, got, ref.x, se):
            self.assertLess(abs(g - r), 1e-3 * s, f"{n}: {g} vs SciPy {r} (standard error {s})")
        rms = np.sqrt(np.mean(ref.fun**2))
        self.assertAlmostEqual(self.result.rms_residual, rms, delta=1e-9 * rms)
        # The fitted values reproduce the hidden ones within four standard errors.
        for n, g, h, s in zip(NAMES, got, self.hidden, se):
            self.assertLess(abs(g - h), 4 * s, n)

    def test_standard_errors_are_numpys_linearised_estimate(self):
        """s² (JᵀJ)⁻¹ with J by central differences of the module's sweep (steps 1e-5 of
        each range), s² = Σr²/(m − n)."""
        measured = np.column_stack([self.data["torque:toe1_mtp"], self.data["torque:toe2_mtp"]]).ravel()
        x = np.array([self.result.parameters[n] for n in NAMES])
        r = torques(self.model, x).ravel() - measured
        J = np.empty((len(r), len(x)))
        for i, (lo, hi) in enumerate(BOUNDS.values()):
            h = 1e-5 * (hi - lo)
            up, down = x.copy(), x.copy()
            up[i] += h
            down[i] -= h
            J[:, i] = (torques(self.model, up).ravel() - torques(self.model, down).ravel()) / (2 * h)
        s2 = r @ r / (len(r) - len(x))
        want = np.sqrt(np.diag(s2 * np.linalg.inv(J.T @ J)))
        got = np.array([self.result.standard_errors[n] for n in NAMES])
        np.testing.assert_allclose(got, want, rtol=1e-3)

    def test_bad_input_raises_value_error_naming_it(self):
        d = self.data
        for data, params, says in [
            ({**d, "torque:knee": d["torque:toe1_mtp"]}, BOUNDS, 'no joint "knee"'),
            (d, {"element.nope.stiffness": (1, 2)}, 'no element with id "nope"'),
            (d, {"load.node0.fy": (-50, -150)}, "empty or inverted"),
            (d, {"load.node0.fy": (-150, -50, 0)}, "outside"),
            (d, {"load.node0.fy": (1,)}, "(lo, hi) or (lo, hi, start)"),
            ({**d, "torque:toe1_mtp": [np.nan] * len(POSTURES)}, BOUNDS, "not a finite number"),
            ({**d, "angle:toe1_mtp": d["angle:toe1_mtp"][:3]}, BOUNDS, "one per posture"),
        ]:
            with self.assertRaisesRegex(ValueError, says.replace("(", r"\(").replace(")", r"\)")):
                tendon.fit(self.model, data, params)

    def test_a_value_not_measured_is_none(self):
        d = dict(self.data)
        d["torque:toe2_mtp"] = [None if k % 2 else v for k, v in enumerate(d["torque:toe2_mtp"])]
        r = tendon.fit(self.model, d, BOUNDS)
        self.assertEqual(len(r.fitted), len(POSTURES) + (len(POSTURES) + 1) // 2)
        self.assertTrue(r.converged, r.message)


class DesignAgreesWithTheCommandLine(unittest.TestCase):
    def test_the_design_is_tendon_designs(self):
        spec = ROOT / "examples" / "design" / "human_coupled.toml"
        r = tendon.design(spec)
        with tempfile.TemporaryDirectory() as d:
            subprocess.run([BIN, "design", str(spec), "--out", d], check=True, capture_output=True)
            cli = json.loads((pathlib.Path(d) / "design.json").read_text())
            text = (pathlib.Path(d) / "model.toml").read_text()
        self.assertEqual(r.to_dict(), cli)
        self.assertEqual(r.model.to_toml(), text)
        self.assertGreaterEqual(cli["objective_after"], cli["objective_before"])

    def test_a_refused_spec_raises_value_error(self):
        with tempfile.TemporaryDirectory() as d:
            spec = pathlib.Path(d) / "spec.toml"
            spec.write_text(f"model = {str(ROOT / 'models/human/ecrl_fdp_pdm.toml')!r}\nforces = [\"fdp_index\"]\n")
            with self.assertRaisesRegex(ValueError, "at least 2"):
                tendon.design(spec)
            with self.assertRaisesRegex(ValueError, "must be ≥ 1"):
                tendon.design(ROOT / "examples" / "design" / "human_coupled.toml", starts=-1)


if __name__ == "__main__":
    unittest.main()
