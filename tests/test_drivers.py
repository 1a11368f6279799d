"""Streaming through the real dynamixel_sdk to emulated servos on a pty: clean runs, approach, clamping,
every fault kind, Ctrl-C, and the CLI. Each test checks what the emulated servos received and what the
report says. No timing assertions (the bench measures speed)."""

import json
import os
import signal
import threading
import time

import numpy as np
import pytest

from drivers.bus import DynamixelBus
from drivers.config import load_servos
from drivers.emulator import Emulator
from drivers.protocol2 import XTable as X
from drivers.streamer import Streamer
from trajgen.errors import InputError
from trajgen.io.configs import config_path
from trajgen.io.trajectory import Trajectory

# generous stall budget and no bus watchdog: a loaded CI machine must not turn a clean run into a fault
BASE = load_servos(config_path("servos.yaml")).replace(max_stall_ms=5000.0, watchdog_ms=0, comm_retries=5)


def wave(duration=1.0, rate=1000.0, amp=(0.3, 0.2, 0.25)):
    t = np.arange(int(round(duration * rate)) + 1) / rate
    s = np.sin(np.pi * t / duration) ** 2                  # rest at both ends
    return t, np.column_stack([a * s for a in amp])


def stream(emu, cfg, joints, t, **kw):
    hook = kw.pop("hook", None)
    with DynamixelBus(emu.port_name, cfg.baud, cfg.joints, retries=cfg.comm_retries) as bus:
        bus.ping_check()
        streamer = Streamer(bus, cfg, hook=hook)
        report = streamer.run(joints, t, **kw)
    return report, streamer


def check_goals_safe(emu, cfg):
    """Every goal the servos received lies inside the limits and moves at most max_step per goal."""
    goals = emu.goals
    for j in cfg.joints:
        g = np.array(goals[j.id])
        lo, hi = j.tick_limits
        assert g.size and g.min() >= lo and g.max() <= hi
        assert np.abs(np.diff(g)).max(initial=0) <= j.max_step_ticks(cfg.rate_hz)


@pytest.mark.parametrize("rate", [200.0, 1000.0])
def test_clean_run_reaches_every_sample(rate, tmp_path):
    cfg = BASE.replace(rate_hz=rate)
    t, joints = wave(1.0, rate)
    with Emulator() as emu:
        report, streamer = stream(emu, cfg, joints, t, log_path=tmp_path / "log.csv")
        goals = emu.goals
        check_goals_safe(emu, cfg)
        assert emu.limit_violations == 0
    assert report.stop_reason is None and report.stop_kind is None
    assert report.samples_total == len(t)
    assert report.samples_sent + report.skipped_cycles >= report.samples_total
    # the final goal each servo received is the trajectory's last sample
    for i, j in enumerate(cfg.joints):
        assert goals[j.id][-1] == int(np.rint(j.to_ticks(joints[-1, i])))
    # one sync write per logged cycle, and the log has the read-back columns filled
    log = np.loadtxt(tmp_path / "log.csv", delimiter=",", skiprows=1, ndmin=2)
    assert len(log) == len(goals[1]) == len(streamer.log)
    assert not np.isnan(log[:, 8:11]).any()
    assert report.tracking_error_max_rad is not None and report.tracking_error_max_rad < 0.2
    assert report.achieved_rate_hz > 0
    assert json.loads(report.to_json())["stop_reason"] is None


def test_approach_ramps_smoothly_from_present_position():
    cfg = BASE.replace(rate_hz=500.0)
    t, joints = wave(0.5, 500.0)
    start = {1: 2048 + 400, 2: 2048 - 300, 3: 2048}
    with Emulator(initial_positions=start) as emu:
        report, _ = stream(emu, cfg, joints, t)
        goals = emu.goals
    assert report.stop_reason is None
    assert report.approach_samples > 0
    # the quintic takes 1.875 * distance / approach_speed
    dist = 400 / cfg.joints[0].ticks_per_rad
    assert report.approach_duration_s == pytest.approx(1.875 * dist / cfg.approach_speed, abs=2 / cfg.rate_hz)
    # cycles skipped after host stalls make the goal catch up at the velocity limit instead
    smooth = report.skipped_cycles == 0
    allowed = cfg.approach_speed / cfg.rate_hz * cfg.joints[0].ticks_per_rad + 1   # +1: rounding to ticks
    n = len(goals[1]) if not smooth else report.approach_samples
    for j in cfg.joints:
        g = np.array(goals[j.id][:n])
        bound = allowed if smooth else j.max_step_ticks(cfg.rate_hz)
        assert abs(g[0] - start[j.id]) <= bound
        assert np.abs(np.diff(g)).max(initial=0) <= bound
    if smooth:
        assert report.velocity_clamps == 0
        # rest-to-rest: first and last approach steps are tiny compared with the middle ones
        g1 = np.diff(goals[1][: report.approach_samples])
        assert abs(g1[0]) <= 1 and abs(g1[-1]) <= 1 and np.abs(g1).max() >= 2


