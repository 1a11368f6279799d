"""The waypoint file: YAML in, validated orientations, times, dwells and limits out.

Schema (unknown keys are rejected by name)::

    waypoints:                       # at least two
      - {quat: [1, 0, 0, 0], time: 0.0}              # scalar-first unless quat_order: xyzw
      - {euler: [0, 45, 0], seq: ZYX, degrees: true}  # scipy sequence: intrinsic upper, extrinsic lower
      - {matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
      - {rotvec: [0, 0, 0.5]}                          # axis × angle, rad
      - {quat: [...], dwell: 1.5}                      # untimed only: hold 1.5 s here
    limits: {max_angular_velocity: 2.0, max_angular_acceleration: 8.0, max_angular_jerk: 80.0}
                                     # rad/s, rad/s², rad/s³ (the keywords of trajgen.plan): the first two
                                     # needed without times, the jerk optional; with times the limits are
                                     # checked and violations reported
    quat_order: wxyz                 # or xyzw (scipy's default order)
    normalize: false                 # true: accept quaternions whose norm is off 1 and normalise them
    rate: 500                        # optional default control rate, Hz
    max_deviation_deg: 2.0           # untimed only: blend the corners, the path within 2° of the polygon
    smoothing_deg: 1.5               # timed only: a least-jerk fit within 1.5° of every waypoint

Numbers may be written with an exponent alone (``1.7e9``, ``5e-1``), as in YAML 1.2; they must be YAML numbers
(``true`` and the text ``'1'`` are refused wherever a number goes). ``limits`` is a mapping (leave it out for
none), a ``label`` text or a number, and every key is text and given once (:func:`trajgen.io.read_yaml`
refuses a repeated key, and documents whose aliases expand beyond what a waypoint file holds).
``time`` is given for all waypoints or for none, in seconds on any clock (0, a Unix timestamp, negative):
the trajectory's samples are on the same clock. A waypoint repeated with a later time is a dwell; with no
times, use ``dwell``. Waypoints that are all one attitude are a hold (over their times, or untimed over their
dwells, a single sample without any). Each waypoint has exactly one of quat / euler / matrix / rotvec.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.errors import InputError
from trajgen.io.configs import read_yaml
from trajgen.io.validation import is_real, number, renamed_key, shown

TOP_KEYS = {"waypoints", "limits", "quat_order", "normalize", "rate", "name", "description", "max_deviation_deg",
            "smoothing_deg"}
#: top-level keys in degrees and the planner keywords (rad) they become
PATH_KEYS = {"max_deviation_deg": "max_deviation", "smoothing_deg": "smoothing"}
WAYPOINT_KEYS = {"quat", "euler", "matrix", "rotvec", "time", "dwell", "seq", "degrees", "label"}
#: the limits a waypoint file may give: the names of :func:`trajgen.plan`'s keywords
LIMIT_KEYS = ("max_angular_velocity", "max_angular_acceleration", "max_angular_jerk")
#: limit keys of an earlier layout, refused with their new name
RENAMED_LIMIT_KEYS = {k.removeprefix("max_"): k for k in LIMIT_KEYS}
ORIENTATION_KEYS = ("quat", "euler", "matrix", "rotvec")


@dataclasses.dataclass
class Waypoints:
    """Validated waypoints: scalar-first unit quaternions (N, 4), times (N,) or None, dwells, limits.

    ``limits`` maps the keywords of :func:`trajgen.plan` (``max_angular_velocity`` …) to their values;
    :meth:`~trajgen.waypoints.waypoint_file.Waypoints.planner_options` is the one translation of a waypoint file into planner keywords."""

    quats: np.ndarray
    times: np.ndarray | None = None
    dwell: dict = dataclasses.field(default_factory=dict)
    limits: dict = dataclasses.field(default_factory=dict)
    rate: float | None = None
    labels: list = dataclasses.field(default_factory=list)
    #: the file's path options as planner keywords in rad (``max_deviation``, ``smoothing``)
    path_options: dict = dataclasses.field(default_factory=dict)

    def plan(self, rate=None, **options):
        """Plan these waypoints (see :func:`trajgen.plan`)."""
        from trajgen.planning.planner import plan

        return plan(self.quats, self.times, **self.planner_options(rate, **options))

    def plan_spline(self, rate=None, **options):
        """The continuous plan of these waypoints (see :func:`trajgen.plan_spline`); its ``info["rate"]``
        is the control rate used (``rate``, else the file's)."""
        from trajgen.planning.planner import plan_spline

        return plan_spline(self.quats, self.times, **self.planner_options(rate, **options))

    def planner_options(self, rate=None, **options) -> dict:
        """The keywords of :func:`trajgen.plan` for these waypoints, times aside: the control rate (``rate``,
        else the file's), every limit of the file (``max_angular_velocity``, ``max_angular_acceleration``,
        ``max_angular_jerk``), the dwells and the path bounds (``max_deviation``, ``smoothing``, from
        ``max_deviation_deg`` and ``smoothing_deg``), each unless ``options`` gives it, and ``options``
        themselves. Every command that plans a waypoint file plans it with these."""
        rate = rate if rate is not None else self.rate
        if rate is None:
            raise InputError("no control rate: give rate=HZ (or set `rate:` in the waypoint file)")
        limits = {key: self.limits.get(key) for key in LIMIT_KEYS}
        return {"rate": rate, "dwell": self.dwell or None, **limits, **self.path_options, **options}


def _number(value, where, what, positive=False, nonnegative=False):
    return float(number(value, f"{where}: {what}", positive=positive, nonnegative=nonnegative))


def _numbers(value):
    """``value`` as a list of real numbers if it is a list (or tuple, or 1-D array) of them, else None: YAML's
    ``true`` is not 1 and the text ``"1"`` is not a number (numpy would convert both)."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)) and all(is_real(v) for v in value):
        return list(value)
    return None


def _as_floats(values) -> np.ndarray:
    """Real numbers as float64, an integer beyond float64's range as an infinity (refused as non-finite)."""
    def one(v):
        try:
            return float(v)
        except OverflowError:
            return float("inf") if v > 0 else float("-inf")
    return np.array([one(v) for v in values], dtype=float)


def _vector(value, length, where, what):
    values = _numbers(value)
    if values is None:
        raise InputError(f"{where}: {what} must be a list of {length} numbers, got {shown(value)}")
    if len(values) != length:
        raise InputError(f"{where}: {what} must have {length} numbers, got {len(values)}")
    arr = _as_floats(values)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{where}: {what} has a non-finite value {arr.tolist()}")
    return arr


def _matrix(value, where):
    """A waypoint's ``matrix``: 3 rows of 3 finite numbers (whether it is a rotation is checked after)."""
    rows = value.tolist() if isinstance(value, np.ndarray) else value
    rows = [_numbers(r) for r in rows] if isinstance(rows, (list, tuple)) else None
    if rows is None or any(r is None for r in rows):
        raise InputError(f"{where}: matrix must be 3 rows of 3 numbers, got {shown(value)}")
    if len(rows) != 3 or any(len(r) != 3 for r in rows):
        shape = (len(rows), len(rows[0])) if rows and all(len(r) == len(rows[0]) for r in rows) else None
        raise InputError(f"{where}: matrix must be 3×3, got " + (f"shape {shape}" if shape else
                                                                 f"rows of {[len(r) for r in rows]} numbers"))
    m = np.array([_as_floats(r) for r in rows])
    if not np.all(np.isfinite(m)):
        raise InputError(f"{where}: matrix has a non-finite value {m.tolist()}")
    return m


def _orientation(entry, where, scalar_first, normalize):
    from scipy.spatial.transform import Rotation

    given = [k for k in ORIENTATION_KEYS if k in entry]
    if len(given) != 1:
        raise InputError(f"{where}: give exactly one of {', '.join(ORIENTATION_KEYS)} (found {given or 'none'})")
    key = given[0]
    if key != "euler" and ("seq" in entry or "degrees" in entry):
        raise InputError(f"{where}: `seq` and `degrees` belong to `euler` entries")
    if key == "quat":
        q = _vector(entry["quat"], 4, where, "quat")
        if not scalar_first:
            q = np.roll(q, 1)
        n = np.linalg.norm(q)
        if n < 1e-12:
            raise InputError(f"{where}: quat is zero; give a unit quaternion [w, x, y, z]")
        if abs(n - 1) > 1e-6 and not normalize:
            raise InputError(f"{where}: quat norm is {n:.9g}, not 1; normalise it or set `normalize: true`")
        return q / n
    if key == "euler":
        angles = _vector(entry["euler"], 3, where, "euler")
        seq = entry.get("seq")
        if not isinstance(seq, str):
            raise InputError(f"{where}: euler needs `seq`, a scipy axis sequence such as ZYX (intrinsic) or xyz")
        degrees = entry.get("degrees", False)
        if not isinstance(degrees, bool):
            raise InputError(f"{where}: `degrees` must be true or false")
        try:
            rot = Rotation.from_euler(seq, angles, degrees=degrees)
        except ValueError as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            reason = reason if len(reason) <= 200 else reason[:200] + "..."
            raise InputError(f"{where}: bad euler sequence {shown(seq)} ({reason})") from None
        return rot.as_quat(scalar_first=True)
    if key == "matrix":
        from trajgen.geometry.quaternion import rotations_from_matrices

        m = _matrix(entry["matrix"], where)
        return rotations_from_matrices(m[None], label=lambda _: where)[0]
    rv = _vector(entry["rotvec"], 3, where, "rotvec")
    return Rotation.from_rotvec(rv).as_quat(scalar_first=True)


def parse_waypoints(doc, source="waypoints") -> Waypoints:
    """Validate a parsed YAML document (a dict) into :class:`Waypoints`; every message starts with
    ``source``."""
    if not isinstance(doc, dict):
        raise InputError(f"{source}: the file must be a mapping with a `waypoints:` list")
    unknown = sorted(set(doc) - TOP_KEYS, key=str)  # keys need not be text (`1: x`)
    if unknown:
        raise InputError(f"{source}: unknown key {shown(unknown[0])} (allowed: {', '.join(sorted(TOP_KEYS))})")
    order = doc.get("quat_order", "wxyz")
    if order not in ("wxyz", "xyzw"):
        raise InputError(f"{source}: quat_order must be wxyz (scalar-first) or xyzw, got {shown(order)}")
    normalize = doc.get("normalize", False)
    if not isinstance(normalize, bool):
        raise InputError(f"{source}: normalize must be true or false")
    entries = doc.get("waypoints")
    if not isinstance(entries, list):
        raise InputError(f"{source}: `waypoints` must be a list of waypoint entries")
    if len(entries) < 2:
        raise InputError(f"{source}: need at least two waypoints, found {len(entries)}")
    quats, times, dwell, labels = _entries(entries, source, order == "wxyz", normalize)
    t = _times(times, dwell, source)
    q = np.asarray(quats)
    if t is None:
        _check_repeats(q, source)
    limits = _limits(doc, source, timed=t is not None)
    rate = _number(doc["rate"], source, "rate", positive=True) if "rate" in doc else None
    path = {PATH_KEYS[k]: np.radians(_number(doc[k], source, k, nonnegative=True)) for k in PATH_KEYS if k in doc}
    return Waypoints(quats=q, times=t, dwell=dwell, limits=limits, rate=rate, labels=labels, path_options=path)


def _entries(entries, source, scalar_first, normalize):
    """Per waypoint entry: its orientation, its time (None if absent), its dwell (by index, where given)
    and its label (its index unless given)."""
    quats, times, dwell, labels = [], [], {}, []
    for i, entry in enumerate(entries):
        where = f"{source}: waypoint {i}"
        if not isinstance(entry, dict):
            raise InputError(f"{where}: must be a mapping such as {{quat: [1, 0, 0, 0]}}")
        unknown = sorted(set(entry) - WAYPOINT_KEYS, key=str)
        if unknown:
            raise InputError(f"{where}: unknown key {shown(unknown[0])} (allowed: {', '.join(sorted(WAYPOINT_KEYS))})")
        quats.append(_orientation(entry, where, scalar_first, normalize))
        times.append(_number(entry["time"], where, "time") if "time" in entry else None)
        if "dwell" in entry:
            dwell[i] = _number(entry["dwell"], where, "dwell", nonnegative=True)
        labels.append(_label(entry.get("label", i), where))
    return quats, times, dwell, labels


def _label(value, where) -> str:
    """A waypoint's ``label`` as text: a string or a number (a list or a mapping is not a name)."""
    if not (isinstance(value, str) or is_real(value)):
        raise InputError(f"{where}: label must be text or a number, got {shown(value)}")
    return str(value)


def _times(times, dwell, source):
    """The waypoint times (None for untimed waypoints): given for all waypoints or for none, increasing, and
    without dwells (with times, a hold is a repeated waypoint)."""
    timed = [t is not None for t in times]
    if any(timed) and not all(timed):
        missing = timed.index(False) if timed[0] else timed.index(True)
        raise InputError(f"{source}: waypoint {missing} — give `time` for all waypoints or for none")
    if not all(timed):
        return None
    t = np.asarray(times, float)
    if dwell:
        raise InputError(f"{source}: waypoint {min(dwell)} — `dwell` is for untimed waypoints; "
                         "with times, repeat the waypoint with a later time")
    step = np.diff(t)
    if np.any(step <= 0):
        i = int(np.argmax(step <= 0)) + 1
        raise InputError(f"{source}: waypoint {i} — times must increase ({t[i]:g} s after {t[i - 1]:g} s)")
    return t


def _check_repeats(q, source):
    """Untimed waypoints: a waypoint repeating the one before has no time to hold it in (unless all are one
    attitude, which is a hold, planned as such)."""
    from trajgen.geometry.quaternion import rotation_angle

    same = rotation_angle(q[:-1], q[1:]) < 1e-9
    if np.any(same) and not np.all(same):
        i = int(np.argmax(same)) + 1
        raise InputError(f"{source}: waypoint {i} repeats waypoint {i - 1} with no time in between; "
                         "remove it, or give times (a repeat with a later time is a dwell) or a `dwell`")


def _limits(doc, source, timed):
    """The file's `limits:` (positive numbers under their names); untimed waypoints need the velocity and
    acceleration limits to be timed from."""
    limits = doc.get("limits", {})
    if not isinstance(limits, dict):  # `limits: 0`, `limits: []`, an empty `limits:` are not "no limits"
        raise InputError(f"{source}: limits must be a mapping such as {{max_angular_velocity: 2.0, ...}}, got "
                         f"{'nothing (null)' if limits is None else shown(limits)}; leave the key out for none")
    unknown = sorted(set(limits) - set(LIMIT_KEYS), key=str)
    old = [k for k in unknown if k in RENAMED_LIMIT_KEYS]
    if old:
        raise InputError(renamed_key(f"{source}: limits", old[0], RENAMED_LIMIT_KEYS[old[0]]))
    if unknown:
        raise InputError(f"{source}: limits: unknown key {shown(unknown[0])} (allowed: {', '.join(sorted(LIMIT_KEYS))})")
    lim = {k: _number(v, f"{source}: limits", k, positive=True) for k, v in limits.items()}
    if not timed and not {"max_angular_velocity", "max_angular_acceleration"} <= set(lim):
        raise InputError(f"{source}: waypoints have no times, so `limits` needs max_angular_velocity and "
                         "max_angular_acceleration (rad/s, rad/s²)")
    return lim


def load_waypoints(path) -> Waypoints:
    """Read and validate a waypoint YAML file (see the module docstring for the schema)."""
    # a syntax error starts with the path alone, as every message of parse_waypoints does
    return parse_waypoints(read_yaml(path, "waypoint file", source=str(path)), str(path))
