"""The limits on what is sent to the servos, from the wrist and the servo config, and the check that a joint
path keeps them — made before anything moves.

Per joint ``i``:

* position: the intersection of the servo's ``position_limits`` and the wrist's joint range, converted to
  whole ticks and rounded inwards;
* velocity: ``min(wrist.max_joint_velocity[i], servo.max_joint_velocity)``;
* acceleration: ``wrist.max_joint_acceleration[i]``; jerk: ``wrist.max_joint_jerk[i]`` (None: unlimited).

:func:`check_motion` checks the path's exact (analytic) velocities, accelerations and jerks against these, with
a relative tolerance :data:`REL_TOL` for rounding in the planner, and the goals as sent: whole ticks inside the
position range, and consecutive goals at most :meth:`JointLimits.max_step_ticks` apart. That step is the
largest change of rounded goals a path within the velocity limit can make in one period:
``|round(a) - round(b)| <= |a - b| + 1`` and ``|a - b| <= v_max T`` ticks give
``floor(v_max T ticks_per_rad + 1)``; the streamer's run-time clamp uses the same bound, so it never acts on
a path that passed the check. The stream starts after an approach that ends at rest and ends by holding its
last goal, so its first and last velocities must change to zero within one period: ``|v| rate <= a_max``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drivers.config import ServoConfig
from trajgen.errors import UnreachableError

REL_TOL = 1e-6      # limits are met when |x| <= limit * (1 + REL_TOL): the planner meets them to rounding


@dataclasses.dataclass(frozen=True)
class JointLimits:
    """Per-joint limits (arrays of length k, config order) and the joint-angle ↔ tick conversion."""

    names: tuple[str, ...]
    lo_ticks: np.ndarray                  # int64, inclusive
    hi_ticks: np.ndarray
    max_joint_velocity: np.ndarray        # rad/s
    max_joint_acceleration: np.ndarray    # rad/s²
    max_joint_jerk: np.ndarray | None     # rad/s³; None: not limited
    zero_ticks: np.ndarray
    direction: np.ndarray
    ticks_per_rad: np.ndarray

    def to_ticks(self, rad) -> np.ndarray:
        """Joint angles (…, k) in rad -> float ticks."""
        return self.zero_ticks + self.direction * np.asarray(rad, dtype=float) * self.ticks_per_rad

    def to_rad(self, ticks) -> np.ndarray:
        return (np.asarray(ticks, dtype=float) - self.zero_ticks) * self.direction / self.ticks_per_rad

    def max_step_ticks(self, rate: float) -> np.ndarray:
        """Largest change of whole-tick goals per period of a path within the velocity limit (see module)."""
        return np.floor(self.max_joint_velocity * self.ticks_per_rad / rate + 1 + 1e-9).astype(np.int64)

    def position_limits(self, i: int) -> tuple[float, float]:
        """Joint ``i``'s tick range in rad, low-high."""
        a, b = (float(x) for x in self.to_rad(np.array([self.lo_ticks, self.hi_ticks], dtype=float))[:, i])
        return min(a, b), max(a, b)

    def to_dict(self) -> dict:
        """The limits as report fields (shared names), per joint."""
        jerk = None if self.max_joint_jerk is None else self.max_joint_jerk.tolist()
        return {"position_limits": [list(self.position_limits(i)) for i in range(len(self.names))],
                "max_joint_velocity": self.max_joint_velocity.tolist(),
                "max_joint_acceleration": self.max_joint_acceleration.tolist(), "max_joint_jerk": jerk}


def joint_limits(cfg: ServoConfig, wrist) -> JointLimits:
    """The limits of ``cfg``'s servos driving ``wrist``'s joints (servos map to joints by order)."""
    lo, hi = [], []
    for j, (wlo, whi) in zip(cfg.joints, np.asarray(wrist.ranges, dtype=float), strict=True):
        a, b = max(j.position_limits[0], wlo), min(j.position_limits[1], whi)
        if not a < b:
            raise UnreachableError(f"{cfg.source}: {j.name}'s position_limits {list(j.position_limits)} rad and the "
                                   f"wrist's range [{wlo:.4g}, {whi:.4g}] rad do not overlap; fix one of them")
        ta, tb = sorted(float(j.to_ticks(x)) for x in (a, b))
        lo.append(math.ceil(ta - 1e-9))
        hi.append(math.floor(tb + 1e-9))
    servo_v = np.array([j.max_joint_velocity for j in cfg.joints])
    jerk = getattr(wrist, "max_joint_jerk", None)
    return JointLimits(
        names=tuple(cfg.joint_names),
        lo_ticks=np.array(lo, dtype=np.int64), hi_ticks=np.array(hi, dtype=np.int64),
        max_joint_velocity=np.minimum(np.asarray(wrist.max_joint_velocity, dtype=float), servo_v),
        max_joint_acceleration=np.asarray(wrist.max_joint_acceleration, dtype=float).copy(),
        max_joint_jerk=None if jerk is None else np.asarray(jerk, dtype=float).copy(),
        zero_ticks=np.array([j.zero_offset_ticks for j in cfg.joints], dtype=float),
        direction=np.array([j.direction for j in cfg.joints], dtype=float),
        ticks_per_rad=np.array([j.ticks_per_rad for j in cfg.joints]),
    )


