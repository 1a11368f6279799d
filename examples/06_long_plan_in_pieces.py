"""A long plan sampled in pieces, in bounded memory: ``OrientationSpline.iter_samples``.

Each chunk is a ``Trajectory`` of consecutive samples; the whole motion never sits in memory at once.
"""

import numpy as np
from scipy.spatial.transform import Rotation

import trajgen

rng = np.random.default_rng(0)
walk = [Rotation.identity()]
for step in Rotation.from_rotvec(rng.normal(size=(200, 3)) * 0.3):  # a random walk of 200 steps
    walk.append(step * walk[-1])
waypoints = Rotation.concatenate(walk)
spline = trajgen.plan_spline(waypoints, np.arange(201) * 0.5)

count, peak = 0, 0.0
for chunk in spline.iter_samples(1000.0, 20_000):
    count += len(chunk)
    peak = max(peak, float(np.linalg.norm(chunk.omega, axis=1).max()))
print(f"{count} samples in chunks of 20,000 over {spline.duration:.1f} s, peak |ω| {peak:.3f} rad/s")
