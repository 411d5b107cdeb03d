"""Writes ecrl_fdp_coupled.toml and ecrl_fdp_pdm.toml (run: python3 make_models.py).
The geometry is computed here so that every slack length is exactly its drawn length.

Options (for the closed-form tests, which build limiting variants): --apex1/--apex2 (apex
offsets, m), --strut-k/--connector-k (N/m), --fdp-length (m), --linear-fdp k1,k2,k3,k4
(linear FDP tendons of these stiffnesses instead of the Thelen curve), --out-dir."""
import argparse
import math
import os

ap = argparse.ArgumentParser()
ap.add_argument("--apex1", type=float, default=0.008)
ap.add_argument("--apex2", type=float, default=0.004)
ap.add_argument("--strut-k", type=float, default=1e6)
ap.add_argument("--connector-k", type=float, default=1e5)
ap.add_argument("--fdp-length", type=float, default=0.18)
ap.add_argument("--linear-fdp", type=str, default=None)
ap.add_argument("--out-dir", default=os.path.dirname(os.path.abspath(__file__)))
args = ap.parse_args()
LINEAR = [float(k) for k in args.linear_fdp.split(",")] if args.linear_fdp else None

# Coordinates are centred on the suture (x = 0 there, the ECRL origin at x = -0.305): the
# implant's stiff struts and connectors then sit where f32 resolves positions finest (near
# 0: steps of 1e-9 m rather than 3e-8 m at x = 0.3), which is what the firmware computes in.
ORIGIN = (-0.305, 0.0)    # ECRL origin: the muscle-tendon unit (8.1 + 22.4 cm) from the suture
J = (0.0, 0.0)            # suture
TIPS = [("index", 0.024), ("middle", 0.008), ("ring", -0.008), ("little", -0.024)]
H1, H2 = args.apex1, args.apex2  # apex offsets of the level-1 and level-2 differentials (m)
A = (J[0] + H1, 0.016)    # level-1 strut ends (half length 16 mm)
B = (J[0] + H1, -0.016)
L2X = A[0] + H2           # level-2 strut ends (half length 8 mm), on the finger lines
TX = L2X + args.fdp_length  # fingertip insertions: FDP tendons 18 cm from the tree
KS, KC = args.strut_k, args.connector_k

HEADER = """# ECRL-to-FDP tendon transfer with four FDP tendons (index, middle, ring, little), SI units.
# Written by make_models.py (same folder), which computes the geometry.
#
# Donor muscle: extensor carpi radialis longus, Thelen 2003 with OpenSim defaults and the
# constants of Holzbaur, Murray & Delp 2005 (the OpenSim upper-extremity model): F_max 304.9 N,
# optimal fiber length 8.1 cm, tendon slack length 22.4 cm, pennation 0. It is one
# muscle-tendon element from its fixed origin to the suture node, fully activated.
#
# Distal FDP tendons (suture or implant -> fingertip insertion): Thelen 2003 tendon curve;
# force scale 76.225 N each (a quarter of ECRL's F_max: a modelling assumption, the four
# tendons share the donor's force) and slack length = their drawn length (taut and
# stress-free with every MCP at 0 deg).
#
# Joints: one flexion joint per finger at its fingertip node, moment arm 10 mm (the FDP's
# flexion moment arm about the MCP is about 1 cm: Brand & Hollister, Clinical Mechanics of
# the Hand, 1999; one representative value for all four). The FDP is a FLEXOR: flexing a
# finger shortens its tendon's path by moment arm x angle, taken up proximally, so the tip
# node moves back along its tendon, towards the suture or the implant (-x); a finger that
# closes further than the others slackens its tendon. Fingertips 16 mm apart in y.
#
# Geometry is illustrative (planar); lengths in metres, forces in N, torques in N*m.
"""


def dist(a, b):
    return math.hypot(b[0] - a[0], b[1] - a[1])


def node(i, p, fixed=False, comment=None):
    c = f"  # {comment}" if comment else ""
    return f'[[node]]\nid = "{i}"{c}\nx = {p[0]!r}\ny = {p[1]!r}\n' + ("fixed = true\n" if fixed else "") + "\n"


def muscle():
    return ('[[element]]\nid = "ecrl"\nfrom = "origin"\nto = "suture"\nkind = "muscle"\nmodel = "thelen2003"\n'
            'max_isometric_force = 304.9\noptimal_fiber_length = 0.081\ntendon_slack_length = 0.224\nactivation = 1.0\n\n')


