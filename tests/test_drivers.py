"""Streaming through the real dynamixel_sdk to emulated servos on a pty: the rate rule, exact resampling, the
limits, the checks before motion, accounting, every fault kind, Ctrl-C and the CLI. Each test checks what the
emulated servos received (the emulator records every packet) and what the report says.

No timing assertions (the bench measures speed). A loaded machine may make the loop skip cycles; the tests
assert what must hold whatever the timing: every goal is the planned sample the log says it sent (or a
counted clamp, which only a skip can cause), and sent + skipped = total.
"""

import dataclasses
import json
import os
import re
import signal
import threading
from pathlib import Path

import numpy as np
import pytest

from drivers.approach import approach_duration
from drivers.bus import DynamixelBus
from drivers.bus_budget import check_rate, cycle_bytes, max_rate
from drivers.config import REALTIME_OFF, load_servos
from drivers.emulator import Emulator
from drivers.limits import check_motion, joint_limits
from drivers.motion import stream_plan
from drivers.protocol2 import XTable as X
from drivers.streamer import PHASE_APPROACH, PHASE_PLAN, SDK_REPLY_TIMEOUT_S, Streamer, approach_goals
from trajgen.errors import InputError, UnreachableError
from trajgen.io.configs import config_path
from trajgen.robot.kinematics import forward_kinematics, trajectory_from_joints
from trajgen.robot.wrist import load_wrist
from trajgen.samples.trajectory import Trajectory

WRIST = load_wrist()
# generous stall budget and no bus watchdog: a loaded test machine must not turn a clean run into a fault
BASE = load_servos(config_path("servos.yaml")).replace(max_stall_ms=5000.0, watchdog_ms=0, comm_retries=5)
LIMITS = joint_limits(BASE, WRIST)
AMP = np.array([0.3, -0.2, 0.25])


def cycloid(t, duration=1.0, amp=AMP):
    """Rest-to-rest joint path q = A (u − sin(2πu) / 2π), u = t / T, and its exact derivatives (orders 0-3):
    velocity and acceleration vanish at both ends; not a polynomial, so resampling is really tested."""
    u = (np.asarray(t, dtype=float) / duration)[:, None]
    w = 2 * np.pi
    return (amp * (u - np.sin(w * u) / w), amp / duration * (1 - np.cos(w * u)),
            amp / duration ** 2 * w * np.sin(w * u), amp / duration ** 3 * w * w * np.cos(w * u))


def samples(duration=1.0, rate=200.0, amp=AMP):
    t = np.arange(int(round(duration * rate)) + 1) / rate
    return (t, *cycloid(t, duration, amp))


def own_rate_plan(duration=1.0, rate=200.0, amp=AMP):
    t, q, qd, qdd, qddd = samples(duration, rate, amp)
    return stream_plan(t, q, qd, qdd, qddd)


def stream(emu, cfg, plan, limits=LIMITS, **kw):
    hook = kw.pop("hook", None)
    with DynamixelBus(emu.port_name, cfg.baud, cfg.joints, retries=cfg.comm_retries) as bus:
        bus.ping_check()
        streamer = Streamer(bus, cfg, limits, hook=hook)
        report = streamer.run(plan, **kw)
    emu.settle()                          # the servos have handled every byte the host sent
    return report, streamer


def fault_at_cycle(emu, kind, cycle=60):
    """A hook that starts fault ``kind`` at the stream's ``cycle`` (0.3 s into a 200 Hz stream): counted in
    the loop's own cycles, so a host slow to start streaming cannot move the fault before the first one."""
    def hook(k, _streamer):
        if k == cycle:
            emu.inject(kind)
    return hook


def torque_on_time(emu):
    return min(t for t, _i, v in emu.torque_writes if v == 1)


def goals_after_torque_on(emu, dxl_id):
    t_on = torque_on_time(emu)
    return np.array([g for g, t in zip(emu.goals[dxl_id], emu.goal_times[dxl_id], strict=True) if t > t_on])


def check_sent_as_logged(emu, cfg, streamer, report):
    """The bus received exactly the logged goals, one sync write per cycle, in order; the hold-in-place goal
    (the present position) came before torque-on."""
    log = streamer.log
    for j in cfg.joints:
        received = goals_after_torque_on(emu, j.id)
        assert np.array_equal(received, log[:, column(streamer, f"goal_{j.name}_ticks")])
    assert report.samples_sent == int(np.sum(log[:, 1] == PHASE_PLAN))


def column(streamer, name):
    return streamer.log_columns.index(name)


def check_plan_goals(streamer, report, expected_ticks):
    """Each plan cycle sent the expected ticks of the sample it logged (±1 tick) unless a clamp acted, and
    clamps only follow skipped cycles; every sample was sent once or counted as skipped."""
    log = streamer.log
    plan = log[log[:, 1] == PHASE_PLAN]
    k = plan[:, 2].astype(int)
    assert np.all(np.diff(k) >= 1)                              # each sample at most once, in order
    assert len(k) + report.skipped_cycles == report.samples_total == len(expected_ticks)
    assert k[-1] == len(expected_ticks) - 1                     # the final sample is never skipped
    goals = plan[:, [column(streamer, f"goal_{n}_ticks") for n in BASE.joint_names]]
    free = plan[:, column(streamer, "clamped")] == 0
    assert np.abs(goals[free] - expected_ticks[k[free]]).max() <= 1
    if report.skipped_cycles == 0:
        assert free.all() and report.velocity_clamps == 0 and report.position_clamps == 0


# ------------------------------------------------------------------------------------------ resampling


def test_quintic_hermite_is_exact_for_quintics_and_c2_at_the_samples():
    from drivers.resample import quintic_hermite

    rng = np.random.default_rng(4)
    coef = rng.normal(size=(6, 2))
    poly = [np.polynomial.Polynomial(coef[:, i]) for i in range(2)]

    def ev(x, order):
        return np.column_stack([p.deriv(order)(x) if order else p(x) for p in poly])

    t = np.sort(rng.uniform(0, 2, 9))
    tau = np.linspace(t[0], t[-1], 777)
    got = quintic_hermite(t, ev(t, 0), ev(t, 1), ev(t, 2), tau)
    for order in range(4):
        scale = np.abs(ev(tau, order)).max()
        assert np.abs(got[order] - ev(tau, order)).max() <= 1e-9 * scale
    # a non-polynomial path: equal to the samples at the sample times; velocity and acceleration continuous
    t = np.linspace(0, 1, 11)
    _, q, qd, qdd, _ = samples(1.0, 10.0)
    eps = 1e-9
    left = quintic_hermite(t, q, qd, qdd, t[1:-1] - eps)
    right = quintic_hermite(t, q, qd, qdd, t[1:-1] + eps)
    at = quintic_hermite(t, q, qd, qdd, t)
    for order, x in enumerate((q, qd, qdd)):
        assert np.abs(at[order] - x).max() <= 1e-12 * np.abs(x).max()
        assert np.abs(left[order] - right[order]).max() <= 1e-6
    # its error on the cycloid is far below a tick (h⁶ f⁽⁶⁾ scale): exact enough for the servos
    tau = np.linspace(0, 1, 1001)
    exact = cycloid(tau)
    got = quintic_hermite(t, q, qd, qdd, tau)
    assert np.abs(got[0] - exact[0]).max() < 1e-4
    assert np.abs(got[2] - exact[2]).max() < 0.05


