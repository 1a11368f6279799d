"""Wrists read from MuJoCo models: both families against MuJoCo's own kinematics, a roll–pitch–roll wrist on an
arm posed by a keyframe, planning for it, verifying on it, and the ``--model`` command line."""

from __future__ import annotations

import os

if "DISPLAY" not in os.environ:  # headless GL must be chosen before mujoco is imported
    os.environ.setdefault("MUJOCO_GL", "egl")

import dataclasses
import json
import math

import mujoco
import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation
from wrist_models import XYX_ARM, XYX_JOINTS, wrist_xml

import sim
import trajgen
from trajgen.app.cli import main
from trajgen.errors import InputError
from trajgen.robot import families, forward_kinematics, inverse_kinematics, jacobian, singularity_distance
from trajgen.samples.trajectory import Trajectory

ARM = mujoco.MjModel.from_xml_string(XYX_ARM)
HOME = sim.wrist_from_mujoco(ARM, XYX_JOINTS, "pinch", "home")

# the same hinge axes written in rotated bodies: axes in each body's frame, chosen so the base-frame axes form
# the family named; refs shift the zero pose, the mount and the site are rotated
RZ90, RZM90 = "0.7071067811865476 0 0 0.7071067811865476", "0.7071067811865476 0 0 -0.7071067811865476"
MODELS = {
    "x-y-x": dict(axes=[(1, 0, 0), (0, 1, 0), (1, 0, 0)], refs=(0.3, 0.0, -0.2)),
    "z-y-z rotated bodies": dict(axes=[(0, 0, 1), (1, 0, 0), (0, 0, 1)], body_quats=("1 0 0 0", RZ90, RZM90)),
    "x-y-(-x)": dict(axes=[(1, 0, 0), (0, 1, 0), (-1, 0, 0)]),
    "z-y-x": dict(axes=[(0, 0, 1), (0, 1, 0), (1, 0, 0)], refs=(0.4, 0.0, 0.7)),
    "x-z-y left-handed": dict(axes=[(1, 0, 0), (0, 0, -1), (0, 1, 0)]),
    # 7-digit quaternions and axes: the outer axes are parallel only to ~1e-7
    "x-y-x 7 digits": dict(axes=[(1, 0, 0), (0.5, 0.8660254, 0), (1, 0, 0)],
                           body_quats=("1 0 0 0", "0.9659258 0 0 0.2588190", "0.9659258 0 0 -0.2588190")),
}
FAMILY = {"x-y-x": "proper_euler", "z-y-z rotated bodies": "proper_euler", "x-y-(-x)": "proper_euler",
          "z-y-x": "tait_bryan", "x-z-y left-handed": "tait_bryan", "x-y-x 7 digits": "proper_euler"}


def _aligned_diff(qa, qb):
    """max |qa − ±qb| per row: 0 iff the same rotation (first order in the angle, unlike |qa·qb| − 1)."""
    return np.max(np.abs(qa - np.sign(np.sum(qa * qb, axis=-1, keepdims=True)) * qb), axis=-1)


def _random_joints(wrist, rng, n=50, margin_deg=10.0):
    j = rng.uniform(-3.0, 3.0, size=(n, 3))
    lo = math.radians(margin_deg)
    span = math.pi / 2 - 2 * lo
    mid = lo + rng.uniform(0, 1, n) * (span if wrist.family == "tait_bryan" else math.pi - 2 * lo)
    j[:, 1] = (mid - (math.pi / 2 - lo if wrist.family == "tait_bryan" else 0.0)) * rng.choice([-1, 1], n)
    return j


