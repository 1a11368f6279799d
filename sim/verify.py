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

A verification is four stages, so that :func:`sim.verify_many` shares all but the stepping:
:func:`~sim.verify.setup` (model, joints, site, actuators, feed-forward inertia: the same for every trajectory),
:func:`~sim.verify.commands` (a trajectory's joint path, its controls per control period and the initial MuJoCo
state), :func:`~sim.verify.step` (the loop above on one ``MjData``) and :func:`~sim.verify.judge` (the report,
from the recorded states alone).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import sys
import time

import numpy as np

from sim.mujoco_wrist import (
    FF,
    POS,
    VEL,
    actuator_inputs,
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


def mujoco_message(exc: BaseException) -> str:
    """MuJoCo's whole error message on one line: its lines joined (an XML parse error puts the error's name and
    line number on the second line)."""
    text = " ".join(line.strip() for line in str(exc).splitlines() if line.strip())
    return text or type(exc).__name__


def _load_model(model):
    import mujoco

    if isinstance(model, mujoco.MjModel):
        return model
    try:
        from pathlib import Path

        if str(model).lstrip().startswith("<"):
            return mujoco.MjModel.from_xml_string(str(model))
        path = Path(model)
        if path.is_dir():
            raise InputError(f"MuJoCo model {model} is a folder, not a model file: give the path of an MJCF (.xml) "
                             "file")
        if path.is_file():
            return mujoco.MjModel.from_xml_path(str(path))
    except (ValueError, OSError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"cannot load MuJoCo model: {mujoco_message(exc)}") from None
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

    The stages are :func:`~sim.verify.setup` (the model side), :func:`~sim.verify.commands` (the controls and
    the initial state), :func:`~sim.verify.step` (MuJoCo) and :func:`~sim.verify.judge` (the report);
    :func:`sim.verify_many` runs the same first two and the last around MuJoCo's batched stepping.
    """
    s = setup(wrist, params=params, model=model, joint_names=joint_names, site=site, keyframe=keyframe)
    c = commands(s, trajectory)
    return judge(s, c, step(s, c, progress=progress))


@dataclasses.dataclass
class Setup:
    """The model side of a verification: the same for every trajectory run on it."""

    model: object                   # mujoco.MjModel
    wrist: Wrist                    # the simulated wrist's kinematics (a user's model's own)
    params: SimParams
    joint_names: list[str]
    site: str
    keyframe: str | int | None
    jids: list[int]
    sid: int
    qadr: np.ndarray                # wrist joints' qpos addresses
    vadr: np.ndarray                # and dof addresses
    base_ctrl: np.ndarray           # (nu,) the pose's controls: the keyframe's, or zero
    inertia: np.ndarray             # (3,) feed-forward inertia per joint; zero without acceleration feed-forward
    wrist_actuators: list[int]
    actuators: list[dict]           # report entries of the wrist actuators, with the inputs fed
    held: list[dict]                # report entries of every other actuator, with its held control
    stall_torque: list[float | None]
    #: where the physics step is set, for the error messages
    timestep_source: str = "the model's <option timestep>"


def setup(wrist: Wrist | None = None, *, params: SimParams | None = None, model=None, joint_names=None,
          site=None, keyframe=None) -> Setup:
    """The model, wrist, thresholds and actuators of a verification (the keywords of :func:`sim.verify`)."""
    import mujoco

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
    jids = joint_ids(m, names)
    qadr = np.array([m.jnt_qposadr[j] for j in jids])
    vadr = np.array([m.jnt_dofadr[j] for j in jids])
    d = posed_data(m, keyframe)
    inertia = np.zeros(3)
    if params.acceleration_feedforward:          # constant joint inertia at home (wrist joints 0), with armature
        home = posed_data(m, keyframe)
        home.qpos[qadr] = 0.0
        mujoco.mj_forward(m, home)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, home, M)
        inertia = M[vadr, vadr]
    servo_inputs(m, jids)                        # every wrist joint takes a position setpoint
    wrist_act = sorted({a for jid in jids for a in actuators_on(m, jid)})
    held = [dict(describe_actuator(m, a), ctrl=d.ctrl[m.actuator_ctrladr[a]:m.actuator_ctrladr[a]
                                                    + m.actuator_ctrlnum[a]].tolist())
            for a in range(m.nactuator) if a not in wrist_act]
    stall = [max((abs(float(x)) for a in actuators_on(m, jid) if m.actuator_forcelimited[a]
                  for x in m.actuator_forcerange[a]), default=None) for jid in jids]   # None: not clamped
    where = f"simulation.timestep in {params.source}" if model is None else "the model's <option timestep>"
    return Setup(model=m, wrist=wrist, params=params, joint_names=names, site=site, keyframe=keyframe, jids=jids,
                 sid=site_id(m, site), qadr=qadr, vadr=vadr, base_ctrl=d.ctrl.copy(), inertia=inertia,
                 wrist_actuators=wrist_act, actuators=fed_actuators(m, jids, inertia), held=held,
                 stall_torque=stall, timestep_source=where)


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
class Commands:
    """What one trajectory sends to the setup: the controls of each control period, held for its physics steps,
    and the state the run starts from."""

    trajectory: Trajectory          # with joint columns for the setup's wrist
    t: np.ndarray                   # (N,) sample times from 0
    ctrl: np.ndarray                # (N, nu): row k held from t_k to t_{k+1}
    nsteps: np.ndarray              # (N − 1,) physics steps of each control period
    state: np.ndarray               # the initial state, a mjSTATE_INTEGRATION vector (all MuJoCo steps from)

    @property
    def total_steps(self) -> int:
        return int(self.nsteps.sum())


def commands(s: Setup, trajectory: Trajectory) -> Commands:
    """The controls and the initial state of ``trajectory`` on setup ``s``: its joint path (annotated when it
    has none), from the keyframe pose with the wrist at the first sample and its joint rates."""
    import mujoco

    if len(trajectory) < 2:
        raise InputError("trajectory needs at least 2 samples to simulate")
    m = s.model
    trajectory = _with_joints(trajectory, s.wrist)
    h = float(m.opt.timestep)
    with np.errstate(over="ignore", invalid="ignore"):     # a span beyond float64 is refused by physics_steps
        t = trajectory.t - trajectory.t[0]
    nsteps = physics_steps(t, h, s.timestep_source)
    if np.any(nsteps < 1):
        k = int(np.argmax(nsteps < 1))
        raise InputError(f"control interval at sample {k} is shorter than the physics step {h:g} s: "
                         "resample the trajectory at a lower rate")
    d = posed_data(m, s.keyframe)
    d.qpos[s.qadr] = trajectory.joints[0]
    d.qvel[s.vadr] = trajectory.joint_velocity[0]
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state, spec)
    return Commands(trajectory=trajectory, t=t, ctrl=command_table(m, trajectory, s.jids, s.base_ctrl, s.inertia),
                    nsteps=nsteps, state=state)


#: physics steps one ``mj_step(nstep=…)`` call takes at most: its ``nstep`` is a C ``int``
MAX_STEPS_PER_CALL = 2 ** 31 - 1


def _up(x: float) -> float:
    """``x`` rounded up to two significant digits (a bound that still holds once printed)."""
    scale = 10.0 ** (math.floor(math.log10(x)) - 1)
    return math.ceil(x / scale * (1 - 1e-12)) * scale


def physics_steps(t: np.ndarray, h: float, where: str) -> np.ndarray:
    """(N − 1,) int64: ``round(t_{k+1}/h) − round(t_k/h)``, the physics steps of each control period of the
    sample times ``t`` (from 0) at the physics step ``h``; an InputError, before any stepping, when a period
    needs more than :data:`MAX_STEPS_PER_CALL` (or more than float64 holds), naming the physics step (set at
    ``where``) and the trajectory's intervals that would fit."""
    with np.errstate(over="ignore", invalid="ignore"):
        steps = np.diff(np.round(t / h))
    too_many = ~(steps <= MAX_STEPS_PER_CALL)             # NaN and inf included
    if not np.any(too_many):
        return steps.astype(np.int64)
    k = int(np.argmax(too_many))
    with np.errstate(over="ignore", invalid="ignore"):
        interval = np.diff(t)
    longest, shortest = float(interval.max()), float(interval.min())
    if not math.isfinite(longest):
        raise InputError(f"the trajectory's times from sample 0 to sample {k + 1} span more than float64 holds "
                         "(1.8e308 s): give the times in seconds, on a clock nearer the motion")
    need = _up(longest / MAX_STEPS_PER_CALL)              # the smallest physics step every period fits in
    with np.errstate(over="ignore"):
        total = float(np.sum(np.abs(steps)))
    at_most = f"at this physics step an interval may be at most {MAX_STEPS_PER_CALL * h:.3g} s"
    fits = (f"{at_most}, and for these intervals the physics step must be {need:.2g} s or more: resample the "
            f"trajectory, or raise the physics step ({where})" if need <= shortest else
            f"{at_most}, and its intervals run from {shortest:.3g} to {longest:.3g} s, too far apart for any one "
            "physics step: resample the trajectory at a steady rate")
    raise InputError(f"control interval at sample {k} ({interval[k]:.3g} s) needs {steps[k]:.3g} physics steps of "
                     f"{h:g} s ({total:.3g} in the run), more than the {MAX_STEPS_PER_CALL} one MuJoCo mj_step call "
                     f"takes; {fits}")


def command_table(m, trajectory: Trajectory, jids, base_ctrl: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """Controls (N, nu): ``base_ctrl`` everywhere, the wrist actuators' inputs from the trajectory."""
    cols = {POS: trajectory.joints, VEL: trajectory.joint_velocity, FF: trajectory.joint_acceleration * inertia}
    ctrl = np.tile(base_ctrl, (len(trajectory), 1))
    for k, pairs in enumerate(servo_inputs(m, jids)):
        for idx, bit, gear in pairs:
            ctrl[:, idx] = cols[bit][:, k] / gear if bit == FF else gear * cols[bit][:, k]
    return ctrl


def fed_actuators(m, jids, inertia: np.ndarray) -> list[dict]:
    """Report entries of the wrist actuators with the inputs :func:`command_table` feeds them."""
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
    return used


@dataclasses.dataclass
class Run:
    """What MuJoCo recorded, one row per command sample: the state after each control period's last physics
    step (row 0: the initial state), the tool orientation at that state, and the actuator forces of that last
    step (row k: period k; the last row repeats the one before)."""

    q_sim: np.ndarray               # (N, 4) site_xquat
    qpos: np.ndarray                # (N, nq)
    qvel: np.ndarray                # (N, nv)
    qfrc_actuator: np.ndarray       # (N, nv)
    actuator_force: np.ndarray      # (N, nactuator)
    wall_time: float                # of the stepping


def step(s: Setup, c: Commands, *, progress: bool = False) -> Run:
    """Run ``c`` on ``s.model`` with one ``MjData``, a control period per ``mj_step(nstep=…)`` call."""
    import mujoco

    m, sid = s.model, s.sid
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, c.state, mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(m, d)
    N = len(c.t)
    q_sim, qpos, qvel = np.empty((N, 4)), np.empty((N, m.nq)), np.empty((N, m.nv))
    qfrc, force = np.zeros((N, m.nv)), np.zeros((N, m.nactuator))
    q_sim[0], qpos[0], qvel[0] = d.site_xquat[sid], d.qpos, d.qvel
    show = progress and sys.stderr.isatty()
    wall0 = time.perf_counter()
    for k in range(N - 1):                     # the only per-command Python: set, step, read
        d.ctrl[:] = c.ctrl[k]
        mujoco.mj_step(m, d, nstep=int(c.nsteps[k]))
        mujoco.mj_kinematics(m, d)
        q_sim[k + 1], qpos[k + 1], qvel[k + 1] = d.site_xquat[sid], d.qpos, d.qvel
        qfrc[k], force[k] = d.qfrc_actuator, d.actuator_force
        if show and k % 2000 == 0:
            print(f"\rverify: {100 * k / (N - 1):5.1f}%", end="", file=sys.stderr, flush=True)
    wall = time.perf_counter() - wall0
    if show:
        print("\rverify: 100.0%", file=sys.stderr)
    qfrc[-1], force[-1] = qfrc[-2], force[-2]
    return Run(q_sim=q_sim, qpos=qpos, qvel=qvel, qfrc_actuator=qfrc, actuator_force=force, wall_time=wall)


def saturated(s: Setup, run: Run) -> np.ndarray:
    """(N,) bool: some wrist actuator at its force limit over the period starting at the sample."""
    m, act = s.model, s.wrist_actuators
    fr = m.actuator_forcerange[act]
    flim = m.actuator_forcelimited[act].astype(bool)
    f = run.actuator_force[:, act]
    sat = np.any(flim & ((f <= fr[:, 0] * (1 - 1e-9)) | (f >= fr[:, 1] * (1 - 1e-9))), axis=1)
    sat[-1] = False
    return sat


def clamped_setpoints(m, jids, ctrl: np.ndarray) -> list[str]:
    """A reason for each wrist actuator whose model clamps the position setpoints fed to it (``ctrllimited``,
    ``ctrlrange``): what runs is then not the trajectory, whatever the tracking error shows."""
    reasons = []
    for jid in jids:
        for a in actuators_on(m, jid):
            if not m.actuator_ctrllimited[a] or not actuator_inputs(m, a)[0] & POS:
                continue
            lo, hi = m.actuator_ctrlrange[a]
            fed = ctrl[:, m.actuator_ctrladr[a]]          # the position input comes first in the block
            out = (fed < lo) | (fed > hi)
            if out.any():
                name = describe_actuator(m, a)["name"]
                reasons.append(f"actuator {name!r} clamps its position setpoint to its ctrlrange [{lo:g}, {hi:g}] "
                               f"on {100 * out.mean():.2g}% of the samples (fed {fed.min():.4g} to {fed.max():.4g}): "
                               "widen the model's ctrlrange, or keep the joint inside it")
    return reasons


def judge(s: Setup, c: Commands, run: Run) -> VerifyReport:
    """The report of ``run``: the tracking error, torques, joint velocities and saturation against the thresholds,
    and any setpoint the model clamped (``clamped_setpoints``)."""
    trajectory, wrist, p, names, t = c.trajectory, s.wrist, s.params, s.joint_names, c.t
    torque, joint_velocity = run.qfrc_actuator[:, s.vadr], run.qvel[:, s.vadr]
    is_saturated = saturated(s, run)
    min_sing = trajectory.info.get("least_singularity_distance_deg")
    if min_sing is None:
        min_sing = float(np.degrees(singularity_distance(wrist, trajectory.joints).min()))
    err = geodesic_deg(trajectory.q, run.q_sim)
    duration = float(t[-1])
    interval = np.append(np.diff(t), 0.0)
    saturated_time = float(np.sum(interval[is_saturated]))
    peak_tau = np.max(np.abs(torque), axis=0)
    peak_velocity = np.max(np.abs(joint_velocity), axis=0)
    kmax = int(np.argmax(err))
    limits = {"max_orientation_error_deg": p.max_orientation_error_deg,
              "max_torque": p.max_torque, "max_joint_velocity": p.max_joint_velocity,
              "max_saturated_fraction": p.max_saturated_fraction, "stall_torque": s.stall_torque,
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
    reasons += clamped_setpoints(s.model, s.jids, c.ctrl)
    return VerifyReport(
        passed=not reasons, reasons=reasons,
        peak_orientation_error_deg=float(err[kmax]), rms_orientation_error_deg=float(np.sqrt(np.mean(err ** 2))),
        peak_orientation_error_time=float(t[kmax]),
        peak_torque=peak_tau.tolist(), peak_torque_overall=float(peak_tau.max()),
        peak_joint_velocity=peak_velocity.tolist(), peak_joint_velocity_overall=float(peak_velocity.max()),
        saturated_time=saturated_time, saturated_fraction=frac, limits=limits,
        real_time_factor=float(duration / run.wall_time) if run.wall_time > 0 else float("inf"),
        duration=duration, rate=trajectory.rate, timestep=float(s.model.opt.timestep), joint_names=list(names),
        least_singularity_distance_deg=min_sing, actuators=copy.deepcopy(s.actuators), held=copy.deepcopy(s.held),
        keyframe=s.keyframe, t=t, q_cmd=trajectory.q.copy(), q_sim=run.q_sim, joints_cmd=trajectory.joints.copy(),
        joints_sim=run.qpos[:, s.qadr], joint_velocity_sim=joint_velocity, torque=torque, error_deg=err)
