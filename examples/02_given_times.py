"""Waypoints with times: the times fix the motion, and limits given with them are checked, not enforced.

A limit the timed motion exceeds is reported in ``info["limit_violations"]`` with its peak; leaving the
times out (``01_plan.py``) times the motion so that every limit holds.
"""

import numpy as np
from scipy.spatial.transform import Rotation

import trajgen

waypoints = Rotation.from_rotvec([[0, 0, 0], [0, 0, np.pi / 2], [np.pi / 2, 0, np.pi / 2]])
traj = trajgen.plan(waypoints, [0.0, 1.0, 1.5], rate=200, max_angular_velocity=2.0)

print(f"duration {traj.duration:.2f} s, rest at both ends: |ω| = {np.linalg.norm(traj.omega[[0, -1]]):.1e}")
for name, v in traj.info["limit_violations"].items():
    print(f"{name}: peak {v['peak']:.3f} over the limit {v['limit']:.3f}")