@pytest.mark.parametrize("name", list(MODELS))
def test_fk_jacobian_and_ik_of_both_families_equal_mujoco(name):
    m = mujoco.MjModel.from_xml_string(wrist_xml(mount_quat="0.8 0.1 0.3 -0.2", site_quat="0.9 0.2 0 0.1",
                                                 **MODELS[name]))
    w = sim.wrist_from_mujoco(m, ["j0", "j1", "j2"], "tool")
    assert w.family == FAMILY[name]
    assert (families.defect(w.axes, w.family) > 1e-8) == name.endswith("7 digits")
    d = mujoco.MjData(m)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
    rng = np.random.default_rng(11)
    j = _random_joints(w, rng)
    assert np.min(singularity_distance(w, j)) >= math.radians(10) - 1e-12
    q, J = forward_kinematics(w, j), jacobian(w, j)
    jacr = np.zeros((3, m.nv))
    for k in range(len(j)):
        d.qpos[:] = j[k]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, None, jacr, sid)
        assert _aligned_diff(d.site_xquat[sid], q[k]) <= 1e-12
        assert np.max(np.abs(jacr - J[k])) <= 1e-12
        back = inverse_kinematics(w, d.site_xquat[sid], previous=j[k])[0]   # IK of MuJoCo's orientation
        assert np.max(np.abs(back - j[k])) <= 1e-12
        d.qpos[:] = back
        mujoco.mj_kinematics(m, d)
        assert _aligned_diff(d.site_xquat[sid], q[k]) <= 1e-12


BUILT = {
    "shipped yaw-pitch-roll": trajgen.load_wrist(),
    "roll-pitch-roll on a tilted mount": trajgen.Wrist(
        joint_names=("r1", "p", "r2"), axes=[[1, 0, 0], [0, 1, 0], [1, 0, 0]],
        ranges=np.radians([[-270, 270], [-180, 180], [-270, 270]]), max_joint_velocity=4.0,
        max_joint_acceleration=40.0, base_quat=[0.8, 0.1, 0.3, -0.2], tool_quat=[0.9, 0.2, 0.0, 0.1]),
    "left-handed x-(-z)-y": trajgen.Wrist(
        joint_names=("a", "b", "c"), axes=[[1, 0, 0], [0, 0, -1], [0, 1, 0]],
        ranges=np.radians([[-200, 200], [-95, 95], [-200, 200]]), max_joint_velocity=4.0,
        max_joint_acceleration=40.0, tool_quat=[0.9, 0.1, -0.3, 0.2]),
}


@pytest.mark.parametrize("name", list(BUILT))
def test_the_model_sim_builds_has_the_wrists_kinematics(name):
    from sim.model import build_model

    w = BUILT[name]
    m = build_model(w)
    d = mujoco.MjData(m)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
    j = _random_joints(w, np.random.default_rng(7))
    q, J = forward_kinematics(w, j), jacobian(w, j)
    jacr = np.zeros((3, m.nv))
    for k in range(len(j)):
        d.qpos[:] = j[k]
        mujoco.mj_forward(m, d)
        mujoco.mj_jacSite(m, d, None, jacr, sid)
        assert _aligned_diff(d.site_xquat[sid], q[k]) <= 1e-12
        assert np.max(np.abs(jacr - J[k])) <= 1e-12


def test_axes_of_neither_family_in_a_model_are_refused():
    m = mujoco.MjModel.from_xml_string(wrist_xml(axes=[(1, 0, 0), (0, 1, 0), (0, 1, 1)]))
    with pytest.raises(InputError, match="fit neither wrist family"):
        sim.wrist_from_mujoco(m, ["j0", "j1", "j2"], "tool")
    # x–y–x with a ref on the middle joint: at qpos = 0 the outer axes are 0.3 rad apart
    m = mujoco.MjModel.from_xml_string(wrist_xml(axes=[(1, 0, 0), (0, 1, 0), (1, 0, 0)], refs=(0.0, 0.3, 0.0)))
    with pytest.raises(InputError, match=r"fit neither wrist family.*the ref of j1 turns the joints") as exc:
        sim.wrist_from_mujoco(m, ["j0", "j1", "j2"], "tool")
    assert "\n" not in str(exc.value)


# ------------------------------------------------------------------------------------------ the arm
def _site_quat(m, qpos, site="pinch"):
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    return d.site_xquat[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site)].copy()


def _wrist_qadr(m):
    return [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in XYX_JOINTS]


