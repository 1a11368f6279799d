"""The shipped YAML configs, and reading a YAML file with one-line errors.

The shipped files are trajgen's package data ``trajgen/configs/*.yaml``, found through
:mod:`importlib.resources`, so they are the same from a source checkout, an editable install and a wheel
(in the repository ``trajgen/configs`` links to the top-level ``configs/`` folder that holds them).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from trajgen.errors import InputError


def config_path(name: str) -> Path:
    """Path of a shipped config file.

    Parameters
    ----------
    name : str
        A file of the shipped ``configs/`` folder, e.g. ``"wrist.yaml"``, ``"servos.yaml"``, ``"demo.yaml"``.

    Returns
    -------
    pathlib.Path
        The installed file (the package's data is on disk: trajgen is not imported from a zip).

    Examples
    --------
    >>> from trajgen.io import config_path
    >>> config_path("wrist.yaml").name
    'wrist.yaml'
    """
    folder = Path(str(resources.files("trajgen") / "configs"))
    path = folder / name
    if not path.is_file():
        shipped = sorted(p.name for p in folder.glob("*.yaml"))
        raise InputError(f"no shipped config named {name!r} in {folder}: choose one of {', '.join(shipped)}")
    return path


def read_yaml(path, what: str):
    """The parsed YAML document at ``path``; a missing file, bytes that are not UTF-8 and YAML syntax errors
    each raise one :class:`~trajgen.errors.InputError` line naming ``what`` (e.g. "wrist config") and the file."""
    import yaml

    path = Path(path)
    if path.is_dir():
        raise InputError(f"{what} {path} is a folder: give the path of a YAML file")
    if not path.is_file():
        raise InputError(f"{what} {path} does not exist: give the path of a YAML file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {path} is not UTF-8 text (byte {exc.start}): save it as UTF-8") from None
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise InputError(f"{what} {path}: not valid YAML ({str(exc).splitlines()[0]})") from None
