"""The MuJoCo wrist: smooth paths pass, steps and singular paths do not, user models, the CLI, the pictures.

Trajectories are analytic joint motions mapped through the exact kinematics (q = FK(j), ω = J q̇,
α = J q̈ + J̇ q̇), so they need no planner.
"""

from __future__ import annotations

import os

if "DISPLAY" not in os.environ:  # headless GL must be chosen before mujoco is imported
    os.environ.setdefault("MUJOCO_GL", "egl")

import json
import math

import mujoco
import numpy as np
import pytest

import sim
from sim.mujoco_wrist import wrist_from_mujoco
from sim.verify import geodesic_deg
from trajgen.app.cli import main
from trajgen.errors import InputError, UnreachableError
from trajgen.robot.kinematics import forward_kinematics, trajectory_from_joints
from trajgen.robot.wrist import load_wrist
from trajgen.samples.trajectory import Trajectory

WRIST = load_wrist()
PARAMS = sim.load_sim_params()


def smooth_joints(T=4.0, rate=500.0, amp_deg=(60.0, 40.0, 70.0)):
    """j1 = A1 sin(Ωt), j2 = A2 sin²(Ωt), j3 = A3 sin(2Ωt) sin(Ωt/2), Ω = 2π/T, with exact derivatives.
    Peak joint speeds ≈ (1.6, 1.1, 3.8) rad/s, below the 4 rad/s planning limit."""
    t = np.arange(0.0, T + 1e-12, 1.0 / rate)
    W = 2 * np.pi / T
    a1, a2, a3 = np.radians(amp_deg)
    s, c = np.sin(W * t), np.cos(W * t)
    s2, c2 = np.sin(2 * W * t), np.cos(2 * W * t)
    sh, ch = np.sin(W * t / 2), np.cos(W * t / 2)
    j = np.column_stack([a1 * s, a2 * s * s, a3 * s2 * sh])
    jd = np.column_stack([a1 * W * c, a2 * W * s2, a3 * (2 * W * c2 * sh + 0.5 * W * s2 * ch)])
    jdd = np.column_stack([-a1 * W * W * s, 2 * a2 * W * W * c2,
                           a3 * W * W * (-4 * s2 * sh + 2 * c2 * ch - 0.25 * s2 * sh)])
    return t, j, jd, jdd


def bare(traj: Trajectory) -> Trajectory:
    """The orientation columns only, as a planner without a wrist would write them."""
    return Trajectory(t=traj.t, q=traj.q, omega=traj.omega, alpha=traj.alpha)


@pytest.fixture(scope="module")
def smooth():
    return bare(trajectory_from_joints(WRIST, *smooth_joints()))


@pytest.fixture(scope="module")
def smooth_report(smooth):
    return sim.verify(smooth, WRIST)


def with_step(traj: Trajectory, deg=20.0, at=2.0) -> Trajectory:
    from scipy.spatial.transform import Rotation

    q = traj.q.copy()
    k = traj.t >= at
    step = Rotation.from_rotvec(np.radians(deg) * np.array([0.0, 0.6, 0.8]))
    q[k] = (step * Rotation.from_quat(q[k], scalar_first=True)).as_quat(scalar_first=True)
    return Trajectory(t=traj.t, q=q, omega=traj.omega, alpha=traj.alpha)


def test_smooth_trajectory_passes_under_one_degree(smooth_report):
    r = smooth_report
    assert r.passed, r.reasons
    assert r.peak_orientation_error_deg < 1.0
    assert r.rms_orientation_error_deg <= r.peak_orientation_error_deg
    assert r.peak_torque_overall < PARAMS.max_torque and r.saturated_time == 0.0
    assert r.real_time_factor > 0
    # the report's error is the geodesic angle between its own arrays
    assert np.allclose(r.error_deg, geodesic_deg(r.q_cmd, r.q_sim))
    # the simulated tool orientation is what FK of the simulated joints says (MuJoCo = trajgen kinematics)
    assert np.max(geodesic_deg(forward_kinematics(WRIST, r.joints_sim), r.q_sim)) < 1e-9


