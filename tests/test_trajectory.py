"""Trajectory files: CSV (pinned header) and NPZ round trips, atomic writes, malformed input."""

import os
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trajgen.errors import InputError
from trajgen.io.files import write_atomic
from trajgen.samples.trajectory import BASE_COLUMNS, Trajectory

HEADER = "t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z"


def make(n=25, joints=0, seed=0, names=None):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 100.0
    q = Rotation.random(n, random_state=seed).as_quat(scalar_first=True)
    kw = {"t": t, "q": q, "omega": rng.normal(size=(n, 3)), "alpha": rng.normal(size=(n, 3))}
    if joints:
        kw.update(joints=rng.normal(size=(n, joints)), joint_velocity=rng.normal(size=(n, joints)),
                  joint_acceleration=rng.normal(size=(n, joints)), joint_names=names)
    return Trajectory(**kw)


def assert_same(a, b):
    assert a.joint_names == b.joint_names
    for name in ("t", "q", "omega", "alpha", "joints", "joint_velocity", "joint_acceleration"):
        x, y = getattr(a, name), getattr(b, name)
        if x is None:
            assert y is None, name
        else:
            np.testing.assert_array_equal(x, y, err_msg=name)  # %.17g round-trips exactly


def test_header_is_pinned():
    assert ",".join(BASE_COLUMNS) == HEADER


@pytest.mark.parametrize("joints, names", [(0, None), (3, None), (3, ("forearm roll", "wrist.angle", "rotate_2"))])
def test_csv_round_trip(tmp_path, joints, names):
    traj = make(joints=joints, names=names)
    path = traj.save(tmp_path / "out.csv")
    lines = path.read_text().splitlines()
    expected = HEADER
    if joints:
        names = names or ("j1", "j2", "j3")
        expected += "," + ",".join(f"{field}.{n}" for field in ("joints", "joint_velocity", "joint_acceleration")
                                   for n in names)
    assert lines[0] == expected
    # any CSV reader takes the file: one header line, the rest numbers, the joint names in the column names
    import csv

    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(traj) and all(float(rows[5][f"joints.{n}"]) == traj.joints[5, i]
                                          for i, n in enumerate(names or ()))
    assert len(lines) == len(traj) + 1
    assert_same(Trajectory.load(path), traj)


@pytest.mark.parametrize("joints, names", [(0, None), (2, None), (2, ("elbow", "wrist"))])
def test_npz_round_trip(tmp_path, joints, names):
    traj = make(joints=joints, names=names)
    path = traj.save(tmp_path / "out.npz")
    assert_same(Trajectory.load(path), traj)
    with np.load(path) as z:
        assert {"t", "q", "omega", "alpha"} <= set(z.files)


