"""Timed waypoints from a plan: the times at which it passed its waypoints without the holds, and the
uniform stretch of such times that keeps every limit.

A plan from limits reaches its waypoints at full speed; a timed plan through those waypoints alone, at those
times, takes other (shorter, faster) paths between them, so it can break the limits. A uniform time scaling
t → t₀ + k (t − t₀) leaves a rest-to-rest timed spline's path unchanged and divides ω, α and the jerk by k, k²
and k³ (the tool's and the joints' alike), so the stretch is the largest peak ÷ limit ratio to the power
1/order. The samples then fall elsewhere on the curve, so the plan is checked again, with a small margin.
"""

from __future__ import annotations

import numpy as np

from trajgen.errors import InputError
from trajgen.geometry.quaternion import rotation_angle
from trajgen.planning.planner import plan

#: how each limit scales under a uniform time stretch k: ω/k, α/k², jerk/k³ (by the name's last word)
STRETCH_POWER = {"velocity": 1, "acceleration": 2, "jerk": 3}
#: a repeated waypoint closer than this (rad) to the one before is a hold
SAME_ORIENTATION = 1e-9


def without_holds(quats, times, labels=None):
    """Distinct waypoints with times: every hold (a waypoint repeated with a later time) is taken out and the
    later times moved back by its length.

    Parameters
    ----------
    quats : (N, 4) sign-aligned unit quaternions, a held waypoint appearing twice (start and end of the hold).
    times : (N,) their times, increasing.
    labels : N labels, or None.

    Returns
    -------
    (quats (M, 4), times (M,), labels or None), M ≤ N.
    """
    quats, times = np.asarray(quats, float), np.asarray(times, float)
    if len(quats) != len(times):
        raise InputError(f"{len(quats)} waypoints but {len(times)} times: give one time per waypoint")
    held = np.concatenate([[False], rotation_angle(quats[:-1], quats[1:]) < SAME_ORIENTATION])
    shift = np.cumsum(np.where(held, np.diff(times, prepend=times[0]), 0.0))
    keep = ~held
    kept_labels = None if labels is None else [lab for lab, k in zip(labels, keep, strict=True) if k]
    return quats[keep], (times - shift)[keep], kept_labels


def limit_stretch(info: dict) -> float:
    """The uniform time stretch k that brings every peak a timed plan reported over its limit back within it
    (``info["limit_violations"]``, the planner's check of limits given with times); 1 when none is over."""
    stretch = 1.0
    for key, v in info.get("limit_violations", {}).items():
        power = STRETCH_POWER[key.rsplit("_", 1)[1]]
        ratio = np.asarray(v["peak"], float) / np.asarray(v["limit"], float)
        stretch = max(stretch, float(np.max(ratio)) ** (1.0 / power))
    return stretch


def stretch_to_limits(quats, times, *, rate, wrist=None, max_angular_velocity=None,
                      max_angular_acceleration=None, max_angular_jerk=None, margin=1e-4, rounds=4):
    """Stretch waypoint times uniformly (about the first) until the timed plan through them keeps every limit.

    Parameters
    ----------
    quats, times : the waypoints and their times, as for :func:`trajgen.plan`.
    rate : control rate in Hz; the limits are checked on these samples.
    wrist : a :class:`~trajgen.Wrist` whose joint limits count too, or None.
    max_angular_velocity, max_angular_acceleration, max_angular_jerk : tool limits (rad/s, rad/s², rad/s³).
    margin : each stretch is made this much longer, so that times written with fewer digits (a waypoint
        file's microseconds) still keep the limits.
    rounds : plans tried before giving up.

    Returns
    -------
    (times, Trajectory): the stretched times (the given ones when they already keep the limits) and the
    timed plan through them, whose ``info`` has no ``limit_violations``.
    """
    times = np.asarray(times, float)
    for _ in range(rounds):
        traj = plan(quats, times, rate=rate, wrist=wrist, max_angular_velocity=max_angular_velocity,
                    max_angular_acceleration=max_angular_acceleration, max_angular_jerk=max_angular_jerk)
        stretch = limit_stretch(traj.info)
        if stretch <= 1.0:
            return times, traj
        times = times[0] + (times - times[0]) * stretch * (1 + margin)
    raise InputError(f"the waypoint times still break the limits after {rounds} uniform stretches "
                     f"(the last by {stretch:.6g}); raise the limits or the rate")
