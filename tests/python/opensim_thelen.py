"""Reference values from OpenSim itself (the `opensim` package from PyPI) for
tendon-core's Thelen 2003 muscle: curves on a model state, the isometric equilibrium
(`equilibrateMuscles`, i.e. computeInitialFiberEquilibrium), and the activation
derivative.

Usage: python opensim_thelen.py QUERIES.json OUT.json
QUERIES: {"curves": [{"muscle": M, "mtu_length": L, "fiber_length": l, "activation": a}],
          "equilibria": [{"muscle": M, "mtu_length": L, "activation": a}],
          "activation": [{"activation": a, "excitation": u}],
          "forward": [{"muscle": M, "mtu_length": L, "a0": a, "excitation": u, "times": [t]}]}
M = {"fmax", "lopt", "lts", "pennation"}.
"""
import json
import math
import sys

import opensim as osim

# The Manager logs every integrate() call at info level: hundreds of calls per query.
osim.Logger.setLevelString("warn")


def build(m, length):
    model = osim.Model()
    g = model.getGround()
    mus = osim.Thelen2003Muscle("m", m["fmax"], m["lopt"], m["lts"], m["pennation"])
    mus.addNewPathPoint("origin", g, osim.Vec3(0, 0, 0))
    mus.addNewPathPoint("insertion", g, osim.Vec3(length, 0, 0))
    model.addForce(mus)
    state = model.initSystem()
    return model, mus, state


def forward(f):
    """Forward dynamics of one muscle-tendon unit: equilibrate at activation a0, then
    excitation u (a PrescribedController) from t = 0, integrated by OpenSim's Manager (its
    fiber-length and activation states) to tight accuracy. The unit is held at
    `mtu_length`, or with "motion": {"amplitude": A, "frequency": f} its insertion slides
    (a prescribed SliderJoint coordinate) so that its length is L + A (1 - cos 2 pi f t):
    at rest at t = 0, as the equilibrium there assumes."""
    m = f["muscle"]
    model = osim.Model()
    g = model.getGround()
    mus = osim.Thelen2003Muscle("m", m["fmax"], m["lopt"], m["lts"], m["pennation"])
    mus.addNewPathPoint("origin", g, osim.Vec3(0, 0, 0))
    motion = f.get("motion")
    if motion is None:
        mus.addNewPathPoint("insertion", g, osim.Vec3(f["mtu_length"], 0, 0))
    else:
        body = osim.Body("slider", 1.0, osim.Vec3(0), osim.Inertia(1e-3, 1e-3, 1e-3))
        joint = osim.SliderJoint("slide", g, osim.Vec3(0), osim.Vec3(0), body, osim.Vec3(0), osim.Vec3(0))
        model.addBody(body)
        model.addJoint(joint)
        coord = joint.updCoordinate()
        amp, omega = motion["amplitude"], 2.0 * math.pi * motion["frequency"]
        coord.setDefaultValue(f["mtu_length"])
        coord.setRangeMin(-10.0)
        coord.setRangeMax(10.0)
        coord.setPrescribedFunction(osim.Sine(-amp, omega, math.pi / 2, f["mtu_length"] + amp))
        coord.setDefaultIsPrescribed(True)
        mus.addNewPathPoint("insertion", body, osim.Vec3(0, 0, 0))
    model.addForce(mus)
    ctrl = osim.PrescribedController()
    ctrl.addActuator(mus)
    ctrl.prescribeControlForActuator("m", osim.Constant(f["excitation"]))
    model.addController(ctrl)
    state = model.initSystem()
    mus.setActivation(state, f["a0"])
    model.equilibrateMuscles(state)
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(1e-10)
    state.setTime(0.0)
    manager.initialize(state)
    rows = []
    for t in f["times"]:
        state = manager.integrate(t)
        model.realizeDynamics(state)
        rows.append({"time": state.getTime(), "tendon_force": mus.getTendonForce(state),
                     "mtu_length": mus.getLength(state),
                     "fiber_length": mus.getFiberLength(state), "activation": mus.getActivation(state)})
    return rows


def main(qpath, opath):
    q = json.load(open(qpath))
    out = {"curves": [], "equilibria": [], "activation": []}
    for c in q.get("curves", []):
        model, mus, s = build(c["muscle"], c["mtu_length"])
        mus.setActivation(s, c["activation"])
        mus.setFiberLength(s, c["fiber_length"])
        model.realizeDynamics(s)
        out["curves"].append({
            "fal": mus.getActiveForceLengthMultiplier(s),
            "fpe": mus.getPassiveForceMultiplier(s),
            "tendon_strain": mus.getTendonStrain(s),
            "tendon_force": mus.getTendonForce(s),
            "pennation": mus.getPennationAngle(s),
            # Away from equilibrium the fiber moves: OpenSim inverts the force-velocity
            # curve (calcdlceN) for the velocity that balances the tendon force.
            "norm_fiber_velocity": mus.getNormalizedFiberVelocity(s),
            "fv": mus.getForceVelocityMultiplier(s),
            "activation": mus.getActivation(s),
        })
    for e in q.get("equilibria", []):
        model, mus, s = build(e["muscle"], e["mtu_length"])
        mus.setActivation(s, e["activation"])
        try:
            model.equilibrateMuscles(s)
            model.realizeDynamics(s)
            out["equilibria"].append({"ok": True, "fiber_length": mus.getFiberLength(s), "tendon_force": mus.getTendonForce(s),
                                      "pennation": mus.getPennationAngle(s), "fiber_velocity": mus.getFiberVelocity(s)})
        except Exception as ex:  # OpenSim throws when it finds no equilibrium
            out["equilibria"].append({"ok": False, "error": str(ex)[:200]})
    if q.get("activation"):
        model, mus, s = build({"fmax": 100.0, "lopt": 0.1, "lts": 0.2, "pennation": 0.0}, 0.3)
        for a in q["activation"]:
            mus.setActivation(s, a["activation"])
            model.realizeVelocity(s)
            ctrl = model.getControls(s)
            ctrl.set(0, a["excitation"])
            model.setControls(s, ctrl)
            model.realizeAcceleration(s)
            out["activation"].append({"derivative": mus.getStateVariableDerivativeValue(s, "activation")})
    out["forward"] = [forward(f) for f in q.get("forward", [])]
    json.dump(out, open(opath, "w"))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
