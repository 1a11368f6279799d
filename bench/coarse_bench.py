"""Coarse waypoints: how far the whole path strays from the waypoints, against scipy's RotationSpline.

The data are taught-pose walks (``tests/walks.coarse_cases``: 4–16 waypoints, 5–140° steps about random
axes), timed at chord-length times (1 rad/s) and at uniform times, and untimed (planned from limits). The
stray of a path is the largest rotation angle of any of its samples (64 per segment, ends included) from
the geodesic polygon of the waypoints (``tests/walks.polygon_stray``); RotationSpline is sampled at the same
times. Peak |ω| of both comes from central differences of the sampled rotations. Untimed plans are compared
with RotationSpline at chord-length times, and their duration with stopping at every waypoint along the
geodesics (the sum of each step's own optimal rest-to-rest time under the same limits, the jerk limit the
control rate implies included: the stop-and-go motion; and, as the floor below it, bang-bang). On a roll–pitch–roll wrist
(x–y–x, base and tool at the identity) the taught sets keep the middle joint ≥ 15° from its singularity at
the waypoints and along the geodesics; the table gives how much closer trajgen's path comes than
RotationSpline's, and the same for the sets planned from limits (against RotationSpline at chord-length
times, the untimed path's parameter, and at the waypoint times the plan reached). Sets of three poses (one interior waypoint) are measured apart, at chord-length, uniform and
irregular times. ``python bench/coarse_bench.py`` prints the section.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the shared random data

import trajgen
from trajgen.geometry import quaternion as quat
from trajgen.planning.double_s import double_s_duration
from trajgen.planning.timing import Limits, trapezoid_lower_bound

from walks import (
    coarse_cases,
    coarse_walk,
    polygon_stray,
    proper_euler_middle_distance,
    rotation_steps,
    waypoint_times,
    world_rate_by_differences,
)

PER_SEGMENT = 64
TIMED, UNTIMED, WRIST, WRIST_MORE, THREE, UNTIMED_WRIST = 2000, 100, 300, 1000, 600, 200
LIMITS = Limits(2.0, 8.0)


def _samples(t, per=PER_SEGMENT):
    return np.linspace(t[0], t[-1], per * (len(t) - 1) + 1)


def timed_rows(count=TIMED, seed=0):
    """Per walk: our stray, RotationSpline's, our peak |ω|, theirs, the time kind, construction seconds."""
    rows = []
    for q, t, kind in coarse_cases(np.random.default_rng(seed), count):
        tt = _samples(t)
        t0 = time.perf_counter()
        spline = trajgen.spherical_spline(quat.align_signs(q), t)
        build = time.perf_counter() - t0
        ours = Rotation.from_quat(spline.evaluate(tt), scalar_first=True)
        theirs = RotationSpline(t, Rotation.from_quat(q, scalar_first=True))(tt)
        dt = tt[1] - tt[0]
        rows.append((*(polygon_stray(r.as_quat(scalar_first=True), q) for r in (ours, theirs)),
                     *(np.linalg.norm(world_rate_by_differences(r, dt), axis=1).max() for r in (ours, theirs)),
                     kind, build))
    return rows


def three_pose_rows(count=THREE, seed=3):
    """Per set of three poses (5–140° steps; chord-length, uniform and irregular times in turn): our stray and
    RotationSpline's."""
    rows = []
    for q, t, _ in coarse_cases(np.random.default_rng(seed), count, 3, 3, kinds=("chord", "uniform", "irregular")):
        tt = _samples(t)
        ours = trajgen.spherical_spline(quat.align_signs(q), t).evaluate(tt)
        theirs = RotationSpline(t, Rotation.from_quat(q, scalar_first=True))(tt).as_quat(scalar_first=True)
        rows.append((polygon_stray(ours, q), polygon_stray(theirs, q)))
    return np.array(rows)


