"""The time base: a plan whose waypoint times are far from 0 against the same plan at 0, side by side.

A 3 s motion (4 waypoints) sampled at 1 kHz with its times at 0, at 10⁴ s and at a Unix timestamp
(1.7·10⁹ s): the ratio of the plan's time at each origin to its time at 0, interleaved in one process
(:func:`speed_bench.paired_times`), and against scipy's ``RotationSpline`` on the same times (construction and
orders 0, 1, 2 at the same 3001 instants); then each plan alone in a fresh process, for its peak memory.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline
from speed_bench import paired_times

import trajgen

ORIGINS = (1e4, 1.7e9)
WAYPOINTS = Rotation.from_rotvec([[0, 0, 0], [0.5, 0.2, 0], [0.6, 0.9, 0.1], [1.2, 0.4, -0.3]])
LOCAL = np.array([0.0, 1.0, 2.0, 3.0])
RATE = 1000.0

#: the plan alone; its peak memory is VmHWM, its own address space's (getrusage's ru_maxrss would carry the
#: peak of the bench process it was forked from)
ALONE = """
import json, time
import numpy as np
import trajgen
from scipy.spatial.transform import Rotation
q = Rotation.from_rotvec({rotvec})
start = time.perf_counter()
traj = trajgen.plan(q, {origin!r} + np.array({local}), rate={rate!r})
seconds = time.perf_counter() - start
with open("/proc/self/status") as fh:
    peak = next(int(line.split()[1]) for line in fh if line.startswith("VmHWM:")) / 1024
print(json.dumps({{"seconds": seconds, "samples": len(traj), "first": traj.t[0], "peak_mb": peak}}))
"""


def _rotation_spline(t):
    def run():
        s = RotationSpline(t, WAYPOINTS)
        ts = np.minimum(t[0] + np.arange(int(round((t[-1] - t[0]) * RATE)) + 1) / RATE, t[-1])
        s(ts), s(ts, 1), s(ts, 2)
    return run


def rows():
    out = []
    for origin in ORIGINS:
        t = origin + LOCAL
        a, b = paired_times(lambda t=t: trajgen.plan(WAYPOINTS, t, rate=RATE),
                            lambda: trajgen.plan(WAYPOINTS, LOCAL, rate=RATE))
        r = np.array(a) / np.array(b)
        out.append(f"| plan 3 s at 1 kHz with times from {origin:.3g} s, against the same at 0 | {min(a) * 1e3:,.1f} ms "
                   f"| at 0: {min(b) * 1e3:,.1f} ms | {r.min():.2f}–{r.max():.2f}× ({len(r)} runs) | ≈ 1× |")
        a, b = paired_times(lambda t=t: trajgen.plan(WAYPOINTS, t, rate=RATE), _rotation_spline(t))
        r = np.array(a) / np.array(b)
        out.append(f"| … against RotationSpline on the same times | {min(a) * 1e3:,.1f} ms | {min(b) * 1e3:,.1f} ms "
                   f"| {r.min():.2f}–{r.max():.2f}× ({len(r)} runs) | |")
    for origin in (0.0, *ORIGINS):
        code = ALONE.format(rotvec=WAYPOINTS.as_rotvec().tolist(), origin=origin, local=LOCAL.tolist(), rate=RATE)
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        if proc.returncode != 0:
            out.append(f"| plan alone, times from {origin:.3g} s | failed | {proc.stderr.strip()[-160:]} | | |")
            continue
        res = json.loads(proc.stdout)
        out.append(f"| plan alone in a fresh process, times from {origin:.3g} s ({res['samples']:,} samples from "
                   f"t = {res['first']:.3f} s) | {res['seconds'] * 1e3:,.1f} ms | peak RSS {res['peak_mb']:,.0f} MB "
                   f"(interpreter, numpy, scipy included) | | < 2 s, < 400 MB |")
    return out


def section() -> str:
    lines = ["## Time base (the same motion with its times at 0, 10⁴ s and a Unix timestamp)", "",
             "| task | trajgen (best) | reference (best) | ratio, range over runs | target |",
             "|---|---|---|---|---|"]
    return "\n".join(lines + rows()) + "\n"


if __name__ == "__main__":
    print(section())
