"""A waypoint file: quaternions, Euler angles or matrices, a hold, limits and the control rate.

``trajgen plan FILE -o traj.csv`` does the same from the command line.
"""

from pathlib import Path

import trajgen

Path("out").mkdir(exist_ok=True)
path = Path("out/05_waypoints.yaml")
path.write_text("""
waypoints:
  - {quat: [1, 0, 0, 0]}
  - {euler: [0, 45, 0], seq: ZYX, degrees: true, dwell: 0.5}
  - {matrix: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]}
limits: {max_angular_velocity: 2.0, max_angular_acceleration: 8.0}
rate: 250
""", encoding="utf-8")

wp = trajgen.load_waypoints(path)
traj = wp.plan()
print(f"{len(wp.quats)} waypoints, hold {wp.dwell}, {len(traj)} samples at {wp.rate:g} Hz, {traj.duration:.2f} s")
