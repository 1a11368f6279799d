"""Online generation: the cost of one cycle against ruckig's 3-axis update (side by side in one process),
and the limits, landing and time-optimality over many random cases.

Speed. A teleoperation-like target (a smooth rotation path with occasional jumps) is re-set every cycle at
500 Hz. Each run times, interleaved cycle by cycle, ``set_target + step`` of :class:`trajgen.OnlineGenerator`,
``step`` alone (a cycle without a new target), and ruckig's ``update`` of 3 axes whose target (the rotation
vector of the same target, as users feed it) changes every cycle. Reported: median and p99 per call and the
ratio of the medians, as the range over the runs. The same with the default wrist (every sample carries its
joints and their velocity, acceleration and jerk), its target re-set every 5 cycles.

Cases. Random limits and rates (every state with |ω| ≤ 0.8 ω_max, |α| ≤ 0.8 α_max kept viable), random states
in that box to random targets: the largest |ω|, |α|, |jerk| over the limits (as reported), the cases that
did not reach their target to 1e-8 rad at rest, and the steps taken. As many rest-to-rest geodesic moves over
the whole space (angles from 1e-4 rad to 179°, limits and rates log-uniform over wide ranges): the duration
less one period over the time-optimal duration (``tests/jerk_optimum.py``, derived independently), worst,
median and p99. With the default wrist, random states to random targets under Cartesian limits above what its
joints allow: the peak joint rates over their limits, as reported and by finite differences.

``python bench/online_bench.py [cases]`` prints the section (default 10⁴ cases; ``make bench`` runs that).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the independent optimum

from scipy.spatial.transform import Rotation

from trajgen import OnlineGenerator

from walks import geodesic_moves

RUNS = 3
WRIST_SCALE = 0.5          # with the wrist, the target path at half the angles, mostly clear of its singularity
WRIST_EVERY = 5            # with the wrist, a new target every 5 cycles (as a follower at 500 Hz from a 100 Hz feed)
CYCLES = 5000
RATE = 500.0
V, A, J = 3.0, 10.0, 100.0


def _targets(n, rng, scale=1.0):
    t = np.arange(n) / RATE
    rv = np.stack([0.8 * np.sin(1.3 * t), 0.5 * np.sin(0.7 * t), 0.6 * np.sin(0.9 * t + 0.3)], axis=1)
    jumps = rng.integers(0, n, n // 500)
    for k in jumps:
        rv[k:] += rng.normal(size=3) * 0.3
    rv *= scale
    return [tuple(q) for q in Rotation.from_rotvec(rv).as_quat(scalar_first=True).tolist()], rv.tolist()


def speed_run(rng, wrist=None):
    """Per-call µs of set_target + step, step alone, ruckig's update, interleaved cycle by cycle; with a
    ``wrist`` a new target every WRIST_EVERY cycles, set_target + step timed on those cycles."""
    import ruckig

    from trajgen.errors import UnreachableError

    quats, rvs = _targets(CYCLES, rng, 1.0 if wrist is None else WRIST_SCALE)
    gen = OnlineGenerator(RATE, max_angular_velocity=V, max_angular_acceleration=A, max_angular_jerk=J, wrist=wrist)
    gen.reset(quats[0])
    otg = ruckig.Ruckig(3, 1.0 / RATE)
    inp, out = ruckig.InputParameter(3), ruckig.OutputParameter(3)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [V] * 3, [A] * 3, [J] * 3
    inp.current_position = rvs[0]
    ours, plain, theirs, refused = [], [], [], 0
    clock = time.perf_counter
    for k in range(CYCLES):
        q, rv = quats[k], rvs[k]
        new = wrist is None or k % WRIST_EVERY == 0
        t0 = clock()
        if new:
            try:
                gen.set_target(q)
            except UnreachableError:     # a jump towards the wrist's singularity: refused, as a follower sees it
                refused += 1
        gen.step()
        t1 = clock()
        gen.step()                       # a cycle without a new target
        t2 = clock()
        inp.target_position = rv
        otg.update(inp, out)
        out.pass_to_input(inp)
        t3 = clock()
        if new:
            ours.append(t1 - t0)
        plain.append(t2 - t1)
        theirs.append(t3 - t2)
    return [np.array(x) * 1e6 for x in (ours, plain, theirs)] + [refused]


def speed_rows(wrist=None):
    rng = np.random.default_rng(0)
    runs = [speed_run(rng, wrist) for _ in range(RUNS)]
    stats = [[(float(np.median(r[i])), float(np.percentile(r[i], 99))) for i in range(3)] for r in runs]
    ratio = [s[0][0] / s[2][0] for s in stats]
    ratio_plain = [s[1][0] / s[2][0] for s in stats]
    best = [min(s[i][0] for s in stats) for i in range(3)]
    p99 = [min(s[i][1] for s in stats) for i in range(3)]
    return best, p99, (min(ratio), max(ratio)), (min(ratio_plain), max(ratio_plain)), sum(r[3] for r in runs)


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
    """(duration − one period) / double-S optimum over ``n`` rest-to-rest moves over the whole space
    (walks.geodesic_moves: angles log-uniform from 1e-4 rad to 179°, limits and rates log-uniform over wide
    ranges; moves of at most 5000 periods, for the bench's time). Returns the ratios."""
    moves = geodesic_moves(rng, max_periods=5000)
    ratios = []
    for _ in range(n):
        rate, v, a, j, _, q0, q1, optimum = next(moves)
        gen = OnlineGenerator(rate, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j)
        gen.reset(q0.as_quat(scalar_first=True))
        gen.set_target(q1.as_quat(scalar_first=True))
        k = 0
        while not gen.reached:
            gen.step()
            k += 1
        ratios.append((k - 1) / rate / optimum)
    return np.array(ratios)


def wrist_cases(n, rng):
    """Peak |joint velocity|, |acceleration|, |jerk| over their limits (as reported and by finite differences
    of the sampled joints) over ``n`` random states to random targets with the default wrist, the Cartesian
    limits above what its joints allow; and the targets refused because their way passes the singularity."""
    from trajgen import load_wrist
    from trajgen.errors import UnreachableError
    from trajgen.robot.kinematics import forward_kinematics

    wrist = load_wrist()
    limits = (wrist.max_joint_velocity, wrist.max_joint_acceleration, wrist.max_joint_jerk)
    peak, refused = np.zeros(6), 0
    for _ in range(n):
        rate = float(rng.choice([100.0, 200.0, 500.0]))
        while True:
            v, a, j = rng.uniform(0.5, 8.0), rng.uniform(2.0, 80.0), rng.uniform(20.0, 4000.0)
            if 0.8 * v + 0.32 * a * a / j <= v:
                break
        start, goal = (np.array([rng.uniform(-2, 2), rng.uniform(-1.3, 1.3), rng.uniform(-2, 2)]) for _ in range(2))
        w0 = rng.normal(size=3)
        w0 *= rng.uniform(0, 0.3) / np.linalg.norm(w0)
        gen = OnlineGenerator(rate, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j,
                              wrist=wrist)
        gen.reset(forward_kinematics(wrist, [start])[0], w0, joints=start)
        try:
            gen.set_target(forward_kinematics(wrist, [goal])[0])
        except UnreachableError:
            refused += 1
            continue
        samples = []
        while not gen.reached:
            samples.append(gen.step())
        joints = np.array([start] + [s.joints for s in samples])
        reported = [np.array([getattr(s, f) for s in samples])
                    for f in ("joint_velocity", "joint_acceleration", "joint_jerk")]
        for i in range(3):
            peak[i] = max(peak[i], float(np.max(np.abs(reported[i]) / limits[i])))
            fd = np.diff(joints, i + 1, axis=0) * rate ** (i + 1)
            if len(fd):
                peak[3 + i] = max(peak[3 + i], float(np.max(np.abs(fd) / limits[i])))
    return peak, refused


def section(n_cases: int = 10_000) -> str:
    out = ["## Online generation (OnlineGenerator against ruckig 0.19, 3 axes, same process)", "",
           "| what | value | detail |", "|---|---|---|"]
    try:
        best, p99, ratio, ratio_plain, _ = speed_rows()
        out += [f"| set_target + step | median {best[0]:.1f} µs, p99 {p99[0]:.1f} µs | a new target every cycle, "
                f"500 Hz teleoperation path with jumps |",
                f"| step (no new target) | median {best[1]:.1f} µs, p99 {p99[1]:.1f} µs | |",
                f"| ruckig update (3 axes) | median {best[2]:.1f} µs, p99 {p99[2]:.1f} µs | new target every cycle |",
                f"| ratio of medians, new target | {ratio[0]:.1f}–{ratio[1]:.1f}× ruckig | range over {RUNS} runs |",
                f"| ratio of medians, no new target | {ratio_plain[0]:.1f}–{ratio_plain[1]:.1f}× ruckig | |"]
        from trajgen import load_wrist

        best, p99, ratio, ratio_plain, refused = speed_rows(load_wrist())
        out += [f"| with the wrist: set_target + step, every {WRIST_EVERY} cycles | median {best[0]:.1f} µs, p99 "
                f"{p99[0]:.1f} µs | {ratio[0]:.1f}–{ratio[1]:.1f}× ruckig; the same path at half its angles, {refused} targets refused "
                f"(singularity); joints and their rates in every sample |",
                f"| with the wrist: step (no new target) | median {best[1]:.1f} µs, p99 {p99[1]:.1f} µs | "
                f"{ratio_plain[0]:.1f}–{ratio_plain[1]:.1f}× ruckig |"]
    except ImportError as exc:
        out.append(f"| speed | n/a | {exc} (pip install ruckig) |")
    rng = np.random.default_rng(1)
    t0 = time.perf_counter()
    peak, missed, steps = cases(n_cases, rng)
    out += [f"| random states to random targets | {n_cases} cases, {missed} not reached | {steps:,} steps, "
            f"{time.perf_counter() - t0:.0f} s |",
            f"| peak abs(ω), abs(α), abs(jerk) / limit | {peak[0]:.12f}, {peak[1]:.12f}, {peak[2]:.12f} | as reported |"]
    n_geo = max(40, n_cases)
    t0 = time.perf_counter()
    ratios = geodesic(n_geo, rng)
    p50, p99 = np.percentile(ratios, [50, 99])
    out.append(f"| rest-to-rest geodesic moves | worst {ratios.max():.4f}× the optimum (+1 period), median {p50:.4f}, "
               f"p99 {p99:.4f} | {n_geo} moves, angles 1e-4 rad–179°, limits and rates log-uniform, "
               f"{time.perf_counter() - t0:.0f} s |")
    n_wrist = max(10, n_cases // 10)
    t0 = time.perf_counter()
    peak_j, refused = wrist_cases(n_wrist, rng)
    out.append(f"| with the wrist: peak joint velocity, acceleration, jerk / limit | reported {peak_j[0]:.3f}, "
               f"{peak_j[1]:.3f}, {peak_j[2]:.3f}; finite differences {peak_j[3]:.3f}, {peak_j[4]:.3f}, "
               f"{peak_j[5]:.3f} | {n_wrist} random states to targets, {refused} refused (way past the "
               f"singularity), {time.perf_counter() - t0:.0f} s |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    print(section(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000))