def test_own_rate_is_not_resampled_and_other_rates_and_speed_scale_are():
    t, q, qd, qdd, qddd = samples(1.0, 200.0)
    own = stream_plan(t, q, qd, qdd, qddd)
    assert not own.resampled and own.rate == pytest.approx(200.0) and len(own) == len(t)
    assert own.joints is q or np.array_equal(own.joints, q)
    same = stream_plan(t, q, qd, qdd, qddd, rate=200.0)
    assert not same.resampled
    up = stream_plan(t, q, qd, qdd, rate=500.0)
    assert up.resampled and up.rate == 500.0 and len(up) == 501
    exact = cycloid(up.tau)
    assert np.abs(up.joints - exact[0]).max() < 1e-4
    slow = stream_plan(t, q, qd, qdd, speed_scale=0.5)
    assert slow.resampled and slow.rate == pytest.approx(200.0) and len(slow) == 401
    exact = cycloid(slow.tau)
    assert np.allclose(slow.joint_velocity, 0.5 * exact[1], atol=1e-6)        # velocities × s
    assert np.allclose(slow.joint_acceleration, 0.25 * exact[2], atol=1e-3)       # accelerations × s²
    assert np.allclose(slow.joint_jerk, 0.125 * exact[3], atol=0.5)      # jerk × s³ (piecewise quintic)
    uneven = t.copy()
    uneven[5] += 0.002
    with pytest.raises(InputError, match="not evenly spaced.*--rate"):
        stream_plan(uneven, q, qd, qdd)
    assert stream_plan(uneven, q, qd, qdd, rate=200.0).resampled


def test_reply_age_from_the_servo_clock_survives_offset_wrap_and_drift():
    from drivers.reply_age import ReplyAge

    age = ReplyAge()
    servo_zero = 12.345                                   # the servo's clock started at another time
    def tick(t):                                          # the servo's Realtime Tick at host time t (s)
        return int((t - servo_zero) * 1e3) % 32768

    assert age.age(100.0, tick(100.0 - 0.0002)) == 0.0   # first reply: the reference
    for k in range(1, 40_000):                            # 40 s at 1 kHz: the 32.768 s tick wraps once
        t = 100.0 + k * 1e-3
        assert age.age(t, tick(t - 0.0003)) <= 0.002      # fresh replies, 0.3 ms in flight
    t = 140.5
    assert age.age(t, tick(t - 0.060)) == pytest.approx(0.060, abs=0.002)   # a reply 60 ms late is old
    drift = ReplyAge()                                     # a servo clock 100 ppm slow: never looks late
    for k in range(0, 600_000, 50):
        t = k * 1e-3
        assert drift.age(t, int(t * (1 - 1e-4) * 1e3) % 32768) <= 0.002


# ------------------------------------------------------------------------------------------ limits and budget


def test_limits_combine_servo_and_wrist_and_refuse_naming_sample_and_joint():
    assert np.array_equal(LIMITS.max_joint_velocity, np.minimum(WRIST.max_joint_velocity, 4.0))
    assert np.array_equal(LIMITS.max_joint_acceleration, WRIST.max_joint_acceleration)
    pitch_lo, pitch_hi = LIMITS.position_limits(1)
    assert -1.7 - 1e-3 <= pitch_lo and pitch_hi <= 1.7 + 1e-3             # servo's ±1.7 inside wrist's ±100°
    assert check_motion(own_rate_plan(), LIMITS) == ["position", "velocity", "acceleration", "jerk"]
    # in 0.18 s: peak speed 2A/T = 3.3 rad/s is allowed, peak acceleration 2πA/T² = 58 rad/s² on yaw is not
    t, q, qd, qdd, qddd = samples(0.18, 500.0)
    with pytest.raises(UnreachableError, match=r"stream sample \d+ \(t = .*joint 'yaw' acceleration .* exceeds"):
        check_motion(stream_plan(t, q, qd, qdd), LIMITS)
    # the cycloid's jerk peaks at A (2π)² / T³ = 11.8 rad/s³ on yaw (T = 1 s): a 10 rad/s³ limit refuses it
    low_jerk = dataclasses.replace(LIMITS, max_joint_jerk=np.array([10.0, 10.0, 10.0]))
    with pytest.raises(UnreachableError, match="joint 'yaw' jerk 1[01].* rad/s³ exceeds its limit 10"):
        check_motion(own_rate_plan(), low_jerk)
    far = own_rate_plan(amp=np.array([0.3, 2.0, 0.25]))                   # pitch to 2 rad: outside ±1.7
    with pytest.raises(UnreachableError, match="joint 'pitch' at .* outside its range"):
        check_motion(far, LIMITS)
    moving = stream_plan(*samples(1.0, 200.0)[:4])
    moving = dataclasses.replace(moving, joint_velocity=moving.joint_velocity + 0.5)
    with pytest.raises(UnreachableError, match="starts moving"):
        check_motion(moving, LIMITS)


def test_bus_budget_counts_the_packets_and_refuses_rates_it_cannot_carry():
    from drivers import protocol2 as p2

    n = 3
    write = p2.instruction_packet(p2.BROADCAST_ID, p2.SYNC_WRITE, bytes(4 + n * 5))
    request = p2.instruction_packet(p2.BROADCAST_ID, p2.SYNC_READ, bytes(4 + n))
    reply16, reply2 = p2.status_packet(1, 0, bytes(16)), p2.status_packet(1, 0, bytes(2))
    assert cycle_bytes(n, True) == len(write) + len(request) + n * len(reply16)
    assert cycle_bytes(n, False) == len(write) + len(request) + n * len(reply2)
    assert 500 <= max_rate(BASE) < 1000                    # 1 Mbps with read-back: 500 Hz yes, 1 kHz no
    check_rate(BASE, 500.0)
    with pytest.raises(InputError, match="more than the bus carries.*1000000 baud"):
        check_rate(BASE, 1000.0)
    check_rate(BASE.replace(baud=4_000_000), 1000.0)