# --------------------------------------------------------------------------- streamed writes
def test_csv_save_refuses_non_finite_values_and_leaves_nothing(tmp_path):
    traj = make(n=3000)
    traj.omega[2900, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        traj.save(tmp_path / "x.csv")
    assert list(tmp_path.iterdir()) == []


def test_files_written_before_still_load(tmp_path):
    traj = make(joints=3)
    path = tmp_path / "old.csv"
    np.savetxt(path, traj.as_array(), delimiter=",", header=",".join(traj.column_names()), comments="", fmt="%.17g")
    assert_same(Trajectory.load(path), traj)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_written_in_pieces_equals_written_at_once(tmp_path, suffix):
    from trajgen.samples.trajectory import write_samples

    traj = make(n=103, joints=3)
    traj.jerk = np.random.default_rng(1).normal(size=(103, 3))
    cuts = [0, 1, 40, 41, 103]
    pieces = [Trajectory(**{name: getattr(traj, name)[a:b] for name in
                            ("t", "q", "omega", "alpha", "jerk", "joints", "joint_velocity", "joint_acceleration")})
              for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
    path = write_samples(tmp_path / f"p{suffix}", iter(pieces), total=len(traj), progress=True)
    back = Trajectory.load(path)
    assert_same(back, traj)
    np.testing.assert_array_equal(back.jerk, traj.jerk)
    assert [x.name for x in tmp_path.iterdir()] == [f"p{suffix}"]


def test_a_failing_piece_leaves_nothing(tmp_path):
    from trajgen.samples.trajectory import write_samples

    def pieces():
        yield make(n=10)
        raise InputError("sample 12: unreachable")

    for suffix in (".csv", ".npz"):
        with pytest.raises(InputError, match="unreachable"):
            write_samples(tmp_path / f"x{suffix}", pieces())
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(InputError, match="differ in columns"):
        write_samples(tmp_path / "y.csv", [make(n=5), make(n=5, joints=2)])
    with pytest.raises(InputError, match="empty"):
        write_samples(tmp_path / "z.csv", [])
    assert list(tmp_path.iterdir()) == []


def test_progress_bar_only_on_a_terminal():
    import io

    from trajgen.io.progress import Progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty, pipe = Tty(), io.StringIO()
    for stream in (tty, pipe):
        bar = Progress(200, "writing x.csv", stream=stream, width=10)
        bar.update(100)
        bar.update(200)
        bar.close()
    assert pipe.getvalue() == ""
    assert tty.getvalue().endswith("writing x.csv [##########] 100 %\n") and "\r" in tty.getvalue()


def test_properties():
    traj = make(n=11)
    assert len(traj) == 11 and traj.duration == pytest.approx(0.1)
    assert traj.rate == pytest.approx(100.0)
    assert not traj.has_joints
    np.testing.assert_allclose(traj.rotations().as_quat(scalar_first=True), traj.q)


def test_joint_names_are_checked():
    with pytest.raises(InputError, match="2 distinct"):
        make(joints=2, names=("a", "a"))
    with pytest.raises(InputError, match="comma"):
        make(joints=2, names=("a,b", "c"))
    with pytest.raises(InputError, match="without joint arrays"):
        Trajectory(t=[0, 1], q=[[1, 0, 0, 0]] * 2, omega=np.zeros((2, 3)), alpha=np.zeros((2, 3)), joint_names=("a",))
    assert make(joints=3).joint_names == ("j1", "j2", "j3")


def test_shape_checks():
    with pytest.raises(InputError, match="q has shape"):
        Trajectory(t=np.zeros(3), q=np.zeros((3, 3)), omega=np.zeros((3, 3)), alpha=np.zeros((3, 3)))
    with pytest.raises(InputError, match="joints"):
        Trajectory(t=np.zeros(3), q=np.zeros((3, 4)), omega=np.zeros((3, 3)), alpha=np.zeros((3, 3)),
                   joints=np.zeros((2, 2)))


def test_bad_suffix(tmp_path):
    with pytest.raises(InputError, match=".csv or .npz"):
        make().save(tmp_path / "out.txt")
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- atomic writes
def test_write_atomic_replaces_and_leaves_no_temp(tmp_path):
    p = tmp_path / "f.csv"
    p.write_text("old")
    write_atomic(p, "new")
    assert p.read_text() == "new"
    assert [x.name for x in tmp_path.iterdir()] == ["f.csv"]


def test_write_atomic_missing_folder(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        write_atomic(tmp_path / "nope" / "f.csv", b"x")
    assert list(tmp_path.iterdir()) == []


def test_write_atomic_error_leaves_no_file(tmp_path, monkeypatch):
    def boom(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(InputError, match="No space left"):
        write_atomic(tmp_path / "f.csv", b"data")
    assert list(tmp_path.iterdir()) == []


def test_write_atomic_interrupt_leaves_no_file(tmp_path, monkeypatch):
    def interrupted(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_atomic(tmp_path / "f.npz", b"data")
    assert list(tmp_path.iterdir()) == []


def test_write_atomic_keeps_old_file_on_error(tmp_path, monkeypatch):
    p = tmp_path / "f.csv"
    p.write_text("old")
    monkeypatch.setattr(os, "replace", lambda a, b: (_ for _ in ()).throw(OSError(5, "I/O error")))
    with pytest.raises(InputError):
        make().save(p)
    assert p.read_text() == "old"
    assert [x.name for x in tmp_path.iterdir()] == ["f.csv"]


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc")
def test_write_atomic_unwritable_folder():
    """/proc refuses new files even to root (a chmod-ed folder would not stop root)."""
    with pytest.raises(InputError, match="cannot write /proc/trajgen-f.csv"):
        write_atomic("/proc/trajgen-f.csv", b"x")
    assert not [p for p in Path("/proc").iterdir() if "trajgen-f" in p.name]


# --------------------------------------------------------------------------- malformed files
def _csv(tmp_path, text, name="bad.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD_ROW = "0,1,0,0,0,0,0,0,0,0,0"
ROW2 = "0.01,1,0,0,0,0,0,0,0,0,0"


@pytest.mark.parametrize("text, match", [
    ("t,qx,qy,qz,qw,wx,wy,wz,ax,ay,az\n" + GOOD_ROW + "\n" + ROW2 + "\n", "header"),
    ("", "header"),
    (HEADER + "\n" + GOOD_ROW + "\n0.01,1,0,zz,0,0,0,0,0,0,0\n", "malformed"),
    (HEADER + "\n" + GOOD_ROW + "\n0.01,1,0,0,0,0,0,0,0,0\n", "malformed"),
    (HEADER + ",j1\n" + GOOD_ROW + "\n" + ROW2 + "\n", "header names"),
    ("t,qw,qx,qy,qz,wx,wy,wz,ax,ay,az\n" + GOOD_ROW + "\n" + ROW2 + "\n", "columns renamed: .*plan the trajectory again"),
    (HEADER + ",j1\n" + GOOD_ROW + ",0\n" + ROW2 + ",0\n", "unknown CSV column 'j1'"),
    (HEADER + "\n" + GOOD_ROW + "\n", "at least 2"),
    (HEADER + "\n" + GOOD_ROW + "\n0.01,nan,0,0,0,0,0,0,0,0,0\n", "non-finite"),
    (HEADER + "\n" + GOOD_ROW + "\n0,1,0,0,0,0,0,0,0,0,0\n", "increase"),
    (HEADER + "\n" + GOOD_ROW + "\n0.01,2,0,0,0,0,0,0,0,0,0\n", "norm"),
])
def test_malformed_csv(tmp_path, text, match):
    with pytest.raises(InputError, match=match):
        Trajectory.load(_csv(tmp_path, text))


def test_malformed_npz_and_missing(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(InputError, match="NPZ"):
        Trajectory.load(bad)
    partial = tmp_path / "partial.npz"
    np.savez(partial, t=np.arange(3.0), q=np.tile([1.0, 0, 0, 0], (3, 1)))
    with pytest.raises(InputError, match="lacks"):
        Trajectory.load(partial)
    with pytest.raises(InputError, match="does not exist"):
        Trajectory.load(tmp_path / "missing.csv")
    other = tmp_path / "x.json"
    other.write_text("{}")
    with pytest.raises(InputError, match=".csv or .npz"):
        Trajectory.load(other)


def test_load_csv_with_binary_garbage(tmp_path):
    p = tmp_path / "bin.csv"
    p.write_bytes(b"\xff\xfe\x00garbage\n")
    with pytest.raises(InputError):
        Trajectory.load(p)


def _npz(tmp_path, name="bad.npz", **changes):
    """A valid NPZ trajectory (no joints) with ``changes`` applied (None removes an array)."""
    arrays = {"t": np.arange(3) / 100.0, "q": np.tile([1.0, 0, 0, 0], (3, 1)), "omega": np.zeros((3, 3)),
              "alpha": np.zeros((3, 3))}
    arrays.update(changes)
    p = tmp_path / name
    np.savez(p, **{k: v for k, v in arrays.items() if v is not None})
    return p


@pytest.mark.parametrize("changes, match", [
    ({"t": np.float64(0.5)}, r"array 't' has shape \(\), expected \(N,\)"),
    ({"t": np.zeros((3, 2))}, r"array 't' has shape \(3, 2\), expected \(N,\)"),
    ({"jrek": np.zeros((3, 3))}, "unknown NPZ array 'jrek'"),
    ({"omega": np.zeros((3, 3)) + 1j}, "array 'omega' holds complex values"),
    ({"t": np.array(["0", "0.01", "0.02"])}, "array 't' holds text values"),
    ({"q": np.ones((3, 4), bool)}, "array 'q' holds boolean values"),
    ({"q": np.ones((3, 3))}, r"array 'q' has shape \(3, 3\), expected \(3, 4\)"),
    ({"joint_velocity": np.zeros((3, 3))}, "array 'joint_velocity' without the joint angles 'joints'"),
    ({"joints": np.zeros((3, 2)), "joint_names": np.array([1, 2])}, "'joint_names' must hold the 2 joint names as text"),
    ({"joints": np.zeros((3, 2)), "joint_names": np.array(["a", "a"])}, "2 distinct non-empty names"),
])
def test_malformed_npz_is_one_line_naming_the_file(tmp_path, changes, match):
    """Every malformed NPZ is an InputError naming the file, never an IndexError, a numpy ValueError or a
    ComplexWarning; an unknown array is refused as an unknown CSV column is."""
    import warnings

    path = _npz(tmp_path, **changes)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InputError, match=match) as info:
            Trajectory.load(path)
    assert str(info.value).startswith(f"{path}: ") and "\n" not in str(info.value)


def test_npz_file_that_is_one_npy_array(tmp_path):
    path = tmp_path / "one.npz"
    with open(path, "wb") as fh:
        np.save(fh, np.zeros(3))
    with pytest.raises(InputError, match="one .npy array, not an NPZ archive"):
        Trajectory.load(path)


def test_trajectory_arrays_must_be_real_and_t_one_dimensional():
    import warnings

    base = {"t": [0.0, 0.01], "q": [[1.0, 0, 0, 0]] * 2, "omega": np.zeros((2, 3)), "alpha": np.zeros((2, 3))}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for changes, match in [({"t": 0.5}, r"Trajectory.t has shape \(\)"),
                               ({"t": np.zeros((2, 2))}, r"Trajectory.t has shape \(2, 2\)"),
                               ({"omega": np.zeros((2, 3)) + 1j}, "Trajectory.omega holds complex values"),
                               ({"t": ["0", "1"]}, "Trajectory.t holds text values")]:
            with pytest.raises(InputError, match=match):
                Trajectory(**{**base, **changes})


@pytest.mark.parametrize("times, match", [
    ("-1e308\n1e308", "a span that overflows float64"),
    ("-1.5e308\n0\n1.5e308", "a span that overflows float64"),
    ("0\n1e-310", r"samples 0 and 1 are 1e-310 s apart, a difference that underflows float64"),
])
def test_times_whose_differences_over_or_underflow_are_refused(tmp_path, times, match):
    import warnings

    rows = "".join(f"{t},1,0,0,0,0,0,0,0,0,0\n" for t in times.split("\n"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InputError, match=match):
            Trajectory.load(_csv(tmp_path, HEADER + "\n" + rows))