def fdp(i, a, b, pa, pb):
    if LINEAR:
        k = LINEAR[[n for n, _ in TIPS].index(i[4:])]
        return linear(i, a, b, pa, pb, "tendon", k, "linear FDP tendon (closed-form test variant)")
    return (f'[[element]]\nid = "{i}"\nfrom = "{a}"\nto = "{b}"\nkind = "tendon"\ncurve = "thelen2003"\n'
            f'max_isometric_force = 76.225\nslack_length = {dist(pa, pb)!r}\n\n')


def linear(i, a, b, pa, pb, kind, k, comment):
    return (f'[[element]]\nid = "{i}"  # {comment}\nfrom = "{a}"\nto = "{b}"\nkind = "{kind}"\n'
            f'stiffness = {k!r}\nslack_length = {dist(pa, pb)!r}\n\n')


def joints():
    return "".join(f'[[joint]]\nid = "{n}_mcp"\nnode = "tip_{n}"\nmoment_arm = 0.01\naction = "flexor"  # flexion moves the tip back along its tendon\n\n' for n, _ in TIPS)


units = "[units]\nlength = 1.0\n\n"
s = HEADER + """#
# COUPLED: the four FDP tendons sutured together to the ECRL tendon (one suture node), the
# usual side-to-side transfer: a finger blocked by an object keeps its tendon path long
# while the others, closing further, slacken theirs, so the blocked finger takes most of
# the muscle's force (README, `tendon grasp`).

""" + units
s += node("origin", ORIGIN, True, "ECRL origin, fixed")
s += node("suture", J, False, "the suture: the ECRL tendon meets the four FDP tendons")
for n, y in TIPS:
    s += node(f"tip_{n}", (TX, y), True)
s += muscle()
for n, y in TIPS:
    s += fdp(f"fdp_{n}", "suture", f"tip_{n}", J, (TX, y))
s += joints()
open(os.path.join(args.out_dir, "ecrl_fdp_coupled.toml"), "w").write(s.rstrip() + "\n")

L2 = {n: (L2X, y) for n, y in TIPS}
s = HEADER + f"""#
# HIERARCHICAL PDM: a two-level tree of rigid struts between the suture and the four
# tendons (the hierarchical differentials of Homayouni et al. 2015 and Mardula et al. 2015,
# cited in the seed's chapter 4.1), each level built like the seed's PDM (section 4.2.2): a
# strut whose two ends are tied to the node above by two short connectors, so that it can
# rock. Level 1 (strut 32 mm, apex {H1 * 1e3:g} mm proximal) splits index+middle from
# ring+little; level 2 (struts 16 mm, apex {H2 * 1e3:g} mm proximal) splits each pair. A strut
# rocks about its apex, not its middle, so the split stays equal only while it is level:
# tilted by phi, a differential with half length d and apex offset h splits its load in the
# ratio (d cos phi - h sin phi)/(d cos phi + h sin phi) (moment balance about the apex).
# Struts: {KS:g} N/m; connectors (implant cables): {KC:g} N/m, tension only. Implant geometry and
# stiffnesses are illustrative design values, not a published device.

""" + units
s += node("origin", ORIGIN, True, "ECRL origin, fixed")
s += node("suture", J, False, "ECRL tendon end, tied to the level-1 strut")
s += node("l1_radial", A, False, "level-1 strut, index+middle side")
s += node("l1_ulnar", B, False, "level-1 strut, ring+little side")
for n, _ in TIPS:
    s += node(f"l2_{n}", L2[n])
for n, y in TIPS:
    s += node(f"tip_{n}", (TX, y), True)
s += muscle()
s += linear("c1_radial", "suture", "l1_radial", J, A, "tendon", KC, "connector")
s += linear("c1_ulnar", "suture", "l1_ulnar", J, B, "tendon", KC, "connector")
s += linear("strut1", "l1_radial", "l1_ulnar", A, B, "strut", KS, "level-1 strut")
for top, P, pair in (("l1_radial", A, ("index", "middle")), ("l1_ulnar", B, ("ring", "little"))):
    for n in pair:
        s += linear(f"c2_{n}", top, f"l2_{n}", P, L2[n], "tendon", KC, "connector")
    s += linear(f"strut2_{pair[0]}_{pair[1]}", f"l2_{pair[0]}", f"l2_{pair[1]}", L2[pair[0]], L2[pair[1]], "strut", KS, "level-2 strut")
for n, y in TIPS:
    s += fdp(f"fdp_{n}", f"l2_{n}", f"tip_{n}", L2[n], (TX, y))
s += joints()
open(os.path.join(args.out_dir, "ecrl_fdp_pdm.toml"), "w").write(s.rstrip() + "\n")
