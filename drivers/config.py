"""The servo bus configuration (``configs/servos.yaml``): load, validate, convert joint angles to ticks.

Every problem raises :class:`trajgen.errors.InputError` with one line naming the file, the key and the fix;
unknown keys are rejected by name so a typo never silently falls back to a default (keys renamed since an
earlier layout, ``rate_hz`` and ``velocity_limit``, are refused with their new name; ``docs/vocabulary.md``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from trajgen.errors import InputError
from trajgen.io import check_number as number
from trajgen.io import read_yaml, renamed_key

# baud rates the SDK's PortHandler accepts (PortHandler.getCFlagBaud); others make openPort() fail
SDK_BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600, 1000000, 1152000,
             2000000, 2500000, 3000000, 3500000, 4000000)
# Model Number (0) of X-series servos this driver knows (e-manual)
KNOWN_MODELS = {"XL430-W250": 1060, "XM430-W210": 1030, "XM430-W350": 1020, "XH430-W210": 1010,
                "XH430-W350": 1000, "XM540-W150": 1130, "XM540-W270": 1120, "XC430-W150": 1070}
OPERATING_MODES = (3, 4)
STOP_POLICIES = ("hold", "torque_off")
MAX_RATE_HZ = 2000.0
EXTENDED_RANGE_TICKS = 1_048_575   # extended position mode: ±256 revolutions

DEFAULT_RT_PRIORITY = 50          # SCHED_FIFO priority of the streaming loop unless servos.yaml says otherwise

_TOP_KEYS = {"port", "baud", "protocol", "rate", "operating_mode", "stop_policy", "comm_retries",
             "max_approach_velocity", "read_back", "watchdog_ms", "max_stall_ms", "max_following_error", "realtime",
             "joints"}
_OPTIONAL_TOP = {"rate", "watchdog_ms", "max_stall_ms", "max_following_error", "realtime"}
_JOINT_KEYS = {"name", "id", "model", "model_number", "zero_offset_ticks", "direction", "ticks_per_rev",
               "position_limits", "max_joint_velocity", "operating_mode"}
_REALTIME_KEYS = {"priority", "lock_memory", "cpu"}
_RENAMED = {"rate_hz": "rate", "velocity_limit": "max_joint_velocity",
            "approach_speed": "max_approach_velocity"}


@dataclasses.dataclass(frozen=True)
class RealtimeSettings:
    """How the streaming loop asks the OS for real-time service (``realtime:`` in servos.yaml).

    ``priority``: SCHED_FIFO priority 1..99, or None for the normal scheduler; ``lock_memory``: mlockall the
    process so no page fault stalls the loop; ``cpu``: pin the streaming thread to this core (None: any).
    The garbage collector is kept out of the loop whenever ``enabled``.
    """

    priority: int | None = DEFAULT_RT_PRIORITY
    lock_memory: bool = True
    cpu: int | None = None

    @property
    def enabled(self) -> bool:
        return self.priority is not None or self.lock_memory or self.cpu is not None


REALTIME_OFF = RealtimeSettings(priority=None, lock_memory=False, cpu=None)


@dataclasses.dataclass(frozen=True)
class JointServo:
    """One servo driving one wrist joint; angles in rad, positions in encoder ticks."""

    name: str
    id: int
    model: str
    model_number: int
    zero_offset_ticks: int
    direction: int
    ticks_per_rev: int
    position_limits: tuple[float, float]
    max_joint_velocity: float         # rad/s, the servo's own speed limit; also written to Velocity Limit (44)
    operating_mode: int

    @property
    def ticks_per_rad(self) -> float:
        return self.ticks_per_rev / (2 * math.pi)

    def to_ticks(self, rad):
        """Joint angle(s) in rad -> (float) ticks; round before sending."""
        return self.zero_offset_ticks + self.direction * np.asarray(rad, dtype=float) * self.ticks_per_rad

    def to_rad(self, ticks):
        return (np.asarray(ticks, dtype=float) - self.zero_offset_ticks) * self.direction / self.ticks_per_rad

    @property
    def tick_limits(self) -> tuple[int, int]:
        """The position limits in ticks, rounded inwards, ordered low-high whatever the direction."""
        a, b = (float(self.to_ticks(x)) for x in self.position_limits)
        lo, hi = min(a, b), max(a, b)
        return math.ceil(lo - 1e-9), math.floor(hi + 1e-9)


@dataclasses.dataclass(frozen=True)
class ServoConfig:
    """The validated contents of servos.yaml."""

    port: str
    baud: int
    protocol: float
    rate: float | None                # control rate, Hz; None: the trajectory's own sample rate
    operating_mode: int
    stop_policy: str
    comm_retries: int
    max_approach_velocity: float
    read_back: bool
    watchdog_ms: int
    max_stall_ms: float
    joints: tuple[JointServo, ...]
    max_following_error: float = 0.0  # rad; 0: off
    realtime: RealtimeSettings = RealtimeSettings()
    source: str = "<servos>"

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def ids(self) -> list[int]:
        return [j.id for j in self.joints]

    def replace(self, **changes) -> ServoConfig:
        """A copy with some fields changed, validated again."""
        cfg = dataclasses.replace(self, **changes)
        validate(cfg)
        return cfg


def _num(where: str, value, *, integer: bool = False, positive: bool = False, nonneg: bool = False):
    return number(value, where, integer=integer, positive=positive, nonnegative=nonneg)


def _reject_unknown(where: str, data: dict, allowed: set) -> None:
    unknown = sorted(map(str, set(data) - allowed))
    renamed = [k for k in unknown if k in _RENAMED]
    if renamed:
        raise InputError(renamed_key(where, renamed[0], _RENAMED[renamed[0]]))
    if unknown:
        raise InputError(f"{where}: unknown key(s) {', '.join(map(str, unknown))}; allowed: {', '.join(sorted(allowed))}")


def _require(where: str, data: dict, keys) -> None:
    missing = [k for k in keys if k not in data]
    if missing:
        raise InputError(f"{where}: missing key(s) {', '.join(missing)}")


def _joint(src: str, i: int, data, default_mode: int) -> JointServo:
    where = f"{src}: joints[{i}]"
    if not isinstance(data, dict):
        raise InputError(f"{where} must be a mapping with keys name, id, model, ... (found {type(data).__name__})")
    _reject_unknown(where, data, _JOINT_KEYS)
    _require(where, data, sorted(_JOINT_KEYS - {"operating_mode"}))
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise InputError(f"{where}.name must be a non-empty string (found {name!r})")
    lims = data["position_limits"]
    if not isinstance(lims, (list, tuple)) or len(lims) != 2:
        raise InputError(f"{where}.position_limits must be [low, high] in rad (found {lims!r})")
    lo, hi = (float(_num(f"{where}.position_limits", x)) for x in lims)
    if not isinstance(data["model"], str):
        raise InputError(f"{where}.model must be a model name such as XM430-W350 (found {data['model']!r})")
    return JointServo(
        name=name,
        id=_num(f"{where}.id", data["id"], integer=True),
        model=data["model"],
        model_number=_num(f"{where}.model_number", data["model_number"], integer=True),
        zero_offset_ticks=_num(f"{where}.zero_offset_ticks", data["zero_offset_ticks"], integer=True),
        direction=_num(f"{where}.direction", data["direction"], integer=True),
        ticks_per_rev=_num(f"{where}.ticks_per_rev", data["ticks_per_rev"], integer=True, positive=True),
        position_limits=(lo, hi),
        max_joint_velocity=float(_num(f"{where}.max_joint_velocity", data["max_joint_velocity"], positive=True)),
        operating_mode=_num(f"{where}.operating_mode", data.get("operating_mode", default_mode), integer=True),
    )


def validate(cfg: ServoConfig) -> None:
    """Check the cross-field rules; raises InputError naming the first violation."""
    src = cfg.source
    if cfg.protocol != 2.0:
        raise InputError(f"{src}: protocol must be 2.0 (found {cfg.protocol}); Protocol 1.0 servos are not supported")
    if cfg.baud not in SDK_BAUDS:
        raise InputError(f"{src}: baud {cfg.baud} is not a rate the Dynamixel SDK can open; use one of "
                         f"{', '.join(map(str, SDK_BAUDS))}")
    if cfg.rate is not None and not 0 < cfg.rate <= MAX_RATE_HZ:
        raise InputError(f"{src}: rate must be in (0, {MAX_RATE_HZ:g}] Hz (found {cfg.rate:g}); or leave it out "
                         f"to stream at the trajectory's own rate")
    if cfg.stop_policy not in STOP_POLICIES:
        raise InputError(f"{src}: stop_policy must be one of {', '.join(STOP_POLICIES)} (found {cfg.stop_policy!r})")
    if cfg.max_following_error and not cfg.read_back:
        raise InputError(f"{src}: max_following_error needs read_back: true (without it nothing measures how far "
                         "the servos are from their goals); set read_back: true, or max_following_error: 0")
    if cfg.watchdog_ms and (not 20 <= cfg.watchdog_ms <= 127 * 20 or cfg.watchdog_ms % 20):
        raise InputError(f"{src}: watchdog_ms must be 0 (off) or a multiple of 20 from 20 to 2540 ms, the servos "
                         f"counting it in 20 ms units (found {cfg.watchdog_ms})")
    if not cfg.joints:
        raise InputError(f"{src}: joints must list at least one servo")
    ids = [j.id for j in cfg.joints]
    names = [j.name for j in cfg.joints]
    for k, j in enumerate(cfg.joints):
        where = f"{src}: joints[{k}] ({j.name})"
        if not 0 <= j.id <= 252:
            raise InputError(f"{where}: id must be 0..252 (found {j.id})")
        if ids.count(j.id) > 1:
            raise InputError(f"{where}: id {j.id} is used by more than one joint; give each servo its own ID")
        if names.count(j.name) > 1:
            raise InputError(f"{where}: joint name {j.name!r} appears twice")
        if j.model in KNOWN_MODELS and KNOWN_MODELS[j.model] != j.model_number:
            raise InputError(f"{where}: model_number {j.model_number} does not match {j.model} "
                             f"(expected {KNOWN_MODELS[j.model]})")
        if j.direction not in (1, -1):
            raise InputError(f"{where}: direction must be +1 or -1 (found {j.direction})")
        if j.operating_mode not in OPERATING_MODES:
            raise InputError(f"{where}: operating_mode must be 3 (position) or 4 (extended position) "
                             f"(found {j.operating_mode})")
        lo, hi = j.position_limits
        if not lo < hi:
            raise InputError(f"{where}: position_limits must be [low, high] with low < high (found [{lo}, {hi}])")
        tlo, thi = j.tick_limits
        if j.operating_mode == 3 and (tlo < 0 or thi > j.ticks_per_rev - 1):
            raise InputError(f"{where}: position_limits [{lo}, {hi}] rad map to ticks [{tlo}, {thi}], outside the "
                             f"one-turn range 0..{j.ticks_per_rev - 1} of operating mode 3; narrow them, move "
                             f"zero_offset_ticks or use operating_mode 4")
        if abs(tlo) > EXTENDED_RANGE_TICKS or abs(thi) > EXTENDED_RANGE_TICKS:
            raise InputError(f"{where}: position_limits exceed the extended-position range of ±256 turns")
        if cfg.max_approach_velocity > j.max_joint_velocity:
            raise InputError(f"{src}: max_approach_velocity {cfg.max_approach_velocity} rad/s exceeds {j.name}'s "
                             f"max_joint_velocity {j.max_joint_velocity} rad/s; lower max_approach_velocity")


def from_dict(data, source: str = "<servos>") -> ServoConfig:
    """Build and validate a :class:`ServoConfig` from parsed YAML."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a mapping of settings at the top level")
    _reject_unknown(source, data, _TOP_KEYS)
    _require(source, data, sorted(_TOP_KEYS - _OPTIONAL_TOP))
    for key in ("port", "stop_policy"):
        if not isinstance(data[key], str):
            raise InputError(f"{source}: {key} must be a string (found {data[key]!r})")
    if not isinstance(data["read_back"], bool):
        raise InputError(f"{source}: read_back must be true or false (found {data['read_back']!r})")
    joints = data["joints"]
    if not isinstance(joints, list):
        raise InputError(f"{source}: joints must be a list of servos")
    mode = _num(f"{source}: operating_mode", data["operating_mode"], integer=True)
    cfg = ServoConfig(
        port=data["port"],
        baud=_num(f"{source}: baud", data["baud"], integer=True, positive=True),
        protocol=float(_num(f"{source}: protocol", data["protocol"])),
        rate=None if data.get("rate") is None else float(_num(f"{source}: rate", data["rate"], positive=True)),
        operating_mode=mode,
        stop_policy=data["stop_policy"],
        comm_retries=_num(f"{source}: comm_retries", data["comm_retries"], integer=True, nonneg=True),
        max_approach_velocity=float(_num(f"{source}: max_approach_velocity", data["max_approach_velocity"],
                                         positive=True)),
        read_back=data["read_back"],
        watchdog_ms=_num(f"{source}: watchdog_ms", data.get("watchdog_ms", 0), integer=True, nonneg=True),
        max_stall_ms=float(_num(f"{source}: max_stall_ms", data.get("max_stall_ms", 100.0), positive=True)),
        max_following_error=float(_num(f"{source}: max_following_error", data.get("max_following_error", 0.0),
                                       nonneg=True)),
        joints=tuple(_joint(source, i, j, mode) for i, j in enumerate(joints)),
        realtime=_realtime(source, data.get("realtime", {})),
        source=source,
    )
    validate(cfg)
    return cfg


