"""Many runs: ``sim.verify_many`` on 1 thread, on every core and on a local Ray cluster, against the
one-by-one ``sim.verify`` loop, measured side by side in one process.

Every trajectory is planned by ``trajgen.plan`` for the shipped wrist through 3–8 random-walk waypoints (10°–35°
steps) at 0.4–0.9 s per segment, uniform or irregular, at 250 or 500 Hz (1 ms physics step), so durations and
lengths differ. Rows:

- 16 trajectories: the loop, ``verify_many(threads=1)`` and ``verify_many(threads=every core)``, interleaved
  (loop, 1, all; loop, 1, all; …) after a warm-up; ms per trajectory (best run) and the loop's time over each,
  as the range over the runs. Whole calls: model, checks, stepping and reports;
- the same 16 prepared (model built, commands checked): stepping and reports, MuJoCo's batch against the
  one-``MjData`` loop of ``sim.verify``, which is the part the threads share;
- 1,000 trajectories end to end (``verify_many`` on every core), beside the loop over the same 1,000 once;
- Ray on a local cluster of every core: start-up, then the 1,000 as tasks against the threads' time.

``python bench/many_bench.py [COUNT]`` prints the section (COUNT: the large set, default 1,000).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the shared random data

from planned import planned_trajectories
from speed_bench import machine

import trajgen
from trajgen.cores import usable_cores

RUNS = 3


def interleaved(fns: dict, runs: int = RUNS) -> dict:
    """Seconds of each function per run, interleaved, after one warm-up each."""
    for fn in fns.values():
        fn()
    times = {name: [] for name in fns}
    for _ in range(runs):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    return times


def _row(what: str, seconds: list[float], n: int, loop: list[float] | None, detail: str) -> str:
    ms = 1e3 * min(seconds) / n
    if loop is None:
        return f"| {what} | {ms:.2f} | — | {detail} |"
    r = np.array(loop) / np.array(seconds)
    return f"| {what} | {ms:.2f} | {r.min():.2f}–{r.max():.2f}× ({len(r)} runs) | {detail} |"


def sixteen_rows(trajectories) -> list[str]:
    import sim

    wrist, n, every = trajgen.load_wrist(), len(trajectories), usable_cores()
    times = interleaved({
        "loop": lambda: [sim.verify(t, wrist) for t in trajectories],
        "one": lambda: sim.verify_many(trajectories, wrist, threads=1),
        "all": lambda: sim.verify_many(trajectories, wrist, threads=every),
    })
    loop = times["loop"]
    rows = [_row("`sim.verify` one by one", loop, n, None, "the anchor"),
            _row("`verify_many`, 1 thread", times["one"], n, loop, "loop time ÷ this"),
            _row(f"`verify_many`, {every} threads (every core)", times["all"], n, loop, "loop time ÷ this")]
    r = np.array(times["one"]) / np.array(times["all"])
    rows.append(f"| threads' speedup, {every} over 1 | | {r.min():.2f}–{r.max():.2f}× | same runs |")
    return rows


def stepping_rows(trajectories) -> list[str]:
    """MuJoCo's batch on prepared commands against the one-MjData loop: stepping and reports, no setup."""
    import importlib

    from sim.verify_many import verify_commands

    stages = importlib.import_module("sim.verify")       # the module: the package's sim.verify is the function

    s = stages.setup(trajgen.load_wrist())
    cmds = [stages.commands(s, t) for t in trajectories]
    n, every = len(cmds), usable_cores()
    times = interleaved({
        "loop": lambda: [stages.judge(s, c, stages.step(s, c)) for c in cmds],
        "one": lambda: verify_commands(s, cmds, threads=1),
        "all": lambda: verify_commands(s, cmds, threads=every),
    })
    loop = times["loop"]
    return [_row("prepared runs: one `MjData` loop", loop, n, None, "`step` and `judge` of `sim.verify`"),
            _row("prepared runs: `mujoco.batch`, 1 thread", times["one"], n, loop, "loop time ÷ this"),
            _row(f"prepared runs: `mujoco.batch`, {every} threads", times["all"], n, loop, "loop time ÷ this")]