def test_the_streaming_guide_quotes_the_rates_the_budget_allows():
    """The guide's "3 servos with read-back: up to 612 Hz at 1 Mbps, 1.08 kHz at 2 Mbps, 1.74 kHz at 4 Mbps"
    against 90 % of a period over the wire time of those packets (10 bits a byte) and 0.1 ms a transaction."""
    from pathlib import Path

    text = " ".join((Path(__file__).parents[1] / "docs" / "guides" / "streaming.md").read_text().split())
    quoted = re.search(r"3 servos with read-back: up to (\d+) Hz at 1 Mbps, ([\d.]+) kHz at 2 Mbps, ([\d.]+) kHz "
                       r"at 4 Mbps", text)
    assert quoted, "the guide no longer quotes the bus rates"
    for baud, hz, digits in zip((1e6, 2e6, 4e6), (float(quoted[1]), 1e3 * float(quoted[2]), 1e3 * float(quoted[3])),
                                (0, -1, -1), strict=True):
        independent = 0.9 / ((14 + 5 * 3 + 14 + 3 + 3 * (11 + 16)) * 10 / baud + 2 * 100e-6)
        assert max_rate(BASE.replace(baud=int(baud))) == pytest.approx(independent, rel=1e-12)
        assert hz == round(independent, digits)


def test_approach_keeps_acceleration_and_jerk_limits_on_short_moves():
    d = np.array([0.002, 0.0, 0.0])                        # 2 mrad: speed alone would allow 7.5 ms
    T = approach_duration(d, 0.5, LIMITS)
    assert T == pytest.approx(max(np.sqrt(10 / np.sqrt(3) * 0.002 / 40.0), np.cbrt(60 * 0.002 / 2000.0)))
    assert T > 1.875 * 0.002 / 0.5


# ------------------------------------------------------------------------------------------ streaming


def test_skipping_accounts_for_every_sample_exactly_once():
    from drivers.streamer import StreamReport, _skip

    rng = np.random.default_rng(0)
    for _ in range(300):
        n_app, n_traj = int(rng.integers(0, 20)), int(rng.integers(1, 50))
        n_plan = n_app + n_traj
        report = StreamReport(samples_total=n_traj)
        k, sent, sent_app, last = 0, 0, 0, None
        while k < n_plan:                                   # the loop's walk through the schedule
            if rng.random() < 0.3:
                k = _skip(k, k + int(rng.integers(1, 12)), n_app, n_plan, report)
            sent += n_app <= k < n_plan
            sent_app += k < n_app
            last = k
            k += 1
        assert sent + report.skipped_cycles == n_traj
        assert sent_app + report.approach_skipped_cycles == n_app
        assert last == n_plan - 1                          # the final sample is always sent



@pytest.mark.parametrize("rate", [200.0, 500.0])
def test_clean_run_sends_exactly_the_planned_samples_at_their_own_rate(rate, tmp_path):
    plan = own_rate_plan(1.0, rate)
    assert not plan.resampled
    expected = np.rint(LIMITS.to_ticks(plan.joints))
    with Emulator(cpu=1 if os.cpu_count() > 1 else None) as emu:
        report, streamer = stream(emu, BASE, plan, log_path=tmp_path / "log.csv")
        check_sent_as_logged(emu, BASE, streamer, report)
        assert emu.limit_violations == 0
    assert report.stop_reason is None and report.stop_kind is None
    assert report.rate == pytest.approx(rate) and report.resampled is False
    assert report.samples_total == len(plan)
    assert report.samples_sent + report.skipped_cycles == report.samples_total
    check_plan_goals(streamer, report, expected)
    log = np.loadtxt(tmp_path / "log.csv", delimiter=",", skiprows=1, ndmin=2)
    assert np.allclose(log, streamer.log, rtol=1e-8, atol=1e-9, equal_nan=True)   # %.9g in the file
    meas = log[:, [column(streamer, f"meas_{n}") for n in BASE.joint_names]]
    assert np.isnan(meas).any(axis=1).sum() == report.read_misses      # read back, except the counted misses
    assert report.read_misses < len(log)          # a clean run had fresh replies (else: a comm fault)
    assert report.peak_tracking_error is not None and report.peak_tracking_error < 0.2
    assert json.loads(report.to_json())["stop_reason"] is None


def test_rate_500_on_100hz_trajectory_is_within_a_tick_of_the_exact_path():
    t, q, qd, qdd, _ = samples(1.0, 100.0)
    plan = stream_plan(t, q, qd, qdd, rate=500.0)
    assert plan.resampled and len(plan) == 501
    exact = cycloid(plan.tau)
    assert np.abs(plan.joint_acceleration - exact[2]).max() < 0.05                # exact accelerations, not a polyline's
    assert np.all(np.abs(plan.joint_acceleration) <= LIMITS.max_joint_acceleration)
    check_motion(plan, LIMITS)
    with Emulator() as emu:
        report, streamer = stream(emu, BASE, plan)
        check_sent_as_logged(emu, BASE, streamer, report)
    assert report.stop_reason is None and report.resampled and report.rate == 500.0
    assert report.peak_joint_acceleration == pytest.approx(np.abs(plan.joint_acceleration).max(axis=0).tolist())
    check_plan_goals(streamer, report, LIMITS.to_ticks(exact[0]))         # vs the exact path, ±1 tick


def test_approach_ramps_smoothly_from_present_position():
    cfg = BASE
    plan = own_rate_plan(0.5, 500.0)
    start = {1: 2048 + 400, 2: 2048 - 300, 3: 2048}
    with Emulator(initial_positions=start) as emu:
        report, streamer = stream(emu, cfg, plan)
        first_goals = {i: emu.goals[i][0] for i in cfg.ids}
    assert report.stop_reason is None
    assert first_goals == start                                     # hold in place before torque-on
    dist = 400 / cfg.joints[0].ticks_per_rad
    assert report.approach_duration == pytest.approx(1.875 * dist / cfg.max_approach_velocity, abs=1 / plan.rate)
    n = report.approach_samples
    s = np.arange(1, n + 1) / n
    s = s ** 3 * (10 - 15 * s + 6 * s ** 2)
    present = np.array([start[i] for i in cfg.ids])
    target = np.rint(LIMITS.to_ticks(plan.joints[0]))
    expected = np.rint(present + (target - present) * s[:, None])
    log = streamer.log
    app = log[log[:, 1] == PHASE_APPROACH]
    k = app[:, 2].astype(int)
    assert len(k) + report.approach_skipped_cycles == n
    free = app[:, column(streamer, "clamped")] == 0
    goal_cols = [column(streamer, f"goal_{n}_ticks") for n in cfg.joint_names]
    assert np.array_equal(app[free][:, goal_cols], expected[k[free]])  # the quintic's own goals
    assert np.abs(np.diff(expected, axis=0)).max() <= cfg.max_approach_velocity / plan.rate * LIMITS.ticks_per_rad[0] + 1
    assert abs(expected[0] - present).max() <= 1 and abs(expected[-1] - expected[-2]).max() <= 1   # rest to rest


