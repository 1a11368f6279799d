r"""Plans from limits with a bounded deviation: the blended geodesic polygon (:mod:`trajgen.splines.blended`), timed.

Each rest-to-rest stretch (between dwells and the corners where the motion must stop) is one blended path,
timed by :func:`trajgen.planning.timing.time_geometric`: the time-optimal speed profile on the path, averaged
into a C² law. Without a jerk limit the averaging window is at least :data:`ALPHA_SAMPLES` control samples:
the averaged law's ü changes by at most (max ü* − min ü*) Δt / τ per sample Δt, and |ω_u| |ü*| ≤ α_max, so α
steps by at most 2 α_max / :data:`ALPHA_SAMPLES` (8 % of the limit) between samples, plus the small change of
α_u x across one sample.
"""

from __future__ import annotations

import numpy as np

from trajgen.errors import InputError
from trajgen.planning.timing import time_geometric
from trajgen.splines.blended import blended_path, zone_lengths

#: the smallest averaging window, in control samples (see the module docstring)
ALPHA_SAMPLES = 25


def check_max_deviation(value):
    """``max_deviation`` as a float (rad), or an :class:`InputError`."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputError(f"max_deviation must be an angle in rad (max_deviation_deg in degrees), got {value!r}")
    if not np.isfinite(value) or value < 0:
        raise InputError(f"max_deviation must be a non-negative angle in rad, got {value}")
    return value


def bounded_pieces(q, limits, wrist, holds, max_deviation, rate):
    """Rest-to-rest retimed pieces of the blended path through aligned waypoints ``q`` and their holds (as
    :func:`trajgen.planning.planner._untimed_pieces` returns them), and the deviation report for ``info``.

    ``holds`` is {waypoint index: seconds} (validated); the motion rests at held waypoints and at corners
    that turn back on themselves."""
    n = len(q)
    zones = zone_lengths(q, max_deviation, stops=[i for i in holds if 0 < i < n - 1])
    cuts = [i for i in range(1, n - 1) if zones.stop[i]]
    bounds = [0, *cuts, n - 1]
    pieces, infos, index = [], [], []
    count = 0
    if holds.get(0, 0) > 0:
        index.append(0)
        count = 1
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        path = blended_path(q[lo:hi + 1], _restrict(zones, lo, hi))
        piece, info = time_geometric(path.spline, path.grid_u, limits, wrist=wrist, min_window=ALPHA_SAMPLES / rate)
        info["waypoints"] = [lo, hi]
        pieces.append(piece)
        infos.append(info)
        index.extend(count + path.waypoint_index)
        count += len(path.grid_u)
    if holds.get(n - 1, 0) > 0:
        index.append(count)
    gaps = [holds.get(0, 0.0), *(holds.get(c, 0.0) for c in cuts), holds.get(n - 1, 0.0)]
    report = {"max_deviation": float(max_deviation), "deviation_used": zones.deviation.tolist(),
              "zone_length": (2.0 * zones.length).tolist(), "stops": [int(i) for i in np.flatnonzero(zones.stop)]}
    return pieces, gaps, [int(i) for i in index], infos, report


def _restrict(zones, lo, hi):
    """The zones of waypoints lo … hi, with rest (no zone) at both ends."""
    import dataclasses

    length = zones.length[lo:hi + 1].copy()
    length[[0, -1]] = 0.0
    return dataclasses.replace(zones, length=length)
