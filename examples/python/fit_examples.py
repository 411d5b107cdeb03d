"""The worked examples of docs/fit.md: `tendon.fit` on synthetic measurements of the chicken
PDM (models/thesis/pdm_anatomical.toml), both toes' torques at 57 postures (Toe1 -30…60° in
5° steps for Toe2 at -30°, 0° and 60°) with Gaussian noise.

0. The chapter-4 scale, as the thesis found it by hand (×1.2, §4.3.1): the appendix PDM
   sweep of the illustrative muscle table at a scale drawn at random, with 1 % noise,
   recovered by SciPy's least_squares over `tendon.thesis_sweep`.
1. The same in the nonlinear mode: the "measured" torques come from a muscle force the
   model does not know (drawn at random); fitting the muscle force (`load.node0.fy`)
   recovers it, and its ratio to the model's 100 N is the scale.
2. Tendon stiffnesses: Tendon1b's, Tendon2b's and the implant's, drawn at random, recovered
   from the torques alone. The two tendons' are determined to a fraction of a percent; the
   implant's, a stiff strut that hardly deforms, is barely determined by joint torques at
   all, and its standard error says so.

    .venv/bin/python -m pip install ./python
    .venv/bin/python examples/python/fit_examples.py [--seed 4] [--check]

With --check it asserts that each fit converged, that every hidden value (the thesis-mode
scale too) lies within four standard errors of its fitted value, and that the muscle force and the two tendons'
stiffnesses are known to 1 %.
"""
import argparse
import pathlib

import numpy as np

import tendon

ROOT = pathlib.Path(__file__).resolve().parents[2]
POSTURES = np.array([(a, b) for b in (-30.0, 0.0, 60.0) for a in np.arange(-30.0, 60.0 + 1e-9, 5.0)])
NOISE = 0.005  # N·m, about 0.1 % of the largest torque


def measure(model, hidden, rng):
    """Both toes' torques at POSTURES for the model with `hidden` values, plus noise."""
    sw = model.with_values(hidden).sweep(np.radians(POSTURES))
    assert sw.converged.all()
    t = sw.torques + NOISE * rng.standard_normal(sw.torques.shape)
    return {"angle:toe1_mtp": POSTURES[:, 0], "angle:toe2_mtp": POSTURES[:, 1], "torque:toe1_mtp": t[:, 0], "torque:toe2_mtp": t[:, 1]}


def report(title, hidden, result):
    print(f"{title}: {len(POSTURES)} postures, rms residual {result.rms_residual:.4f} N·m, {result.evaluations} evaluations, {result.message}")
    for name, value in hidden.items():
        got, se = result.parameters[name], result.standard_errors[name]
        print(f"  {name:30s} hidden {value:10.4f}   fitted {got:10.4f} ± {se:.4f}")


def check(hidden, result, determined):
    """Converged; each hidden value within four standard errors of its fit; the `determined`
    ones known to 1 % (a standard error under 1 % of the value)."""
    assert result.converged, result.message
    for name, value in hidden.items():
        got, se = result.parameters[name], result.standard_errors[name]
        assert abs(got - value) <= 4 * se, f"{name}: {got} ± {se} for {value}"
        if name in determined:
            assert se < 0.01 * abs(value), f"{name}: ± {se} is not 1 % of {value}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=4)
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    model = tendon.Model.from_toml(ROOT / "models/thesis/pdm_anatomical.toml")

    # 0. The chapter-4 scale in the thesis mode itself: the appendix PDM sweep of the
    # illustrative muscle table at a scale drawn at random, with 1 % noise, fitted by SciPy's
    # least_squares over tendon.thesis_sweep (the near-collinear postures, whose forces
    # the thesis' own code gives hundreds of times too large, left out).
    from scipy.optimize import least_squares

    hidden_scale = rng.uniform(1.05, 1.35)
    clean = tendon.thesis_sweep("pdm", scale=hidden_scale)[:, 3:5]
    cap = 3 * np.abs(tendon.thesis_muscle("pdm", scale=hidden_scale)[:, 1]).max()  # as tendon.plot.thesis
    keep = np.all(np.abs(clean) <= cap, axis=1)
    measured = clean * (1 + 0.01 * rng.standard_normal(clean.shape))
    sweep_scale = least_squares(lambda s: (tendon.thesis_sweep("pdm", scale=s[0])[:, 3:5] - measured)[keep].ravel(), [1.0], bounds=([0.1], [10.0]))
    jac = sweep_scale.jac
    sigma = np.sqrt(np.sum(sweep_scale.fun**2) / (sweep_scale.fun.size - 1) / np.sum(jac**2))
    print(f"0. the thesis-mode scale of the illustrative table: {keep.sum()} of 300 postures, hidden {hidden_scale:.4f}, fitted {sweep_scale.x[0]:.4f} ± {sigma:.4f}")

    force = -100.0 * rng.uniform(1.05, 1.35)  # the model's muscle force is 100 N
    hidden = {"load.node0.fy": force}
    scale = tendon.fit(model, measure(model, hidden, rng), {"load.node0.fy": (-300.0, -50.0)})
    report("1. the muscle force (the chapter-4 scale)", hidden, scale)
    s, se = scale.parameters["load.node0.fy"] / -100.0, scale.standard_errors["load.node0.fy"] / 100.0
    print(f"  scale of the muscle force: {s:.4f} ± {se:.4f} (hidden {force / -100.0:.4f}; the thesis' was 1.2)")

    hidden = {
        "element.tendon1b.stiffness": rng.uniform(150.0, 600.0),
        "element.tendon2b.stiffness": rng.uniform(150.0, 600.0),
        "element.implant.stiffness": rng.uniform(2000.0, 8000.0),
    }
    bounds = {"element.tendon1b.stiffness": (50.0, 1000.0), "element.tendon2b.stiffness": (50.0, 1000.0), "element.implant.stiffness": (500.0, 20000.0)}
    stiff = tendon.fit(model, measure(model, hidden, rng), bounds)
    report("2. tendon and implant stiffnesses (N per model length unit)", hidden, stiff)

    if a.check:
        assert sweep_scale.success and abs(sweep_scale.x[0] - hidden_scale) <= 4 * sigma, (sweep_scale.x, hidden_scale, sigma)
        check({"load.node0.fy": force}, scale, ["load.node0.fy"])
        check(hidden, stiff, ["element.tendon1b.stiffness", "element.tendon2b.stiffness"])
        print("check: both fits converged; every hidden value within four standard errors of its fit;")
        print("       the muscle force and the two tendons' stiffnesses known to 1 %")


if __name__ == "__main__":
    main()
