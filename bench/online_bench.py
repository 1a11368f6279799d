"""Online generation: the cost of one cycle against ruckig's 3-axis update (side by side in one process),
and the limits, landing and time-optimality over many random cases.

Speed. A teleoperation-like target (a smooth rotation path with occasional jumps) is re-set every cycle at
500 Hz. Each run times, interleaved cycle by cycle, ``set_target + step`` of :class:`trajgen.OnlineGenerator`,
``step`` alone (a cycle without a new target), and ruckig's ``update`` of 3 axes whose target (the rotation
vector of the same target, as users feed it) changes every cycle. Reported: median and p99 per call and the
ratio of the medians, as the range over the runs.

Cases. Random limits and rates (every state with |ω| ≤ 0.8 ω_max, |α| ≤ 0.8 α_max kept viable), random states
in that box to random targets: the largest |ω|, |α|, |jerk| over the limits (as reported), the cases that
did not reach their target to 1e-8 rad at rest, and the steps taken; random rest-to-rest geodesic moves: the
largest duration over the double-S optimum plus one period.

``python bench/online_bench.py [cases]`` prints the section (default 10⁴ cases; ``make bench`` runs that).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scipy.spatial.transform import Rotation

from trajgen import OnlineGenerator
from trajgen.planning.double_s import double_s_duration

RUNS = 3
CYCLES = 5000
RATE = 500.0
V, A, J = 3.0, 10.0, 100.0


def _targets(n, rng):
    t = np.arange(n) / RATE
    rv = np.stack([0.8 * np.sin(1.3 * t), 0.5 * np.sin(0.7 * t), 0.6 * np.sin(0.9 * t + 0.3)], axis=1)
    jumps = rng.integers(0, n, n // 500)
    for k in jumps:
        rv[k:] += rng.normal(size=3) * 0.3
    return [tuple(q) for q in Rotation.from_rotvec(rv).as_quat(scalar_first=True).tolist()], rv.tolist()


def speed_run(rng):
    import ruckig

    quats, rvs = _targets(CYCLES, rng)
    gen = OnlineGenerator(RATE, max_angular_velocity=V, max_angular_acceleration=A, max_angular_jerk=J)
    gen.reset(quats[0])
    otg = ruckig.Ruckig(3, 1.0 / RATE)
    inp, out = ruckig.InputParameter(3), ruckig.OutputParameter(3)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [V] * 3, [A] * 3, [J] * 3
    inp.current_position = rvs[0]
    ours, plain, theirs = [], [], []
    clock = time.perf_counter
    for k in range(CYCLES):
        q, rv = quats[k], rvs[k]
        t0 = clock()
        gen.set_target(q)
        gen.step()
        t1 = clock()
        gen.step()                       # a cycle without a new target
        t2 = clock()
        inp.target_position = rv
        otg.update(inp, out)
        out.pass_to_input(inp)
        t3 = clock()
        ours.append(t1 - t0)
        plain.append(t2 - t1)
        theirs.append(t3 - t2)
    return [np.array(x) * 1e6 for x in (ours, plain, theirs)]


def speed_rows():
    rng = np.random.default_rng(0)
    runs = [speed_run(rng) for _ in range(RUNS)]
    stats = [[(float(np.median(r[i])), float(np.percentile(r[i], 99))) for i in range(3)] for r in runs]
    ratio = [s[0][0] / s[2][0] for s in stats]
    ratio_plain = [s[1][0] / s[2][0] for s in stats]
    best = [min(s[i][0] for s in stats) for i in range(3)]
    p99 = [min(s[i][1] for s in stats) for i in range(3)]
    return best, p99, (min(ratio), max(ratio)), (min(ratio_plain), max(ratio_plain))


def _limits(rng):
    while True:
        v, a, j = rng.uniform(0.5, 6.0), rng.uniform(2.0, 40.0), rng.uniform(20.0, 2000.0)
        rate = float(rng.choice([100.0, 200.0, 250.0, 500.0, 1000.0]))
        if 0.8 * v + 0.32 * a * a / j + 0.4 * a / rate <= v:
            return v, a, j, rate


def cases(n, rng):
    """(peak |ω|/ω_max, |α|/α_max, |jerk|/jerk_max over all samples, not reached, steps) over ``n`` cases."""
    peak = [0.0, 0.0, 0.0]
    missed = steps = 0
    for _ in range(n):
        v, a, j, rate = _limits(rng)
        w0 = rng.normal(size=3)
        w0 *= rng.uniform(0, 0.8) * v / np.linalg.norm(w0)
        a0 = rng.normal(size=3)
        a0 *= rng.uniform(0, 0.8) * a / np.linalg.norm(a0)
        q0, qt = Rotation.random(2, random_state=rng).as_quat(scalar_first=True)
        gen = OnlineGenerator(rate, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j)
        gen.reset(q0, w0, a0)
        gen.set_target(qt)
        pw = pa = pj = 0.0
        k = 0
        while not gen.reached and k < 100_000:
            s = gen.step()
            k += 1
            pw, pa, pj = max(pw, math.hypot(*s.omega)), max(pa, math.hypot(*s.alpha)), max(pj, math.hypot(*s.jerk))
        steps += k
        err = (Rotation.from_quat(s.q, scalar_first=True) * Rotation.from_quat(qt, scalar_first=True).inv()).magnitude()
        missed += not (gen.reached and err <= 1e-8)
        peak = [max(peak[0], pw / v), max(peak[1], pa / a), max(peak[2], pj / j)]
    return peak, missed, steps


def geodesic(n, rng):
    """Largest (duration − one period) / double-S optimum over ``n`` rest-to-rest moves."""
    worst = 0.0
    for _ in range(n):
        rate = float(rng.choice([250.0, 500.0, 1000.0]))
        v, a = rng.uniform(0.5, 6.0), rng.uniform(2.0, 40.0)
        j = rng.uniform(20.0, a * rate)
        phi = rng.uniform(0.01, math.pi - 0.01)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        q0 = Rotation.random(random_state=rng)
        gen = OnlineGenerator(rate, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j)
        gen.reset(q0.as_quat(scalar_first=True))
        gen.set_target((Rotation.from_rotvec(phi * axis) * q0).as_quat(scalar_first=True))
        k = 0
        while not gen.reached:
            gen.step()
            k += 1
        worst = max(worst, (k - 1) / rate / double_s_duration(phi, v, a, j))
    return worst


def section(n_cases: int = 10_000) -> str:
    out = ["## Online generation (OnlineGenerator against ruckig 0.19, 3 axes, same process)", "",
           "| what | value | detail |", "|---|---|---|"]
    try:
        best, p99, ratio, ratio_plain = speed_rows()
        out += [f"| set_target + step | median {best[0]:.1f} µs, p99 {p99[0]:.1f} µs | a new target every cycle, "
                f"500 Hz teleoperation path with jumps |",
                f"| step (no new target) | median {best[1]:.1f} µs, p99 {p99[1]:.1f} µs | |",
                f"| ruckig update (3 axes) | median {best[2]:.1f} µs, p99 {p99[2]:.1f} µs | new target every cycle |",
                f"| ratio of medians, new target | {ratio[0]:.1f}–{ratio[1]:.1f}× ruckig | range over {RUNS} runs |",
                f"| ratio of medians, no new target | {ratio_plain[0]:.1f}–{ratio_plain[1]:.1f}× ruckig | |"]
    except ImportError as exc:
        out.append(f"| speed | n/a | {exc} (pip install ruckig) |")
    rng = np.random.default_rng(1)
    t0 = time.perf_counter()
    peak, missed, steps = cases(n_cases, rng)
    out += [f"| random states to random targets | {n_cases} cases, {missed} not reached | {steps:,} steps, "
            f"{time.perf_counter() - t0:.0f} s |",
            f"| peak abs(ω), abs(α), abs(jerk) / limit | {peak[0]:.12f}, {peak[1]:.12f}, {peak[2]:.12f} | as reported |"]
    n_geo = max(40, n_cases // 10)
    out.append(f"| rest-to-rest geodesic moves | worst {geodesic(n_geo, rng):.4f}× double-S (+1 period) | "
               f"{n_geo} moves |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    print(section(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000))
