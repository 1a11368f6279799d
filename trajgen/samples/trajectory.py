"""The sampled trajectory: plain arrays at the control rate, saved as CSV or NPZ.

Conventions: quaternions scalar-first ``[w, x, y, z]``; ``omega`` and ``alpha`` are the angular velocity and
acceleration in the world frame, ``q̇ = ½ ω ⊗ q``; SI units. Joint columns are present only when the
trajectory was planned (or annotated) for a wrist.

CSV layout: one header line, then one row per sample. A column is named ``field.component`` — the
:class:`Trajectory` field, a dot, the component (``w x y z`` of the quaternion, ``x y z`` of a vector, the joint's
name for a joint array): ``t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z``, then
``jerk.x,jerk.y,jerk.z`` when present and, when joints are present, ``joints.NAME`` per joint followed by
``joint_velocity.NAME``, ``joint_acceleration.NAME`` and ``joint_jerk.NAME`` (each group when present). The
header is the only non-data line, so any CSV reader takes the file, and the joint names read back exactly.
Values have 17 significant digits and read back exactly (:mod:`trajgen.io.csv_text`). NPZ holds one array
per field (``t``, ``q``, ``omega``, ``alpha``, ``jerk``, ``joints``, ..., ``joint_names``).

Files are written atomically (temporary file in the same folder, then ``os.replace``), so a failed run never
leaves a partial output, and in pieces (:func:`write_samples`), so a plan of any length is written in
bounded memory.
"""

from __future__ import annotations

import dataclasses
import itertools
import shutil
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from trajgen.errors import InputError
from trajgen.io import csv_text
from trajgen.io.files import open_atomic
from trajgen.io.progress import Progress

BASE_COLUMNS = ("t", "q.w", "q.x", "q.y", "q.z", "omega.x", "omega.y", "omega.z", "alpha.x", "alpha.y", "alpha.z")
JERK_COLUMNS = ("jerk.x", "jerk.y", "jerk.z")
#: joint arrays, in column order; their columns are ``FIELD.NAME`` for each joint name
JOINT_FIELDS = ("joints", "joint_velocity", "joint_acceleration", "joint_jerk")


#: the header of files written before the columns were named ``field.component``
_OLD_BASE_COLUMNS = ("t", "qw", "qx", "qy", "qz", "wx", "wy", "wz", "ax", "ay", "az")


def generic_joint_names(k: int) -> tuple[str, ...]:
    """``j1 … jk``: the names of joints that were given no names."""
    return tuple(f"j{i + 1}" for i in range(k))


