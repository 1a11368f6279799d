"""Benchmark of the paper's G² construction (trajgen.splines.paper_spline.g2_spline).

Rows: construction time per segment (repeated 4-segment constructions on S^3 random walks with 0.3–1.2 rad
steps, where the recursion stays finite) and evaluation throughput of ``BezierSpline.evaluate`` at 10⁶
parameter values with order 0 and order 2. ``python bench/paper_bench.py`` prints the table.
"""

from __future__ import annotations

import time

import numpy as np

from trajgen.splines.paper_spline import g2_spline

from walks import sphere_walk


def _best(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_paper(n_eval=1_000_000, n_build=200, seed=0):
    """Rows ``{"name", "value", "unit", "detail"}``."""
    rng = np.random.default_rng(seed)
    data = [sphere_walk(rng, 3, 4, 0.3, 1.2) for _ in range(n_build)]
    g2_spline(data[0])  # warm up imports
    t0 = time.perf_counter()
    splines = [g2_spline(z) for z in data]
    build = time.perf_counter() - t0
    segs = sum(s.segments for s in splines)
    rows = [{"name": "g2_spline construction", "value": 1e6 * build / segs, "unit": "µs/segment",
             "detail": f"{n_build} × 4-segment cubic splines on S^3"}]
    sp = splines[0]
    u = np.random.default_rng(1).uniform(0, sp.segments, n_eval)
    for order in (0, 2):
        dt = _best(lambda o=order: sp.evaluate(u, o), 3)
        rows.append({"name": f"g2 evaluate order {order}", "value": n_eval / dt, "unit": "points/s",
                     "detail": f"{n_eval:.0e} points, best of 3 ({dt * 1e3:.0f} ms)"})
    return rows


def main():
    rows = bench_paper()
    w = max(len(r["name"]) for r in rows)
    for r in rows:
        print(f"{r['name']:<{w}}  {r['value']:>14,.1f} {r['unit']:<11} {r['detail']}")


if __name__ == "__main__":
    main()
