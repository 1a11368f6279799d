"""Timing from limits over random inputs: optimality, continuity, α at the control rate, stop-and-go.

Every input here is drawn at random (seeded), none chosen:

1. **Single moves** (two waypoints; angle log-uniform from 1e-4 rad to 179°, limits log-uniform over
   orders of magnitude: ω 0.03–10, α 0.03–100, jerk 0.1–10⁴): the duration of the timing ``plan`` uses
   (:func:`trajgen.planning.geodesic_move.time_geodesic`) ÷ the optimum derived independently
   (``tests/jerk_optimum.py``) and ÷ ruckig's 1-DoF time-optimal profile; a share of them through ``plan``
   itself at a random control rate, with the limits checked on every sample (1e-12 relative) and the final
   state to 1e-8.
2. **Steps along one geodesic** (2–10 waypoints on a great circle): the general path's averaged law ÷ the
   optimum.
3. **Start frames**: the same move or walk seen from 20 random frames (R ⊗ q ⊗ S): spread of the durations.
4. **One ulp**: a random component of the waypoints moved by one ulp: the largest relative change.
5. **α at the control rate** without a jerk limit: the largest step of α between two samples ÷ α_max, and
   what the implied jerk limit costs against the bang-bang optimum.
6. **Coarse waypoints** (``tests/walks.py`` ``coarse_walk``: 4–16 waypoints, 5–140° steps), untimed: the
   duration ÷ stopping at every waypoint along the geodesics (each step the optimal rest-to-rest move with the
   same limits: the jerk limit given, or the one the control rate implies), how many plans stop at every
   waypoint because that is faster than their smooth path, and, for the smooth path, its length ÷ the
   polygon's and the bang-bang optimum on it ÷ stop-and-go, to tell the path's share from the timing's.

Run alone: ``python bench/moves_bench.py [--quick]`` (needs ruckig from the ``bench`` extra).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the shared random data

from scipy.spatial.transform import Rotation

from trajgen.geometry import quaternion as quat
from trajgen.planning.double_s import double_s_duration, trapezoid_duration
from trajgen.planning.geodesic_move import time_geodesic
from trajgen.planning.planner import plan, plan_spline
from trajgen.planning.timing import ALPHA_STEP, ALPHA_STEP_MARGIN

from jerk_optimum import optimal_duration
from walks import coarse_walk, one_ulp, reframed, rotation_steps

#: case counts of the full run; ``--quick`` divides them by QUICK
SIZES = {"closed": 100_000, "ruckig": 10_000, "plans": 10_000, "geodesic": 100, "frames_moves": 100,
         "frames_walks": 6, "ulp_moves": 2000, "ulp_walks": 40, "alpha": 40, "coarse": 60}
QUICK = 50


def _pct(x, q):
    return float(np.percentile(x, q))


def random_limits(rng):
    return 10 ** rng.uniform(-1.5, 1.0), 10 ** rng.uniform(-1.5, 2.0), 10 ** rng.uniform(-1.0, 4.0)


def random_move(rng):
    """Two waypoints a random angle apart from a random frame, and random limits."""
    phi = float(np.exp(rng.uniform(np.log(1e-4), np.log(np.radians(179.0)))))
    axis = rng.normal(size=3)
    start = Rotation.random(random_state=rng)
    q = Rotation.concatenate([start, Rotation.from_rotvec(phi * axis / np.linalg.norm(axis)) * start])
    return q.as_quat(scalar_first=True), phi, random_limits(rng)


def ruckig_duration(angle, v, a, j):
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [angle], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    traj = Trajectory(1)
    if Ruckig(1).calculate(inp, traj) not in (Result.Working, Result.Finished):
        raise RuntimeError("ruckig failed")
    return float(traj.duration)


def _row(name, values, detail=""):
    v = np.asarray(values, float)
    return (f"| {name} | {len(v):,} | {_pct(v, 50):.6f} | {_pct(v, 99):.6f} | {v.max():.6f} | {v.min():.6f} | "
            f"{detail} |")


# ----------------------------------------------------------------------------- 1. single moves
def single_moves(n):
    rng = np.random.default_rng(1)
    closed, vs_ruckig = [], []
    t0 = time.perf_counter()
    for k in range(n["closed"]):
        q, phi, (v, a, j) = random_move(rng)
        d = time_geodesic(q[0], q[1], v, a, j)[0].duration
        closed.append(d / optimal_duration(phi, v, a, j))
        if k < n["ruckig"]:
            vs_ruckig.append(d / ruckig_duration(phi, v, a, j))
    closed_s = time.perf_counter() - t0
    ratios, worst_limit, worst_end, over = [], 0.0, 0.0, 0
    t0 = time.perf_counter()
    for _ in range(n["plans"]):
        q, phi, (v, a, j) = random_move(rng)
        best = optimal_duration(phi, v, a, j)
        traj = plan(q, None, rate=rng.uniform(50, 400) / best, max_angular_velocity=v, max_angular_acceleration=a,
                    max_angular_jerk=j)
        ratios.append(traj.info["duration"] / best)
        jerk = np.linalg.norm(traj.spline.angular_jerk(traj.t), axis=1).max()
        peak = max(np.linalg.norm(traj.omega, axis=1).max() / v, np.linalg.norm(traj.alpha, axis=1).max() / a,
                   jerk / j)
        worst_limit = max(worst_limit, peak)
        over += peak > 1 + 1e-12
        worst_end = max(worst_end, float(quat.rotation_angle(traj.q[-1], q[1])))
    plans_s = time.perf_counter() - t0
    rows = [_row("single-move timing ÷ independent optimum", closed, f"{closed_s:.0f} s"),
            _row("single-move timing ÷ ruckig", vs_ruckig, "the first of them"),
            _row("plan ÷ independent optimum", ratios,
                 f"{plans_s:.0f} s; peak ÷ limit on the samples ≤ {worst_limit:.15f} ({over} over 1e-12); "
                 f"final rotation error ≤ {worst_end:.1e} rad")]
    return rows


# ----------------------------------------------------------------------------- 2. geodesic steps
def geodesic_steps(n):
    rng = np.random.default_rng(2)
    ratios = []
    for _ in range(n["geodesic"]):
        phi, steps = np.radians(rng.uniform(1, 179)), int(rng.integers(2, 11))
        v, a, j = random_limits(rng)
        axis = rng.normal(size=3)
        start = Rotation.random(random_state=rng)
        q = (Rotation.from_rotvec(np.outer(np.linspace(0, phi, steps + 1), axis / np.linalg.norm(axis)))
             * start).as_quat(scalar_first=True)
        best = optimal_duration(phi, v, a, j)
        d = plan_spline(q, None, rate=rng.uniform(200, 800) / best, max_angular_velocity=v,
                        max_angular_acceleration=a, max_angular_jerk=j).duration
        ratios.append(d / best)
    return [_row("2–10 steps along one geodesic ÷ optimum", ratios, "the general path and its averaged law")]


# ----------------------------------------------------------------------------- 3–4. continuity
def _walk_limits(rng, jerk):
    return {"max_angular_velocity": 10 ** rng.uniform(-0.5, 0.7), "max_angular_acceleration": 10 ** rng.uniform(0, 1.5),
            "max_angular_jerk": 10 ** rng.uniform(0.5, 3.0) if jerk else None}


def continuity(n):
    rng = np.random.default_rng(3)
    spread_moves = []
    for _ in range(n["frames_moves"]):
        q, phi, (v, a, j) = random_move(rng)
        d = [plan_spline(reframed(q, rng), None, rate=500, max_angular_velocity=v, max_angular_acceleration=a,
                         max_angular_jerk=j).duration for _ in range(20)]
        spread_moves.append(max(d) / min(d) - 1)
    spread_walks = []
    for k in range(n["frames_walks"]):
        q = coarse_walk(rng, int(rng.integers(3, 9)), lo_deg=5, hi_deg=90)
        lim = _walk_limits(rng, k % 2 == 0)
        d = [plan_spline(reframed(q, rng), None, rate=500, **lim).duration for _ in range(20)]
        spread_walks.append(max(d) / min(d) - 1)
    ulp_moves = []
    for _ in range(n["ulp_moves"]):
        q, phi, (v, a, j) = random_move(rng)
        lim = {"max_angular_velocity": v, "max_angular_acceleration": a, "max_angular_jerk": j}
        d0, d1 = (plan_spline(x, None, rate=500, **lim).duration for x in (q, one_ulp(q, rng)))
        ulp_moves.append(abs(d1 / d0 - 1))
    ulp_walks = []
    for k in range(n["ulp_walks"]):
        q = coarse_walk(rng, int(rng.integers(3, 12)), lo_deg=5, hi_deg=140)
        lim = _walk_limits(rng, k % 2 == 0)
        d0, d1 = (plan_spline(x, None, rate=500, **lim).duration for x in (q, one_ulp(q, rng)))
        ulp_walks.append(abs(d1 / d0 - 1))
    fmt = "| {} | {:,} | {:.1e} | {:.1e} | {} |"
    return [fmt.format("single moves, 20 start frames each: (max − min) ÷ min", len(spread_moves),
                       np.median(spread_moves), max(spread_moves), "bound 5e-3"),
            fmt.format("coarse walks (3–8 waypoints), 20 start frames each", len(spread_walks),
                       np.median(spread_walks), max(spread_walks), "bound 5e-3"),
            fmt.format("single moves, one ulp: relative change of the duration", len(ulp_moves),
                       np.median(ulp_moves), max(ulp_moves), "bound 1e-3"),
            fmt.format("coarse walks (3–11 waypoints), one ulp", len(ulp_walks), np.median(ulp_walks),
                       max(ulp_walks), "bound 1e-3")]


# ----------------------------------------------------------------------------- 5. α at the control rate
def alpha_steps(n):
    rng = np.random.default_rng(5)
    steps, costs = [], []
    for k in range(n["alpha"]):
        q = coarse_walk(rng, 2 if k % 4 == 0 else int(rng.integers(3, 10)), lo_deg=5, hi_deg=120)
        lim = _walk_limits(rng, False)
        rate = float(10 ** rng.uniform(1.7, 3.0))
        traj = plan(q, None, rate=rate, **lim)
        steps.append(np.linalg.norm(np.diff(traj.alpha, axis=0), axis=1).max() / lim["max_angular_acceleration"])
        costs.append(traj.info["timing"]["ratio_to_time_optimal"])
    rows = [f"| random walks and moves at 50–1000 Hz | {len(steps)} | {np.median(steps):.4f} | {max(steps):.4f} | "
            f"duration ÷ bang-bang optimum on the same path: median {np.median(costs):.4f}, worst {max(costs):.4f} |"]
    # the cost of the implied jerk on single moves, in closed form: double-S ÷ trapezoid, by rate
    share = ALPHA_STEP_MARGIN * ALPHA_STEP
    cost_rows = []
    for rate in (50, 100, 250, 500, 1000):
        c = []
        for _ in range(2000):
            phi, v, a = np.radians(rng.uniform(5, 140)), 10 ** rng.uniform(-0.3, 0.7), 10 ** rng.uniform(0, 1.5)
            c.append(double_s_duration(phi, v, a, share * a * rate) / trapezoid_duration(phi, v, a))
        cost_rows.append(f"| {rate} Hz | {np.median(c):.4f} | {_pct(c, 90):.4f} | {max(c):.4f} |")
    return rows, cost_rows


# ----------------------------------------------------------------------------- 6. coarse waypoints
def stop_and_go(n):
    rng = np.random.default_rng(6)
    out = {}
    for jerk in (None, 40.0):
        ratios, stops, lengths, shape = [], [], [], []
        for _ in range(n["coarse"]):
            q = coarse_walk(rng, int(rng.integers(4, 17)))
            traj = plan(q, None, rate=500, max_angular_velocity=2.0, max_angular_acceleration=5.0, max_angular_jerk=jerk)
            timing = traj.info["timing"]
            limit = jerk if jerk is not None else timing["implied_limits"]["max_angular_jerk"]
            steps = rotation_steps(q)
            ratios.append(traj.info["duration"] / sum(double_s_duration(x, 2.0, 5.0, limit) for x in steps))
            stops.append(bool(timing["stops"]))
            # the smooth path's share: its length and its bang-bang optimum (the pieces the plan compared)
            smooth = [p for p in timing["pieces"] if p["waypoints"][1] > p["waypoints"][0] + 1]
            if smooth:
                lengths.append(sum(p["path_angle"] for p in smooth) / steps.sum())
                shape.append(sum(p["time_optimal"] for p in smooth)
                             / sum(trapezoid_duration(x, 2.0, 5.0) for x in steps))
        out[jerk] = (np.array(ratios), np.array(stops), np.array(lengths), np.array(shape))
    return out


def section(quick=False) -> str:
    n = {k: max(2, v // QUICK) if quick else v for k, v in SIZES.items()}
    head = "| measure | cases | median | 99th percentile | worst | best | detail |"
    rule = "|---|---|---|---|---|---|---|"
    singles = single_moves(n)
    geo = geodesic_steps(n)
    cont = continuity(n)
    alpha, cost = alpha_steps(n)
    coarse = stop_and_go(n)
    coarse_rows = []
    for jerk, (r, stops, length, shape) in coarse.items():
        coarse_rows.append(
            f"| {'implied by 500 Hz (ω 2, α 5)' if jerk is None else f'{jerk:g} (ω 2, α 5)'} | {len(r)} | "
            f"{np.median(r):.3f} | {r.max():.6f} | {int((r > 1 + 1e-9).sum())} | {int(stops.sum())} | "
            f"{np.median(length):.3f} (max {length.max():.3f}) | {np.median(shape):.3f} (max {shape.max():.3f}) |")
    return "\n".join([
        "## Timing from limits over random inputs", "",
        "Single moves: two waypoints, angle log-uniform 1e-4 rad–179°, limits log-uniform (ω 0.03–10 rad/s, "
        "α 0.03–100 rad/s², jerk 0.1–10⁴ rad/s³), random frames; the optimum is derived independently of trajgen "
        "(`tests/jerk_optimum.py`). `plan` rows run at a random rate (50–400 samples a move) with every limit "
        "checked on every sample.", "",
        head, rule, *singles, *geo, "",
        "Continuity: the same input from 20 random frames (R ⊗ q ⊗ S, an isometry: the optimum is the same), and "
        "one ulp of one random component.", "",
        "| measure | cases | median | worst | bound |", "|---|---|---|---|---|", *cont, "",
        f"α at the control rate without a jerk limit: the rate implies j = {ALPHA_STEP_MARGIN:g} × "
        f"{ALPHA_STEP:g} × α_max × rate, so a step of α between consecutive samples is ≤ {ALPHA_STEP:g} α_max.", "",
        "| plans | cases | median step ÷ α_max | worst step ÷ α_max | cost |", "|---|---|---|---|---|", *alpha, "",
        "What the implied jerk costs a single move (double-S with it ÷ the trapezoid without it; random moves of "
        "5–140° under ω 0.5–5 rad/s, α 1–30 rad/s²; it adds about τ = α_max / j = 11 samples to a move, whatever its length):",
        "",
        "| control rate | median | 90th percentile | worst |", "|---|---|---|---|", *cost, "",
        "Coarse waypoints (4–16, steps 5–140°), untimed, against stopping at every waypoint along the geodesics "
        "(each step the optimal rest-to-rest move with the same limits, the jerk limit included). A plan whose "
        "smooth path would take longer stops at every waypoint instead (`info['timing']['stops']`). For the "
        "smooth paths, their length ÷ the polygon's and the bang-bang optimum on them ÷ stop-and-go (bang-bang "
        "too) show the path's share: where the latter is above 1, no timing of that path can beat stop-and-go.",
        "",
        "| jerk limit | walks | median ÷ stop-and-go | worst | slower than stop-and-go | stop at every waypoint "
        "| smooth path's length ÷ polygon, median | its bang-bang optimum ÷ stop-and-go, median |",
        "|---|---|---|---|---|---|---|---|", *coarse_rows, ""])


if __name__ == "__main__":
    print(section(quick="--quick" in sys.argv))