@dataclasses.dataclass
class Trajectory:
    """Samples of an orientation trajectory at a fixed control rate.

    Attributes
    ----------
    t : (N,) sample times in seconds on the waypoints' clock: ``t[k] = t₀ + k / rate``, t₀ = ``t[0]`` the first
        waypoint time (0 for a plan from limits unless ``start_time`` was given). Stored as float64, so far
        from 0 they carry that clock's resolution (2.4·10⁻⁷ s at a Unix timestamp of 1.7·10⁹ s); the other
        columns of a planned trajectory are evaluated at the exact instants t₀ + k / rate, and the spacing
        is better read as ``1 / rate`` (or from ``t - t[0]``) than from ``np.diff(t)``.
    q : (N, 4) unit quaternions, scalar-first.
    omega : (N, 3) world-frame angular velocity, rad/s.
    alpha : (N, 3) world-frame angular acceleration, rad/s².
    jerk : (N, 3) world-frame angular jerk dα/dt, rad/s³, or None.
    joints, joint_velocity, joint_acceleration, joint_jerk : (N, k) wrist joint angles (rad) and their first
        three time derivatives, or None.
    joint_names : the k joint names, base to tool (default ``j1 … jk``); saved in the CSV header.
    info : free-form metadata (method, duration bound, limits used, ...); not saved to CSV.
    spline : the continuous spline behind the samples, when planned; not saved.
    """

    t: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    joints: np.ndarray | None = None
    joint_velocity: np.ndarray | None = None
    joint_acceleration: np.ndarray | None = None
    jerk: np.ndarray | None = None
    joint_jerk: np.ndarray | None = None
    joint_names: tuple[str, ...] | None = None
    info: dict = dataclasses.field(default_factory=dict)
    #: the :class:`~trajgen.splines.orientation_spline.OrientationSpline` the samples came from, when planned (not saved)
    spline: object = dataclasses.field(default=None, repr=False, compare=False)

    def __post_init__(self):
        self.t = _real(self.t, "t")
        if self.t.ndim != 1:
            raise InputError(f"Trajectory.t has shape {self.t.shape}, expected (N,): one time per sample")
        n = self.t.shape[0]
        for name, width in (("q", 4), ("omega", 3), ("alpha", 3)):
            arr = _real(getattr(self, name), name)
            if arr.shape != (n, width):
                raise InputError(f"Trajectory.{name} has shape {arr.shape}, expected ({n}, {width})")
            setattr(self, name, arr)
        if self.jerk is not None:
            arr = _real(self.jerk, "jerk")
            if arr.shape != (n, 3):
                raise InputError(f"Trajectory.jerk has shape {arr.shape}, expected ({n}, 3)")
            self.jerk = arr
        for name in JOINT_FIELDS:
            arr = getattr(self, name)
            if arr is not None:
                arr = _real(arr, name)
                if arr.ndim != 2 or arr.shape[0] != n:
                    raise InputError(f"Trajectory.{name} has shape {arr.shape}, expected ({n}, k)")
                setattr(self, name, arr)
        if self.joints is None:
            if self.joint_names is not None:
                raise InputError("Trajectory.joint_names given without joint arrays")
            return
        k = self.joints.shape[1]
        names = generic_joint_names(k) if self.joint_names is None else tuple(str(n) for n in self.joint_names)
        if len(names) != k or len(set(names)) != k or not all(names):
            raise InputError(f"Trajectory.joint_names must be {k} distinct non-empty names, got {list(names)}")
        if any("," in n or "\n" in n or n != n.strip() for n in names):
            raise InputError(f"Trajectory.joint_names {list(names)}: a name may not hold a comma, a line break or "
                             "leading or trailing spaces (it becomes a CSV column)")
        for name in JOINT_FIELDS[1:]:
            arr = getattr(self, name)
            if arr is not None and arr.shape[1] != k:
                raise InputError(f"Trajectory.{name} has {arr.shape[1]} columns, joints has {k}")
        self.joint_names = names

    def __len__(self) -> int:
        return self.t.shape[0]

    @property
    def duration(self) -> float:
        """``t[-1] − t[0]``, s."""
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    @property
    def rate(self) -> float:
        """Control rate in Hz, from the sample spacing."""
        if len(self) < 2:
            return float("nan")
        return float((len(self) - 1) / (self.t[-1] - self.t[0]))

    @property
    def has_joints(self) -> bool:
        return self.joints is not None

    def body_rates(self):
        """``[ω_b, α_b, α̇_b]``: the angular velocity, acceleration and jerk in the body frame (the last None
        without ``jerk``). ``omega``, ``alpha`` and ``jerk`` are world-frame (q̇ = ½ ω ⊗ q); scipy's
        ``RotationSpline(t, 1)`` and ``(t, 2)`` are these body-frame ω_b = Rᵀω and dω_b/dt = Rᵀα
        (:func:`trajgen.geometry.quaternion.body_rates`)."""
        from trajgen.geometry.quaternion import body_rates

        rates = body_rates(self.q, self.omega, self.alpha, self.jerk)
        return rates if self.jerk is not None else [*rates, None]

    def rotations(self):
        """The samples as a scipy ``Rotation``."""
        from scipy.spatial.transform import Rotation

        return Rotation.from_quat(self.q, scalar_first=True)

    # ---------------------------------------------------------------- columns
    def column_names(self) -> list[str]:
        names = list(BASE_COLUMNS)
        if self.jerk is not None:
            names += list(JERK_COLUMNS)
        if self.joints is not None:
            for field in JOINT_FIELDS:
                if getattr(self, field) is not None:
                    names += [f"{field}.{joint}" for joint in self.joint_names]
        return names

    def as_array(self) -> np.ndarray:
        return np.hstack(self.column_groups())

    def column_groups(self) -> list[np.ndarray]:
        """The arrays behind the columns of :meth:`column_names`, in order, each (N, k)."""
        cols = [self.t[:, None], self.q, self.omega, self.alpha]
        if self.jerk is not None:
            cols.append(self.jerk)
        for name in JOINT_FIELDS:
            arr = getattr(self, name)
            if self.joints is not None and arr is not None:
                cols.append(arr)
        return cols

    # ---------------------------------------------------------------- files
    def save(self, path) -> Path:
        """Write CSV (``.csv``) or NPZ (``.npz``) atomically; returns the path (see :func:`~trajgen.samples.trajectory.write_samples`)."""
        return write_samples(path, [self])

    @classmethod
    def load(cls, path) -> Trajectory:
        """Read a trajectory written by :meth:`save` (or any CSV with the pinned header)."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"trajectory file {path} does not exist: give the path of a .csv or .npz file")
        suffix = path.suffix.lower()
        if suffix == ".npz":
            traj = _load_npz(path, cls)
        elif suffix == ".csv":
            traj = _load_csv(path, cls)
        else:
            raise InputError(f"cannot read trajectory {path}: use a .csv or .npz file")
        _check_samples(traj, path)
        return traj


#: NPZ arrays in file order and the Trajectory fields they hold
NPZ_FIELDS = ("t", "q", "omega", "alpha", "jerk", *JOINT_FIELDS)
#: what an array of each numpy dtype kind that is not a real number holds, for the error messages
_NOT_REAL = {"b": "boolean", "c": "complex", "U": "text", "S": "bytes", "O": "object", "M": "datetime",
             "m": "timedelta", "V": "structured"}


def _real(value, name: str) -> np.ndarray:
    """``value`` as a float array, or an InputError when it holds complex numbers, text or anything else that is
    not a real number (``np.asarray(..., dtype=float)`` would drop an imaginary part with a warning only)."""
    try:
        arr = np.asarray(value)
    except ValueError as exc:
        raise InputError(f"Trajectory.{name} is not an array of numbers ({_one_line(exc)})") from None
    if arr.dtype.kind in "cUSMmV":
        raise InputError(f"Trajectory.{name} holds {_NOT_REAL[arr.dtype.kind]} values ({arr.dtype}), not real numbers")
    try:
        return np.asarray(arr, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"Trajectory.{name} must hold real numbers ({_one_line(exc)})") from None


def _one_line(exc: BaseException) -> str:
    """An exception's message on one line (its lines joined), or its type's name when it has none."""
    text = " ".join(line.strip() for line in str(exc).splitlines() if line.strip())
    return text or type(exc).__name__


def write_samples(path, chunks, *, total=None, progress=False) -> Path:
    """Write consecutive :class:`Trajectory` pieces (same columns each) to one CSV or NPZ file, atomically.

    Memory stays that of one piece: CSV rows are formatted piece by piece into the temporary file; NPZ
    arrays are spooled to temporary files beside it and stored into the archive at the end. ``total`` (the
    number of samples, if known) lets ``progress=True`` draw a bar on stderr when it is a terminal. Nothing
    is left at ``path`` (or beside it) if a piece raises. Returns the path.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz"):
        raise InputError(f"cannot save trajectory to {path}: use a .csv or .npz file name")
    # the first piece is made before the file is opened: a plan that fails its checks early (or is one piece
    # long) leaves the folder untouched
    chunks = iter(chunks)
    first = next(chunks, None)
    if first is None:
        raise InputError("no samples to write: the trajectory is empty")
    bar = Progress(total, f"writing {path.name}") if progress and total else None
    writer = _write_csv if suffix == ".csv" else _write_npz
    try:
        writer(path, itertools.chain([first], chunks), bar)
    finally:
        if bar is not None:
            bar.close()
    return path


