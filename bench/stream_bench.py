"""Streaming timing bench: 10 s at 1 kHz to 3 emulated servos through the real SDK, with and without the
real-time settings, side by side, plus the bare sleep loop (this machine's floor).

Each stream sends one sync write of goals and one sync read of present positions per cycle, at 4 Mbps (an
X-series baud rate; 1 kHz with read-back needs more than 1 Mbps, see drivers/bus_budget.py). The streaming
thread runs on core 0 and the emulator on core 1 when the machine has two. Columns: late cycles (a cycle is
late when it starts > 20 % of a period after its deadline), skipped cycles (samples passed over after a
stall), max and 99th-percentile lateness, achieved rate, drift (lateness of the final cycle), and the cycles
whose bus transactions alone took more than 0.8 of a period (late cycles the emulated bus, not the loop,
caused). The emulated servos run with SCHED_FIFO in both runs, as hardware answers at once. Goal with
real-time: <= 1 % late and <= 0.1 % skipped.

``section()`` returns the Markdown table (``bench/run.py`` includes it); run standalone:
``python bench/stream_bench.py [seconds]``.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

BAUD = 4_000_000
EMULATOR_PRIORITY = 60      # the emulated servos answer like hardware, not after a time slice (both runs)


def _cores() -> tuple[int | None, int | None]:
    cpus = sorted(os.sched_getaffinity(0))
    return (cpus[0], cpus[1]) if len(cpus) >= 2 else (None, None)


def bench_stream(seconds: float = 10.0, rate: float = 1000.0, realtime: bool = True, read_back: bool = True) -> dict:
    """One stream of ``seconds`` at ``rate`` to 3 emulated servos; the timing figures of its report."""
    from drivers.bus import DynamixelBus
    from drivers.config import REALTIME_OFF, RealtimeSettings, load_servos
    from drivers.emulator import Emulator
    from drivers.limits import joint_limits
    from drivers.motion import stream_plan
    from drivers.streamer import Streamer
    from trajgen.io.configs import config_path
    from trajgen.robot.wrist import load_wrist

    stream_cpu, emu_cpu = _cores()
    rt = RealtimeSettings(cpu=stream_cpu) if realtime else REALTIME_OFF
    # this measures timing, not fault handling: allow for the VM's occasional 50–100 ms pauses
    cfg = load_servos(config_path("servos.yaml")).replace(baud=BAUD, max_stall_ms=10_000.0, watchdog_ms=0,
                                                          comm_retries=6, realtime=rt, read_back=read_back)
    limits = joint_limits(cfg, load_wrist())
    t = np.arange(int(round(seconds * rate)) + 1) / rate
    w = np.pi / seconds                      # q = A sin²(w t): at rest at both ends
    amp = np.array([0.4, 0.3, 0.5])
    s2, c2 = np.sin(2 * w * t)[:, None], np.cos(2 * w * t)[:, None]
    plan = stream_plan(t, amp * np.sin(w * t)[:, None] ** 2, amp * w * s2, 2 * amp * w * w * c2)
    with Emulator(cfg.ids, cpu=emu_cpu, priority=EMULATOR_PRIORITY) as emu:
        with DynamixelBus(emu.port_name, cfg.baud, cfg.joints, retries=cfg.comm_retries) as bus:
            bus.ping_check()
            streamer = Streamer(bus, cfg, limits, warn=lambda line: None)
            report = streamer.run(plan)
    cycles = len(streamer.log)
    bus_ms = streamer.log[:, streamer.log_columns.index("bus_ms")]
    return {
        "slow_bus_fraction": float(np.mean(bus_ms > 0.8e3 / rate)),
        "realtime": report.realtime, "realtime_warning": report.realtime_warning,
        "cycles": cycles, "samples_total": report.samples_total, "samples_sent": report.samples_sent,
        "late_fraction": report.late_cycles / max(cycles, 1),
        "skipped_fraction": report.skipped_cycles / max(report.samples_total, 1),
        "skipped_cycles": report.skipped_cycles, "peak_lateness_ms": report.peak_lateness_ms,
        "p99_lateness_ms": report.p99_lateness_ms, "achieved_rate": report.achieved_rate,
        "drift_ms": report.drift_ms, "retries": report.retries, "read_misses": report.read_misses,
        "stop_reason": report.stop_reason,
    }


def bench_bare_loop(seconds: float = 3.0, rate: float = 1000.0, realtime: bool = False) -> dict:
    """The machine's own floor: the streamer's sleep-until-deadline loop with no bus at all."""
    from drivers.config import REALTIME_OFF, RealtimeSettings
    from drivers.realtime import realtime_section
    from drivers.streamer import LATE_FRACTION, SPIN_S, sleep_until

    period = 1.0 / rate
    n = int(seconds * rate)
    late = np.empty(n)
    settings = RealtimeSettings(cpu=_cores()[0]) if realtime else REALTIME_OFF
    with realtime_section(settings) as got:
        spin = 0.0 if got.priority is not None else SPIN_S
        t0 = time.perf_counter()
        for k in range(n):
            deadline = t0 + k * period
            sleep_until(deadline, spin)
            late[k] = time.perf_counter() - deadline
    return {"late_fraction": float(np.mean(late > LATE_FRACTION * period)),
            "over_one_period": float(np.mean(late > period)), "peak_lateness_ms": float(1e3 * late.max()),
            "realtime_warning": got.warning}


def bench_pty_floor(n: int = 3000, realtime: bool = True) -> dict:
    """The emulated bus's own floor: raw round trips of a 17-byte request and 45 bytes of replies through
    a pty to an echoing child process (no SDK, no emulator), each side on its own core (SCHED_FIFO with
    ``realtime``). Its tail is the kernel's pty work, done by ordinary-priority kernel threads."""
    import select
    import termios
    import tty

    master, slave = os.openpty()
    for fd in (master, slave):
        tty.setraw(fd, termios.TCSANOW)
    stream_cpu, emu_cpu = _cores()
    pid = os.fork()
    if pid == 0:                                    # the echoing "servos"
        try:
            if emu_cpu is not None:
                os.sched_setaffinity(0, {emu_cpu})
            if realtime:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(EMULATOR_PRIORITY))
        except OSError:
            pass
        while True:
            data = os.read(master, 256)
            if data == b"q":
                os._exit(0)
            os.write(master, bytes(45))
    from drivers.config import REALTIME_OFF, RealtimeSettings
    from drivers.realtime import realtime_section

    rtt = np.empty(n)
    settings = RealtimeSettings(cpu=stream_cpu) if realtime else REALTIME_OFF
    with realtime_section(settings):
        for i in range(n):
            t0 = time.perf_counter()
            os.write(slave, bytes(17))
            got = 0
            while got < 45:
                select.select([slave], [], [], 1.0)
                got += len(os.read(slave, 256))
            rtt[i] = time.perf_counter() - t0
            time.sleep(0.0005)
    os.write(slave, b"q")
    os.waitpid(pid, 0)
    os.close(master)
    os.close(slave)
    return {"p50_ms": float(1e3 * np.median(rtt)), "p99_ms": float(1e3 * np.percentile(rtt, 99)),
            "max_ms": float(1e3 * rtt.max()), "over_1ms": float(np.mean(rtt > 1e-3))}


