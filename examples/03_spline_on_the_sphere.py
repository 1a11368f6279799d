"""The stable C² spherical spline on any S^m, with exact derivatives: ``spline(t, order)``.

Points on S² here; the same call takes unit quaternions (S³) or points of any S^m. The derivatives are
those of the curve itself, not finite differences: the velocity is tangent to the sphere.
"""

import numpy as np

import trajgen

points = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0]], float)
spline = trajgen.spherical_spline(points, [0.0, 1.0, 1.5, 3.0])

t = np.linspace(0.0, 3.0, 301)
p, v = spline(t), spline(t, 1)
print(f"largest | |p| − 1 |: {np.abs(np.linalg.norm(p, axis=1) - 1).max():.1e}")
print(f"largest |<p, v>| (velocity tangent): {np.abs(np.einsum('ij,ij->i', p, v)).max():.1e}")
print(f"at the waypoint times: {np.abs(spline(np.array([0.0, 1.0, 1.5, 3.0])) - points).max():.1e} from the points")
