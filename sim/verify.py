"""Run a trajectory through the MuJoCo wrist and judge it: tracking error, torque, speed, saturation.

The run starts from the keyframe (or the model's default state) with the wrist joints at the first sample;
every actuator not on a wrist joint is held at the keyframe's control (zero without a keyframe). Each wrist
joint is driven through the model's own actuators, whatever inputs they take (``actuator_ctrlspec``): the
joint angle to a position input, the joint rate to a velocity input (velocity feed-forward), the acceleration
feed-forward torque :math:`\\tau_\\text{ff} = \\operatorname{diag}(M(0))\\,\\ddot q_\\text{cmd}` to an ``ff`` input
(if enabled; :math:`M(0)` is the joint-space inertia at home — wrist joints at 0, the rest at the keyframe —
including the armature: a constant per-joint inertia, like a Dynamixel's acceleration feed-forward gain).
Commands reach the servos as a servo bus delivers them: sample ``k`` is held from :math:`t_k` to
:math:`t_{k+1}` (zero-order hold) while MuJoCo advances ``round(t_{k+1}/h) − round(t_k/h)`` physics steps of
``h`` (1 ms) in one ``mj_step(nstep=…)`` call. The state is read once per command, after ``mj_kinematics`` so
that ``site_xquat`` belongs to the same instant as ``qpos``; the actuator forces read are those of the last
physics step of the interval.

Tracking error is the geodesic angle between commanded and simulated tool orientation,
:math:`\\theta = 2\\operatorname{atan2}(\\lVert\\operatorname{vec}(q_c^{*} \\otimes q_s)\\rVert,
|\\operatorname{scalar}(q_c^{*} \\otimes q_s)|)`. A run passes when the maximum error, the peak torque, the
peak joint speed and the saturated time fraction are all within the thresholds of :class:`sim.params.SimParams`;
each failure adds one line to ``reasons``.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time

import numpy as np

from sim.mujoco_wrist import (
    FF,
    POS,
    VEL,
    actuators_on,
    describe_actuator,
    joint_ids,
    posed_data,
    servo_inputs,
    site_id,
    wrist_from_mujoco,
)
from sim.params import SimParams, sim_params_for
from trajgen import Trajectory
from trajgen.errors import InputError
from trajgen.geometry.quaternion import rotation_angle
from trajgen.robot import Wrist, annotate, forward_kinematics, load_wrist, singularity_distance


@dataclasses.dataclass
class VerifyReport:
    """Outcome of :func:`verify`; scalars in SI (angles in degrees where the name says ``_deg``)."""

    passed: bool
    reasons: list[str]
    peak_orientation_error_deg: float
    rms_orientation_error_deg: float
    peak_orientation_error_time: float
    peak_torque: list[float]            # per joint
    peak_torque_overall: float
    peak_joint_velocity: list[float]     # per joint
    peak_joint_velocity_overall: float
    saturated_time: float
    saturated_fraction: float
    limits: dict
    real_time_factor: float
    duration: float
    rate: float
    timestep: float
    joint_names: list[str]
    least_singularity_distance_deg: float | None
    #: the wrist's actuators (name, joint, inputs, kp, kv, forcerange) and the inputs fed to each
    actuators: list[dict] = dataclasses.field(default_factory=list)
    #: every other actuator of the model, held at its keyframe (or zero) control
    held: list[dict] = dataclasses.field(default_factory=list)
    keyframe: str | int | None = None
    # arrays for plotting, one row per command sample
    t: np.ndarray = dataclasses.field(repr=False, default=None)
    q_cmd: np.ndarray = dataclasses.field(repr=False, default=None)
    q_sim: np.ndarray = dataclasses.field(repr=False, default=None)
    joints_cmd: np.ndarray = dataclasses.field(repr=False, default=None)
    joints_sim: np.ndarray = dataclasses.field(repr=False, default=None)
    joint_velocity_sim: np.ndarray = dataclasses.field(repr=False, default=None)
    torque: np.ndarray = dataclasses.field(repr=False, default=None)
    error_deg: np.ndarray = dataclasses.field(repr=False, default=None)

    def to_json(self) -> dict:
        """The scalar fields as a JSON-ready dict (arrays left out)."""
        keys = ("passed", "reasons", "peak_orientation_error_deg", "rms_orientation_error_deg",
                "peak_orientation_error_time", "peak_torque", "peak_torque_overall", "peak_joint_velocity",
                "peak_joint_velocity_overall", "saturated_time", "saturated_fraction", "limits",
                "real_time_factor", "duration", "rate", "timestep", "joint_names",
                "least_singularity_distance_deg", "actuators", "held", "keyframe")
        return {k: getattr(self, k) for k in keys}


def geodesic_deg(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Angle (deg) of the rotation taking ``qa`` to ``qb``, both (N, 4) scalar-first."""
    return np.degrees(rotation_angle(qa, qb))


