"""The edges of the command line a user meets first: a closed pipe, output paths that cannot be written,
Ctrl-C, running from another folder, configs that cannot be decoded, and options that must not be ignored.

Each test drives ``trajgen.app.cli.main`` (or a real ``python -m trajgen.app.cli`` process where the
operating system is part of the behaviour: pipes) and checks the exit code, stderr and the files left.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from trajgen.app.cli import EXIT_BAD_INPUT, EXIT_CLOSED_PIPE, EXIT_INTERRUPTED, EXIT_TERMINATED, main

ROOT = Path(__file__).resolve().parents[1]
#: a folder no one can create files in, root included (the kernel refuses, not the permission bits)
UNWRITABLE = Path("/proc/trajgen-out")
needs_proc = pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc")

UNTIMED = """\
waypoints:
  - {quat: [1, 0, 0, 0]}
  - {euler: [40, 20, 0], seq: ZYX, degrees: true, dwell: 0.5}
  - {euler: [-30, 10, 20], seq: ZYX, degrees: true}
  - {quat: [1, 0, 0, 0]}
limits: {max_angular_velocity: 2.0, max_angular_acceleration: 8.0}
rate: 200
"""
NOT_UTF8 = b"joints:\n  - name: \xff\xfe yaw\n"  # Latin-1 bytes: not UTF-8


def files(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def one_error_line(capsys, command: str) -> str:
    out, err = capsys.readouterr()
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"trajgen {command}: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def waypoints(tmp_path) -> Path:
    path = tmp_path / "wp.yaml"
    path.write_text(UNTIMED)
    return path


@pytest.fixture(scope="module")
def trajectory(tmp_path_factory) -> Path:
    """A short trajectory with joint columns for the shipped wrist (to verify)."""
    import yaml

    import trajgen
    from trajgen.waypoints.waypoint_file import parse_waypoints

    path = tmp_path_factory.mktemp("traj") / "t.csv"
    parse_waypoints(yaml.safe_load(UNTIMED)).plan(wrist=trajgen.load_wrist()).save(path)
    return path


# ------------------------------------------------------------------------------------------------ pipes
def test_closed_pipe_ends_quietly():
    """``trajgen paper | head -3`` with the reader already gone: no traceback, the shell's 128 + SIGPIPE."""
    read, write = os.pipe()
    os.close(read)  # no reader at all: the first write meets EPIPE, whatever the timing
    try:
        proc = subprocess.run([sys.executable, "-m", "trajgen.app.cli", "paper"], stdout=write,
                              stderr=subprocess.PIPE, text=True, cwd=ROOT, timeout=120)
    finally:
        os.close(write)
    assert proc.stderr == ""
    assert proc.returncode == EXIT_CLOSED_PIPE


