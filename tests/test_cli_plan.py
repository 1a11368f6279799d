"""``trajgen plan WAYPOINTS.yaml --rate HZ -o OUT``: success writes the file; every user error exits 2 with one
line on stderr, no traceback and no file."""

import os

import numpy as np
import pytest

from trajgen.app import cli
from trajgen.geometry import quaternion as quat
from trajgen.samples.trajectory import Trajectory

HEADER = "t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z"
JOINT_HEADER = HEADER + ",jerk.x,jerk.y,jerk.z," + ",".join(f"{f}.{j}" for f in ("joints", "joint_velocity", "joint_acceleration", "joint_jerk") for j in ("yaw", "pitch", "roll"))

TIMED = """\
waypoints:
  - {quat: [1, 0, 0, 0], time: 0.0}
  - {rotvec: [0.4, 0, 0], time: 0.5}
  - {euler: [20, 10, 0], seq: ZYX, degrees: true, time: 1.2}
  - {quat: [0.9238795325112867, 0, 0, 0.3826834323650898], time: 2.0}
"""

UNTIMED = """\
waypoints:
  - {quat: [1, 0, 0, 0]}
  - {rotvec: [0.4, 0, 0], dwell: 0.3}
  - {rotvec: [0.4, 0.6, 0]}
limits: {max_angular_velocity: 2.0, max_angular_acceleration: 5.0}
"""


def run(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_plan_timed_writes_the_trajectory(tmp_path, capsys, suffix):
    wp = tmp_path / "wp.yaml"
    wp.write_text(TIMED)
    out = tmp_path / f"traj{suffix}"
    code, _stdout, err = run(["plan", str(wp), "--rate", "100", "-o", str(out)], capsys)
    assert code == 0
    assert out.is_file()
    assert len(err.strip().splitlines()) == 1 and "planned 4 waypoints" in err
    if suffix == ".csv":  # the shipped wrist by default: joint columns; plans carry the angular jerk
        assert out.read_text().splitlines()[0] == JOINT_HEADER
    traj = Trajectory.load(out)
    np.testing.assert_array_equal(traj.t, np.arange(201) / 100)
    assert np.abs(traj.omega[[0, -1]]).max() <= 1e-12
    # the samples pass the waypoints at their times
    assert quat.rotation_angle(traj.q[0], [1, 0, 0, 0]) <= 1e-12
    assert quat.rotation_angle(traj.q[200], [0.9238795325112867, 0, 0, 0.3826834323650898]) <= 1e-12
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["wp.yaml", out.name])


def test_plan_untimed_with_dwell(tmp_path, capsys):
    wp = tmp_path / "wp.yaml"
    wp.write_text(UNTIMED)
    out = tmp_path / "traj.csv"
    code, _, err = run(["plan", str(wp), "--rate", "50", "-o", str(out)], capsys)
    assert code == 0, err
    assert "trapezoid bound" in err
    traj = Trajectory.load(out)
    w = np.linalg.norm(traj.omega, axis=1)
    assert w.max() <= 2.0 * (1 + 1e-9)
    assert np.sum(w <= 1e-12) >= 0.3 * 50 - 1 + 2  # the hold, plus rest at both ends


def test_rate_from_file_is_not_required_when_given(tmp_path, capsys):
    wp = tmp_path / "wp.yaml"
    wp.write_text(TIMED + "rate: 20\n")
    out = tmp_path / "t.csv"
    assert run(["plan", str(wp), "--rate", "10", "-o", str(out)], capsys)[0] == 0
    assert len(Trajectory.load(out)) == 21  # --rate wins
    assert run(["plan", str(wp), "-o", str(out)], capsys)[0] == 0
    np.testing.assert_array_equal(Trajectory.load(out).t, np.arange(41) / 20)  # else the file's rate


def test_no_rate_anywhere_is_one_line(tmp_path, capsys):
    wp = tmp_path / "wp.yaml"
    wp.write_text(TIMED)
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run(["plan", str(wp), "-o", str(tmp_path / "t.csv")], capsys)
    assert_user_error(code, err, tmp_path, before)
    assert "--rate" in err


