"""``make bench``: speed and quality of trajgen against scipy, side by side in one run.

Prints the tables part by part (:func:`sections`) and writes them to ``out/bench.md`` and to
``docs/bench/tables.md``, the file the documentation's bench page includes, so the site shows the last run as
it came out.
Speed rows are ratios of runs interleaved in this same process, reported as their range over the runs
(:mod:`speed_bench`), so they hold on any machine while the absolute numbers do not.

Sections:
1. speed and files — ``plan`` at 1 kHz over 10⁴ waypoints against scipy ``RotationSpline`` construction +
   orders 0, 1, 2; construction; CSV against ``numpy.savetxt``; a 10⁷-sample plan's peak memory.
2. quality — a known smooth rotation path sampled at 40 uniform and 40 irregular times: largest deviation
   from the true path, RMS and peak |α| in the interior (between the third and the third-last waypoint),
   for trajgen, RotationSpline, the paper's recursion (where it stays finite) and Slerp.
3. coarse waypoints (:mod:`coarse_bench`) — the whole path's stray from the waypoints' geodesic polygon
   and peak |ω| against RotationSpline at the same times, untimed plans against stop-and-go, a
   roll–pitch–roll wrist's closest approach to its singularity.
4. timing from limits — duration against the trapezoid lower bound, against toppra on the same path
   (:mod:`timing_bench`), and over random inputs: single moves against the independent optimum and ruckig,
   continuity, α at the control rate, coarse waypoints against stop-and-go (:mod:`moves_bench`).
5. online generation against ruckig (:mod:`online_bench`), the paper's G² construction, the MuJoCo
   verifier's real-time factor and the servo stream (when the
   ``sim`` and ``drivers`` parts are installed).
6. many runs: ``sim.verify_many`` on 1 thread, every core and local Ray against the ``sim.verify`` loop
   (:mod:`many_bench`).

``make bench PARTS="speed online"`` reruns only the parts named (by module, e.g. ``speed`` for
:mod:`speed_bench`, or function, e.g. ``quality``), each in place of its section in the last tables, under its
heading with the date it was rerun.

After the speed part, the time base (:mod:`time_base_bench`): a motion with its times at 10⁴ s and at a Unix
timestamp against the same at 0, and its peak memory alone in a process.
"""

from __future__ import annotations

import datetime
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the shared random data

import trajgen
from trajgen.errors import TrajgenError
from trajgen.geometry import quaternion as quat
from trajgen.io import write_atomic

#: the bench page of the documentation includes this file
DOCS_TABLES = Path(__file__).resolve().parents[1] / "docs" / "bench" / "tables.md"


