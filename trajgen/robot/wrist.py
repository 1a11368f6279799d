"""The wrist description: a plain dataclass read from ``configs/wrist.yaml``.

A wrist is three hinge joints in series. ``axes[k]`` is the unit axis :math:`w_k` of joint ``k`` in the base
frame at the zero configuration and ``tool_quat`` the tool orientation :math:`R_\\text{tool}` at zero, so the
tool orientation is the product of exponentials

.. math:: R(q) = \\operatorname{Rot}(w_1, q_1)\\,\\operatorname{Rot}(w_2, q_2)\\,\\operatorname{Rot}(w_3, q_3)\\,
          R_\\text{tool}.

The axes must be mutually orthogonal (Tait–Bryan wrist); :mod:`trajgen.robot.kinematics` relies on it. Everything
else (link masses, servo gains, thresholds) is used only by the MuJoCo verification in ``sim``. Angles are in
radians here; the YAML gives them in degrees under keys ending in ``_deg``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from trajgen.errors import InputError
from trajgen.io.configs import config_path


@dataclasses.dataclass
class Wrist:
    """Plain data describing a 3-DOF wrist; see the module docstring and ``configs/wrist.yaml``.

    Per-joint arrays have one row per joint, base to tool. Units SI, angles in radians.
    """

    joint_names: tuple[str, ...]
    axes: np.ndarray                      # (3, 3) unit axes in the base frame at zero
    ranges: np.ndarray                    # (3, 2) joint ranges [lo, hi], rad
    max_joint_velocity: np.ndarray        # (3,) planning limit, rad/s
    max_joint_acceleration: np.ndarray    # (3,) planning limit, rad/s²
    max_joint_jerk: np.ndarray | None = None  # (3,) planning limit, rad/s³; None: not limited
    tool_pos: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    tool_quat: np.ndarray = dataclasses.field(default_factory=lambda: np.array([1.0, 0, 0, 0]))
    joint_pos: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((3, 3)))  # body origins, m
    link_mass: np.ndarray = dataclasses.field(default_factory=lambda: np.full(3, 0.1))   # kg
    link_com: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((3, 3)))   # m
    link_inertia: np.ndarray = dataclasses.field(default_factory=lambda: np.full((3, 3), 1e-4))  # kg·m²
    stall_torque: np.ndarray = dataclasses.field(default_factory=lambda: np.full(3, 4.1))  # N·m
    no_load_speed: np.ndarray = dataclasses.field(default_factory=lambda: np.full(3, 4.8))  # rad/s
    armature: np.ndarray = dataclasses.field(default_factory=lambda: np.full(3, 2e-3))  # kg·m²
    damping: np.ndarray = dataclasses.field(default_factory=lambda: np.full(3, 0.02))   # N·m·s/rad
    frictionloss: np.ndarray = dataclasses.field(default_factory=lambda: np.full(3, 0.01))  # N·m
    kp: np.ndarray = dataclasses.field(default_factory=lambda: np.full(3, 60.0))        # N·m/rad
    kv: np.ndarray = dataclasses.field(default_factory=lambda: np.full(3, 0.9))         # N·m·s/rad
    acceleration_feedforward: bool = True
    singularity_margin: float = math.radians(5.0)       # rad
    max_orientation_error_deg: float = 1.0
    torque_limit_nm: float = 3.5
    speed_limit_rad_s: float = 4.8
    max_saturated_fraction: float = 0.0
    timestep: float = 0.001                              # s
    gravity: bool = True
    source: str = "<built in code>"

    def __post_init__(self):
        self.joint_names = tuple(self.joint_names)
        self.axes = np.asarray(self.axes, dtype=float).reshape(3, 3)
        self.ranges = np.asarray(self.ranges, dtype=float).reshape(3, 2)
        if self.max_joint_jerk is not None:
            self.max_joint_jerk = np.broadcast_to(np.asarray(self.max_joint_jerk, dtype=float), (3,)).copy()
        for name in ("max_joint_velocity", "max_joint_acceleration", "link_mass", "stall_torque", "no_load_speed",
                     "armature", "damping", "frictionloss", "kp", "kv"):
            setattr(self, name, np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (3,)).copy())
        for name in ("joint_pos", "link_com", "link_inertia"):
            setattr(self, name, np.asarray(getattr(self, name), dtype=float).reshape(3, 3))
        self.tool_pos = np.asarray(self.tool_pos, dtype=float).reshape(3)
        self.tool_quat = np.asarray(self.tool_quat, dtype=float).reshape(4)
        _validate(self)

    @property
    def home_quat(self) -> np.ndarray:
        """Tool orientation at the zero configuration (scalar-first)."""
        return self.tool_quat.copy()


def _validate(w: Wrist) -> None:
    where = w.source
    if len(w.joint_names) != 3 or len(set(w.joint_names)) != 3:
        raise InputError(f"{where}: a wrist needs 3 distinct joint names, got {list(w.joint_names)}")
    norms = np.linalg.norm(w.axes, axis=1)
    if np.any(norms < 1e-9):
        k = int(np.argmin(norms))
        raise InputError(f"{where}: axis of joint {w.joint_names[k]!r} is zero: give a unit vector")
    w.axes = w.axes / norms[:, None]
    dots = [abs(float(w.axes[i] @ w.axes[j])) for i, j in ((0, 1), (1, 2), (0, 2))]
    if max(dots) > 1e-9:
        raise InputError(f"{where}: joint axes must be mutually orthogonal (|dot products| {dots}); "
                         "use a Tait-Bryan arrangement such as z, y, x")
    if np.any(w.ranges[:, 0] >= w.ranges[:, 1]):
        k = int(np.argmax(w.ranges[:, 0] >= w.ranges[:, 1]))
        raise InputError(f"{where}: range of joint {w.joint_names[k]!r} must be [low, high] with low < high")
    qn = np.linalg.norm(w.tool_quat)
    if not np.isfinite(qn) or qn < 1e-9:
        raise InputError(f"{where}: tool quaternion must be a non-zero [w, x, y, z]")
    w.tool_quat = w.tool_quat / qn
    positive = ("max_joint_velocity", "max_joint_acceleration", "link_mass", "stall_torque", "no_load_speed", "kp")
    if w.max_joint_jerk is not None and (not np.all(np.isfinite(w.max_joint_jerk)) or np.any(w.max_joint_jerk <= 0)):
        raise InputError(f"{where}: limits.joint_jerk must be positive and finite, got {w.max_joint_jerk.tolist()}")
    for name in positive:
        arr = getattr(w, name)
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise InputError(f"{where}: {name} must be positive and finite, got {arr.tolist()}")
    for name in ("armature", "damping", "frictionloss", "kv"):
        arr = getattr(w, name)
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise InputError(f"{where}: {name} must be non-negative and finite, got {arr.tolist()}")
    if np.any(w.link_inertia <= 0):
        raise InputError(f"{where}: link inertias must be positive principal moments")
    if not 0 <= w.singularity_margin < math.pi / 2:
        raise InputError(f"{where}: singularity_margin_deg must lie in [0, 90)")
    if not 0 <= w.max_saturated_fraction <= 1:
        raise InputError(f"{where}: thresholds.max_saturated_fraction must lie in [0, 1]")
    for name in ("max_orientation_error_deg", "torque_limit_nm", "speed_limit_rad_s", "timestep"):
        val = getattr(w, name)
        if not (math.isfinite(val) and val > 0):
            raise InputError(f"{where}: {name} must be positive, got {val}")


# ------------------------------------------------------------------------------------------ YAML loading
_TOP = {"joints", "tool", "limits", "servo", "singularity_margin_deg", "thresholds", "simulation"}
#: planning limits per joint (scalar or a list of 3): YAML key -> Wrist field
_LIMITS = {"joint_velocity": "max_joint_velocity", "joint_acceleration": "max_joint_acceleration",
           "joint_jerk": "max_joint_jerk"}
_JOINT = {"name", "axis", "range_deg", "pos_m", "link"}
_LINK = {"mass_kg", "com_m", "inertia_kg_m2"}
_TOOL = {"pos_m", "quat_wxyz"}
_SERVO = {"stall_torque_nm": "stall_torque", "no_load_speed_rad_s": "no_load_speed",
          "armature_kg_m2": "armature", "damping_nm_s_rad": "damping", "frictionloss_nm": "frictionloss",
          "kp_nm_rad": "kp", "kv_nm_s_rad": "kv", "acceleration_feedforward": "acceleration_feedforward"}
_THRESH = {"max_orientation_error_deg", "torque_limit_nm", "speed_limit_rad_s", "max_saturated_fraction"}
_SIM = {"timestep_s": "timestep", "gravity": "gravity"}


def _check_keys(mapping, allowed, where: str) -> dict:
    if not isinstance(mapping, dict):
        raise InputError(f"{where} must be a mapping of keys to values")
    unknown = sorted(set(mapping) - set(allowed))
    if unknown:
        raise InputError(f"{where}: unknown key {unknown[0]!r}; allowed keys are {', '.join(sorted(allowed))}")
    return mapping


def _vector(value, n: int, where: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: expected {n} numbers, got {value!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{where}: expected a list of {n} finite numbers, got {value!r}")
    return arr


def _per_joint(value, where: str) -> np.ndarray:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return np.full(3, float(value))
    return _vector(value, 3, where)


def load_wrist(path=None) -> Wrist:
    """Read a wrist YAML (``None``: the shipped ``configs/wrist.yaml``); unknown keys and bad values raise
    :class:`~trajgen.errors.InputError` naming the file and the key."""
    import yaml

    path = Path(path) if path is not None else config_path("wrist.yaml")
    if not path.is_file():
        raise InputError(f"wrist config {path} does not exist: give the path of a wrist YAML file")
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise InputError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    src = str(path)
    doc = _check_keys(doc, _TOP, src)
    if "joints" not in doc:
        raise InputError(f"{src}: missing key 'joints' (a list of 3 joints, base to tool)")
    joints = doc["joints"]
    if not isinstance(joints, list) or len(joints) != 3:
        raise InputError(f"{src}: 'joints' must be a list of exactly 3 joints, base to tool")
    kw: dict = {"source": src}
    names, axes, ranges, pos, mass, com, inertia = [], [], [], [], [], [], []
    for k, j in enumerate(joints):
        wj = f"{src}: joints[{k}]"
        j = _check_keys(j, _JOINT, wj)
        for req in ("name", "axis", "range_deg"):
            if req not in j:
                raise InputError(f"{wj}: missing key {req!r}")
        if not isinstance(j["name"], str) or not j["name"]:
            raise InputError(f"{wj}.name must be a non-empty string")
        names.append(j["name"])
        axes.append(_vector(j["axis"], 3, f"{wj}.axis"))
        ranges.append(np.radians(_vector(j["range_deg"], 2, f"{wj}.range_deg")))
        pos.append(_vector(j.get("pos_m", [0, 0, 0]), 3, f"{wj}.pos_m"))
        link = _check_keys(j.get("link", {}), _LINK, f"{wj}.link")
        mass.append(float(_vector([link.get("mass_kg", 0.1)], 1, f"{wj}.link.mass_kg")[0]))
        com.append(_vector(link.get("com_m", [0, 0, 0]), 3, f"{wj}.link.com_m"))
        inertia.append(_vector(link.get("inertia_kg_m2", [1e-4] * 3), 3, f"{wj}.link.inertia_kg_m2"))
    kw.update(joint_names=names, axes=axes, ranges=ranges, joint_pos=pos, link_mass=mass, link_com=com,
              link_inertia=inertia)
    tool = _check_keys(doc.get("tool", {}), _TOOL, f"{src}: tool")
    kw["tool_pos"] = _vector(tool.get("pos_m", [0, 0, 0]), 3, f"{src}: tool.pos_m")
    kw["tool_quat"] = _vector(tool.get("quat_wxyz", [1, 0, 0, 0]), 4, f"{src}: tool.quat_wxyz")
    limits = _check_keys(doc.get("limits", {}), _LIMITS, f"{src}: limits")
    for key, field in _LIMITS.items():
        if key in limits:
            kw[field] = _per_joint(limits[key], f"{src}: limits.{key}")
        elif key != "joint_jerk":
            raise InputError(f"{src}: limits.{key} is required (per-joint planning limit, a number or a list of 3)")
    servo = _check_keys(doc.get("servo", {}), _SERVO, f"{src}: servo")
    for key, field in _SERVO.items():
        if key not in servo:
            continue
        if field == "acceleration_feedforward":
            if not isinstance(servo[key], bool):
                raise InputError(f"{src}: servo.{key} must be true or false")
            kw[field] = servo[key]
        else:
            kw[field] = _per_joint(servo[key], f"{src}: servo.{key}")
    if "singularity_margin_deg" in doc:
        kw["singularity_margin"] = math.radians(_scalar(doc["singularity_margin_deg"],
                                                        f"{src}: singularity_margin_deg"))
    thresholds = _check_keys(doc.get("thresholds", {}), _THRESH, f"{src}: thresholds")
    for key in _THRESH:
        if key in thresholds:
            kw[key] = _scalar(thresholds[key], f"{src}: thresholds.{key}")
    sim = _check_keys(doc.get("simulation", {}), _SIM, f"{src}: simulation")
    if "timestep_s" in sim:
        kw["timestep"] = _scalar(sim["timestep_s"], f"{src}: simulation.timestep_s")
    if "gravity" in sim:
        if not isinstance(sim["gravity"], bool):
            raise InputError(f"{src}: simulation.gravity must be true or false")
        kw["gravity"] = sim["gravity"]
    return Wrist(**kw)


def _scalar(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{where}: expected a finite number, got {value!r}")
    return float(value)