def test_runtime_clamps_are_a_counted_safety_net():
    t = np.arange(501) / 500.0
    joints = np.column_stack([6.0 * np.sin(2 * np.pi * t), 3.0 * t, -20.0 * t])   # far beyond the limits
    z = np.zeros_like(joints)
    plan = stream_plan(t, joints, z, z)                                  # unchecked on purpose
    with Emulator() as emu:
        report, _ = stream(emu, BASE, plan)
        goals = {i: np.array(emu.goals[i]) for i in BASE.ids}
        assert emu.limit_violations == 0
    step = LIMITS.max_step_ticks(500.0)
    for i, dxl_id in enumerate(BASE.ids):
        g = goals[dxl_id]
        assert g.min() >= LIMITS.lo_ticks[i] and g.max() <= LIMITS.hi_ticks[i]
        assert np.abs(np.diff(g)).max() <= step[i]
    assert goals[2].max() == LIMITS.hi_ticks[1]                           # ran into the limit, not past it
    assert report.stop_reason is None and report.position_clamps > 0 and report.velocity_clamps > 0


def test_limit_registers_mode_and_return_delay_written_with_torque_off():
    with Emulator() as emu:
        stream(emu, BASE, own_rate_plan(0.2, 200.0))
        assert emu.register(2, X.OPERATING_MODE) == 3
        assert emu.register(2, X.MIN_POSITION_LIMIT) == LIMITS.lo_ticks[1]
        assert emu.register(2, X.MAX_POSITION_LIMIT) == LIMITS.hi_ticks[1]
        assert emu.register(1, X.OPERATING_MODE) == 4
        assert all(emu.register(i, X.RETURN_DELAY_TIME) == 0 for i in BASE.ids)
        eeprom = [r for r in emu.records if r.instruction == "write" and r.address < X.EEPROM_END
                  and r.address != X.TORQUE_ENABLE[0]]
        assert eeprom and all(r.t < torque_on_time(emu) for r in eeprom)


FAULT_STOP = {"silence": "comm", "crc": "comm", "late": ("comm", "overrun"), "hwerror": "hardware",
              "vanish": "port"}


@pytest.mark.parametrize("kind", sorted(FAULT_STOP))
def test_fault_stops_stream_and_applies_torque_off(kind, tmp_path):
    cfg = BASE.replace(stop_policy="torque_off", max_stall_ms=150.0)
    at_start = {}
    inject = None

    def hook(k, streamer):
        if k == 0:
            at_start["retried"] = streamer.bus.retried
        inject(k, streamer)

    with Emulator() as emu:
        inject = fault_at_cycle(emu, kind)
        report, streamer = stream(emu, cfg, own_rate_plan(2.0, 200.0), log_path=tmp_path / "log.csv", hook=hook)
        t_fault = emu.fault_time(kind)
        goal_times = emu.goal_times[1]
        torque_writes = emu.torque_writes
        torque_on = [emu.torque(i) for i in cfg.ids] if kind != "vanish" else None
    expected = FAULT_STOP[kind]
    assert report.stop_kind in (expected if isinstance(expected, tuple) else (expected,)), report.stop_reason
    assert report.stop_reason and report.samples_sent < report.samples_total
    assert t_fault is not None
    assert (tmp_path / "log.csv").is_file() and len(streamer.log) > 0
    assert report.retries == streamer.bus.retried - at_start["retried"]     # every retry of the run, as the bus counts
    if kind == "vanish":
        assert "not applied" in report.stop_action
        assert all(gt <= t_fault for gt in goal_times)              # nothing reached the servos afterwards
    else:
        assert report.stop_action == "torque off"
        offs = [tw for tw in torque_writes if tw[2] == 0 and tw[0] > t_fault]
        assert {i for _t, i, _v in offs} == set(cfg.ids) or kind == "hwerror"
        assert torque_on == [False, False, False]
        t_off = max(tw[0] for tw in torque_writes if tw[2] == 0)
        assert all(gt <= t_off for gt in goal_times)                # no goal after the torque-off


def test_a_host_stall_longer_than_the_reply_timeout_is_not_a_bus_fault():
    """The loop stalls 0.2 s once (a virtual machine's pause), longer than (retries + 1) SDK timeouts: the
    replies missed are those of the one request sent before, and the stream goes on (a silent bus, which
    leaves every cycle's request unanswered, still stops it: the fault tests above)."""
    import time

    cfg = BASE.replace(comm_retries=2)
    assert 0.2 > (cfg.comm_retries + 1) * SDK_REPLY_TIMEOUT_S

    def stall(cycle, _streamer):
        if cycle == 150:
            time.sleep(0.2)

    with Emulator() as emu:
        report, _ = stream(emu, cfg, own_rate_plan(2.0, 200.0), hook=stall)
    assert report.stop_reason is None
    assert report.samples_sent + report.skipped_cycles == report.samples_total and report.skipped_cycles >= 30


@pytest.mark.parametrize("kind", ["silence", "late", "hwerror"])
def test_faults_stop_the_stream_without_read_back_too(kind):
    cfg = BASE.replace(stop_policy="torque_off", read_back=False)
    with Emulator() as emu:
        report, streamer = stream(emu, cfg, own_rate_plan(2.0, 200.0), hook=fault_at_cycle(emu, kind))
        torque_on = [emu.torque(i) for i in cfg.ids]
    expected = FAULT_STOP[kind]
    assert report.stop_kind in (expected if isinstance(expected, tuple) else (expected,)), report.stop_reason
    assert report.samples_sent < report.samples_total and report.stop_action == "torque off"
    assert torque_on == [False, False, False]
    assert np.isnan(streamer.log[:, column(streamer, "meas_yaw")]).all()      # no read-back: nothing measured


@pytest.mark.parametrize("rate", [12.5, 25.0, 40.0])
def test_at_a_low_rate_the_read_back_is_fresh_and_a_late_bus_still_stops_the_stream(rate):
    """Below 50 Hz a reply waits longer than STALE_S in the host's buffer before the next cycle collects it:
    that wait is the reply's own, not a sign of a late bus, so every cycle's measurement is filled; replies
    delivered late (60 ms, later than the next request) still stop the stream."""
    plan = own_rate_plan(1.0, rate)
    with Emulator() as emu:
        report, streamer = stream(emu, BASE, plan)
    assert report.stop_reason is None and report.read_misses == 0
    assert np.isfinite(streamer.log[:, column(streamer, "meas_yaw")]).all()     # the last cycle's included
    if rate > 20.0:        # at 12.5 Hz a reply 60 ms late still comes within its period: an answer, in time
        with Emulator() as emu:
            report, _ = stream(emu, BASE, own_rate_plan(2.0, rate), hook=fault_at_cycle(emu, "late", 5))
        assert report.stop_kind in ("comm", "overrun") and report.samples_sent < report.samples_total


