"""Many trajectories through one MuJoCo model: MuJoCo's batched stepping on every core, or Ray tasks.

:func:`verify_many` returns the reports :func:`sim.verify` returns one by one, equal in every field but the
``real_time_factor`` (a measurement of the machine: in a batch, the simulated time of the batch per wall
second of its stepping). It runs the stages of :func:`sim.verify` around MuJoCo's own batching:

1. :func:`sim.verify.setup` once, and :func:`sim.verify.commands` for every trajectory before anything is
   stepped, so that bad input anywhere raises (naming the trajectory) before the simulation;
2. ``mujoco.batch.Batch.rollout`` steps the simulations on ``threads`` native threads, the GIL released,
   the pool kept for the whole call. Each physics step gets the control of its control period, the value
   :func:`sim.verify.step` holds over that period's ``mj_step(nstep=…)``. The batch loads each simulation's
   ``mjSTATE_INTEGRATION`` row into an ``MjData``, steps it and saves the row back, and its results are
   bit-identical to a loop over one ``MjData`` per simulation at any thread count (MuJoCo's manual), so the
   states are those of the loop, bit for bit;
3. :func:`sim.verify.judge` writes each report from the recorded states.

What is recorded. After physics step :math:`i` the batch records the new state (``qpos``, ``qvel``) and the
fields computed during the step, at the state before it (``site_xquat``, ``qfrc_actuator``,
``actuator_force``, as ``mj_step`` leaves them). With :math:`e_k` the physics steps before sample :math:`k`,
sample :math:`k+1`'s state is the record of step :math:`e_{k+1}-1`, the forces of period :math:`k` are those
of the same step, and the tool orientation at sample :math:`k` is the ``site_xquat`` of step :math:`e_k`:
``mj_kinematics`` of that state, the same function on the same ``qpos`` as the loop's. So each simulation
runs one physics step past its last sample (its control: the last sample's).

Lengths. The trajectories are sorted longest first and run in chunks of at most :data:`CHUNK`; a chunk steps
in windows, each ending where the next simulation ends (or after :data:`WINDOW_BYTES` of records), and a
simulation leaves the batch when it ends: nothing steps past its end, nothing is padded, and the records
held at once stay bounded whatever the durations.

MuJoCo's batch stops a simulation whose warning counters rise, where ``mj_step`` goes on (and may reset
it); such a simulation, or one MuJoCo raises in, is run again by :func:`sim.verify.step`, so that its
report is still :func:`sim.verify`'s.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np

from sim.verify import Commands, Run, Setup, VerifyReport, commands, judge, setup, step
from trajgen import Trajectory
from trajgen.cores import usable_cores
from trajgen.errors import InputError, TrajgenError
from trajgen.robot import Wrist

#: simulations of one batch at most (a chunk); the longest trajectories run together
CHUNK = 64
#: bytes of controls and records one rollout call holds at most
WINDOW_BYTES = 32 * 2 ** 20
#: the fields recorded after every physics step
RECORD = ("qpos", "qvel", "qfrc_actuator", "actuator_force", "site_xquat")


def verify_many(trajectories: Sequence[Trajectory], wrist: Wrist | None = None, *, threads: int | None = None,
                ray: str | None = None, names: Sequence[str] | None = None,
                progress: Callable[[int], None] | None = None, **verify_options) -> list[VerifyReport]:
    """The :class:`~sim.verify.VerifyReport` of each trajectory, in order, as :func:`sim.verify` gives it.

    ``wrist`` and ``verify_options`` (``params``, ``model``, ``joint_names``, ``site``, ``keyframe``) are those
    of :func:`sim.verify`, the same for every trajectory. ``threads``: MuJoCo threads (default: every core
    this process may use, :func:`trajgen.cores.usable_cores`); with ``ray``, the threads (and Ray CPUs) of
    each task, default 1. ``ray``: ``"local"`` starts Ray on this machine, any other string is the address of a Ray
    cluster to join (see :func:`sim.verify_ray.verify_on_ray`); a Ray already connected in this process is
    used as it is. ``names`` (default ``trajectories[k]``) name the trajectories in error messages.
    ``progress(done)`` is called with the number of reports done as they complete.

    Raises the :class:`~trajgen.errors.TrajgenError` of the first trajectory :func:`sim.verify` would refuse,
    its name in front, before any simulation runs.
    """
    trajectories = list(trajectories)
    names = [f"trajectories[{k}]" for k in range(len(trajectories))] if names is None else list(names)
    if len(names) != len(trajectories):
        raise InputError(f"names has {len(names)} entries for {len(trajectories)} trajectories")
    if progress is not None and not callable(progress):
        raise InputError(f"progress must be a function of the number of reports done, got {progress!r}")
    if ray is not None:
        from sim.verify_ray import verify_on_ray

        return verify_on_ray(trajectories, wrist, address=ray, threads=threads, names=names, progress=progress,
                             **verify_options)
    nthread = usable_cores() if threads is None else check_threads(threads)
    s = setup(wrist, **verify_options)
    return verify_commands(s, named_commands(s, trajectories, names), threads=nthread, progress=progress)


def check_threads(threads) -> int:
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise InputError(f"threads must be a whole number of at least 1, got {threads!r}")
    return int(threads)


def named_commands(s: Setup, trajectories: list[Trajectory], names: list[str]) -> list[Commands]:
    """:func:`sim.verify.commands` of each trajectory; an error names the trajectory it is about."""
    out = []
    for trajectory, name in zip(trajectories, names, strict=True):
        try:
            out.append(commands(s, trajectory))
        except TrajgenError as exc:
            raise type(exc)(f"{name}: {exc}") from None
    return out


def verify_commands(s: Setup, cmds: list[Commands], *, threads: int,
                    progress: Callable[[int], None] | None = None) -> list[VerifyReport]:
    """Reports of the prepared runs ``cmds`` on ``s``, stepped by ``mujoco.batch`` on ``threads`` threads."""
    from mujoco import batch

    if not cmds:
        return []
    order = sorted(range(len(cmds)), key=lambda k: -cmds[k].total_steps)
    persistent = needs_persistent(s.model)
    b = None
    reports: list[VerifyReport | None] = [None] * len(cmds)
    done = 0

    def finish(k: int, run: Run) -> None:
        nonlocal done
        reports[k] = judge(s, cmds[k], run)
        done += 1
        if progress is not None:
            progress(done)

    for lo in range(0, len(order), CHUNK):
        chunk = order[lo:lo + CHUNK]
        if b is None or persistent:          # a persistent batch keeps each simulation's MjData: a fresh one
            b = batch.Batch(s.model, nsim=len(chunk), nthread=threads, persistent=persistent)
        again = step_chunk(b, s, [cmds[k] for k in chunk], lambda j, run, chunk=chunk: finish(chunk[j], run))
        for j in again:
            finish(chunk[j], step(s, cmds[chunk[j]]))
    return reports


def needs_persistent(m) -> bool:
    """Models the batch must run with one MjData per simulation: sleep or IPC enabled, or engine plugins."""
    import mujoco

    flags = int(mujoco.mjtEnableBit.mjENBL_SLEEP) | int(mujoco.mjtEnableBit.mjENBL_IPC)
    return bool(int(m.opt.enableflags) & flags) or int(m.nplugin) > 0


class _Recording:
    """The rows of one simulation's :class:`~sim.verify.Run`, filled window by window."""

    def __init__(self, m, c: Commands, s: Setup):
        import mujoco

        N = len(c.t)
        self.ctrl = c.ctrl
        self.ends = np.concatenate([[0], np.cumsum(c.nsteps)])       # e_k: physics steps before sample k
        self.after = self.ends[1:] - 1                               # the step ending each control period
        self.last = int(self.ends[-1]) + 1                           # steps run: one past the last sample
        self.sid = s.sid
        self.run = Run(q_sim=np.empty((N, 4)), qpos=np.empty((N, m.nq)), qvel=np.empty((N, m.nv)),
                       qfrc_actuator=np.zeros((N, m.nv)), actuator_force=np.zeros((N, m.nactuator)), wall_time=0.0)
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, c.state, mujoco.mjtState.mjSTATE_INTEGRATION)
        self.run.qpos[0], self.run.qvel[0] = d.qpos, d.qvel

    def controls(self, a: int, b: int) -> np.ndarray:
        """(b − a, nu): the control of each physics step ``a`` to ``b``, its control period's (the last
        sample's for the step past the end)."""
        return self.ctrl[np.searchsorted(self.ends, np.arange(a, b), side="right") - 1]

    def take(self, rec: dict, j: int, a: int, b: int) -> None:
        """Copy the rows of physics steps ``a`` to ``b`` (row ``j`` of the records ``rec``)."""
        r, e, after = self.run, self.ends, self.after
        lo, hi = np.searchsorted(after, a), np.searchsorted(after, b)          # state of samples lo+1 … hi
        i = after[lo:hi] - a
        r.qpos[1 + lo:1 + hi], r.qvel[1 + lo:1 + hi] = rec["qpos"][j, i], rec["qvel"][j, i]
        r.qfrc_actuator[lo:hi], r.actuator_force[lo:hi] = rec["qfrc_actuator"][j, i], rec["actuator_force"][j, i]
        lo, hi = np.searchsorted(e, a), np.searchsorted(e, b)                  # kinematics of samples lo … hi−1
        r.q_sim[lo:hi] = rec["site_xquat"][j, e[lo:hi] - a, self.sid]

    def close(self, wall_time: float) -> Run:
        r = self.run
        r.qfrc_actuator[-1], r.actuator_force[-1] = r.qfrc_actuator[-2], r.actuator_force[-2]
        r.wall_time = wall_time
        return r


