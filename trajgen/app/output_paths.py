"""Output paths against the command's inputs and against each other, checked before any work.

An output that names one of the command's inputs (the trajectory, a config, the model, the servo port) or the
same file as another output would overwrite it: each is refused with one line naming the option, the path
and the input, before anything is read, computed or written. Two paths are the same file when the system
says so (a symlink or a hard link to the input is caught), else when they resolve to the same path (an
output that does not exist yet).
"""

from __future__ import annotations

import os
from pathlib import Path

from trajgen.errors import InputError


def same_file(a, b) -> bool:
    """Whether paths ``a`` and ``b`` name one file: the same inode when both exist, else the same resolved
    path."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return Path(a).resolve() == Path(b).resolve()


def check_distinct(outputs, inputs) -> None:
    """Refuse an output that is one of the inputs or the file of an earlier output.

    ``outputs``: ``(label, path)`` pairs, e.g. ``("--log", "log.csv")``; ``inputs``: ``(what, path)`` pairs,
    ``what`` read after "is", e.g. ``("the trajectory given", "traj.csv")``. A path of None (an option not
    given) is left out. The message is ``LABEL PATH is WHAT: choose another file name`` (or, for two
    outputs, ``LABEL PATH is also OTHER's file: ...``).
    """
    outputs = [(label, Path(path)) for label, path in outputs if path is not None]
    inputs = [(what, Path(path)) for what, path in inputs if path is not None]
    for k, (label, out) in enumerate(outputs):
        for what, source in inputs:
            if same_file(out, source):
                raise InputError(f"{label} {out} is {what}: choose another file name")
        for other, earlier in outputs[:k]:
            if same_file(out, earlier):
                raise InputError(f"{label} {out} is also {other}'s file: choose another file name for one of them")
