r"""Plans from limits with a bounded deviation: the blended geodesic polygon (:mod:`trajgen.splines.blended`), timed.

Each rest-to-rest stretch (between dwells and the corners where the motion must stop) is one blended path,
timed by :func:`trajgen.planning.timing.time_geometric`: the time-optimal speed profile on the path, averaged
into a C² law.

Without a jerk limit α must still ramp at the control rate (its step between samples at most
:data:`ALPHA_STEP` of α_max). α = α_u u̇² + ω_u ü changes through both terms:

* the averaged law's ü changes by at most (max ü* − min ü*) Δt / τ per sample Δt, and |ω_u| |ü*| ≤ α_max, so
  a window τ of at least :data:`ALPHA_SAMPLES` samples keeps that part to 2 α_max / :data:`ALPHA_SAMPLES`;
* in a blend the curvature rises from zero to its peak within the zone, so at the curvature-limited speed
  α_u u̇² changes like α_max · v / (zone length), whatever the window.

Both are bounded at once by the jerk: |α(t + Δt) − α(t)| ≤ max|dα/dt| Δt. The peak jerk of each timed piece
is measured (four points per sample and at the law's breakpoints, where the jerk's extremes sit) and the
piece is slowed by k = (peak / allowed)^{1/3} where it is above the allowed :data:`ALPHA_STEP` α_max · rate
(a uniform slow-down by k divides the jerk by k³).
"""

from __future__ import annotations

import numpy as np

from trajgen.errors import InputError
from trajgen.planning.timing import sample_rates, time_geometric
from trajgen.splines.blended import stretches, zone_lengths

#: the smallest averaging window, in control samples (see the module docstring)
ALPHA_SAMPLES = 25
#: the largest α step between control samples, as a fraction of α_max, that a piece is timed for
ALPHA_STEP = 0.095


def _ramped(piece, limits, rate):
    """The piece slowed so that α steps by at most :data:`ALPHA_STEP` α_max per sample, and the factor."""
    t = np.union1d(np.arange(0.0, piece.duration, 0.25 / rate), piece.breakpoints())
    peak = float(sample_rates(piece.fast(), t, order=3)["angular_jerk"].max())
    k = max(1.0, (peak / (ALPHA_STEP * limits.max_angular_acceleration * rate)) ** (1.0 / 3.0))
    return (piece.scaled(k) if k > 1.0 else piece), k


def check_max_deviation(value):
    """``max_deviation`` as a float (rad), or an :class:`InputError`."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputError(f"max_deviation must be an angle in rad (max_deviation_deg in degrees), got {value!r}") from None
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
    pieces, infos, index = [], [], []
    count = 0
    if holds.get(0, 0) > 0:
        index.append(0)
        count = 1
    for lo, hi, path in stretches(q, zones):
        piece, info = time_geometric(path.spline, path.grid_u, limits, wrist=wrist, min_window=ALPHA_SAMPLES / rate)
        if limits.max_angular_jerk is None:
            piece, info["alpha_ramp_slowdown"] = _ramped(piece, limits, rate)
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