@pytest.mark.parametrize("key", ["home", 0, "1", "folded"])
def test_arm_is_posed_by_its_keyframe(key):
    w = sim.wrist_from_mujoco(ARM, XYX_JOINTS, "pinch", key)
    kid = key if isinstance(key, int) else (int(key) if key.isdigit() else
                                            mujoco.mj_name2id(ARM, mujoco.mjtObj.mjOBJ_KEY, key))
    assert w.family == "proper_euler" and np.allclose(w.axes, [[1, 0, 0], [0, 1, 0], [1, 0, 0]], atol=1e-15)
    # the base is the forearm's world orientation in the keyframe pose: upper-arm yaw 30°, pitch by shoulder+elbow
    key_q = ARM.key_qpos[kid]
    yaw = Rotation.from_quat(ARM.body_quat[mujoco.mj_name2id(ARM, mujoco.mjtObj.mjOBJ_BODY, "upper_arm_link")],
                             scalar_first=True)
    expected = yaw * Rotation.from_rotvec([0, key_q[0] + key_q[1], 0])
    assert Rotation.from_quat(w.base_quat, scalar_first=True).approx_equal(expected, atol=1e-12)
    rng = np.random.default_rng(2)
    qadr = _wrist_qadr(ARM)
    for j in _random_joints(w, rng, n=20):
        qpos = key_q.copy()
        qpos[qadr] = j
        assert _aligned_diff(_site_quat(ARM, qpos), forward_kinematics(w, j)[0]) <= 1e-12


def test_paths_start_on_the_branch_nearest_the_keyframe_pose():
    """The keyframe's wrist joints are the wrist's home: the first sample takes the branch nearest them, not the
    one nearest all zeros (here the other branch flips wrist_angle from −0.6 to +0.6)."""
    w = sim.wrist_from_mujoco(ARM, XYX_JOINTS, "pinch", "folded")
    assert np.allclose(w.home_joints, [0.3, -0.8, 0.2], atol=0)
    q = forward_kinematics(w, [1.8, -0.6, 1.8])
    assert np.allclose(inverse_kinematics(w, q), [[1.8, -0.6, 1.8]], atol=1e-12)
    from_zero = inverse_kinematics(dataclasses.replace(w, home_joints=np.zeros(3)), q)
    assert np.allclose(from_zero, [[1.8 - np.pi, 0.6, 1.8 - np.pi]], atol=1e-12)


def test_arm_without_keyframe_is_at_qpos0_and_bad_keyframes_are_one_line():
    w0 = sim.wrist_from_mujoco(ARM, XYX_JOINTS, "pinch")
    assert Rotation.from_quat(w0.base_quat, scalar_first=True).approx_equal(
        Rotation.from_euler("z", 30, degrees=True), atol=1e-7)                # the model's 7-digit quaternion
    assert not np.allclose(w0.base_quat, HOME.base_quat)
    for bad, match in (("stowed", r"no keyframe 'stowed'; its keyframes are \['home', 'folded'\]"),
                       (5, "keyframe index 5 is out of range")):
        with pytest.raises(InputError, match=match):
            sim.wrist_from_mujoco(ARM, XYX_JOINTS, "pinch", bad)
    with pytest.raises(InputError, match="in series"):
        sim.wrist_from_mujoco(ARM, ["wrist_angle", "forearm_roll", "wrist_rotate"], "pinch")
    on_base = mujoco.MjModel.from_xml_string(XYX_ARM.replace('mass="1.0"/>', 'mass="1.0"/><site name="s0"/>'))
    with pytest.raises(InputError, match="tool site must be on the last wrist joint's body"):
        sim.wrist_from_mujoco(on_base, XYX_JOINTS, "s0")


WAYPOINT_JOINTS = np.array([[0.0, -0.5, 0.0], [0.4, -0.9, 0.3], [-0.3, -0.4, -0.5], [0.6, -1.1, -0.2],
                            [0.0, -0.5, 0.0]])


@pytest.fixture(scope="module")
def arm_plan():
    """A plan through orientations the wrist reaches at the home pose (30°–63° from its singularity)."""
    quats = forward_kinematics(HOME, WAYPOINT_JOINTS)
    return trajgen.plan(quats, rate=500, max_angular_velocity=2.0, max_angular_acceleration=8.0, wrist=HOME)


def test_plan_for_the_arm_gives_joints_whose_mujoco_orientation_is_the_plan(arm_plan):
    traj = arm_plan
    assert traj.joints.shape == (len(traj), 3)
    qpos = np.tile(ARM.key_qpos[0], (len(traj), 1))
    qpos[:, _wrist_qadr(ARM)] = traj.joints
    d = mujoco.MjData(ARM)
    sid = mujoco.mj_name2id(ARM, mujoco.mjtObj.mjOBJ_SITE, "pinch")
    sim_q = np.empty((len(traj), 4))
    for k in range(len(traj)):
        d.qpos[:] = qpos[k]
        mujoco.mj_kinematics(ARM, d)
        sim_q[k] = d.site_xquat[sid]
    err = (Rotation.from_quat(traj.q, scalar_first=True).inv() * Rotation.from_quat(sim_q, scalar_first=True))
    assert np.max(err.magnitude()) <= 1e-9


