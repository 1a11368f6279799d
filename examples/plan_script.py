"""Plan a wrist motion from Python: waypoints → timed C² trajectory at 500 Hz → out/plan_script.csv (under the
current folder; the shipped wrist is found through the package, so it runs from any folder)."""
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

import trajgen

wrist = trajgen.load_wrist()                                  # the shipped yaw–pitch–roll wrist (configs/wrist.yaml)
quats = Rotation.from_euler("ZYX", [[0, 0, 0], [60, 20, 0], [-30, 40, 45], [0, 0, 0]], degrees=True).as_quat(scalar_first=True)
traj = trajgen.plan(quats, rate=500, max_angular_velocity=2.0, max_angular_acceleration=8.0, wrist=wrist)
print(f"{len(traj)} samples, {traj.duration:.2f} s, peak |ω| {np.linalg.norm(traj.omega, axis=1).max():.2f} rad/s")
out = Path("out")
out.mkdir(exist_ok=True)
traj.save(out / "plan_script.csv")                            # t, q (w x y z), ω, α, joints, joint rates and accelerations