def _load_model(model):
    import mujoco

    if isinstance(model, mujoco.MjModel):
        return model
    try:
        from pathlib import Path

        path = Path(model)
        if path.is_file():
            return mujoco.MjModel.from_xml_path(str(path))
        if str(model).lstrip().startswith("<"):
            return mujoco.MjModel.from_xml_string(str(model))
    except (ValueError, OSError) as exc:
        raise InputError(f"cannot load MuJoCo model: {str(exc).splitlines()[0]}") from None
    raise InputError(f"MuJoCo model {str(model)[:60]!r} is neither an MjModel, an XML file nor XML text")


def verify(trajectory: Trajectory, wrist: Wrist | None = None, *, params: SimParams | None = None, model=None,
           joint_names=None, site=None, keyframe=None, progress: bool = False) -> VerifyReport:
    """Simulate ``trajectory`` on the wrist and return a :class:`VerifyReport`.

    Without ``model`` the wrist is built by :func:`sim.model.build_model` from ``wrist`` (default: the shipped
    one) and ``params``. With ``model`` (an ``MjModel``, an XML path or XML text), ``joint_names`` (default: the
    wrist's) and the tool ``site`` (default ``"tool"``) the model's own bodies and actuators are used, the rest
    of the model posed and held by ``keyframe`` (name or index; default qpos0 and zero controls); the kinematics
    come from :func:`sim.wrist_from_mujoco` and the planning limits from ``wrist``. ``params``
    (default: :func:`sim.sim_params_for` the wrist) supplies the thresholds and, for a built wrist, the
    servos. Without joint columns the trajectory is annotated with :func:`trajgen.robot.kinematics.annotate` (raising
    :class:`~trajgen.errors.UnreachableError` when the wrist cannot follow it).
    """
    if len(trajectory) < 2:
        raise InputError("trajectory needs at least 2 samples to simulate")
    base = wrist if wrist is not None else load_wrist()
    params = params if params is not None else sim_params_for(base)
    if model is None:
        from sim.model import build_model

        given = [k for k, v in (("joint_names", joint_names), ("site", site), ("keyframe", keyframe)) if v is not None]
        if given:
            raise InputError(f"{given[0]} needs model=: the wrist built from its YAML has its own joints, "
                             "the site 'tool' and no keyframes")
        m, wrist, names, site = build_model(base, params), base, list(base.joint_names), "tool"
    else:
        m = _load_model(model)
        names = list(joint_names) if joint_names is not None else list(base.joint_names)
        site = site or "tool"
        wrist = wrist_from_mujoco(m, names, site, keyframe, defaults=base)
    trajectory = _with_joints(trajectory, wrist)
    run = simulate(m, trajectory, names, site, keyframe=keyframe,
                   acceleration_feedforward=params.acceleration_feedforward, progress=progress)
    return _judge(trajectory, wrist, params, run, names, keyframe)


#: joint columns whose orientation is farther than this from the trajectory's own were planned for another
#: wrist (or another pose of the model); exact kinematics agree to ~1e-12 rad
JOINTS_MATCH_RAD = 1e-6


def _with_joints(trajectory: Trajectory, wrist: Wrist) -> Trajectory:
    """The trajectory with joint columns for ``wrist``: its own if they reach its orientations on this wrist,
    else an InputError naming the first sample that does not; annotated when it has none."""
    if trajectory.has_joints and trajectory.joints.shape[1] != 3:
        raise InputError(f"trajectory has {trajectory.joints.shape[1]} joint columns, the wrist has 3")
    if not trajectory.has_joints or trajectory.joint_velocity is None or trajectory.joint_acceleration is None:
        return annotate(trajectory, wrist)
    off = rotation_angle(forward_kinematics(wrist, trajectory.joints), trajectory.q)
    if np.max(off) > JOINTS_MATCH_RAD:
        k = int(np.argmax(off > JOINTS_MATCH_RAD))
        raise InputError(f"the trajectory's joint columns at sample {k} reach an orientation "
                         f"{np.degrees(off[k]):.3g} deg from its quaternion on {wrist.source}: they were planned "
                         "for another wrist or keyframe; plan for this one, or pass the keyframe it was planned with")
    return trajectory


