"""Independent reference for `tendon solve`: the equilibrium of a model file found by
minimising its total potential energy with SciPy, from a NumPy implementation written
separately from the Rust solver.

    Pi(x) = sum_e U_e(l_e) - sum_n f_n . (x_n - x_n0)
    U_e   = 1/2 k max(l - L0, 0)^2   (tendon, tension only)
          = 1/2 k (l - L0)^2         (strut)

Stage 1: BFGS with the analytic gradient; stage 2: the gradient's root polished by
scipy.optimize.root (Levenberg-Marquardt, finite-difference Jacobian of the gradient).
Usage: python energy_min.py MODEL.toml OUT.json
"""
import json
import sys
import tomllib

import numpy as np
from scipy.optimize import minimize, root


def main(model_path, out_path):
    with open(model_path, "rb") as f:
        m = tomllib.load(f)
    nodes = m["node"]
    ids = [n["id"] for n in nodes]
    index = {i: k for k, i in enumerate(ids)}
    p0 = np.array([[float(n["x"]), float(n["y"])] for n in nodes])
    fixed = np.array([bool(n.get("fixed", False)) for n in nodes])
    free = np.where(~fixed)[0]
    load = np.zeros_like(p0)
    for l in m.get("load", []):
        load[index[l["node"]]] += [float(l.get("fx", 0.0)), float(l.get("fy", 0.0))]
    els = []
    for e in m.get("element", []):
        a, b = index[e["from"]], index[e["to"]]
        rest = float(e["slack_length"]) if "slack_length" in e else float(np.linalg.norm(p0[b] - p0[a]))
        els.append((a, b, float(e["stiffness"]), rest, e["kind"] == "tendon"))

    def positions(z):
        p = p0.copy()
        p[free] = z.reshape(-1, 2)
        return p

    def energy_grad(z):
        p = positions(z)
        pi = -np.sum(load * (p - p0))
        g = -load.copy()
        for a, b, k, rest, tendon in els:
            d = p[b] - p[a]
            l = np.hypot(d[0], d[1])
            ext = l - rest
            if tendon and ext <= 0:
                continue
            pi += 0.5 * k * ext * ext
            t = k * ext
            if l > 0:
                g[b] += t * d / l
                g[a] -= t * d / l
        return pi, g[free].ravel()

    z0 = p0[free].ravel()
    scale = max(1.0, float(np.max(np.abs(p0))))
    r1 = minimize(energy_grad, z0, jac=True, method="BFGS", options={"gtol": 1e-10, "maxiter": 20000})
    r2 = root(lambda z: energy_grad(z)[1], r1.x, method="lm", options={"xtol": 1e-15, "ftol": 1e-15, "maxiter": 20000})
    z = r2.x if np.max(np.abs(energy_grad(r2.x)[1])) <= np.max(np.abs(energy_grad(r1.x)[1])) else r1.x
    pi, g = energy_grad(z)
    p = positions(z)
    forces = []
    for a, b, k, rest, tendon in els:
        ext = np.linalg.norm(p[b] - p[a]) - rest
        forces.append(0.0 if (tendon and ext <= 0) else k * ext)
    fscale = max([abs(f) for f in forces] + [float(np.max(np.abs(load)))])
    # The model's guarantee (models/README.md, "Struts keep their side"): a strut p-q and a
    # node r joined to both its ends by other elements keep the triangle's drawn
    # orientation. The unconstrained minimum found here may break it; the test then knows
    # it is no reference.
    ends = [(index[e["from"]], index[e["to"]], e["kind"]) for e in m.get("element", [])]
    triangles = []
    for s, (sp, sq, kind) in enumerate(ends):
        if kind != "strut":
            continue
        for f, (a, b, _) in enumerate(ends):
            r = b if a == sp and b != sq else (a if b == sp and a != sq else None)
            if f == s or r is None or any(t[2] == r and t[0] == sp for t in triangles):
                continue
            if any(k not in (s, f) and {x, y} == {r, sq} for k, (x, y, _) in enumerate(ends)):
                cross = lambda P: (P[sq][0] - P[sp][0]) * (P[r][1] - P[sp][1]) - (P[sq][1] - P[sp][1]) * (P[r][0] - P[sp][0])
                triangles.append((sp, sq, r, bool(cross(p0) > 0)))
    def orientation(P, t):
        sp, sq, r, ccw = t
        c = (P[sq][0] - P[sp][0]) * (P[r][1] - P[sp][1]) - (P[sq][1] - P[sp][1]) * (P[r][0] - P[sp][0])
        return c > 0 if ccw else c < 0
    inverted = any(not orientation(p, t) for t in triangles)
    json.dump(
        {
            "triangles": triangles,
            "inverted": inverted,
            "positions": p.tolist(),
            "forces": forces,
            "energy": pi,
            "gradient": float(np.max(np.abs(g))) if g.size else 0.0,
            "ok": bool(np.isfinite(pi) and (g.size == 0 or np.max(np.abs(g)) <= 1e-9 * fscale)),
            "scale": scale,
        },
        open(out_path, "w"),
    )


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
