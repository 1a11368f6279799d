"""Stream a planned joint path to the servos: checks first, smooth approach, one sync write per period on
absolute deadlines, run-time clamps as a safety net, safe stop, report and log.

Order. :meth:`Streamer.run` takes a :class:`drivers.motion.StreamPlan` that already passed
:func:`drivers.limits.check_motion` and the bus budget (see ``trajgen stream``). Before torque is enabled or
any goal is sent it reads the present positions and hardware status (a :class:`BusFault` here is a clean stop
with nothing sent) and refuses (InputError) a start outside the position limits. Then it configures the
servos, writes each servo's present position as its goal (so enabling torque cannot jump to a stale goal),
enables torque and streams: the approach (:mod:`drivers.approach`), the plan's samples, then the final goal
repeated (``settle_cycles``) until the clamped goal has reached it. With ``read_back`` each cycle sends its
goals, then a sync read request of the present positions; the replies are collected at the start of the next
cycle, before its goals (:meth:`DynamixelBus.collect_telemetry`), so a goal never waits for the host to
deliver a reply. Without read-back the same request asks for the Realtime Tick alone, at 50 Hz: every status
packet carries the servo's error byte, so hardware alerts surface either way. A reply set that is
incomplete, corrupt or read by the servos more than ``STALE_S`` (20 ms, by their Realtime Tick,
:mod:`drivers.reply_age`) before its request was sent is a read miss (the time a reply then waits in the
host's buffer until the next cycle, a whole period at a low rate, does not age it); no fresh reply for as
long as a blocking read would have retried (``(comm_retries + 1) × 34 ms``), over at least as many requests
as it would have sent (``comm_retries + 1``), is a communication fault: a host that stalled (a virtual machine's pause) misses the
replies to the one or two requests it sent before, not those of the many cycles a silent bus leaves
unanswered. No transaction in the loop waits for a reply.

Timing. Cycle ``k`` is due at ``t_k = t0 + k / rate`` (``time.perf_counter``); the loop sleeps until the
deadline (with real-time priority a plain sleep, else a sleep and a sub-millisecond yielding spin), so sleep
errors never accumulate. If the loop wakes after the *next* deadline it does not replay the missed cycles in a
burst: it sends the sample that is due now and counts the ones it passed over (``skipped_cycles``), so the
motion stays aligned with wall time; the final sample is never skipped. If the bus transactions of
``STALL_WINDOW`` (10) consecutive cycles take more than ``max_stall_ms`` in total the host cannot keep the
rate and the stream stops (``stop_kind = 'overrun'``); so does a host that sent the servos nothing for as long
as their bus watchdog (``watchdog_ms``): they have stopped and refuse every goal after it, which no reply
would report. The loop runs inside
:func:`drivers.realtime.realtime_section` (SCHED_FIFO, locked memory, no garbage collector).

Safety net. Every goal is rounded to whole ticks, clamped into the position limits and its change from the
previous goal to :meth:`drivers.limits.JointLimits.max_step_ticks`; a checked plan never triggers either
clamp, so they act only after skipped cycles or on an unchecked plan, and are counted. On Ctrl-C, a
communication failure (after the bus's retries), a servo error or a hardware alert the loop stops at once
and applies the stop policy (``hold``: re-send the last goal; ``torque_off``: torque off by sync write, which
needs no reply); the log is written either way.

Report fields (:class:`StreamReport`; SI units — s, Hz, rad — unless the name ends in ``_ms`` or ``_ticks``):

``samples_total``           samples of the plan (at the control rate);
``samples_sent``            plan samples sent; on a clean run ``samples_sent + skipped_cycles == samples_total``;
``skipped_cycles``          plan samples passed over because the loop woke after their successor's deadline;
``approach_samples``        goals of the approach move; ``approach_skipped_cycles`` those passed over;
``approach_duration``       its planned duration;
``settle_cycles``           final goal repeated after the last sample until the clamped goal reached it;
``rate``                    control rate; ``source_rate`` the trajectory's own sample rate;
``resampled``               False: the trajectory's samples one per period; True: resampled (quintic Hermite);
``speed_scale``             time scale applied (1: as planned);
``limits``                  the limits applied (``position_limits``, ``max_joint_velocity``, ...);
``limits_checked``          quantities checked before motion (position, velocity, acceleration[, jerk]);
``peak_joint_velocity`` / ``peak_joint_acceleration`` / ``peak_joint_jerk``  per-joint peaks of the plan;
``achieved_rate``           (cycles − 1) / (last cycle start − first cycle start);
``late_cycles``             cycles that started more than ``late_threshold_ms`` (20 % of a period) after the
                            deadline of the cycle due next;
``peak_lateness_ms`` / ``mean_lateness_ms`` / ``p99_lateness_ms``  that lateness over all cycles;
``drift_ms``                lateness of the final cycle (absolute deadlines: about 0);
``peak_tracking_error`` / ``rms_tracking_error``  measured − commanded over plan cycles (read-back);
``position_clamps`` / ``velocity_clamps``  joint-goals the run-time clamps changed;
``retries``                 bus transactions that needed another attempt;
``read_misses``             reply sets not complete, or stale, by the next cycle (with read-back their row's
                            ``meas_*`` stay empty);
``realtime``                what the OS granted: ``priority``, ``memory_locked``, ``cpu``, ``gc_frozen``;
``realtime_warning``        the warning printed when it refused something, else None;
``stop_reason`` / ``stop_kind`` / ``stop_action``  None on a clean run; kind is interrupted | comm | port |
                            servo_error | hardware | following | overrun | settle; action says what the stop
                            policy did;
``dry_run``, ``duration`` (first to last cycle start), ``goal_range_ticks`` (joint -> [min, max] goal).
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import signal
import sys
import threading
import time

import numpy as np

from drivers.approach import approach_plan
from drivers.bus import BusFault, DynamixelBus
from drivers.config import ServoConfig
from drivers.limits import JointLimits
from drivers.motion import StreamPlan
from drivers.realtime import realtime_section
from drivers.reply_age import ReplyAge
from trajgen.errors import InputError
from trajgen.io import write_atomic

LATE_FRACTION = 0.2          # a cycle is late if it starts > 20 % of a period after its deadline
SPIN_S = 0.0005              # without real-time priority the final part of each wait is spun (yielding)
STALL_WINDOW = 10            # cycles over which bus time is summed for the stall check
SETTLE_MAX_S = 10.0          # longest settling after the last sample
STALE_S = 0.02               # a reply read this long before its request (by its Realtime Tick) is not an answer
SDK_REPLY_TIMEOUT_S = 0.034  # how long the SDK waits for a reply (its packet timeout at LATENCY_TIMER 16 ms)
WATCHDOG_SLACK_S = 0.002     # a silence this close to the bus watchdog may already have tripped it

PHASE_APPROACH, PHASE_PLAN, PHASE_SETTLE = 0, 1, 2

#: the log's columns of a cycle, before the joints' blocks (:func:`log_blocks`)
CYCLE_COLUMNS = ("cycle", "phase", "sample", "t_deadline", "t_start", "lateness_ms", "clamped", "bus_ms")


def log_blocks(joints: int) -> tuple[slice, slice, slice, slice]:
    """The log's column blocks of the ``joints``, after :data:`CYCLE_COLUMNS`: commanded and measured angles
    (rad), goal and present positions (ticks)."""
    first = len(CYCLE_COLUMNS)
    return tuple(slice(first + k * joints, first + (k + 1) * joints) for k in range(4))


def sleep_until(deadline: float, spin_s: float = SPIN_S) -> None:
    """Return at ``time.perf_counter() >= deadline``: ``time.sleep`` until ``spin_s`` before, then spin."""
    while True:
        left = deadline - time.perf_counter()
        if left <= 0:
            return
        time.sleep(left - spin_s if left > spin_s else 0)


def _stderr_warning(line: str) -> None:
    print(f"trajgen stream: warning: {line}", file=sys.stderr)


@dataclasses.dataclass
class StreamReport:
    """What a stream did; every field is defined in the module docstring."""

    samples_total: int
    samples_sent: int = 0
    skipped_cycles: int = 0
    approach_samples: int = 0
    approach_skipped_cycles: int = 0
    approach_duration: float = 0.0
    settle_cycles: int = 0
    rate: float = 0.0
    source_rate: float = 0.0
    resampled: bool = False
    speed_scale: float = 1.0
    limits: dict = dataclasses.field(default_factory=dict)
    limits_checked: list = dataclasses.field(default_factory=list)
    peak_joint_velocity: list | None = None
    peak_joint_acceleration: list | None = None
    peak_joint_jerk: list | None = None
    achieved_rate: float = 0.0
    late_cycles: int = 0
    late_threshold_ms: float = 0.0
    peak_lateness_ms: float = 0.0
    mean_lateness_ms: float = 0.0
    p99_lateness_ms: float = 0.0
    drift_ms: float = 0.0
    peak_tracking_error: float | None = None
    rms_tracking_error: float | None = None
    position_clamps: int = 0
    velocity_clamps: int = 0
    retries: int = 0
    read_misses: int = 0
    realtime: dict = dataclasses.field(default_factory=dict)
    realtime_warning: str | None = None
    stop_reason: str | None = None
    stop_kind: str | None = None
    stop_action: str | None = None
    dry_run: bool = False
    duration: float = 0.0
    goal_range_ticks: dict = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)


class GoalLimiter:
    """The run-time safety net: whole-tick goals clamped into the position limits, then their change from the
    previous goal cut to the per-period maximum. Counts both kinds of clamp."""

    def __init__(self, limits: JointLimits, start_ticks, rate: float):
        self.lo, self.hi = limits.lo_ticks, limits.hi_ticks
        self.max_step = limits.max_step_ticks(rate)
        self.last = np.asarray(start_ticks, dtype=np.int64).copy()
        self.position_clamps = 0
        self.velocity_clamps = 0

    def __call__(self, want: np.ndarray) -> tuple[np.ndarray, int]:
        """(goal, number of joints clamped) for the whole-tick goal ``want``."""
        clamped = 0
        out = (want < self.lo) | (want > self.hi)
        if out.any():
            clamped = int(out.sum())
            self.position_clamps += clamped
            want = np.clip(want, self.lo, self.hi)
        step = want - self.last
        fast = np.abs(step) > self.max_step
        if fast.any():
            clamped += int(fast.sum())
            self.velocity_clamps += int(fast.sum())
            step = np.clip(step, -self.max_step, self.max_step)
        self.last = self.last + step
        return self.last, clamped


class Streamer:
    """Streams a :class:`StreamPlan` to a connected :class:`DynamixelBus` configured by ``cfg``, within
    ``limits``.

    ``hook(cycle, streamer)`` (optional) runs at the start of every cycle (approach included) inside the loop;
    tests use it to raise KeyboardInterrupt or signals. ``progress(k, total, report)`` (optional) is called
    about ten times a second. ``warn(line)`` receives the real-time warning (default: stderr).
    """

    def __init__(self, bus: DynamixelBus, cfg: ServoConfig, limits: JointLimits, *, hook=None, progress=None,
                 warn=_stderr_warning):
        self.bus = bus
        self.cfg = cfg
        self.limits = limits
        self.hook = hook
        self.progress = progress
        self.warn = warn
        names = cfg.joint_names
        self.log_columns = (list(CYCLE_COLUMNS) + [f"cmd_{n}" for n in names] + [f"meas_{n}" for n in names]
                            + [f"goal_{n}_ticks" for n in names] + [f"present_{n}_ticks" for n in names])
        self.log: np.ndarray = np.empty((0, len(self.log_columns)))
        self._ages: list[ReplyAge] = []             # per servo, for dating pipelined replies (_collect)
        self._last_fresh = 0.0
        self._misses_since_fresh = 0                # requests unanswered since the last fresh reply
        self._overdue_s = (cfg.comm_retries + 1) * SDK_REPLY_TIMEOUT_S

    # ------------------------------------------------------------------ checks before motion
    def _check_start(self, present) -> None:
        lim = self.limits
        for i, (j, p) in enumerate(zip(self.cfg.joints, present, strict=True)):
            if not lim.lo_ticks[i] <= p <= lim.hi_ticks[i]:
                lo, hi = lim.position_limits(i)
                raise InputError(f"servo {j.name} (ID {j.id}) is at {float(j.to_rad(p)):.3f} rad ({p} ticks), "
                                 f"outside its limits [{lo:.3f}, {hi:.3f}] rad (position_limits and the wrist's "
                                 f"range); move it inside by hand with torque off, or fix zero_offset_ticks")

    def _new_report(self, plan: StreamPlan, dry_run: bool) -> StreamReport:
        return StreamReport(samples_total=len(plan), rate=plan.rate, source_rate=plan.source_rate,
                            resampled=plan.resampled, speed_scale=plan.speed_scale, limits=self.limits.to_dict(),
                            late_threshold_ms=1e3 * LATE_FRACTION / plan.rate, dry_run=dry_run, **plan.peaks())

    # ------------------------------------------------------------------ running
    def run(self, plan: StreamPlan, *, log_path=None, dry_run: bool = False,
            limits_checked=("position", "velocity", "acceleration")) -> StreamReport:
        """Stream ``plan`` (see the module for the order of checks and the report's fields)."""
        report = self._new_report(plan, dry_run)
        report.limits_checked = list(limits_checked)
        bus = self.bus
        try:
            positions, ticks = bus.read_telemetry()
            at = time.perf_counter()
            bus.read_hw_status()
        except BusFault as exc:
            report.stop_kind, report.stop_reason = exc.kind, f"{exc.kind}: {exc} (before motion)"
            report.stop_action = "nothing sent: the servos did not answer the checks before motion"
            if log_path is not None:
                self.write_log(log_path)
            return report
        present = np.array(positions, dtype=np.int64)
        self._check_start(present)
        self._ages = [ReplyAge() for _ in self.cfg.joints]      # dated by a reply the SDK waited for
        for age, tick in zip(self._ages, ticks, strict=True):
            age.age(at, tick)
        lim = self.limits
        goals = np.rint(lim.to_ticks(plan.joints)).astype(np.int64)
        approach = approach_goals(plan, present, self.cfg, lim)
        report.approach_samples = len(approach)
        report.approach_duration = len(approach) / plan.rate
        schedule = np.vstack([approach, goals]) if len(approach) else goals
        limiter = GoalLimiter(lim, present, plan.rate)
        if dry_run:
            sent = np.array([limiter(g)[0] for g in schedule])
            report.position_clamps, report.velocity_clamps = limiter.position_clamps, limiter.velocity_clamps
            report.goal_range_ticks = {n: [int(sent[:, i].min()), int(sent[:, i].max())]
                                       for i, n in enumerate(self.cfg.joint_names)}
            report.duration = len(schedule) / plan.rate
            report.stop_action = "dry run: nothing sent"
            return report
        self._stream(schedule, len(approach), present, limiter, report, plan.rate)
        if log_path is not None:
            self.write_log(log_path)
        return report

    def _stream(self, schedule, n_app: int, present, limiter: GoalLimiter, report: StreamReport, rate: float):
        """Send ``schedule`` (goal ticks per cycle: the ``n_app`` approach cycles, then the plan) at ``rate``,
        then hold the final goal until the limiter has reached it; fill ``report`` and ``self.log``.

        Each cycle, in this order: wait for its deadline (skipping what a late wake-up made due, never the
        final sample), limit the goal, collect the telemetry the previous cycle asked for (before the write:
        sending flushes the input), check the host's silence against the watchdog, write the goals, log them,
        ask for telemetry, and check the bus time of the last cycles. The order is the safety argument, so
        the cycle is written out in one place; any stop ends in :meth:`_end`."""
        cfg, bus = self.cfg, self.bus
        period = 1.0 / rate
        n_plan = len(schedule)
        settle_max = int(math.ceil(rate * SETTLE_MAX_S))
        log = np.full((n_plan + settle_max, len(self.log_columns)), np.nan)
        lim = self.limits
        final = np.clip(schedule[-1], lim.lo_ticks, lim.hi_ticks)
        health_every = max(1, int(round(rate / 50)))        # without read-back: dated status at 50 Hz
        progress_every = max(1, int(round(rate / 10)))
        busy = np.zeros(STALL_WINDOW)
        retries0 = bus.retried
        last_cmd = present.copy()
        rows = 0
        k = -1
        started = False
        pending = False
        try:
            self._enable(present)
            started = True
            with realtime_section(cfg.realtime, self.warn) as got:
                spin = self._armed(got, report)
                k = 0
                cycle = 0
                t0 = self._start_reply_clock()
                while True:
                    if k >= n_plan and np.array_equal(last_cmd, final):
                        break
                    if k >= n_plan + settle_max:
                        raise Settle(f"the goal did not reach the final sample within {SETTLE_MAX_S:g} s")
                    deadline = t0 + k * period
                    sleep_until(deadline, spin)
                    start = time.perf_counter()
                    late = start - deadline
                    due = int((start - t0) / period)
                    if due > k:                         # woke after the next deadline: send what is due now
                        k = _skip(k, due, n_app, n_plan, report)
                    phase = PHASE_APPROACH if k < n_app else PHASE_PLAN if k < n_plan else PHASE_SETTLE
                    if self.hook is not None:
                        self.hook(cycle, self)
                    cmd, clamped = limiter(schedule[min(k, n_plan - 1)])
                    if pending:                         # before the write: sending flushes the input
                        self._collect(log[rows - 1], start, report)
                        pending = False
                    self._check_watchdog()
                    bus.write_goals(cmd)
                    last_cmd = cmd
                    row = log[rows]
                    rows += 1
                    self._log_goal(row, (cycle, phase, k - (0, n_app, n_plan)[phase]),
                                   (k * period, start - t0, 1e3 * late), clamped, cmd)
                    if phase == PHASE_PLAN:
                        report.samples_sent += 1
                    elif phase == PHASE_SETTLE:
                        report.settle_cycles += 1
                    if cfg.read_back or cycle % health_every == 0:
                        bus.request_telemetry(cfg.read_back)    # collected at the start of the next cycle
                        pending = True
                    self._check_stall(busy, cycle, start, row, rate)
                    if self.progress is not None and cycle % progress_every == 0:
                        self.progress(min(k, n_plan - 1), n_plan, report)
                    cycle += 1
                    k += 1
                if pending:
                    self._collect(log[rows - 1], time.perf_counter(), report, wait_s=self._overdue_s)
        except STOPS as exc:
            report.stop_kind, report.stop_reason = stop_reason(exc, k)
        finally:
            self._end(report, last_cmd, started, retries0, limiter)
            self.log = log[:rows]
            self._summarise(report, rate)

    def _armed(self, got, report: StreamReport) -> float:
        """Record the real-time settings ``got`` in ``report`` and arm the bus watchdog; the spin before each
        deadline (none under a real-time priority). Armed last, right before the first goal: locking a large
        process's memory can take longer than the watchdog, and a watchdog that trips first makes the servos
        refuse every goal after it."""
        report.realtime = {name: v for name, v in dataclasses.asdict(got).items() if name != "refused"}
        report.realtime_warning = got.warning
        if self.cfg.watchdog_ms:
            self.bus.set_watchdog(self.cfg.watchdog_ms)
        return 0.0 if got.priority is not None else SPIN_S

    def _log_goal(self, row, where, when, clamped: int, cmd) -> None:
        """A log row's cycle, phase and index in the phase (``where``), nominal and actual time since the
        first deadline and lateness in ms (``when``), clamped joints, and the goals sent, in rad and ticks."""
        kj = len(self.cfg.joints)
        row[0], row[1], row[2] = where
        row[3], row[4], row[5] = when
        row[6] = clamped
        commanded, _, goal, _ = log_blocks(kj)
        row[commanded] = self.limits.to_rad(cmd)
        row[goal] = cmd

    def _check_stall(self, busy, cycle: int, start: float, row, rate: float) -> None:
        """Log this cycle's bus time (since ``start``); Overrun if the last ``STALL_WINDOW`` cycles' together
        exceed ``max_stall_ms``: the host cannot keep the rate."""
        bus_s = time.perf_counter() - start
        busy[cycle % STALL_WINDOW] = bus_s
        row[7] = 1e3 * bus_s
        if busy.sum() > self.cfg.max_stall_ms / 1e3:
            raise Overrun(f"bus transactions of the last {STALL_WINDOW} cycles took {1e3 * busy.sum():.0f} ms "
                          f"(max_stall_ms {self.cfg.max_stall_ms:g}); the host cannot keep {rate:g} Hz")

    def _end(self, report: StreamReport, last_cmd, started: bool, retries0: int, limiter: GoalLimiter) -> None:
        """After the loop, however it ended: the safe stop after a fault (or a start that failed), else the
        clean end; then the retries since the bus counted ``retries0`` (the stop's own included) and the
        limiter's clamps into ``report``."""
        if report.stop_reason is not None or not started:
            report.stop_action = self._safe_stop(last_cmd, report.stop_kind, started)
        else:
            report.stop_action = self._clean_end()
        report.retries = self.bus.retried - retries0
        report.position_clamps, report.velocity_clamps = limiter.position_clamps, limiter.velocity_clamps

    def _check_following(self, row, kj: int) -> None:
        """NotFollowing if a servo read back further than ``max_following_error`` from the goal its
        cycle sent (read right after that goal, so the bound includes the servo's lag): it does not follow
        (an obstacle, a load, goals it refuses), which no servo error need report."""
        bound = self.cfg.max_following_error
        if not bound:
            return
        commanded, measured, _, _ = log_blocks(kj)
        off = np.abs(row[measured] - row[commanded])
        i = int(np.argmax(off))
        if off[i] > bound:
            raise NotFollowing(f"joint {self.cfg.joint_names[i]!r} read back {off[i]:.3g} rad from its goal, more "
                               f"than max_following_error {bound:g} rad: the servo does not follow")

    def _check_watchdog(self) -> None:
        """Overrun if the host has sent the servos nothing for as long as their bus watchdog (a stall of the
        host, a virtual machine's pause): they have stopped where they were and refuse every goal after it,
        and a goal write has no reply that would say so."""
        wd = self.cfg.watchdog_ms
        silent = time.perf_counter() - self.bus.sent_at
        if wd and silent > wd / 1e3 - WATCHDOG_SLACK_S:
            raise Overrun(f"the host sent the servos nothing for {1e3 * silent:.0f} ms, as long as their bus "
                          f"watchdog ({wd} ms): they have stopped and refuse goals")

    def _start_reply_clock(self) -> float:
        """Now, taken as the last fresh reply's time (the loop starts right after a blocking read)."""
        self._last_fresh, self._misses_since_fresh = time.perf_counter(), 0
        return self._last_fresh

    def _collect(self, row, now: float, report: StreamReport, wait_s: float = 0.0) -> None:
        """Fill ``row``'s measured columns from the replies to its read request, if they have arrived and are
        fresh (read by the servos no more than ``STALE_S`` before the request, by their Realtime Tick: a reply's
        age counts from its reading, and the wait from the request to this collection is the reply's own);
        otherwise count a read miss. Without a fresh reply for the SDK's reply timeout times the bus's attempts
        (as long as a blocking read would have retried), the bus is silent, corrupt or late: BusFault."""
        got = self.bus.collect_telemetry()
        end = now + wait_s
        while got is None and time.perf_counter() < end:
            time.sleep(0.0002)
            got = self.bus.collect_telemetry()
        if got is not None:
            at = time.perf_counter()
            pos, ticks = got
            waited = at - self.bus.requested_at         # in the host's buffer, or on its way: not age
            if max(a.age(at, c) for a, c in zip(self._ages, ticks, strict=True)) <= STALE_S + waited:
                self._last_fresh, self._misses_since_fresh = at, 0
                if pos is None:                         # a status check without read-back
                    return
                meas = np.asarray(pos, dtype=float)
                kj = len(meas)
                _, measured, _, present = log_blocks(kj)
                row[measured] = self.limits.to_rad(meas)
                row[present] = meas
                self._check_following(row, kj)
                return
        report.read_misses += 1
        self._misses_since_fresh += 1
        if now - self._last_fresh > self._overdue_s and self._misses_since_fresh > self.cfg.comm_retries:
            raise BusFault("comm", f"no fresh reply to the present-position reads for "
                                   f"{1e3 * (now - self._last_fresh):.0f} ms (replies missing, corrupt or older "
                                   f"than {1e3 * STALE_S:.0f} ms)")

    def _enable(self, present) -> None:
        """Configure with torque off, hold the present positions, torque on (the bus watchdog is armed later,
        just before the first cycle)."""
        lim = self.limits
        self.bus.configure((lim.lo_ticks, lim.hi_ticks))
        self.bus.write_goals(present)           # hold where it is: torque-on never jumps to a stale goal
        self.bus.set_torque(True)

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
            if self.cfg.watchdog_ms and kind in ("interrupted", "overrun", "settle"):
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
    def _summarise(self, report: StreamReport, rate: float) -> None:
        log = self.log
        if not len(log):
            return
        kj = len(self.cfg.joints)
        lateness = log[:, 5]
        report.late_cycles = int(np.sum(lateness > report.late_threshold_ms))
        report.peak_lateness_ms = float(lateness.max())
        report.mean_lateness_ms = float(lateness.mean())
        report.p99_lateness_ms = float(np.percentile(lateness, 99))
        report.drift_ms = float(lateness[-1])
        starts = log[:, 4]
        report.duration = float(starts[-1] - starts[0])
        if starts[-1] > starts[0]:
            report.achieved_rate = float((len(starts) - 1) / (starts[-1] - starts[0]))
        commanded, measured, goal, _ = log_blocks(kj)
        goals = log[:, goal]
        report.goal_range_ticks = {n: [int(goals[:, i].min()), int(goals[:, i].max())]
                                   for i, n in enumerate(self.cfg.joint_names)}
        traj = log[log[:, 1] == PHASE_PLAN]
        err = traj[:, measured] - traj[:, commanded]
        err = err[~np.isnan(err).any(axis=1)]
        if len(err):
            report.peak_tracking_error = float(np.abs(err).max())
            report.rms_tracking_error = float(np.sqrt(np.mean(err ** 2)))

    def write_log(self, path) -> None:
        """The commanded/measured log as CSV (columns: :attr:`log_columns`), written atomically."""
        buf = io.StringIO()
        np.savetxt(buf, self.log, delimiter=",", header=",".join(self.log_columns), comments="", fmt="%.9g")
        write_atomic(path, buf.getvalue())


def approach_goals(plan: StreamPlan, present, cfg: ServoConfig, limits: JointLimits) -> np.ndarray:
    """The approach's goals (whole ticks, (n, k)) from the ``present`` positions (ticks) to the plan's first
    sample at ``cfg.max_approach_velocity`` (:func:`drivers.approach.approach_plan`): what the stream sends
    before the plan's first goal."""
    first = np.rint(limits.to_ticks(plan.joints[0])).astype(np.int64)
    return np.rint(approach_plan(present, first, cfg.max_approach_velocity, limits, plan.rate)).astype(np.int64)


def _skip(k: int, due: int, n_app: int, n_plan: int, report: StreamReport) -> int:
    """Jump from schedule index ``k`` to ``due`` (never past the final plan sample) and count the indices
    passed over: approach ones in ``approach_skipped_cycles``, plan ones in ``skipped_cycles``."""
    if k < n_plan:
        due = min(due, n_plan - 1)
    report.approach_skipped_cycles += max(0, min(due, n_app) - k)
    report.skipped_cycles += max(0, min(due, n_plan) - max(k, n_app))
    return due


class Overrun(Exception):
    """The host could not keep the rate (bus time over ``max_stall_ms``)."""


class Settle(Exception):
    """The goal or the wrist did not come to rest at the end within ``SETTLE_MAX_S``."""


class NotFollowing(Exception):
    """A servo read back further from its goal than ``max_following_error``."""


#: what stops a stream before its end, as :func:`stop_reason` reports it
STOPS = (KeyboardInterrupt, BusFault, NotFollowing, Overrun, Settle)


def stop_reason(exc, cycle) -> tuple[str, str]:
    """The report's ``stop_kind`` and ``stop_reason`` for one of :data:`STOPS` raised at ``cycle``."""
    if isinstance(exc, KeyboardInterrupt):
        # the command line raises a KeyboardInterrupt carrying ``signum`` for SIGTERM and SIGHUP
        signum = getattr(exc, "signum", None)
        how = "Ctrl-C" if signum is None else signal.Signals(signum).name
        return "interrupted", f"interrupted ({how}) at cycle {cycle}"
    if isinstance(exc, BusFault):
        return exc.kind, f"{exc.kind}: {exc} (cycle {cycle})"
    if isinstance(exc, NotFollowing):
        return "following", f"following: {exc} (cycle {cycle})"
    kind = "overrun" if isinstance(exc, Overrun) else "settle"
    return kind, f"{kind}: {exc}"


__all__ = ["GoalLimiter", "StreamReport", "Streamer", "approach_goals", "sleep_until"]