@dataclasses.dataclass
class Run:
    """Raw arrays of one simulation, one row per command sample."""

    t: np.ndarray
    q_sim: np.ndarray
    joints: np.ndarray
    joint_velocity: np.ndarray
    torque: np.ndarray
    saturated: np.ndarray           # (N,) bool: some wrist actuator at its force limit
    timestep: float
    wall_s: float
    actuators: list[dict]
    held: list[dict]
    stall_torque: list[float | None]


def command_table(m, trajectory: Trajectory, jids, base_ctrl: np.ndarray, inertia: np.ndarray):
    """Controls (N, nu): ``base_ctrl`` everywhere, the wrist actuators' inputs from the trajectory; and the
    report entries of the wrist actuators with the inputs fed."""
    cols = {POS: trajectory.joints, VEL: trajectory.joint_velocity, FF: trajectory.joint_acceleration * inertia}
    ctrl = np.tile(base_ctrl, (len(trajectory), 1))
    for k, pairs in enumerate(servo_inputs(m, jids)):
        for idx, bit, gear in pairs:
            ctrl[:, idx] = cols[bit][:, k] / gear if bit == FF else gear * cols[bit][:, k]
    fed = {"pos": "joint angle", "vel": "joint rate",
           "ff": "inertia × joint acceleration" if np.any(inertia) else "zero"}
    used = []
    for k, jid in enumerate(jids):
        for a in actuators_on(m, jid):
            entry = describe_actuator(m, a)
            entry["fed"] = {n: fed[n] for n in entry["inputs"]}
            if "ff" in entry["inputs"]:
                entry["ff_inertia"] = float(inertia[k])
            used.append(entry)
    return ctrl, used


def simulate(m, trajectory: Trajectory, joint_names, site: str, *, keyframe=None,
             acceleration_feedforward: bool = True, progress: bool = False) -> Run:
    """Run the joint commands of ``trajectory`` through model ``m`` (zero-order hold per control period)."""
    import mujoco

    jids = joint_ids(m, joint_names)
    sid = site_id(m, site)
    qadr = np.array([m.jnt_qposadr[j] for j in jids])
    vadr = np.array([m.jnt_dofadr[j] for j in jids])
    d = posed_data(m, keyframe)
    base_ctrl = d.ctrl.copy()
    inertia = np.zeros(3)
    if acceleration_feedforward:                 # constant joint inertia at home (wrist joints 0), with armature
        home = posed_data(m, keyframe)
        home.qpos[qadr] = 0.0
        mujoco.mj_forward(m, home)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, home, M)
        inertia = M[vadr, vadr]
    ctrl, used = command_table(m, trajectory, jids, base_ctrl, inertia)
    wrist_act = sorted({a for jid in jids for a in actuators_on(m, jid)})
    held = [dict(describe_actuator(m, a), ctrl=d.ctrl[m.actuator_ctrladr[a]:m.actuator_ctrladr[a]
                                                    + m.actuator_ctrlnum[a]].tolist())
            for a in range(m.nactuator) if a not in wrist_act]
    d.qpos[qadr] = trajectory.joints[0]
    d.qvel[vadr] = trajectory.joint_velocity[0]
    mujoco.mj_forward(m, d)

    h = float(m.opt.timestep)
    t = trajectory.t - trajectory.t[0]
    nsteps = np.diff(np.round(t / h).astype(np.int64))
    if np.any(nsteps < 1):
        k = int(np.argmax(nsteps < 1))
        raise InputError(f"control interval at sample {k} is shorter than the physics step {h:g} s: "
                         "resample the trajectory at a lower rate")
    N = len(trajectory)
    q_sim, qpos, qvel = np.empty((N, 4)), np.empty((N, m.nq)), np.empty((N, m.nv))
    qfrc, force = np.zeros((N, m.nv)), np.zeros((N, m.nactuator))
    q_sim[0], qpos[0], qvel[0] = d.site_xquat[sid], d.qpos, d.qvel
    show = progress and sys.stderr.isatty()
    wall0 = time.perf_counter()
    for k in range(N - 1):                     # the only per-command Python: set, step, read
        d.ctrl[:] = ctrl[k]
        mujoco.mj_step(m, d, nstep=int(nsteps[k]))
        mujoco.mj_kinematics(m, d)
        q_sim[k + 1], qpos[k + 1], qvel[k + 1] = d.site_xquat[sid], d.qpos, d.qvel
        qfrc[k], force[k] = d.qfrc_actuator, d.actuator_force
        if show and k % 2000 == 0:
            print(f"\rverify: {100 * k / (N - 1):5.1f}%", end="", file=sys.stderr, flush=True)
    wall = time.perf_counter() - wall0
    if show:
        print("\rverify: 100.0%", file=sys.stderr)
    qfrc[-1], force[-1] = qfrc[-2], force[-2]
    fr = m.actuator_forcerange[wrist_act]
    flim = m.actuator_forcelimited[wrist_act].astype(bool)
    f = force[:, wrist_act]
    sat = np.any(flim & ((f <= fr[:, 0] * (1 - 1e-9)) | (f >= fr[:, 1] * (1 - 1e-9))), axis=1)
    sat[-1] = False
    stall = [max((abs(float(x)) for a in actuators_on(m, jid) if m.actuator_forcelimited[a]
                  for x in m.actuator_forcerange[a]), default=None) for jid in jids]   # None: not clamped
    return Run(t=t, q_sim=q_sim, joints=qpos[:, qadr], joint_velocity=qvel[:, vadr], torque=qfrc[:, vadr],
               saturated=sat, timestep=h, wall_s=wall, actuators=used, held=held, stall_torque=stall)


