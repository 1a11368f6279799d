"""Run a trajectory through the MuJoCo wrist and judge it: tracking error, torque, speed, saturation.

Commands reach the servos as a servo bus delivers them: sample ``k`` (joint angle, rate and, if enabled,
acceleration feed-forward :math:`\\tau_\\text{ff} = \\operatorname{diag}(M(0))\\,\\ddot q_\\text{cmd}` with
:math:`M(0)` the joint-space inertia at home including the armature — a constant per-joint inertia, like a
Dynamixel's acceleration feed-forward gain) is held from :math:`t_k` to :math:`t_{k+1}` (zero-order hold) while
MuJoCo advances ``round(t_{k+1}/h) − round(t_k/h)`` physics steps of ``h`` (1 ms) in one ``mj_step(nstep=…)``
call. The state is read once per command, after ``mj_kinematics`` so that ``site_xquat`` belongs to the same
instant as ``qpos``; the actuator forces read are those of the last physics step of the interval.

Tracking error is the geodesic angle between commanded and simulated tool orientation,
:math:`\\theta = 2\\operatorname{atan2}(\\lVert\\operatorname{vec}(q_c^{*} \\otimes q_s)\\rVert,
|\\operatorname{scalar}(q_c^{*} \\otimes q_s)|)`. A run passes when the maximum error, the peak torque, the
peak joint speed and the saturated time fraction are all within the wrist's thresholds; each failure adds one
line to ``reasons``.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time

import numpy as np

from sim.mujoco_wrist import FF, POS, VEL, joint_ids, servo_inputs, site_id, wrist_from_mujoco
from trajgen.errors import InputError
from trajgen.geometry.quaternion import rotation_angle
from trajgen.io.trajectory import Trajectory
from trajgen.robot.wrist import Wrist, load_wrist


@dataclasses.dataclass
class VerifyReport:
    """Outcome of :func:`verify`; scalars in SI (angles in degrees where the name says ``_deg``)."""

    passed: bool
    reasons: list[str]
    max_orientation_error_deg: float
    rms_orientation_error_deg: float
    time_of_max_error_s: float
    peak_torque_nm: list[float]            # per joint
    peak_torque_overall_nm: float
    peak_joint_speed_rad_s: list[float]     # per joint
    peak_joint_speed_overall_rad_s: float
    saturated_time_s: float
    saturated_fraction: float
    limits: dict
    real_time_factor: float
    duration_s: float
    control_rate_hz: float
    timestep_s: float
    joint_names: list[str]
    min_singularity_distance_deg: float | None
    # arrays for plotting, one row per command sample
    t: np.ndarray = dataclasses.field(repr=False, default=None)
    q_cmd: np.ndarray = dataclasses.field(repr=False, default=None)
    q_sim: np.ndarray = dataclasses.field(repr=False, default=None)
    joints_cmd: np.ndarray = dataclasses.field(repr=False, default=None)
    joints_sim: np.ndarray = dataclasses.field(repr=False, default=None)
    joint_speed_sim: np.ndarray = dataclasses.field(repr=False, default=None)
    torque: np.ndarray = dataclasses.field(repr=False, default=None)
    error_deg: np.ndarray = dataclasses.field(repr=False, default=None)

    def to_json(self) -> dict:
        """The scalar fields as a JSON-ready dict (arrays left out)."""
        keys = ("passed", "reasons", "max_orientation_error_deg", "rms_orientation_error_deg",
                "time_of_max_error_s", "peak_torque_nm", "peak_torque_overall_nm", "peak_joint_speed_rad_s",
                "peak_joint_speed_overall_rad_s", "saturated_time_s", "saturated_fraction", "limits",
                "real_time_factor", "duration_s", "control_rate_hz", "timestep_s", "joint_names",
                "min_singularity_distance_deg")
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


def verify(trajectory: Trajectory, wrist: Wrist | None = None, *, model=None, joint_names=None, site=None,
           progress: bool = False) -> VerifyReport:
    """Simulate ``trajectory`` on the wrist (or on ``model``, an ``MjModel``/XML path, with ``joint_names``
    and the tool ``site``) and return a :class:`VerifyReport`.

    Without joint columns the trajectory is annotated with :func:`trajgen.robot.kinematics.annotate` (raising
    :class:`~trajgen.errors.UnreachableError` when the wrist cannot follow it); for a user model the
    kinematics come from :func:`sim.mujoco_wrist.wrist_from_mujoco`.
    """
    import mujoco

    from trajgen.robot.kinematics import annotate

    if len(trajectory) < 2:
        raise InputError("trajectory needs at least 2 samples to simulate")
    if model is None:
        from sim.model import build_model

        wrist = wrist if wrist is not None else load_wrist()
        m = build_model(wrist)
        names, site = list(wrist.joint_names), "tool"
    else:
        m = _load_model(model)
        base = wrist if wrist is not None else load_wrist()
        names = list(joint_names) if joint_names is not None else list(base.joint_names)
        site = site or "tool"
        wrist = wrist_from_mujoco(m, names, site, base=base)
    if trajectory.has_joints and trajectory.joints.shape[1] != 3:
        raise InputError(f"trajectory has {trajectory.joints.shape[1]} joint columns, the wrist has 3")
    if not trajectory.has_joints or trajectory.joint_vel is None or trajectory.joint_acc is None:
        trajectory = annotate(trajectory, wrist)
    min_sing = trajectory.info.get("min_singularity_distance_deg")
    if min_sing is None:
        from trajgen.robot.kinematics import singularity_distance

        min_sing = float(np.degrees(singularity_distance(wrist, trajectory.joints).min()))

    jids = joint_ids(m, names)
    sid = site_id(m, site)
    qadr = np.array([m.jnt_qposadr[j] for j in jids])
    vadr = np.array([m.jnt_dofadr[j] for j in jids])
    inputs = servo_inputs(m, jids)

    d = mujoco.MjData(m)
    mujoco.mj_resetData(m, d)
    d.qpos[qadr] = trajectory.joints[0]
    d.qvel[vadr] = trajectory.joint_vel[0]
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    d0 = mujoco.MjData(m)
    mujoco.mj_forward(m, d0)
    mujoco.mj_fullM(m, d0, M)
    inertia = M[vadr, vadr] if wrist.acceleration_feedforward else np.zeros(3)

    N = len(trajectory)
    ctrl = np.zeros((N, m.nu))
    cols = {POS: trajectory.joints, VEL: trajectory.joint_vel, FF: trajectory.joint_acc * inertia}
    for k, pairs in enumerate(inputs):
        for idx, bit in pairs:
            ctrl[:, idx] = cols[bit][:, k]
    h = float(m.opt.timestep)
    t = trajectory.t - trajectory.t[0]
    ticks = np.round(t / h).astype(np.int64)
    nsteps = np.diff(ticks)
    if np.any(nsteps < 1):
        k = int(np.argmax(nsteps < 1))
        raise InputError(f"control interval at sample {k} is shorter than the physics step {h:g} s: "
                         "resample the trajectory at a lower rate")

    aids = sorted({a for a in range(m.nactuator) if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
                   and int(m.actuator_trnid[a, 0]) in jids})
    q_sim = np.empty((N, 4))
    qpos = np.empty((N, m.nq))
    qvel = np.empty((N, m.nv))
    qfrc = np.zeros((N, m.nv))
    force = np.zeros((N, m.nactuator))
    q_sim[0] = d.site_xquat[sid]
    qpos[0], qvel[0] = d.qpos, d.qvel
    show = progress and sys.stderr.isatty()
    wall0 = time.perf_counter()
    for k in range(N - 1):                     # the only per-command Python: set, step, read
        d.ctrl[:] = ctrl[k]
        mujoco.mj_step(m, d, nstep=int(nsteps[k]))
        mujoco.mj_kinematics(m, d)
        q_sim[k + 1] = d.site_xquat[sid]
        qpos[k + 1] = d.qpos
        qvel[k + 1] = d.qvel
        qfrc[k] = d.qfrc_actuator
        force[k] = d.actuator_force
        if show and k % 2000 == 0:
            print(f"\rverify: {100 * k / (N - 1):5.1f}%", end="", file=sys.stderr, flush=True)
    wall = time.perf_counter() - wall0
    if show:
        print("\rverify: 100.0%", file=sys.stderr)
    qfrc[-1], force[-1] = qfrc[-2], force[-2]
    j_sim, v_sim, tau = qpos[:, qadr], qvel[:, vadr], qfrc[:, vadr]
    fr = m.actuator_forcerange[aids]
    flim = m.actuator_forcelimited[aids].astype(bool)
    f = force[:, aids]
    sat = np.any(flim & ((f <= fr[:, 0] * (1 - 1e-9)) | (f >= fr[:, 1] * (1 - 1e-9))), axis=1)
    sat[-1] = False

    err = geodesic_deg(trajectory.q, q_sim)
    duration = float(t[-1])
    interval = np.append(np.diff(t), 0.0)
    saturated_time = float(np.sum(interval[sat]))
    peak_tau = np.max(np.abs(tau), axis=0)
    peak_speed = np.max(np.abs(v_sim), axis=0)
    kmax = int(np.argmax(err))
    limits = {"max_orientation_error_deg": wrist.max_orientation_error_deg,
              "torque_limit_nm": wrist.torque_limit_nm, "speed_limit_rad_s": wrist.speed_limit_rad_s,
              "max_saturated_fraction": wrist.max_saturated_fraction,
              "stall_torque_nm": wrist.stall_torque.tolist(),
              "singularity_margin_deg": math.degrees(wrist.singularity_margin)}
    reasons = []
    if err[kmax] > wrist.max_orientation_error_deg:
        reasons.append(f"orientation error {err[kmax]:.3g} deg at t = {t[kmax]:.3f} s exceeds "
                       f"{wrist.max_orientation_error_deg:g} deg")
    jt = int(np.argmax(peak_tau))
    if peak_tau[jt] > wrist.torque_limit_nm:
        reasons.append(f"torque {peak_tau[jt]:.3g} N·m on joint {names[jt]!r} exceeds the limit "
                       f"{wrist.torque_limit_nm:g} N·m")
    js = int(np.argmax(peak_speed))
    if peak_speed[js] > wrist.speed_limit_rad_s:
        reasons.append(f"speed {peak_speed[js]:.3g} rad/s on joint {names[js]!r} exceeds the limit "
                       f"{wrist.speed_limit_rad_s:g} rad/s")
    frac = saturated_time / duration if duration > 0 else 0.0
    if frac > wrist.max_saturated_fraction:
        reasons.append(f"torque saturated at the stall torque for {saturated_time:.3g} s "
                       f"({100 * frac:.2g}% of the run, allowed {100 * wrist.max_saturated_fraction:.2g}%)")
    return VerifyReport(
        passed=not reasons, reasons=reasons,
        max_orientation_error_deg=float(err[kmax]), rms_orientation_error_deg=float(np.sqrt(np.mean(err ** 2))),
        time_of_max_error_s=float(t[kmax]),
        peak_torque_nm=peak_tau.tolist(), peak_torque_overall_nm=float(peak_tau.max()),
        peak_joint_speed_rad_s=peak_speed.tolist(), peak_joint_speed_overall_rad_s=float(peak_speed.max()),
        saturated_time_s=saturated_time, saturated_fraction=frac, limits=limits,
        real_time_factor=float(duration / wall) if wall > 0 else float("inf"),
        duration_s=duration, control_rate_hz=trajectory.rate, timestep_s=h, joint_names=names,
        min_singularity_distance_deg=min_sing,
        t=t, q_cmd=trajectory.q.copy(), q_sim=q_sim, joints_cmd=trajectory.joints.copy(), joints_sim=j_sim,
        joint_speed_sim=v_sim, torque=tau, error_deg=err)
