"""The same waypoints planned five ways and run through the MuJoCo wrist.

Methods (all on the waypoint times that trajgen's default plan chose, so only the curve differs):

* ``hermite5`` — :func:`trajgen.plan` default: C² quintic spherical Hermite spline, rest to rest, timed as
  :func:`trajgen.plan` times it (given times, or from the limits with the dwells held).
* ``paper`` — Luo & Wang's recursion (``method="paper"``); reported as infeasible where it does not exist.
* ``rotation_spline`` — ``scipy.spatial.transform.RotationSpline`` (C² cubic in the rotation vector). scipy's
  first and second derivatives are the *body*-frame rate :math:`\\omega_b` and its derivative (checked
  numerically against :math:`2 q^{*} \\otimes \\dot q`); the world-frame values are :math:`\\omega = R\\omega_b`
  and :math:`\\alpha = R\\dot\\omega_b + \\omega \\times R\\omega_b = R\\dot\\omega_b`.
* ``bounded`` — :func:`trajgen.plan` with ``max_deviation`` (default :data:`BOUNDED_DEG`): geodesics with
  blend zones at the corners, timed from the limits on its own path (so its duration differs); untimed
  waypoints only, a timed file reports it as not applicable.
* ``slerp`` — ``scipy`` ``Slerp``: geodesic segments at constant world-frame
  :math:`\\omega_i = \\log(R_{i+1} R_i^{T}) / (t_{i+1} - t_i)`; :math:`\\alpha = 0` except at the sample where a
  waypoint is crossed, which carries the velocity jump as :math:`\\Delta\\omega \\cdot \\text{rate}` (the
  impulse a servo bus actually sees).

Metrics per method: the :func:`sim.verify` tracking error (max, RMS), peak joint torque and pass/fail, and
the peak command jerk (``peak_angular_jerk``) :math:`\\max_k \\lVert \\alpha_{k+1} - \\alpha_k \\rVert \\cdot \\text{rate}` — a measurement of
the sampled command, as the servo receives it.

Dwells: a waypoint held for ``dwell[i]`` seconds (untimed) enters the other three methods twice, at its
arrival and at the end of the hold — the same input as a timed waypoint repeated with a later time. Slerp
and the recursion then stand still there (a constant segment); RotationSpline passes both knots but, being
one C² cubic through all of them, keeps moving between them: that is the method, and the table shows it.
"""

from __future__ import annotations

import dataclasses
import io

import numpy as np

from trajgen import Trajectory, sample_times
from trajgen.errors import InfeasibleSplineError, InputError, UnreachableError
from trajgen.extras import require
from trajgen.io import write_atomic
from trajgen.robot import Wrist, load_wrist

METHODS = ("hermite5", "paper", "rotation_spline", "slerp", "bounded")
#: the bounded row's max_deviation when none is given, degrees
BOUNDED_DEG = 2.0


@dataclasses.dataclass
class CompareResult:
    """Rows (one dict per method, JSON-ready), plus the trajectories and reports behind them."""

    rows: list[dict]
    trajectories: dict
    reports: dict
    waypoint_times: np.ndarray

    def to_json(self) -> dict:
        return {"waypoint_times": self.waypoint_times.tolist(), "methods": self.rows}


def held_waypoints(quats, dwell=None) -> tuple[np.ndarray, np.ndarray]:
    """The waypoints as a timed plan passes them: each held one (``dwell[i] > 0`` seconds) twice, at its
    arrival and at the end of its hold. Returns (points (M, 4), index (M,) of the waypoint each one is)."""
    quats = np.asarray(quats, float)
    holds = {int(i) for i, d in (dwell or {}).items() if float(d) > 0}
    index = np.concatenate([[i, i] if i in holds else [i] for i in range(len(quats))]).astype(int)
    return quats[index], index


