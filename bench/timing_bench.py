"""Timing from limits against the optimum: trajgen against toppra on the same path.

1. **toppra** (time-optimal path parametrisation, bang-bang: a floor no C² law reaches) on the *same* geometric
   path: the planner's own free-end chord-length spline γ(u) through the densified waypoints, handed to
   toppra as a custom path class that returns γ's exact u-derivatives, on the planner's own grid.
   - Tool limits |ω| ≤ ω_max, |α| ≤ α_max are norms; toppra takes linear constraints. They are presented as
     |d_k · ω| ≤ ω_max and |d_k · α| ≤ α_max for ``DIRECTIONS`` unit directions d_k spread over a hemisphere
     (a virtual path of that many "joints" with derivatives d_k · ω_u, d_k · α_u): an outer polytope of the
     ball, so toppra's time is a lower bound of the norm-limited optimum (within the polytope's factor,
     ≤ 1/cos of its largest gap, printed below).
   - Joint limits (the shipped wrist): the joint path θ(u) by the wrist's inverse kinematics, θ_u and θ_uu
     exact; boxes, as toppra takes them. toppra has no jerk limit; trajgen's plan keeps the wrist's joint jerk
     limit too (and is shown without it).
   Ratio = trajgen's planned duration (sampled at 1 kHz, all limits met on the samples) ÷ toppra's.

Single moves against ruckig, and the random-input measures, are in :mod:`moves_bench`.

Run alone: ``python bench/timing_bench.py`` (needs the ``bench`` extra: toppra).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the shared random data

from scipy.spatial.transform import Rotation

from trajgen.geometry import quaternion as quat
from trajgen.planning import timing
from trajgen.planning.planner import plan

DIRECTIONS = 200
RATE = 1000.0


def hemisphere(n):
    """n unit vectors spread over the upper hemisphere (Fibonacci lattice), and the largest angle from any
    unit vector to the nearest ±d_k (estimated on 20 000 random directions)."""
    k = np.arange(n) + 0.5
    z = k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    d = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    probe = np.random.default_rng(0).normal(size=(20_000, 3))
    probe /= np.linalg.norm(probe, axis=1, keepdims=True)
    gap = np.arccos(np.clip(np.abs(probe @ d.T).max(axis=1), -1, 1)).max()
    return d, gap


def toppra_duration(q, w, a, wrist=None):
    """toppra's optimal time on the planner's path through ``q`` (see the module docstring)."""
    q = quat.align_signs(q)
    dense, _ = timing.densify(q)
    path, point_u = timing.geometric_path(dense)
    return toppra_on_path(path, point_u, w, a, wrist)


def toppra_on_path(path, point_u, w, a, wrist=None):
    """toppra's optimal time along any geometric path γ(u) (``derivatives(u, 2)``) over the knots ``point_u``,
    on the planner's own grid for it."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    from trajgen.robot.kinematics import inverse_kinematics, joint_rates

    limits = timing.Limits(w, a)
    rates, _ = timing.refined_profile(path, point_u, timing._bounds(limits, wrist, 1.0, 1.0), wrist)
    d, _ = hemisphere(DIRECTIONS)
    joints = 0 if wrist is None else 3

    class PlannerPath(ta.interpolator.AbstractGeometricPath):
        def __call__(self, s, order=0):
            s = np.atleast_1d(np.asarray(s, float))
            if order == 0:
                out = np.zeros((len(s), self.dof))
            else:
                x, g1, g2 = path.derivatives(s, 2)
                om, al = quat.angular_velocity(x, g1), quat.angular_acceleration(x, g2)
                cols = [(om if order == 1 else al) @ d.T]
                if wrist is not None:
                    ju, juu = joint_rates(wrist, inverse_kinematics(wrist, x), om, al)
                    cols.append(ju if order == 1 else juu)
                out = np.hstack(cols) if order in (1, 2) else np.zeros((len(s), self.dof))
            return out

        @property
        def dof(self):
            return DIRECTIONS + joints

        @property
        def path_interval(self):
            return np.array([point_u[0], point_u[-1]])

        @property
        def waypoints(self):
            return None

    vlim = np.full(DIRECTIONS + joints, w)
    alim = np.full(DIRECTIONS + joints, a)
    if wrist is not None:
        vlim[DIRECTIONS:] = wrist.max_joint_velocity
        alim[DIRECTIONS:] = wrist.max_joint_acceleration
    instance = algo.TOPPRA([constraint.JointVelocityConstraint(vlim), constraint.JointAccelerationConstraint(alim)],
                           PlannerPath(), gridpoints=rates.u, parametrizer="ParametrizeConstAccel")
    traj = instance.compute_trajectory(0, 0)
    if traj is None:
        raise RuntimeError("toppra found no parametrisation")
    return float(traj.duration)


