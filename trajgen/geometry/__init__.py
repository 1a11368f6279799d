"""Geometry of the sphere S^m and of unit quaternions: geodesics, exp/log, distances, point validation."""
