"""The wrist description the planner needs: a plain dataclass read from ``configs/wrist.yaml``.

A wrist is three hinge joints in series on a base. ``axes[k]`` is the unit axis :math:`w_k` of joint ``k`` in
the base frame at the zero configuration, ``base_quat`` the base's orientation :math:`R_\\text{base}` in the world
(identity for a wrist on the ground; the parent body's orientation for a wrist on an arm) and ``tool_quat`` the
tool orientation :math:`R_\\text{tool}` relative to the last joint's frame at zero, so the tool orientation is the
product of exponentials

.. math:: R(q) = R_\\text{base}\\,\\operatorname{Rot}(w_1, q_1)\\,\\operatorname{Rot}(w_2, q_2)\\,
          \\operatorname{Rot}(w_3, q_3)\\,R_\\text{tool}.

The axes form one of the two wrist families of :mod:`trajgen.robot.families` (Tait–Bryan or proper Euler),
recorded in ``family``. Masses, joint positions, servo gains, the physics step and the pass/fail thresholds of
the simulation are not planning data: they live in the ``simulation:`` section of the same YAML, which
``sim`` reads and this loader leaves alone. Angles are in radians here; the YAML gives them in degrees under
keys ending in ``_deg``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from trajgen.errors import InputError
from trajgen.io import check_keys, check_number, check_per_joint, check_vector, config_path, read_yaml
from trajgen.robot.families import FAMILIES, classify

IDENTITY = (1.0, 0.0, 0.0, 0.0)


@dataclasses.dataclass
class Wrist:
    """Plain data describing a 3-DOF wrist; see the module docstring and ``configs/wrist.yaml``.

    Per-joint arrays have one row per joint, base to tool. Units SI, angles in radians.
    """

    joint_names: tuple[str, ...]
    axes: np.ndarray                      # (3, 3) unit axes in the base frame at zero
    ranges: np.ndarray                    # (3, 2) joint ranges [lo, hi], rad (±inf: unlimited)
    max_joint_velocity: np.ndarray        # (3,) planning limit, rad/s
    max_joint_acceleration: np.ndarray    # (3,) planning limit, rad/s²
    max_joint_jerk: np.ndarray | None = None  # (3,) planning limit, rad/s³; None: not limited
    tool_quat: np.ndarray = dataclasses.field(default_factory=lambda: np.array(IDENTITY))
    base_quat: np.ndarray = dataclasses.field(default_factory=lambda: np.array(IDENTITY))
    singularity_margin: float = math.radians(5.0)       # rad
    #: (3,) rad: the pose a path starts nearest when no previous joints are known (a keyframe's, for a model)
    home_joints: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    source: str = "<built in code>"
    family: str = dataclasses.field(init=False)         # "tait_bryan" or "proper_euler", from the axes

    def __post_init__(self):
        self.joint_names = tuple(self.joint_names)
        self.axes = _array(self.axes, (3, 3), self, "axes")
        self.ranges = _array(self.ranges, (3, 2), self, "ranges")
        self.home_joints = _array(self.home_joints, (3,), self, "home_joints")
        for name in ("max_joint_velocity", "max_joint_acceleration", "max_joint_jerk"):
            if getattr(self, name) is not None:
                setattr(self, name, _array(getattr(self, name), (3,), self, name, broadcast=True))
        self.tool_quat = _unit_quat(self.tool_quat, f"{self.source}: tool quaternion")
        self.base_quat = _unit_quat(self.base_quat, f"{self.source}: base quaternion")
        _validate(self)
        self.family = classify(self.axes, self.source)

    @property
    def home_quat(self) -> np.ndarray:
        """Tool orientation at the zero configuration (scalar-first): ``q_base ⊗ q_tool``."""
        from trajgen.geometry.quaternion import multiply

        return multiply(self.base_quat, self.tool_quat)


def _array(value, shape: tuple, w: Wrist, name: str, broadcast: bool = False) -> np.ndarray:
    """``value`` as a float array of ``shape`` (a scalar spread over it with ``broadcast``); else InputError."""
    try:
        arr = np.asarray(value, dtype=float)
        return np.broadcast_to(arr, shape).copy() if broadcast else arr.reshape(shape)
    except (TypeError, ValueError):
        raise InputError(f"{w.source}: Wrist.{name} must be {' × '.join(map(str, shape))} numbers, "
                         f"got {value!r}") from None


def _unit_quat(value, where: str) -> np.ndarray:
    try:
        q = np.asarray(value, dtype=float).reshape(4)
    except (TypeError, ValueError):
        raise InputError(f"{where} must be 4 numbers [w, x, y, z], got {value!r}") from None
    n = float(np.linalg.norm(q))
    if not math.isfinite(n) or n < 1e-9:
        raise InputError(f"{where} must be a non-zero [w, x, y, z]")
    return q / n


def _validate(w: Wrist) -> None:
    where = w.source
    if len(w.joint_names) != 3 or len(set(w.joint_names)) != 3:
        raise InputError(f"{where}: a wrist needs 3 distinct joint names, got {list(w.joint_names)}")
    norms = np.linalg.norm(w.axes, axis=1)
    if not np.all(np.isfinite(norms)) or np.any(norms < 1e-9):
        k = int(np.argmin(np.where(np.isfinite(norms), norms, -1.0)))
        raise InputError(f"{where}: axis of joint {w.joint_names[k]!r} is zero or not finite: give a unit vector")
    w.axes = w.axes / norms[:, None]
    if np.any(np.isnan(w.ranges)) or np.any(w.ranges[:, 0] >= w.ranges[:, 1]):
        k = int(np.argmax(np.isnan(w.ranges).any(axis=1) | (w.ranges[:, 0] >= w.ranges[:, 1])))
        raise InputError(f"{where}: range of joint {w.joint_names[k]!r} must be [low, high] with low < high")
    for name in ("max_joint_velocity", "max_joint_acceleration", "max_joint_jerk"):
        arr = getattr(w, name)
        if arr is not None and (not np.all(np.isfinite(arr)) or np.any(arr <= 0)):
            raise InputError(f"{where}: {name} must be positive and finite, got {arr.tolist()}")
    outside = ~np.isfinite(w.home_joints) | (w.home_joints < w.ranges[:, 0]) | (w.home_joints > w.ranges[:, 1])
    if np.any(outside):
        k = int(np.argmax(outside))
        lo, hi = np.degrees(w.ranges[k])
        raise InputError(f"{where}: home of joint {w.joint_names[k]!r} ({math.degrees(w.home_joints[k]):.4g} deg) "
                         f"is outside its range [{lo:.4g}, {hi:.4g}] deg: move home_deg inside it")
    if not 0 <= w.singularity_margin < math.pi / 2:
        raise InputError(f"{where}: singularity_margin_deg must lie in [0, 90)")


# ------------------------------------------------------------------------------------------ YAML loading
#: ``simulation`` belongs to ``sim`` (masses, servos, thresholds, physics): accepted here, not read
_TOP = {"family", "joints", "base", "tool", "limits", "singularity_margin_deg", "simulation"}
#: planning limits per joint (scalar or a list of 3): YAML key -> Wrist field
_LIMITS = ("max_joint_velocity", "max_joint_acceleration", "max_joint_jerk")
_RENAMED_LIMITS = {"joint_velocity": "max_joint_velocity", "joint_acceleration": "max_joint_acceleration",
                   "joint_jerk": "max_joint_jerk"}
_JOINT = {"name", "axis", "range_deg", "home_deg"}
_REQUIRED = ("name", "axis", "range_deg")
_FRAME = {"quat_wxyz"}


def load_wrist(path=None) -> Wrist:
    """Read a wrist YAML (``None``: the shipped ``configs/wrist.yaml``); unknown keys and bad values raise
    :class:`~trajgen.errors.InputError` naming the file and the key. The ``simulation:`` section is ``sim``'s
    and is not read here."""
    path = config_path("wrist.yaml") if path is None else path
    doc = read_yaml(path, "wrist config")  # what is not a path is refused there
    src = str(Path(path))
    doc = check_keys(doc, _TOP, src)
    if "joints" not in doc:
        raise InputError(f"{src}: missing key 'joints' (a list of 3 joints, base to tool)")
    joints = doc["joints"]
    if not isinstance(joints, list) or len(joints) != 3:
        raise InputError(f"{src}: 'joints' must be a list of exactly 3 joints, base to tool")
    names, axes, ranges, home = [], [], [], []
    for k, j in enumerate(joints):
        wj = f"{src}: joints[{k}]"
        j = check_keys(j, _JOINT, wj)
        for req in _REQUIRED:
            if req not in j:
                raise InputError(f"{wj}: missing key {req!r}")
        if not isinstance(j["name"], str) or not j["name"]:
            raise InputError(f"{wj}.name must be a non-empty string")
        names.append(j["name"])
        axes.append(check_vector(j["axis"], 3, f"{wj}.axis"))
        ranges.append(np.radians(check_vector(j["range_deg"], 2, f"{wj}.range_deg")))
        home.append(math.radians(check_number(j.get("home_deg", 0.0), f"{wj}.home_deg")))
    kw: dict = {"source": src, "joint_names": names, "axes": axes, "ranges": ranges, "home_joints": home}
    for key in ("base", "tool"):
        frame = check_keys(doc.get(key, {}), _FRAME, f"{src}: {key}")
        kw[f"{key}_quat"] = check_vector(frame.get("quat_wxyz", IDENTITY), 4, f"{src}: {key}.quat_wxyz")
    limits = check_keys(doc.get("limits", {}), _LIMITS, f"{src}: limits", _RENAMED_LIMITS)
    for key in _LIMITS:
        if key in limits:
            kw[key] = check_per_joint(limits[key], f"{src}: limits.{key}")
        elif key != "max_joint_jerk":
            raise InputError(f"{src}: limits.{key} is required (per-joint planning limit, a number or a list of 3)")
    if "singularity_margin_deg" in doc:
        kw["singularity_margin"] = math.radians(check_number(doc["singularity_margin_deg"],
                                                             f"{src}: singularity_margin_deg"))
    wrist = Wrist(**kw)
    declared = doc.get("family")
    if declared is not None and declared != wrist.family:
        if declared not in FAMILIES:
            raise InputError(f"{src}: family must be one of {', '.join(FAMILIES)}, got {declared!r}")
        raise InputError(f"{src}: family is {declared!r} but the joint axes form a {wrist.family!r} wrist: "
                         "fix the axes or the family")
    return wrist