def _pieces(chunks, bar):
    """The chunks, checked to have the columns of the first, with the progress bar advanced."""
    done, names = 0, None
    for piece in chunks:
        if names is None:
            names = piece.column_names()
        elif piece.column_names() != names:
            raise InputError(f"trajectory pieces differ in columns: {names} then {piece.column_names()}")
        yield piece
        done += len(piece)
        if bar is not None:
            bar.update(done)


def _write_csv(path, chunks, bar):
    pieces = _pieces(chunks, bar)
    first = next(pieces)
    with open_atomic(path) as fh:
        fh.write((",".join(first.column_names()) + "\n").encode())
        # rows are formatted block by block from the column arrays, without the whole table or text in memory
        csv_text.write_rows(fh, (piece.column_groups() for piece in itertools.chain([first], pieces)))


def _write_npz(path, chunks, bar):
    folder = path.parent if str(path.parent) else Path(".")
    with tempfile.TemporaryDirectory(dir=folder, prefix=f".{path.name}.") as spool:
        files, widths, rows, first_names = {}, {}, 0, None
        try:
            for piece in _pieces(chunks, bar):
                first_names = piece.joint_names
                for name in NPZ_FIELDS:
                    arr = getattr(piece, name)
                    if arr is None:
                        continue
                    if name not in files:
                        files[name] = open(Path(spool) / name, "wb")
                        widths[name] = arr.shape[1:]
                    files[name].write(np.ascontiguousarray(arr, dtype="<f8").tobytes())
                rows += len(piece)
        finally:
            for fh in files.values():
                fh.close()
        with open_atomic(path) as out, zipfile.ZipFile(out, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
            for name in files:
                header = {"descr": "<f8", "fortran_order": False, "shape": (rows, *widths[name])}
                with zf.open(f"{name}.npy", "w", force_zip64=True) as member, open(Path(spool) / name, "rb") as raw:
                    np.lib.format.write_array_header_1_0(member, header)
                    shutil.copyfileobj(raw, member, 1 << 22)
            if first_names is not None:
                with zf.open("joint_names.npy", "w") as member:
                    np.lib.format.write_array(member, np.array(first_names, dtype=str), allow_pickle=False)


def _load_npz(path: Path, cls) -> Trajectory:
    """The arrays of an NPZ trajectory, checked as the CSV reader checks its columns: only known names, real
    numbers, one row per sample; every error names the file."""
    try:
        z = np.load(path)
        if not isinstance(z, np.lib.npyio.NpzFile):       # a .npy file renamed: one array, not an archive
            raise InputError(f"{path}: one .npy array, not an NPZ archive of the arrays {', '.join(NPZ_FIELDS)}, "
                             "joint_names (save it with Trajectory.save or numpy.savez)")
        with z:
            unknown = [k for k in z.files if k not in (*NPZ_FIELDS, "joint_names")]
            if unknown:
                raise InputError(f"{path}: unknown NPZ array {unknown[0]!r} (arrays are t, q, omega, alpha, jerk, "
                                 "joints, joint_velocity, joint_acceleration, joint_jerk, joint_names)")
            arrays = {k: z[k] for k in z.files}
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"{path}: not a readable NPZ trajectory ({_one_line(exc)})") from None
    missing = {"t", "q", "omega", "alpha"} - arrays.keys()
    if missing:
        raise InputError(f"{path}: NPZ trajectory lacks arrays {sorted(missing)}")
    for name, arr in arrays.items():
        if name != "joint_names" and arr.dtype.kind not in "iuf":
            raise InputError(f"{path}: array {name!r} holds {_NOT_REAL.get(arr.dtype.kind, str(arr.dtype))} values "
                             f"({arr.dtype}), not real numbers: store it as float64 (as Trajectory.save does)")
    t = arrays["t"]
    if t.ndim != 1:
        raise InputError(f"{path}: array 't' has shape {t.shape}, expected (N,): one time per sample")
    n = len(t)
    for name, width in (("q", 4), ("omega", 3), ("alpha", 3), ("jerk", 3)):
        if name in arrays and arrays[name].shape != (n, width):
            raise InputError(f"{path}: array {name!r} has shape {arrays[name].shape}, expected ({n}, {width}): "
                             f"one row per time in 't'")
    kw = {k: v for k, v in arrays.items() if k != "joint_names"}
    joint = [k for k in JOINT_FIELDS if k in arrays]
    if joint and "joints" not in arrays:
        raise InputError(f"{path}: array {joint[0]!r} without the joint angles 'joints'")
    if "joints" in arrays:
        joints = arrays["joints"]
        if joints.ndim != 2 or joints.shape[0] != n or joints.shape[1] < 1:
            raise InputError(f"{path}: array 'joints' has shape {joints.shape}, expected ({n}, k): one row per time "
                             "in 't', one column per joint")
        k = joints.shape[1]
        for name in joint[1:]:
            if arrays[name].shape != (n, k):
                raise InputError(f"{path}: array {name!r} has shape {arrays[name].shape}, expected ({n}, {k}) "
                                 "as 'joints'")
    if "joint_names" in arrays:
        names = arrays["joint_names"]
        if "joints" not in arrays:
            raise InputError(f"{path}: array 'joint_names' without the joint angles 'joints'")
        if names.dtype.kind != "U" or names.shape != (k,):
            raise InputError(f"{path}: array 'joint_names' must hold the {k} joint names as text, got "
                             f"{names.dtype} values of shape {names.shape}")
        kw["joint_names"] = tuple(str(x) for x in names)
    try:
        return cls(**kw)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def _load_csv(path: Path, cls) -> Trajectory:
    try:
        with open(path, encoding="utf-8") as fh:
            header = fh.readline().strip()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text CSV file (it is not UTF-8)") from None
    names = [h.strip() for h in header.split(",")]
    if tuple(names[: len(BASE_COLUMNS)]) == _OLD_BASE_COLUMNS:
        raise InputError(f"{path}: columns renamed: write the header t,qw,…,az as {','.join(BASE_COLUMNS)} "
                         "(jx → jerk.x, j1 → joints.j1, j1_vel → joint_velocity.j1, j1_acc → joint_acceleration.j1, "
                         "j1_jerk → joint_jerk.j1, …) or plan the trajectory again")
    if tuple(names[: len(BASE_COLUMNS)]) != BASE_COLUMNS:
        raise InputError(f"{path}: CSV header must start with {','.join(BASE_COLUMNS)} (found {header[:80]!r})")
    with open(path, encoding="utf-8") as fh:
        fh.readline()
        if not fh.read(4096).strip():
            raise InputError(f"{path}: the CSV has a header but no samples")
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: malformed CSV row ({exc})") from None
    if data.shape[1] != len(names):
        raise InputError(f"{path}: rows have {data.shape[1]} values but the header names {len(names)} columns")
    col = {n: i for i, n in enumerate(names)}
    kw = dict(t=data[:, 0], q=data[:, 1:5], omega=data[:, 5:8], alpha=data[:, 8:11])
    if all(c in col for c in JERK_COLUMNS):
        kw["jerk"] = data[:, [col[c] for c in JERK_COLUMNS]]
    joints = [n.split(".", 1)[1] for n in names if n.startswith("joints.")]
    if joints:
        kw["joint_names"] = tuple(joints)
        for field in JOINT_FIELDS:
            wanted = [f"{field}.{joint}" for joint in joints]
            if all(c in col for c in wanted):
                kw[field] = data[:, [col[c] for c in wanted]]
    known = set(BASE_COLUMNS) | set(JERK_COLUMNS) | {f"{f}.{j}" for f in JOINT_FIELDS for j in joints}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise InputError(f"{path}: unknown CSV column {unknown[0]!r} (columns are t, q.w…, omega.x…, alpha.x…, "
                         "jerk.x…, joints.NAME, joint_velocity.NAME, joint_acceleration.NAME, joint_jerk.NAME)")
    try:
        return cls(**kw)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


