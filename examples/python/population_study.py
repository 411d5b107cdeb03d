"""A population study on dask.distributed: does the PDM share the grasp force more evenly
than the coupled transfer in every patient, not just in the nominal hand?

Each "patient" is the human ECRL-to-FDP transfer (models/human/) with its own anatomy and
surgery, drawn from a seeded random generator: each FDP tendon's slack length (the tension
the surgeon sets, ±2 %), its stiffness (the force scale of its Thelen 2003 curve, ±15 %), each MCP moment arm (±8 %) and the ECRL's
strength (±20 %). For each patient both networks run the adaptive grasp of `tendon grasp`
(the index finger blocked at 20°, the others closing to 60°); the outcome is each finger's
force at the end, how many tendons are slack, and the evenness of the split (the weakest
finger's force over the strongest's).

A patient's numbers are factors on the model files' own values (each network has its own:
the coupled transfer's FDP tendons are longer). The patients are tasks on a
dask.distributed cluster: here a LocalCluster of worker
processes; on a real cluster pass its scheduler's address (--scheduler tcp://host:8786)
and nothing else changes. A task gets the model files' text and the patient's numbers,
which pickle; it builds its models (Python ≥ 3.11, for tomllib) with tendon.Model.from_str(...).with_values(...) on the
worker (a Model itself does not pickle).

    .venv/bin/python -m pip install ./python "dask[distributed]"
    .venv/bin/python examples/python/population_study.py [--patients 200] [--workers 2] [--scheduler ADDRESS] [--out out/population.csv] [--check]

With --check it asserts that the cluster's results are, bit for bit, those of the same
function run in this process, that every posture of every patient converged, that the
nominal patient gives the figures docs/human-hand.md quotes (the blocked index 4.4× the
weakest free finger coupled, 1.6× with the PDM), that the PDM's median evenness is more than
twice the coupled transfer's, and that fewer patients have a slack finger with the PDM.
"""
import argparse
import os
import pathlib
import tomllib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
FINGERS = ("index", "middle", "ring", "little")
BLOCKED, BLOCK_AT, TO, STEP = "index", 20.0, 60.0, 2.0


def patients(n, seed):
    """`n` patients, each the factors by which its numbers differ from the model files'
    (patient 0 is the nominal hand: every factor 1)."""
    rng = np.random.default_rng(seed)
    out = [{key: 1.0 for key in factor_keys()}]
    for _ in range(n - 1):
        p = {}
        for f in FINGERS:
            p[f"element.fdp_{f}.slack_length"] = 1 + 0.02 * rng.standard_normal()
            # The Thelen 2003 tendon curve's force scale, so its stiffness.
            p[f"element.fdp_{f}.max_isometric_force"] = float(np.exp(0.15 * rng.standard_normal()))
            p[f"joint.{f}_mcp.moment_arm"] = 1 + 0.08 * rng.standard_normal()
        p["element.ecrl.max_isometric_force"] = float(np.exp(0.2 * rng.standard_normal()))
        out.append(p)
    return out


def factor_keys():
    keys = ["element.ecrl.max_isometric_force"]
    for f in FINGERS:
        keys += [f"element.fdp_{f}.slack_length", f"element.fdp_{f}.max_isometric_force", f"joint.{f}_mcp.moment_arm"]
    return keys


def nominal_values(text):
    """The model file's own value of every number a patient changes (each network has its
    own: the coupled transfer's FDP tendons are longer, it has no PDM between them)."""
    model = tomllib.loads(text)
    tables = {("element", e["id"]): e for e in model["element"]} | {("joint", j["id"]): j for j in model["joint"]}
    return {key: float(tables[tuple(key.split(".")[:2])][key.split(".")[2]]) for key in factor_keys()}


def grasp_outcome(texts, changes):
    """One patient, both networks (`changes[name]`: that network's numbers for the patient), at the end of the grasp: each finger's FDP force (N),
    how many of the fingers' tendons are slack, and whether every posture converged.
    Runs on a worker: builds everything it needs from its (picklable) inputs."""
    import tendon

    closing = np.linspace(0.0, TO, int(round(TO / STEP)) + 1)
    result = {}
    for name, text in texts.items():
        model = tendon.Model.from_str(text, f"models/human/ecrl_fdp_{name}.toml").with_values(changes[name])
        angles = np.zeros((len(closing), len(model.joint_ids)))
        for f in FINGERS:
            j = model.joint_ids.index(f"{f}_mcp")
            angles[:, j] = np.radians(np.minimum(closing, BLOCK_AT) if f == BLOCKED else closing)
        sw = model.sweep(angles)
        tendons = [model.element_ids.index(f"fdp_{f}") for f in FINGERS]
        result[name] = {
            "forces": sw.forces[-1, tendons].tolist(),
            "slack": int(sw.slack[-1, tendons].sum()),
            "converged": bool(sw.converged.all()),
        }
    return result


