"""Random test and bench data: geodesic walks on S^m and random-walk orientations."""

from __future__ import annotations

import math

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


def coarse_walk(rng, count, lo_deg=5.0, hi_deg=140.0):
    """Taught-pose waypoints: ``count`` orientations with steps of lo..hi degrees about random axes, random
    quaternion signs (scalar-first (count, 4))."""
    ang = np.deg2rad(rng.uniform(lo_deg, hi_deg, count - 1))
    axes = rng.normal(size=(count - 1, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    steps = Rotation.from_rotvec(ang[:, None] * axes)
    r = [Rotation.random(random_state=rng)]
    for s in steps:
        r.append(s * r[-1])
    q = Rotation.concatenate(r).as_quat(scalar_first=True)
    return q * rng.choice([-1.0, 1.0], size=count)[:, None]


def waypoint_times(rng, q, kind, speed=1.0):
    """Waypoint times from 0 for orientations ``q``: "chord" (proportional to the rotation angle of each
    step at ``speed`` rad/s, at least 1 ms), "uniform" (the mean chord time each) or "irregular" (chord
    times scaled by 0.3-3 at random)."""
    steps = rotation_steps(q)
    gaps = np.maximum(steps / speed, 1e-3)
    if kind == "uniform":
        gaps = np.full_like(gaps, gaps.mean())
    elif kind == "irregular":
        gaps = gaps * rng.uniform(0.3, 3.0, gaps.size)
    elif kind != "chord":
        raise ValueError(f"unknown time kind {kind!r}")
    return np.concatenate([[0.0], np.cumsum(gaps)])


def rotation_steps(q):
    """Rotation angle (rad) of each step between consecutive scalar-first quaternions."""
    d = np.abs(np.einsum("ij,ij->i", q[:-1], q[1:]))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


def polygon_stray(path, waypoints, chunk=4096):
    """Largest rotation angle (rad) from the samples ``path`` (M, 4) to the geodesic polygon of
    ``waypoints`` (N, 4), both scalar-first, signs free.

    On S³ the nearest point of the great circle through a and b to x is the normalised projection of x onto
    span(a, b); where it falls outside the arc the nearest point is an end. The rotation angle is twice the
    S³ angle, minimised over ±x (q and −q are one rotation).
    """
    w = np.array(waypoints, float)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    for i in range(1, len(w)):                           # shortest arcs between neighbours
        if w[i - 1] @ w[i] < 0:
            w[i] = -w[i]
    a, b = w[:-1], w[1:]
    # orthonormal basis (a, e) of each segment's plane
    e = b - np.einsum("ij,ij->i", a, b)[:, None] * a
    en = np.linalg.norm(e, axis=1)
    e = np.where(en[:, None] > 1e-15, e / np.where(en > 1e-15, en, 1.0)[:, None], 0.0)
    arc = np.arctan2(en, np.einsum("ij,ij->i", a, b))
    worst = 0.0
    x_all = np.asarray(path, float)
    x_all = x_all / np.linalg.norm(x_all, axis=1, keepdims=True)
    for lo in range(0, len(x_all), chunk):
        x = x_all[lo:lo + chunk]
        ca, ce = x @ a.T, x @ e.T                       # (M, N) coordinates in each plane
        best = np.full(len(x), np.inf)
        for sign in (1.0, -1.0):
            phi = np.arctan2(sign * ce, sign * ca)       # angle of the projection along the arc
            r = np.hypot(ca, ce)
            inside = (phi >= 0) & (phi <= arc[None, :])
            d_in = np.arccos(np.clip(r, 0.0, 1.0))
            d_a = np.arccos(np.clip(sign * ca, -1.0, 1.0))
            d_b = np.arccos(np.clip(sign * (x @ b.T), -1.0, 1.0))
            d = np.where(inside, d_in, np.minimum(d_a, d_b))
            best = np.minimum(best, d.min(axis=1))
        worst = max(worst, float(best.max()))
    return 2.0 * worst


def steps_walk(rng, angles):
    """Orientations (len(angles) + 1, 4), scalar-first, from a random start by steps of the given rotation
    angles (rad) about random axes, signs aligned (flip them with :func:`flip_signs`)."""
    axes = rng.normal(size=(len(angles), 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    r = [Rotation.random(random_state=rng)]
    for s in Rotation.from_rotvec(np.asarray(angles)[:, None] * axes):
        r.append(s * r[-1])
    return quat.align_signs(Rotation.concatenate(r).as_quat(scalar_first=True))


def flip_signs(rng, q, p=0.5):
    """q with each row negated at random (probability ``p``): the same rotations, the other cover."""
    return q * np.where(rng.random(len(q)) < p, -1.0, 1.0)[:, None]


def micro_walk(rng, count, lo=1e-6, hi=1e-3):
    """Tiny steps of ``lo``..``hi`` rad (log-uniform): a sensor's jitter, a nearly still recording."""
    return steps_walk(rng, np.exp(rng.uniform(np.log(lo), np.log(hi), count - 1)))


def half_turn_walk(rng, count, lo_deg=170.0, hi_deg=179.9):
    """Steps just short of a half turn, where the shortest rotation is about to change direction."""
    return steps_walk(rng, np.deg2rad(rng.uniform(lo_deg, hi_deg, count - 1)))


def burst_times(rng, count, fast=(0.005, 0.05), slow=(0.3, 2.0)):
    """Waypoint times from 0 in bursts: runs of 2-8 gaps of ``fast`` seconds between single ``slow`` gaps."""
    gaps = []
    while len(gaps) < count - 1:
        gaps.append(rng.uniform(*slow))
        gaps.extend(rng.uniform(*fast, rng.integers(2, 9)))
    return np.concatenate([[0.0], np.cumsum(gaps[: count - 1])])


def with_dwells(rng, q, times, count):
    """Up to ``count`` waypoints repeated with a later time (0.1-1 s later): timed dwells. Returns (q, times)
    with the repeats inserted and every later time moved by the holds."""
    q, times = list(q), list(times)
    for i in sorted(rng.choice(len(q), size=min(count, len(q)), replace=False), reverse=True):
        hold = rng.uniform(0.1, 1.0)
        q.insert(i + 1, q[i])
        times = times[: i + 1] + [times[i] + hold] + [t + hold for t in times[i + 1:]]
    return np.array(q), np.array(times)


def coarse_cases(rng, count, lo_count=4, hi_count=16, kinds=("chord", "uniform"), lo_deg=5.0, hi_deg=140.0):
    """``count`` coarse taught-pose walks of ``lo_count``–``hi_count`` waypoints (:func:`coarse_walk`), timed
    by turns with each of ``kinds`` (:func:`waypoint_times`): a list of (quaternions, times, kind)."""
    cases = []
    for i in range(count):
        q = coarse_walk(rng, int(rng.integers(lo_count, hi_count + 1)), lo_deg, hi_deg)
        kind = kinds[i % len(kinds)]
        cases.append((q, waypoint_times(rng, q, kind), kind))
    return cases


def world_rate_by_differences(rotations, dt):
    """ω (M−2, 3) of sampled scipy ``Rotation``s at a step ``dt`` by central differences of the rotations
    themselves, log(R_{k+1} R_{k−1}ᵀ) / 2dt (world frame), independent of any derivative code."""
    return (rotations[2:] * rotations[:-2].inv()).as_rotvec() / (2.0 * dt)


def proper_euler_middle_distance(rotations):
    """Distance (rad) of a roll–pitch–roll (x, y, x) wrist's middle joint from its singularity, for a wrist
    with base and tool frames at the identity: R = Rx(a) Ry(b) Rx(c) has R₀₀ = cos b, singular at b = 0, π,
    so the distance is min(b, π − b) with b = arccos R₀₀ (read here as atan2 of |R x̂ × x̂| and R₀₀)."""
    m = rotations.as_matrix()
    b = np.arctan2(np.hypot(m[:, 1, 0], m[:, 2, 0]), m[:, 0, 0])
    return np.minimum(b, np.pi - b)


def reframed(q, rng):
    """``q`` seen from a random frame: R ⊗ q ⊗ S for random unit R, S (an isometry of the path)."""
    r, s = (Rotation.random(random_state=rng).as_quat(scalar_first=True) for _ in range(2))
    return quat.multiply(quat.multiply(r[None], q), s[None])


def one_ulp(q, rng):
    """``q`` with one random component moved by one ulp, up or down."""
    out = q.copy()
    i = rng.integers(out.size)
    out.flat[i] = np.nextafter(out.flat[i], np.inf if rng.random() < 0.5 else -np.inf)
    return out


def _log_uniform(rng, lo, hi):
    return math.exp(rng.uniform(math.log(lo), math.log(hi)))


def geodesic_moves(rng, max_periods):
    """Random rest-to-rest moves along a geodesic over the whole space, endlessly: angle φ log-uniform from
    1e-4 rad to 179°, limits (ω 0.05–50, α 0.1–1000, jerk 1–10⁵) and the rate (50–2000 Hz) log-uniform, so
    the jerk phases run from many periods down to a small part of one; only moves whose double-S optimum
    (tests/jerk_optimum.py) lasts at most ``max_periods`` periods. Yields (rate, v, a, j, axis, q0, q1,
    optimum), q0 and q1 scipy Rotations."""
    from jerk_optimum import optimal_duration

    while True:
        rate = _log_uniform(rng, 50.0, 2000.0)
        v, a, j = _log_uniform(rng, 0.05, 50.0), _log_uniform(rng, 0.1, 1000.0), _log_uniform(rng, 1.0, 1e5)
        phi = _log_uniform(rng, 1e-4, math.radians(179.0))
        optimum = optimal_duration(phi, v, a, j)
        if optimum * rate > max_periods:
            continue
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        q0 = Rotation.random(random_state=rng)
        yield rate, v, a, j, axis, q0, Rotation.from_rotvec(phi * axis) * q0, optimum
