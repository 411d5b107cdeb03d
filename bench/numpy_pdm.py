"""A numpy port of the seed's appendix F.2.2 (the PDM network), timed per posture over the
same 300 postures as `tendon thesis-sweep --network pdm` (Toe2 poses 2, 2.25, 4; muscle
lengths linspace(0, 2, 100)). Each posture is the appendix's two passes: element matrices
from atan2d/cosd/sind, assembly, pinv of the free 8x8 block, geometry update, reaction.
Usage: python numpy_pdm.py [--repeat N]  -> JSON {"ns_per_posture", "postures", "checksum"}
"""
import json
import sys
import time

import numpy as np


def element(theta_deg, k, sign):
    c, s = np.cos(np.radians(theta_deg)), np.sin(np.radians(theta_deg))
    m = np.array([[c * c, c * s], [c * s, s * s]])
    M = np.tile(m, (2, 2))
    neg = sign * np.array([[1, 1, -1, -1], [1, 1, -1, -1], [-1, -1, 1, 1], [-1, -1, 1, 1]])
    return k * M * neg


def assemble(K):
    G = np.zeros((12, 12))
    # (element, node from, node to) as in the appendix's block layout.
    for e, (a, b) in enumerate([(0, 1), (1, 2), (1, 3), (2, 3), (2, 4), (3, 5)]):
        ia, ib = slice(2 * a, 2 * a + 2), slice(2 * b, 2 * b + 2)
        G[ia, ia] += K[e][0:2, 0:2]
        G[ia, ib] += K[e][0:2, 2:4]
        G[ib, ia] += K[e][2:4, 0:2]
        G[ib, ib] += K[e][2:4, 2:4]
    return G


def angles(p):
    d = lambda a, b: np.degrees(np.arctan2(p[b][1] - p[a][1], p[b][0] - p[a][0]))
    return [d(0, 1), d(1, 2), d(1, 3), d(2, 3), d(2, 4), d(3, 5)]


def posture(n, pp, force):
    L = np.linspace(0, 2, 100)[n]
    P_T1 = np.linspace(2, 6, 100)[n]
    P_I2 = np.flip(np.linspace(0, 1, 100))[n]
    del_tri = np.linspace(-2, 2, 100)[n]
    k0 = 300 + np.linspace(0, 600, 100)[n]
    k1 = 300 + np.linspace(0, 600, 100)[n]
    k2 = 300 + [-100, -75, 100][pp]
    p = [np.array(v) for v in ([0, -5 - L], [0, P_I2], [-0.5, 0.5 + del_tri], [0.5, 0.5 + P_I2], [-0.5, P_T1], [0.5, [2, 2.25, 4][pp]])]
    k = [k0, 900, 900, 5000, k1, k2]
    G = assemble([element(t, kk, 1.0) for t, kk in zip(angles(p), k)])
    F = np.zeros(12)
    F[1] = -force
    X = np.zeros(12)
    X[0:8] = np.linalg.pinv(G[0:8, 0:8]) @ F[0:8]
    q = [p[i] + X[2 * i:2 * i + 2] for i in range(6)]
    Gp = assemble([element(t, kk, 1.0) for t, kk in zip(angles(q), k)])
    F34 = Gp[8:12, 0:8] @ X[0:8]
    return np.hypot(F34[0], F34[1]), np.hypot(F34[2], F34[3])


def check(octave_csv, table, scale):
    """The port against Octave running the appendix code (same muscle force, via pchip)."""
    from scipy.interpolate import PchipInterpolator
    t = np.loadtxt(table, delimiter=",", skiprows=1)
    curve = PchipInterpolator(t[:, 0], t[:, 1])
    ref = np.loadtxt(octave_csv, delimiter=",", skiprows=1)
    worst = 0.0
    for row in ref:
        n, pp = int(row[0]), [2.0, 2.25, 4.0].index(row[2])
        force = scale * float(curve(-30 + 45 * np.linspace(0, 2, 100)[n]))
        a, b = posture(n, pp, force)
        big = max(abs(ref[:, 3]).max(), abs(ref[:, 4]).max())
        worst = max(worst, abs(a - row[3]) / max(abs(row[3]), 1e-3 * big), abs(b - row[4]) / max(abs(row[4]), 1e-3 * big))
    print(json.dumps({"worst_relative_difference_from_octave": worst}))
    return worst


def main():
    if "--check" in sys.argv:
        i = sys.argv.index("--check")
        sys.exit(0 if check(sys.argv[i + 1], sys.argv[i + 2], float(sys.argv[i + 3])) < 1e-6 else 1)
    repeat = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 3
    best = float("inf")
    checksum = 0.0
    for _ in range(repeat):
        t = time.perf_counter()
        checksum = 0.0
        for pp in range(3):
            for n in range(100):
                a, b = posture(n, pp, 100.0 * (1.0 + 0.01 * n))
                checksum += a + b
        best = min(best, time.perf_counter() - t)
    print(json.dumps({"ns_per_posture": best * 1e9 / 300, "postures": 300, "checksum": checksum}))


if __name__ == "__main__":
    main()