def evenness(forces):
    """The weakest finger's force over the strongest's: 1 when the muscle's force is shared
    equally, 0 when a finger gets none."""
    return min(forces) / max(forces)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--patients", type=int, default=200)
    ap.add_argument("--seed", type=int, default=2020)
    ap.add_argument("--workers", type=int, default=2, help="worker processes of the LocalCluster")
    ap.add_argument("--scheduler", help="a running dask scheduler's address, instead of a LocalCluster")
    ap.add_argument("--out", default="out/population.csv")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    if a.patients < 1:
        ap.error(f"--patients {a.patients}: at least 1")

    from dask.distributed import Client, LocalCluster

    texts = {name: (ROOT / f"models/human/ecrl_fdp_{name}.toml").read_text() for name in ("coupled", "pdm")}
    factors = patients(a.patients, a.seed)
    nominal = {name: nominal_values(text) for name, text in texts.items()}
    cohort = [{name: {k: nominal[name][k] * f[k] for k in f} for name in texts} for f in factors]
    if a.scheduler:
        client = Client(a.scheduler)
    else:
        client = Client(LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None))
    with client:
        shared = client.scatter(texts, broadcast=True)
        futures = client.map(grasp_outcome, [shared] * len(cohort), cohort, pure=False)
        results = client.gather(futures)
        workers = len(client.scheduler_info()["workers"])

    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    keys = factor_keys()
    nets = ("coupled", "pdm")
    with open(a.out, "w") as f:
        cols = [f"{n}_{c}" for n in nets for c in [*(f"force_{g}_N" for g in FINGERS), "slack_fingers", "evenness", "converged"]]
        f.write(",".join(["patient", *cols, *(f"factor:{k}" for k in keys)]) + "\n")
        for i, (p, r) in enumerate(zip(factors, results)):
            row = [str(i)]
            for n in nets:
                row += [repr(x) for x in r[n]["forces"]]
                row += [str(r[n]["slack"]), repr(evenness(r[n]["forces"])), str(r[n]["converged"]).lower()]
            row += [repr(float(p[k])) for k in keys]
            f.write(",".join(row) + "\n")
    even = {n: np.array([evenness(r[n]["forces"]) for r in results]) for n in nets}
    slack = {n: sum(r[n]["slack"] > 0 for r in results) for n in nets}
    q = lambda x: " / ".join(f"{v:.2f}" for v in np.percentile(x, [5, 50, 95]))
    print(f"{len(cohort)} patients on {workers} dask workers; wrote {a.out}")
    print(f"at the end of the grasp ({BLOCKED} blocked at {BLOCK_AT:g}°, the others at {TO:g}°):")
    print(f"  evenness, weakest / strongest finger (5th / 50th / 95th percentile): coupled {q(even['coupled'])}, PDM {q(even['pdm'])}")
    print(f"  patients with a slack finger: coupled {slack['coupled']}, PDM {slack['pdm']}")
    print(f"  the PDM more even in {(even['pdm'] > even['coupled']).sum()} of {len(cohort)}")
    if a.check:
        serial = [grasp_outcome(texts, p) for p in cohort]
        assert serial == results, "the cluster's results differ from the same function run here"
        assert all(r[n]["converged"] for r in results for n in nets), "a posture did not converge"
        # The nominal hand: the blocked index over the weakest free finger, as quoted.
        ratio = {n: results[0][n]["forces"][0] / min(results[0][n]["forces"][1:]) for n in nets}
        assert round(ratio["coupled"], 1) == 4.4 and round(ratio["pdm"], 1) == 1.6, ratio
        assert np.median(even["pdm"]) > 2 * np.median(even["coupled"]), "the PDM's median evenness"
        assert slack["pdm"] < slack["coupled"], slack
        print("check: the cluster's results are the serial ones bit for bit, every posture converged, the")
        print("       nominal hand gives 4.4× and 1.6×, and the PDM is more even across the population")


if __name__ == "__main__":
    main()
