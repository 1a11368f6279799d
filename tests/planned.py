"""Planned trajectories for the shipped wrist, for the tests and the bench of many simulation runs."""

from __future__ import annotations

import numpy as np

import trajgen
from trajgen.robot.kinematics import forward_kinematics

from walks import random_walk_quats


def planned_trajectories(count: int, seed: int = 0, wrist=None) -> list[trajgen.Trajectory]:
    """``count`` plans for ``wrist`` (default: the shipped one) through 3–8 random-walk waypoints (10°–35°
    steps), at 0.4–0.9 s per segment, uniform or irregular, at 250 or 500 Hz: durations and lengths all
    differ. A walk the wrist cannot follow (through its singularity) is drawn again."""
    wrist = wrist if wrist is not None else trajgen.load_wrist()
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        q, _ = random_walk_quats(int(rng.integers(3, 9)), int(rng.integers(1 << 30)), 10.0, 35.0)
        gaps = rng.uniform(0.4, 0.9, len(q) - 1) if rng.random() < 0.5 else np.full(len(q) - 1, rng.uniform(0.4, 0.9))
        try:
            out.append(trajgen.plan(q, np.concatenate([[0.0], np.cumsum(gaps)]), rate=[250, 500][len(out) % 2],
                                    wrist=wrist))
        except trajgen.UnreachableError:
            continue
    return out


def too_fast(rate: float = 500.0, wrist=None) -> trajgen.Trajectory:
    """A 90° turn in 0.06 s: beyond the servos' torque (they saturate), so the wrist cannot follow it."""
    wrist = wrist if wrist is not None else trajgen.load_wrist()
    q = forward_kinematics(wrist, np.radians([[0.0, 0.0, 0.0], [90.0, 20.0, 0.0]]))
    return trajgen.plan(q, [0.0, 0.06], rate=rate, wrist=wrist)