def random_walk(n, rng, lo_deg=1.0, hi_deg=60.0):
    angles = np.radians(rng.uniform(lo_deg, hi_deg, n - 1))
    axes = rng.normal(size=(n - 1, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    steps = Rotation.from_rotvec(axes * angles[:, None])
    q = [np.array([1.0, 0, 0, 0])]
    steps_q = steps.as_quat(scalar_first=True)
    for s in steps_q:
        q.append(quat.multiply(s, q[-1]))
    return np.array(q)


def smooth_path(t):
    """The known smooth path: a rotation vector made of slow sines (|ω| ≲ 1 rad/s)."""
    rv = np.stack([0.8 * np.sin(0.7 * t), 0.5 * np.cos(0.4 * t) - 0.5, 0.6 * np.sin(0.3 * t + 0.5)], -1)
    return Rotation.from_rotvec(rv).as_quat(scalar_first=True)


# ----------------------------------------------------------------------------- quality
def _interior_stats(q, alpha, qtrue):
    dev = np.degrees(quat.rotation_angle(q, qtrue))
    a = np.linalg.norm(alpha, axis=1)
    return dev.max(), np.sqrt(np.mean(a * a)), a.max()


def quality_rows():
    rng = np.random.default_rng(3)
    total = 20.0
    rows = []
    for kind in ("uniform", "irregular"):
        if kind == "uniform":
            tk = np.linspace(0, total, 40)
        else:
            tk = np.sort(np.concatenate([[0, total], rng.uniform(0, total, 38)]))
        qk = quat.align_signs(smooth_path(tk))
        tt = np.linspace(tk[2], tk[-3], 20_001)
        qtrue = smooth_path(tt)
        out = {}
        sp = trajgen.spherical_spline(qk, tk)
        qs, _, qdd = sp.derivatives(tt, 2)
        out["trajgen hermite5"] = _interior_stats(qs, quat.angular_acceleration(qs, qdd), qtrue)
        rs = RotationSpline(tk, Rotation.from_quat(qk, scalar_first=True))
        out["scipy RotationSpline"] = _interior_stats(rs(tt).as_quat(scalar_first=True), rs(tt, 2), qtrue)
        try:
            ps = trajgen.spherical_spline(qk, tk, method="paper")
            qs, _, qdd = ps.derivatives(tt, 2)
            stats = _interior_stats(qs, quat.angular_acceleration(qs, qdd), qtrue)
            out["paper recursion (G2)"] = stats if np.all(np.isfinite(stats)) else None
        except TrajgenError as exc:
            out["paper recursion (G2)"] = str(exc).split(":")[0]
        sl = Slerp(tk, Rotation.from_quat(qk, scalar_first=True))
        dev = np.degrees(quat.rotation_angle(sl(tt).as_quat(scalar_first=True), qtrue)).max()
        out["scipy Slerp"] = (dev, np.inf, np.inf)
        rows.append((kind, out))
    return rows


def timing_rows():
    rng = np.random.default_rng(5)
    rows = []
    straight = Rotation.from_rotvec(np.outer(np.radians(np.arange(10) * 20.0), [0, 0, 1]))
    cases = [("geodesic, 10 × 20°", straight.as_quat(scalar_first=True)),
             ("single 90° step", straight[[0]].as_quat(scalar_first=True).tolist()
              + Rotation.from_rotvec([0, 0, np.pi / 2]).as_quat(scalar_first=True)[None].tolist()),
             ("random walk, 10", random_walk(10, rng, 5, 60)),
             ("random walk, 100", random_walk(100, rng, 5, 60)),
             ("random walk, 1000", random_walk(1000, rng, 5, 60))]
    for n, q in cases:
        t0 = time.perf_counter()
        traj = trajgen.plan(q, rate=500, max_angular_velocity=2.0, max_angular_acceleration=8.0)
        dt = time.perf_counter() - t0
        info = traj.info["timing"]
        rows.append((n, info["duration"], info["lower_bound"], info["ratio_to_lower_bound"],
                     float(np.linalg.norm(traj.omega, axis=1).max()),
                     float(np.linalg.norm(traj.alpha, axis=1).max()), len(info["stops"]), dt))
    return rows


# ----------------------------------------------------------------------------- optional parts
def optional_rows():
    lines = []
    try:
        from paper_bench import bench_paper

        for r in bench_paper(n_eval=300_000, n_build=100):
            lines.append(f"| {r['name']} | {r['value']:,.1f} {r['unit']} | {r['detail']} |")
    except Exception as exc:
        lines.append(f"| paper bench | n/a | {type(exc).__name__}: {exc} |")
    try:
        import sim

        wrist = trajgen.load_wrist()
        wps = trajgen.load_waypoints(trajgen.config_path("demo.yaml"))
        traj = wps.plan(rate=500, wrist=wrist)
        rep = sim.verify(traj, wrist)
        lines.append(f"| MuJoCo verifier real-time factor | {rep.real_time_factor:,.0f}× | "
                     f"demo trajectory, {traj.duration:.1f} s at 500 Hz, 1 ms physics step |")
    except Exception as exc:
        lines.append(f"| MuJoCo verifier | n/a | {type(exc).__name__}: {exc} |")
    return lines


def quality_section() -> str:
    out = ["## Quality on a known smooth path (interior: third to third-last waypoint)", "",
           "| times | method | max deviation | RMS abs(α) | peak abs(α) |", "|---|---|---|---|---|"]
    for kind, res in quality_rows():
        for method, stats in res.items():
            if isinstance(stats, tuple):
                dev, rms, peak = stats
                rms_s = "impulses at waypoints" if np.isinf(rms) else f"{rms:.4f} rad/s²"
                peak_s = "∞ (ω jumps)" if np.isinf(peak) else f"{peak:.4f} rad/s²"
                out.append(f"| {kind} | {method} | {dev:.5f}° | {rms_s} | {peak_s} |")
            else:
                out.append(f"| {kind} | {method} | not finite: {stats} | | |")
    return "\n".join(out) + "\n"


def timing_section() -> str:
    out = ["## Timing from limits (ω ≤ 2 rad/s, α ≤ 8 rad/s²; random walks: 5°–60° steps, random axes)", "",
           "| waypoints | duration | trapezoid bound | ratio | peak abs(ω) | peak abs(α) | stops | plan time |",
           "|---|---|---|---|---|---|---|---|"]
    for n, dur, lb, ratio, w, a, stops, dt in timing_rows():
        out.append(f"| {n} | {dur:.2f} s | {lb:.2f} s | {ratio:.2f} | {w:.4f} | {a:.4f} | {stops} | {dt:.2f} s |")
    return "\n".join(out) + "\n"


def optional_section() -> str:
    out = ["## Paper construction, verifier", "", "| what | value | detail |", "|---|---|---|"]
    return "\n".join(out + optional_rows()) + "\n"


def sections():
    """The bench's parts in order: functions returning markdown. A part is one line here."""
    import bounded_bench
    import coarse_bench
    import many_bench
    import moves_bench
    import online_bench
    import smooth_bench
    import speed_bench
    import stream_bench
    import time_base_bench
    import timing_bench

    return [
        speed_bench.section,
        time_base_bench.section,
        quality_section,
        smooth_bench.section,
        coarse_bench.section,
        timing_section,
        timing_bench.section,
        moves_bench.section,
        bounded_bench.section,
        stream_bench.section,
        online_bench.section,
        many_bench.section,
        optional_section,
    ]


def main(argv=None):
    """All parts, or (``python bench/run.py speed online``) only the parts whose module or function name
    starts with one of the words given, each replacing its own section in the last tables written."""
    words = sys.argv[1:] if argv is None else argv
    chosen = [part for part in sections() if not words or any(_name(part).startswith(w) for w in words)]
    if not chosen:
        raise SystemExit(f"no bench part matches {' '.join(words)}: use one of "
                         + ", ".join(_name(part) for part in sections()))
    stamp = datetime.date.today().isoformat()
    fresh = []  # in order, each part's own (two parts may share a name: "timing" runs both)
    for part in chosen:
        fresh.append(part())
        print(fresh[-1], flush=True)
    if words and DOCS_TABLES.is_file():
        text = _replace_sections(DOCS_TABLES.read_text(encoding="utf-8"), fresh, stamp)
    else:
        text = "\n".join([f"# trajgen bench, {stamp}\n", *fresh])
    out = Path("out") / "bench.md"
    out.parent.mkdir(exist_ok=True)
    for path in (out, DOCS_TABLES):
        write_atomic(path, text)
        print(f"written to {path}")


def _name(part) -> str:
    """A part's name: its module for the parts kept in modules of their own, else its function."""
    module = part.__module__
    return module.removesuffix("_bench") if module not in ("__main__", "run") else part.__name__.removesuffix("_section")


def _replace_sections(text: str, parts, stamp: str) -> str:
    """``text`` with each section of ``parts`` put in place of the one with its heading (appended if new);
    the sections rerun say so under their heading."""
    for part in parts:
        heading = part.split("\n", 1)[0]
        redone = part.replace(heading, f"{heading}\n\n(rerun on {stamp})", 1)
        start = text.find(heading + "\n")
        if start < 0:
            text = text.rstrip("\n") + "\n\n" + redone
            continue
        end = text.find("\n## ", start + len(heading))
        text = text[:start] + redone.rstrip("\n") + "\n" + (text[end:] if end >= 0 else "")
    return text


if __name__ == "__main__":
    main()