@pytest.mark.parametrize("ms", [10, 90, 2560])
def test_the_bus_watchdog_is_whole_servo_units(tmp_path, ms):
    """The servos count the watchdog in 20 ms units: 90 ms would be 80 or 100 on the bus, and the loop's own
    check of the host's silence would be against the wrong one, so it is refused, as is a length out of range."""
    with pytest.raises(InputError, match=r"watchdog_ms must be 0 \(off\) or a multiple of 20 from 20 to 2540"):
        load_servos(_servos_file(tmp_path, watchdog_ms=ms))
    assert load_servos(_servos_file(tmp_path, watchdog_ms=120)).watchdog_ms == 120


def test_a_rate_whose_periods_outlast_the_bus_watchdog_is_refused_before_anything_moves():
    """With the bus watchdog on, a servo that hears nothing for watchdog_ms stops and refuses every goal after
    it, and a goal write has no reply to tell the host. So a rate is refused unless two periods fit in the
    watchdog; at the floor itself (20 Hz) the servos follow. Run below it anyway (5 Hz under 100 ms, bypassing
    the check), the stream stops at its first silence as long as the watchdog, before a refused goal."""
    cfg = BASE.replace(watchdog_ms=100)
    check_rate(cfg, 20.0)
    with pytest.raises(InputError, match=r"^5 Hz is too slow for the bus watchdog: .* raise the rate to 20 Hz"):
        check_rate(cfg, 5.0)
    with Emulator() as emu:
        report, streamer = stream(emu, cfg, own_rate_plan(2.0, 20.0))
    present = streamer.log[:, column(streamer, "present_yaw_ticks")]
    assert report.stop_reason is None and np.ptp(present) > 50
    with Emulator() as emu:
        report, _ = stream(emu, cfg, own_rate_plan(2.0, 5.0))
    assert report.stop_kind == "overrun" and "bus watchdog" in report.stop_reason and report.samples_sent <= 1


@pytest.mark.parametrize("stall_s, stops", [(0.15, True), (0.04, False)])
def test_a_host_stall_that_outlasts_the_bus_watchdog_stops_the_stream(stall_s, stops):
    """The loop stalls once (a virtual machine's pause). Longer than the 100 ms bus watchdog, the servos have
    stopped and refuse every later goal, which no reply would report: the stream stops there (overrun) and
    clears the watchdog. Shorter, the stream goes on to the end."""
    import time

    def stall(cycle, _streamer):
        if cycle == 40:
            time.sleep(stall_s)

    cfg = BASE.replace(watchdog_ms=100)
    with Emulator() as emu:
        report, _ = stream(emu, cfg, own_rate_plan(1.0, 100.0), hook=stall)
        watchdog = [emu.register(i, X.BUS_WATCHDOG) for i in cfg.ids]
    if stops:
        assert report.stop_kind == "overrun" and "bus watchdog (100 ms)" in report.stop_reason
        assert report.samples_sent < report.samples_total and watchdog == [0, 0, 0]      # cleared on the stop
    else:
        assert report.stop_reason is None and report.samples_sent + report.skipped_cycles == report.samples_total


def test_a_servo_further_from_its_goal_than_max_following_error_stops_the_stream():
    """The read-back of each cycle against the goal that cycle sent: the emulated servo (a first-order lag of
    time constant tau) trails a goal moving at v by about v·(tau + one period) when it is read. A bound below
    that stops the stream (following, with the joint named) and applies the stop policy; one well above it
    lets the stream run to its end; and without read-back the bound is refused, as it could measure nothing."""
    plan = own_rate_plan(2.0, 200.0)
    with Emulator() as emu:
        lag = float(np.abs(plan.joint_velocity).max()) * (emu.tau + 1 / 200.0)
        report, streamer = stream(emu, BASE.replace(max_following_error=0.2 * lag, stop_policy="torque_off"), plan)
        torque = [emu.torque(i) for i in BASE.ids]
    assert report.stop_kind == "following" and "max_following_error" in report.stop_reason
    assert report.samples_sent < report.samples_total and torque == [False, False, False]
    with Emulator() as emu:
        report, streamer = stream(emu, BASE.replace(max_following_error=5 * lag + 0.01), plan)
    measured = streamer.log[:, [column(streamer, f"meas_{n}") for n in BASE.joint_names]]
    sent = streamer.log[:, [column(streamer, f"cmd_{n}") for n in BASE.joint_names]]
    assert report.stop_reason is None and np.nanmax(np.abs(measured - sent)) <= 5 * lag + 0.01
    with pytest.raises(InputError, match="max_following_error needs read_back: true"):
        BASE.replace(read_back=False, max_following_error=0.1)


def test_hold_policy_keeps_last_goal_after_silence():
    with Emulator() as emu:
        report, _ = stream(emu, BASE.replace(stop_policy="hold"), own_rate_plan(2.0, 200.0),
                           hook=fault_at_cycle(emu, "silence"))
        t_fault = emu.fault_time("silence")
        goals, times = np.array(emu.goals[2]), np.array(emu.goal_times[2])
        torque = emu.torque(2)
    assert report.stop_kind == "comm" and report.stop_action == "hold last goal"
    after = goals[times > t_fault]
    # goals go on until the fault is detected (no fresh reply for (retries + 1) SDK timeouts), then only the
    # hold re-send
    overdue = (BASE.comm_retries + 1) * SDK_REPLY_TIMEOUT_S
    assert 1 <= len(after) <= overdue * 200.0 + 3
    assert goals[-1] == goals[-2]             # the hold re-sends the last goal, it does not move
    assert torque


@pytest.mark.parametrize("kind", ["silence", "late", "hwerror"])
def test_fault_on_the_first_read_of_present_positions_moves_nothing(kind, tmp_path):
    with Emulator() as emu:
        with DynamixelBus(emu.port_name, BASE.baud, BASE.joints, retries=1) as bus:
            bus.ping_check()
            emu.inject(kind)
            report = Streamer(bus, BASE, LIMITS).run(own_rate_plan(), log_path=tmp_path / "log.csv")
        emu.settle()
        assert all(len(g) == 0 for g in emu.goals.values()) and emu.torque_writes == []
    assert report.stop_kind == ("hardware" if kind == "hwerror" else "comm")   # late: older than the SDK waits
    assert "before motion" in report.stop_reason and report.samples_sent == 0
    assert (tmp_path / "log.csv").read_text().startswith("cycle,phase,sample")


def _interrupt_by_signal(at_cycle):
    def hook(k, _streamer):
        if k == at_cycle:
            signal.raise_signal(signal.SIGINT)    # the real SIGINT path: Python raises KeyboardInterrupt
    return hook


def _interrupt_from_thread(at_cycle, delay):
    def hook(k, _streamer):
        if k == at_cycle:
            threading.Timer(delay, os.kill, (os.getpid(), signal.SIGINT)).start()
    return hook


