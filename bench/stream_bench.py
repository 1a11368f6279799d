"""Streaming timing bench: 10 s at 1 kHz to 3 emulated servos through the real SDK.

Reports the late-cycle fraction (a cycle is late when it starts > 20 % of a period after its absolute
deadline), max lateness, achieved rate, skipped cycles and drift (final cycle start minus its absolute
deadline). Goal: <= 1 % late cycles and no drift. Run standalone: ``python bench/stream_bench.py``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def bench_stream(seconds: float = 10.0, rate: float = 1000.0) -> dict:
    from drivers.bus import DynamixelBus
    from drivers.config import load_servos
    from drivers.emulator import Emulator
    from drivers.streamer import Streamer
    from trajgen.io.configs import config_path

    # this measures timing, not fault handling: allow for the VM's occasional 50–100 ms pauses
    cfg = load_servos(config_path("servos.yaml")).replace(rate_hz=rate, max_stall_ms=10_000.0, watchdog_ms=0,
                                                          comm_retries=6)
    t = np.arange(int(round(seconds * rate)) + 1) / rate
    s = np.sin(np.pi * t / seconds) ** 2
    joints = np.column_stack([0.4 * s, 0.3 * s, 0.5 * s])
    with Emulator(cfg.ids) as emu:
        with DynamixelBus(emu.port_name, cfg.baud, cfg.joints, retries=cfg.comm_retries) as bus:
            bus.ping_check()
            streamer = Streamer(bus, cfg)
            report = streamer.run(joints, t)
    cycles = len(streamer.log)
    return {
        "seconds": seconds,
        "rate_hz": rate,
        "cycles": cycles,
        "late_fraction": report.late_cycles / max(cycles, 1),
        "late_threshold_ms": report.late_threshold_ms,
        "max_lateness_ms": report.max_lateness_ms,
        "p99_lateness_ms": float(np.percentile(streamer.log[:, 4], 99)) if cycles else None,
        "achieved_rate_hz": report.achieved_rate_hz,
        "skipped_cycles": report.skipped_cycles,
        "retries": report.retries,
        "drift_ms": report.drift_ms,
        "stop_reason": report.stop_reason,
    }


def bench_bare_loop(seconds: float = 3.0, rate: float = 1000.0) -> dict:
    """The machine's own floor: the streamer's sleep-until-deadline loop with no bus at all."""
    import time

    from drivers.streamer import LATE_FRACTION, sleep_until

    period = 1.0 / rate
    n = int(seconds * rate)
    late = np.empty(n)
    t0 = time.perf_counter()
    for k in range(n):
        deadline = t0 + k * period
        sleep_until(deadline)
        late[k] = time.perf_counter() - deadline
    return {"late_fraction": float(np.mean(late > LATE_FRACTION * period)),
            "over_one_period": float(np.mean(late > period)), "max_lateness_ms": float(1e3 * late.max())}


if __name__ == "__main__":
    print(json.dumps({"stream": bench_stream(), "bare_loop": bench_bare_loop()}, indent=2))