def test_goals_are_clamped_to_position_and_velocity_limits():
    cfg = BASE.replace(rate_hz=500.0)
    t = np.arange(501) / 500.0
    joints = np.column_stack([6.0 * np.sin(2 * np.pi * t), 3.0 * t, -20.0 * t])   # far beyond both limits
    with Emulator() as emu:
        report, _ = stream(emu, cfg, joints, t)
        check_goals_safe(emu, cfg)
        assert emu.limit_violations == 0
        pitch = cfg.joints[1]
        assert max(emu.goals[pitch.id]) == pitch.tick_limits[1]       # ran into the limit, not past it
    assert report.stop_reason is None
    assert report.position_clamps > 0 and report.velocity_clamps > 0


def test_limit_registers_and_mode_written_with_torque_off():
    cfg = BASE.replace(rate_hz=200.0)
    t, joints = wave(0.2, 200.0)
    with Emulator() as emu:
        stream(emu, cfg, joints, t)
        pitch = cfg.joints[1]
        assert emu.register(pitch.id, X.OPERATING_MODE) == 3
        assert emu.register(pitch.id, X.MIN_POSITION_LIMIT) == pitch.tick_limits[0]
        assert emu.register(pitch.id, X.MAX_POSITION_LIMIT) == pitch.tick_limits[1]
        assert emu.register(1, X.OPERATING_MODE) == 4
        writes = [r for r in emu.records if r.instruction == "write" and r.address == X.OPERATING_MODE[0]]
        first_torque_on = min(t for t, _i, v in emu.torque_writes if v == 1)
        assert writes and all(r.t < first_torque_on for r in writes)


FAULT_STOP = {"silence": "comm", "crc": "comm", "late": ("comm", "overrun"), "hwerror": "hardware",
              "vanish": "port"}


@pytest.mark.parametrize("kind", sorted(FAULT_STOP))
def test_fault_stops_stream_and_applies_torque_off(kind, tmp_path):
    cfg = BASE.replace(rate_hz=200.0, stop_policy="torque_off", max_stall_ms=150.0)
    t, joints = wave(2.0, 200.0)
    with Emulator() as emu:
        emu.schedule(kind, 0.3)
        report, streamer = stream(emu, cfg, joints, t, log_path=tmp_path / "log.csv")
        t_fault = emu.fault_time(kind)
        goal_times = emu.goal_times[1]
        torque_writes = emu.torque_writes
        torque_on = [emu.torque(j.id) for j in cfg.joints] if kind != "vanish" else None
    expected = FAULT_STOP[kind]
    assert report.stop_kind in (expected if isinstance(expected, tuple) else (expected,)), report.stop_reason
    assert report.stop_reason and report.samples_sent < report.samples_total
    assert t_fault is not None
    assert (tmp_path / "log.csv").is_file() and len(streamer.log) > 0
    if kind == "vanish":
        assert "not applied" in report.stop_action
        assert all(gt <= t_fault for gt in goal_times)              # nothing reached the servos afterwards
    else:
        assert report.stop_action == "torque off"
        offs = [tw for tw in torque_writes if tw[2] == 0 and tw[0] > t_fault]
        assert {i for _t, i, _v in offs} == set(cfg.ids) or kind == "hwerror"
        assert torque_on == [False, False, False]
        # no goal after the torque-off
        t_off = max(tw[0] for tw in torque_writes if tw[2] == 0)
        assert all(gt <= t_off for gt in goal_times)


def test_hold_policy_keeps_last_goal_after_silence():
    cfg = BASE.replace(rate_hz=200.0, stop_policy="hold")
    t, joints = wave(2.0, 200.0)
    with Emulator() as emu:
        emu.schedule("silence", 0.3)
        report, _ = stream(emu, cfg, joints, t)
        t_fault = emu.fault_time("silence")
        goals, times = np.array(emu.goals[2]), np.array(emu.goal_times[2])
        torque = emu.torque(2)
    assert report.stop_kind == "comm" and report.stop_action == "hold last goal"
    after = goals[times > t_fault]
    assert 1 <= len(after) <= 3               # the cycle in flight + the hold re-send, nothing new
    assert goals[-1] == goals[-2]              # the hold re-sends the last goal, it does not move
    assert torque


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
    cfg = BASE.replace(rate_hz=200.0, stop_policy="torque_off")
    t, joints = wave(3.0, 200.0)
    with Emulator() as emu:
        with DynamixelBus(emu.port_name, cfg.baud, cfg.joints, retries=cfg.comm_retries) as bus:
            bus.ping_check()
            report = Streamer(bus, cfg, hook=hook).run(joints, t, log_path=tmp_path / "log.csv")
            # port.is_using was reset: the SDK still works after the interrupt
            assert len(bus.read_positions()) == 3
        assert not any(emu.torque(i) for i in cfg.ids)
        n_goals = len(emu.goals[1])
    assert report.stop_kind == "interrupted" and report.stop_action == "torque off"
    assert n_goals < report.samples_total
    assert (tmp_path / "log.csv").is_file()


