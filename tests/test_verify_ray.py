"""``sim.verify_many(ray=…)`` on a local Ray cluster (2 CPUs, started once for the module): the reports are
``sim.verify``'s, bit for bit, on the shipped wrist and on a user's model given as XML text; the command line.

Needs Ray (``pip install 'trajgen[cluster]'``); ``make test`` installs it.
"""

from __future__ import annotations

import os

if "DISPLAY" not in os.environ:  # headless GL must be chosen before mujoco is imported
    os.environ.setdefault("MUJOCO_GL", "egl")

import csv

import mujoco
import pytest
from planned import planned_trajectories, too_fast
from test_sim import OWN_JOINTS, OWN_MODEL, bare, smooth_joints
from test_verify_many import WRIST, same_report

import sim
from trajgen.app.cli import main
from trajgen.errors import InputError
from trajgen.robot.kinematics import trajectory_from_joints

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.ray


@pytest.fixture(scope="module", autouse=True)
def local_cluster():
    """One local Ray for the module (its start-up takes seconds); verify_many(ray="local") joins it."""
    import logging

    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    yield
    if started:
        ray.shutdown()


@pytest.fixture(scope="module")
def five():
    trajectories = planned_trajectories(4, seed=7) + [too_fast()]
    return trajectories, [sim.verify(t, WRIST) for t in trajectories]


def test_local_ray_gives_verify_reports(five):
    trajectories, one_by_one = five
    done = []
    for threads in (None, 2):               # one CPU per task; one task of two threads at a time
        reports = sim.verify_many(trajectories, WRIST, ray="local", threads=threads, progress=done.append)
        for a, b in zip(one_by_one, reports, strict=True):
            same_report(a, b)
        assert done[-1] == len(trajectories)
    assert not reports[-1].passed


def test_more_threads_per_task_than_any_node_has_is_one_line(five):
    with pytest.raises(InputError, match="3 threads per Ray task, but the largest node of the cluster has 2 CPUs"):
        sim.verify_many(five[0][:1], WRIST, ray="local", threads=3)


def test_users_model_as_xml_text_on_ray():
    m = mujoco.MjModel.from_xml_string(OWN_MODEL)
    w = sim.wrist_from_mujoco(m, OWN_JOINTS, "ee")
    trajectories = [bare(trajectory_from_joints(w, *smooth_joints(T=T, amp_deg=(50.0, 35.0, 60.0))))
                    for T in (0.8, 1.3)]
    opts = dict(model=OWN_MODEL, joint_names=OWN_JOINTS, site="ee")     # compiled once, on the driver
    for a, b in zip([sim.verify(t, **opts) for t in trajectories], sim.verify_many(trajectories, ray="local", **opts),
                    strict=True):
        same_report(a, b)


def test_cli_on_local_ray(tmp_path, capsys, five):
    trajectories, one_by_one = five
    paths = []
    for k, t in enumerate(trajectories):
        paths.append(tmp_path / f"t{k}.npz")
        t.save(paths[-1])
    summary = tmp_path / "S.csv"
    assert main(["verify", *map(str, paths), "--ray", "local", "--summary", str(summary)]) == 1
    with open(summary, newline="") as fh:
        assert [r["passed"] == "true" for r in csv.DictReader(fh)] == [r.passed for r in one_by_one]
    passed = sum(r.passed for r in one_by_one)
    assert capsys.readouterr().out.splitlines()[-1] == f"verify: {passed} of 5 passed"


@pytest.mark.parametrize("address, says", [
    ("local", "cannot start Ray on this machine (--ray local): Exception: The current node timed out during "
              "startup. This could happen because some of the raylet failed to startup or the GCS has become "
              "overloaded; check that it has the memory"),
    ("10.0.0.5:6379", "cannot join the Ray cluster at '10.0.0.5:6379': Exception: The current node timed out during "
                      "startup."),
])
def test_ray_start_up_raising_a_plain_exception_is_one_line(tmp_path, capsys, five, monkeypatch, address, says):
    """Ray's start-up raises plain ``Exception``s too (a node that timed out); the module's Ray is left alone."""
    calls = []

    def init(*args, **kwargs):
        raise Exception("The current node timed out during startup. This could happen because some of the\n"
                        "raylet failed to startup or the GCS has become overloaded.")

    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", init)
    monkeypatch.setattr(ray, "shutdown", lambda: calls.append("shutdown"))
    with pytest.raises(InputError) as info:
        sim.verify_many(five[0][:1], WRIST, ray=address)
    assert says in str(info.value) and "\n" not in str(info.value)
    assert calls == ["shutdown"]          # a half-started Ray is shut down, not joined by the next call
    path = tmp_path / "t.csv"
    five[0][0].save(path)
    assert main(["verify", str(path), "--ray", address, "--summary", str(tmp_path / "S.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("trajgen verify: error: ") and says in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]
