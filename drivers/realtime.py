"""Real-time service for the streaming loop, where the OS permits it; everything restored afterwards.

Inside :func:`realtime_section` the calling thread runs with the ``SCHED_FIFO`` priority asked for (so no
ordinary process pre-empts it while it waits for its next deadline), optionally pinned to one core; the
process's memory is locked (``mlockall``: no page fault stalls the loop); and the garbage collector is kept
out (``gc.freeze()`` moves every existing object out of its reach, ``gc.disable()`` stops collections; the
loop's buffers are preallocated, so reference counting frees the rest). Any step the OS refuses gives one
warning line and the stream goes on without it. On exit the previous scheduler, affinity, memory locking
and collector state come back. These are the means ros2_control's real-time loops rely on too.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import errno
import gc
import os

from drivers.config import RealtimeSettings

MCL_CURRENT, MCL_FUTURE, MCL_ONFAULT = 1, 2, 4


@dataclasses.dataclass
class RealtimeGranted:
    """What the OS granted: ``priority`` (SCHED_FIFO, or None), ``memory_locked``, ``cpu`` (or None),
    ``gc_frozen``; ``refused`` lists what it refused and why (the warning)."""

    priority: int | None = None
    memory_locked: bool = False
    cpu: int | None = None
    gc_frozen: bool = False
    refused: list[str] = dataclasses.field(default_factory=list)

    @property
    def warning(self) -> str | None:
        if not self.refused:
            return None
        return f"real-time settings refused by the OS: {'; '.join(self.refused)}; streaming without them"


def _libc():
    return ctypes.CDLL(None, use_errno=True)


def _lock_memory() -> None:
    libc = _libc()
    if libc.mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) == 0:   # ONFAULT: lock pages as they are touched
        return
    err = ctypes.get_errno()
    if err == errno.EINVAL and libc.mlockall(MCL_CURRENT | MCL_FUTURE) == 0:   # kernels before 4.4
        return
    err = ctypes.get_errno() or err
    raise OSError(err, os.strerror(err))


@contextlib.contextmanager
def realtime_section(settings: RealtimeSettings, warn=None):
    """Context manager yielding :class:`RealtimeGranted`; ``warn(line)`` gets the one warning, if any."""
    got = RealtimeGranted()
    undo = contextlib.ExitStack()
    with undo:
        if settings.cpu is not None:
            try:
                old_cpus = os.sched_getaffinity(0)
                os.sched_setaffinity(0, {settings.cpu})
                undo.callback(os.sched_setaffinity, 0, old_cpus)
                got.cpu = settings.cpu
            except (OSError, ValueError) as exc:
                got.refused.append(f"pinning to CPU {settings.cpu} ({getattr(exc, 'strerror', None) or exc})")
        if settings.priority is not None:
            try:
                old = os.sched_getscheduler(0), os.sched_getparam(0)
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(settings.priority))
                undo.callback(os.sched_setscheduler, 0, old[0], old[1])
                got.priority = settings.priority
            except OSError as exc:
                got.refused.append(f"SCHED_FIFO priority {settings.priority} ({exc.strerror})")
        if settings.lock_memory:
            try:
                _lock_memory()
                undo.callback(_libc().munlockall)
                got.memory_locked = True
            except OSError as exc:
                got.refused.append(f"mlockall ({exc.strerror})")
        if settings.enabled:
            was_enabled = gc.isenabled()
            gc.collect()
            gc.freeze()
            gc.disable()
            undo.callback(lambda: (gc.unfreeze(), gc.enable() if was_enabled else None))
            got.gc_frozen = True
        if got.warning and warn is not None:
            warn(got.warning)
        yield got