def thousand_rows(count: int) -> tuple[list[str], list, float]:
    import sim

    wrist, every = trajgen.load_wrist(), usable_cores()
    t0 = time.perf_counter()
    trajectories = planned_trajectories(count, seed=11)
    plan_s = time.perf_counter() - t0
    samples = sum(len(t) for t in trajectories)
    simulated = sum(t.duration for t in trajectories)
    t0 = time.perf_counter()
    reports = sim.verify_many(trajectories, wrist, threads=every)
    many_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for t in trajectories:
        sim.verify(t, wrist)
    loop_s = time.perf_counter() - t0
    passed = sum(r.passed for r in reports)
    detail = (f"{count:,} trajectories, {samples:,} samples, {simulated:,.0f} s simulated, {passed:,} pass; "
              f"planning them took {plan_s:.1f} s")
    rows = [f"| {count:,} end to end: `sim.verify` one by one | {1e3 * loop_s / count:.2f} | — | {loop_s:.1f} s |",
            f"| {count:,} end to end: `verify_many`, {every} threads | {1e3 * many_s / count:.2f} | "
            f"{loop_s / many_s:.2f}× (1 run) | {many_s:.1f} s; {detail} |"]
    return rows, trajectories, many_s


def ray_rows(trajectories, threads_s: float) -> list[str]:
    try:
        import ray
    except ImportError:
        return ["| Ray | n/a | | the cluster extra is not installed: pip install 'trajgen[cluster]' |"]
    import logging

    import sim

    wrist, n, every = trajgen.load_wrist(), len(trajectories), usable_cores()
    started = not ray.is_initialized()
    t0 = time.perf_counter()
    if started:
        ray.init(num_cpus=every, include_dashboard=False, logging_level=logging.WARNING)
    start_s = time.perf_counter() - t0
    try:
        sim.verify_many(trajectories[:every], wrist, ray="local")        # the workers' imports
        t0 = time.perf_counter()
        sim.verify_many(trajectories, wrist, ray="local")
        ray_s = time.perf_counter() - t0
    finally:
        if started:
            ray.shutdown()
    return [f"| Ray start-up (local, {every} CPUs) | | | {start_s:.1f} s, once per process |",
            f"| {n:,} on local Ray, 1 CPU per task | {1e3 * ray_s / n:.2f} | {threads_s / ray_s:.2f}× of the "
            f"threads' speed | {ray_s:.1f} s; Ray's overhead over the threads: {ray_s - threads_s:+.1f} s "
            f"({100 * (ray_s / threads_s - 1):+.0f} %) |"]


def section(count: int = 1000) -> str:
    lines = ["## Many runs: `sim.verify_many` on every core and on Ray, against the `sim.verify` loop", "",
             f"Machine: {machine()}. Reports equal the loop's in every field but the real-time factor.", "",
             "| what | ms per trajectory | speedup over the loop | detail |", "|---|---|---|---|"]
    wall0, cpu0 = time.perf_counter(), time.process_time()
    sixteen = planned_trajectories(16)
    lines += sixteen_rows(sixteen)
    lines += stepping_rows(sixteen)
    rows, trajectories, threads_s = thousand_rows(count)
    lines += rows
    lines += ray_rows(trajectories, threads_s)
    used = (time.process_time() - cpu0) / (time.perf_counter() - wall0)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines += ["", f"Load average at the end: {load:.1f} on {usable_cores()} cores; this process ran on {used:.2f} "
              "cores on average (its CPU time ÷ wall time, Ray's workers not counted): well below the cores it asked for "
              "means other work shared the machine and the times above are noisy."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(section(int(sys.argv[1]) if len(sys.argv) > 1 else 1000))