def test_twenty_degree_step_fails_with_reasons(smooth):
    r = sim.verify(with_step(smooth), WRIST)
    assert not r.passed
    assert r.peak_orientation_error_deg > 15.0
    assert r.peak_orientation_error_time == pytest.approx(2.0, abs=0.01)
    text = " ".join(r.reasons)
    assert "orientation error" in text and "saturated" in text
    assert r.saturated_time > 0 and max(r.peak_torque) == pytest.approx(4.1, rel=1e-6)


def test_path_near_singularity_is_refused():
    t, j, jd, jdd = smooth_joints(amp_deg=(30.0, 87.0, 20.0))   # pitch peaks 3° from 90°, margin 5°
    with pytest.raises(UnreachableError, match="singularity"):
        sim.verify(bare(trajectory_from_joints(WRIST, t, j, jd, jdd)), WRIST)


OWN_MODEL = """
<mujoco model="someone_elses_wrist">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <body name="mount" pos="0.1 0 0.3" quat="0.9238795 0 0.3826834 0">
      <geom type="box" size=".02 .02 .02" mass="0.3"/>
      <body name="l1" pos="0 0 0.05">
        <joint name="shoulder_roll" type="hinge" axis="1 0 0" range="-3.5 3.5"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.05" size="0.01" mass="0.15"/>
        <body name="l2" pos="0 0 0.05">
          <joint name="elbow_turn" type="hinge" axis="0 0 1" range="-1.7 1.7"/>
          <geom type="capsule" fromto="0 0 0 0 0.05 0" size="0.01" mass="0.12"/>
          <body name="l3" pos="0 0.05 0" quat="0.7071068 0.7071068 0 0">
            <joint name="flange" type="hinge" axis="0 0 1" range="-3.5 3.5" armature="0.002"/>
            <geom type="cylinder" size="0.015 0.01" mass="0.08"/>
            <site name="ee" pos="0 0 0.02" quat="0.8 0 0.6 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <pid joint="shoulder_roll" input="pos vel ff" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
    <pid joint="elbow_turn" input="pos vel" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
    <pid joint="flange" input="pos vel" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
  </actuator>
</mujoco>
"""
OWN_JOINTS = ["shoulder_roll", "elbow_turn", "flange"]


def test_users_own_model_with_its_joint_and_site_names():
    m = mujoco.MjModel.from_xml_string(OWN_MODEL)
    w = wrist_from_mujoco(m, OWN_JOINTS, "ee")
    # the derived kinematics are MuJoCo's own (rotated mount, rotated last body, rotated site)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(5)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "ee")
    for j in rng.uniform(-1.5, 1.5, size=(10, 3)):
        d.qpos[:] = j
        mujoco.mj_kinematics(m, d)
        assert geodesic_deg(d.site_xquat[sid][None], forward_kinematics(w, j))[0] < 1e-9
    t, j, jd, jdd = smooth_joints(T=3.0, amp_deg=(50.0, 35.0, 60.0))
    traj = bare(trajectory_from_joints(w, t, j, jd, jdd))
    r = sim.verify(traj, model=m, joint_names=OWN_JOINTS, site="ee")
    assert r.joint_names == OWN_JOINTS
    assert r.peak_orientation_error_deg < 1.0, r.reasons
    assert np.max(np.abs(r.joints_cmd - j)) < 1e-9          # annotate found the same joint path
    with pytest.raises(InputError, match="no joint 'wrist_1'"):
        sim.verify(traj, model=m, joint_names=["wrist_1", "elbow_turn", "flange"], site="ee")
    with pytest.raises(InputError, match="no site 'tool'"):
        sim.verify(traj, model=m, joint_names=OWN_JOINTS)


