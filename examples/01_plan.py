"""Plan a wrist motion from Python: waypoints and limits → a timed C² trajectory at 500 Hz → CSV.

Without times the motion is timed from the tool limits and the shipped wrist's joint limits; every limit
holds on the samples. Writes ``out/01_plan.csv`` under the current folder.
"""

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

import trajgen

wrist = trajgen.load_wrist()  # the shipped yaw–pitch–roll wrist (configs/wrist.yaml)
waypoints = Rotation.from_euler("ZYX", [[0, 0, 0], [60, 20, 0], [-30, 40, 45], [0, 0, 0]], degrees=True)
traj = trajgen.plan(waypoints, rate=500, max_angular_velocity=2.0, max_angular_acceleration=8.0, wrist=wrist)

print(f"{len(traj)} samples, {traj.duration:.2f} s, peak |ω| {traj.info['peak_angular_velocity']:.3f} rad/s, "
      f"{traj.info['timing']['ratio_to_lower_bound']:.2f}× the trapezoid bound")
assert np.linalg.norm(traj.omega, axis=1).max() <= 2.0
Path("out").mkdir(exist_ok=True)
traj.save("out/01_plan.csv")  # t, q (w x y z), ω, α, jerk, joints and their rates
