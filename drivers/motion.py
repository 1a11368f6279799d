"""What will be streamed: the joint path at the control rate, one sample per period.

The rate rule. With no rate given and ``speed_scale == 1`` the trajectory's own samples are streamed, one per
period at the trajectory's own rate (its samples must be evenly spaced); nothing is resampled. Given a rate
(``trajgen stream --rate`` or ``rate`` in servos.yaml) different from the trajectory's, or a speed scale
``s < 1``, the joint path is resampled exactly by :func:`drivers.resample.quintic_hermite` from the
trajectory's joint angles, velocities and accelerations: stream sample ``k`` at wall time ``k / rate`` is the
path at trajectory time ``tau_k = min(k s / rate, T)`` (the last sample is the trajectory's last), with
velocity ``s q'(tau)``, acceleration ``s² q''(tau)`` and jerk ``s³ q'''(tau)``.

Memory. Given ``check_memory`` (``trajgen stream`` passes the planner's check,
:func:`trajgen.splines.orientation_spline.check_memory`), a resampled plan whose samples would not fit in
this machine's memory (a tiny speed scale, a trajectory whose times are not seconds) is refused with one line
before anything is allocated; each sample counts :data:`SAMPLE_VALUES_PER_JOINT` float64 per joint.

Joint columns. A trajectory without joint angles gets them, with their velocities, accelerations (and jerks
when it carries the angular jerk), from the wrist's inverse kinematics
(:func:`trajgen.robot.kinematics.annotate`); one with angles but no rates gets the rates from
:func:`trajgen.robot.kinematics.joint_rates` (exact, from ω, α and the angular jerk).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drivers.resample import quintic_hermite
from trajgen.errors import InputError

UNIFORM_TOL = 1e-3          # sample spacing may differ from 1/rate by this fraction of a period (file rounding)
#: float64 values a stream sample takes at most, per joint, while it is planned and streamed: the plan's
#: angles, velocities, accelerations and jerks, the resampler's temporaries (six coefficients and their
#: inputs), the goals in ticks and the streamer's log row
SAMPLE_VALUES_PER_JOINT = 32


@dataclasses.dataclass(frozen=True)
class StreamPlan:
    """The joint path as streamed: row ``k`` is sent at ``t[k] = k / rate`` after the first sample."""

    rate: float                      # control rate, Hz
    resampled: bool                  # False: the trajectory's own samples, one per period
    speed_scale: float
    source_rate: float               # the trajectory's sample rate, Hz
    source_samples: int
    t: np.ndarray                    # (M,) wall time of each sample from the first, s
    tau: np.ndarray                  # (M,) trajectory time of each sample, s
    joints: np.ndarray               # (M, k) rad
    joint_velocity: np.ndarray       # (M, k) rad/s (wall time)
    joint_acceleration: np.ndarray   # (M, k) rad/s²
    joint_jerk: np.ndarray | None    # (M, k) rad/s³, or None when the trajectory carries no jerk

    def __len__(self) -> int:
        return len(self.t)

    def peaks(self) -> dict:
        """Per-joint peaks of the streamed path (report fields ``peak_joint_*``)."""
        def peak(a):
            return None if a is None else np.abs(a).max(axis=0).tolist()
        return {"peak_joint_velocity": peak(self.joint_velocity),
                "peak_joint_acceleration": peak(self.joint_acceleration),
                "peak_joint_jerk": peak(self.joint_jerk)}


def _spacing(t: np.ndarray) -> tuple[float, int, float]:
    """(mean rate, index of the worst gap, its deviation from the mean period as a fraction, less what the
    clock's own float64 resolution explains: on a clock far from 0, such as a Unix timestamp, every time is
    rounded to its spacing, 2.4e-7 s at 1.7e9 s, and so is each gap, by up to one spacing)."""
    if len(t) < 2 or not t[-1] > t[0]:
        raise InputError("the trajectory has fewer than two samples; nothing to stream")
    rate = (len(t) - 1) / (t[-1] - t[0])
    clock = np.spacing(max(abs(float(t[0])), abs(float(t[-1])))) * rate
    dev = np.maximum(np.abs(np.diff(t) * rate - 1.0) - clock, 0.0)
    k = int(np.argmax(dev))
    return float(rate), k, float(dev[k])


def stream_plan(t, joints, joint_velocity, joint_acceleration, joint_jerk=None, *, rate: float | None = None,
                speed_scale: float = 1.0, check_memory=None) -> StreamPlan:
    """The plan for a joint path sampled at times ``t`` (see the module for the rate rule). ``check_memory``
    (optional, ``check_memory(count, bytes_per_sample, duration, rate)`` raising an InputError when the
    samples would not fit) is asked before a resampled plan is allocated."""
    t = np.asarray(t, dtype=float)
    joints, joint_velocity, joint_acceleration = (np.asarray(a, dtype=float)
                                                  for a in (joints, joint_velocity, joint_acceleration))
    if not 0 < speed_scale <= 1:
        raise InputError(f"--speed-scale must be in (0, 1] (found {speed_scale:g}); e.g. 0.25 for a quarter speed")
    own, k, dev = _spacing(t)
    uniform = dev <= UNIFORM_TOL
    if rate is None and speed_scale == 1 and not uniform:
        raise InputError(f"trajectory samples are not evenly spaced (t[{k + 1}] - t[{k}] = {t[k + 1] - t[k]:.6g} s, "
                         f"mean {1 / own:.6g} s): give --rate to resample it")
    if speed_scale == 1 and uniform and (rate is None or math.isclose(rate, own, rel_tol=1e-9)):
        jerk = None if joint_jerk is None else np.asarray(joint_jerk, dtype=float)
        return StreamPlan(own, False, 1.0, own, len(t), np.arange(len(t)) / own, t - t[0], joints, joint_velocity,
                          joint_acceleration, jerk)
    rate = own if rate is None else float(rate)
    T = float(t[-1] - t[0])
    if check_memory is not None:
        _check_size(check_memory, T, rate, speed_scale, joints.shape[1])
    n = int(math.floor(T * rate / speed_scale + 1e-9)) + 1
    tau = np.minimum(np.arange(n) * speed_scale / rate, T)
    if tau[-1] < T - 1e-12:
        tau = np.append(tau, T)
    q, qd, qdd, qddd = quintic_hermite(t - t[0], joints, joint_velocity, joint_acceleration, tau)
    s = speed_scale
    return StreamPlan(float(rate), True, s, own, len(t), np.arange(len(tau)) / rate, tau, q, s * qd, s * s * qdd,
                      s ** 3 * qddd)


def _check_size(check_memory, T: float, rate: float, speed_scale: float, k: int) -> None:
    """One line if the resampled plan of a ``T`` s path at ``rate`` and ``speed_scale`` (``k`` joints) would
    not fit in memory, as ``check_memory`` judges it, or has more samples than a float64 counts."""
    periods = T * rate / speed_scale
    bytes_per_sample = 8 * SAMPLE_VALUES_PER_JOINT * k
    if math.isfinite(periods):
        try:
            check_memory(int(periods) + 2, bytes_per_sample, T / speed_scale, rate)
            return
        except InputError:
            pass
        count = math.floor(periods + 1e-9) + 1
        gb = float(count) * bytes_per_sample / 1e9
        shown = f"{count:,}" if count < 1e16 else f"{float(count):.3g}"   # beyond, a count in full is unreadable
        size = f"{shown} stream samples ({gb:,.0f} GB)" if gb >= 1000 else f"{shown} stream samples ({gb:.3g} GB)"
        fix = "would not fit in this machine's memory"
    else:
        size, fix = "stream samples", "are more than a float64 counts"
    if speed_scale < 1:
        raise InputError(f"--speed-scale {speed_scale:g} stretches the {T:.4g} s trajectory to {T / speed_scale:.4g} s: "
                         f"at {rate:g} Hz its {size} {fix}; raise --speed-scale (0.25 is quarter speed)")
    raise InputError(f"the {T:.4g} s trajectory resampled at {rate:g} Hz: its {size} {fix}; check that its times "
                     f"are in seconds, or lower the rate")


def trajectory_joints(traj, wrist):
    """``(joints, joint_velocity, joint_acceleration, joint_jerk)`` of a :class:`trajgen.Trajectory` for
    ``wrist``, from its own columns where it has them, else exactly from the wrist's kinematics (see the module)."""
    from trajgen.robot.kinematics import annotate, joint_rates

    if traj.joints is None:
        traj = annotate(traj, wrist)
    elif traj.joint_velocity is None or traj.joint_acceleration is None:
        rates = joint_rates(wrist, traj.joints, traj.omega, traj.alpha, traj.jerk)
        jerk = rates[2] if len(rates) > 2 else None
        return traj.joints, rates[0], rates[1], jerk
    return traj.joints, traj.joint_velocity, traj.joint_acceleration, traj.joint_jerk
