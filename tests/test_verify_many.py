"""Many runs at once: ``sim.verify_many`` gives ``sim.verify``'s reports, bit for bit, on the shipped wrist and
on users' models; chunks, windows and the fallback of a diverging run; ``trajgen verify`` on several files.

Equality is exact (``np.array_equal``, ``==``) on every field of the report but ``real_time_factor`` (a wall
clock measurement): MuJoCo's batch is bit-identical to a loop over one ``MjData`` per simulation, and the
controls, the initial state and the report are computed by the same functions.
"""

from __future__ import annotations

import os

if "DISPLAY" not in os.environ:  # headless GL must be chosen before mujoco is imported
    os.environ.setdefault("MUJOCO_GL", "egl")

import csv
import dataclasses
import importlib
import json
import sys

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from planned import planned_trajectories, too_fast
from test_sim import OWN_JOINTS, OWN_MODEL, bare, smooth_joints
from wrist_models import XYX_ARM, XYX_JOINTS

import sim
import trajgen
from trajgen.app.cli import main
from trajgen.errors import InputError, MissingExtraError
from trajgen.robot.kinematics import forward_kinematics, trajectory_from_joints

WRIST = trajgen.load_wrist()
many = importlib.import_module("sim.verify_many")     # the package's name is the function


def same_report(a: sim.VerifyReport, b: sim.VerifyReport) -> None:
    """Every field equal, exactly; arrays with their shapes and types."""
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "real_time_factor":
            assert x > 0 and y > 0
        elif isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y), f.name
        else:
            assert type(x) is type(y) and x == y, f.name


@pytest.fixture(scope="module")
def sixteen():
    trajectories = planned_trajectories(15) + [too_fast()]
    return trajectories, [sim.verify(t, WRIST) for t in trajectories]


def test_sixteen_planned_trajectories_equal_verify_one_by_one(sixteen):
    trajectories, one_by_one = sixteen
    assert len({len(t) for t in trajectories}) > 8                   # lengths differ
    assert not one_by_one[-1].passed and one_by_one[-1].saturated_time > 0
    for threads in (2, 1):
        reports = sim.verify_many(trajectories, WRIST, threads=threads)
        assert len(reports) == 16
        for a, b in zip(one_by_one, reports, strict=True):
            same_report(a, b)


def test_small_chunks_and_windows_change_nothing(sixteen, monkeypatch):
    """Chunks of 3 and windows of 16 physics steps: many batch calls, runs leaving mid-chunk."""
    trajectories, one_by_one = sixteen
    monkeypatch.setattr(many, "CHUNK", 3)
    monkeypatch.setattr(many, "WINDOW_BYTES", 1)
    done = []
    reports = sim.verify_many(trajectories[:7], WRIST, threads=2, progress=done.append)
    for a, b in zip(one_by_one[:7], reports, strict=True):
        same_report(a, b)
    assert done[-1] == 7 and done == sorted(done)


def thinned(traj: trajgen.Trajectory, keep: np.ndarray) -> trajgen.Trajectory:
    """The samples ``keep`` of ``traj`` (every per-sample array): control periods of irregular lengths."""
    n = len(traj)
    fields = {f.name: getattr(traj, f.name)[keep] for f in dataclasses.fields(traj)
              if isinstance(getattr(traj, f.name), np.ndarray) and getattr(traj, f.name).shape[:1] == (n,)}
    return dataclasses.replace(traj, **fields, info={})


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_chunks_windows_and_irregular_periods_equal_verify(sixteen, data):
    """Random chunk sizes, windows (16 physics steps and up), thread counts, and trajectories with random
    samples dropped (periods of 1 to many physics steps): every report is verify's."""
    trajectories, _ = sixteen
    picks = data.draw(st.lists(st.integers(0, 15), min_size=1, max_size=4), label="trajectories")
    rng = np.random.default_rng(data.draw(st.integers(0, 2 ** 32 - 1), label="seed"))
    runs = []
    for k in picks:
        t = trajectories[k]
        keep = np.flatnonzero((rng.random(len(t)) < rng.uniform(0.2, 1.0)) | (np.arange(len(t)) % (len(t) - 1) == 0))
        runs.append(thinned(t, keep))
    chunk, window, threads = data.draw(st.integers(1, 4)), data.draw(st.integers(1, 200_000)), data.draw(st.integers(1, 2))
    saved = many.CHUNK, many.WINDOW_BYTES
    many.CHUNK, many.WINDOW_BYTES = chunk, window
    try:
        reports = sim.verify_many(runs, WRIST, threads=threads)
    finally:
        many.CHUNK, many.WINDOW_BYTES = saved
    for run, r in zip(runs, reports, strict=True):
        same_report(sim.verify(run, WRIST), r)


