r"""Plans from limits with a bounded deviation: the blended geodesic polygon (:mod:`trajgen.splines.blended`), timed.

Each rest-to-rest stretch (between dwells and the corners where the motion must stop) is one blended path,
timed by ``trajgen.planning.timing.time_geometric``: the time-optimal speed profile on the path, averaged
into a C² law.

The limits carry their jerk limits (without one given, the planner's
:func:`trajgen.planning.timing.control_rate_limits` implies one from the control rate), so α steps between
control samples by at most a tenth of α_max here as on every plan from limits.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.errors import InputError
from trajgen.planning.timing import time_geometric
from trajgen.splines.blended import stretches, zone_lengths


def _paths(q, max_deviation, stops, wrist):
    """Zones, the rest-to-rest stretches and, with a wrist whose singularity margin the path would enter, the
    stretches bent out of it (:mod:`trajgen.planning.wrist_room`). Near a bend the blends' bound is lowered by
    the bend (down to a stop at the corner), so that blend and bend together stay within ``max_deviation``:
    the distances add at most, corner by corner.

    Returns the zones, ``[(lo, hi, BlendedPath)]`` and the report of the bends: per bent stretch its
    waypoints, the legs (pairs of waypoints) the bend reaches and the largest displacement (rotation angle)."""
    bound = np.full(len(q), float(max_deviation))
    for _ in range(6):
        zones = zone_lengths(q, bound, stops)
        parts = stretches(q, zones)
        if wrist is None:
            return zones, parts, []
        from trajgen.planning.wrist_room import make_room

        bent, room = [], []
        moved_at = np.zeros(len(q))  # per waypoint, the largest bend reaching a leg next to it
        failed = None
        for lo, hi, path in parts:
            spline, moved, where, why = make_room(path.spline, wrist)
            failed = failed or why
            bent.append((lo, hi, dataclasses.replace(path, spline=spline)))
            if moved > 0:
                legs = _legs_reached(path, where, lo)
                room.append({"waypoints": [lo, hi], "legs": legs, "deviation": moved})
                for leg in legs:
                    moved_at[leg] = np.maximum(moved_at[leg], moved)
        moved = float(moved_at.max())
        over = zones.deviation + moved_at > max_deviation
        if not over.any():
            return zones, bent, room
        if not np.any(bound[over] > 0):
            break  # the corners near the bend already stop: the polygon itself needs more room than allowed
        bound = np.where(over, np.maximum(max_deviation - 1.05 * moved_at, 0.0), bound)
    if failed:
        raise InputError(failed)
    raise InputError(f"keeping the wrist out of its singularity margin moves the path "
                     f"{np.degrees(moved):.2f} deg, more than max_deviation {np.degrees(max_deviation):.2f} deg "
                     "allows: raise max_deviation or move the waypoints away from the singularity")


def _legs_reached(path, where, lo):
    """The legs [i, i + 1] (waypoint indices of the whole plan) that hold the parameters ``where`` of the path."""
    way_u = path.grid_u[path.waypoint_index]
    legs = np.unique(np.clip(np.searchsorted(way_u, where, side="right") - 1, 0, len(way_u) - 2))
    return [[int(lo + i), int(lo + i + 1)] for i in legs]


def check_max_deviation(value):
    """``max_deviation`` as a float (rad), or an :class:`InputError`."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputError(f"max_deviation must be an angle in rad (max_deviation_deg in degrees), got {value!r}") from None
    if not np.isfinite(value) or value < 0:
        raise InputError(f"max_deviation must be a non-negative angle in rad, got {value}")
    return value


def bounded_pieces(q, limits, wrist, holds, max_deviation):
    """Rest-to-rest retimed pieces of the blended path through aligned waypoints ``q`` and their holds (as
    the planner's untimed pieces are), and the deviation report for ``info``.

    ``holds`` is {waypoint index: seconds} (validated); the motion rests at held waypoints and at corners
    that turn back on themselves."""
    n = len(q)
    zones, parts, room = _paths(q, max_deviation, [i for i in holds if 0 < i < n - 1], wrist)
    cuts = [i for i in range(1, n - 1) if zones.stop[i]]
    pieces, infos, index = [], [], []
    count = 0
    if holds.get(0, 0) > 0:
        index.append(0)
        count = 1
    for lo, hi, path in parts:
        piece, info = time_geometric(path.spline, path.grid_u, limits, wrist=wrist)
        info["waypoints"] = [lo, hi]
        pieces.append(piece)
        infos.append(info)
        # a waypoint where the motion stops without a hold is passed once (a held one twice: arrival, departure)
        start = 1 if lo > 0 and holds.get(lo, 0) == 0 else 0
        index.extend(count + path.waypoint_index[start:])
        count += len(path.grid_u)
    if holds.get(n - 1, 0) > 0:
        index.append(count)
    gaps = [holds.get(0, 0.0), *(holds.get(c, 0.0) for c in cuts), holds.get(n - 1, 0.0)]
    report = {"limits": {"max_deviation": float(max_deviation)}, "deviation_used": zones.deviation.tolist(),
              "zone_length": (2.0 * zones.length).tolist(), "stops": [int(i) for i in np.flatnonzero(zones.stop)]}
    if room:
        report["singularity_room"] = room
    return pieces, gaps, [int(i) for i in index], infos, report

