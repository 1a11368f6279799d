"""Many trajectories on a Ray cluster: tasks over chunks, each a :func:`sim.verify_many` on its node's cores.

The driver checks everything first, as :func:`sim.verify_many` does: the model side once, and every
trajectory's joint path and control periods, so that bad input raises before a task starts. The tasks get
the joint paths found (no node annotates again), the wrist and simulation settings read here and the compiled
model (a node reads no file of the driver's), and the options; each returns its chunk's reports, which are therefore :func:`sim.verify`'s (the same
functions on the same inputs, MuJoCo's batch being bit-identical to a loop).

``address="local"`` starts Ray on this machine (all its cores, no dashboard); any other address is passed
to ``ray.init(address=…)`` (``"auto"``, ``"ray://head:10001"``, ``"10.0.0.5:6379"``). A Ray already connected
in this process is used as it is, so the start-up (seconds) is paid once per process. The nodes of a
cluster need trajgen and MuJoCo installed (``pip install 'trajgen[cluster]'``), as any Ray task needs its
modules.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Sequence

from sim.verify import VerifyReport, setup
from trajgen import Trajectory
from trajgen.errors import InputError
from trajgen.extras import require
from trajgen.robot import Wrist, load_wrist

#: tasks per Ray CPU the cluster has: small enough chunks to balance the load, large enough to batch
TASKS_PER_CPU = 2
#: trajectories per task at most
MAX_CHUNK = 64


def import_ray():
    """The ``ray`` module, or one line saying how to install it (:class:`~trajgen.errors.MissingExtraError`)."""
    return require("ray", "running on Ray")


def connect(ray, address: str) -> None:
    """Join ``address`` (``"local"``: start Ray here) unless this process is connected already."""
    if ray.is_initialized():
        return
    import logging

    try:
        if address == "local":
            ray.init(include_dashboard=False, logging_level=logging.WARNING)
        else:
            ray.init(address=address, logging_level=logging.WARNING)
    except Exception as exc:       # Ray's start-up raises plain Exceptions too (a node that did not come up in time)
        with contextlib.suppress(Exception):    # a half-started Ray would be joined as it is by the next call
            ray.shutdown()
        text = " ".join(line.strip() for line in str(exc).splitlines() if line.strip()).rstrip(".")
        why = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
        if len(why) > 300:
            why = why[:297] + "..."
        if address == "local":
            raise InputError(f"cannot start Ray on this machine (--ray local): {why}; check that it has the memory "
                             "and free ports Ray needs (`ray start --head` shows its own log), or run without --ray "
                             "(--jobs N uses this machine's cores)") from None
        raise InputError(f"cannot join the Ray cluster at {address!r}: {why}; check that the cluster is up and the "
                         "address is its head's (`ray status` on the head), or run without --ray") from None


def verify_on_ray(trajectories: Sequence[Trajectory], wrist: Wrist | None = None, *, address: str,
                  threads: int | None = None, names: Sequence[str], progress: Callable[[int], None] | None = None,
                  **verify_options) -> list[VerifyReport]:
    """:func:`sim.verify_many` as Ray tasks of ``threads`` (default 1) MuJoCo threads and Ray CPUs each."""
    from sim.verify_many import check_threads, named_commands

    if not isinstance(address, str) or not address.strip():
        raise InputError(f"ray must be 'local' or the address of a Ray cluster, got {address!r}")
    per_task = 1 if threads is None else check_threads(threads)
    ray = import_ray()
    base = wrist if wrist is not None else load_wrist()     # read here: the nodes read no file of ours
    s = setup(base, **verify_options)
    planned = [c.trajectory for c in named_commands(s, list(trajectories), list(names))]
    if not planned:
        return []
    connect(ray, address)
    largest = max((n["Resources"].get("CPU", 0) for n in ray.nodes() if n.get("Alive")), default=0)
    if per_task > largest:
        raise InputError(f"{per_task} threads per Ray task, but the largest node of the cluster has "
                         f"{largest:g} CPUs: no task could start; ask for at most {largest:g}")
    options = dict(verify_options, params=s.params)
    if "model" in options:
        options["model"] = s.model           # compiled here: the nodes need no copy of the file
    shared = ray.put((base, options))
    cpus = max(1, int(ray.cluster_resources().get("CPU", 1)) // per_task)
    size = max(1, min(MAX_CHUNK, math.ceil(len(planned) / (TASKS_PER_CPU * cpus))))
    task = ray.remote(num_cpus=per_task)(verify_chunk)
    pending = {task.remote(planned[lo:lo + size], shared, per_task): lo for lo in range(0, len(planned), size)}
    reports: list[VerifyReport | None] = [None] * len(planned)
    done = 0
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        lo = pending.pop(ready[0])
        chunk = ray.get(ready[0])
        reports[lo:lo + len(chunk)] = chunk
        done += len(chunk)
        if progress is not None:
            progress(done)
    return reports


def verify_chunk(trajectories: list[Trajectory], shared, threads: int) -> list[VerifyReport]:
    """One task: the reports of ``trajectories`` on this node (``shared``: the wrist and the options)."""
    from sim.verify_many import verify_many

    wrist, options = shared
    return verify_many(trajectories, wrist, threads=threads, **options)
