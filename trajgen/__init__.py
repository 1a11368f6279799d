"""trajgen: G2-continuous quaternion splines after Luo & Wang, timed, resampled, verified and streamed.

Public names are loaded on first use so that ``import trajgen`` (and ``trajgen plan``) stays fast.
"""

from __future__ import annotations

import importlib

from trajgen.errors import (
    InfeasibleSplineError,
    InputError,
    MissingExtraError,
    TrajgenError,
    UnreachableError,
)
from trajgen.samples.trajectory import Trajectory

_LAZY = {
    # the stages, one subpackage each
    "geometry": ("trajgen.geometry", None),
    "curves": ("trajgen.curves", None),
    "splines": ("trajgen.splines", None),
    "planning": ("trajgen.planning", None),
    "robot": ("trajgen.robot", None),
    "samples": ("trajgen.samples", None),
    "waypoints": ("trajgen.waypoints", None),
    "io": ("trajgen.io", None),
    "quaternion": ("trajgen.geometry.quaternion", None),
    "kinematics": ("trajgen.robot.kinematics", None),
    # sphere geometry and spherical Bézier curves
    "sphere": ("trajgen.geometry.sphere", None),
    "bezier": ("trajgen.curves.bezier", None),
    "SphericalBezier": ("trajgen.curves.bezier", "SphericalBezier"),
    "controls_from_derivatives": ("trajgen.curves.bezier", "controls_from_derivatives"),
    # the paper's constructions
    "g1_spline": ("trajgen.splines.paper_spline", "g1_spline"),
    "g2_spline": ("trajgen.splines.paper_spline", "g2_spline"),
    "c2_spline": ("trajgen.splines.paper_spline", "c2_spline"),
    "BezierSpline": ("trajgen.curves.piecewise", "BezierSpline"),
    # the stable timed spline and planning
    "spherical_spline": ("trajgen.splines.hermite_spline", "spherical_spline"),
    "plan": ("trajgen.planning.planner", "plan"),
    "plan_spline": ("trajgen.planning.planner", "plan_spline"),
    "sample_times": ("trajgen.splines.orientation_spline", "sample_times"),
    "OrientationSpline": ("trajgen.splines.orientation_spline", "OrientationSpline"),
    "Limits": ("trajgen.planning.timing", "Limits"),
    "load_waypoints": ("trajgen.waypoints.waypoint_file", "load_waypoints"),
    # online generation
    "OnlineGenerator": ("trajgen.online.generator", "OnlineGenerator"),
    "online": ("trajgen.online", None),
    # wrist
    "load_wrist": ("trajgen.robot.wrist", "load_wrist"),
    "Wrist": ("trajgen.robot.wrist", "Wrist"),
    "config_path": ("trajgen.io.configs", "config_path"),
}

__all__ = ["InfeasibleSplineError", "InputError", "MissingExtraError", "TrajgenError", "UnreachableError", "Trajectory",
           *_LAZY]


def __getattr__(name):
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'trajgen' has no attribute {name!r}") from None
    mod = importlib.import_module(module)
    value = mod if attr is None else getattr(mod, attr)
    globals()[name] = value
    return value
