"""Figures from tendon's results, drawn with matplotlib (an optional dependency:
``pip install matplotlib``; it is imported when a figure is drawn, not with ``tendon``).

Each function computes what it draws with this module (``thesis_sweep``, ``Model.sweep``),
draws on ``ax`` (new axes when ``None``) and returns the axes. The figures keep to the rules of
the command line's SVG figures:

- only data is drawn: a value left out (the thesis PDM's near-collinear spike, a posture
  without equilibrium, a share of two slack tendons) breaks its curve, and a shaded band or
  a legend entry says what was left out and why — nothing is drawn on the frame as a value;
- every curve has its own marker, placed at points staggered between curves, so curves that
  lie on one another stay visible;
- marks say which tendon is slack; the legend sits outside the axes and covers no data.

Joints are given by id or by index; angles are in degrees on the axes and in radians in the
models, as everywhere in ``tendon``.
"""

import numpy as np

from ._tendon import Model, thesis_muscle, thesis_sweep

__all__ = ["thesis", "torque_angle", "network_comparison", "grasp"]

#: MATLAB's default line colours, as in the thesis figures.
COLORS = ["#0072BD", "#D95319", "#EDB120", "#7E2F8E", "#77AC30", "#4DBEEE"]
#: A marker per curve, in legend order: no circle and no cross, the slack marks' shapes.
MARKERS = ["s", "^", "D", "v", "<", ">", "p", "h"]
_TOE1_TICKS = [-30, -15, 0, 15, 30, 45, 60]
_TOE2_ANGLES = (-30.0, 0.0, 60.0)


def _axes(ax):
    if ax is not None:
        return ax
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("tendon.plot needs matplotlib: pip install matplotlib") from e
    fig, ax = plt.subplots(figsize=(9, 4.8), layout="constrained")
    return ax


