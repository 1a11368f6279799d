"""Spherical Bézier curves: the generalized de Casteljau recursion, its exact derivatives, and chains of segments."""