@pytest.mark.parametrize("hook", [_interrupt_by_signal(40), _interrupt_from_thread(5, 0.15)],
                         ids=["raise_signal", "kill_from_thread"])
def test_ctrl_c_stops_safely_and_bus_stays_usable(hook, tmp_path):
    cfg = BASE.replace(stop_policy="torque_off")
    plan = own_rate_plan(3.0, 200.0)
    with Emulator() as emu:
        with DynamixelBus(emu.port_name, cfg.baud, cfg.joints, retries=cfg.comm_retries) as bus:
            bus.ping_check()
            report = Streamer(bus, cfg, LIMITS, hook=hook).run(plan, log_path=tmp_path / "log.csv")
            assert len(bus.read_positions()) == 3            # port.is_using was reset: the SDK still works
        assert not any(emu.torque(i) for i in cfg.ids)
        n_goals = len(emu.goals[1])
    assert report.stop_kind == "interrupted" and report.stop_action == "torque off"
    assert n_goals < report.samples_total
    assert (tmp_path / "log.csv").is_file()


def test_dry_run_moves_nothing():
    with Emulator(initial_positions={1: 2500}) as emu:
        report, _ = stream(emu, BASE, own_rate_plan(0.5, 200.0), dry_run=True)
        assert all(len(g) == 0 for g in emu.goals.values())
        assert emu.torque_writes == []
    assert report.dry_run and report.approach_samples > 0 and report.samples_sent == 0


def test_start_outside_limits_is_refused():
    with Emulator(initial_positions={2: 4000}) as emu:       # pitch beyond +1.7 rad
        with pytest.raises(InputError, match="outside its limits"):
            stream(emu, BASE, own_rate_plan(0.2, 200.0))
        emu.settle()
        assert all(len(g) == 0 for g in emu.goals.values()) and emu.torque_writes == []


