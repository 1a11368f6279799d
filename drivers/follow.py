"""Follow live orientation targets on the servos: the online generator drives the wrist, one goal per
period, with the file streamer's checks, safety net, stop policy, log and real-time settings.

Order (as :class:`drivers.streamer.Streamer`): read the present positions and hardware status (a fault there
is a clean stop with nothing sent), refuse a start outside the position limits, configure with torque off,
hold the present positions, torque on, arm the watchdog, then cycle at the control rate. The generator is
reset to the present pose at rest, so the first target is approached by the generator's own jerk-limited
motion (no jump, whatever the first target); until a target arrives it holds. Each cycle:

1. every message received since the last cycle is parsed (:mod:`drivers.targets`); a bad one — garbage, NaN,
   a wrong length, a quaternion that is not unit, a target outside the wrist's joint ranges or within its
   singularity margin — is counted in ``targets_rejected`` and never followed; a good one becomes the
   generator's target;
2. one generator step: the wrist's joint angles (continuous), rounded to ticks, through the run-time clamp
   of :class:`drivers.streamer.GoalLimiter` (position range, per-period step of the velocity limit);
3. one sync write; the read-back and fault handling of the streamer.

End of input (EOF, or a ``{"end": true}`` message) brings the wrist to rest at the last target; the run ends
once the generator has reached it and the goal holds its inverse kinematics (exit 0). When no target has
arrived for ``idle_s`` the moving target (one with a rate) is stopped where it is and the wrist comes to rest
and waits. Ctrl-C, a communication or servo fault and an overrun stop as in the streamer.

Limits. The generator keeps |ω|, |α|, |jerk| within its Cartesian limits (exact, :mod:`trajgen.online`); the
joints inherit them through the Jacobian, which is well conditioned outside the singularity margin (targets
inside it are refused). The exact joint velocities, accelerations and jerks of every sample are compared with
the joint limits and the samples over them counted (``joint_limit_samples``); the goal clamp keeps position
and velocity in any case.

Report fields beyond :class:`~drivers.streamer.StreamReport`'s: ``targets_received``, ``targets_rejected``,
``senders_rejected`` (UDP datagrams from another sender), ``sender`` (the sender's address only),
``peak_target_latency_ms`` / ``mean_target_latency_ms`` (from a target's arrival to the first goal sent
towards it), ``joint_limit_samples`` (samples whose exact joint rates exceeded a joint limit) and
``last_rejection`` (why the last bad message was refused); ``limits`` also holds the generator's
``max_angular_velocity``, ``max_angular_acceleration`` and ``max_angular_jerk``.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from drivers.bus import BusFault
from drivers.realtime import realtime_section
from drivers.streamer import (
    PHASE_PLAN,
    PHASE_SETTLE,
    SETTLE_MAX_S,
    STALL_WINDOW,
    STOPS,
    GoalLimiter,
    Settle,
    Streamer,
    StreamReport,
    sleep_until,
    stop_reason,
)
from drivers.targets import Rejected, parse_target
from trajgen.errors import TrajgenError


@dataclasses.dataclass
class FollowReport(StreamReport):
    """A follow run: the streamer's fields plus the targets' (see the module docstring)."""

    targets_received: int = 0
    targets_rejected: int = 0
    senders_rejected: int = 0
    sender: str | None = None
    peak_target_latency_ms: float | None = None
    mean_target_latency_ms: float | None = None
    joint_limit_samples: int = 0
    last_rejection: str | None = None


class Follower(Streamer):
    """Follows the targets of a source (:mod:`drivers.targets`) with an
    :class:`~trajgen.online.OnlineGenerator` built for the wrist, on a connected bus."""

    def run_follow(self, generator, source, *, rate: float, log_path=None, idle_s: float = 0.5) -> FollowReport:
        limits = {**self.limits.to_dict(), "max_angular_velocity": generator.max_angular_velocity,
                  "max_angular_acceleration": generator.max_angular_acceleration,
                  "max_angular_jerk": generator.max_angular_jerk}
        report = FollowReport(samples_total=0, late_threshold_ms=1e3 * 0.2 / rate, limits=limits)
        self._set_rate(report, rate)
        report.limits_checked = ["position", "velocity", "acceleration", "jerk"]
        try:
            positions, ticks = self.bus.read_telemetry()
            at = time.perf_counter()
            self.bus.read_hw_status()
        except BusFault as exc:
            report.stop_kind, report.stop_reason = exc.kind, f"{exc.kind}: {exc} (before motion)"
            report.stop_action = "nothing sent: the servos did not answer the checks before motion"
            if log_path is not None:
                self.write_log(log_path)
            return report
        present = np.array(positions, dtype=np.int64)
        self._check_start(present)
        from drivers.reply_age import ReplyAge
        from trajgen.robot.kinematics import forward_kinematics

        self._ages = [ReplyAge() for _ in self.cfg.joints]
        for age, tick in zip(self._ages, ticks, strict=True):
            age.age(at, tick)
        start = self.limits.to_rad(present)
        generator.reset(forward_kinematics(generator.wrist, start)[0], joints=start)
        self._loop(generator, source, present, report, rate, idle_s)
        if log_path is not None:
            self.write_log(log_path)
        return report

    @staticmethod
    def _set_rate(report, rate: float) -> None:
        report.rate = report.source_rate = rate

    def _accept(self, generator, source, report, now) -> float | None:
        """Parse what arrived; set the newest good target. Returns its arrival time, or None."""
        arrived = None
        for received, raw in source.poll():
            report.targets_received += 1
            try:
                kind, q, omega = parse_target(raw)
                if kind == "end":
                    source.ended = True
                    continue
                generator.set_target(q, omega)
                arrived = received
            except (Rejected, TrajgenError, ValueError) as exc:
                report.targets_rejected += 1
                report.last_rejection = str(exc)
        return arrived

    def _loop(self, generator, source, present, report: FollowReport, rate: float, idle_s: float) -> None:
        """Step ``generator`` once a cycle at ``rate`` on the targets ``source`` delivers and send its joints,
        until the source has ended and the wrist is at rest on the last target; fill ``report`` and
        ``self.log``.

        Each cycle, in this order: wait for its deadline (a late wake-up moves the generator's time to the
        wall's), take the targets that arrived (after ``idle_s`` without one a moving target is stopped),
        step, limit the goal, collect the previous cycle's telemetry, check the host's silence against the
        watchdog, write the goals, log them, ask for telemetry, and check the bus time of the last cycles —
        the streamer's cycle (:meth:`Streamer._stream`), with the generator in place of the schedule."""
        cfg, bus, lim = self.cfg, self.bus, self.limits
        period = 1.0 / rate
        limiter = GoalLimiter(lim, present, rate)
        rows: list[np.ndarray] = []
        health_every = max(1, int(round(rate / 50)))
        busy = np.zeros(STALL_WINDOW)
        retries0 = bus.retried
        latencies: list[float] = []
        last_cmd = present.copy()
        started = pending = False
        k = -1
        try:
            self._enable(present)
            started = True
            with realtime_section(cfg.realtime, self.warn) as got:
                spin = self._armed(got, report)
                t0 = last_target = self._start_reply_clock()
                k = 0
                ended_at = None
                waiting = None
                while True:
                    deadline = t0 + k * period
                    sleep_until(deadline, spin)
                    start = time.perf_counter()
                    due = int((start - t0) / period)
                    if due > k:                          # woke late: the generator's time is the wall's
                        report.skipped_cycles += due - k
                        k = due
                    if self.hook is not None:
                        self.hook(k, self)
                    arrived = self._accept(generator, source, report, start)
                    if arrived is not None:
                        last_target, waiting = arrived, arrived
                    elif (start - last_target > idle_s and any(generator.target_omega)):
                        generator.set_target(generator.target)      # targets stopped: rest and wait
                    if source.ended and ended_at is None:
                        ended_at = k
                    sample = generator.step()
                    want = np.rint(lim.to_ticks(sample.joints)).astype(np.int64)
                    cmd, clamped = limiter(want)
                    report.joint_limit_samples += self._beyond_joint_limits(sample)
                    if pending:
                        self._collect(rows[-1], start, report)
                        pending = False
                    self._check_watchdog()
                    bus.write_goals(cmd)
                    if waiting is not None:             # a target queued before the first cycle waits from t0
                        latencies.append(time.perf_counter() - max(waiting, t0))
                        waiting = None
                    last_cmd = cmd
                    row = np.full(len(self.log_columns), np.nan)
                    self._log_goal(row, (k, PHASE_PLAN if ended_at is None else PHASE_SETTLE, k),
                                   (k * period, start - t0, 1e3 * (start - deadline)), clamped, cmd)
                    rows.append(row)
                    report.samples_sent += 1
                    if ended_at is not None:
                        report.settle_cycles += 1
                    if cfg.read_back or k % health_every == 0:
                        bus.request_telemetry(cfg.read_back)
                        pending = True
                    self._check_stall(busy, k, start, row, rate)
                    k += 1
                    if ended_at is not None:
                        if generator.reached and np.array_equal(cmd, want):
                            break
                        if k - ended_at > rate * SETTLE_MAX_S:
                            raise Settle(f"the wrist did not come to rest within {SETTLE_MAX_S:g} s")
                if pending:
                    self._collect(rows[-1], time.perf_counter(), report, wait_s=self._overdue_s)
        except STOPS as exc:
            report.stop_kind, report.stop_reason = stop_reason(exc, k)
        finally:
            self._end(report, last_cmd, started, retries0, limiter)
            report.samples_total = report.samples_sent + report.skipped_cycles
            report.senders_rejected = source.senders_rejected
            report.sender = source.sender
            if latencies:
                report.peak_target_latency_ms = 1e3 * max(latencies)
                report.mean_target_latency_ms = 1e3 * sum(latencies) / len(latencies)
            self.log = np.array(rows) if rows else np.empty((0, len(self.log_columns)))
            self._summarise(report, rate)

    def _beyond_joint_limits(self, sample) -> bool:
        """Whether a sample's joint velocity, acceleration or jerk is over its limit (beyond rounding): the
        generator holds them, so any such sample is counted in the report."""
        lim, over = self.limits, 1.000001
        return bool(np.any(np.abs(sample.joint_velocity) > lim.max_joint_velocity * over)
                    or np.any(np.abs(sample.joint_acceleration) > lim.max_joint_acceleration * over)
                    or (lim.max_joint_jerk is not None and np.any(np.abs(sample.joint_jerk) > lim.max_joint_jerk * over)))


def default_limits(limits, cfg) -> tuple[float, float, float]:
    """Cartesian limits for following when none are given: half the smallest joint limits (a joint rate is
    |ω| / σ at worst, σ the Jacobian's smallest singular value, near 1 away from the singularity), the
    velocity also at most ``max_approach_velocity``."""
    v = 0.5 * min(float(np.min(limits.max_joint_velocity)), cfg.max_approach_velocity)
    a = 0.5 * float(np.min(limits.max_joint_acceleration))
    j = 0.5 * float(np.min(limits.max_joint_jerk)) if limits.max_joint_jerk is not None else 10.0 * a
    return v, a, j


__all__ = ["FollowReport", "Follower", "default_limits"]