def _curve(ax, x, y, *, index, count, color, dashed=False, label=None):
    """One curve whose markers start at its own offset: with ``count`` curves on the axes,
    curve ``index`` marks points ``index·s/count, +s, ...`` (``s`` at least ``count``)."""
    stride = max(count, len(x) // 10, 1)
    x, y = np.asarray(x, float), np.asarray(y, float)
    if label is not None:
        # A curve drawn exactly over an earlier one says so, as the CLI's figures do.
        for other in ax.get_lines():
            ox, oy = np.asarray(other.get_xdata(), float), np.asarray(other.get_ydata(), float)
            if (
                not other.get_label().startswith("_")
                and len(ox) == len(x)
                and np.array_equal(ox, x)
                and np.allclose(oy, y, rtol=1e-9, atol=0.0, equal_nan=True)
            ):
                label = f"{label} (on top of {other.get_label()})"
                break
    return ax.plot(
        x,
        y,
        color=color,
        linestyle="--" if dashed else "-",
        marker=MARKERS[index % len(MARKERS)],
        markevery=(index * stride // count, stride),
        markerfacecolor="white",
        markersize=5,
        label=label,
    )[0]


def _legend(ax):
    """The legend outside the axes: the curves in drawing order, then the keys (slack
    marks, postures left out) and the shaded bands."""
    handles, labels = ax.get_legend_handles_labels()
    is_curve = [getattr(h, "get_xdata", None) is not None and len(h.get_xdata()) > 0 for h in handles]
    order = [i for i, c in enumerate(is_curve) if c] + [i for i, c in enumerate(is_curve) if not c]
    ax.legend([handles[i] for i in order], [labels[i] for i in order], loc="upper left",
              bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)


def _runs(mask):
    """(first, last) index of each run of True in ``mask``."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate(([idx[0]], idx[breaks + 1]))
    ends = np.concatenate((idx[breaks], [idx[-1]]))
    return list(zip(starts, ends))


def _shade(ax, x, mask, label):
    """Shades the x-ranges where ``mask`` holds, from midway to the neighbours; one legend
    entry."""
    for n, (a, b) in enumerate(_runs(mask)):
        lo = x[a] if a == 0 else (x[a - 1] + x[a]) / 2
        hi = x[b] if b == len(x) - 1 else (x[b] + x[b + 1]) / 2
        ax.axvspan(lo, hi, color="#c8c8c8", alpha=0.6, lw=0, label=label if n == 0 else None)


def thesis(network="pdm", muscle_table=None, scale=None, *, limit=3.0, ax=None):
    """The thesis' Figure 3.3.3 (``"parallel"``) or 4.3.4 (``"pdm"``) from ``thesis_sweep``:
    Toe1's resultant force against its angle, one curve per Toe2 pose, and the muscle force
    dashed. A force above ``limit`` times the muscle's largest (the appendix PDM's
    near-collinear triangle, sweep index 39-40) is left out; its range is shaded and labelled
    with the largest force it hides."""
    if not (isinstance(limit, (int, float, np.number)) and np.isfinite(limit) and limit >= 1.0):
        raise ValueError(f"limit {limit!r}: a finite number ≥ 1 (forces above limit × the muscle's largest are left out)")
    rows = thesis_sweep(network, muscle_table, scale)
    muscle = thesis_muscle(network, muscle_table, scale)
    x = muscle[:, 0]
    cap = limit * np.abs(muscle[:, 1]).max()
    forces = rows[:, 3].reshape(3, -1)
    outside = ~(np.abs(forces) <= cap)
    ax = _axes(ax)
    for k, toe2 in enumerate(_TOE2_ANGLES):
        y = np.where(outside[k], np.nan, forces[k])
        _curve(ax, x, y, index=k, count=4, color=COLORS[k], label=f"Toe2 at {toe2:g}°")
    s = 1.0 if scale is None and network == "parallel" else (1.2 if scale is None else scale)
    _curve(ax, x, muscle[:, 1], index=3, count=4, color="#808080", dashed=True, label=f"muscle force ×{s:g}")
    if outside.any():
        worst = np.abs(forces[outside]).max()
        _shade(ax, x, outside.any(axis=0), f"near-collinear PDM: |force| up to {worst:.0f}, not drawn")
    source = "illustrative table" if muscle_table is None else str(muscle_table) if isinstance(muscle_table, str) else "given table"
    kind = "tendons coupled in parallel" if network == "parallel" else "with PDM"
    ax.set_title(f"Toe1 force–angle, {kind} ({source})")
    ax.set_xlabel("Toe1 MTP angle (deg)")
    ax.set_ylabel("Toe1 resultant force (muscle-table units; the thesis' mN·m)")
    ax.set_xticks(_TOE1_TICKS)
    _legend(ax)
    return ax


def _joint(model, joint):
    ids = model.joint_ids
    if isinstance(joint, (int, np.integer)) and not isinstance(joint, bool):
        if not 0 <= joint < len(ids):
            raise ValueError(f"joint {joint}: the model has {len(ids)} joints ({ids})")
        return int(joint)
    if joint not in ids:
        raise ValueError(f"joint {joint!r}: not a joint of the model ({ids})")
    return ids.index(joint)


def _posture_sweep(model, joint, other, angles_deg, other_deg):
    """``model.sweep`` over ``angles_deg`` of ``joint`` with ``other`` at ``other_deg`` (the
    rest at 0°), warm-started along the rows."""
    a = np.zeros((len(angles_deg), len(model.joint_ids)))
    a[:, joint] = np.radians(angles_deg)
    a[:, other] = np.radians(other_deg)
    return model.sweep(a)


def _unconverged_key(ax, count):
    if count:
        ax.plot([], [], " ", label=f"{count} postures without equilibrium, not drawn")


def torque_angle(
    model,
    joint=0,
    other=1,
    other_angles_deg=_TOE2_ANGLES,
    angles_deg=None,
    *,
    label=None,
    dashed=False,
    first=0,
    count=None,
    ax=None,
):
    """The form of the thesis' Figure 4.3.4 in the nonlinear mode: ``joint``'s torque
    against its angle (``angles_deg``, default -30…60° in 2.5° steps), one curve per angle
    of ``other`` (``other_angles_deg``), from ``model.sweep``. A ring marks a posture where
    the torque is zero (the joint's tendons slack). ``label`` prefixes the legend entries;
    ``first`` and ``count`` place the curves among others on the same axes (markers and
    their stagger), as ``network_comparison`` does."""
    joint, other = _joint(model, joint), _joint(model, other)
    if joint == other:
        raise ValueError(f"joint and other are the same joint ({model.joint_ids[joint]!r})")
    angles_deg = np.arange(-30.0, 60.0 + 1e-9, 2.5) if angles_deg is None else np.asarray(angles_deg, float)
    count = len(other_angles_deg) if count is None else count
    ids = model.joint_ids
    runs = [(o, _posture_sweep(model, joint, other, angles_deg, o)) for o in other_angles_deg]
    ax = _axes(ax)
    failed = 0
    for k, (o, sw) in enumerate(runs):
        tau = np.where(sw.converged, sw.torques[:, joint], np.nan)
        failed += int((~sw.converged).sum())
        name = f"{ids[other]} {o:g}°" if label is None else f"{label}, {ids[other]} {o:g}°"
        line = _curve(ax, angles_deg, tau, index=first + k, count=count, color=COLORS[k % len(COLORS)], dashed=dashed, label=name)
        # Zero torque: that joint's tendons are slack.
        for j, marker in ((joint, "o"), (other, "x")):
            at = sw.converged & (sw.torques[:, j] == 0.0)
            ax.plot(angles_deg[at], tau[at], marker, ms=9, mfc="none", mec=line.get_color(), label="_slack")
    _unconverged_key(ax, failed)
    _slack_key(ax, "o", f"{ids[joint]}'s tendons slack (zero torque)")
    _slack_key(ax, "x", f"{ids[other]}'s tendons slack (zero torque)")
    ax.set_title(f"{ids[joint]} torque–angle, nonlinear mode (Figure 4.3.4's form)")
    ax.set_xlabel(f"{ids[joint]} angle (deg, flexion positive)")
    ax.set_ylabel(f"{ids[joint]} torque ({_torque_unit(model)}, in the joint's action)")
    _legend(ax)
    return ax


def _torque_unit(model):
    """N·m for a model with `[units] length`; else N × its length unit (docs/python.md)."""
    return "N·m" if model.length_unit_m is not None else "N × model length unit"


def _step_count(step_deg, span, what):
    if not (isinstance(step_deg, (int, float, np.number)) and np.isfinite(step_deg) and 0 < step_deg <= span):
        raise ValueError(f"{what} {step_deg!r} must be in (0, {span:g}] degrees")
    return max(1, int(round(span / step_deg)))


def _slack_key(ax, marker, text):
    if any(line.get_label() == "_slack" and len(line.get_xdata()) for line in ax.get_lines()):
        if text not in [line.get_label() for line in ax.get_lines()]:
            ax.plot([], [], marker, ms=9, mfc="none", mec="black", ls="none", label=text)


def _share_rows(model, step_deg):
    """Toe1's share of the two toe forces over Toe1 -30…60° for each Toe2 angle, and which
    toe's tendon is slack (the reaction at its node is zero)."""
    x = np.linspace(-30.0, 60.0, _step_count(step_deg, 90.0, "step_deg") + 1)
    out = []
    for o in _TOE2_ANGLES:
        sw = _posture_sweep(model, 0, 1, x, o)
        f = np.hypot(sw.joint_reactions[:, :, 0], sw.joint_reactions[:, :, 1])
        total = f[:, 0] + f[:, 1]
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.where(sw.converged & (total > 0), f[:, 0] / total, np.nan)
        out.append((o, share, f == 0.0, sw.converged))
    return x, out


def network_comparison(coupled, pdm, *, step_deg=2.5, ax=None):
    """``tendon compare-networks``' figure: Toe1's share of the two toe forces,
    ``Toe1 / (Toe1 + Toe2)``, against Toe1's angle for Toe2 at -30°, 0° and 60°, the coupled
    network solid and the PDM dashed. Each model needs two joints, Toe1 then Toe2. A ring
    marks a posture with Toe1's tendon slack, a cross one with Toe2's; the share is not
    drawn where both are slack."""
    runs = []
    for model, name, dashed in ((coupled, "coupled (Y)", False), (pdm, "PDM", True)):
        if len(model.joint_ids) != 2:
            raise ValueError(f"{name} model: needs exactly two joints (Toe1, then Toe2); it has {model.joint_ids}")
        runs.append((name, dashed, *_share_rows(model, step_deg)))
    ax = _axes(ax)
    failed = 0
    for n, (name, dashed, x, rows) in enumerate(runs):
        for k, (o, share, slack, converged) in enumerate(rows):
            line = _curve(ax, x, share, index=3 * n + k, count=6, color=COLORS[k], dashed=dashed, label=f"{name}, Toe2 {o:g}°")
            failed += int((~converged).sum())
            for toe, marker in ((0, "o"), (1, "x")):
                at = slack[:, toe] & converged & np.isfinite(share)
                ax.plot(x[at], share[at], marker, ms=9, mfc="none", mec=line.get_color(), label="_slack")
    _unconverged_key(ax, failed)
    _slack_key(ax, "o", "Toe1's tendon slack")
    _slack_key(ax, "x", "Toe2's tendon slack")
    ax.set_title("Toe1's share of the two toe forces")
    ax.set_xlabel("Toe1 MTP angle (deg)")
    ax.set_ylabel("Toe1 force / (Toe1 force + Toe2 force)")
    ax.set_xticks(_TOE1_TICKS)
    _legend(ax)
    return ax


FINGERS = ("index", "middle", "ring", "little")


def grasp(coupled, pdm, *, blocked="index", block_at_deg=20.0, to_deg=60.0, step_deg=2.0, ax=None):
    """``tendon grasp``'s figure: every finger closes from 0 to ``to_deg`` at its MCP while
    ``blocked`` stops at ``block_at_deg``; each finger's FDP tendon force for the coupled
    transfer (solid) and the PDM (dashed). The models need joints ``<finger>_mcp`` and
    elements ``fdp_<finger>`` for index, middle, ring and little. A ring marks a slack
    tendon."""
    if blocked not in FINGERS:
        raise ValueError(f"blocked {blocked!r}: one of {FINGERS}")
    if not (0.0 < to_deg <= 90.0 and 0.0 <= block_at_deg <= to_deg):
        raise ValueError(f"to_deg {to_deg} must be in (0, 90] and block_at_deg {block_at_deg} in [0, to_deg]")
    closing = np.linspace(0.0, to_deg, _step_count(step_deg, to_deg, "step_deg") + 1)
    sweeps = []
    for model, name, dashed in ((coupled, "coupled", False), (pdm, "PDM", True)):
        joints = [_joint(model, f"{f}_mcp") for f in FINGERS]
        try:
            tendons = [model.element_ids.index(f"fdp_{f}") for f in FINGERS]
        except ValueError:
            raise ValueError(f"{name} model: needs elements {[f'fdp_{f}' for f in FINGERS]}") from None
        a = np.zeros((len(closing), len(model.joint_ids)))
        for f, j in zip(FINGERS, joints):
            a[:, j] = np.radians(np.minimum(closing, block_at_deg) if f == blocked else closing)
        sweeps.append((name, dashed, tendons, model.sweep(a)))
    ax = _axes(ax)
    failed = 0
    for n, (name, dashed, tendons, sw) in enumerate(sweeps):
        failed += int((~sw.converged).sum())
        for k, (f, e) in enumerate(zip(FINGERS, tendons)):
            force = np.where(sw.converged, sw.forces[:, e], np.nan)
            tag = " (blocked)" if f == blocked else ""
            line = _curve(ax, closing, force, index=4 * n + k, count=8, color=COLORS[k], dashed=dashed, label=f"{name}: {f}{tag}")
            at = sw.slack[:, e] & sw.converged
            ax.plot(closing[at], force[at], "o", ms=9, mfc="none", mec=line.get_color(), label="_slack")
    _unconverged_key(ax, failed)
    _slack_key(ax, "o", "tendon slack")
    ax.set_title(f"FDP tendon forces, {blocked} blocked at {block_at_deg:g}°")
    ax.set_xlabel("closing angle of the free fingers, MCP (deg)")
    ax.set_ylabel("tendon force (N)")
    _legend(ax)
    return ax