def test_realtime_settings_are_restored_and_a_refusal_is_one_warning(monkeypatch):
    import gc

    from drivers import realtime
    from drivers.config import RealtimeSettings

    before = os.sched_getscheduler(0), os.sched_getparam(0), os.sched_getaffinity(0), gc.isenabled()
    cpu = min(os.sched_getaffinity(0))
    with realtime.realtime_section(RealtimeSettings(priority=10, cpu=cpu)) as got:
        assert not gc.isenabled() and got.gc_frozen and got.cpu == cpu
        assert os.sched_getaffinity(0) == {cpu}
        if got.priority is not None:
            assert os.sched_getscheduler(0) == os.SCHED_FIFO and os.sched_getparam(0).sched_priority == 10
    assert (os.sched_getscheduler(0), os.sched_getparam(0), os.sched_getaffinity(0), gc.isenabled()) == before

    def refuse(*_args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(realtime.os, "sched_setscheduler", refuse)
    monkeypatch.setattr(realtime, "_lock_memory", lambda: refuse())
    lines = []
    with realtime.realtime_section(RealtimeSettings(), lines.append) as got:
        assert got.priority is None and not got.memory_locked and got.gc_frozen
    assert len(lines) == 1 and "SCHED_FIFO" in lines[0] and "mlockall" in lines[0] and "\n" not in lines[0]
    with realtime.realtime_section(REALTIME_OFF, lines.append) as got:
        assert not got.gc_frozen and gc.isenabled()
    assert len(lines) == 1


# ------------------------------------------------------------------------------------------ config


def test_config_rejects_unknown_renamed_and_bad_keys(tmp_path):
    import yaml

    from drivers.config import from_dict

    data = yaml.safe_load(config_path("servos.yaml").read_text())
    assert "rate" not in data                                  # the shipped default: the trajectory's own rate
    with pytest.raises(InputError, match="unknown key.*bauds"):
        from_dict({**data, "bauds": 1})
    with pytest.raises(InputError, match="rate_hz.* renamed: use rate"):
        from_dict({**data, "rate_hz": 500})
    renamed = dict(data["joints"][0], velocity_limit=4.0)
    with pytest.raises(InputError, match="velocity_limit.* renamed: use max_joint_velocity"):
        from_dict({**data, "joints": [renamed] + data["joints"][1:]})
    with pytest.raises(InputError, match="direction"):
        from_dict({**data, "joints": [dict(data["joints"][0], direction=2)] + data["joints"][1:]})
    with pytest.raises(InputError, match="id 1"):
        from_dict({**data, "joints": [data["joints"][0], dict(data["joints"][1], id=1), data["joints"][2]]})
    with pytest.raises(InputError, match="operating mode 3"):
        from_dict({**data, "joints": [dict(data["joints"][0], operating_mode=3)] + data["joints"][1:]})
    with pytest.raises(InputError, match="priority must be a SCHED_FIFO priority"):
        from_dict({**data, "realtime": {"priority": 120}})
    with pytest.raises(InputError, match="unknown key.*prio"):
        from_dict({**data, "realtime": {"prio": 50}})
    assert from_dict({**data, "realtime": False}).realtime == REALTIME_OFF
    assert from_dict({**data, "rate": 250}).rate == 250.0
    bad = tmp_path / "servos.yaml"
    bad.write_bytes(b"port: \xff\xfe\n")
    with pytest.raises(InputError, match="servo config .* not UTF-8"):
        load_servos(bad)


# ------------------------------------------------------------------------------------------ CLI


def _write_traj(path, duration=1.5, rate=200.0, amp=AMP, joints=True):
    t, q, qd, qdd, _ = samples(duration, rate, amp)
    traj = trajectory_from_joints(WRIST, t, q, qd, qdd)
    if not joints:
        traj = Trajectory(traj.t, traj.q, traj.omega, traj.alpha)
    traj.save(path)
    return path


@pytest.fixture(scope="module")
def traj_file(tmp_path_factory):
    return _write_traj(tmp_path_factory.mktemp("stream") / "traj.csv")


def _servos_file(tmp_path, **changes):
    import yaml

    data = yaml.safe_load(config_path("servos.yaml").read_text())
    data.update({"watchdog_ms": 0, **changes})
    path = tmp_path / "servos.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def _main(argv):
    from trajgen.app.cli import main

    return main(argv)


def test_cli_clean_run_writes_json_and_log(traj_file, tmp_path):
    rc = _main(["stream", str(traj_file), "--emulate", "--servos", _servos_file(tmp_path, max_stall_ms=5000),
                "--json", str(tmp_path / "r.json"), "--log", str(tmp_path / "log.csv")])
    report = json.loads((tmp_path / "r.json").read_text())
    assert rc == 0 and report["stop_reason"] is None
    assert report["rate"] == pytest.approx(200.0) and report["resampled"] is False
    assert report["samples_total"] == 301
    assert report["samples_sent"] + report["skipped_cycles"] == report["samples_total"]
    assert report["limits_checked"] == ["position", "velocity", "acceleration"]
    assert (tmp_path / "log.csv").is_file()


def test_cli_fills_joints_from_the_wrist_and_resamples_at_rate(tmp_path):
    src = _write_traj(tmp_path / "noj.csv", 1.0, 100.0, joints=False)
    traj = Trajectory.load(src)
    assert traj.joints is None
    with Emulator() as emu:
        rc = _main(["stream", str(src), "--port", emu.port_name, "--rate", "250", "--log", str(tmp_path / "l.csv"),
                    "--json", str(tmp_path / "r.json"), "--servos", _servos_file(tmp_path, max_stall_ms=5000)])
        emu.settle()
        goals = np.column_stack([goals_after_torque_on(emu, i) for i in BASE.ids])
    report = json.loads((tmp_path / "r.json").read_text())
    assert rc == 0 and report["resampled"] and report["rate"] == 250.0 and report["samples_total"] == 251
    log = np.loadtxt(tmp_path / "l.csv", delimiter=",", skiprows=1, ndmin=2)
    plan = log[:, 1] == PHASE_PLAN
    tau = log[plan, 2] / 250.0
    # independent of the IK: the wrist's forward kinematics of the goals sent is the planned orientation
    q_sent = forward_kinematics(WRIST, LIMITS.to_rad(goals[plan]))
    q_true = forward_kinematics(WRIST, cycloid(tau)[0])
    angle = 2 * np.arcsin(np.clip(np.linalg.norm(q_sent - q_true * np.sign(np.sum(q_sent * q_true, axis=1,
                                                                                      keepdims=True)), axis=1) / 2, 0, 1))
    assert angle.max() <= 3 * 0.5 / LIMITS.ticks_per_rad[0] + 1e-4          # three joints, half a tick each


def test_cli_unwritable_outputs_exit_2_before_the_bus_sees_anything(traj_file, tmp_path, capsys):
    with Emulator() as emu:
        for opt, name in (("--log", "/proc/trajgen-out.csv"), ("--json", "/proc/trajgen-out.json")):
            rc = _main(["stream", str(traj_file), "--port", emu.port_name, opt, name])
            emu.settle()
            err = capsys.readouterr().err.strip().splitlines()
            assert rc == 2 and len(err) == 1 and opt in err[0]
        assert emu.packets_received == 0 and emu.torque_writes == [] and all(not g for g in emu.goals.values())


def test_cli_outputs_that_are_inputs_or_each_other_exit_2_before_the_bus_sees_anything(tmp_path, capsys):
    """--log and --json are checked against every input (the trajectory, --servos, also through a symlink)
    and each other before anything is read or sent; the inputs stay as they were."""
    traj_file = _write_traj(tmp_path / "traj.csv")
    servos = tmp_path / "servos.csv"                     # a servo config named like a log
    servos.write_text(Path(_servos_file(tmp_path)).read_text())
    (tmp_path / "traj.json").symlink_to(traj_file)
    (tmp_path / "old.csv").write_text("a log from before\n")
    (tmp_path / "old.json").symlink_to(tmp_path / "old.csv")
    before = {p: p.read_bytes() for p in (traj_file, servos, tmp_path / "old.csv")}
    with Emulator() as emu:
        cases = [(["--log", str(traj_file)], "is the trajectory to stream"),
                 (["--json", str(tmp_path / "traj.json")], "is the trajectory to stream"),
                 (["--servos", str(servos), "--log", str(servos)], "is the servo config (--servos)"),
                 (["--log", str(tmp_path / "old.csv"), "--json", str(tmp_path / "old.json")], "is also --log's file"),
                 (["--log", str(tmp_path / "l.txt")], "--log " + str(tmp_path / "l.txt") + " must end in .csv"),
                 (["--json", str(tmp_path / "r.csv")], "--json " + str(tmp_path / "r.csv") + " must end in .json")]
        for argv, phrase in cases:
            assert _main(["stream", str(traj_file), "--port", emu.port_name, *argv]) == 2
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and phrase in err[0], err
            assert "must end in" in phrase or err[0].endswith(": choose another file name") or "for one" in err[0]
        emu.settle()
        assert emu.packets_received == 0
    assert {p: p.read_bytes() for p in before} == before
    assert not (tmp_path / "l.txt").exists() and not (tmp_path / "r.csv").exists()


def test_cli_a_speed_scale_whose_stream_would_not_fit_in_memory_is_one_line(traj_file, tmp_path, capsys,
                                                                           monkeypatch):
    """The stream plan's samples are counted before they are allocated, with the planner's memory check:
    --speed-scale 1e-9 (a 1.5 s trajectory over 47 years) is refused in one line, nothing sent; on a machine
    of 10 MB so is 0.01 (30 001 samples), and 0.5 is not."""
    with Emulator() as emu:
        assert _main(["stream", str(traj_file), "--port", emu.port_name, "--speed-scale", "1e-9"]) == 2
        emu.settle()
        assert emu.packets_received == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("trajgen stream: error: --speed-scale 1e-09 stretches the 1.5 s")
    assert "300,000,000,001 stream samples" in err[0] and "would not fit in this machine's memory" in err[0]
    from trajgen.splines import orientation_spline

    monkeypatch.setattr(orientation_spline, "_physical_memory", lambda: 10_000_000)
    servos = _servos_file(tmp_path)
    assert _main(["stream", str(traj_file), "--emulate", "--dry-run", "--servos", servos, "--speed-scale", "0.01"]) == 2
    assert "30,001 stream samples" in capsys.readouterr().err
    assert _main(["stream", str(traj_file), "--emulate", "--dry-run", "--servos", servos, "--speed-scale", "0.5"]) == 0


def test_a_fault_after_the_motion_or_at_no_finite_time_is_refused(tmp_path, capsys):
    """A fault time counts from the first goal: it must fall within the approach (from where the emulated
    servos start) and the trajectory, else it would never fire; an infinite one never does either."""
    from drivers.prepare import prepare
    from trajgen.app.stream_command import check_fault_times

    t, q, qd, qdd, _ = samples(1.5, 200.0)
    src = tmp_path / "away.csv"
    trajectory_from_joints(WRIST, t, q + [0.3, 0.0, 0.0], qd, qdd).save(src)     # starts 0.3 rad from zero
    ready = prepare(Trajectory.load(src), BASE, WRIST)
    n_app = len(approach_goals(ready.plan, [j.zero_offset_ticks for j in BASE.joints], BASE, ready.limits))
    assert n_app > 0
    end = (n_app + 300) / 200.0
    check_fault_times([("silence", 0.0), ("crc", end)], ready, BASE)
    with pytest.raises(InputError, match=rf"would start {end + 0.01:g} s after the first goal, after the motion "
                                         rf"has ended \(it lasts {end:.4g} s: a {n_app / 200:.4g} s approach"):
        check_fault_times([("silence", end + 0.01)], ready, BASE)
    for fault, phrase in (("silence@100", "it lasts 1.5 s), so it would never fire; give a time from 0 to 1.5 s"),
                          ("late@inf", "SECONDS must be a finite time after the first goal")):
        assert _main(["stream", str(_write_traj(tmp_path / "t.csv")), "--emulate", "--fault", fault,
                      "--json", str(tmp_path / "r.json")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and phrase in err[0], err
    assert not (tmp_path / "r.json").exists()


def test_cli_trajectory_beyond_acceleration_limit_refused_before_motion(tmp_path, capsys):
    fast = _write_traj(tmp_path / "fast.csv", 0.18, 300.0)              # peak yaw acceleration 58 rad/s²
    with Emulator() as emu:
        rc = _main(["stream", str(fast), "--port", emu.port_name, "--json", str(tmp_path / "r.json")])
        emu.settle()
        err = capsys.readouterr().err.strip().splitlines()
        assert emu.packets_received == 0 and emu.torque_writes == []
    assert rc == 2 and len(err) == 1 and "acceleration" in err[0] and "'yaw'" in err[0] and "sample" in err[0]
    assert not (tmp_path / "r.json").exists()
    # half the speed brings it to 58 / 4 ≈ 15 rad/s²: it streams
    rc = _main(["stream", str(fast), "--emulate", "--speed-scale", "0.5", "--json", str(tmp_path / "r.json"),
                "--servos", _servos_file(tmp_path, max_stall_ms=5000)])
    report = json.loads((tmp_path / "r.json").read_text())
    assert rc == 0 and report["resampled"] and max(report["peak_joint_acceleration"]) <= 40.0


def test_cli_rate_beyond_the_bus_is_refused(traj_file, capsys):
    assert _main(["stream", str(traj_file), "--emulate", "--rate", "2000"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "more than the bus carries" in err[0]


def test_cli_servo_of_another_model_is_refused_before_motion(traj_file, tmp_path, capsys):
    """servos.yaml names the model; a servo answering with another model number (its registers and units
    differ) is refused with one line naming it, before any torque-enable or goal."""
    assert all(j.model_number == 1020 for j in BASE.joints)     # the shipped config: XM430-W350
    with Emulator(model_number=1060) as emu:                     # XL430-W250 answers instead
        rc = _main(["stream", str(traj_file), "--port", emu.port_name, "--json", str(tmp_path / "r.json")])
        emu.settle()
        assert emu.torque_writes == [] and all(not g for g in emu.goals.values())
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "model number 1060" in err[0] and "1020" in err[0]


def test_cli_fault_before_motion_exits_1_with_nothing_sent(traj_file, tmp_path):
    with Emulator() as emu:
        emu.inject("hwerror")
        rc = _main(["stream", str(traj_file), "--port", emu.port_name, "--json", str(tmp_path / "r.json"),
                    "--log", str(tmp_path / "l.csv")])
        emu.settle()
        assert emu.torque_writes == [] and all(not g for g in emu.goals.values())
    report = json.loads((tmp_path / "r.json").read_text())
    assert rc == 1 and report["stop_kind"] == "hardware" and "before motion" in report["stop_reason"]
    assert (tmp_path / "l.csv").is_file()


@pytest.mark.parametrize("kind", ["silence", "crc", "late", "hwerror", "vanish"])
def test_cli_fault_exits_1_and_keeps_log(kind, traj_file, tmp_path):
    rc = _main(["stream", str(traj_file), "--emulate", "--fault", f"{kind}@0.2",
                "--servos", _servos_file(tmp_path, max_stall_ms=150),
                "--json", str(tmp_path / "r.json"), "--log", str(tmp_path / "log.csv")])
    report = json.loads((tmp_path / "r.json").read_text())
    assert rc == 1 and report["stop_reason"], report
    assert (tmp_path / "log.csv").is_file()


def test_cli_ctrl_c_exits_130(traj_file, tmp_path, monkeypatch):
    import drivers.streamer as streamer_module

    original = streamer_module.Streamer.__init__

    def with_interrupt(self, *args, **kw):
        original(self, *args, **kw)
        self.hook = _interrupt_by_signal(20)

    monkeypatch.setattr(streamer_module.Streamer, "__init__", with_interrupt)
    # the interrupt is the only fault: retries and stall allowance absorb a busy machine's late replies
    rc = _main(["stream", str(traj_file), "--emulate", "--json", str(tmp_path / "r.json"),
                "--servos", _servos_file(tmp_path, max_stall_ms=5000, comm_retries=6)])
    report = json.loads((tmp_path / "r.json").read_text())
    assert rc == 130 and report["stop_kind"] == "interrupted" and report["stop_action"] == "hold last goal"


@pytest.mark.parametrize("argv", [["--port", "/dev/null", "--fault", "crc@1"],
                                  ["--emulate", "--fault", "meteor@1"],
                                  ["--emulate", "--speed-scale", "2"],
                                  ["--emulate", "--rate", "0"],
                                  ["--emulate", "--dry-run", "--fault", "crc@1"],
                                  ["--emulate", "--dry-run", "--log", "dry.csv"]])
def test_cli_bad_input_exits_2(argv, traj_file, capsys):
    assert _main(["stream", str(traj_file), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error" in err[0]


def test_cli_dry_run(traj_file, tmp_path):
    rc = _main(["stream", str(traj_file), "--emulate", "--dry-run", "--servos", _servos_file(tmp_path),
                "--json", str(tmp_path / "r.json")])
    report = json.loads((tmp_path / "r.json").read_text())
    assert rc == 0 and report["dry_run"] and report["samples_sent"] == 0


def test_every_report_field_is_defined_in_the_docstring_and_the_streaming_guide():
    from pathlib import Path

    import drivers.streamer as streamer_module
    from drivers.streamer import StreamReport

    section = (Path(__file__).parents[1] / "docs" / "guides" / "streaming.md").read_text(encoding="utf-8")
    for field in dataclasses.fields(StreamReport):
        assert f"``{field.name}``" in streamer_module.__doc__, field.name
        assert f"`{field.name}`" in section, field.name


def test_a_stop_by_sigterm_is_reported_as_sigterm_not_ctrl_c():
    """The command line stops a stream on SIGTERM or SIGHUP by a KeyboardInterrupt that carries the signal's
    number: the report names that signal; a plain KeyboardInterrupt is Ctrl-C."""
    import signal

    from drivers.streamer import stop_reason

    class Stopped(KeyboardInterrupt):
        signum = signal.SIGTERM

    assert stop_reason(Stopped(), 7) == ("interrupted", "interrupted (SIGTERM) at cycle 7")
    assert stop_reason(KeyboardInterrupt(), 7) == ("interrupted", "interrupted (Ctrl-C) at cycle 7")
