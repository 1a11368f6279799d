"""Can the bus carry a control rate? Bytes per cycle at the baud rate plus the host's per-transaction cost.

Every cycle sends one Sync Write of Goal Position and, with ``read_back`` (or, without it, on the 50 Hz
status cycles), one Sync Read with one status packet per servo (the replies are collected in the next cycle,
but they occupy the bus in this one). Protocol 2.0 sizes (header 4, ID 1, length 2,
instruction 1, CRC 2; no byte stuffing in these packets):

* Sync Write, 4 data bytes to ``n`` servos: ``10 + 4 + n (1 + 4)`` bytes (address 2, data length 2, ID + data);
* Sync Read request: ``10 + 4 + n`` bytes; each status reply: ``11 + d`` bytes (error byte, ``d`` data bytes);
  ``d = 16`` (Realtime Tick .. Present Position) with read-back, ``d = 2`` (the Realtime Tick) without.

A byte takes 10 bit times on the wire (8N1). Each transaction also costs :data:`HOST_OVERHEAD_S` on the host
(the SDK's packet handling in Python, the system calls, the adapter's turnaround); the servos' Return Delay
Time is set to 0 when the bus is configured. The cycle's bus time must fit in :data:`BUS_SHARE` of a period,
leaving the rest for the loop itself and for jitter. On USB adapters the latency timer must be 1 ms (the streaming guide, docs/guides/streaming.md).

The rate has a floor too. With ``watchdog_ms`` set, a servo that hears no packet for that long stops and
refuses every goal after it (Bus Watchdog, 98), and a goal write has no reply that would tell the host: at a
rate whose period comes near the watchdog the servos would stand still while the stream reports success. So
:data:`WATCHDOG_PERIODS` (2) periods must fit in the watchdog, which one late cycle then does not trip.
"""

from __future__ import annotations

import math

from drivers.bus import CLOCK_SIZE, TELEMETRY_SIZE
from drivers.config import MAX_RATE_HZ, ServoConfig
from trajgen.errors import InputError

HOST_OVERHEAD_S = 100e-6
WATCHDOG_PERIODS = 2
BUS_SHARE = 0.9
BITS_PER_BYTE = 10


def cycle_bytes(n_servos: int, read_back: bool) -> int:
    """Bytes on the wire in the busiest cycle: the goal sync write plus one sync read and its replies."""
    write = 14 + 5 * n_servos
    request = 14 + n_servos
    replies = n_servos * (11 + (TELEMETRY_SIZE if read_back else CLOCK_SIZE))
    return write + request + replies


def cycle_time(cfg: ServoConfig) -> float:
    """Bus time (s) of the busiest cycle for ``cfg``'s servos, baud and read-back setting."""
    wire = cycle_bytes(len(cfg.joints), cfg.read_back) * BITS_PER_BYTE / cfg.baud
    return wire + 2 * HOST_OVERHEAD_S


def max_rate(cfg: ServoConfig) -> float:
    """Highest control rate (Hz) the bus carries for ``cfg``."""
    return min(MAX_RATE_HZ, BUS_SHARE / cycle_time(cfg))


def check_rate(cfg: ServoConfig, rate: float) -> None:
    """InputError (one line) if ``rate`` is more than the bus can carry, or too slow for the bus watchdog."""
    if cfg.watchdog_ms and WATCHDOG_PERIODS * 1e3 / rate > cfg.watchdog_ms:
        raise InputError(f"{rate:g} Hz is too slow for the bus watchdog: with watchdog_ms {cfg.watchdog_ms} in "
                         f"{cfg.source} the servos stop {cfg.watchdog_ms} ms after the last packet, and "
                         f"{WATCHDOG_PERIODS} periods at {rate:g} Hz take {WATCHDOG_PERIODS * 1e3 / rate:.0f} ms; "
                         f"raise the rate to {WATCHDOG_PERIODS * 1e3 / cfg.watchdog_ms:g} Hz or more (--rate), or "
                         f"watchdog_ms to {20 * math.ceil(WATCHDOG_PERIODS * 1e3 / rate / 20)} or more (0: off)")
    top = max_rate(cfg)
    if rate > top * (1 + 1e-9):
        n = len(cfg.joints)
        raise InputError(f"{rate:g} Hz is more than the bus carries: {n} servos at {cfg.baud} baud"
                         f"{' with read_back' if cfg.read_back else ''} need {1e3 * cycle_time(cfg):.2f} ms per cycle "
                         f"({cycle_bytes(n, cfg.read_back)} bytes + SDK overhead), at most {top:.0f} Hz; lower the "
                         f"rate (--rate, or re-plan the trajectory), raise baud in {cfg.source} or set read_back: false")