def _independent_run(traj):
    """The arm simulated directly: from the home keyframe, each control period the wrist servos get the planned
    joint angle (all three), rate (wrist_angle, wrist_rotate) and inertia × acceleration (wrist_rotate)."""
    m = ARM
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    qadr = _wrist_qadr(m)
    home = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, home, 0)
    home.qpos[qadr] = 0.0
    mujoco.mj_forward(m, home)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, home, M)
    inertia = M[4, 4]                                   # wrist_rotate's dof
    d.qpos[qadr] = traj.joints[0]
    d.qvel[qadr] = traj.joint_velocity[0]
    mujoco.mj_forward(m, d)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "pinch")
    q = [d.site_xquat[sid].copy()]
    steps = int(round(1.0 / (traj.rate * m.opt.timestep)))
    j, v, a = traj.joints, traj.joint_velocity, traj.joint_acceleration
    for k in range(len(traj) - 1):
        # ctrl layout: shoulder, elbow, forearm_roll, wrist_angle (pos vel), wrist_rotate (pos vel ff)
        d.ctrl[:] = [0.4, -0.9, j[k, 0], j[k, 1], v[k, 1], j[k, 2], v[k, 2], inertia * a[k, 2]]
        for _ in range(steps):
            mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)                         # site_xquat of the state after the steps
        q.append(d.site_xquat[sid].copy())
    rel = Rotation.from_quat(traj.q, scalar_first=True).inv() * Rotation.from_quat(np.array(q), scalar_first=True)
    return np.degrees(rel.magnitude()), d


def test_verify_on_the_arm_agrees_with_an_independent_simulation(arm_plan):
    r = sim.verify(arm_plan, HOME, model=ARM, joint_names=XYX_JOINTS, site="pinch", keyframe="home")
    err, d = _independent_run(arm_plan)
    # required: within 5 %; the same physics read at the same instants agrees to rounding
    assert r.peak_orientation_error_deg == pytest.approx(err.max(), rel=1e-6)
    assert np.allclose(r.error_deg, err, atol=1e-9)
    assert 0.05 < r.peak_orientation_error_deg            # the position-only forearm_roll servo lags: not trivial
    # the report names the servos it drove, their inputs and gains, and the actuators it held
    used = {a["name"]: a for a in r.actuators}
    assert used["forearm_roll"]["inputs"] == ["pos"] and used["forearm_roll"]["kp"] == 60.0
    assert used["wrist_angle"]["fed"] == {"pos": "joint angle", "vel": "joint rate"}
    assert used["wrist_rotate"]["inputs"] == ["pos", "vel", "ff"] and used["wrist_rotate"]["kv"] == pytest.approx(0.9)
    assert {a["name"]: a["ctrl"] for a in r.held} == {"shoulder": [0.4], "elbow": [-0.9]}
    assert r.keyframe == "home" and json.dumps(r.to_json())
    assert abs(d.qpos[0] - 0.4) < 0.02 and abs(d.qpos[1] + 0.9) < 0.02      # the arm was held at home


