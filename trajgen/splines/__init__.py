"""Splines through points on S^m: the paper's G1/G2/C2 constructions, the stable C² quintic spline, and the
timed orientation spline with scipy ``RotationSpline``'s call signature (world-frame ω, α and jerk by default;
scipy's body-frame rates with ``frame="body"``)."""