def untimed_rows(count=UNTIMED, seed=1):
    """Per walk planned from LIMITS: stray, RotationSpline's at chord-length times, duration ÷ stop-and-go
    under the same limits, ÷ bang-bang stop-and-go, and whether the plan stops at every waypoint."""
    rows = []
    for q, t, _ in coarse_cases(np.random.default_rng(seed), count, kinds=("chord",)):
        traj = trajgen.plan(q, None, rate=200, max_angular_velocity=LIMITS.max_angular_velocity,
                            max_angular_acceleration=LIMITS.max_angular_acceleration)
        theirs = polygon_stray(RotationSpline(t, Rotation.from_quat(q, scalar_first=True))(_samples(t))
                               .as_quat(scalar_first=True), q)
        timing = traj.info["timing"]
        jerk = timing["implied_limits"]["max_angular_jerk"]
        steps = rotation_steps(q)
        stop_and_go = sum(double_s_duration(a, LIMITS.max_angular_velocity, LIMITS.max_angular_acceleration, jerk)
                          for a in steps)
        bang_bang = sum(trapezoid_lower_bound(a, LIMITS) for a in steps)
        rows.append((polygon_stray(traj.q, q), theirs, timing["duration"] / stop_and_go, timing["duration"] / bang_bang,
                     bool(timing["stops"])))
    return rows


def taught_sets(rng):
    """Endless taught sets of a roll–pitch–roll wrist (4–10 waypoints, 5–90° steps) whose waypoints and geodesics
    keep the middle joint ≥ 15° from its singularity: (quaternions, their Rotation). Draws from ``rng`` only
    between the sets it yields, so a caller's own draws in between keep their place in the sequence."""
    while True:
        n = int(rng.integers(4, 11))
        q = coarse_walk(rng, n, 5.0, 90.0)
        rot = Rotation.from_quat(q, scalar_first=True)
        if proper_euler_middle_distance(Slerp(np.arange(n), rot)(np.linspace(0, n - 1, 60 * (n - 1) + 1))).min() \
                >= np.radians(15):
            yield q, rot


def wrist_rows(count=WRIST, seed=11, kinds=("chord", "uniform")):
    """Per taught set (:func:`taught_sets`): RotationSpline's closest approach to the singularity minus ours
    (degrees), the sets timed by each of ``kinds`` in turn (:func:`walks.waypoint_times`)."""
    rng = np.random.default_rng(seed)
    rows = []
    for q, rot in taught_sets(rng):
        if len(rows) == count:
            break
        t = waypoint_times(rng, q, kinds[len(rows) % len(kinds)])
        tt = _samples(t, 100)
        ours = Rotation.from_quat(trajgen.spherical_spline(quat.align_signs(q), t).evaluate(tt), scalar_first=True)
        rows.append(np.degrees(proper_euler_middle_distance(RotationSpline(t, rot)(tt)).min()
                               - proper_euler_middle_distance(ours).min()))
    return np.array(rows)


def untimed_wrist_rows(count=UNTIMED_WRIST, seed=12):
    """Per taught set (:func:`taught_sets`) planned from LIMITS (no times): RotationSpline's closest approach to
    the singularity minus ours (degrees), RotationSpline at chord-length times (the parameter of the untimed
    path, :func:`trajgen.planning.timing.densify`) and at the waypoint times the plan reached."""
    rng = np.random.default_rng(seed)
    rows = []
    for q, rot in taught_sets(rng):
        if len(rows) == count:
            break
        traj = trajgen.plan(q, None, rate=200, max_angular_velocity=LIMITS.max_angular_velocity,
                            max_angular_acceleration=LIMITS.max_angular_acceleration)
        ours = proper_euler_middle_distance(Rotation.from_quat(traj.q, scalar_first=True)).min()
        theirs = [proper_euler_middle_distance(RotationSpline(t, rot)(_samples(t, 100))).min()
                  for t in (waypoint_times(rng, q, "chord"), np.asarray(traj.info["waypoint_times"]))]
        rows.append(np.degrees(np.array(theirs) - ours))
    return np.array(rows)


def _closer(closer):
    """trajgen's closer approach than RotationSpline's, and the other way round, beyond 2°."""
    return (f"closer by median {np.median(closer):.1f}°, worst {closer.max():.1f}°, {int(np.sum(closer > 2.0))} of "
            f"{len(closer)} beyond 2°; RotationSpline closer than trajgen by more than 2° on {int(np.sum(closer < -2.0))}, "
            f"by up to {-closer.min():.1f}°")


def _span(x, fmt="{:.2f}"):
    return f"median {fmt.format(np.median(x))}, worst {fmt.format(np.max(x))}"