def _judge(trajectory: Trajectory, wrist: Wrist, p: SimParams, run: Run, names, keyframe) -> VerifyReport:
    t = run.t
    min_sing = trajectory.info.get("least_singularity_distance_deg")
    if min_sing is None:
        min_sing = float(np.degrees(singularity_distance(wrist, trajectory.joints).min()))
    err = geodesic_deg(trajectory.q, run.q_sim)
    duration = float(t[-1])
    interval = np.append(np.diff(t), 0.0)
    saturated_time = float(np.sum(interval[run.saturated]))
    peak_tau = np.max(np.abs(run.torque), axis=0)
    peak_velocity = np.max(np.abs(run.joint_velocity), axis=0)
    kmax = int(np.argmax(err))
    limits = {"max_orientation_error_deg": p.max_orientation_error_deg,
              "max_torque": p.max_torque, "max_joint_velocity": p.max_joint_velocity,
              "max_saturated_fraction": p.max_saturated_fraction, "stall_torque": run.stall_torque,
              "singularity_margin_deg": math.degrees(wrist.singularity_margin)}
    reasons = []
    if err[kmax] > p.max_orientation_error_deg:
        reasons.append(f"orientation error {err[kmax]:.3g} deg at t = {t[kmax]:.3f} s exceeds "
                       f"{p.max_orientation_error_deg:g} deg")
    jt = int(np.argmax(peak_tau))
    if peak_tau[jt] > p.max_torque:
        reasons.append(f"torque {peak_tau[jt]:.3g} N·m on joint {names[jt]!r} exceeds the limit "
                       f"{p.max_torque:g} N·m")
    js = int(np.argmax(peak_velocity))
    if peak_velocity[js] > p.max_joint_velocity:
        reasons.append(f"joint velocity {peak_velocity[js]:.3g} rad/s on joint {names[js]!r} exceeds the limit "
                       f"{p.max_joint_velocity:g} rad/s")
    frac = saturated_time / duration if duration > 0 else 0.0
    if frac > p.max_saturated_fraction:
        reasons.append(f"torque saturated at the force limit for {saturated_time:.3g} s "
                       f"({100 * frac:.2g}% of the run, allowed {100 * p.max_saturated_fraction:.2g}%)")
    return VerifyReport(
        passed=not reasons, reasons=reasons,
        peak_orientation_error_deg=float(err[kmax]), rms_orientation_error_deg=float(np.sqrt(np.mean(err ** 2))),
        peak_orientation_error_time=float(t[kmax]),
        peak_torque=peak_tau.tolist(), peak_torque_overall=float(peak_tau.max()),
        peak_joint_velocity=peak_velocity.tolist(), peak_joint_velocity_overall=float(peak_velocity.max()),
        saturated_time=saturated_time, saturated_fraction=frac, limits=limits,
        real_time_factor=float(duration / run.wall_s) if run.wall_s > 0 else float("inf"),
        duration=duration, rate=trajectory.rate, timestep=run.timestep, joint_names=list(names),
        least_singularity_distance_deg=min_sing, actuators=run.actuators, held=run.held, keyframe=keyframe,
        t=t, q_cmd=trajectory.q.copy(), q_sim=run.q_sim, joints_cmd=trajectory.joints.copy(),
        joints_sim=run.joints, joint_velocity_sim=run.joint_velocity, torque=run.torque, error_deg=err)
