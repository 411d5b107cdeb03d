"""`import tendon` against the command line it must agree with: `tendon solve` (JSON, and
CSV for batches), `tendon thesis-sweep` (CSV), and model files edited by hand; every refusal
raises with the CLI's message and changes nothing.

Run from the repository's root after `.venv/bin/python -m pip install ./python`:
`.venv/bin/python -m unittest discover -s python/tests -v` (TENDON_BIN names the CLI binary;
default target/release/tendon).
"""

import csv
import io
import json
import math
import os
import pathlib
import subprocess
import unittest

import numpy as np

import tendon

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("TENDON_BIN", str(ROOT / "target" / "release" / "tendon"))
MODELS = sorted((ROOT / "models").rglob("*.toml"))


def tomllib_joints(path):
    """The `[[joint]]` tables of a model file, read without the module (Python 3.11's
    tomllib, or a line scan of `id`/`node` on older Pythons)."""
    try:
        import tomllib

        with open(path, "rb") as f:
            return tomllib.load(f)["joint"]
    except ImportError:  # pragma: no cover - Python < 3.11
        joints, cur = [], None
        for line in open(path):
            line = line.split("#")[0].strip()
            if line == "[[joint]]":
                cur = {}
                joints.append(cur)
            elif line.startswith("["):
                cur = None
            elif cur is not None and "=" in line:
                k, v = (x.strip() for x in line.split("=", 1))
                cur[k] = v.strip('"')
        return joints


def cli(*args, stdin=None):
    """The CLI's stdout, for an exit status 0 or 2 (2: printed, no equilibrium)."""
    out = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True, input=stdin)
    if out.returncode not in (0, 2):
        raise AssertionError(f"tendon {' '.join(map(str, args))}: {out.stderr}")
    return out.stdout


class SolveAgreesWithTheCommandLine(unittest.TestCase):
    def test_every_model_file_at_its_drawn_and_at_a_bent_posture(self):
        """to_dict() is json.loads of `tendon solve` for every model file in models/, at
        the drawn posture and with every joint bent to 20°."""
        self.assertGreater(len(MODELS), 5)
        for path in MODELS:
            m = tendon.Model.from_toml(path)
            self.assertEqual(m.solve(check=False).to_dict(), json.loads(cli("solve", path)), path)
            if m.joint_ids:
                angles = {j: math.radians(20.0) for j in m.joint_ids}
                args = [a for j in m.joint_ids for a in ("--angle", f"{j}=20")]
                want = json.loads(cli("solve", path, *args))
                self.assertEqual(m.solve(angles, check=False).to_dict(), want, path)

    def test_the_arrays_are_the_report_in_id_order(self):
        m = tendon.Model.from_toml(ROOT / "models/thesis/pdm_anatomical.toml")
        s = m.solve({"toe1_mtp": 0.4})
        d = s.to_dict()
        self.assertEqual([n["id"] for n in d["nodes"]], m.node_ids)
        self.assertEqual([e["id"] for e in d["elements"]], m.element_ids)
        np.testing.assert_array_equal(s.positions, [[n["x"], n["y"]] for n in d["nodes"]])
        np.testing.assert_array_equal(s.forces, [e["force"] for e in d["elements"]])
        np.testing.assert_array_equal(s.lengths, [e["length"] for e in d["elements"]])
        np.testing.assert_array_equal(s.slack, [e["slack"] for e in d["elements"]])
        self.assertEqual(s.reactions, {r["node"]: (r["fx"], r["fy"]) for r in d["reactions"]})
        self.assertEqual(m.length_unit_m, 0.02326349359983242)  # the file's [units] length
        self.assertIsNone(tendon.Model.from_toml(ROOT / "models/thesis/pdm.toml").length_unit_m)
        self.assertEqual(s.torques, {t["joint"]: t["torque"] for t in d["torques"]})
        # Converged means balanced: at every free node the element forces and the load sum
        # to zero (re-derived from the positions and forces, not from the solver's residual).
        doc = tomllib_load(ROOT / "models/thesis/pdm_anatomical.toml")
        ends = {e["id"]: (e["from"], e["to"]) for e in doc["element"]}
        index = {n: i for i, n in enumerate(m.node_ids)}
        total = np.zeros((len(m.node_ids), 2))
        for load in doc.get("load", []):
            total[index[load["node"]]] += [load.get("fx", 0.0), load.get("fy", 0.0)]
        for e, f in zip(m.element_ids, s.forces):
            a, b = index[ends[e][0]], index[ends[e][1]]
            d_ab = s.positions[b] - s.positions[a]
            n = d_ab / np.linalg.norm(d_ab)
            total[a] += f * n
            total[b] -= f * n
        fixed = {n["id"] for n in doc["node"] if n.get("fixed")}
        for i, node in enumerate(m.node_ids):
            if node not in fixed:
                self.assertLess(np.abs(total[i]).max(), 1e-9 * 100, node)