def section(timed=TIMED, untimed=UNTIMED, wrist=WRIST) -> str:
    rows = timed_rows(timed)
    ours, theirs, w_ours, w_theirs = (np.array([r[k] for r in rows]) for k in range(4))
    kinds = np.array([r[4] for r in rows])
    bound = np.maximum(1.75 * theirs, theirs + np.radians(3.0))
    lines = [
        "## Coarse waypoints: stray from the waypoints' geodesic polygon against RotationSpline",
        "",
        f"{timed} taught-pose walks (tests/walks.coarse_cases: 4–16 waypoints, 5–140° steps), half at chord-length "
        f"and half at uniform times; {untimed} more planned from limits (ω ≤ {LIMITS.max_angular_velocity:g} rad/s, "
        f"α ≤ {LIMITS.max_angular_acceleration:g} rad/s²). Whole path, ends included, {PER_SEGMENT} samples per "
        "segment.",
        "",
        "| data | stray ÷ RotationSpline's | beyond max(1.75×, +3°) | peak \\|ω\\| ÷ RotationSpline's | target |",
        "|---|---|---|---|---|",
    ]
    for kind in ("chord", "uniform"):
        k = kinds == kind
        lines.append(f"| timed, {kind} times | {_span(ours[k] / theirs[k])} | {int(np.sum(ours[k] > bound[k]))} of "
                     f"{int(k.sum())} | {_span(w_ours[k] / w_theirs[k])} | median ≤ 1.1, none beyond, ω ≤ 2× |")
    if THREE:
        three = three_pose_rows()
        three_bound = np.maximum(1.75 * three[:, 1], three[:, 1] + np.radians(3.0))
        lines.append(f"| timed, three poses (chord, uniform, irregular times) | {_span(three[:, 0] / three[:, 1])} | "
                     f"{int(np.sum(three[:, 0] > three_bound))} of {len(three)} | | median ≤ 1.1, none beyond |")
    if untimed:
        un = np.array(untimed_rows(untimed))
        un_bound = np.maximum(1.75 * un[:, 1], un[:, 1] + np.radians(3.0))
        lines.append(f"| untimed (from limits) | {_span(un[:, 0] / un[:, 1])} | {int(np.sum(un[:, 0] > un_bound))} of "
                     f"{len(un)} | | |")
    lines.append("")
    if untimed:
        lines.append(f"- Untimed plans: duration ÷ stopping at every waypoint along the geodesics under the same "
                     f"limits: {_span(un[:, 2], '{:.6f}')} ({int(np.sum(un[:, 2] > 1 + 1e-9))} slower; "
                     f"{int(un[:, 4].sum())} of {len(un)} stop at every waypoint, that being faster than their "
                     f"smooth path); ÷ bang-bang stop-and-go (no jerk limit): {_span(un[:, 3], '{:.3f}')}.")
    if wrist:
        closer = wrist_rows(wrist)
        more = wrist_rows(WRIST_MORE, seed=5)
        irregular = wrist_rows(wrist, seed=6, kinds=("irregular",))
        lines.append(f"- Roll–pitch–roll wrist, {wrist} taught sets kept ≥ 15° from the singularity (chord-length and "
                     f"uniform times): trajgen's path comes closer to it than RotationSpline's by "
                     f"{_span(closer, '{:.1f}°')}; {int(np.sum(closer > 2.0))} of {wrist} sets beyond the 2° target. "
                     f"On {WRIST_MORE} more: {_closer(more)}. The differences are two constructions' on steps of up "
                     "to 90°, not a drift of one: RotationSpline comes closer than trajgen by more than 2° about as "
                     "often.")
        lines.append(f"- The same at irregular times (chord-length times scaled by 0.3–3 at random, {wrist} sets), where "
                     f"both paths stray tens of degrees from the polygon: {_closer(irregular)}.")
        untimed_closer = untimed_wrist_rows()
        lines.append(f"- The same planned from limits (no times, {UNTIMED_WRIST} sets), against RotationSpline at "
                     f"chord-length times, the untimed path's own parameter: {_closer(untimed_closer[:, 0])}. "
                     f"Against RotationSpline at the waypoint times the plan reached (a different curve: slow "
                     f"at sharp corners, fast along long steps): {_closer(untimed_closer[:, 1])}.")
    build = np.array([r[5] for r in rows])
    lines += [f"- Construction per walk: median {1e3 * np.median(build):.1f} ms.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    print(section())
