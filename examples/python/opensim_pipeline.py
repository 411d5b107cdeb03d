"""An OpenSim pipeline around the TendonNetwork FMU: an OpenSim model of two fingers (index
and middle, each a body on a pin MCP joint with passive tissue stiffness and damping) whose
joint angles drive the FMU at every step, while the FMU's joint torques act back on the
model through CoordinateActuators. The donor muscle is stimulated by FES from 50 ms on
(5 mA, 500 us, 50 Hz), so the fingers flex against their passive tissue and settle (the
transfer's FDP tendons are flexors: the FMU's torques are flexion torques).

    cargo xtask fmu
    .venv/bin/pip install fmpy opensim
    .venv/bin/python examples/python/opensim_pipeline.py [--fmu ...] [--out out/opensim_pipeline.csv] [--check]

With --check it asserts that both fingers end at rest where the tissue torque balances the
FMU's torque (q = rest + tau/k), which only holds if the coupling is right.
"""
import argparse
import os

import opensim as osim
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

FINGERS = ["index", "middle"]
STIFFNESS = 5.0     # N·m/rad, passive tissue about the MCP
REST = 0.6          # rad of flexion where the tissue is relaxed
DAMPING = 0.1       # N·m·s/rad
INERTIA = 1e-3      # kg·m², finger plus hand-held load about the MCP


def build_model():
    model = osim.Model()
    model.setName("two_fingers")
    model.setGravity(osim.Vec3(0, 0, 0))
    controller = osim.PrescribedController()
    coords, actuators = [], []
    for name in FINGERS:
        body = osim.Body(f"{name}_finger", 0.1, osim.Vec3(0.04, 0, 0), osim.Inertia(INERTIA, INERTIA, INERTIA))
        model.addBody(body)
        joint = osim.PinJoint(f"{name}_mcp", model.getGround(), osim.Vec3(0, 0, 0), osim.Vec3(0, 0, 0), body, osim.Vec3(0, 0, 0), osim.Vec3(0, 0, 0))
        joint.updCoordinate().setName(f"{name}_flexion")
        model.addJoint(joint)
        tissue = osim.SpringGeneralizedForce(f"{name}_flexion")
        tissue.setName(f"{name}_tissue")
        tissue.setStiffness(STIFFNESS)
        tissue.setRestLength(REST)
        tissue.setViscosity(DAMPING)
        model.addForce(tissue)
        act = osim.CoordinateActuator(f"{name}_flexion")
        act.setName(f"{name}_network_torque")
        act.setOptimalForce(1.0)
        act.setMinControl(-1e6)
        act.setMaxControl(1e6)
        model.addForce(act)
        controller.addActuator(act)
        controller.prescribeControlForActuator(act.getName(), osim.Constant(0.0))
        actuators.append(act)
    model.addController(controller)
    state = model.initSystem()
    for name in FINGERS:
        model.getCoordinateSet().get(f"{name}_flexion").setValue(state, REST)
    functions = [osim.Constant.safeDownCast(controller.upd_ControlFunctions().get(i)) for i in range(len(FINGERS))]
    coords = [model.getCoordinateSet().get(f"{n}_flexion") for n in FINGERS]
    return model, state, coords, functions


def main():
    osim.Logger.setLevelString("warn")  # the Manager logs every integrate() call at info
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu", default="target/fmu/fmi2/TendonNetwork.fmu")
    ap.add_argument("--out", default="out/opensim_pipeline.csv")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    md = read_model_description(a.fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(a.fmu), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="network")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    angles = [vr[f"joint.{n}_mcp.angle"] for n in FINGERS]
    torques = [vr[f"joint.{n}_mcp.torque"] for n in FINGERS]
    model, state, coords, functions = build_model()
    fmu.setReal(angles, [c.getValue(state) for c in coords])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(1e-8)
    state.setTime(0.0)
    manager.initialize(state)
    h, t = 1e-3, 0.0
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    rows = []
    for k in range(1500):
        if k == 50:
            fmu.setBoolean([vr["muscle.ecrl.use_fes"]], [True])
            fmu.setReal([vr["muscle.ecrl.fes.amplitude"], vr["muscle.ecrl.fes.pulse_width"], vr["muscle.ecrl.fes.frequency"]], [5e-3, 500e-6, 50.0])
        q = [c.getValue(state) for c in coords]
        fmu.setReal(angles, q)
        tau = fmu.getReal(torques)  # reflects the angles just set
        for f, x in zip(functions, tau):
            f.setValue(x)  # the network's torque is a flexion torque (the FDP is a flexor)
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        state = manager.integrate(t)
        rows.append((t, *q, *tau, fmu.getReal([vr["muscle.ecrl.activation"]])[0]))
    fmu.terminate()
    fmu.freeInstance()
    with open(a.out, "w") as f:
        f.write("time,index_flexion_rad,middle_flexion_rad,index_torque_Nm,middle_torque_Nm,activation\n")
        for r in rows:
            f.write(",".join(f"{x:.9g}" for x in r) + "\n")
    t_end, qi, qm, ti, tm, act = rows[-1]
    print(f"wrote {a.out}: at {t_end:.2f} s index {qi:.4f} rad, middle {qm:.4f} rad; torques {ti:.4f}, {tm:.4f} N·m; activation {act:.3f}")
    if a.check:
        for name, q, tau in (("index", qi, ti), ("middle", qm, tm)):
            expected = REST + tau / STIFFNESS
            assert abs(q - expected) < 2e-3, f"{name}: at rest {q} rad, but tissue balances the network torque at {expected} rad"
            assert q > REST + 0.05, f"{name}: the stimulated muscle did not flex the finger ({q} rad)"
        print("check: both fingers settle where passive tissue balances the network torque")


if __name__ == "__main__":
    main()
