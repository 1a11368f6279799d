"""Bounded paths: ``max_deviation`` on coarse taught walks, ``smoothing`` on noisy recordings, room around a
wrist singularity.

1. **max_deviation** (2° and 5°) on random coarse walks (4–16 waypoints, 5–140° steps, random tool limits):
   the largest distance of the sampled path from the geodesic polygon ÷ the bound (independent:
   ``walks.polygon_stray``), the deviation used at the corners, the largest α step between samples ÷ α_max,
   and the duration against stopping at every waypoint (bang-bang per leg, closed form), against the
   interpolating default (``plan`` without the option) and against toppra's optimum on the same blended path.
2. **smoothing** on a smooth path at rest at both ends, sampled at 50–500 Hz with σ = 0.5° of noise per axis:
   the RMS error against the true path ÷ σ, the RMS jerk ÷ the true path's (finite differences of the true
   quaternion), for the smoothed plan and for the interpolant of the same samples.
3. **room around a wrist singularity**: taught sets of a roll–pitch–roll wrist whose polygon passes 1–4.5°
   from the singularity (margin 5°), planned with max_deviation 5°: the middle joint's closest approach and
   the room used.

Run alone: ``python bench/bounded_bench.py [cases]``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the shared random data

from trajgen.geometry import quaternion as quat
from trajgen.planning.planner import plan

RATE = 500.0


def _range(x):
    x = np.asarray(x, float)
    return f"median {np.median(x):.3f}, range {x.min():.3f}–{x.max():.3f}"


def deviation_rows(cases):
    from test_bounded import stop_and_go
    from timing_bench import toppra_on_path

    from trajgen.splines.blended import stretches, zone_lengths

    from walks import coarse_walk, polygon_stray

    rng = np.random.default_rng(2024)
    out = {deg: {k: [] for k in ("stray", "used", "step", "stop", "default", "toppra")} for deg in (2.0, 5.0)}
    for _ in range(cases):
        q = quat.align_signs(coarse_walk(rng, int(rng.integers(4, 17))))
        w, a = rng.uniform(0.5, 3.0), rng.uniform(1.0, 10.0)
        floor = stop_and_go(q, w, a)
        default = plan(q, rate=RATE, max_angular_velocity=w, max_angular_acceleration=a).duration
        for deg, rows in out.items():
            bound = np.radians(deg)
            traj = plan(q, rate=RATE, max_angular_velocity=w, max_angular_acceleration=a, max_deviation=bound)
            rows["stray"].append(polygon_stray(traj.q, q) / bound)
            used = np.asarray(traj.info["bounded"]["deviation_used"][1:-1])
            rows["used"].append(float(np.degrees(used.mean())) if used.size else 0.0)
            rows["step"].append(np.linalg.norm(np.diff(traj.alpha, axis=0), axis=1).max() / a)
            rows["stop"].append(traj.duration / floor)
            rows["default"].append(traj.duration / default)
            try:
                optimum = sum(toppra_on_path(p.spline, p.grid_u, w, a) for _, _, p in
                              stretches(q, zone_lengths(q, bound)))
                rows["toppra"].append(traj.duration / optimum)
            except ImportError:
                pass
    lines = ["| max_deviation | path ÷ bound (max) | deviation used per corner, mean ° | α step ÷ α_max (max) | "
             "÷ stop-and-go | ÷ interpolating default | ÷ toppra, same path |", "|---|---|---|---|---|---|---|"]
    for deg, r in out.items():
        lines.append(f"| {deg:g}° | {max(r['stray']):.6f} | {np.mean(r['used']):.2f} | {max(r['step']):.3f} | "
                     f"{_range(r['stop'])} | {_range(r['default'])} | "
                     f"{_range(r['toppra']) if r['toppra'] else '— (toppra not installed)'} |")
    return lines


def smoothing_rows(cases):
    from scipy.spatial.transform import Rotation
    from test_smoothing import SIGMA, SmoothPath, rms

    rows = ["| rate | cases | smoothed: RMS error ÷ σ | smoothed: RMS jerk ÷ true | interpolant: RMS error ÷ σ | "
            "interpolant: RMS jerk ÷ true |", "|---|---|---|---|---|---|"]
    for rate in (50.0, 100.0, 200.0, 500.0):
        res = {k: [] for k in ("e", "j", "ei", "ji")}
        rng = np.random.default_rng(int(rate))
        for _ in range(cases):
            truth = SmoothPath(rng, rng.uniform(3.0, 6.0))
            t = np.arange(0.0, truth.duration + 1e-9, 1.0 / rate)
            q = (Rotation.from_rotvec(rng.normal(0.0, SIGMA, (len(t), 3))) *
                 Rotation.from_quat(truth.quats(t), scalar_first=True)).as_quat(scalar_first=True)
            grid = np.linspace(t[0], t[-1], 4000)
            ref = Rotation.from_quat(truth.quats(grid), scalar_first=True)
            jt = rms(truth.jerk(grid))
            for key, kw in (("", {"smoothing": np.radians(2.5)}), ("i", {})):
                spline = plan(q, t, rate=rate, **kw).spline
                err = (Rotation.from_quat(spline.quaternions(grid), scalar_first=True) * ref.inv()).magnitude()
                res["e" + key].append(rms(err) / SIGMA)
                res["j" + key].append(rms(spline.angular_jerk(grid)) / jt)
        rows.append(f"| {rate:g} Hz | {cases} | {_range(res['e'])} | {_range(res['j'])} | {_range(res['ei'])} | "
                    f"{_range(res['ji'])} |")
    return rows


def room_rows(cases):
    from test_bounded import pitch_room, rpr_wrist, taught_sets_near_the_singularity

    wrist = rpr_wrist()
    closest, room, polygon = [], [], []
    for q, poly in taught_sets_near_the_singularity(wrist, cases, seed=1):
        traj = plan(q, rate=RATE, max_angular_velocity=2.0, max_angular_acceleration=8.0, wrist=wrist,
                    max_deviation=np.radians(5.0))
        closest.append(np.degrees(pitch_room(wrist, traj.q).min()))
        room.append(np.degrees(max(r["deviation"] for r in traj.info["bounded"].get("singularity_room", [{}]))))
        polygon.append(np.degrees(poly))
    return [f"{cases} taught sets of a roll–pitch–roll wrist whose polygon passes {min(polygon):.2f}–"
            f"{max(polygon):.2f}° from the singularity (margin 5°), max_deviation 5°: the middle joint's closest "
            f"approach {min(closest):.3f}–{max(closest):.3f}°, room used {min(room):.2f}–{max(room):.2f}°."]


def section(cases=60) -> str:
    t0 = time.perf_counter()
    dev = deviation_rows(cases)
    smooth = smoothing_rows(max(2, cases // 10))
    room = room_rows(max(3, cases // 6))
    return "\n".join([
        "## Bounded paths: max_deviation, smoothing, room around a wrist singularity", "",
        f"max_deviation on {cases} random coarse walks (4–16 waypoints, 5–140° steps, |ω| ≤ 0.5–3 rad/s, |α| ≤ "
        f"1–10 rad/s², {RATE:g} Hz). Durations are ratios: to stopping at every waypoint (bang-bang per leg), to "
        "the interpolating default on the same waypoints (which strays tens of degrees), and to toppra's optimum "
        "on the same blended path (bang-bang; the plan is C² with α ramped between samples).", "",
        *dev, "",
        "smoothing (tolerance 2.5°) on noisy recordings of smooth paths (σ = 0.5° per axis):", "",
        *smooth, "", *room, "", f"({time.perf_counter() - t0:.0f} s)", ""])


if __name__ == "__main__":
    print(section(int(sys.argv[1]) if len(sys.argv) > 1 else 60))
