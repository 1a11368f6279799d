"""Everything checked before the bus is touched: joint columns, the stream plan at its rate, the bus budget
and the limits (see :mod:`drivers.motion`, :mod:`drivers.bus_budget`, :mod:`drivers.limits`)."""

from __future__ import annotations

import dataclasses

from drivers.bus_budget import check_rate
from drivers.config import ServoConfig, check_joint_names
from drivers.limits import JointLimits, check_motion, joint_limits
from drivers.motion import StreamPlan, stream_plan, trajectory_joints
from trajgen.errors import InputError


@dataclasses.dataclass(frozen=True)
class Prepared:
    """A plan that fits the limits and the bus: hand ``plan``, ``limits`` and ``checked`` to the streamer."""

    plan: StreamPlan
    limits: JointLimits
    checked: list[str]


def generic_names(k: int) -> list[str]:
    """``j1 … jk``: the names of joints given no names (a Trajectory's and a servos.yaml's default)."""
    return [f"j{i + 1}" for i in range(k)]


def check_trajectory_joints(traj, cfg: ServoConfig, wrist_names) -> None:
    """A trajectory with joint columns names its joints (the CSV header carries them): they must be the
    joints the servos drive, in order, unless they are the generic ``j1 … jk`` of a trajectory built without
    names. Checked before anything else touches the bus."""
    names = getattr(traj, "joint_names", None)
    if traj.joints is None or names is None or list(names) == generic_names(len(names)):
        return
    if list(names) != list(wrist_names):
        raise InputError(f"the trajectory's joints are {', '.join(names)} but {cfg.source} drives "
                         f"{', '.join(wrist_names)}: plan the trajectory for this wrist (--wrist, or --model "
                         "with --joints) or stream it with the wrist it was planned for")


def prepare(traj, cfg: ServoConfig, wrist, *, rate: float | None = None, speed_scale: float = 1.0,
            check_memory=None) -> Prepared:
    """The stream of trajectory ``traj`` for ``cfg``'s servos on ``wrist``: at ``rate`` (default
    ``cfg.rate``, else the trajectory's own), checked against the bus budget and the joint limits, and, with
    ``check_memory``, against this machine's memory (:func:`drivers.motion.stream_plan`).
    Raises an InputError subclass naming the first problem."""
    check_joint_names(cfg, wrist.joint_names)
    check_trajectory_joints(traj, cfg, wrist.joint_names)
    joints, vel, acc, jerk = trajectory_joints(traj, wrist)
    if joints.shape[1] != len(cfg.joints):
        raise InputError(f"the trajectory has {joints.shape[1]} joint columns but {cfg.source} lists "
                         f"{len(cfg.joints)} servos; plan it for this wrist")
    plan = stream_plan(traj.t, joints, vel, acc, jerk, rate=cfg.rate if rate is None else rate,
                       speed_scale=speed_scale, check_memory=check_memory)
    check_rate(cfg, plan.rate)
    limits = joint_limits(cfg, wrist)
    return Prepared(plan, limits, check_motion(plan, limits))