def test_dry_run_moves_nothing():
    cfg = BASE.replace(rate_hz=200.0)
    t, joints = wave(0.5, 200.0)
    with Emulator(initial_positions={1: 2500}) as emu:
        report, _ = stream(emu, cfg, joints, t, dry_run=True)
        assert all(len(g) == 0 for g in emu.goals.values())
        assert emu.torque_writes == []
    assert report.dry_run and report.approach_samples > 0 and report.samples_sent == 0


def test_start_outside_limits_is_refused():
    cfg = BASE.replace(rate_hz=200.0)
    t, joints = wave(0.2, 200.0)
    with Emulator(initial_positions={2: 4000}) as emu:       # pitch beyond +1.7 rad
        with pytest.raises(InputError, match="outside its position_limits"):
            stream(emu, cfg, joints, t)
        assert all(len(g) == 0 for g in emu.goals.values())


# ------------------------------------------------------------------------------------------ config


def test_config_rejects_unknown_keys_and_bad_values(tmp_path):
    import yaml

    from drivers.config import from_dict

    data = yaml.safe_load(config_path("servos.yaml").read_text())
    with pytest.raises(InputError, match="unknown key.*bauds"):
        from_dict({**data, "bauds": 1})
    bad = {**data, "joints": [dict(data["joints"][0], direction=2)] + data["joints"][1:]}
    with pytest.raises(InputError, match="direction"):
        from_dict(bad)
    dup = {**data, "joints": [data["joints"][0], dict(data["joints"][1], id=1), data["joints"][2]]}
    with pytest.raises(InputError, match="id 1"):
        from_dict(dup)
    one_turn = {**data, "joints": [dict(data["joints"][0], operating_mode=3)] + data["joints"][1:]}
    with pytest.raises(InputError, match="operating mode 3"):
        from_dict(one_turn)


# ------------------------------------------------------------------------------------------ CLI


@pytest.fixture(scope="module")
def traj_file(tmp_path_factory):
    t, joints = wave(1.5, 200.0)
    n = len(t)
    z = np.zeros((n, 3))
    path = tmp_path_factory.mktemp("stream") / "traj.csv"
    Trajectory(t, np.tile([1.0, 0, 0, 0], (n, 1)), z, z, joints=joints).save(path)
    return path


def _servos_file(tmp_path, **changes):
    import yaml

    data = yaml.safe_load(config_path("servos.yaml").read_text())
    data.update(rate_hz=200, watchdog_ms=0, **changes)
    path = tmp_path / "servos.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_cli_clean_run_writes_json_and_log(traj_file, tmp_path):
    from trajgen.app.cli import main

    rc = main(["stream", str(traj_file), "--emulate", "--servos", _servos_file(tmp_path, max_stall_ms=5000),
               "--json", str(tmp_path / "r.json"), "--log", str(tmp_path / "log.csv")])
    report = json.loads((tmp_path / "r.json").read_text())
    assert rc == 0 and report["stop_reason"] is None
    for key in ("samples_sent", "late_cycles", "max_lateness_ms", "achieved_rate_hz", "stop_reason"):
        assert key in report
    assert (tmp_path / "log.csv").is_file()


@pytest.mark.parametrize("kind", ["silence", "crc", "late", "hwerror", "vanish"])
def test_cli_fault_exits_1_and_keeps_log(kind, traj_file, tmp_path):
    from trajgen.app.cli import main

    rc = main(["stream", str(traj_file), "--emulate", "--fault", f"{kind}@0.2",
               "--servos", _servos_file(tmp_path, max_stall_ms=150),
               "--json", str(tmp_path / "r.json"), "--log", str(tmp_path / "log.csv")])
    report = json.loads((tmp_path / "r.json").read_text())
    assert rc == 1 and report["stop_reason"]
    assert (tmp_path / "log.csv").is_file()


@pytest.mark.parametrize("argv", [["--port", "/dev/null", "--fault", "crc@1"],
                                  ["--emulate", "--fault", "meteor@1"],
                                  ["--emulate", "--speed-scale", "2"]])
def test_cli_bad_input_exits_2(argv, traj_file, capsys):
    from trajgen.app.cli import main

    assert main(["stream", str(traj_file), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error" in err[0]


def test_cli_dry_run(traj_file, tmp_path):
    from trajgen.app.cli import main

    rc = main(["stream", str(traj_file), "--emulate", "--dry-run", "--servos", _servos_file(tmp_path),
               "--json", str(tmp_path / "r.json")])
    report = json.loads((tmp_path / "r.json").read_text())
    assert rc == 0 and report["dry_run"] and report["samples_sent"] == 0
    time.sleep(0)
