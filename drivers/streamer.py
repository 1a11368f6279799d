"""Stream joint trajectories to the servos: smooth approach, one sync write per period on absolute
deadlines, limit clamping, safe stop, report and log.

Timing. Cycle ``k`` is due at ``t_k = t0 + k / rate`` (``time.perf_counter``); the loop sleeps until the
deadline (coarse sleep, then a sub-millisecond yielding spin), so sleep errors never accumulate. A cycle is
**late** when it starts more than ``LATE_FRACTION`` (20 %) of a period after its deadline. After a stall
longer than a period the loop does not replay the missed cycles in a burst: it skips to the cycle whose
deadline is current (``skipped_cycles``), so samples stay aligned with wall time; the velocity clamp then
lets the goal catch up with the trajectory at no more than ``velocity_limit``, and after the last sample
the final goal is repeated (``settle_cycles``) until the clamped goal has reached it. If the bus
transactions of ``STALL_WINDOW`` (10) consecutive cycles take more than ``max_stall_ms`` in total, the
host cannot keep the rate (e.g. replies arrive later than the SDK timeout) and the stream stops
(``stop_kind = 'overrun'``).

Safety. Goals are whole ticks inside the position limits, and consecutive goals differ by at most
``floor(velocity_limit / rate * ticks_per_rad)`` ticks; the first goal is measured from the present
position, which must lie inside the limits. The move from the present pose to the first sample is a
rest-to-rest quintic whose peak speed is ``approach_speed``. On Ctrl-C, a communication failure (after the
bus's retries), a servo error or a hardware alert the loop stops at once and applies the stop policy
(``hold``: re-send the last goal; ``torque_off``: torque off by sync write, which needs no reply); the log
is written either way.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import signal
import threading
import time

import numpy as np

from drivers.bus import BusFault, DynamixelBus
from drivers.config import ServoConfig
from trajgen.errors import InputError
from trajgen.io import write_atomic

LATE_FRACTION = 0.2          # a cycle is late if it starts > 20 % of a period after its deadline
SPIN_S = 0.0005              # final part of each wait is spun (yielding), not slept
STALL_WINDOW = 10            # cycles over which bus time is summed for the stall check


def sleep_until(deadline: float, spin_s: float = SPIN_S) -> None:
    """Return at ``time.perf_counter() >= deadline``: ``time.sleep`` until ``spin_s`` before, then spin."""
    while True:
        left = deadline - time.perf_counter()
        if left <= 0:
            return
        time.sleep(left - spin_s if left > spin_s else 0)


@dataclasses.dataclass
class StreamReport:
    """What a stream did. Times in s unless ``_ms``; angles in rad."""

    samples_total: int                 # trajectory samples planned at the control rate
    samples_sent: int = 0              # trajectory samples sent (approach not included)
    skipped_cycles: int = 0            # cycles skipped after stalls longer than a period
    settle_cycles: int = 0             # final goal repeated until the velocity-clamped goal reached it
    approach_samples: int = 0          # goals of the approach move
    approach_duration_s: float = 0.0
    rate_hz: float = 0.0               # requested control rate
    achieved_rate_hz: float = 0.0      # (cycles - 1) / (last cycle start - first cycle start)
    late_cycles: int = 0               # cycles that started > LATE_FRACTION of a period after their deadline
    late_threshold_ms: float = 0.0
    max_lateness_ms: float = 0.0
    mean_lateness_ms: float = 0.0
    drift_ms: float = 0.0              # lateness of the final cycle (absolute deadlines: should be ~0)
    tracking_error_max_rad: float | None = None   # |measured - commanded| over trajectory cycles (read-back)
    tracking_error_rms_rad: float | None = None
    position_clamps: int = 0           # joint-samples moved inside the position limits
    velocity_clamps: int = 0           # joint-samples whose step was cut to velocity_limit / rate
    retries: int = 0                   # bus transactions that needed another attempt
    stop_reason: str | None = None     # None on a clean run
    stop_kind: str | None = None       # interrupted | comm | port | servo_error | hardware | overrun
    stop_action: str | None = None     # what the stop policy did (or why it could not)
    dry_run: bool = False
    duration_s: float = 0.0
    goal_range_ticks: dict = dataclasses.field(default_factory=dict)   # joint -> [min, max] goal sent/planned

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)


class GoalLimiter:
    """Turns desired (float) tick goals into sendable ones: round, clamp into the position limits, then cut
    the step from the previous goal to the per-period maximum. Counts both kinds of clamp."""

    def __init__(self, cfg: ServoConfig, start_ticks, rate_hz: float):
        lims = np.array([j.tick_limits for j in cfg.joints], dtype=np.int64)
        self.lo, self.hi = lims[:, 0], lims[:, 1]
        self.max_step = np.array([j.max_step_ticks(rate_hz) for j in cfg.joints], dtype=np.int64)
        self.last = np.asarray(start_ticks, dtype=np.int64).copy()
        self.position_clamps = 0
        self.velocity_clamps = 0

    def __call__(self, desired) -> np.ndarray:
        want = np.rint(np.asarray(desired, dtype=float)).astype(np.int64)
        out = (want < self.lo) | (want > self.hi)
        if out.any():
            self.position_clamps += int(out.sum())
            want = np.clip(want, self.lo, self.hi)
        step = want - self.last
        fast = np.abs(step) > self.max_step
        if fast.any():
            self.velocity_clamps += int(fast.sum())
            step = np.clip(step, -self.max_step, self.max_step)
        self.last = self.last + step
        return self.last


def resample(joints: np.ndarray, times: np.ndarray, rate_hz: float, speed_scale: float = 1.0) -> np.ndarray:
    """Joint angles (rad) at the control rate: sample k at trajectory time ``min(k * speed_scale / rate, T)``
    by linear interpolation; the last sample is the trajectory's last."""
    joints = np.asarray(joints, dtype=float)
    times = np.asarray(times, dtype=float) - float(times[0])
    T = float(times[-1])
    n = int(math.floor(T / speed_scale * rate_hz + 1e-9)) + 1
    tau = np.minimum(np.arange(n) * speed_scale / rate_hz, T)
    if tau[-1] < T - 1e-12:
        tau = np.append(tau, T)
    return np.column_stack([np.interp(tau, times, joints[:, i]) for i in range(joints.shape[1])])


