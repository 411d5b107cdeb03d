"""Independent reference for the human models (models/human/) and `tendon grasp`: the
equilibrium of a model file at given finger postures, found as the root of the force
balance at the free nodes with SciPy, with every element force from OpenSim 4 itself:

- a `curve = "thelen2003"` tendon: OpenSim's Thelen2003Muscle tendon force at that length
  (its tendon strain, the fibres set so the tendon has the wanted length);
- a `kind = "muscle"` unit with `tendon_slack_length`: OpenSim's isometric equilibrium of
  the whole muscle-tendon unit (equilibrateMuscles) at that length, tabulated over the
  lengths the posture can reach and interpolated by a cubic spline;
- a linear tendon or strut: k (l - L0), tension only for a tendon.

Joints are placed from anatomy, not from the file's `direction`: a flexor's flexion
shortens its tendon's path by moment arm x angle, so the tip moves that far back along
the tendon (towards the tendon's far end, as drawn); an extensor's moves away.

Usage: python grasp_balance.py MODEL.toml POSTURES.json OUT.json
POSTURES: [{"joint id": degrees, ...}, ...]; OUT: [{"forces": {element id: N},
"converged": bool, "residual": N}, ...] in the same order.
"""
import json
import math
import sys
import tomllib

import numpy as np
import opensim as osim
from scipy.interpolate import CubicSpline
from scipy.optimize import least_squares


def one_muscle(fmax, lopt, lts, length, pennation=0.0):
    model = osim.Model()
    g = model.getGround()
    mus = osim.Thelen2003Muscle("m", fmax, lopt, lts, pennation)
    mus.addNewPathPoint("origin", g, osim.Vec3(0, 0, 0))
    mus.addNewPathPoint("insertion", g, osim.Vec3(length, 0, 0))
    model.addForce(mus)
    return model, mus, model.initSystem()


class ThelenTendon:
    """OpenSim's tendon curve: a unit whose fibres (pennation 0) take up the rest of a
    fixed path, so the tendon length is path - fibre length."""

    def __init__(self, fmax, slack):
        self.path = 3.0 * slack
        self.model, self.mus, self.state = one_muscle(fmax, slack, slack, self.path)

    def __call__(self, length):
        self.mus.setActivation(self.state, 0.01)
        self.mus.setFiberLength(self.state, self.path - length)
        self.model.realizeDynamics(self.state)
        return self.mus.getTendonForce(self.state)


class MuscleTendonUnit:
    """OpenSim's isometric equilibrium force of a whole unit, as a spline of its length."""

    def __init__(self, fmax, lopt, lts, pennation, activation, lo, hi):
        grid = np.linspace(lo, hi, 161)
        force = []
        for L in grid:
            model, mus, s = one_muscle(fmax, lopt, lts, L, pennation)
            mus.setActivation(s, activation)
            model.equilibrateMuscles(s)
            model.realizeDynamics(s)
            force.append(mus.getTendonForce(s))
        self.spline = CubicSpline(grid, force)
        self.lo, self.hi = lo, hi

    def __call__(self, length):
        # Outside the table (only on a solver's trial step) the spline's extrapolation;
        # the answer's lengths are checked against the table in `main`.
        return float(self.spline(length))

    def covers(self, length):
        return self.lo <= length <= self.hi


def main(model_path, postures_path, out_path):
    m = tomllib.load(open(model_path, "rb"))
    ids = [n["id"] for n in m["node"]]
    index = {i: k for k, i in enumerate(ids)}
    p0 = np.array([[float(n["x"]), float(n["y"])] for n in m["node"]])
    fixed = np.array([bool(n.get("fixed", False)) for n in m["node"]])
    free = np.where(~fixed)[0]
    elements = []
    for e in m["element"]:
        a, b = index[e["from"]], index[e["to"]]
        drawn = float(np.linalg.norm(p0[b] - p0[a]))
        if e["kind"] == "muscle":
            lo, hi = 0.8 * drawn, 1.05 * drawn
            law = MuscleTendonUnit(e["max_isometric_force"], e["optimal_fiber_length"], e["tendon_slack_length"],
                                   e.get("pennation_angle_at_optimal", 0.0), e["activation"], lo, hi)
        elif e.get("curve") == "thelen2003":
            law = ThelenTendon(e["max_isometric_force"], e["slack_length"])
        else:
            k, rest, tension_only = e["stiffness"], e.get("slack_length", drawn), e["kind"] == "tendon"
            law = (lambda l, k=k, rest=rest, t=tension_only: max(k * (l - rest), 0.0) if t else k * (l - rest))
        elements.append((e["id"], a, b, law))
    # Each joint's tip motion per radian, from anatomy (see the module doc).
    joints = {}
    for j in m.get("joint", []):
        node = index[j["node"]]
        far = [b if a == node else a for _, a, b, _ in elements if node in (a, b)]
        u = p0[far[0]] - p0[node]
        u /= np.linalg.norm(u)  # from the tip back along its tendon
        sign = 1.0 if j["action"] == "flexor" else -1.0
        joints[j["id"]] = (node, sign * j["moment_arm"] * u)

    results = []
    warm = p0[free].ravel()
    for posture in json.load(open(postures_path)):
        p_held = p0.copy()
        for jid, deg in posture.items():
            node, per_rad = joints[jid]
            p_held[node] = p0[node] + per_rad * math.radians(deg)

        def forces(z):
            p = p_held.copy()
            p[free] = z.reshape(-1, 2)
            out = np.zeros_like(p)
            tension, inside = {}, True
            for eid, a, b, law in elements:
                d = p[b] - p[a]
                l = float(np.hypot(*d))
                t = law(l)
                tension[eid] = t
                inside &= getattr(law, "covers", lambda _: True)(l)
                out[a] += t * d / l
                out[b] -= t * d / l
            return out, tension, inside

        scale = 100.0
        sol = least_squares(lambda z: forces(z)[0][free].ravel() / scale, warm, method="trf", x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=20000)
        r, tension, inside = forces(sol.x)
        residual = float(np.abs(r[free]).max())
        largest = max(abs(t) for t in tension.values())
        results.append({"forces": tension, "residual": residual, "converged": bool(inside and residual <= 1e-7 * largest)})
        warm = sol.x
    json.dump(results, open(out_path, "w"))


if __name__ == "__main__":
    main(*sys.argv[1:4])