#: the user's model with a box pressed into a floor beside the wrist: contacts, so MuJoCo's constraint solver
#: runs, warm-started from the state each step carries
WITH_CONTACTS = OWN_MODEL.replace("<worldbody>", """<worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="box" pos="0.3 0.3 0.049"><freejoint/><geom type="box" size="0.05 0.05 0.05" mass="0.5"/></body>""")


def test_users_models_with_contacts_and_with_a_keyframe():
    for xml in (OWN_MODEL, WITH_CONTACTS):
        m = mujoco.MjModel.from_xml_string(xml)
        w = sim.wrist_from_mujoco(m, OWN_JOINTS, "ee")
        trajectories = [bare(trajectory_from_joints(w, *smooth_joints(T=T, rate=rate, amp_deg=(50.0, 35.0, 60.0))))
                        for T, rate in ((1.0, 500.0), (1.7, 250.0), (0.6, 1000.0))]
        opts = dict(model=m, joint_names=OWN_JOINTS, site="ee")
        for a, b in zip([sim.verify(t, **opts) for t in trajectories],
                        sim.verify_many(trajectories, threads=2, **opts), strict=True):
            same_report(a, b)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.nefc > 0                                       # the solver had work
    arm = mujoco.MjModel.from_xml_string(XYX_ARM)         # extra actuators held at the keyframe's controls
    home = sim.wrist_from_mujoco(arm, XYX_JOINTS, "pinch", "home")
    joints = np.array([[0.0, -0.5, 0.0], [0.4, -0.9, 0.3], [-0.3, -0.4, -0.5], [0.6, -1.1, -0.2]])   # bent wrist
    plans = [trajgen.plan(forward_kinematics(home, joints[:n]), np.arange(n) * 0.5, rate=500, wrist=home)
             for n in (2, 3, 4)]
    opts = dict(model=arm, joint_names=XYX_JOINTS, site="pinch", keyframe="home")
    reports = sim.verify_many(plans, home, threads=2, **opts)
    assert reports[0].held and reports[0].keyframe == "home"
    for a, b in zip([sim.verify(p, home, **opts) for p in plans], reports, strict=True):
        same_report(a, b)


def test_a_diverging_run_is_stepped_again_as_verify_steps_it(monkeypatch):
    """MuJoCo's batch stops a run whose warnings rise; mj_step resets it and goes on. Such a run is stepped
    again one by one, so its report is still verify's (here: a stiff servo integrated by Euler diverges)."""
    xml = OWN_MODEL.replace('integrator="implicitfast"', 'integrator="Euler"').replace(
        '<pid joint="flange" input="pos vel" kp="60" kv="0.9" forcerange="-4.1 4.1"/>',
        '<pid joint="flange" input="pos vel" kp="1e7" kv="0"/>')
    m = mujoco.MjModel.from_xml_string(xml)
    w = sim.wrist_from_mujoco(m, OWN_JOINTS, "ee")
    traj = bare(trajectory_from_joints(w, *smooth_joints(T=0.5, amp_deg=(50.0, 35.0, 60.0))))
    opts = dict(model=m, joint_names=OWN_JOINTS, site="ee")
    alone = sim.verify(traj, **opts)
    assert not alone.passed and alone.peak_orientation_error_deg > 10          # reset by MuJoCo, then on
    again, step = [], many.step

    def counted(s, c):
        again.append(c)
        return step(s, c)

    monkeypatch.setattr(many, "step", counted)
    reports = sim.verify_many([traj, traj], threads=2, **opts)
    assert len(again) == 2
    for r in reports:
        same_report(alone, r)