def test_default_wrist_is_the_shipped_one(tmp_path, capsys):
    """plan, verify and stream agree: no --wrist means configs/wrist.yaml; --no-wrist plans the tool only."""
    from trajgen.io import config_path

    wp = tmp_path / "wp.yaml"
    wp.write_text(UNTIMED)
    default, shipped, tool = tmp_path / "default.csv", tmp_path / "shipped.csv", tmp_path / "tool.csv"
    assert run(["plan", str(wp), "--rate", "50", "-o", str(default)], capsys)[0] == 0
    assert run(["plan", str(wp), "--rate", "50", "--wrist", str(config_path("wrist.yaml")), "-o", str(shipped)],
               capsys)[0] == 0
    code, _, err = run(["plan", str(wp), "--rate", "50", "--no-wrist", "-o", str(tool)], capsys)
    assert code == 0 and "tool only" in err
    assert default.read_bytes() == shipped.read_bytes()
    assert default.read_text().splitlines()[0] == JOINT_HEADER
    assert tool.read_text().splitlines()[0] == HEADER + ",jerk.x,jerk.y,jerk.z"
    # the wrist's joint limits shape the timing (the tool-only plan need not respect them)
    assert len(Trajectory.load(default)) >= len(Trajectory.load(tool))


def test_wrist_and_no_wrist_exclude_each_other(tmp_path, capsys):
    wp = tmp_path / "wp.yaml"
    wp.write_text(TIMED)
    with pytest.raises(SystemExit) as exc:
        cli.main(["plan", str(wp), "--rate", "10", "--wrist", "w.yaml", "--no-wrist", "-o", str(tmp_path / "t.csv")])
    assert exc.value.code == 2 and "not allowed with" in capsys.readouterr().err
    assert not (tmp_path / "t.csv").exists()


Q = "{quat: [1, 0, 0, 0], time: 0}"
Q2 = "{quat: [0, 1, 0, 0], time: 1}"
LIM = "limits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n"

BAD = {
    "non_finite_quat": f"waypoints:\n  - {Q}\n  - {{quat: [0, .nan, 0, 1], time: 1}}\n",
    "inf_quat": f"waypoints:\n  - {Q}\n  - {{quat: [0, .inf, 0, 1], time: 1}}\n",
    "zero_quat": f"waypoints:\n  - {Q}\n  - {{quat: [0, 0, 0, 0], time: 1}}\n",
    "short_quat": f"waypoints:\n  - {Q}\n  - {{quat: [0, 1, 0], time: 1}}\n",
    "long_quat": f"waypoints:\n  - {Q}\n  - {{quat: [0, 1, 0, 0, 0], time: 1}}\n",
    "non_unit_quat": f"waypoints:\n  - {Q}\n  - {{quat: [0, 2, 0, 0], time: 1}}\n",
    "duplicate_untimed": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [1, 0, 0, 0]}\n"
                         "  - {quat: [0, 1, 0, 0]}\n" + LIM,
    "unsorted_times": f"waypoints:\n  - {{quat: [1, 0, 0, 0], time: 2}}\n  - {Q2}\n",
    "equal_times": f"waypoints:\n  - {{quat: [1, 0, 0, 0], time: 1}}\n  - {Q2}\n",
    "single_waypoint": f"waypoints:\n  - {Q}\n",
    "no_waypoints": "waypoints: []\n",
    "malformed_yaml": "waypoints:\n  - {quat: [1, 0, 0, 0]\n  - : : [\n",
    "not_a_mapping": "just a string\n",
    "empty_file": "",
    "unknown_top_key": f"waypoints:\n  - {Q}\n  - {Q2}\nspeed: 3\n",
    "unknown_waypoint_key": f"waypoints:\n  - {Q}\n  - {{quat: [0, 1, 0, 0], time: 1, tim: 2}}\n",
    "unknown_limits_key": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\n"
                          "limits: {max_angular_velocity: 1, max_angular_acceleration: 1, angular_speed: 1}\n",
    "zero_limit": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\n"
                  "limits: {max_angular_velocity: 0, max_angular_acceleration: 1}\n",
    "negative_limit": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\n"
                      "limits: {max_angular_velocity: 1, max_angular_acceleration: -1}\n",
    "missing_limits": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\n",
    "mixed_times": f"waypoints:\n  - {Q}\n  - {{quat: [0, 1, 0, 0]}}\n",
    "bad_matrix": f"waypoints:\n  - {Q}\n  - {{matrix: [[1, 0, 0], [0, 1, 0], [0, 0, -1]], time: 1}}\n",
    "dwell_with_times": f"waypoints:\n  - {Q}\n  - {{quat: [0, 1, 0, 0], time: 1, dwell: 1}}\n",
}