def section(seconds: float = 10.0) -> str:
    """Markdown: the stream with and without real-time, and the bare loop both ways."""
    rows = ["## Streaming 10 s at 1 kHz to 3 emulated servos (real dynamixel_sdk over a pty)", "",
            "| 1 kHz, 3 servos, 4 Mbps | late cycles | skipped | max lateness | p99 lateness | achieved | drift | "
            "bus > 0.8 period | read misses | stop |", "|---|---|---|---|---|---|---|---|---|---|"]
    notes = []
    runs = [(True, True, "real-time (SCHED_FIFO 50, mlockall, no GC, pinned)"), (False, True, "without real-time"),
            (True, False, "real-time, read_back: false (dated status at 50 Hz)")]
    for realtime, read_back, name in runs:
        r = bench_stream(seconds, 1000.0, realtime, read_back)
        if r["realtime_warning"]:
            notes.append(f"real-time run: {r['realtime_warning']}")
        rows.append(f"| stream, {name} | {100 * r['late_fraction']:.2f} % of {r['cycles']} | "
                    f"{r['skipped_cycles']} ({100 * r['skipped_fraction']:.2f} %) | {r['peak_lateness_ms']:.2f} ms | "
                    f"{r['p99_lateness_ms']:.2f} ms | {r['achieved_rate']:.1f} Hz | {r['drift_ms']:.3f} ms | "
                    f"{100 * r['slow_bus_fraction']:.2f} % | {r['read_misses']} | {r['stop_reason'] or 'clean'} |")
    for realtime in (True, False):
        b = bench_bare_loop(3.0, 1000.0, realtime)
        name = "real-time" if realtime else "without real-time"
        rows.append(f"| bare sleep loop, {name} (no bus) | {100 * b['late_fraction']:.2f} % | "
                    f"{100 * b['over_one_period']:.2f} % over a period | {b['peak_lateness_ms']:.2f} ms | | | | | | |")
    p = bench_pty_floor()
    rows.append(f"| pty round trip, no SDK (real-time, the emulated bus's floor) | {100 * p['over_1ms']:.2f} % over "
                f"1 ms | | {p['max_ms']:.2f} ms | {p['p99_ms']:.2f} ms | median {p['p50_ms']:.3f} ms | | | | |")
    load = os.getloadavg()
    notes.append(f"load average during the run: {load[0]:.1f} on {os.cpu_count()} cores")
    return "\n".join(rows + [""] + [f"Note: {n}" for n in notes]) + "\n"


if __name__ == "__main__":
    print(section(float(sys.argv[1]) if len(sys.argv) > 1 else 10.0))