def _realtime(source: str, data) -> RealtimeSettings:
    """``realtime: false`` (off), ``true`` / absent (defaults) or a mapping of priority, lock_memory, cpu."""
    where = f"{source}: realtime"
    if data is False:
        return REALTIME_OFF
    if data is True or data is None:
        return RealtimeSettings()
    if not isinstance(data, dict):
        raise InputError(f"{where} must be false or a mapping such as {{priority: 50}} (found {data!r})")
    _reject_unknown(where, data, _REALTIME_KEYS)
    priority = data.get("priority", DEFAULT_RT_PRIORITY)
    if priority is not None and priority is not False:
        priority = _num(f"{where}.priority", priority, integer=True)
        if not 1 <= priority <= 99:
            raise InputError(f"{where}.priority must be a SCHED_FIFO priority 1..99, or false (found {priority})")
    else:
        priority = None
    lock = data.get("lock_memory", True)
    if not isinstance(lock, bool):
        raise InputError(f"{where}.lock_memory must be true or false (found {lock!r})")
    cpu = data.get("cpu")
    if cpu is not None:
        cpu = _num(f"{where}.cpu", cpu, integer=True, nonneg=True)
    return RealtimeSettings(priority=priority, lock_memory=lock, cpu=cpu)


def load_servos(path) -> ServoConfig:
    """Read and validate a servos YAML file (missing file, non-UTF-8 bytes, bad YAML: one line each)."""
    return from_dict(read_yaml(path, "servo config"), str(path))


def check_joint_names(cfg: ServoConfig, wrist_names) -> None:
    """Servos map to wrist joints by order; their names must match the wrist's or be the generic j1..jk."""
    wrist_names = list(wrist_names)
    if len(wrist_names) != len(cfg.joints):
        raise InputError(f"{cfg.source}: {len(cfg.joints)} servos for a wrist with {len(wrist_names)} joints; "
                         f"list one servo per wrist joint")
    generic = [f"j{i + 1}" for i in range(len(cfg.joints))]
    if cfg.joint_names not in (wrist_names, generic):
        raise InputError(f"{cfg.source}: servo joint names {cfg.joint_names} do not match the wrist's {wrist_names} "
                         f"(servos map to joints by order); rename them in servos.yaml")
