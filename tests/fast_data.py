"""Splines that are hard for a fitted evaluator: rough walks, bursts of close waypoints next to long steps,
dwells and rest ends (test data for the fast polynomial form)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from trajgen.geometry import quaternion as quat
from trajgen.splines.hermite_spline import spherical_spline

from walks import random_walk_quats


def steps_to_quats(angles_rad, rng):
    """Orientations from the identity by steps of the given rotation angles about random axes."""
    axes = rng.normal(size=(len(angles_rad), 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    steps = Rotation.from_rotvec(axes * np.asarray(angles_rad)[:, None]).as_quat(scalar_first=True)
    q = [np.array([1.0, 0.0, 0.0, 0.0])]
    for s in steps:
        q.append(quat.multiply(s, q[-1]))
    return quat.align_signs(np.array(q))


def rough_walk(count=300, seed=0):
    """1°–90° steps about random axes every 0.05–0.15 s."""
    rng = np.random.default_rng(seed)
    q, _ = random_walk_quats(count, seed, 1.0, 90.0)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.15, count - 1))])
    return spherical_spline(quat.align_signs(q), t)


def bursts_and_long_steps(count=300, seed=1):
    """Runs of waypoints 0.001°–0.01° apart 5 ms apart between long steps of 40°–80° over 0.3–1 s, a dwell
    in the middle; rest at both ends."""
    rng = np.random.default_rng(seed)
    burst = rng.uniform(size=count - 1) < 0.5
    angles = np.radians(np.where(burst, rng.uniform(1e-3, 1e-2, count - 1), rng.uniform(40, 80, count - 1)))
    h = np.where(burst, 0.005, rng.uniform(0.3, 1.0, count - 1))
    q = steps_to_quats(angles, rng)
    t = np.concatenate([[0.0], np.cumsum(h)])
    mid = count // 2  # a dwell: the waypoint repeated 0.4 s later
    q = np.insert(q, mid, q[mid], axis=0)
    t = np.insert(t, mid + 1, t[mid] + 0.4)
    t[mid + 2:] += 0.4
    return spherical_spline(q, t)


def smooth_uniform(count=200, seed=2):
    """Small 1°–5° steps at a uniform 0.1 s, clamped to rest at both ends (the plan-from-limits shape)."""
    rng = np.random.default_rng(seed)
    q = steps_to_quats(np.radians(rng.uniform(1, 5, count - 1)), rng)
    zero = np.zeros(4)
    return spherical_spline(q, 0.1 * np.arange(count), velocity=(zero, zero), acceleration=(zero, zero))


CASES = {"rough walk": rough_walk, "bursts and long steps": bursts_and_long_steps, "smooth uniform": smooth_uniform}
