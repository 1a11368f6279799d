"""The paper's G² construction (Luo & Wang) beside the stable default, on the same points.

``g2_spline`` is the paper's recursion: one unit of parameter per segment, shape parameters from its
constrained optimisation. Its control legs grow along the chain; ``spherical_spline`` builds each segment
from its own end data, so nothing grows.
"""

import numpy as np

import trajgen

angles = np.linspace(0.0, 2.0, 8)
points = np.stack([np.cos(angles), np.sin(angles), np.full_like(angles, 0.3)], axis=1)
points /= np.linalg.norm(points, axis=1, keepdims=True)

paper = trajgen.g2_spline(points)
stable = trajgen.spherical_spline(points, np.arange(len(points), dtype=float))
u = np.linspace(0.0, len(points) - 1, 2001)
chord = np.arccos(np.clip(np.einsum("ij,ij->i", points[:-1], points[1:]), -1, 1)).max()
for name, spline in (("paper (G2)", paper), ("hermite5 (C2)", stable)):
    print(f"{name:14s} peak speed {np.linalg.norm(spline(u, 1), axis=1).max():.3f} per unit of parameter "
          f"(the largest chord is {chord:.3f} rad)")
print(f"the paper's control legs per segment: {np.round(paper.info['peak_leg'], 3).tolist()}")
