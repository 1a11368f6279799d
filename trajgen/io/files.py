"""Output files: every path is checked writable before any work starts, and written atomically.

A run that fails never leaves a partial file: data goes to a temporary sibling in the same folder, which is
then moved over the target with ``os.replace`` (atomic on POSIX). An output folder of many files is built the
same way (:func:`building_folder`): in a temporary sibling folder, renamed into place when the run succeeds and
removed, with any parent folder the run created, when it fails or is interrupted. :func:`check_writable` creates and removes
that same sibling, so a folder that does not exist, a read-only folder or a path that is a directory is
reported before the work, not after it. :func:`check_folder` does the same for an output folder that may not
exist yet: it creates and removes a temporary folder where the first missing one would go. Both try the
operation itself rather than asking ``os.access``, which says yes to root on a read-only file system or
``/proc``.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

from trajgen.errors import InputError


def _folder(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def check_writable(path, what: str = "output", suffixes: tuple[str, ...] | None = None) -> Path:
    """``path`` as a Path once a file can be written there, else an :class:`~trajgen.errors.InputError` naming ``what``.

    ``suffixes`` (lower case, with the dot), when given, are the endings the file may have.
    """
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise InputError(f"{what} {path} must end in {' or '.join(suffixes)}")
    folder = _folder(path)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"cannot write {what} {path}: {folder} is a file, not a folder")
    if not folder.is_dir():
        raise InputError(f"cannot write {what} {path}: folder {folder} does not exist; create it first")
    if path.is_dir():
        raise InputError(f"cannot write {what} {path}: it is a folder; give a file name")
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise InputError(f"cannot write {what} {path}: no file can be created in {folder} ({exc.strerror}); "
                         "choose another folder") from None
    os.close(fd)
    os.unlink(tmp)
    return path


def check_folder(folder, what: str = "output folder") -> Path:
    """``folder`` as a Path once files can be written in it (creating it and its parents if need be), else an
    :class:`~trajgen.errors.InputError` naming ``what``. Nothing is left behind: the folder itself is created later, by the
    first write (see :func:`make_folder`)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{what} {folder} exists and is not a folder: give a folder path")
    probe = folder
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(f"cannot create {what} {folder}: {probe} is a file, not a folder")
    try:
        trial = tempfile.mkdtemp(dir=probe, prefix=".trajgen-check-")
    except OSError as exc:
        raise InputError(f"cannot write {what} {folder}: no file can be created in {probe} ({exc.strerror}); "
                         "choose another folder") from None
    os.rmdir(trial)
    return folder


def make_folder(folder, what: str = "output folder") -> Path:
    """Create ``folder`` with its parents (a one-line :class:`~trajgen.errors.InputError` if that fails)."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create {what} {folder}: {exc.strerror}") from None
    return folder


def write_atomic(path, data: bytes | str) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``."""
    if isinstance(data, str):
        data = data.encode()
    with open_atomic(path) as fh:
        fh.write(data)


@contextlib.contextmanager
def open_atomic(path):
    """A binary file that becomes ``path`` when the block ends without an exception (temporary sibling, then
    ``os.replace``); on any exception the temporary file is removed and ``path`` is untouched."""
    path = Path(path)
    folder = _folder(path)
    if not folder.is_dir():
        raise InputError(f"cannot write {path}: folder {folder} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        os.replace(tmp, path)
    except OSError as exc:
        os.unlink(tmp)
        raise InputError(f"cannot write {path}: {exc.strerror}") from None
    except BaseException:
        os.unlink(tmp)
        raise


@contextlib.contextmanager
def building_folder(folder, what: str = "output folder"):
    """A temporary folder beside ``folder`` to write the run's files into, which becomes ``folder`` when the block
    ends without an exception: renamed into place when ``folder`` does not exist, else its files moved into
    ``folder`` one by one with ``os.replace`` (the files already there that the run does not write stay).

    On any exception (Ctrl-C included) the temporary folder is removed with everything in it, and so is every
    parent of ``folder`` this call created, so a run that fails leaves no partial output folder (and an existing
    ``folder`` untouched). Check the path first with :func:`check_folder`."""
    folder = Path(folder)
    parent = _folder(folder)
    created = []                     # the parents this call creates, deepest first
    probe = parent
    while not probe.exists():
        created.append(probe)
        probe = _folder(probe)
    make_folder(parent, what)
    try:
        staging = Path(tempfile.mkdtemp(dir=parent, prefix=f".{folder.name or 'out'}.", suffix=".tmp"))
    except OSError as exc:
        _remove_empty(created)
        raise InputError(f"cannot write {what} {folder}: no folder can be created in {parent} ({exc.strerror}); "
                         "choose another folder") from None
    try:
        os.chmod(staging, 0o777 & ~_umask())      # mkdtemp makes 0700; give the folder the usual permissions
        yield staging
        _move_into_place(staging, folder, what)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        _remove_empty(created)
        raise


def _move_into_place(staging: Path, folder: Path, what: str) -> None:
    """``staging`` becomes ``folder``: one rename when ``folder`` does not exist, else file by file."""
    try:
        if not folder.exists():
            os.rename(staging, folder)
            return
        entries = sorted(staging.iterdir())
        for entry in entries:                      # checked before any file moves
            if (folder / entry.name).is_dir():
                raise InputError(f"cannot write {what} {folder}: {folder / entry.name} is a folder; remove it or "
                                 "choose another folder")
        for entry in entries:
            os.replace(entry, folder / entry.name)
        staging.rmdir()
    except OSError as exc:
        raise InputError(f"cannot write {what} {folder}: {exc.strerror or exc}") from None


def _remove_empty(folders: list[Path]) -> None:
    """Remove each folder of ``folders`` (deepest first) that is empty; leave any other."""
    for path in folders:
        with contextlib.suppress(OSError):
            path.rmdir()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