def rotation_spline_trajectory(quats, times, rate) -> Trajectory:
    from scipy.spatial.transform import Rotation, RotationSpline

    rots = Rotation.from_quat(np.asarray(quats, float), scalar_first=True)
    spline = RotationSpline(np.asarray(times, float), rots)
    t = sample_times(times[-1] - times[0], rate, times[0])  # on the waypoints' clock, as trajgen.plan's
    te = np.minimum(t, times[-1])
    R = spline(te)
    omega = R.apply(spline(te, 1))
    alpha = R.apply(spline(te, 2))
    return Trajectory(t=t, q=R.as_quat(scalar_first=True), omega=omega, alpha=alpha,
                      info={"method": "rotation_spline"})


def slerp_trajectory(quats, times, rate) -> Trajectory:
    from scipy.spatial.transform import Rotation, Slerp

    times = np.asarray(times, float)
    rots = Rotation.from_quat(np.asarray(quats, float), scalar_first=True)
    t = sample_times(times[-1] - times[0], rate, times[0])
    te = np.minimum(t, times[-1])
    R = Slerp(times, rots)(te)
    seg_omega = (rots[1:] * rots[:-1].inv()).as_rotvec() / np.diff(times)[:, None]
    seg = np.clip(np.searchsorted(times, te, side="right") - 1, 0, len(times) - 2)
    omega = seg_omega[seg]
    omega[te >= times[-1]] = 0.0
    jumps = np.diff(np.vstack([np.zeros(3), omega]), axis=0)
    alpha = jumps * rate                       # zero inside segments, the velocity jump where one is crossed
    return Trajectory(t=t, q=R.as_quat(scalar_first=True), omega=omega, alpha=alpha, info={"method": "slerp"})


def peak_jerk(traj: Trajectory) -> float:
    return float(np.max(np.linalg.norm(np.diff(traj.alpha, axis=0), axis=1)) * traj.rate) if len(traj) > 1 else 0.0


def compare(quats, times=None, *, rate: float = 500.0, wrist: Wrist | None = None, model=None, joint_names=None,
            site=None, keyframe=None, **plan_options) -> CompareResult:
    """Plan ``quats`` ((N, 4), scalar-first) five ways (see the module docstring), verify each on ``wrist``
    (default: the shipped one), return the table. ``times``, ``rate`` and ``plan_options`` (the limits
    ``max_angular_velocity``, ``max_angular_acceleration``, ``max_angular_jerk``, ``dwell``, ... — what
    :meth:`trajgen.waypoints.waypoint_file.Waypoints.planner_options` gives) mean what they mean for
    :func:`trajgen.plan`, which makes the ``hermite5`` row; the other methods run through the waypoint times it
    reports (:func:`held_waypoints`), except ``bounded``: ``max_deviation`` (in ``plan_options``, default
    :data:`BOUNDED_DEG`) shapes that row alone, timed from the same limits on its own path. ``model``,
    ``joint_names``, ``site`` and ``keyframe`` verify on a user's MuJoCo model, as :func:`sim.verify.verify`
    does; ``wrist`` is then that model's wrist (its joint columns and limits)."""
    import trajgen

    wrist = wrist if wrist is not None else load_wrist()
    on_model = {} if model is None else {"model": model, "joint_names": joint_names, "site": site,
                                         "keyframe": keyframe}
    dwell = plan_options.get("dwell")
    max_deviation = plan_options.pop("max_deviation", None)
    if max_deviation is not None and times is not None:
        raise InputError("max_deviation bounds plans from limits, and these waypoints have times: leave out "
                         "the times or max_deviation_deg")
    default = trajgen.plan(quats, times, rate=rate, wrist=wrist, **plan_options)
    held, _ = held_waypoints(quats, dwell)
    knots = np.asarray(default.info["waypoint_times"], float)
    builders = {
        "paper": lambda: trajgen.plan(held, knots, rate=rate, method="paper"),
        "rotation_spline": lambda: rotation_spline_trajectory(held, knots, rate),
        "slerp": lambda: slerp_trajectory(held, knots, rate),
    }
    bound = np.radians(BOUNDED_DEG) if max_deviation is None else float(max_deviation)
    errors: dict = {}
    if times is None:
        builders["bounded"] = lambda: trajgen.plan(quats, rate=rate, wrist=wrist, max_deviation=bound,
                                                   **plan_options)
    else:
        errors["bounded"] = "not applicable: max_deviation plans from limits, and these waypoints have times"
    trajectories = {"hermite5": default, **_built(builders, errors)}
    rows, reports = [], {}
    for name in METHODS:
        row, report = _row(name, trajectories.get(name), errors.get(name), wrist, on_model, bound)
        rows.append(row)
        if report is not None:
            reports[name] = report
    return CompareResult(rows=rows, trajectories=trajectories, reports=reports, waypoint_times=knots)