def assert_user_error(code, err, folder, before):
    assert code == 2
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("trajgen plan: error: ")
    assert "Traceback" not in err
    assert sorted(p.name for p in folder.iterdir()) == before, "a file was written"


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_waypoint_files(tmp_path, capsys, name):
    wp = tmp_path / "wp.yaml"
    wp.write_text(BAD[name])
    out = tmp_path / "out.csv"
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run(["plan", str(wp), "--rate", "100", "-o", str(out)], capsys)
    assert_user_error(code, err, tmp_path, before)


@pytest.mark.parametrize("rate", ["0", "-10", "nan", "inf"])
def test_bad_rate(tmp_path, capsys, rate):
    wp = tmp_path / "wp.yaml"
    wp.write_text(TIMED)
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run(["plan", str(wp), "--rate", rate, "-o", str(tmp_path / "o.csv")], capsys)
    assert_user_error(code, err, tmp_path, before)
    assert "rate" in err


def test_missing_input_file(tmp_path, capsys):
    code, _, err = run(["plan", str(tmp_path / "nope.yaml"), "--rate", "100", "-o", str(tmp_path / "o.csv")],
                       capsys)
    assert_user_error(code, err, tmp_path, [])
    assert "does not exist" in err


def test_unwritable_output_folder(tmp_path, capsys):
    wp = tmp_path / "wp.yaml"
    wp.write_text(TIMED)
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    before = sorted(p.name for p in tmp_path.iterdir())
    for out in (tmp_path / "missing" / "o.csv", blocker / "o.csv"):
        code, _, err = run(["plan", str(wp), "--rate", "100", "-o", str(out)], capsys)
        assert_user_error(code, err, tmp_path, before)


def test_output_replace_fails_leaves_nothing(tmp_path, capsys, monkeypatch):
    """An OS error at the final rename (disk full, permissions) is a one-line error and leaves no file."""
    import os

    wp = tmp_path / "wp.yaml"
    wp.write_text(TIMED)

    def fail(a, b):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(os, "replace", fail)
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run(["plan", str(wp), "--rate", "100", "-o", str(tmp_path / "o.npz")], capsys)
    assert_user_error(code, err, tmp_path, before)
    assert "Permission denied" in err


def test_bad_output_suffix(tmp_path, capsys):
    wp = tmp_path / "wp.yaml"
    wp.write_text(TIMED)
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run(["plan", str(wp), "--rate", "100", "-o", str(tmp_path / "o.txt")], capsys)
    assert_user_error(code, err, tmp_path, before)


@pytest.mark.parametrize("method", ["x", ""])
def test_unknown_method(tmp_path, capsys, method):
    """An unknown method, the empty name included (not the default), is refused naming the methods."""
    wp = tmp_path / "wp.yaml"
    wp.write_text(TIMED)
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run(["plan", str(wp), "--rate", "100", "-o", str(tmp_path / "o.csv"), "--method", method], capsys)
    assert_user_error(code, err, tmp_path, before)
    assert f"unknown method {method!r}: use one of hermite5, paper" in err


@pytest.mark.parametrize("how", ["same-name", "relative", "symlink", "hard-link"])
def test_output_that_is_the_input_is_refused_and_the_input_kept(tmp_path, capsys, monkeypatch, how):
    """`plan wp.csv -o wp.csv` (a waypoint file named .csv) overwrote its input with its own samples; so would a
    link to it. Refused before anything is read or written, and the waypoint file is left as it was."""
    monkeypatch.chdir(tmp_path)
    wp = tmp_path / "wp.csv"
    wp.write_text(TIMED)
    out = {"same-name": str(wp), "relative": "./sub/../wp.csv", "symlink": str(tmp_path / "link.csv"),
           "hard-link": str(tmp_path / "hard.csv")}[how]
    (tmp_path / "sub").mkdir()
    if how == "symlink":
        (tmp_path / "link.csv").symlink_to(wp)
    elif how == "hard-link":
        os.link(wp, tmp_path / "hard.csv")
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run(["plan", str(wp), "--rate", "100", "-o", out], capsys)
    assert_user_error(code, err, tmp_path, before)
    assert "is the waypoint file given: choose another file name" in err
    assert wp.read_text() == TIMED


def test_wrist_config_as_output_is_refused(tmp_path, capsys):
    wp = tmp_path / "wp.yaml"
    wp.write_text(TIMED)
    from trajgen.io import config_path

    wrist = tmp_path / "wrist.csv"
    wrist.write_text(config_path("wrist.yaml").read_text())
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run(["plan", str(wp), "--rate", "100", "--wrist", str(wrist), "-o", str(wrist)], capsys)
    assert_user_error(code, err, tmp_path, before)
    assert "is the wrist config (--wrist): choose another file name" in err
