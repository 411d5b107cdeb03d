"""An OpenSim pipeline around the tendon network, run twice: through the TendonNetwork FMU
(fmpy) and through the Python module (`import tendon`) on the model file the FMU packages.
An OpenSim model of two fingers (index and middle, each a body on a pin MCP joint with
passive tissue stiffness and damping) gives its joint angles to the network at every step,
and the network's joint torques act back on the model through CoordinateActuators. The donor muscle is stimulated by FES from 50 ms on
(5 mA, 500 us, 50 Hz), so the fingers flex against their passive tissue and settle (the
transfer's FDP tendons are flexors: the FMU's torques are flexion torques).

    cargo xtask fmu
    .venv/bin/python -m pip install fmpy opensim ./python
    .venv/bin/python examples/python/opensim_pipeline.py [--backend fmu|module|both] [--out out/opensim_pipeline.csv] [--check]

With --check it asserts that both fingers end at rest where the tissue torque balances the
network's torque (q = rest + tau/k), which only holds if the coupling is right, and (with
both backends) that the module's run follows the FMU's at every step.
"""
import argparse
import os

import numpy as np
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


class FmuNetwork:
    """The network as the FMU (FMI 2.0 co-simulation, through fmpy)."""

    def __init__(self, path, q0):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="network")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.angles = [self.vr[f"joint.{n}_mcp.angle"] for n in FINGERS]
        self.torque_refs = [self.vr[f"joint.{n}_mcp.torque"] for n in FINGERS]
        self.fmu.setReal(self.angles, q0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def start_fes(self, amplitude_ma, pulse_width_us, frequency_hz):
        vr = self.vr
        self.fmu.setBoolean([vr["muscle.ecrl.use_fes"]], [True])
        self.fmu.setReal([vr["muscle.ecrl.fes.amplitude"], vr["muscle.ecrl.fes.pulse_width"], vr["muscle.ecrl.fes.frequency"]],
                         [amplitude_ma * 1e-3, pulse_width_us * 1e-6, frequency_hz])  # the FMU's variables are SI

    def torques(self, q):
        self.fmu.setReal(self.angles, q)
        return self.fmu.getReal(self.torque_refs)  # reflects the angles just set

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def activation(self):
        return self.fmu.getReal([self.vr["muscle.ecrl.activation"]])[0]

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


class ModuleNetwork:
    """The same network through `import tendon`: the model file the FMU packages, the
    simulator the FMU steps (the C ABI's default settings), no FMU in between."""

    def __init__(self, path, q0):
        import tendon

        self.model = tendon.Model.from_toml(path)
        self.sim = tendon.Simulator(self.model)
        self.sim.set_joint_angles(dict(zip(JOINTS, q0)))
        self.sim.refresh()
        self.activation_index = self.model.element_ids.index("ecrl")

    def start_fes(self, amplitude_ma, pulse_width_us, frequency_hz):
        self.sim.set_stimulation("ecrl", amplitude_ma, pulse_width_us, frequency_hz)

    def torques(self, q):
        self.sim.set_joint_angles(dict(zip(JOINTS, q)))
        self.sim.refresh()  # the outputs at the angles just set, as the FMU's getReal gives
        t = self.sim.torques
        return [t[j] for j in JOINTS]

    def step(self, h):
        self.sim.step(h)

    def activation(self):
        return float(self.sim.activations[self.activation_index])

    def close(self):
        pass


JOINTS = [f"{n}_mcp" for n in FINGERS]
FES = (5.0, 500.0, 50.0)  # mA, µs, Hz


def closed_loop(network, steps=1500, h=1e-3):
    """OpenSim integrates the fingers; at every step the network gets their angles and
    gives back its torques, which the actuators apply until the next step."""
    model, state, coords, functions = build_model()
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(1e-8)
    state.setTime(0.0)
    manager.initialize(state)
    t, rows = 0.0, []
    for k in range(steps):
        if k == 50:
            network.start_fes(*FES)
        q = [c.getValue(state) for c in coords]
        tau = network.torques(q)
        for f, x in zip(functions, tau):
            f.setValue(x)  # the network's torque is a flexion torque (the FDP is a flexor)
        network.step(h)
        t += h
        state = manager.integrate(t)
        rows.append((t, *q, *tau, network.activation()))
    network.close()
    return rows


def write(path, rows):
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path, "w") as f:
        f.write("time,index_flexion_rad,middle_flexion_rad,index_torque_Nm,middle_torque_Nm,activation\n")
        for r in rows:
            f.write(",".join(f"{x:.17g}" for x in r) + "\n")


def main():
    osim.Logger.setLevelString("warn")  # the Manager logs every integrate() call at info
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--fmu", default="target/fmu/fmi2/TendonNetwork.fmu", help="the FMI 2.0 FMU (made by `cargo xtask fmu`)")
    ap.add_argument("--model", default="models/muscle/ecrl_to_two_tendons.toml",
                    help="the model file the FMU packages, for the module's run")
    ap.add_argument("--backend", choices=["fmu", "module", "both"], default="both", help="which network closes the loop")
    ap.add_argument("--out", default="out/opensim_pipeline.csv", help="the trajectory CSV; with both backends, OUT_fmu.csv and OUT_module.csv")
    ap.add_argument("--check", action="store_true", help="assert the rest posture, and that the two backends agree")
    a = ap.parse_args()
    if a.backend != "module" and not os.path.exists(a.fmu):
        ap.error(f"--fmu {a.fmu}: no such file; make it with `cargo xtask fmu`, or run --backend module")
    q0 = [REST] * len(FINGERS)
    runs = {}
    if a.backend in ("fmu", "both"):
        runs["fmu"] = closed_loop(FmuNetwork(a.fmu, q0))
    if a.backend in ("module", "both"):
        runs["module"] = closed_loop(ModuleNetwork(a.model, q0))
    for name, rows in runs.items():
        out = a.out if len(runs) == 1 else a.out.replace(".csv", f"_{name}.csv")
        write(out, rows)
        t_end, qi, qm, ti, tm, act = rows[-1]
        print(f"{name}: wrote {out}: at {t_end:.2f} s index {qi:.4f} rad, middle {qm:.4f} rad; torques {ti:.4f}, {tm:.4f} N·m; activation {act:.3f}")
    if a.check:
        for name, rows in runs.items():
            t_end, qi, qm, ti, tm, act = rows[-1]
            for finger, q, tau in (("index", qi, ti), ("middle", qm, tm)):
                expected = REST + tau / STIFFNESS
                assert abs(q - expected) < 2e-3, f"{name} {finger}: at rest {q} rad, but tissue balances the network torque at {expected} rad"
                assert q > REST + 0.05, f"{name} {finger}: the stimulated muscle did not flex the finger ({q} rad)"
        print("check: both fingers settle where passive tissue balances the network torque")
        if len(runs) == 2:
            fmu, module = np.array(runs["fmu"]), np.array(runs["module"])
            # The same core behind both, so the same trajectory: angles, torques and
            # activation at every one of the 1500 steps, to round-off.
            worst = np.abs(fmu - module).max(axis=0)
            assert worst[1:3].max() <= 1e-9 and worst[3:5].max() <= 1e-9 and worst[5] <= 1e-12, f"the module's run leaves the FMU's: {worst}"
            print(f"check: the module's closed loop follows the FMU's at every step (largest difference: angle {worst[1:3].max():.1e} rad, torque {worst[3:5].max():.1e} N·m, activation {worst[5]:.1e})")


if __name__ == "__main__":
    main()