def tomllib_load(path):
    """A model file's tables (tomllib from Python 3.11; the venv's Python is 3.11)."""
    import tomllib

    with open(path, "rb") as f:
        return tomllib.load(f)


class SweepAgreesWithTheBatch(unittest.TestCase):
    def test_a_sweep_is_the_command_lines_batch_row_by_row(self):
        """Model.sweep and `tendon solve --postures` take the same warm-started path: the
        same forces, torques, iterations to the last bit."""
        path = ROOT / "models/thesis/pdm_anatomical.toml"
        m = tendon.Model.from_toml(path)
        degrees = np.column_stack([np.linspace(-30, 60, 31), np.tile([-30.0, 0.0, 60.0], 11)[:31]])
        table = pathlib.Path(self.id().replace(".", "_") + ".csv")
        postures = ROOT / "target" / table
        postures.write_text("toe1_mtp,toe2_mtp\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in degrees))
        rows = list(csv.DictReader(io.StringIO(cli("solve", path, "--postures", postures))))
        sw = m.sweep(np.radians(degrees))
        self.assertEqual(len(sw), len(rows))
        for k, row in enumerate(rows):
            self.assertEqual(row["converged"] == "true", bool(sw.converged[k]))
            self.assertEqual(int(row["iterations"]), int(sw.iterations[k]))
            for i, e in enumerate(m.element_ids):
                self.assertEqual(float(row[f"force_{e}"]), sw.forces[k, i], (k, e))
            for i, j in enumerate(m.joint_ids):
                self.assertEqual(float(row[f"torque_{j}"]), sw.torques[k, i], (k, j))

    def test_a_sweeps_slack_and_joint_reactions_are_tendon_solves(self):
        """Sweep.slack and Sweep.joint_reactions row by row against `tendon solve --angle`'s
        JSON (its elements' slack, its reactions at the joints' nodes), at postures where
        each toe's tendon goes slack."""
        path = ROOT / "models/thesis/pdm_anatomical.toml"
        m = tendon.Model.from_toml(path)
        nodes = {j["id"]: j["node"] for j in tomllib_joints(path)}
        degrees = [(-30.0, 60.0), (0.0, 0.0), (60.0, -30.0), (45.0, 0.0)]
        slack_seen = set()
        for a, b in degrees:
            # A sweep of one row starts cold, as `tendon solve` does: the same path.
            sw, k = m.sweep(np.radians([[a, b]])), 0
            want = json.loads(cli("solve", path, "--angle", f"toe1_mtp={a}", "--angle", f"toe2_mtp={b}"))
            scale = max(abs(e["force"]) for e in want["elements"])
            self.assertEqual(sw.slack[k].tolist(), [e["slack"] for e in want["elements"]], (a, b))
            slack_seen |= {e["id"] for e in want["elements"] if e["slack"]}
            reactions = {r["node"]: (r["fx"], r["fy"]) for r in want["reactions"]}
            for i, j in enumerate(m.joint_ids):
                np.testing.assert_allclose(sw.joint_reactions[k, i], reactions[nodes[j]], atol=1e-9 * scale, err_msg=f"{a},{b} {j}")
        self.assertTrue({"tendon1b", "tendon2b"} <= slack_seen, slack_seen)

    def test_a_row_without_equilibrium_is_flagged_not_raised(self):
        """A node with nothing holding it (a load on a free end): every row says so."""
        m = tendon.Model.from_str(
            '[[node]]\nid = "a"\nx = 0.0\ny = 0.0\n[[node]]\nid = "b"\nx = 1.0\ny = 0.0\n'
            '[[element]]\nid = "t"\nfrom = "a"\nto = "b"\nkind = "tendon"\nstiffness = 10.0\n'
            '[[load]]\nnode = "b"\nfx = 1.0\n'
        )
        sw = m.sweep(np.zeros((3, 0)))
        self.assertEqual(sw.converged.tolist(), [False] * 3)
        with self.assertRaises(tendon.NotConverged) as caught:
            m.solve()
        self.assertFalse(caught.exception.solution.converged)
        self.assertIn("no equilibrium", str(caught.exception))


class ThesisSweepAgreesWithTheCommandLine(unittest.TestCase):
    def test_both_networks_default_and_with_a_table_and_scale(self):
        table = ROOT / "models/thesis/muscle_illustrative.csv"
        rows = np.loadtxt(table, delimiter=",", skiprows=1)
        for network, kwargs, args in [
            ("pdm", {}, []),
            ("parallel", {}, []),
            ("pdm", {"muscle_table": str(table), "scale": 0.8}, ["--muscle-csv", table, "--scale", "0.8"]),
            ("parallel", {"muscle_table": rows}, ["--muscle-csv", table]),
        ]:
            out = ROOT / "target" / f"py_thesis_{network}.csv"
            cli("thesis-sweep", "--network", network, "--out", out, *args)
            want = np.loadtxt(out, delimiter=",", skiprows=1)
            got = tendon.thesis_sweep(network, **kwargs)
            self.assertEqual(got.shape, (300, 5))
            np.testing.assert_array_equal(got, want, err_msg=f"{network} {kwargs}")


class NarrowMuscleTablesWarn(unittest.TestCase):
    def test_a_table_narrower_than_the_sweep_warns_and_is_used(self):
        """Rows -10…20°: a UserWarning naming the span and the negative extrapolation (SciPy's
        PchipInterpolator of these rows: -20.0 at 40°); the sweep runs."""
        rows = np.array([[-10, 60.0], [0, 80.0], [10, 70.0], [20, 40.0]])
        with self.assertWarnsRegex(UserWarning, "spans -10…20°.*falls to -20.000 at 40.0°"):
            got = tendon.thesis_sweep("parallel", muscle_table=rows)
        self.assertEqual(got.shape, (300, 5))


class WithValuesIsTheFileEditedByHand(unittest.TestCase):
    def test_a_changed_number_solves_as_the_edited_file_and_the_original_stays(self):
        path = ROOT / "models/thesis/pdm.toml"
        text = path.read_text()
        m = tendon.Model.from_toml(path)
        before = m.solve().to_dict()
        edited = m.with_values({"element.implant.stiffness": 4000.0, "load.node0.fy": -80})
        by_hand = tendon.Model.from_str(
            text.replace("stiffness = 5000.0", "stiffness = 4000.0").replace("fy = -100.0", "fy = -80.0")
        )
        self.assertEqual(edited.solve().to_dict(), by_hand.solve().to_dict())
        self.assertEqual(m.solve().to_dict(), before)

    def test_each_refusal_names_what_is_wrong_and_changes_nothing(self):
        m = tendon.Model.from_toml(ROOT / "models/thesis/pdm_anatomical.toml")
        before = m.solve().to_dict()
        for call, says in [
            (lambda: m.with_values({"element.implant.stiffness": -1.0}), "must be > 0"),
            (lambda: m.with_values({"element.implant.stiffness": float("nan")}), "not a finite number"),
            (lambda: m.with_values({"element.nope.stiffness": 1.0}), 'no element with id "nope"'),
            (lambda: m.with_values({"element.implant.stiffness": "stiff"}), "not a number"),
            (lambda: m.solve({"toe3_mtp": 0.1}), 'no "toe3_mtp" (the model\'s: toe1_mtp, toe2_mtp)'),
            (lambda: m.solve({"toe1_mtp": float("inf")}), "outside"),
            (lambda: m.solve({"toe1_mtp": 4.0}), "angle = 4 rad is outside"),
            (lambda: m.sweep(np.zeros(2)), "(k × 2) array"),
            (lambda: m.sweep(np.zeros((4, 3))), "got shape [4, 3]"),
            (lambda: m.sweep([[0.0, float("nan")]]), "sweep row 0"),
            (lambda: m.sweep([["a", "b"]]), "no array of numbers"),
            (lambda: tendon.Model.from_str("[[node]]\nid = 0\nx = 0.0\ny = 0.0\nwidth = 3\n"), "<string>:5"),
            (lambda: tendon.Model.from_toml(ROOT / "no" / "such.toml"), "such.toml"),
            (lambda: tendon.thesis_sweep("tripod"), '"parallel" or "pdm"'),
            (lambda: tendon.thesis_sweep("pdm", scale=-1.0), "positive"),
            (lambda: tendon.thesis_sweep("pdm", muscle_table=np.zeros((3, 3))), "(n × 2)"),
            (lambda: tendon.thesis_sweep("pdm", muscle_table=[[0, 1], [0, 2]]), "muscle_table"),
            (lambda: m.solve({"toe1_mtp": True}), "not the bool True"),
            (lambda: m.with_values({"element.implant.stiffness": True}), "not the bool True"),
            (lambda: m.solve({"toe1_mtp": 0.1, "toe2_mtp": 0.1, "toe1_mtp ": 0.2}), 'no "toe1_mtp "'),
            (lambda: m.sweep(np.zeros((2, 2), dtype=complex)), "complex numbers"),
            (lambda: m.with_values({"solver.max_iterations": 2.5}), "2.5"),
        ]:
            with self.assertRaises(ValueError) as caught:
                call()
            self.assertIn(says, str(caught.exception))
        self.assertEqual(m.solve().to_dict(), before)

    def test_mappings_numpy_ids_and_counts_are_taken(self):
        """Any mapping, NumPy integers and floats, and a whole number for a count."""
        import types

        m = tendon.Model.from_toml(ROOT / "models/thesis/pdm_anatomical.toml")
        want = m.solve({"toe1_mtp": 0.25}).to_dict()
        self.assertEqual(m.solve(types.MappingProxyType({"toe1_mtp": np.float64(0.25)})).to_dict(), want)
        numbered = tendon.Model.from_str(
            "[[node]]\nid = 0\nx = 0.0\ny = -5.0\n[[node]]\nid = 1\nx = 0.0\ny = 0.0\nfixed = true\n"
            '[[element]]\nid = 7\nfrom = 0\nto = 1\nkind = "tendon"\nstiffness = 200.0\n'
            "[[load]]\nnode = 0\nfy = -50.0\n"
        )
        self.assertEqual(
            numbered.with_values({"element.7.stiffness": 250}).solve().to_dict(),
            numbered.with_values({f"element.{np.int64(7)}.stiffness": np.int64(250)}).solve().to_dict(),
        )
        few = m.with_values({"solver.max_iterations": 2})
        self.assertFalse(few.solve({"toe1_mtp": 1.0}, check=False).converged)
        # A torque of exactly zero is +0.0 in a sweep, as in the report and the CLI's rows.
        sw = m.sweep(np.radians([[-30.0, 0.0]]))
        self.assertTrue(all(math.copysign(1.0, t) > 0 for t in sw.torques[sw.torques == 0.0]))


class SimulatorSteps(unittest.TestCase):
    def setUp(self):
        self.model = tendon.Model.from_toml(ROOT / "models/muscle/ecrl_to_two_tendons.toml")

    def test_a_state_restores_the_trajectory_bit_for_bit(self):
        sim = tendon.Simulator(self.model)
        muscle = self.model.element_ids[0]
        sim.set_stimulation(muscle, 6.0, 300.0, 40.0)
        for k in range(5):
            sim.set_joint_angles({self.model.joint_ids[0]: 0.05 * k})
            sim.step(0.02)
        saved = sim.state()
        ahead = []
        for k in range(5):
            sim.step(0.02)
            ahead.append((sim.time, sim.forces.tolist(), sim.torques))
        sim.set_state(saved)
        for k in range(5):
            sim.step(0.02)
            self.assertEqual((sim.time, sim.forces.tolist(), sim.torques), ahead[k])
        other = tendon.Simulator(self.model)
        other.set_state(saved)
        self.assertEqual(other.state(), saved)

    def test_refusals_raise_and_change_nothing(self):
        sim = tendon.Simulator(self.model)
        sim.step(0.01)
        saved = sim.state()
        muscle = self.model.element_ids[0]
        for call, kind, says in [
            (lambda: sim.step(-1.0), ValueError, "dt"),
            (lambda: sim.set_excitation(muscle, 1.5), ValueError, "excitation"),
            (lambda: sim.set_excitation("nope", 0.5), ValueError, 'no "nope"'),
            (lambda: sim.set_stimulation(muscle, 250.0, 300.0, 40.0), ValueError, "outside [0, 200]"),
            (lambda: sim.set_joint_angles({self.model.joint_ids[0]: 0.1, "x": 0.2}), ValueError, 'no "x"'),
            (lambda: sim.set_joint_angles({j: a for j, a in zip(self.model.joint_ids, [0.1, 99.0])}), ValueError, "outside"),
            (lambda: sim.set_state(b"\x00" * 10), ValueError, ""),
        ]:
            with self.assertRaises(kind) as caught:
                call()
            self.assertIn(says, str(caught.exception))
        self.assertEqual(sim.state(), saved)

    def test_no_equilibrium_raises_not_converged_whose_solution_is_none(self):
        """A simulator of a model with no equilibrium (a load on a free end) raises
        NotConverged, and its `solution` is None (a Simulator keeps its state)."""
        m = tendon.Model.from_str(
            '[[node]]\nid = "a"\nx = 0.0\ny = 0.0\n[[node]]\nid = "b"\nx = 1.0\ny = 0.0\n'
            '[[element]]\nid = "t"\nfrom = "a"\nto = "b"\nkind = "tendon"\nstiffness = 10.0\n'
            '[[load]]\nnode = "b"\nfx = 1.0\n'
        )
        with self.assertRaises(tendon.NotConverged) as caught:
            tendon.Simulator(m)
        self.assertIsNone(caught.exception.solution)

    def test_the_budget_of_fiber_sub_steps_is_a_keyword_refused_beyond_its_range(self):
        """`max_fiber_substeps` bounds a step's equilibrium solves (1 to 64, as in C): a
        20 ms step after an excitation jump differs with one solve from the default's
        sub-steps, and 0 or 65 are refused by name."""
        muscle = self.model.element_ids[0]
        forces = []
        for budget in (None, 1):
            kw = {} if budget is None else {"max_fiber_substeps": budget}
            sim = tendon.Simulator(self.model, **kw)
            sim.set_excitation(muscle, 1.0)
            sim.step(0.02)
            forces.append(sim.forces[0])
        self.assertGreater(abs(forces[0] - forces[1]), 1e-3)
        for bad in (0, 65):
            with self.assertRaises(ValueError) as caught:
                tendon.Simulator(self.model, max_fiber_substeps=bad)
            self.assertIn(f"max_fiber_substeps = {bad} is outside [1, 64]", str(caught.exception))

    def test_the_work_budget_refuses_a_step_it_cannot_pay_for_and_changes_nothing(self):
        """`max_work` bounds what a call may spend (units: evaluations, factorisations,
        sub-steps): after an excitation jump a 20 ms step needs more than one unit, so it
        raises `NotConverged` naming the budget with the state unchanged; with the budget
        raised it is taken, spending no more than it; 0 is refused by name."""
        muscle = self.model.element_ids[0]
        sim = tendon.Simulator(self.model, max_work=50)
        self.assertEqual(sim.max_work, 50)
        sim.max_work = 1
        sim.set_excitation(muscle, 1.0)
        before = sim.state()
        with self.assertRaises(tendon.NotConverged) as caught:
            sim.step(0.02)
        self.assertIn("max_work = 1 units", str(caught.exception))
        self.assertEqual(sim.state(), before)
        sim.max_work = 40
        sim.step(0.02)
        self.assertTrue(1 < sim.work <= 40, sim.work)
        self.assertEqual(sim.time, 0.02)
        with self.assertRaises(ValueError) as caught:
            sim.max_work = 0
        self.assertIn("solver.max_work = 0", str(caught.exception))
        with self.assertRaises(ValueError):
            tendon.Simulator(self.model, max_work=0)

    def test_the_initial_equilibrium_is_the_solve_at_the_drawn_posture(self):
        """At time 0 the simulator holds the model's static equilibrium: its forces are
        `tendon solve`'s (the same model, its muscles at their file activation)."""
        sim = tendon.Simulator(self.model, force_velocity=False)
        want = json.loads(cli("solve", ROOT / "models/muscle/ecrl_to_two_tendons.toml"))
        np.testing.assert_allclose(sim.forces, [e["force"] for e in want["elements"]], rtol=1e-9, atol=1e-9)


if __name__ == "__main__":
    unittest.main()