def approach_plan(start_ticks, first_ticks, cfg: ServoConfig, rate_hz: float) -> np.ndarray:
    """Rest-to-rest quintic (minimum-jerk) from the present ticks to the first sample, at the control rate,
    excluding the start point; its peak joint speed is ``cfg.approach_speed`` (peak = 1.875 Δ / T)."""
    start = np.asarray(start_ticks, dtype=float)
    goal = np.asarray(first_ticks, dtype=float)
    tpr = np.array([j.ticks_per_rad for j in cfg.joints])
    dist = np.abs(goal - start) / tpr
    duration = float(np.max(1.875 * dist / cfg.approach_speed)) if len(dist) else 0.0
    n = int(math.ceil(duration * rate_hz - 1e-9))
    if n <= 0:
        return np.empty((0, len(start)))
    u = np.arange(1, n + 1) / n
    s = u ** 3 * (10 - 15 * u + 6 * u ** 2)
    return start + (goal - start) * s[:, None]


class Streamer:
    """Streams goals to a connected :class:`DynamixelBus` configured by ``cfg``.

    ``hook(k, streamer)`` (optional) runs at the start of every cycle ``k`` (approach included) inside the
    loop; tests use it to raise KeyboardInterrupt or signals. ``progress(k, total, report)`` (optional) is
    called about ten times a second.
    """

    def __init__(self, bus: DynamixelBus, cfg: ServoConfig, *, hook=None, progress=None):
        self.bus = bus
        self.cfg = cfg
        self.hook = hook
        self.progress = progress
        self.log_columns: list[str] = []
        self.log: np.ndarray | None = None

    # ------------------------------------------------------------------ planning
    def plan(self, joints_rad, times, speed_scale: float = 1.0) -> np.ndarray:
        """Trajectory goals in float ticks at the control rate, shape (M, k)."""
        joints_rad = np.asarray(joints_rad, dtype=float)
        k = len(self.cfg.joints)
        if joints_rad.ndim != 2 or joints_rad.shape[1] != k:
            raise InputError(f"trajectory has joint shape {joints_rad.shape}, the servos expect (N, {k}); "
                             f"plan it for this wrist")
        if not 0 < speed_scale <= 1:
            raise InputError(f"--speed-scale must be in (0, 1] (found {speed_scale}); e.g. 0.25 for a quarter speed")
        rad = resample(joints_rad, times, self.cfg.rate_hz, speed_scale)
        return np.column_stack([j.to_ticks(rad[:, i]) for i, j in enumerate(self.cfg.joints)])

    def _check_start(self, present) -> None:
        for j, p in zip(self.cfg.joints, present, strict=True):
            lo, hi = j.tick_limits
            if not lo <= p <= hi:
                raise InputError(f"servo {j.name} (ID {j.id}) is at {float(j.to_rad(p)):.3f} rad ({p} ticks), "
                                 f"outside its position_limits {list(j.position_limits)}; move it inside by hand "
                                 f"with torque off, or fix zero_offset_ticks/position_limits")

    # ------------------------------------------------------------------ running
    def run(self, joints_rad, times, *, speed_scale: float = 1.0, log_path=None,
            dry_run: bool = False) -> StreamReport:
        cfg, bus = self.cfg, self.bus
        rate = cfg.rate_hz
        period = 1.0 / rate
        goals = self.plan(joints_rad, times, speed_scale)
        report = StreamReport(samples_total=len(goals), rate_hz=rate, late_threshold_ms=1e3 * LATE_FRACTION * period,
                              dry_run=dry_run)
        present = np.array(bus.read_positions(), dtype=np.int64)
        bus.read_hw_status()
        self._check_start(present)
        limiter = GoalLimiter(cfg, present, rate)
        first = np.clip(np.rint(goals[0]), limiter.lo, limiter.hi)
        approach = approach_plan(present, first, cfg, rate)
        report.approach_samples = len(approach)
        report.approach_duration_s = len(approach) * period
        plan = np.vstack([approach, goals]) if len(approach) else goals
        n_app = len(approach)
        names = cfg.joint_names

        if dry_run:
            sent = np.array([limiter(g) for g in plan])
            report.position_clamps, report.velocity_clamps = limiter.position_clamps, limiter.velocity_clamps
            report.goal_range_ticks = {n: [int(sent[:, i].min()), int(sent[:, i].max())] for i, n in enumerate(names)}
            report.duration_s = len(plan) * period
            return report

        k_joints = len(names)
        self.log_columns = (["cycle", "phase", "t_deadline", "t_start", "lateness_ms"]
                            + [f"cmd_{n}" for n in names] + [f"meas_{n}" for n in names]
                            + [f"goal_{n}_ticks" for n in names] + [f"present_{n}_ticks" for n in names])
        tpr = np.array([j.ticks_per_rad for j in cfg.joints])
        zero = np.array([j.zero_offset_ticks for j in cfg.joints], dtype=float)
        sign = np.array([j.direction for j in cfg.joints], dtype=float)
        health_every = max(1, int(round(rate / 50)))        # without read-back: status check at 50 Hz
        progress_every = max(1, int(round(rate / 10)))
        late_thr = LATE_FRACTION * period

        retries0 = bus.retried
        k = -1
        sent_rows = 0
        last_cmd = present.copy()
        started = False
        final = np.clip(np.rint(plan[-1]), limiter.lo, limiter.hi).astype(np.int64)
        settle_max = int(math.ceil(rate * 10))          # at most 10 s of settling
        n_plan = len(plan)
        log = np.full((n_plan + settle_max, len(self.log_columns)), np.nan)
        busy = np.zeros(STALL_WINDOW)
        max_stall = cfg.max_stall_ms / 1e3
        try:
            bus.configure()
            bus.set_torque(True)
            if cfg.watchdog_ms:
                bus.set_watchdog(cfg.watchdog_ms)
            started = True
            t0 = time.perf_counter()
            k = 0
            cycle = 0
            while True:
                if k >= n_plan and np.array_equal(last_cmd, final):
                    break
                if k >= n_plan + settle_max:
                    break
                deadline = t0 + k * period
                sleep_until(deadline)
                start = time.perf_counter()
                due = int((start - t0) / period)
                if due > k:                                   # stalled past the next deadline: skip ahead
                    if k < n_plan:
                        due = min(due, n_plan - 1)     # never skip the final sample
                    report.skipped_cycles += due - k
                    k = due
                    deadline = t0 + k * period
                late = start - deadline
                row = log[sent_rows]
                row[0], row[1], row[2], row[3], row[4] = k, (0 if k < n_app else 1 if k < n_plan else 2), \
                    k * period, start - t0, 1e3 * late
                sent_rows += 1
                if self.hook is not None:
                    self.hook(cycle, self)
                cmd = limiter(plan[min(k, n_plan - 1)])
                bus.write_goals(cmd)
                last_cmd = cmd
                row[5:5 + k_joints] = (cmd - zero) * sign / tpr
                row[5 + 2 * k_joints:5 + 3 * k_joints] = cmd
                if n_app <= k < n_plan:
                    report.samples_sent += 1
                elif k >= n_plan:
                    report.settle_cycles += 1
                if cfg.read_back:
                    meas = np.array(bus.read_positions(), dtype=float)
                    row[5 + k_joints:5 + 2 * k_joints] = (meas - zero) * sign / tpr
                    row[5 + 3 * k_joints:5 + 4 * k_joints] = meas
                elif cycle % health_every == 0:
                    bus.read_hw_status()
                busy[cycle % STALL_WINDOW] = time.perf_counter() - start
                if busy.sum() > max_stall:
                    raise _Overrun(f"bus transactions of the last {STALL_WINDOW} cycles took "
                                   f"{1e3 * busy.sum():.0f} ms (max_stall_ms {cfg.max_stall_ms:g}); the host "
                                   f"cannot keep {rate:g} Hz")
                if self.progress is not None and cycle % progress_every == 0:
                    self.progress(min(k, n_plan - 1), n_plan, report)
                cycle += 1
                k += 1
        except KeyboardInterrupt:
            report.stop_kind, report.stop_reason = "interrupted", f"interrupted (Ctrl-C) at cycle {k}"
        except BusFault as exc:
            report.stop_kind, report.stop_reason = exc.kind, f"{exc.kind}: {exc} (cycle {k})"
        except _Overrun as exc:
            report.stop_kind, report.stop_reason = "overrun", f"overrun: {exc}"
        finally:
            if report.stop_reason is not None or not started:
                report.stop_action = self._safe_stop(last_cmd, report.stop_kind, started)
            else:
                report.stop_action = self._clean_end()
            report.retries = bus.retried - retries0
            self.log = log[:sent_rows]
            self._summarise(report, limiter, n_app, k_joints, late_thr)
            if log_path is not None:
                self.write_log(log_path)
        return report

    # ------------------------------------------------------------------ stopping
    def _clean_end(self) -> str:
        """Clean end: hold the final goal with torque on; switch the bus watchdog off."""
        try:
            if self.cfg.watchdog_ms:
                self.bus.set_watchdog(0)
            return "hold final goal (torque on)"
        except BusFault as exc:
            return f"hold final goal; watchdog not cleared ({exc})"

    def _safe_stop(self, last_cmd, kind, started: bool) -> str:
        """Apply the stop policy using only writes that need no reply. A second Ctrl-C is ignored meanwhile."""
        restore = None
        if threading.current_thread() is threading.main_thread():
            restore = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            if not started:
                self.bus.torque_off_broadcast()
                return "torque off (setup did not complete)"
            if self.cfg.stop_policy == "torque_off":
                self.bus.torque_off_broadcast()
                action = "torque off"
            else:
                self.bus.write_goals(last_cmd)
                action = "hold last goal"
            if self.cfg.watchdog_ms and kind in ("interrupted", "overrun"):
                try:
                    self.bus.set_watchdog(0)
                except BusFault:
                    pass
            return action
        except BusFault as exc:
            return f"{self.cfg.stop_policy} not applied: {exc}"
        finally:
            if restore is not None:
                signal.signal(signal.SIGINT, restore)

    # ------------------------------------------------------------------ results
    def _summarise(self, report: StreamReport, limiter: GoalLimiter, n_app: int, kj: int, late_thr: float) -> None:
        log = self.log
        report.position_clamps, report.velocity_clamps = limiter.position_clamps, limiter.velocity_clamps
        if log is None or not len(log):
            return
        lateness = log[:, 4] / 1e3
        report.late_cycles = int(np.sum(lateness > late_thr))
        report.max_lateness_ms = float(1e3 * lateness.max())
        report.mean_lateness_ms = float(1e3 * lateness.mean())
        report.drift_ms = float(1e3 * lateness[-1])
        starts = log[:, 3]
        report.duration_s = float(starts[-1] - starts[0]) if len(starts) > 1 else 0.0
        if len(starts) > 1 and starts[-1] > starts[0]:
            report.achieved_rate_hz = float((len(starts) - 1) / (starts[-1] - starts[0]))
        goals = log[:, 5 + 2 * kj:5 + 3 * kj]
        ok = ~np.isnan(goals).any(axis=1)
        if ok.any():
            report.goal_range_ticks = {n: [int(goals[ok, i].min()), int(goals[ok, i].max())]
                                       for i, n in enumerate(self.cfg.joint_names)}
        traj = log[log[:, 1] == 1]
        err = traj[:, 5 + kj:5 + 2 * kj] - traj[:, 5:5 + kj]
        err = err[~np.isnan(err).any(axis=1)]
        if len(err):
            report.tracking_error_max_rad = float(np.abs(err).max())
            report.tracking_error_rms_rad = float(np.sqrt(np.mean(err ** 2)))

    def write_log(self, path) -> None:
        """The commanded/measured log as CSV, written atomically."""
        buf = io.StringIO()
        log = self.log if self.log is not None else np.empty((0, len(self.log_columns)))
        np.savetxt(buf, log, delimiter=",", header=",".join(self.log_columns), comments="", fmt="%.9g")
        write_atomic(path, buf.getvalue())


class _Overrun(Exception):
    pass


__all__ = ["GoalLimiter", "StreamReport", "Streamer", "approach_plan", "resample", "sleep_until"]
