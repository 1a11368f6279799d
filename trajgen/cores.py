"""How many cores this process may use: the thread count of the curve evaluator and of the CSV writer."""

from __future__ import annotations

import os

__all__ = ["usable_cores"]


def usable_cores() -> int:
    """The CPUs this process may run on, from its affinity mask (``taskset``, cgroup cpusets, a pinned
    stream), not the machine's count: ``os.process_cpu_count`` where Python has it (3.13), else
    ``os.sched_getaffinity`` (Linux), else ``os.cpu_count``. At least 1."""
    process_count = getattr(os, "process_cpu_count", None)
    if process_count is not None:
        return process_count() or 1
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):  # no affinity on this platform
        return os.cpu_count() or 1
