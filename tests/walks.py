"""Random test and bench data: geodesic walks on S^m and random-walk orientations."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from trajgen.geometry import quaternion as quat
from trajgen.geometry import sphere


def sphere_walk(rng, m, steps, lo, hi):
    """steps + 1 points on S^m: a random start, then geodesic steps of random direction and length in
    [lo, hi] (``rng`` is a ``numpy.random.Generator``)."""
    z = [rng.normal(size=m + 1)]
    z[0] /= np.linalg.norm(z[0])
    for _ in range(steps):
        v = sphere.project_tangent(z[-1], rng.normal(size=m + 1))
        z.append(sphere.exp_map(z[-1], rng.uniform(lo, hi) * v / np.linalg.norm(v)))
    return np.array(z)


def random_walk_quats(count, seed, lo_deg=1.0, hi_deg=60.0):
    """Random-walk orientations: steps of lo..hi degrees about random axes, random quaternion signs."""
    rng = np.random.default_rng(seed)
    ang = np.deg2rad(rng.uniform(lo_deg, hi_deg, count - 1))
    axes = rng.normal(size=(count - 1, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    steps = Rotation.from_rotvec(ang[:, None] * axes).as_quat(scalar_first=True)
    q = np.empty((count, 4))
    q[0] = Rotation.random(random_state=seed).as_quat(scalar_first=True)
    for i in range(count - 1):
        q[i + 1] = quat.multiply(steps[i], q[i])
        q[i + 1] /= np.linalg.norm(q[i + 1])
    signs = rng.choice([-1.0, 1.0], size=count)
    return q * signs[:, None], ang


def rough_walk(seed, count):
    """Rough waypoints like a teleoperation recording: ``count`` orientations with steps of 2-80° about
    random axes, bursts of 3-8 waypoints 40-80 ms apart between long steps (0.3-1.2 s), and alternating
    quaternion signs. Returns (quaternions (count, 4) scalar-first, times (count,) from 0)."""
    rng = np.random.default_rng(seed)
    ang = np.deg2rad(rng.uniform(2.0, 80.0, count - 1))
    axes = rng.normal(size=(count - 1, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    q = np.empty((count, 4))
    q[0] = Rotation.random(random_state=seed).as_quat(scalar_first=True)
    steps = Rotation.from_rotvec(ang[:, None] * axes).as_quat(scalar_first=True)
    for i in range(count - 1):
        q[i + 1] = quat.multiply(steps[i], q[i])
        q[i + 1] /= np.linalg.norm(q[i + 1])
    gaps = []
    while len(gaps) < count - 1:
        gaps.append(rng.uniform(0.3, 1.2))
        gaps.extend(rng.uniform(0.04, 0.08, rng.integers(3, 9)))
    times = np.concatenate([[0.0], np.cumsum(gaps[: count - 1])])
    return q * np.where(np.arange(count) % 2 == 1, -1.0, 1.0)[:, None], times