def step_chunk(b, s: Setup, cmds: list[Commands], finish: Callable[[int, Run], None]) -> list[int]:
    """Step ``cmds`` (longest first) on batch ``b``, handing each completed run to ``finish(j, run)``; return
    the indices of the runs to step again one by one (a warning or an error stopped them in the batch)."""
    import mujoco
    from mujoco import batch

    m = s.model
    recs = [_Recording(m, c, s) for c in cmds]
    template = mujoco.MjData(m)
    fields = {name: (np.shape(getattr(template, name)), getattr(template, name).dtype) for name in RECORD}
    n = len(cmds)
    last = np.array([r.last for r in recs])
    b.state[:n] = [c.state for c in cmds]
    width = m.nu + m.nq + 2 * m.nv + m.nactuator + 4 * m.nsite
    window = max(16, WINDOW_BYTES // (8 * width * n))
    stopped = np.zeros(n, bool)
    a = 0
    pending = []
    wall0 = time.perf_counter()
    while True:
        ids = np.flatnonzero((last > a) & ~stopped)
        if not len(ids):
            break
        e = int(min(a + window, last[ids].min()))
        control = np.stack([recs[j].controls(a, e) for j in ids])
        out = {name: np.empty((len(ids), e - a, *shape), dtype) for name, (shape, dtype) in fields.items()}
        before = b.warning[ids, :, 1].copy()
        try:
            b.rollout(e - a, control, control_spec=mujoco.mjtState.mjSTATE_CTRL, record=RECORD, ids=ids, out=out)
            failed = set()
        except batch.SimulationError as exc:
            failed = {int(i) for i in exc.ids}
        rose = np.any(b.warning[ids, :, 1] > before, axis=1)
        for row, j in enumerate(ids):
            if rose[row] or int(j) in failed:
                stopped[j] = True
                continue
            recs[j].take(out, row, a, e)
            if last[j] == e:
                pending.append(j)
        a = e
    wall = time.perf_counter() - wall0
    finished = [j for j in pending if not stopped[j]]
    simulated = sum(float(cmds[j].t[-1]) for j in finished)
    for j in finished:                       # each report's real-time factor: the batch's
        share = wall * float(cmds[j].t[-1]) / simulated if simulated > 0 else wall / len(finished)
        finish(j, recs[j].close(share))
    return [int(j) for j in np.flatnonzero(stopped)]

