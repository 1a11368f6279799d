"""What the MuJoCo verification needs beyond the planner's :class:`~trajgen.robot.wrist.Wrist`.

Link geometry and inertia, servo dynamics and gains, the physics step and the pass/fail thresholds: the
``simulation:`` section of the wrist YAML (``configs/wrist.yaml`` documents every key and unit). The planner never
reads it; :func:`load_sim_params` does, from the same file, with the same one-line errors. Defaults are the
shipped values (a Dynamixel XM430-W350 class servo per joint). For a user's own MuJoCo model, the model supplies
the geometry, inertia and actuators; only the thresholds and ``acceleration_feedforward`` are used.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from trajgen.errors import InputError
from trajgen.io import (
    check_flag,
    check_keys,
    check_number,
    check_per_joint,
    check_vector,
    config_path,
    read_yaml,
)
from trajgen.robot import Wrist


def _full(value) -> dataclasses.Field:
    return dataclasses.field(default_factory=lambda: np.full(3, value))


def _rows(value) -> dataclasses.Field:
    return dataclasses.field(default_factory=lambda: np.array(value, dtype=float))


@dataclasses.dataclass
class SimParams:
    """Simulation data of a wrist; per-joint arrays base to tool, SI units."""

    joint_pos: np.ndarray = _rows([[0, 0, 0.04], [0, 0, 0.06], [0, 0, 0.06]])   # (3, 3) body origins in parent, m
    link_mass: np.ndarray = _rows([0.25, 0.20, 0.10])                            # kg
    link_com: np.ndarray = _rows([[0, 0, 0.03], [0, 0, 0.03], [0.02, 0, 0]])     # m, body frame
    link_inertia: np.ndarray = _rows([[1.6e-4, 1.6e-4, 1.0e-4], [1.2e-4, 1.2e-4, 0.8e-4],
                                      [3.0e-5, 5.0e-5, 5.0e-5]])                # principal moments, kg·m²
    tool_pos: np.ndarray = _rows([0.05, 0, 0])                                   # tool site in the last body, m
    stall_torque: np.ndarray = _full(4.1)               # N·m
    no_load_speed: np.ndarray = _full(4.8)              # rad/s
    armature: np.ndarray = _full(2e-3)                  # kg·m²
    damping: np.ndarray = _full(0.02)                   # N·m·s/rad
    frictionloss: np.ndarray = _full(0.01)              # N·m
    kp: np.ndarray = _full(60.0)                        # N·m/rad
    kv: np.ndarray = _full(0.9)                         # N·m·s/rad
    acceleration_feedforward: bool = True
    max_orientation_error_deg: float = 1.0
    max_torque: float = 3.5
    max_joint_velocity: float = 4.8
    max_saturated_fraction: float = 0.0
    timestep: float = 0.001                             # s
    gravity: bool = True
    source: str = "<built in code>"

    def __post_init__(self):
        for name in _PER_JOINT:
            setattr(self, name, np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (3,)).copy())
        for name in ("joint_pos", "link_com", "link_inertia"):
            setattr(self, name, np.asarray(getattr(self, name), dtype=float).reshape(3, 3))
        self.tool_pos = np.asarray(self.tool_pos, dtype=float).reshape(3)
        _validate(self)


_PER_JOINT = ("link_mass", "stall_torque", "no_load_speed", "armature", "damping", "frictionloss", "kp", "kv")


def _validate(p: SimParams) -> None:
    where = p.source
    for name in ("link_mass", "stall_torque", "no_load_speed", "kp"):
        arr = getattr(p, name)
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise InputError(f"{where}: {name} must be positive and finite, got {arr.tolist()}")
    for name in ("armature", "damping", "frictionloss", "kv"):
        arr = getattr(p, name)
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise InputError(f"{where}: {name} must be non-negative and finite, got {arr.tolist()}")
    if not np.all(np.isfinite(p.link_inertia)) or np.any(p.link_inertia <= 0):
        raise InputError(f"{where}: link inertias must be positive principal moments")
    if not 0 <= p.max_saturated_fraction <= 1:
        raise InputError(f"{where}: thresholds.max_saturated_fraction must lie in [0, 1]")
    for name in ("max_orientation_error_deg", "max_torque", "max_joint_velocity", "timestep"):
        val = getattr(p, name)
        if not (math.isfinite(val) and val > 0):
            raise InputError(f"{where}: {name} must be positive, got {val}")


# ------------------------------------------------------------------------------------------ YAML loading
_SECTION = {"timestep", "gravity", "links", "tool_pos", "servo", "thresholds"}
_LINK = {"pos": "joint_pos", "mass": "link_mass", "com": "link_com", "inertia": "link_inertia"}
_SERVO = {"stall_torque": "stall_torque", "no_load_speed": "no_load_speed",
          "armature": "armature", "damping": "damping", "frictionloss": "frictionloss",
          "kp": "kp", "kv": "kv", "acceleration_feedforward": "acceleration_feedforward"}
_THRESH = ("max_orientation_error_deg", "max_torque", "max_joint_velocity", "max_saturated_fraction")
#: keys of an earlier layout (a unit suffix on SI values, limits not named max_), refused with their new name
_RENAMED = {"timestep_s": "timestep", "tool_pos_m": "tool_pos", "pos_m": "pos", "mass_kg": "mass", "com_m": "com",
            "inertia_kg_m2": "inertia", "stall_torque_nm": "stall_torque", "no_load_speed_rad_s": "no_load_speed",
            "armature_kg_m2": "armature", "damping_nm_s_rad": "damping", "frictionloss_nm": "frictionloss",
            "kp_nm_rad": "kp", "kv_nm_s_rad": "kv", "torque_limit_nm": "max_torque",
            "speed_limit_rad_s": "max_joint_velocity"}


def load_sim_params(path=None) -> SimParams:
    """The ``simulation:`` section of a wrist YAML (``None``: the shipped ``configs/wrist.yaml``); missing keys
    keep the defaults of :class:`SimParams`, unknown keys and bad values raise one-line InputErrors."""
    path = Path(path) if path is not None else config_path("wrist.yaml")
    src = str(path)
    doc = read_yaml(path, "wrist config")
    if not isinstance(doc, dict):
        raise InputError(f"{src} must be a mapping of keys to values")
    sec = check_keys(doc.get("simulation", {}), _SECTION, f"{src}: simulation", _RENAMED)
    w = f"{src}: simulation"
    kw: dict = {"source": src}
    if "timestep" in sec:
        kw["timestep"] = float(check_number(sec["timestep"], f"{w}.timestep"))
    if "gravity" in sec:
        kw["gravity"] = check_flag(sec["gravity"], f"{w}.gravity")
    if "links" in sec:
        kw.update(_links(sec["links"], f"{w}.links"))
    if "tool_pos" in sec:
        kw["tool_pos"] = check_vector(sec["tool_pos"], 3, f"{w}.tool_pos")
    servo = check_keys(sec.get("servo", {}), _SERVO, f"{w}.servo", _RENAMED)
    for key, field in _SERVO.items():
        if key in servo:
            kw[field] = (check_flag(servo[key], f"{w}.servo.{key}") if field == "acceleration_feedforward"
                         else check_per_joint(servo[key], f"{w}.servo.{key}"))
    thresholds = check_keys(sec.get("thresholds", {}), _THRESH, f"{w}.thresholds", _RENAMED)
    for key in _THRESH:
        if key in thresholds:
            kw[key] = float(check_number(thresholds[key], f"{w}.thresholds.{key}"))
    return SimParams(**kw)


def _links(links, where: str) -> dict:
    if not isinstance(links, list) or len(links) != 3:
        raise InputError(f"{where} must be a list of 3 links, one per joint, base to tool")
    defaults = SimParams()
    cols: dict = {field: list(getattr(defaults, field)) for field in _LINK.values()}
    for k, link in enumerate(links):
        link = check_keys(link, _LINK, f"{where}[{k}]", _RENAMED)
        for key, field in _LINK.items():
            if key in link:
                at = f"{where}[{k}].{key}"
                cols[field][k] = (float(check_number(link[key], at)) if key == "mass"
                                  else check_vector(link[key], 3, at))
    return cols


def sim_params_for(wrist: Wrist) -> SimParams:
    """The simulation data that goes with ``wrist``: the ``simulation:`` section of the file it was loaded
    from, or the shipped one for a wrist built in code or read from a MuJoCo model."""
    src = Path(wrist.source)
    return load_sim_params(src if src.suffix.lower() in (".yaml", ".yml") and src.is_file() else None)
