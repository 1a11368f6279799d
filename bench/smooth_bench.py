"""Smoothness on rough waypoints: trajgen against scipy's RotationSpline and against the ambient curve p/|p| it follows.

The data are rough random walks like teleoperation recordings (``tests/walks.rough_walk``: 60-400 waypoints,
2-80° steps about random axes, bursts 40-80 ms apart between long steps, alternating quaternion signs). Each
is sampled at 2 kHz over its interior (third to third-last waypoint); the table gives, over the walks, the
range of peak |α|, peak jerk and RMS |α| of trajgen divided by RotationSpline's on the same times, the same
for the ambient curve read on the sphere (p/|p|, which trajgen's construction converges to), and
trajgen divided by p/|p|. Jerk: trajgen's and p/|p|'s exact; RotationSpline's the central difference of its
exact α at a 10 µs step (scipy gives no third derivative). ``python bench/smooth_bench.py`` prints it.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the shared random data

from trajgen.geometry import quaternion as quat
from trajgen.splines.hermite_spline import ambient_spline, normalised_jet, spherical_spline

from walks import rough_walk

RATE = 2000.0
RS_STEP = 1e-5
#: the targets for trajgen ÷ RotationSpline: peak |α|, peak jerk, RMS |α|
BOUNDS = (0.9, 1.5, 1.35)
WALKS = [(seed, (60, 150, 250, 400)[seed % 4]) for seed in range(20)]


def _smoothness(alpha, jerk):
    a, j = np.linalg.norm(alpha, axis=1), np.linalg.norm(jerk, axis=1)
    return np.array([a.max(), j.max(), np.sqrt(np.mean(a * a))])


def _rates(q, qd, qdd, qddd):
    return quat.angular_velocity(q, qd), quat.angular_acceleration(q, qdd), quat.angular_jerk(q, qd, qdd, qddd)


def measure(seed, count):
    """One walk: the three smoothness triples, α against the difference of ω, knots, construction time."""
    q, times = rough_walk(seed, count)
    rot = Rotation.from_quat(q, scalar_first=True)
    t0 = time.perf_counter()
    spline = spherical_spline(rot, times)
    build = time.perf_counter() - t0
    t = np.arange(np.ceil(times[2] * RATE), np.floor(times[-3] * RATE)) / RATE
    omega, alpha, jerk = _rates(*spline.derivatives(t, 3))
    rs = RotationSpline(times, rot)
    rs_jerk = (rs(t + RS_STEP, 2) - rs(t - RS_STEP, 2)) / (2 * RS_STEP)
    ambient = ambient_spline(quat.align_signs(q), times)
    c4 = _rates(*normalised_jet(ambient, t))
    ours = _smoothness(alpha, jerk)
    diff = (omega[2:] - omega[:-2]) * (RATE / 2)
    return {"ours": ours, "rs": _smoothness(rs(t, 2), rs_jerk), "c4": _smoothness(c4[1], c4[2]),
            "alpha_vs_diff": np.abs(diff - alpha[1:-1]).max() / ours[0],
            "inserted": spline.info["inserted_knots"] / count, "shrunk": len(spline.info["shrunk_knots"]),
            "build_s": build, "min_radius": np.linalg.norm(ambient(t), axis=1).min()}


def _span(x, fmt="{:.2f}"):
    return f"{fmt.format(np.min(x))}–{fmt.format(np.max(x))}"


def section(walks=WALKS) -> str:
    rows = [measure(seed, count) for seed, count in walks]
    ours_rs = np.array([r["ours"] / r["rs"] for r in rows])
    c4_rs = np.array([r["c4"] / r["rs"] for r in rows])
    ours_c4 = np.array([r["ours"] / r["c4"] for r in rows])
    meets = np.all(ours_rs <= np.array(BOUNDS), axis=1)
    c4_meets = np.all(c4_rs <= np.array(BOUNDS), axis=1)
    sizes = sorted({c for _, c in walks})
    lines = [
        "## Smoothness on rough waypoints",
        "",
        f"{len(walks)} rough random walks (tests/walks.rough_walk, {'/'.join(map(str, sizes))} waypoints), "
        "sampled at 2 kHz, interior (third to third-last waypoint). Ranges over the walks.",
        "",
        "| quantity | trajgen ÷ RotationSpline | p/\\|p\\| ÷ RotationSpline | trajgen ÷ p/\\|p\\| | bound |",
        "|---|---|---|---|---|",
    ]
    for k, name in enumerate(("peak \\|α\\|", "peak jerk", "RMS \\|α\\|")):
        lines.append(f"| {name} | {_span(ours_rs[:, k])} | {_span(c4_rs[:, k])} | {_span(ours_c4[:, k])} "
                     f"| ≤ {BOUNDS[k]}× |")
    lines += [
        "",
        f"- All three bounds met on {int(meets.sum())} of {len(walks)} walks; the ambient curve p/|p| itself meets "
        f"them on {int(c4_meets.sum())}. The smallest |p| along the interior is "
        f"{_span([r['min_radius'] for r, ok in zip(rows, c4_meets, strict=True) if ok])} where p/|p| meets "
        f"them and {_span([r['min_radius'] for r, ok in zip(rows, c4_meets, strict=True) if not ok] or [np.nan])} "
        "where it does not: the walks on which the quintic swings deeper inside the sphere (between a burst "
        "and a long step) tend to be the rougher ones.",
        f"- Sampled α against the central difference of the sampled ω: "
        f"{_span([100 * r['alpha_vs_diff'] for r in rows], '{:.3f}')} % of peak |α|.",
        f"- Knots inserted per waypoint: {_span([r['inserted'] for r in rows])}; knots changed by the last "
        f"resort: {_span([r['shrunk'] for r in rows], '{:.0f}')}; construction "
        f"{_span([1e3 * r['build_s'] for r in rows], '{:.0f}')} ms.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    print(section())