# ------------------------------------------------------------------------------------------ CLI
def test_cli_exit_codes_and_json(tmp_path, smooth):
    good = tmp_path / "good.csv"
    smooth.save(good)
    step = tmp_path / "step.npz"
    with_step(smooth).save(step)
    out = tmp_path / "report.json"
    assert main(["verify", str(good), "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    for key in ("passed", "peak_orientation_error_deg", "rms_orientation_error_deg", "peak_torque",
                "peak_joint_velocity", "reasons", "real_time_factor", "saturated_time", "limits"):
        assert key in rep
    assert rep["passed"] is True and rep["peak_orientation_error_deg"] < 1.0 and len(rep["peak_torque"]) == 3

    out1 = tmp_path / "step.json"
    assert main(["verify", str(step), "--json", str(out1)]) == 1
    assert json.loads(out1.read_text())["passed"] is False

    # exit 2: nothing written
    t, j, jd, jdd = smooth_joints(T=2.0, amp_deg=(30.0, 88.0, 20.0))
    singular = tmp_path / "singular.csv"
    bare(trajectory_from_joints(WRIST, t, j, jd, jdd)).save(singular)
    out2 = tmp_path / "never.json"
    assert main(["verify", str(singular), "--json", str(out2)]) == 2
    assert main(["verify", str(tmp_path / "missing.csv"), "--json", str(out2)]) == 2
    assert main(["verify", str(good), "--json", str(tmp_path / "no_dir" / "r.json")]) == 2
    assert main(["verify", str(good), "--json", str(tmp_path / "r.txt")]) == 2
    assert main(["verify", str(good), "--wrist", str(tmp_path / "nowrist.yaml"), "--json", str(out2)]) == 2
    assert not out2.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.csv", "report.json", "singular.csv",
                                                          "step.json", "step.npz"]


