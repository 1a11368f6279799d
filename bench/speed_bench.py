"""Speed of planning, evaluation and files against scipy and numpy, as ratios measured side by side.

Every row times trajgen and the reference in the same process, interleaved (A, B, A, B, ...) after a
warm-up, and reports the ratio of each run's pair: the range over the runs, which is what holds on another
machine, next to the best absolute times of this one. ``python bench/speed_bench.py`` prints the section.

Rows:
- ``plan`` of 10⁴ timed waypoints at 1 kHz (10⁶ samples of q, ω, α and the angular jerk) against scipy
  ``RotationSpline`` construction + calls of order 0, 1 and 2 on the same times;
- spline construction through the same 10⁴ waypoints against ``RotationSpline`` construction, the same on a
  coarser walk (10⁴ waypoints 0.1 s apart, 1°–40° steps), and the sampling alone (fit of the polynomial form
  and the 10⁶ samples, from a built spline);
- writing the 10⁶-sample trajectory to CSV (``Trajectory.save``) against ``numpy.savetxt(fmt='%.17g')``
  of the same array to a file (and NPZ, for scale);
- a 10⁷-sample plan (2.8 h at 1 kHz) written to CSV and NPZ by ``trajgen plan`` in a subprocess, with
  the subprocess' peak resident memory (``ru_maxrss`` of the child);
- where the construction's time goes, stage by stage, on both walks.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy
from scipy.spatial.transform import Rotation, RotationSpline

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the shared random data

import trajgen
from trajgen.geometry import quaternion as quat
from trajgen.splines.orientation_spline import OrientationSpline

from walks import random_walk_quats

RUNS = 3


def machine() -> str:
    """nproc, CPU model, Python, numpy and scipy versions."""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ""
    if hasattr(os, "getloadavg"):
        load = f", load average {os.getloadavg()[0]:.1f} at the start"
    return (f"{cpus} cores (nproc), {model}, Python {platform.python_version()}, numpy {np.__version__}, "
            f"scipy {scipy.__version__}{load}")


def paired_times(ours, theirs, runs=RUNS):
    """Times of ``ours()`` and ``theirs()``, interleaved, after one warm-up each: two lists of ``runs``."""
    ours(), theirs()
    a, b = [], []
    for _ in range(runs):
        for fn, out in ((ours, a), (theirs, b)):
            t0 = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t0)
    return a, b


def ratio_row(task, ours, theirs, reference, target):
    a, b = paired_times(ours, theirs)
    r = np.array(a) / np.array(b)
    return (f"| {task} | {min(a) * 1e3:,.0f} ms | {reference} {min(b) * 1e3:,.0f} ms | "
            f"{r.min():.2f}–{r.max():.2f}× ({len(r)} runs) | {target} |")


def waypoints(n=10_000, seed=0):
    """The bench data: a random walk with 1°–20° steps, 0.05–0.15 s apart."""
    rng = np.random.default_rng(seed)
    q, _ = random_walk_quats(n, seed, 1.0, 20.0)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.15, n - 1))])
    return quat.align_signs(q), t


def coarse_waypoints(n=10_000, seed=1):
    """A coarser walk: 1°–40° steps, 0.1 s apart."""
    q, _ = random_walk_quats(n, seed, 1.0, 40.0)
    return quat.align_signs(q), np.arange(n) * 0.1


def speed_rows():
    q, t = waypoints()
    rot = Rotation.from_quat(q, scalar_first=True)
    tt = np.arange(int(t[-1] * 1000) + 1) / 1000.0

    def rotation_spline_all():
        s = RotationSpline(t, rot)
        s(tt), s(tt, 1), s(tt, 2)

    rows = [ratio_row(f"plan at 1 kHz, 10⁴ waypoints ({len(tt):,} samples of q, ω, α and jerk)",
                      lambda: trajgen.plan(q, t, rate=1000), rotation_spline_all,
                      "RotationSpline + orders 0, 1, 2", "≤ 0.2×"),
            ratio_row("spline construction, 10⁴ timed waypoints", lambda: trajgen.spherical_spline(q, t),
                      lambda: RotationSpline(t, rot), "RotationSpline", "≤ 0.5×")]
    qc, tc = coarse_waypoints()
    rot_c = Rotation.from_quat(qc, scalar_first=True)
    rows.append(ratio_row("spline construction, 10⁴ waypoints 0.1 s apart, 1°–40° steps",
                          lambda: trajgen.spherical_spline(qc, tc), lambda: RotationSpline(tc, rot_c),
                          "RotationSpline", "≤ 0.5×"))
    built = trajgen.spherical_spline(q, t)
    # the evaluator alone: fit of the polynomial form + the samples, from a constructed spline
    rows.append(ratio_row("… of which sampling: polynomial fit + 10⁶ samples of q, ω, α and jerk",
                          lambda: OrientationSpline(built).sample(1000), rotation_spline_all,
                          "RotationSpline + orders 0, 1, 2", "(evaluator)"))
    traj = trajgen.plan(q, t, rate=1000)
    spline = traj.spline
    fit = min(paired_times(spline.spline.fast, lambda: None, 1)[0])
    info = spline.spline.fast().info
    rows.append(f"| fit of the polynomial form alone ({info['segments']:,} segments → {info['pieces']:,} pieces, "
                f"degree {info['degree']}) | {fit * 1e3:,.0f} ms | | | |")
    with tempfile.TemporaryDirectory() as tmp:
        csv, ref, npz = Path(tmp) / "a.csv", Path(tmp) / "b.csv", Path(tmp) / "a.npz"
        arr = traj.as_array()
        header = ",".join(traj.column_names())
        rows.append(ratio_row(f"write {len(traj):,} samples × {arr.shape[1]} columns to CSV", lambda: traj.save(csv),
                              lambda: np.savetxt(ref, arr, delimiter=",", header=header, comments="", fmt="%.17g"),
                              "numpy.savetxt('%.17g')", "≤ 0.3×"))
        size = csv.stat().st_size / 1e6
        ratio = ref.stat().st_size / 1e6
        write_npz = min(paired_times(lambda: traj.save(npz), lambda: None, 2)[0])
        rows.append(f"| … the CSV file | {size:,.0f} MB | savetxt {ratio:,.0f} MB | | reads back exactly |")
        rows.append(f"| write the same to NPZ | {write_npz * 1e3:,.0f} ms | | | |")
    return rows


def write_waypoint_file(path, q, t):
    """A waypoint YAML with one ``{time, quat}`` per line."""
    lines = ["waypoints:"] + [f"  - {{time: {float(ti)!r}, quat: [{', '.join(repr(float(x)) for x in qi)}]}}"
                              for ti, qi in zip(t, q, strict=True)]
    Path(path).write_text("\n".join(lines) + "\n")


MEASURE = """\
import resource, subprocess, sys
code = subprocess.run(sys.argv[1:]).returncode
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
sys.exit(code)
"""


def long_plan_rows(samples=10_000_000, rate=1000.0):
    """``trajgen plan`` of ``samples`` samples to CSV and NPZ in a subprocess: time, file size, peak RSS."""
    rows = []
    seconds = (samples - 1) / rate
    exe = Path(sys.executable).with_name("trajgen")
    with tempfile.TemporaryDirectory() as tmp:
        wp = Path(tmp) / "long.yaml"
        q, _ = waypoints(seed=1)
        write_waypoint_file(wp, q, np.linspace(0.0, seconds, len(q)))
        for suffix in (".csv", ".npz"):
            out = Path(tmp) / f"long{suffix}"
            cmd = [str(exe), "plan", str(wp), "--rate", f"{rate:g}", "--no-wrist", "-o", str(out)]
            t0 = time.perf_counter()
            # a wrapper process per run, so ru_maxrss of its children is this plan's alone (KiB on Linux)
            proc = subprocess.run([sys.executable, "-c", MEASURE, *cmd], capture_output=True, text=True)
            dt = time.perf_counter() - t0
            task = f"`trajgen plan` of {samples:,} samples ({seconds / 3600:.1f} h at {rate / 1000:g} kHz, 10⁴ waypoints) to {suffix}"
            if proc.returncode != 0:
                rows.append(f"| {task} | failed | {proc.stderr.strip()[-160:]} | | |")
                continue
            peak = int(proc.stdout.split()[-1])
            rows.append(f"| {task} | {dt:,.1f} s | file {out.stat().st_size / 1e9:,.2f} GB | "
                        f"peak RSS {peak / 1024:,.0f} MB | ≤ 1 GB |")
            out.unlink()
    return rows


def _best(fn, runs=7):
    """The best of ``runs`` timings of ``fn()`` after a warm-up (seconds), and its result."""
    out = fn()
    best = np.inf
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def construction_stages(q, t):
    """The construction of :func:`trajgen.spherical_spline` (no dwells, at rest at both ends) stage by stage,
    each stage timed on the previous one's results: [(stage, seconds)], then the whole and the number of
    cubic knots."""
    from trajgen.splines import ambient_curve as ac
    from trajgen.splines import hermite_spline as hs

    n = len(t)
    given = np.zeros(n, dtype=bool)
    given[[0, -1]] = True
    ends = ("not-a-knot", "not-a-knot")

    def constructions():
        vc, acc = ac.cubic_knot_derivatives(q, t)
        vc[0], acc[0], vc[-1], acc[-1] = 0.0, 0.0, 0.0, 0.0
        rows = ac.QuinticRows(q, t)
        vq, aq = rows.solve(given, vc, acc, ends)
        vq[0], aq[0], vq[-1], aq[-1] = 0.0, 0.0, 0.0, 0.0
        return rows, (vq, aq), (vc, acc)

    first, (rows, quintic, cubic) = _best(constructions)
    arcs = ac.PieceArcs(q[:-1], q[1:])
    choice, (labels, tolerance) = _best(lambda: ac._cubic_knots(t, q, quintic, cubic, arcs))
    rows.solve(given, *cubic, ends)  # the work bands in use, as in the construction

    def solved():
        data = [np.where(labels[:, None], c, x) for c, x in zip(cubic, quintic, strict=True)]
        v, a = rows.solve(labels | given, *data, ends)
        grown = ac._grown_cubic_knots(v, a, labels, t, tolerance)
        data = [np.where(grown[:, None], c, x) for c, x in zip(cubic, quintic, strict=True)]
        return rows.resolve(grown | given, *data, ends, labels | given, (v, a))

    second, _ = _best(solved)
    curve = ac.ambient_curve(q, t)
    jets, (v, a, jerk, jerk_in) = _best(lambda: hs._knot_jets(curve))
    refine, _ = _best(lambda: hs._refine(hs._AmbientJets(curve), q.T, t, v, a, jerk, jerk_in))
    whole, _ = _best(lambda: trajgen.spherical_spline(q, t))
    return [("the cubic and the quintic spline of the points (a tridiagonal and a banded solve)", first),
            ("the local choice: strays and distances at 3 times per piece, labels", choice),
            ("the quintic solved again with the cubic knots given, the check of every piece, the partial "
             "re-solve", second),
            ("the knot data and jerks of q = p/|p| (jets through the normalisation)", jets),
            ("refinement: control points, end jerks of every segment, inserted knots", refine),
            ("the whole construction", whole), ("knots that take the cubic's data (count)", int(labels.sum()))]


def stage_rows():
    """The stage table of :func:`construction_stages` on both walks."""
    bench, coarse = (construction_stages(*data) for data in (waypoints(), coarse_waypoints()))
    lines = ["", "Where the construction's time goes (best of 7 runs each; the stages do not add up to the whole, "
             "which also checks the input and assembles the spline):", "",
             "| stage | 10⁴ timed waypoints (ms) | 10⁴ waypoints 0.1 s apart, 1°–40° (ms) |", "|---|---|---|"]
    for (stage, a), (_, b) in zip(bench, coarse, strict=True):
        cells = (f"{a:,}", f"{b:,}") if isinstance(a, int) else (f"{a * 1e3:.1f}", f"{b * 1e3:.1f}")
        lines.append(f"| {stage} | {cells[0]} | {cells[1]} |")
    return lines


def section() -> str:
    lines = ["## Speed and files (ratios: trajgen ÷ reference, each run's pair interleaved in one process)", "",
             f"Machine: {machine()}.", "",
             "| task | trajgen (best) | reference (best) | ratio, range over runs | target |",
             "|---|---|---|---|---|"]
    lines += speed_rows()
    lines += long_plan_rows()
    lines += stage_rows()
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(section())
