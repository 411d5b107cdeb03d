"""Drives the tendon FMUs with fmpy (PyPI), the independent FMI importer, and reports what
it saw as JSON for `tests/tests/fmu_fmpy.rs` to check.

Usage: python fmu_check.py QUERY.json OUT.json
QUERY: {"fmu": path, "version": 2|3, "postures": [[rad per joint]], "parameters": {name: value}}
"""
import json
import sys

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, calloc, free
from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback
from fmpy.validation import validate_fmu


class Importer:
    """One fmpy instance with a log of (status, category, message)."""

    def __init__(self, q, md, unzipdir, name):
        self.v = q["version"]
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.log = []
        common = dict(unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        if self.v == 2:
            self.fmu = FMU2Slave(guid=md.guid, **common)
            def logger(env, inst, status, cat, msg):
                self.log.append((status, cat.decode(), msg.decode()))
            self._cb = fmi2CallbackFunctions()
            self._cb.logger = fmi2CallbackLoggerTYPE(logger)
            self._cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self._cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self.fmu.instantiate(callbacks=self._cb, loggingOn=True)
        else:
            self.fmu = FMU3Slave(guid=md.guid, **common)
            def logger(env, status, cat, msg):
                self.log.append((status, cat.decode(), msg.decode()))
            self._cb = fmi3LogMessageCallback(logger)
            self.fmu.instantiate(loggingOn=True, logMessage=self._cb)
        self.t = 0.0

    def set(self, name, value):
        vr, ty = [self.vr[name]], self.types[name]
        if ty in ("Real", "Float64"):
            (self.fmu.setReal if self.v == 2 else self.fmu.setFloat64)(vr, [float(value)])
        elif ty == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        elif ty in ("Integer", "Int32"):
            (self.fmu.setInteger if self.v == 2 else self.fmu.setInt32)(vr, [int(value)])
        else:
            self.fmu.setString(vr, [str(value)])

    def get(self, name):
        vr, ty = [self.vr[name]], self.types[name]
        if ty in ("Real", "Float64"):
            return (self.fmu.getReal if self.v == 2 else self.fmu.getFloat64)(vr)[0]
        if ty == "Boolean":
            return bool(self.fmu.getBoolean(vr)[0])
        return int((self.fmu.getInteger if self.v == 2 else self.fmu.getInt32)(vr)[0])

    def init(self, parameters):
        if self.v == 2:
            self.fmu.setupExperiment(startTime=0.0)
        for k, val in parameters.items():
            self.set(k, val)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def outputs(self):
        return {v.name: self.get(v.name) for v in self.md.modelVariables if v.causality == "output"}

    def call(self, f, *args, **kw):
        """Status of a call: 'ok' or the exception fmpy raised for a non-OK status."""
        try:
            f(*args, **kw)
            return "ok"
        except Exception as e:  # fmpy raises FMICallException with the status
            return type(e).__name__ + ": " + str(e)


def main(qpath, opath):
    q = json.load(open(qpath))
    path = q["fmu"]
    out = {"problems": [str(p) for p in validate_fmu(path)]}
    md = read_model_description(path)
    unzipdir = extract(path)
    joints = [v.name for v in md.modelVariables if v.name.endswith(".angle")]
    params = q.get("parameters", {})

    # 1. Posture sweep: outputs right after setting the angles (no step) and after a step.
    a = Importer(q, md, unzipdir, "sweep")
    a.init(params)
    out["initial"] = a.outputs()
    before, after = [], []
    for p in q["postures"]:
        for j, ang in zip(joints, p):
            a.set(j, ang)
        before.append(a.outputs())
        a.step(1e-3)
        after.append(a.outputs())
    out["before_step"], out["after_step"] = before, after
    a.fmu.terminate()
    a.fmu.freeInstance()

    # 2. Dynamics with FES: state round trip (get/set and serialize/deserialize).
    b = Importer(q, md, unzipdir, "state")
    b.init({})
    muscle = [v.name for v in md.modelVariables if v.name.endswith(".use_fes")][0].rsplit(".", 1)[0]
    b.set(muscle + ".use_fes", True)
    b.set(muscle + ".fes.amplitude", 4e-3)
    b.set(muscle + ".fes.pulse_width", 400e-6)
    b.set(muscle + ".fes.frequency", 40.0)
    force = muscle + ".force"
    for k in range(40):
        b.set(joints[0], 0.3 * np.sin(k / 10))
        b.step(1e-3)
    state = b.fmu.getFMUState() if q["version"] == 3 else b.fmu.getFMUstate()
    blob = b.fmu.serializeFMUState(state) if q["version"] == 3 else b.fmu.serializeFMUstate(state)
    t_saved = b.t
    def run_on(inst):
        r = []
        for k in range(40, 80):
            inst.set(joints[0], 0.3 * np.sin(k / 10))
            inst.step(1e-3)
            r.append(inst.get(force))
        return r
    first = run_on(b)
    (b.fmu.setFMUState if q["version"] == 3 else b.fmu.setFMUstate)(state)
    b.t = t_saved
    second = run_on(b)
    c = Importer(q, md, unzipdir, "restored")
    c.init({})
    st = b.fmu.deserializeFMUState(blob) if q["version"] == 3 else b.fmu.deSerializeFMUstate(blob)
    st_c = c.fmu.deserializeFMUState(blob) if q["version"] == 3 else c.fmu.deSerializeFMUstate(blob)
    (c.fmu.setFMUState if q["version"] == 3 else c.fmu.setFMUstate)(st_c)
    c.t = t_saved
    third = run_on(c)
    out["state"] = {"first": first, "after_set": second, "after_deserialize_elsewhere": third, "bytes": len(blob)}

    # 3. Two instances stepping interleaved vs each alone.
    def pair(interleaved):
        x, y = Importer(q, md, unzipdir, "x"), Importer(q, md, unzipdir, "y")
        x.init({})
        y.init({})
        x.set(muscle + ".excitation", 1.0)
        y.set(muscle + ".excitation", 0.05)
        rx, ry = [], []
        if interleaved:
            for k in range(30):
                x.set(joints[0], 0.01 * k); x.step(1e-3); rx.append(x.get(force))
                y.set(joints[0], -0.01 * k); y.step(1e-3); ry.append(y.get(force))
        else:
            for k in range(30):
                x.set(joints[0], 0.01 * k); x.step(1e-3); rx.append(x.get(force))
            for k in range(30):
                y.set(joints[0], -0.01 * k); y.step(1e-3); ry.append(y.get(force))
        return rx, ry
    out["interleaved"] = pair(True)
    out["separate"] = pair(False)

    # 4. Logging categories: off by default for logCalls, on after SetDebugLogging; an
    # unknown category is refused.
    g = Importer(q, md, unzipdir, "logging")
    g.init({})
    g.fmu.setDebugLogging(False, [])
    n0 = len(g.log)
    g.step(1e-3)
    quiet = len(g.log) - n0
    g.fmu.setDebugLogging(True, ["logCalls"])
    n1 = len(g.log)
    g.step(1e-3)
    calls = [m for m in g.log[n1:] if m[1] == "logCalls"]
    solver = [m for m in g.log[n1:] if m[1] == "logSolver"]
    unknown = g.call(g.fmu.setDebugLogging, True, ["noSuchCategory"])
    out["logging"] = {"quiet": quiet, "calls": [m[2] for m in calls], "solver": len(solver), "unknown": unknown, "unknown_logged": [(m[0], m[2]) for m in g.log if m[0] >= 1]}

    # 5. Bad input and wrong call order: each must fail with a logged reason, and the
    # instance must work again after Reset; a refused value (Discard) must leave it
    # usable without one.
    bad = []
    def case(label, action):
        d = Importer(q, md, unzipdir, "bad")
        if label != "doStep before initialization":
            d.init({})
        n = len(d.log)
        status = d.call(action, d)
        logged = [m for m in d.log[n:] if m[0] >= 2]
        went_on = d.call(lambda: d.step(1e-3))
        d.fmu.reset()
        if q["version"] == 2:
            d.fmu.setupExperiment(startTime=0.0)
        d.fmu.enterInitializationMode()
        d.fmu.exitInitializationMode()
        d.t = 0.0
        recovered = d.call(lambda: d.step(1e-3))
        bad.append({"case": label, "status": status, "logged": [m[2] for m in logged], "went_on": went_on, "recovered": recovered})
    case("NaN joint angle", lambda d: d.set(joints[0], float("nan")))
    case("excitation 1.5", lambda d: d.set(muscle + ".excitation", 1.5))
    case("negative pulse width", lambda d: d.set(muscle + ".fes.pulse_width", -1e-4))
    case("negative step", lambda d: d.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=-1e-3))
    case("NaN step", lambda d: d.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=float("nan")))
    case("doStep before initialization", lambda d: d.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3))
    case("parameter after initialization", lambda d: d.set(muscle + ".max_isometric_force", 100.0))
    case("output set", lambda d: d.set(force, 1.0))
    def missing_model(d):
        d.fmu.reset()
        if q["version"] == 2:
            d.fmu.setupExperiment(startTime=0.0)
        d.set("model_file", "no_such_model.toml")
        d.fmu.enterInitializationMode()
        d.fmu.exitInitializationMode()
    case("model file that does not exist", missing_model)
    # Files that are not model files, named by the model parameter: refused at once, and
    # no message quotes any of their content.
    import os
    import tempfile
    scratch = tempfile.mkdtemp()
    big = os.path.join(scratch, "big.toml")
    with open(big, "wb") as f:
        f.truncate(1 << 30)  # 1 GB, sparse
    os.mkdir(os.path.join(scratch, "folder.toml"))
    secret = os.path.join(scratch, "secret.toml")
    open(secret, "w").write("root:TENDON_SECRET_LINE:19000:0:99999:7:::\n")
    def model_parameter(value):
        def act(d):
            d.fmu.reset()
            if q["version"] == 2:
                d.fmu.setupExperiment(startTime=0.0)
            d.set("model_file", value)
            d.fmu.enterInitializationMode()
            d.fmu.exitInitializationMode()
        return act
    for value in ["/dev/zero", "/proc/self/environ", os.path.join(scratch, "folder.toml"), big, secret, "../model.toml"]:
        case(f"model parameter {value}", model_parameter(value))
    out["environment"] = [e for e in open("/proc/self/environ", "rb").read().decode(errors="replace").split("\0") if len(e) >= 8]
    out["bad"] = bad

    # 6. A muscle's drive is checked as a whole at the step: the order its inputs are set in
    # does not matter, and a refused combination is a Discard the importer can correct.
    d = Importer(q, md, unzipdir, "drive")
    d.init({})
    d.set(muscle + ".use_fes", True)
    d.set(muscle + ".fes.amplitude", 0.005)
    d.set(muscle + ".fes.pulse_width", 0.005)  # 5 ms: longer than a 1000 Hz period ...
    d.set(muscle + ".fes.frequency", 1000.0)
    too_long = d.call(lambda: d.step(1e-3))
    n = len(d.log)
    d.set(muscle + ".fes.pulse_width", 0.0005)  # ... corrected: 0.5 ms
    corrected = d.call(lambda: d.step(1e-3))
    d.set(muscle + ".fes.frequency", 30.0)  # 30 Hz first, then a 5 ms pulse: fine either way
    d.set(muscle + ".fes.pulse_width", 0.005)
    reordered = d.call(lambda: d.step(1e-3))
    out["drive"] = {"too_long": too_long, "logged": [m[2] for m in d.log[:n] if m[0] >= 2], "corrected": corrected, "reordered": reordered}
    json.dump(out, open(opath, "w"))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