def test_bad_input_names_the_trajectory_before_anything_runs(sixteen, monkeypatch):
    trajectories, _ = sixteen
    assert sim.verify_many([], WRIST) == []
    monkeypatch.setattr(many, "verify_commands", lambda *a, **k: pytest.fail("stepped before every check"))
    first = trajectories[0]
    short = trajgen.Trajectory(t=first.t[:1], q=first.q[:1], omega=first.omega[:1], alpha=first.alpha[:1])
    with pytest.raises(InputError, match=r"^trajectories\[2\]: trajectory needs at least 2 samples"):
        sim.verify_many([trajectories[0], trajectories[1], short], WRIST)
    with pytest.raises(InputError, match=r"^b\.csv: trajectory needs"):
        sim.verify_many([trajectories[0], short], WRIST, names=["a.csv", "b.csv"])
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InputError, match="threads must be a whole number"):
            sim.verify_many(trajectories[:1], WRIST, threads=bad)
    with pytest.raises(InputError, match="progress must be a function"):
        sim.verify_many(trajectories[:1], WRIST, progress=True)
    with pytest.raises(InputError, match="names has 1 entries for 2 trajectories"):
        sim.verify_many(trajectories[:2], WRIST, names=["a"])


def test_ray_missing_is_one_line(sixteen, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)          # import ray raises ImportError
    with pytest.raises(MissingExtraError, match=r"pip install 'trajgen\[cluster\]'") as info:
        sim.verify_many(sixteen[0][:1], WRIST, ray="local")
    assert "\n" not in str(info.value)


# ------------------------------------------------------------------------------------------ CLI
def test_cli_six_files_one_too_fast(tmp_path, capsys, sixteen):
    trajectories, one_by_one = sixteen
    paths = []
    for k, t in enumerate([*trajectories[:5], trajectories[-1]]):
        paths.append(tmp_path / f"run{k}.csv")
        t.save(paths[-1])
    summary, reports = tmp_path / "S.csv", tmp_path / "reports"
    code = main(["verify", *map(str, paths), "--jobs", "2", "--summary", str(summary), "--json", str(reports)])
    assert code == 1
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == "verify: 5 of 6 passed" and out[5].startswith(f"FAIL {paths[5]}")
    with open(summary, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["path"] for r in rows] == [str(p) for p in paths]
    assert [r["passed"] for r in rows] == ["true"] * 5 + ["false"]
    assert rows[5]["reasons"] and all(not r["reasons"] for r in rows[:5])
    # the CSV round trip loses nothing: the file's plan, reloaded, gives the same numbers as the one in memory
    expect = [*one_by_one[:5], one_by_one[-1]]
    for row, r in zip(rows, expect, strict=True):
        assert float(row["peak_orientation_error_deg"]) == pytest.approx(r.peak_orientation_error_deg, rel=1e-6)
        assert float(row["peak_torque"]) == pytest.approx(r.peak_torque_overall, rel=1e-6)
    assert sorted(p.name for p in reports.iterdir()) == [f"run{k}.json" for k in range(6)]
    assert json.loads((reports / "run5.json").read_text())["passed"] is False


def test_cli_several_files_bad_input_writes_nothing(tmp_path, capsys, sixteen):
    trajectories, _ = sixteen
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    trajectories[0].save(a)
    trajectories[1].save(b)
    (tmp_path / "sub").mkdir()
    trajectories[2].save(tmp_path / "sub" / "a.csv")
    before = sorted(tmp_path.rglob("*"))
    cases = [
        (["--json", str(tmp_path / "r.json")], "names one file for 2 trajectories"),
        (["--json", str(tmp_path / "r.txt")], "must end in .json (one trajectory) or be a folder"),
        (["--figure", str(tmp_path / "p.png")], "--figure shows one trajectory"),
        (["--viewer"], "--viewer shows one trajectory"),
        (["--summary", str(a)], "is one of the trajectories given"),
        (["--jobs", "0"], "--jobs must be at least 1"),
        ([str(tmp_path / "nope.csv"), "--summary", str(tmp_path / "S.csv")], "nope.csv does not exist"),
        ([str(tmp_path / "sub" / "a.csv"), "--json", str(tmp_path / "out")], "would both write"),
    ]
    for extra, why in cases:
        assert main(["verify", str(a), str(b), *extra]) == 2, why
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("trajgen verify: error: ") and why in err[0], err
    assert sorted(tmp_path.rglob("*")) == before


def test_cli_ray_missing_is_one_line_and_writes_nothing(tmp_path, capsys, sixteen, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    a = tmp_path / "a.csv"
    sixteen[0][0].save(a)
    assert main(["verify", str(a), "--ray", "local", "--summary", str(tmp_path / "S.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'trajgen[cluster]'" in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]