def _built(builders, errors) -> dict:
    """The trajectory of each builder; one that is infeasible (or not finite) goes to ``errors`` instead."""
    out = {}
    for name, build in builders.items():
        try:
            traj = build()
            if not np.all(np.isfinite(traj.as_array())):
                raise InfeasibleSplineError("the construction produced non-finite samples")
            out[name] = traj
        except InfeasibleSplineError as exc:
            errors[name] = f"infeasible: {exc}"
    return out


def _row(name, traj, error, wrist, on_model, bound):
    """The table's row of one method and its verification report (None where it did not run)."""
    from sim.verify import verify

    row = {"method": name}
    if error is not None:
        row.update(status=error, passed=False)
        return row, None
    try:
        rep = verify(traj, wrist, **on_model)
    except UnreachableError as exc:
        row.update(status=f"unreachable: {exc}", passed=False)
        return row, None
    row.update(status="ok", passed=rep.passed, reasons=rep.reasons,
               peak_orientation_error_deg=rep.peak_orientation_error_deg,
               rms_orientation_error_deg=rep.rms_orientation_error_deg,
               peak_torque=rep.peak_torque_overall, peak_joint_velocity=rep.peak_joint_velocity_overall,
               peak_angular_jerk=peak_jerk(traj), duration=traj.duration)
    if name == "bounded":
        row.update(limits={"max_deviation": bound}, peak_deviation=max(traj.info["bounded"]["deviation_used"]))
    return row, rep


def format_table(result: CompareResult) -> str:
    head = f"{'method':<16}{'peak err °':>10}{'RMS err °':>10}{'peak τ N·m':>12}{'peak jerk':>12}{'duration s':>12}  result"
    lines = [head, "-" * len(head)]
    for r in result.rows:
        if r["status"] != "ok":
            lines.append(f"{r['method']:<16}{'—':>10}{'—':>10}{'—':>12}{'—':>12}{'—':>12}  {r['status'][:70]}")
            continue
        verdict = "pass" if r["passed"] else "FAIL: " + "; ".join(r["reasons"])[:60]
        lines.append(f"{r['method']:<16}{r['peak_orientation_error_deg']:>10.3f}{r['rms_orientation_error_deg']:>10.3f}"
                     f"{r['peak_torque']:>12.3f}{r['peak_angular_jerk']:>12.4g}{r['duration']:>12.3f}  {verdict}")
    return "\n".join(lines)


def plot_comparison(result: CompareResult, path) -> None:
    """PNG with commanded |ω|, orientation error and peak joint torque over time, one line per method."""
    matplotlib = require("matplotlib", "the comparison figure")

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for name, rep in result.reports.items():
        traj = result.trajectories[name]
        axes[0].plot(traj.t, np.linalg.norm(traj.omega, axis=1), lw=1, label=name)
        axes[1].plot(rep.t, rep.error_deg, lw=1, label=name)
        axes[2].plot(rep.t, np.max(np.abs(rep.torque), axis=1), lw=1, label=name)
    for t in result.waypoint_times:
        for ax in axes:
            ax.axvline(t - result.waypoint_times[0], color="0.85", lw=0.6, zorder=0)
    axes[0].set_ylabel("|ω| commanded (rad/s)")
    axes[1].set_ylabel("orientation error (deg)")
    axes[2].set_ylabel("max |joint torque| (N·m)")
    axes[2].set_xlabel("time (s)")
    for ax in axes:
        ax.legend(fontsize=8)
    fig.suptitle("Same waypoints, five planners, simulated wrist", fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    write_atomic(path, buf.getvalue())