def timing_cases():
    from trajgen.io.configs import config_path
    from trajgen.waypoints.waypoint_file import load_waypoints

    from walks import random_walk_quats

    cases = [(f"random walk, 20 waypoints, seed {s}", random_walk_quats(20, seed=s, lo_deg=5, hi_deg=60)[0], False)
             for s in range(4)]
    # seeds whose path stays inside the shipped wrist's pitch range (seed 2 leaves it)
    cases += [(f"walk about home, 20 waypoints, seed {s}", home_walk(20, s), True) for s in (0, 1, 3)]
    cases.append(("demo tour (13 waypoints, no dwell)", load_waypoints(config_path("demo.yaml")).quats, True))
    return cases


def home_walk(n, seed, radius=1.0):
    """Orientations within ``radius`` rad of home (where the shipped wrist reaches): random rotation vectors,
    each 0.15–0.8 rad from the previous one, kept inside the ball."""
    rng = np.random.default_rng(seed)
    r = [np.zeros(3)]
    while len(r) < n:
        step = rng.normal(size=3)
        nxt = r[-1] + rng.uniform(0.15, 0.8) * step / np.linalg.norm(step)
        if np.linalg.norm(nxt) <= radius:
            r.append(nxt)
    return Rotation.from_rotvec(r).as_quat(scalar_first=True)


def timing_table():
    from trajgen.robot.wrist import load_wrist

    wrist = load_wrist()
    free = dataclasses.replace(wrist, max_joint_jerk=None)
    rows = ["| path | limits | toppra (s) | trajgen (s) | ratio | trajgen, plan time (s) |", "|---|---|---|---|---|---|"]
    ratios = {"tool": [], "wrist": [], "wrist, no joint jerk limit": []}
    for name, q, reachable in timing_cases():
        for label, w, a, wr in (("tool", 2.0, 5.0, None), ("wrist", 3.0, 30.0, wrist),
                                ("wrist, no joint jerk limit", 3.0, 30.0, free)):
            if label != "tool" and not reachable:
                continue  # the walks from a random start leave the wrist's joint ranges
            try:
                t0 = time.perf_counter()
                ours = plan(q, None, rate=RATE, max_angular_velocity=w, max_angular_acceleration=a, wrist=wr)
                elapsed = time.perf_counter() - t0
                floor = toppra_duration(q, w, a, None if wr is None else wrist)
            except Exception as exc:
                rows.append(f"| {name} | {label} | — | — | {type(exc).__name__}: {exc} | — |")
                continue
            ratio = ours.duration / floor
            ratios[label].append(ratio)
            lim = f"ω {w:g}, α {a:g}" + ("" if wr is None else " + joints")
            rows.append(f"| {name} | {label}: {lim} | {floor:.3f} | {ours.duration:.3f} | {ratio:.3f} | {elapsed:.2f} |")
    _, gap = hemisphere(DIRECTIONS)
    summary = ", ".join(f"{k} {min(v):.3f}–{max(v):.3f}×" for k, v in ratios.items() if v)
    return rows, summary, gap


def section() -> str:
    """The Markdown section of ``make bench``."""
    rows, summary, gap = timing_table()
    return "\n".join([
        "## Timing from limits against toppra", "",
        f"trajgen's duration ÷ toppra's optimum on the same geometric path ({summary}). toppra is bang-bang, a "
        f"floor no C² motion reaches; tool norms are given to it as {DIRECTIONS} directional limits (an outer "
        f"polytope, at most {1 / np.cos(gap) - 1:.2%} beyond the ball), so its time is a lower bound. "
        f"Samples at {RATE:g} Hz; limits in rad/s, rad/s², wrist: configs/wrist.yaml. Without a jerk limit "
        "(the tool rows, and the wrist without its joint-jerk limit) the control rate implies one "
        "(`timing.control_rate_limits`).", "",
        *rows, ""])


if __name__ == "__main__":
    print(section())
