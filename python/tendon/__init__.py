"""One muscle driving several tendons, in Python.

The same model files (``models/README.md``), solver and simulator as the ``tendon`` command
line, the FMU and the C library::

    import tendon
    model = tendon.Model.from_toml("models/thesis/pdm_anatomical.toml")
    s = model.solve({"toe1_mtp": 0.3})          # joint angles in radians
    s.forces, s.torques, s.to_dict()            # to_dict() is `tendon solve`'s JSON

``Model.sweep`` solves many postures at once, ``fit`` calibrates a model's values to
measured torques and forces, ``design`` chooses implant values for even grasps, ``Simulator`` steps a model in time (activation,
FES, the Thelen muscle), ``thesis_sweep`` replays the seed thesis' appendix sweep, and
``tendon.plot`` draws the figures (with matplotlib, if it is installed). A
refused model, value, id or array shape
raises ``ValueError`` with the message the command line prints; a posture without
equilibrium raises ``NotConverged``.
"""

from ._tendon import (
    MAX_ELEMENTS,
    DesignResult,
    FitResult,
    MAX_JOINTS,
    MAX_NODES,
    Model,
    NotConverged,
    Simulator,
    Solution,
    Sweep,
    design,
    fit,
    thesis_muscle,
    thesis_sweep,
)

__all__ = [
    "MAX_ELEMENTS",
    "DesignResult",
    "FitResult",
    "MAX_JOINTS",
    "MAX_NODES",
    "Model",
    "NotConverged",
    "Simulator",
    "Solution",
    "Sweep",
    "design",
    "fit",
    "thesis_muscle",
    "thesis_sweep",
    "plot",
]

from . import plot  # noqa: E402  (matplotlib is imported only when a figure is drawn)

__version__ = "0.1.0"
