"""The demo report's sentences follow from the results: a failed check, a stop or a limit exceeded is said
as such, never the sentence of the good outcome."""

from __future__ import annotations

import types

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trajgen.app import demo

NAMES = ["yaw", "pitch", "roll"]


def checks(joint_velocity=(1.0, 1.0, 1.0), ends=(0.0, 0.0)):
    return {"peak_joint_velocity": list(joint_velocity), "peak_joint_acceleration": [1.0, 1.0, 1.0],
            "limits": {"max_joint_velocity": [2.0, 2.0, 2.0], "max_joint_acceleration": [5.0, 5.0, 5.0]},
            "start_end_angular_velocity": list(ends)}


def report(passed, error=0.4):
    return types.SimpleNamespace(passed=passed, peak_orientation_error_deg=error, rms_orientation_error_deg=0.1,
                                 limits={"max_orientation_error_deg": 1.0},
                                 reasons=[] if passed else [f"orientation error {error} deg exceeds 1 deg"])


def test_joint_limits_said_only_when_kept():
    assert demo.joint_limits_phrase(checks(), NAMES) == "every joint inside its speed and acceleration limits"
    over = demo.joint_limits_phrase(checks(joint_velocity=(1.0, 2.5, 1.0)), NAMES)
    assert "every joint" not in over and "pitch speed 2.5 of 2" in over


def test_rest_said_only_at_rest():
    assert demo.rest_phrase(checks()) == "It starts and ends at rest"
    assert "does not start and end at rest" in demo.rest_phrase(checks(ends=(0.0, 0.3)))


def test_a_stream_that_stopped_is_not_without_a_stop():
    clean = {"samples_sent": 10, "samples_total": 10, "achieved_rate": 500.0, "stop_reason": None}
    assert demo.stream_phrase(clean).endswith("without a stop")
    stopped = {**clean, "samples_sent": 4, "stop_reason": "comm: no reply from servo 2"}
    text = demo.stream_phrase(stopped)
    assert "without a stop" not in text and "stopped: comm: no reply from servo 2" in text


def test_tracking_follows_the_verdict():
    assert "follows it within 0.400°" in demo.tracking_phrase(report(True))
    failed = demo.tracking_phrase(report(False, 1.52))
    assert "follows" not in failed and "does not pass" in failed and "exceeds 1 deg" in failed


def test_timed_variant_says_what_the_simulation_found():
    wp = types.SimpleNamespace(dwell={1: 0.5})
    traj = types.SimpleNamespace(omega=np.array([[0.0, 0, 0], [1.5, 0, 0]]))
    assert "it passes in simulation" in demo.timed_variant_phrase(wp, traj, report(True))
    failed = demo.timed_variant_phrase(types.SimpleNamespace(dwell={}), traj, report(False, 2.0))
    assert "passes" not in failed and "fails in simulation" in failed and "held waypoint" not in failed


def test_largest_turn_is_measured():
    q = Rotation.from_euler("z", [[0], [30], [-146]], degrees=True).as_quat(scalar_first=True)
    assert demo.largest_turn_phrase(q) == "Its largest turn between two waypoints is 176° (waypoints 1 → 2)"


@pytest.mark.parametrize("worst, failure", [(1e-5, "condition (9) fails"), (5e-3, None)])
def test_paper_sentence_follows_the_check(worst, failure):
    text = demo.paper_phrase({"table1_max_diff": worst, "tolerance": 3e-4, "c2_example2_failure": failure})
    assert ("reproduced to" in text) == (worst <= 3e-4) and ("NOT reproduced" in text) == (worst > 3e-4)
    assert ("does not" in text) == (failure is not None)