@pytest.mark.parametrize("gain", [60.0, 30.0])
def test_a_general_actuator_that_is_a_position_servo_is_driven_as_one(arm_plan, gain):
    """MuJoCo Menagerie's arms write their servos as ``general`` actuators with no declared input: a fixed gain
    g and an affine bias (0, −k_p, −k_v). The forearm_roll servo written so, with g = k_p (as the position
    shortcut makes it) or g = k_p / 2 (its control then the setpoint 2·q), is the same physics as the
    ``position`` actuator of the arm: the verifier drives it as one, and the run is bit for bit the same."""
    position = '<position name="forearm_roll" joint="forearm_roll" kp="60" kv="0.9" forcerange="-4.1 4.1"/>'
    general = (f'<general name="forearm_roll" joint="forearm_roll" gainprm="{gain:g}" biastype="affine" '
               'biasprm="0 -60 -0.9" forcerange="-4.1 4.1"/>')
    assert position in XYX_ARM
    model = mujoco.MjModel.from_xml_string(XYX_ARM.replace(position, general))
    assert int(model.actuator_ctrlspec[2]) == 0                      # declares no input
    ours = sim.verify(arm_plan, HOME, model=model, joint_names=XYX_JOINTS, site="pinch", keyframe="home")
    theirs = sim.verify(arm_plan, HOME, model=ARM, joint_names=XYX_JOINTS, site="pinch", keyframe="home")
    assert np.array_equal(ours.error_deg, theirs.error_deg) and ours.passed == theirs.passed
    entry = next(a for a in ours.actuators if a["name"] == "forearm_roll")
    assert entry["inputs"] == ["pos"] and entry["kp"] == 60.0 and entry["kv"] == 0.9
    # a motor (no bias) on the same joint takes no setpoint: refused with the one line that says what to add
    motor = XYX_ARM.replace(position, '<motor name="forearm_roll" joint="forearm_roll" gear="1"/>')
    with pytest.raises(InputError, match="has no actuator taking a position setpoint"):
        sim.verify(arm_plan, HOME, model=mujoco.MjModel.from_xml_string(motor), joint_names=XYX_JOINTS,
                   site="pinch", keyframe="home")


def test_a_setpoint_the_model_clamps_to_its_ctrlrange_is_a_reason_to_fail(arm_plan):
    """The arm's forearm_roll servo with a ctrlrange narrower than the planned joint path: MuJoCo clamps the
    setpoints, so what runs is not the trajectory. The report says which actuator, its range, on what share of
    the samples and what it was fed (the share counted here from the plan's own joint column); with a range
    that holds the path, no such reason."""
    position = '<position name="forearm_roll" joint="forearm_roll" kp="60" kv="0.9" forcerange="-4.1 4.1"/>'
    roll = arm_plan.joints[:, 0]
    lo, hi = np.quantile(roll, [0.25, 0.75])
    for (a, b), clamps in (((lo, hi), True), ((roll.min() - 0.1, roll.max() + 0.1), False)):
        model = mujoco.MjModel.from_xml_string(XYX_ARM.replace(position, position.replace(
            "/>", f' ctrlrange="{float(a)!r} {float(b)!r}" ctrllimited="true"/>')))
        r = sim.verify(arm_plan, HOME, model=model, joint_names=XYX_JOINTS, site="pinch", keyframe="home")
        said = [x for x in r.reasons if "clamps its position setpoint" in x]
        if clamps:
            share = 100 * np.mean((roll < a) | (roll > b))
            assert not r.passed and len(said) == 1 and "'forearm_roll'" in said[0]
            assert f"on {share:.2g}% of the samples" in said[0] and f"[{a:g}, {b:g}]" in said[0]
        else:
            assert said == []


def test_verify_refuses_a_keyframe_without_a_model_and_joints_planned_for_another_pose(arm_plan):
    with pytest.raises(InputError, match="keyframe needs model="):
        sim.verify(arm_plan, HOME, keyframe="home")
    with pytest.raises(InputError, match="site needs model="):
        sim.verify(arm_plan, HOME, site="pinch")
    for key in (None, "folded"):                     # planned at home, simulated elsewhere: refused before running
        with pytest.raises(InputError, match=r"joint columns at sample 0 .* planned for another wrist or keyframe"):
            sim.verify(arm_plan, HOME, model=ARM, joint_names=XYX_JOINTS, site="pinch", keyframe=key)