def _first_over(values: np.ndarray, limit: np.ndarray) -> tuple[int, int] | None:
    """(sample, joint) of the first |value| above ``limit * (1 + REL_TOL)``, or None."""
    over = ~(np.abs(values) <= limit * (1 + REL_TOL))          # NaN counts as over
    if not over.any():
        return None
    i = int(np.argmax(over.any(axis=1)))
    return i, int(np.argmax(over[i]))


def check_motion(plan, limits: JointLimits) -> list[str]:
    """Raise :class:`UnreachableError` naming the first sample (index and time) and joint of ``plan`` (a
    :class:`drivers.motion.StreamPlan`) that breaks a limit; returns the quantities checked."""
    where = f"at {plan.rate:g} Hz" + (" (resampled)" if plan.resampled else "")

    def fail(i: int, jn: int, text: str, fix: str):
        raise UnreachableError(f"stream sample {i} (t = {plan.t[i]:.4g} s, trajectory t = {plan.tau[i]:.4g} s) "
                               f"{where}: joint {limits.names[jn]!r} {text}; {fix}")

    ticks = np.rint(limits.to_ticks(plan.joints)).astype(np.int64)
    outside = (ticks < limits.lo_ticks) | (ticks > limits.hi_ticks)
    if outside.any():
        i = int(np.argmax(outside.any(axis=1)))
        jn = int(np.argmax(outside[i]))
        lo, hi = limits.position_limits(jn)
        fail(i, jn, f"at {plan.joints[i, jn]:.4f} rad ({ticks[i, jn]} ticks) is outside its range "
                    f"[{lo:.4f}, {hi:.4f}] rad", "keep the path inside the servo and wrist joint ranges")
    checks = [("velocity", plan.joint_velocity, limits.max_joint_velocity, "rad/s"),
              ("acceleration", plan.joint_acceleration, limits.max_joint_acceleration, "rad/s²")]
    if limits.max_joint_jerk is not None and plan.joint_jerk is not None:
        checks.append(("jerk", plan.joint_jerk, limits.max_joint_jerk, "rad/s³"))
    for what, values, limit, unit in checks:
        hit = _first_over(values, limit)
        if hit is not None:
            i, jn = hit
            fail(i, jn, f"{what} {abs(values[i, jn]):.4g} {unit} exceeds its limit {limit[jn]:.4g} {unit}",
                 "slow it down (--speed-scale) or re-plan it within the wrist's limits")
    # the approach ends at rest and the final goal is held: the velocity steps there take one period
    for i, edge in ((0, "starts"), (len(plan) - 1, "ends")):
        hit = _first_over(plan.joint_velocity[i:i + 1] * plan.rate, limits.max_joint_acceleration)
        if hit is not None:
            jn = hit[1]
            fail(i, jn, f"{edge} moving at {plan.joint_velocity[i, jn]:.4g} rad/s, a step of "
                        f"{abs(plan.joint_velocity[i, jn]) * plan.rate:.4g} rad/s² in one period (limit "
                        f"{limits.max_joint_acceleration[jn]:.4g} rad/s²)", "start and end the trajectory at rest")
    step = np.abs(np.diff(ticks, axis=0))
    max_step = limits.max_step_ticks(plan.rate)
    jump = step > max_step
    if jump.any():
        i = int(np.argmax(jump.any(axis=1)))
        jn = int(np.argmax(jump[i]))
        fail(i + 1, jn, f"goal moves {step[i, jn]} ticks in one period, more than the {max_step[jn]} ticks its "
                        f"velocity limit {limits.max_joint_velocity[jn]:.4g} rad/s allows",
             "the angles jump: check that the joint columns match the velocities, or re-plan")
    return ["position"] + [c[0] for c in checks]