def test_cli_viewer_without_display_is_one_line(tmp_path, smooth, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    path = tmp_path / "good.csv"
    smooth.save(path)
    assert main(["verify", str(path), "--viewer"]) == 2  # refused before the simulation runs
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--viewer needs a display" in err[0]


# ------------------------------------------------------------------------------------------ pictures
def test_plot_tracking_writes_png(tmp_path, smooth_report):
    from sim.render import plot_tracking

    path = plot_tracking(smooth_report, tmp_path / "track.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_render_video_writes_mp4(tmp_path):
    from sim.render import gl_available, render_video

    ok, why = gl_available()
    if not ok:
        pytest.skip(f"rendering needs an OpenGL backend: {why} "
                    "(apt-get install -y libegl1 libgl1-mesa-dri libopengl0 libosmesa6)")
    import imageio.v2 as imageio

    t, j, jd, jdd = smooth_joints(T=1.0, rate=100.0)
    path = render_video(trajectory_from_joints(WRIST, t, j, jd, jdd), WRIST, tmp_path / "wrist.mp4", fps=10,
                        width=160, height=120)
    frames = imageio.mimread(path)
    assert len(frames) == 11 and frames[0].shape == (120, 160, 3)
    assert np.std(frames[0]) > 1.0        # not a blank image
    assert not math.isclose(float(np.abs(frames[0].astype(float) - frames[5]).mean()), 0.0)


# ------------------------------------------------------------------------------------------ compare
def _waypoints():
    from scipy.spatial.transform import Rotation

    rv = np.radians([[0, 0, 0], [30, 10, 0], [20, 40, 10], [-10, 30, 40], [0, -20, 20], [0, 0, 0]])
    return Rotation.from_rotvec(rv).as_quat(scalar_first=True)


def test_scipy_baselines_are_world_frame_and_consistent():
    """ω of the scipy baselines is the world-frame rate of their own q: q̇ = ½ ω ⊗ q, checked by central
    differences of q (test only; step 1 ms, error O(h²·|q⃛|) ≲ 1e-5)."""
    from sim.compare import rotation_spline_trajectory, slerp_trajectory

    q, times = _waypoints(), np.array([0.0, 0.6, 1.1, 1.9, 2.4, 3.0])
    for build in (rotation_spline_trajectory, slerp_trajectory):
        tr = build(q, times, 1000.0)
        assert tr.t[-1] == pytest.approx(3.0) and np.allclose(np.linalg.norm(tr.q, axis=1), 1.0)
        qq = tr.q.copy()
        for k in range(1, len(qq)):          # one hemisphere for differencing
            if qq[k] @ qq[k - 1] < 0:
                qq[k] = -qq[k]
        dq = (qq[2:] - qq[:-2]) / 2e-3
        conj = qq[1:-1] * np.array([1, -1, -1, -1])
        w = 2 * (dq[:, :1] * conj[:, 1:] + conj[:, :1] * dq[:, 1:] + np.cross(dq[:, 1:], conj[:, 1:]))
        inside = np.all(np.abs(tr.t[1:-1, None] - times[None, :]) > 2e-3, axis=1)
        assert np.max(np.abs(w[inside] - tr.omega[1:-1][inside])) < 1e-4
    assert np.max(np.abs(tr.alpha[np.all(np.abs(tr.t[:, None] - times) > 2e-3, axis=1)])) == 0.0


def test_compare_five_methods(tmp_path):
    from sim.compare import compare, format_table, plot_comparison

    res = compare(_waypoints(), rate=500.0, wrist=WRIST, max_angular_velocity=2.0, max_angular_acceleration=10.0)
    rows = {r["method"]: r for r in res.rows}
    assert list(rows) == ["hermite5", "paper", "rotation_spline", "slerp", "bounded"]
    # the bounded row is timed on its own path, within its bound of the polygon
    b = rows.pop("bounded")
    assert b["status"] == "ok" and b["peak_deviation"] <= b["limits"]["max_deviation"] == pytest.approx(np.radians(2.0))
    h = rows["hermite5"]
    assert h["status"] == "ok" and h["passed"] and h["peak_orientation_error_deg"] < 1.0
    s = rows["slerp"]
    # slerp's velocity jumps: the command jerk and the joint torques are far higher than the C² spline's
    assert s["peak_angular_jerk"] > 100 * h["peak_angular_jerk"] and s["peak_torque"] > 5 * h["peak_torque"]
    assert all(r["duration"] == pytest.approx(h["duration"]) for r in rows.values() if r["status"] == "ok")
    assert "hermite5" in format_table(res)
    plot_comparison(res, tmp_path / "cmp.png")
    assert (tmp_path / "cmp.png").read_bytes()[:4] == b"\x89PNG"
    json.dumps(res.to_json())


def test_compare_cli(tmp_path):
    import yaml

    path = tmp_path / "wp.yaml"
    path.write_text(yaml.safe_dump({"waypoints": [{"quat": [float(x) for x in q]} for q in _waypoints()],
                                    "limits": {"max_angular_velocity": 2.0, "max_angular_acceleration": 10.0}}))
    out = tmp_path / "cmp.json"
    code = main(["compare", str(path), "--json", str(out), "--figure", str(tmp_path / "cmp.png")])
    assert code == 0
    assert json.loads(out.read_text())["methods"][0]["method"] == "hermite5"
    assert main(["compare", str(path), "--json", str(tmp_path / "nodir" / "x.json")]) == 2


# ------------------------------------------------------------------------------------------ sim config
def test_simulation_section_belongs_to_sim(tmp_path):
    """The planner's loader leaves `simulation:` alone; sim's loader reads and checks it."""
    from trajgen.io.configs import config_path

    text = config_path("wrist.yaml").read_text()
    assert PARAMS.kp.tolist() == [60.0] * 3 and PARAMS.tool_pos.tolist() == [0.05, 0, 0]
    assert PARAMS.link_mass.tolist() == [0.25, 0.20, 0.10] and PARAMS.timestep == 0.001
    assert sim.SimParams().link_mass.tolist() == PARAMS.link_mass.tolist()   # defaults = shipped values
    bad = tmp_path / "w.yaml"
    bad.write_text(text.replace("kp: 60.0", "kp: -1"))
    assert load_wrist(bad).joint_names == WRIST.joint_names
    with pytest.raises(InputError, match=r"simulation.*kp must be positive"):
        sim.load_sim_params(bad)
    bad.write_text(text.replace("  servo:", "  servo:\n    kd_nm_rad: 1.0"))
    with pytest.raises(InputError, match=r"simulation\.servo: unknown key 'kd_nm_rad'"):
        sim.load_sim_params(bad)
    # a wrist read from a file takes that file's simulation section
    bad.write_text(text.replace("kp: 60.0", "kp: 45.0"))
    assert sim.sim_params_for(load_wrist(bad)).kp.tolist() == [45.0] * 3


def test_a_proper_euler_wrist_yaml_is_simulated_as_written(tmp_path):
    """The model sim builds from an x–y–x wrist YAML follows a smooth path with the middle joint kept bent."""
    from trajgen.io.configs import config_path

    text = config_path("wrist.yaml").read_text().replace("family: tait_bryan", "family: proper_euler")
    text = text.replace("axis: [0, 0, 1]", "axis: [1, 0, 0]").replace("axis: [0, 1, 0]", "axis: [0, 1, 0]\n    home_deg: -30")
    path = tmp_path / "rpr.yaml"
    path.write_text(text)
    w = load_wrist(path)
    t, j, jd, jdd = smooth_joints(T=3.0, amp_deg=(50.0, 20.0, 60.0))
    j[:, 1] -= np.radians(30)                      # wrist_angle in [−50°, −30°]: ≥ 30° from its singularity
    r = sim.verify(bare(trajectory_from_joints(w, t, j, jd, jdd)), w)
    assert r.passed, r.reasons
    assert np.max(np.abs(r.joints_cmd - j)) <= 1e-12       # IK found the path from the bent home
    assert np.max(geodesic_deg(forward_kinematics(w, r.joints_sim), r.q_sim)) < 1e-9


def _one_error_line(capsys, command: str = "verify") -> str:
    err = capsys.readouterr().err.strip("\n").splitlines()
    assert len(err) == 1 and err[0].startswith(f"trajgen {command}: error: ") and "Traceback" not in err[0], err
    return err[0]


def test_a_physics_step_too_small_for_one_mj_step_call_is_refused_up_front(tmp_path, capsys, monkeypatch):
    """timestep 1e-12 s makes a 5 ms control period 5·10⁹ physics steps, more than mj_step's int nstep takes:
    refused before stepping, with the bounds that would fit, not MuJoCo's TypeError."""
    import importlib

    from trajgen.io.configs import config_path

    wrist_yaml = tmp_path / "wrist.yaml"
    wrist_yaml.write_text(config_path("wrist.yaml").read_text().replace("timestep: 0.001", "timestep: 1e-12"))
    traj = bare(trajectory_from_joints(WRIST, *smooth_joints(T=0.5, rate=200.0)))
    monkeypatch.setattr(importlib.import_module("sim.verify"), "step",
                        lambda *a, **k: pytest.fail("stepped before the check"))
    w = load_wrist(wrist_yaml)
    with pytest.raises(InputError, match=r"control interval at sample 0 \(0\.005 s\) needs 5e\+09 physics steps of "
                                         r"1e-12 s \(5e\+11 in the run\), more than the 2147483647 one MuJoCo mj_step "
                                         r"call takes; at this physics step an interval may be at most 0\.00215 s, "
                                         r"and for these intervals the physics step must be 2\.4e-12 s or more: "
                                         r"resample the trajectory, or raise the physics step "
                                         r"\(simulation\.timestep in .*wrist\.yaml\)"):
        sim.verify(traj, w)
    path = tmp_path / "t.csv"
    traj.save(path)
    assert main(["verify", str(path), "--wrist", str(wrist_yaml), "--json", str(tmp_path / "r.json")]) == 2
    assert "2147483647" in _one_error_line(capsys)
    assert not (tmp_path / "r.json").exists()


def test_a_control_interval_of_1e300_s_is_one_line_without_warnings(tmp_path, capsys):
    """t = 0, 1e300: no RuntimeWarning from the step count, and not 'shorter than the physics step'."""
    import warnings

    path = tmp_path / "huge.csv"
    path.write_text("t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z\n"
                    "0,1,0,0,0,0,0,0,0,0,0\n1e300,1,0,0,0,0,0,0,0,0,0\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["verify", str(path)]) == 2
    line = _one_error_line(capsys)
    assert "control interval at sample 0 (1e+300 s) needs 1e+303 physics steps" in line
    assert "at this physics step an interval may be at most 2.15e+06 s" in line


def test_link_inertia_breaking_the_triangle_inequality_names_the_link(tmp_path, capsys):
    from sim.model import build_model
    from trajgen.io.configs import config_path

    wrist_yaml = tmp_path / "wrist.yaml"
    wrist_yaml.write_text(config_path("wrist.yaml").read_text().replace(
        "inertia: [1.2e-4, 1.2e-4, 0.8e-4]", "inertia: [1.0e-4, 3.0e-4, 1.0e-4]"))
    w = load_wrist(wrist_yaml)
    with pytest.raises(InputError, match=r"wrist\.yaml: link pitch_link \(joint 'pitch', simulation\.links\[1\]\) "
                                         r"has inertia \[0\.0001, 0\.0003, 0\.0001\] kg·m², which breaks the "
                                         r"triangle inequality: 0\.0003 is more than the other two moments together"):
        build_model(w, sim.sim_params_for(w))
    traj = tmp_path / "t.csv"
    bare(trajectory_from_joints(WRIST, *smooth_joints(T=0.5))).save(traj)
    assert main(["verify", str(traj), "--wrist", str(wrist_yaml)]) == 2
    assert "link pitch_link" in _one_error_line(capsys)
    # equality is a body MuJoCo takes (a thin rod or plate): the check is MuJoCo's, exactly
    wrist_yaml.write_text(config_path("wrist.yaml").read_text().replace(
        "inertia: [1.2e-4, 1.2e-4, 0.8e-4]", "inertia: [1.0e-4, 2.0e-4, 1.0e-4]"))
    w = load_wrist(wrist_yaml)
    build_model(w, sim.sim_params_for(w))


def test_model_errors_are_mujocos_whole_message_on_one_line(tmp_path, capsys):
    traj = tmp_path / "t.csv"
    bare(trajectory_from_joints(WRIST, *smooth_joints(T=0.5))).save(traj)
    broken = tmp_path / "broken.xml"
    broken.write_text('<mujoco><worldbody><body><joint name="a" type="hinge"/><geom size="0.1"/></body></worldbody>')
    assert main(["verify", str(traj), "--model", str(broken), "--joints", "a,b,c", "--site", "tip"]) == 2
    line = _one_error_line(capsys)
    assert line.endswith(f"cannot load MuJoCo model {broken}: XML parse error 15: Error=XML_ERROR_PARSING "
                         "ErrorID=15 (0xf) Line number=1"), line
    assert main(["verify", str(traj), "--model", str(tmp_path), "--joints", "a,b,c", "--site", "tip"]) == 2
    assert _one_error_line(capsys).endswith(f"MuJoCo model {tmp_path} is a folder, not a model file: give the path "
                                            "of an MJCF (.xml) file")
    with pytest.raises(InputError, match="is a folder, not a model file"):
        sim.verify(Trajectory.load(traj), model=tmp_path, joint_names=["a", "b", "c"], site="tip")
    with pytest.raises(InputError, match=r"XML parse error 15: Error=XML_ERROR_PARSING ErrorID=15 \(0xf\) Line"):
        sim.verify(Trajectory.load(traj), model=broken.read_text(), joint_names=["a", "b", "c"], site="tip")
