"""docs/vocabulary.md against the code: every table names exactly what the code uses.

Trajectory fields, CSV columns, the YAML keys the loaders accept, plan info keys, the keys of the verify,
stream and compare reports and the command-line options. A name added to the code and not to the table (or
the other way round) fails here, and so does a report key that breaks the grammar (``max_`` for a limit
only, no unit suffix on an SI value).
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

import trajgen

DOC = (Path(__file__).resolve().parents[1] / "docs" / "vocabulary.md").read_text(encoding="utf-8")
#: unit suffixes the rules allow (values not in SI units); any other unit suffix is a defect
NON_SI_SUFFIXES = ("_deg", "_ms", "_ticks")
SI_SUFFIXES = ("_s", "_hz", "_m", "_kg", "_nm", "_rad", "_rad_s", "_kg_m2", "_nm_rad", "_nm_s_rad", "_m2")


def table(title: str) -> list[list[str]]:
    """Rows of the first table under the heading starting with ``title``, cells as raw text."""
    start = DOC.index(f"## {title}")
    end = DOC.find("\n## ", start + 1)
    lines = [line for line in DOC[start:end if end > 0 else None].splitlines() if line.startswith("|")]
    return [[c.strip() for c in re.split(r"(?<!\\)\|", line.strip()[1:-1])] for line in lines[2:]]


def names(cell: str) -> list[str]:
    return re.findall(r"`([^`]+)`", cell)


def first_column(title: str) -> set[str]:
    return {n for row in table(title) for n in names(row[0])}


def trajectory(joint_names=("a", "b")) -> trajgen.Trajectory:
    n = 3
    rng = np.random.default_rng(0)
    joints = {f: rng.normal(size=(n, len(joint_names))) for f in
              ("joints", "joint_velocity", "joint_acceleration", "joint_jerk")}
    return trajgen.Trajectory(t=np.arange(n) / 10, q=np.tile([1.0, 0, 0, 0], (n, 1)), omega=np.zeros((n, 3)),
                              alpha=np.zeros((n, 3)), jerk=np.zeros((n, 3)), joint_names=joint_names, **joints)


def test_trajectory_fields():
    fields = {f.name for f in dataclasses.fields(trajgen.Trajectory)} - {"spline"}
    assert first_column("Trajectory") == fields | {"duration", "rate"}
    assert isinstance(trajgen.Trajectory.duration, property) and isinstance(trajgen.Trajectory.rate, property)


def test_csv_columns():
    documented = [names(row[0]) for row in table("CSV columns")]
    traj = trajectory(("a", "b"))
    expected = []
    for cols in documented:
        expected += [c.replace("NAME", j) for c in cols for j in ("a", "b")] if "NAME" in cols[0] else cols
    assert traj.column_names() == expected
    # each column maps to the field named in the second column
    for row in table("CSV columns"):
        field = names(row[1])[0]
        assert all(c.split(".")[0] == field for c in names(row[0])), row


def test_limit_names_are_the_fields_and_keys_that_hold_them(tmp_path):
    from drivers.config import JointServo, ServoConfig
    from trajgen.planning.speed_profile import Bounds
    from trajgen.planning.timing import Limits
    from trajgen.robot.wrist import Wrist
    from trajgen.waypoints.waypoint_file import LIMIT_KEYS

    rows = table("Limits")
    where = {name: row[3] for row in rows for name in names(row[0])}
    fields = {"Limits": Limits, "Bounds": Bounds, "Wrist": Wrist, "JointLimits": None}
    for name, places in where.items():
        for cls_name, cls in fields.items():
            if f"`{cls_name}`" in places and cls is not None:
                assert name in {f.name for f in dataclasses.fields(cls)}, (name, cls_name)
        if "servos.yaml" in places:
            assert name in {f.name for f in dataclasses.fields(JointServo)} | {f.name for f in
                                                                             dataclasses.fields(ServoConfig)}
    assert {n for n, p in where.items() if "waypoint file" in p} == set(LIMIT_KEYS)
    assert {f.name for f in dataclasses.fields(Bounds)} == {n for n, p in where.items() if "`Bounds`" in p}
    shipped = yaml.safe_load(trajgen.config_path("wrist.yaml").read_text())
    assert set(shipped["limits"]) == {n for n, p in where.items() if "wrist.yaml `limits:`" in p}
    # the planner's keywords are the waypoint file's keys
    import inspect

    params = inspect.signature(trajgen.plan).parameters
    assert set(LIMIT_KEYS) <= set(params)


def yaml_keys(title: str) -> set[str]:
    """The YAML keys of a config table, ``joints[k].axis`` as ``joints.axis``."""
    return {n.replace("[k]", "") for row in table(title) for n in names(row[0])}


def test_waypoint_file_keys():
    from trajgen.waypoints.waypoint_file import LIMIT_KEYS, TOP_KEYS, WAYPOINT_KEYS

    keys = yaml_keys("Waypoint file")
    assert {k.split(".")[0] for k in keys} == set(TOP_KEYS)
    assert {k.split(".", 1)[1] for k in keys if k.startswith("waypoints.")} == set(WAYPOINT_KEYS)
    assert {k.split(".", 1)[1] for k in keys if k.startswith("limits.")} == set(LIMIT_KEYS)


def test_wrist_file_keys():
    from trajgen.robot import wrist as wrist_module

    keys = yaml_keys("Wrist file")
    assert {k for k in keys if "." not in k} | {"joints", "base", "tool", "limits"} == wrist_module._TOP
    assert {k.split(".", 1)[1] for k in keys if k.startswith("joints.")} == wrist_module._JOINT
    assert {k.split(".", 1)[1] for k in keys if k.startswith("limits.")} == set(wrist_module._LIMITS)
    fields = {f.name for f in dataclasses.fields(trajgen.Wrist)}
    for row in table("Wrist file"):
        targets = [n.split("[")[0] for n in names(row[1]) if n != "sim.SimParams"]
        assert set(targets) <= fields | {"same names"}, row
    # every key of the shipped file is one of them
    shipped = yaml.safe_load(trajgen.config_path("wrist.yaml").read_text())
    assert set(shipped) <= {k.split(".")[0] for k in keys}
    assert {f"joints.{k}" for j in shipped["joints"] for k in j} <= keys


def test_servo_file_keys():
    from drivers import config

    keys = yaml_keys("Servo file")
    assert {k.split(".")[0] for k in keys} == config._TOP_KEYS
    assert {k.split(".", 1)[1] for k in keys if k.startswith("joints.")} == config._JOINT_KEYS
    assert {k.split(".", 1)[1] for k in keys if k.startswith("realtime.")} == config._REALTIME_KEYS
    fields = {f.name for cls in (config.ServoConfig, config.JointServo) for f in dataclasses.fields(cls)}
    assert {k.split(".")[-1] for k in keys} - {"priority", "lock_memory", "cpu"} <= fields


def test_simulation_keys_and_thresholds():
    from sim.params import SimParams, load_sim_params

    shipped = yaml.safe_load(trajgen.config_path("wrist.yaml").read_text())["simulation"]
    rows = table("Simulation data")
    keys = {names(r[0])[0]: names(r[1])[0] for r in rows}
    present = set(shipped) - {"links", "servo", "thresholds"}
    present |= {f"links[k].{k}" for k in shipped["links"][0]} | {f"servo.{k}" for k in shipped["servo"]}
    assert set(keys) == present
    sim_fields = {f.name for f in dataclasses.fields(SimParams)}
    assert {f.split("[")[0] for f in keys.values()} <= sim_fields
    assert first_column("Verification thresholds") == set(shipped["thresholds"])
    assert first_column("Verification thresholds") <= sim_fields
    params = load_sim_params()
    assert params.max_torque == shipped["thresholds"]["max_torque"]


@pytest.mark.parametrize("doc, where, old, new", [
    ("waypoints", ["limits"], "angular_velocity", "max_angular_velocity"),
    ("waypoints", ["limits"], "angular_jerk", "max_angular_jerk"),
    ("wrist", ["limits"], "joint_velocity", "max_joint_velocity"),
    ("wrist", ["limits"], "joint_jerk", "max_joint_jerk"),
    ("wrist", ["simulation"], "timestep_s", "timestep"),
    ("wrist", ["simulation", "servo"], "kp_nm_rad", "kp"),
    ("wrist", ["simulation", "thresholds"], "torque_limit_nm", "max_torque"),
    ("wrist", ["simulation", "thresholds"], "speed_limit_rad_s", "max_joint_velocity"),
    ("servos", [], "rate_hz", "rate"),
    ("servos", [], "approach_speed", "max_approach_velocity"),
])
def test_an_old_key_is_refused_with_its_new_name(tmp_path, doc, where, old, new):
    from drivers.config import load_servos
    from sim.params import load_sim_params
    from trajgen.waypoints.waypoint_file import load_waypoints

    if doc == "waypoints":
        data = {"waypoints": [{"quat": [1, 0, 0, 0]}, {"rotvec": [0, 0, 1]}],
                "limits": {"max_angular_velocity": 1.0, "max_angular_acceleration": 1.0}}
    else:
        data = yaml.safe_load(trajgen.config_path(f"{doc}.yaml").read_text())
    node = data
    for key in where:
        node = node[key]
    node[old] = node.pop(new, 1.0)
    path = tmp_path / f"{doc}.yaml"
    path.write_text(yaml.safe_dump(data))
    load = {"waypoints": load_waypoints, "servos": load_servos,
            "wrist": load_sim_params if "simulation" in where else trajgen.load_wrist}[doc]
    with pytest.raises(trajgen.InputError, match=rf"key '{old}' renamed: use {new}$") as exc:
        load(path)
    assert "\n" not in str(exc.value)
    assert old in " ".join(names(" ".join(r[0] for r in table("Renamed")))), "list it in the Renamed table"


def test_plan_info_keys():
    W = trajgen.quaternion.as_quaternions([[1, 0, 0, 0], [0.8, 0.6, 0, 0], [0.6, 0, 0.8, 0]])
    wrist = trajgen.load_wrist()
    from_limits = trajgen.plan(W, rate=100, max_angular_velocity=1, max_angular_acceleration=3,
                               max_angular_jerk=30, wrist=wrist)
    timed = trajgen.plan(W, [0, 0.5, 1], rate=100, max_angular_velocity=0.1, wrist=wrist)
    bounded = trajgen.plan(W, rate=100, max_angular_velocity=1, max_angular_acceleration=3,
                           max_deviation=0.05)
    t = np.linspace(0.0, 1.0, 12)
    smoothed = trajgen.plan(trajgen.quaternion.as_quaternions(np.column_stack(
        [np.cos(t / 2), np.sin(t / 2), 0 * t, 0 * t])), t, rate=100, smoothing=0.01)
    keys = set(from_limits.info) | set(timed.info) | set(bounded.info) | set(smoothed.info)
    assert keys == first_column("Plan info") - {"max_angular_velocity", "max_angular_acceleration",
                                               "max_angular_jerk"} | {"limits"}
    timing_row = next(r for r in table("Plan info") if names(r[0]) == ["timing"])
    assert set(from_limits.info["timing"]) == set(names(timing_row[1]))
    limits_row = next(r for r in table("Plan info") if names(r[0]) == ["limits"])
    assert set(from_limits.info["limits"]) == set(names(limits_row[1]))
    # the motion's duration, and the span of its samples: through the first sample at or after its end
    for traj in (from_limits, timed):
        assert 0 <= traj.duration - traj.info["duration"] < 1 / traj.rate
        assert traj.info["duration"] == traj.spline.duration
    assert_grammar(keys)


def assert_grammar(keys):
    """No key starts with max_ or min_ (limits live inside a `limits` mapping), none carries an SI unit suffix."""
    assert not [k for k in keys if k.startswith(("max_", "min_"))]
    assert not [k for k in keys if k.endswith(SI_SUFFIXES) and not k.endswith(NON_SI_SUFFIXES)]


def test_verify_report_keys():
    import sim

    traj = trajgen.plan(trajgen.quaternion.as_quaternions([[1, 0, 0, 0], [0.96, 0.28, 0, 0]]), rate=250,
                        max_angular_velocity=1.0, max_angular_acceleration=4.0, wrist=trajgen.load_wrist())
    report = sim.verify(traj).to_json()
    assert set(report) == first_column("Verify report")
    assert_grammar(report)
    assert set(report["limits"]) == {"max_orientation_error_deg", "max_torque", "max_joint_velocity",
                                     "max_saturated_fraction", "stall_torque", "singularity_margin_deg"}


def test_verify_summary_columns():
    from trajgen.app.verify_command import SUMMARY_COLUMNS

    assert set(SUMMARY_COLUMNS) == first_column("Verify summary")
    assert_grammar(SUMMARY_COLUMNS)


def test_stream_report_keys():
    from drivers.streamer import StreamReport

    report = StreamReport(samples_total=1).to_dict()
    assert set(report) == first_column("Stream report")
    assert_grammar(report)


def test_compare_table_keys():
    from sim.compare import compare

    result = compare(trajgen.quaternion.as_quaternions([[1, 0, 0, 0], [0.96, 0.28, 0, 0]]), rate=250,
                     max_angular_velocity=1.0, max_angular_acceleration=4.0).to_json()
    assert set(result) == {"waypoint_times", "methods"}
    bounded_only = {"limits", "peak_deviation"}  # the bounded row's own keys
    for row in result["methods"]:
        if row["status"] == "ok":
            assert set(row) == first_column("Compare table") - (set() if row["method"] == "bounded" else bounded_only)
            assert_grammar(row)
    assert any(row["method"] == "bounded" and row["status"] == "ok" for row in result["methods"])


def test_shipped_config_keys_follow_the_unit_rule():
    def keys(node):
        if isinstance(node, dict):
            for k, v in node.items():
                yield k
                yield from keys(v)
        elif isinstance(node, list):
            for v in node:
                yield from keys(v)

    for name in ("wrist.yaml", "servos.yaml", "demo.yaml"):
        found = set(keys(yaml.safe_load(trajgen.config_path(name).read_text())))
        assert not [k for k in found if k.endswith(SI_SUFFIXES) and not k.endswith(NON_SI_SUFFIXES)], name


def test_command_line_options():
    from trajgen.app.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    documented: dict[str, set[str]] = {}
    for row in table("Command line"):
        commands = [c.strip() for c in row[2].split(",")]
        for option in names(row[0]):
            for command in commands:
                documented.setdefault(command, set()).add(option)
    actual = {name: {o for a in sp._actions for o in a.option_strings if a.help != "==SUPPRESS=="}
              - {"-h", "--help"} for name, sp in sub.choices.items()}
    assert documented == actual
    # the same wrist options on every command that plans, simulates or streams
    for command in ("plan", "verify", "stream", "compare"):
        assert {"--model", "--joints", "--site", "--keyframe", "--wrist"} <= actual[command]