def test_pipe_closed_after_three_lines():
    """The shell case itself: read three lines, close, and the process still exits quietly."""
    proc = subprocess.Popen([sys.executable, "-m", "trajgen.app.cli", "paper"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT)
    head = [proc.stdout.readline() for _ in range(3)]
    proc.stdout.close()
    _, err = proc.communicate(timeout=120)
    assert head[0].startswith("Example 1")
    assert err == ""
    # all of the output may have fit in the pipe before it was closed: then the run simply succeeds
    assert proc.returncode in (0, EXIT_CLOSED_PIPE)


def test_version(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"trajgen {version('trajgen')}"


# ------------------------------------------------------------------------------------------------ output paths
@needs_proc
def test_verify_checks_every_output_before_simulating(tmp_path, capsys, trajectory):
    report = tmp_path / "v.json"
    rc = main(["verify", str(trajectory), "--json", str(report), "--figure", str(UNWRITABLE.parent / "p.png")])
    assert rc == EXIT_BAD_INPUT
    assert "/proc/p.png" in one_error_line(capsys, "verify")
    assert not report.exists()


@needs_proc
@pytest.mark.parametrize("argv, command", [
    (["verify", "{traj}", "--video", str(UNWRITABLE / "w.mp4")], "verify"),
    (["plan", "{wp}", "-o", str(UNWRITABLE / "t.csv")], "plan"),
    (["compare", "{wp}", "--json", "{tmp}/c.json", "--figure", str(UNWRITABLE.parent / "c.png")], "compare"),
    (["paper", "--figures", str(UNWRITABLE)], "paper"),
    (["demo", "--config", "{wp}", "--out", str(UNWRITABLE / "demo"), "--no-video"], "demo"),
])
def test_unwritable_output_fails_first(tmp_path, capsys, waypoints, trajectory, argv, command):
    """Exit 2 with one line naming the path, before any work: nothing printed on stdout, nothing written."""
    argv = [a.format(traj=trajectory, wp=waypoints, tmp=tmp_path) for a in argv]
    before = files(tmp_path)
    assert main(argv) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1 and "/proc/" in err, err
    assert err.startswith(f"trajgen {command}: error: "), err
    assert files(tmp_path) == before


def test_viewer_without_display_is_refused_before_work(tmp_path, capsys, trajectory, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    report = tmp_path / "v.json"
    assert main(["verify", str(trajectory), "--viewer", "--json", str(report)]) == EXIT_BAD_INPUT
    assert "--viewer needs a display" in one_error_line(capsys, "verify")
    assert not report.exists()


def test_video_without_opengl_is_refused_before_work(tmp_path, capsys, trajectory, monkeypatch):
    import importlib

    render = importlib.import_module("sim.render")
    monkeypatch.setattr(render, "gl_available", lambda: (False, "no OpenGL backend for MUJOCO_GL='egl'"))
    report = tmp_path / "v.json"
    assert main(["verify", str(trajectory), "--json", str(report), "--video", str(tmp_path / "w.mp4")]) == 2
    assert "no OpenGL backend" in one_error_line(capsys, "verify")
    assert files(tmp_path) == []


def test_check_writable_and_check_folder(tmp_path):
    from trajgen.errors import InputError
    from trajgen.io import check_folder, check_writable

    assert check_writable(tmp_path / "a.csv", "output", (".csv",)) == tmp_path / "a.csv"
    assert check_folder(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert files(tmp_path) == []  # the probes leave nothing behind
    (tmp_path / "f").write_text("x")
    for bad in (lambda: check_writable(tmp_path / "f" / "a.csv"), lambda: check_writable(tmp_path),
                lambda: check_folder(tmp_path / "f"), lambda: check_folder(tmp_path / "f" / "sub")):
        with pytest.raises(InputError):
            bad()
    if Path("/proc/self").is_dir():
        with pytest.raises(InputError, match="/proc"):
            check_writable(UNWRITABLE.parent / "x.json")
        with pytest.raises(InputError, match="/proc"):
            check_folder(UNWRITABLE / "sub")


# ------------------------------------------------------------------------------------------------ Ctrl-C
class _InterruptingStreamer:
    """Wraps drivers.streamer.Streamer so that Ctrl-C arrives at the 20th cycle of the stream."""

    def __init__(self, real):
        self.real = real

    def __call__(self, bus, cfg, *args, **kw):
        def hook(k, streamer):
            if k == 20:
                raise KeyboardInterrupt
        return self.real(bus, cfg, *args, hook=hook, **kw)


def test_ctrl_c_in_the_demo_stream_stops_the_demo(tmp_path, capsys, waypoints, monkeypatch):
    import drivers.streamer

    monkeypatch.setattr(drivers.streamer, "Streamer", _InterruptingStreamer(drivers.streamer.Streamer))
    out = tmp_path / "demo"
    before = files(tmp_path)
    rc = main(["demo", "--config", str(waypoints), "--out", str(out), "--no-video"])
    assert rc == EXIT_INTERRUPTED
    _, err = capsys.readouterr()
    assert err.strip().splitlines()[-1] == "trajgen demo: interrupted"
    # stopped at the stream: no partial output folder (it did not exist before), nothing beside it
    assert files(tmp_path) == before and not out.exists()


@pytest.mark.parametrize("existing", [False, True])
def test_an_interrupted_or_failing_demo_leaves_no_partial_output(tmp_path, capsys, waypoints, monkeypatch, existing):
    """Ctrl-C (or an error) after the first files are written: --out (and the parents the run would have created)
    is not left half-written; an --out that existed keeps exactly what it held."""
    import importlib

    out = tmp_path / "a" / "b" / "demo"
    if existing:
        out.mkdir(parents=True)
        (out / "plan.json").write_text("old")
        (out / "notes.txt").write_text("mine")
    before = {p: p.read_bytes() if p.is_file() else None for p in tmp_path.rglob("*")}
    seen = []

    def interrupt(*args, **kwargs):            # the first MuJoCo run: plan files written, the rest not
        seen.extend(p.name for p in tmp_path.rglob("*.csv"))
        raise KeyboardInterrupt

    monkeypatch.setattr(importlib.import_module("sim.verify"), "verify", interrupt)
    assert main(["demo", "--config", str(waypoints), "--out", str(out), "--no-video"]) == EXIT_INTERRUPTED
    assert "trajectory.csv" in seen
    assert {p: p.read_bytes() if p.is_file() else None for p in tmp_path.rglob("*")} == before
    capsys.readouterr()

    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(importlib.import_module("sim.verify"), "verify", fail)
    with pytest.raises(OSError):
        main(["demo", "--config", str(waypoints), "--out", str(out), "--no-video"])
    assert {p: p.read_bytes() if p.is_file() else None for p in tmp_path.rglob("*")} == before


def test_building_folder_renames_into_place_or_moves_file_by_file(tmp_path):
    from trajgen.errors import InputError
    from trajgen.io.files import building_folder

    new = tmp_path / "x" / "new"
    with building_folder(new) as staging:
        assert staging.parent == new.parent and staging.name.startswith(".new.") and not new.exists()
        (staging / "a.txt").write_text("a")
    assert files(tmp_path) == ["x", "x/new", "x/new/a.txt"]
    (new / "keep.txt").write_text("keep")
    with building_folder(new) as staging:
        (staging / "a.txt").write_text("a2")
    assert (new / "a.txt").read_text() == "a2" and (new / "keep.txt").read_text() == "keep"
    assert files(tmp_path) == ["x", "x/new", "x/new/a.txt", "x/new/keep.txt"]
    (new / "sub").mkdir()
    with pytest.raises(InputError, match="sub is a folder"), building_folder(new) as staging:
        (staging / "sub").write_text("file where a folder is")
    assert files(tmp_path) == ["x", "x/new", "x/new/a.txt", "x/new/keep.txt", "x/new/sub"]


@pytest.mark.parametrize("command", ["plan", "verify", "compare"])
def test_ctrl_c_exits_130(tmp_path, capsys, waypoints, trajectory, monkeypatch, command):
    import importlib

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    module = importlib.import_module  # sim's package namespace re-exports verify(): go to the modules
    target = {"plan": (module("trajgen.planning.planner"), "plan_spline"), "verify": (module("sim.verify"), "verify"),
              "compare": (module("sim.compare"), "compare")}
    monkeypatch.setattr(*target[command], interrupt)
    argv = {"plan": ["plan", str(waypoints), "-o", str(tmp_path / "t.csv")],
            "verify": ["verify", str(trajectory)], "compare": ["compare", str(waypoints)]}[command]
    assert main(argv) == EXIT_INTERRUPTED
    assert capsys.readouterr().err.strip() == f"trajgen {command}: interrupted"


#: a timed motion of 2.5 s: at 10⁷ Hz its 2.5·10⁷ samples take long enough to write to be stopped midway
LONG_PLAN = """\
waypoints:
  - {quat: [1, 0, 0, 0], time: 0}
  - {quat: [0.7071067811865476, 0, 0.7071067811865476, 0], time: 1}
  - {quat: [0, 0, 1, 0], time: 2.5}
"""


@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="needs POSIX signals")
@pytest.mark.parametrize("signame, name", [("SIGTERM", "big.csv"), ("SIGHUP", "big.npz")])
def test_sigterm_or_sighup_during_a_long_plan_leaves_nothing(tmp_path, signame, name):
    """``kill`` (SIGTERM) or a closed terminal (SIGHUP) while ``plan`` writes: the same path as Ctrl-C, so the
    temporary file (``.big.csv.XXXX.tmp``) or the NPZ's spool folder is removed; one line on stderr, and the
    shell's 128 + the signal's number. Before, the signal's default action killed the process at once and left
    the temporary file behind."""
    sig = getattr(signal, signame)
    (tmp_path / "wp.yaml").write_text(LONG_PLAN)
    out = tmp_path / "out"
    out.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "trajgen.app.cli", "plan", str(tmp_path / "wp.yaml"), "--no-wrist",
                             "--rate", "1e7", "-o", str(out / name)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not any(p.name.startswith(f".{name}.") for p in out.iterdir()):
            assert proc.poll() is None, f"plan ended before it was stopped: {proc.communicate()}"
            assert time.monotonic() < deadline, "no temporary output appeared within 120 s"
            time.sleep(0.02)
        time.sleep(0.2)  # well into the writing
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 128 + sig, (proc.returncode, err)
    assert err.strip().splitlines()[-1] == f"trajgen plan: interrupted by {signame}" and "Traceback" not in err
    assert files(out) == []


def test_a_stop_signal_takes_the_ctrl_c_path_and_the_handlers_are_restored(tmp_path, capsys, waypoints, monkeypatch):
    """In process: SIGTERM raised during the plan exits 143 through the Ctrl-C path (no output left), and the
    handler in place before ``main`` is back afterwards. The test's own handler stands in for the default action,
    which would end pytest itself if ``main`` installed none."""
    import importlib

    class Killed(Exception):
        pass

    def killed(signum, frame):
        raise Killed(signum)

    def terminate(*args, **kwargs):
        signal.raise_signal(signal.SIGTERM)
        raise AssertionError("SIGTERM did not stop the plan")

    previous = signal.signal(signal.SIGTERM, killed)
    try:
        monkeypatch.setattr(importlib.import_module("trajgen.planning.planner"), "plan_spline", terminate)
        assert main(["plan", str(waypoints), "-o", str(tmp_path / "t.csv")]) == EXIT_TERMINATED
        assert capsys.readouterr().err.strip() == "trajgen plan: interrupted by SIGTERM"
        assert signal.getsignal(signal.SIGTERM) is killed
        assert not (tmp_path / "t.csv").exists()
    finally:
        signal.signal(signal.SIGTERM, previous)


# ------------------------------------------------------------------------------------------------ any folder
def test_demo_runs_from_another_folder(tmp_path, capsys, monkeypatch):
    """No --config: the shipped demo.yaml is found through the package; out/demo is built in the current folder
    (in a temporary folder beside it until the end). Stopped after planning, by a Ctrl-C in the first MuJoCo
    run, to keep the test short: the plan files are read then, and the interrupted run leaves nothing."""
    import importlib

    written = {}

    def interrupt(*args, **kwargs):
        (plan_file,) = (tmp_path / "out").glob(".demo.*/plan.json")
        written["plan"] = json.loads(plan_file.read_text())
        written["trajectory"] = (plan_file.parent / "trajectory.csv").is_file()
        raise KeyboardInterrupt

    monkeypatch.setattr(importlib.import_module("sim.verify"), "verify", interrupt)
    monkeypatch.chdir(tmp_path)
    assert main(["demo", "--no-video"]) == EXIT_INTERRUPTED
    from trajgen.io import config_path

    assert Path(written["plan"]["config"]) == config_path("demo.yaml") and written["plan"]["waypoints"] >= 12
    assert written["trajectory"]
    assert files(tmp_path) == []


def test_installed_command_runs_outside_the_checkout(tmp_path):
    """The console script from another folder: shipped configs through the package (``trajgen plan`` with
    its default wrist reads configs/wrist.yaml), output relative to that folder."""
    (tmp_path / "wp.yaml").write_text(UNTIMED)
    exe = Path(sys.executable).with_name("trajgen")
    cmd = [str(exe)] if exe.is_file() else [sys.executable, "-m", "trajgen.app.cli"]
    proc = subprocess.run([*cmd, "plan", "wp.yaml", "-o", "t.csv"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "wrist.yaml" in proc.stderr and (tmp_path / "t.csv").read_text().startswith("t,q.w")


# ------------------------------------------------------------------------------------------------ configs
@pytest.mark.parametrize("argv, command", [
    (["plan", "{bad}", "-o", "{tmp}/t.csv"], "plan"),
    (["plan", "{wp}", "--wrist", "{bad}", "-o", "{tmp}/t.csv"], "plan"),
    (["verify", "{traj}", "--wrist", "{bad}"], "verify"),
    (["compare", "{wp}", "--wrist", "{bad}"], "compare"),
    (["stream", "{traj}", "--emulate", "--servos", "{bad}"], "stream"),
    (["stream", "{traj}", "--emulate", "--wrist", "{bad}"], "stream"),
    (["demo", "--config", "{bad}", "--out", "{tmp}/d", "--no-video"], "demo"),
])
def test_config_not_utf8_is_one_line(tmp_path, capsys, waypoints, trajectory, argv, command):
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(NOT_UTF8)
    argv = [a.format(bad=bad, wp=waypoints, traj=trajectory, tmp=tmp_path) for a in argv]
    before = files(tmp_path)
    assert main(argv) == EXIT_BAD_INPUT
    assert "latin1.yaml" in one_error_line(capsys, command)
    assert files(tmp_path) == before


@pytest.mark.parametrize("argv, command", [
    (["plan", "{bad}", "-o", "{tmp}/t.csv"], "plan"),
    (["plan", "{wp}", "--wrist", "{bad}", "-o", "{tmp}/t.csv"], "plan"),
    (["verify", "{traj}", "--wrist", "{bad}"], "verify"),
    (["compare", "{bad}"], "compare"),
    (["stream", "{traj}", "--emulate", "--servos", "{bad}"], "stream"),
    (["stream", "{traj}", "--emulate", "--wrist", "{bad}"], "stream"),
    (["demo", "--config", "{bad}", "--out", "{tmp}/d", "--no-video"], "demo"),
])
def test_config_with_a_key_given_twice_is_one_line(tmp_path, capsys, waypoints, trajectory, argv, command):
    """Every YAML the commands read refuses a repeated key (YAML itself keeps the last value silently), naming
    the file, the key and its line."""
    from trajgen.io import config_path

    shipped = {"--servos": "servos.yaml", "--wrist": "wrist.yaml"}
    option = next((a for a in argv if a in shipped), None)
    text = config_path(shipped[option]).read_text() if option else UNTIMED.replace("rate: 200\n", "")
    bad = tmp_path / "twice.yaml"
    bad.write_text(text + "rate: 100\nrate: 5\n")
    lines = len(bad.read_text().splitlines())
    argv = [a.format(bad=bad, wp=waypoints, traj=trajectory, tmp=tmp_path) for a in argv]
    before = files(tmp_path)
    assert main(argv) == EXIT_BAD_INPUT
    line = one_error_line(capsys, command)
    assert "twice.yaml" in line and f"duplicate key 'rate' at line {lines}, column 1" in line, line
    assert files(tmp_path) == before


@pytest.mark.parametrize("option", ["--wrist", "--servos"])
def test_config_bad_yaml_is_one_line(tmp_path, capsys, trajectory, option):
    bad = tmp_path / "bad.yaml"
    bad.write_text("joints: [\n  - {name: yaw\n")
    assert main(["stream", str(trajectory), "--emulate", option, str(bad)]) == EXIT_BAD_INPUT
    assert "bad.yaml" in one_error_line(capsys, "stream")


# ------------------------------------------------------------------------------------------------ compare
def test_compare_honours_dwell(tmp_path, capsys, waypoints):
    """The held waypoint is held by every method that can stand still; all share the plan's times."""
    import yaml

    from sim.compare import compare
    from trajgen.waypoints.waypoint_file import parse_waypoints

    wp = parse_waypoints(yaml.safe_load(UNTIMED))
    res = compare(wp.quats, rate=200, dwell=wp.dwell, max_angular_velocity=2.0, max_angular_acceleration=8.0)
    knots = res.waypoint_times
    assert len(knots) == len(wp.quats) + 1  # the held waypoint: arrival and end of the hold
    assert knots[2] - knots[1] == pytest.approx(0.5, abs=1e-9)
    for name in ("hermite5", "slerp", "paper"):  # the recursion exists on these four waypoints
        tr = res.trajectories[name]
        assert tr.duration == pytest.approx(knots[-1], abs=1 / 200)
        inside = (tr.t > knots[1] + 1e-9) & (tr.t < knots[2] - 1e-9)
        assert inside.sum() >= 0.5 * 200 - 2
        assert np.abs(tr.omega[inside]).max() <= 1e-9, name
    # RotationSpline passes both knots of the hold but, one C² cubic through all knots, moves in between
    rs = res.trajectories["rotation_spline"]
    assert np.linalg.norm(rs.omega[(rs.t > knots[1] + 1e-9) & (rs.t < knots[2] - 1e-9)], axis=1).max() > 0.05
    # and through the command line, reading `dwell:` from the file (refused with exit 2 before)
    out = tmp_path / "c.json"
    assert main(["compare", str(waypoints), "--json", str(out)]) == 0
    table = json.loads(out.read_text())
    assert len(table["waypoint_times"]) == 5
    assert table["methods"][0]["duration"] == pytest.approx(knots[-1], abs=1 / 200)


def test_compare_plans_the_file_as_plan_does_every_limit_included(tmp_path):
    """One translation of a waypoint file into planner keywords for every command: with a jerk limit in the
    file, compare's hermite5 row has exactly the duration `trajgen plan` gives."""
    from trajgen import Trajectory

    with_jerk, without = tmp_path / "jerk.yaml", tmp_path / "free.yaml"
    with_jerk.write_text(UNTIMED.replace("limits: {", "limits: {max_angular_jerk: 4.0, "))
    without.write_text(UNTIMED)
    durations = {}
    for path in (with_jerk, without):
        out, table = tmp_path / f"{path.stem}.csv", tmp_path / f"{path.stem}.json"
        assert main(["plan", str(path), "-o", str(out)]) == 0
        assert main(["compare", str(path), "--json", str(table)]) == 0
        row = json.loads(table.read_text())["methods"][0]
        durations[path.stem] = Trajectory.load(out).duration
        assert row["method"] == "hermite5" and row["duration"] == durations[path.stem]
    # the jerk limit is in force in both commands: it lengthens the plan
    assert durations["jerk"] > 1.1 * durations["free"]


def test_a_renamed_option_names_its_new_spelling(capsys, trajectory):
    with pytest.raises(SystemExit) as exc:
        main(["verify", str(trajectory), "--plot", "p.png"])
    assert exc.value.code == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "trajgen verify: error: --plot renamed: use --figure"


# ------------------------------------------------------------------------------------------------ trajectory files
@pytest.mark.parametrize("command", [["verify"], ["stream", "--emulate", "--dry-run"]])
@pytest.mark.parametrize("t, says", [(np.float64(0.0), "array 't' has shape (), expected (N,)"),
                                     (np.zeros((3, 2)), "array 't' has shape (3, 2), expected (N,)")])
def test_npz_with_a_malformed_t_is_one_line_naming_the_file(tmp_path, capsys, command, t, says):
    path = tmp_path / "bad.npz"
    np.savez(path, t=t, q=np.tile([1.0, 0, 0, 0], (3, 1)), omega=np.zeros((3, 3)), alpha=np.zeros((3, 3)))
    assert main([command[0], str(path), *command[1:]]) == EXIT_BAD_INPUT
    assert one_error_line(capsys, command[0]).endswith(f"{path}: {says}: one time per sample")