#: the smallest positive normal float64: a time step below it has underflowed (and 1 / step overflows)
_TINY = float(np.finfo(float).tiny)


def _check_samples(traj: Trajectory, path) -> None:
    if len(traj) < 2:
        raise InputError(f"{path}: a trajectory needs at least 2 samples, found {len(traj)}")
    if not np.all(np.isfinite(traj.as_array())):
        row = int(np.argmax(~np.all(np.isfinite(traj.as_array()), axis=1)))
        raise InputError(f"{path}: non-finite value in sample {row}")
    t = traj.t
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        steps, span = np.diff(t), t[-1] - t[0]
    if not (np.all(np.isfinite(steps)) and np.isfinite(span)):
        raise InputError(f"{path}: the times run from {t[0]:.6g} to {t[-1]:.6g} s, a span that overflows float64 "
                         "(above 1.8e308 s): give the times in seconds, on a clock nearer the motion")
    if np.any(steps <= 0):
        row = int(np.argmax(steps <= 0)) + 1
        raise InputError(f"{path}: times must increase strictly (sample {row})")
    if np.any(steps < _TINY):
        row = int(np.argmax(steps < _TINY)) + 1
        raise InputError(f"{path}: samples {row - 1} and {row} are {steps[row - 1]:.3g} s apart, a difference that "
                         f"underflows float64 (below {_TINY:.3g} s): give the times in seconds, at a real control rate")
    norms = np.linalg.norm(traj.q, axis=1)
    bad = np.abs(norms - 1) > 1e-6
    if np.any(bad):
        row = int(np.argmax(bad))
        raise InputError(f"{path}: quaternion in sample {row} has norm {norms[row]:.6g}, expected 1")
