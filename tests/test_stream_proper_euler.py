"""A roll–pitch–roll (x–y–x) wrist end to end on the servo bus: planned for a proper-Euler wrist YAML, streamed
through the real dynamixel_sdk to emulated servos named after the wrist's joints."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

import trajgen
from trajgen.app.cli import main
from trajgen.io.configs import config_path
from trajgen.robot import forward_kinematics

NAMES = ["forearm_roll", "wrist_angle", "wrist_rotate"]


def _wrist_yaml(tmp_path):
    """The shipped wrist with x–y–x axes and the ViperX-style names; the middle joint kept off 0."""
    doc = yaml.safe_load(config_path("wrist.yaml").read_text())
    doc["family"] = "proper_euler"
    doc["joints"] = [{"name": NAMES[0], "axis": [1, 0, 0], "range_deg": [-180, 180]},
                     {"name": NAMES[1], "axis": [0, 1, 0], "range_deg": [-95, 95]},
                     {"name": NAMES[2], "axis": [1, 0, 0], "range_deg": [-180, 180]}]
    path = tmp_path / "wrist_xyx.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _servos_yaml(tmp_path):
    """The shipped servos.yaml with the joint names changed to the wrist's; on a loaded test machine the
    emulator may answer late and the loop may stall, so the bus gets more retries and stall time and no bus
    watchdog (a stall as long as it stops the stream: tests/test_drivers.py holds that)."""
    doc = yaml.safe_load(config_path("servos.yaml").read_text())
    for joint, name in zip(doc["joints"], NAMES, strict=True):
        joint["name"] = name
    doc.update(comm_retries=20, max_stall_ms=5000, watchdog_ms=0)
    path = tmp_path / "servos_xyx.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_stream_an_xyx_trajectory_through_the_emulator(tmp_path):
    wrist_path = _wrist_yaml(tmp_path)
    wrist = trajgen.load_wrist(wrist_path)
    assert wrist.family == "proper_euler"
    quats = forward_kinematics(wrist, [[0.0, -0.4, 0.0], [0.3, -0.7, 0.2], [-0.2, -0.5, -0.3], [0.0, -0.4, 0.0]])
    traj = trajgen.plan(quats, rate=500, max_angular_velocity=1.5, max_angular_acceleration=6.0, wrist=wrist)
    csv = tmp_path / "xyx.csv"
    traj.save(csv)
    report_path, log_path = tmp_path / "stream.json", tmp_path / "log.csv"
    rc = main(["stream", str(csv), "--emulate", "--servos", str(_servos_yaml(tmp_path)), "--wrist", str(wrist_path),
               "--json", str(report_path), "--log", str(log_path)])
    report = json.loads(report_path.read_text())
    assert rc == 0 and report["stop_reason"] is None, report["stop_reason"]
    assert report["samples_sent"] + report["skipped_cycles"] >= report["samples_total"] - 1
    assert sorted(report["goal_range_ticks"]) == sorted(NAMES)
    # what the servos were sent during the trajectory phase is the planned x–y–x joint path, to half a tick
    with open(log_path) as fh:
        header = fh.readline().strip().split(",")
    log = np.loadtxt(log_path, delimiter=",", skiprows=1, ndmin=2)
    col = {name: i for i, name in enumerate(header)}
    rows = log[log[:, col["phase"]] == 1]
    k = rows[:, col["sample"]].astype(int)                      # the trajectory sample each row sent
    sent = rows[:, [col[f"cmd_{n}"] for n in NAMES]]
    half_tick = np.pi / 4096
    assert report["rate"] == pytest.approx(500, rel=1e-12) and k[-1] == len(traj) - 1      # cycles may be skipped, never the last
    # a loaded host may skip cycles; the goal after a skip is cut to the velocity limit and catches up within
    # a few cycles, so compare the rows with no skip in the 20 cycles before them
    caught_up = np.array([i >= 20 and k[i] - k[i - 20] == 20 for i in range(len(k))])
    assert caught_up.sum() >= 20                                     # all of them on an idle host
    assert np.max(np.abs(sent[caught_up] - traj.joints[k[caught_up]])) <= half_tick + 1e-9
    assert np.max(np.abs(sent[-1] - traj.joints[-1])) <= half_tick + 1e-9
    assert np.min(np.abs(traj.joints[:, 1])) > np.radians(20)         # the middle joint stayed off its singularity