# ------------------------------------------------------------------------------------------ command line
def test_plan_and_verify_with_model_on_the_command_line(tmp_path, capsys):
    xml = tmp_path / "arm.xml"
    xml.write_text(XYX_ARM)
    wp = tmp_path / "wp.yaml"
    quats = forward_kinematics(HOME, WAYPOINT_JOINTS)
    wp.write_text(yaml.safe_dump({"waypoints": [{"quat": [float(x) for x in q]} for q in quats],
                                  "limits": {"max_angular_velocity": 2.0, "max_angular_acceleration": 8.0}}))
    out = tmp_path / "t.csv"
    flags = ["--model", str(xml), "--joints", ",".join(XYX_JOINTS), "--site", "pinch", "--keyframe", "home"]
    assert main(["plan", str(wp), "--rate", "500", "-o", str(out), *flags]) == 0
    traj = Trajectory.load(out)
    api = trajgen.plan(quats, rate=500, max_angular_velocity=2.0, max_angular_acceleration=8.0, wrist=HOME)
    assert traj.joints.shape[1] == 3 and np.max(np.abs(traj.joints - api.joints)) <= 1e-9
    rep = tmp_path / "v.json"
    code = main(["verify", str(out), "--json", str(rep), *flags])
    text = capsys.readouterr().out
    # the arm's wrist servos (kp 60) lag this fast plan by more than the shipped 1° threshold: a failed
    # verification is exit 1 with the reason, and the report is written all the same
    assert code == 1 and text.startswith("verify: FAIL")
    assert "servo wrist_rotate on wrist_rotate: inputs pos+vel+ff" in text
    assert "held at keyframe 'home': shoulder, elbow" in text
    report = json.loads(rep.read_text())
    assert report["passed"] is False and [r.split(" deg")[0].rsplit(" ", 1)[0] for r in report["reasons"]] == [
        "orientation error"]
    assert report["keyframe"] == "home" and [a["name"] for a in report["held"]] == ["shoulder", "elbow"]
    # incomplete or stray model options: one line, exit 2, nothing written
    never = tmp_path / "never.csv"
    for bad in (["--joints", "a,b,c"], ["--model", str(xml), "--site", "pinch"],
                ["--model", str(xml), "--joints", "a,b", "--site", "pinch"],
                ["--model", str(tmp_path / "none.xml"), "--joints", "a,b,c", "--site", "pinch"],
                [*flags[:-1], "stowed"]):
        capsys.readouterr()
        assert main(["plan", str(wp), "--rate", "500", "-o", str(never), *bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "Traceback" not in err[0]
    assert not never.exists()


def _arm_and_waypoints(tmp_path, count):
    """The arm's model file and an untimed waypoint file of its first ``count`` waypoint joints' attitudes."""
    xml = tmp_path / "arm.xml"
    xml.write_text(XYX_ARM)
    wp = tmp_path / "wp.yaml"
    quats = forward_kinematics(HOME, WAYPOINT_JOINTS[:count])
    wp.write_text(yaml.safe_dump({"waypoints": [{"quat": [float(x) for x in q]} for q in quats],
                                  "limits": {"max_angular_velocity": 2.0, "max_angular_acceleration": 8.0}}))
    return xml, wp


def _model_plan(tmp_path):
    """A plan for the arm's wrist through the command line, and the flags that name that wrist."""
    xml, wp = _arm_and_waypoints(tmp_path, 3)
    flags = ["--model", str(xml), "--joints", ",".join(XYX_JOINTS), "--site", "pinch", "--keyframe", "home"]
    out = tmp_path / "t.csv"
    assert main(["plan", str(wp), "--rate", "200", "-o", str(out), *flags]) == 0
    return wp, out, flags


def _servos_for(tmp_path, names):
    doc = yaml.safe_load(trajgen.config_path("servos.yaml").read_text())
    for joint, name in zip(doc["joints"], names, strict=True):
        joint["name"] = name
    path = tmp_path / f"servos-{names[0]}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_stream_on_the_model_and_refused_onto_other_joints(tmp_path, capsys):
    wp, out, flags = _model_plan(tmp_path)
    header = out.read_text().splitlines()[0].split(",")
    assert [c for c in header if c.startswith("joints.")] == [f"joints.{n}" for n in XYX_JOINTS]
    report = tmp_path / "s.json"
    servos = _servos_for(tmp_path, XYX_JOINTS)
    assert main(["stream", str(out), "--emulate", "--dry-run", "--servos", str(servos), "--json", str(report),
                 *flags]) == 0
    assert json.loads(report.read_text())["samples_total"] == len(Trajectory.load(out))
    # onto servos of the shipped yaw–pitch–roll wrist: one line naming both joint lists, before anything moves
    capsys.readouterr()
    never = tmp_path / "never.json"
    assert main(["stream", str(out), "--emulate", "--json", str(never)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the trajectory's joints are forearm_roll, wrist_angle, wrist_rotate" in err[0]
    assert "drives yaw, pitch, roll" in err[0] and not never.exists()
    # servos named for the model, the shipped wrist: the servo check names the mismatch first
    assert main(["stream", str(out), "--emulate", "--servos", str(servos)]) == 2
    assert "do not match the wrist's" in capsys.readouterr().err


def test_compare_on_the_model(tmp_path):
    wp, _, flags = _model_plan(tmp_path)
    table = tmp_path / "c.json"
    assert main(["compare", str(wp), "--rate", "200", "--json", str(table), *flags]) == 0
    rows = {r["method"]: r for r in json.loads(table.read_text())["methods"]}
    api = trajgen.plan(forward_kinematics(HOME, WAYPOINT_JOINTS[:3]), rate=200, max_angular_velocity=2.0,
                       max_angular_acceleration=8.0, wrist=HOME)
    assert rows["hermite5"]["status"] == "ok" and rows["hermite5"]["duration"] == api.duration
    # simulated on the model: the report of the same trajectory verified on the model directly
    rep = sim.verify(api, HOME, model=ARM, joint_names=XYX_JOINTS, site="pinch", keyframe="home")
    assert rows["hermite5"]["peak_orientation_error_deg"] == pytest.approx(rep.peak_orientation_error_deg,
                                                                           rel=1e-9)


def test_the_examples_run_end_to_end(tmp_path, capsys):
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "examples"
    for name in ("08_wrist_on_an_arm", "07_own_mujoco_model"):
        spec = importlib.util.spec_from_file_location(name, root / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        assert (module.main(tmp_path / name) if name == "08_wrist_on_an_arm" else module.main()) == 0
    text = capsys.readouterr().out
    assert "proper_euler wrist" in text and "verify: PASS" in text and "held at keyframe 'home'" in text
    report = json.loads((tmp_path / "08_wrist_on_an_arm" / "verify.json").read_text())
    assert report["passed"] and report["peak_orientation_error_deg"] < 1.0


def test_plan_imports_mujoco_only_with_model(tmp_path):
    import subprocess
    import sys

    xml, wp = _arm_and_waypoints(tmp_path, 2)
    probe = ("import sys; from trajgen.app.cli import main; rc = main(sys.argv[1:]); "
             "print(rc, 'mujoco' in sys.modules)")
    base = [sys.executable, "-c", probe, "plan", str(wp), "--rate", "200", "-o", str(tmp_path / "t.csv")]
    model = ["--model", str(xml), "--joints", ",".join(XYX_JOINTS), "--site", "pinch", "--keyframe", "0"]
    outputs = [subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.split()
               for cmd in (base + ["--wrist", str(trajgen.config_path("wrist.yaml"))], base + model)]
    assert outputs == [["0", "False"], ["0", "True"]]


def test_verify_drives_geared_servos_in_their_own_units():
    """An actuator's length is gear·q: it gets gear·q and gear·q̇ as setpoints and τ/gear as feed-forward."""
    from trajgen.robot import trajectory_from_joints

    xml = wrist_xml(axes=[(0, 0, 1), (0, 1, 0), (1, 0, 0)])
    geared = xml.replace('<pid joint="j1" input="pos vel ff" kp="60" kv="0.9"/>',
                         '<pid joint="j1" gear="2" input="pos vel ff" kp="15" kv="0.225"/>')  # same joint gains
    assert geared != xml
    t = np.arange(0, 2.0 + 1e-12, 1 / 500)
    w = 2 * np.pi / 2.0
    j = np.column_stack([0.6 * np.sin(w * t), 0.4 * np.sin(w * t) ** 2, -0.5 * np.sin(w * t)])
    jd = np.column_stack([0.6 * w * np.cos(w * t), 0.4 * w * np.sin(2 * w * t), -0.5 * w * np.cos(w * t)])
    jdd = np.column_stack([-0.6 * w * w * np.sin(w * t), 0.8 * w * w * np.cos(2 * w * t), 0.5 * w * w * np.sin(w * t)])
    errors = []
    for text in (xml, geared):
        m = mujoco.MjModel.from_xml_string(text)
        wrist = sim.wrist_from_mujoco(m, ["j0", "j1", "j2"], "tool")
        r = sim.verify(trajectory_from_joints(wrist, t, j, jd, jdd), wrist, model=m, joint_names=["j0", "j1", "j2"])
        errors.append(r.peak_orientation_error_deg)
        assert r.actuators[1]["gear"] == (2.0 if text is geared else 1.0)
    assert errors[0] < 1.0 and errors[1] == pytest.approx(errors[0], rel=1e-6)   # same joint-space servo
