"""The shipped YAML configs, and reading a YAML file with one-line errors.

The shipped files are trajgen's package data ``trajgen/configs/*.yaml``, found through
:mod:`importlib.resources`, so they are the same from a source checkout, an editable install and a wheel
(in the repository ``trajgen/configs`` links to the top-level ``configs/`` folder that holds them).
"""

from __future__ import annotations

import functools
import re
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


def read_yaml(path, what: str, source: str | None = None):
    """The parsed YAML document at ``path``; a missing file, bytes that are not UTF-8 and YAML syntax errors
    each raise one :class:`~trajgen.errors.InputError` line naming ``what`` (e.g. "wrist config") and the file
    (a syntax error starts with ``source``, by default ``what`` and the file)."""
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
    return yaml_document(text, f"{what} {path}" if source is None else source)


#: a number with an exponent but no dot or no sign in it (1e9, 1.7e9, 5e-1): a float in YAML 1.2, which PyYAML
#: (YAML 1.1, whose floats need both) would read as a string
EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


@functools.cache
def _loaders():
    """The safe loaders, libyaml's first when PyYAML has it, each also reading :data:`EXPONENT_FLOAT` as a float."""
    import yaml

    bases = [b for b in (getattr(yaml, "CSafeLoader", None), yaml.SafeLoader) if b is not None]
    loaders = []
    for base in bases:
        loader = type(f"Numbers{base.__name__}", (base,), {})
        loader.add_implicit_resolver("tag:yaml.org,2002:float", EXPONENT_FLOAT, list("-+0123456789."))
        loaders.append(loader)
    return loaders


def yaml_document(text: str, source: str):
    """The document YAML ``text`` holds; a syntax error is one :class:`~trajgen.errors.InputError` line,
    ``source`` and the line, column and problem.

    Numbers may be written with an exponent alone (``time: 1.7e9``, ``5e-1``), as YAML 1.2 and every other
    reader of numbers take them. Parsed by libyaml when PyYAML has it (its wheels do: four times faster on a
    waypoint file of 10⁴ poses), else by PyYAML's own safe loader; both build the same documents. A syntax
    error is read again by PyYAML's loader, whose account of it is the more telling ("but got '-'")."""
    import yaml

    *fast, python = _loaders()
    for loader in fast:
        try:
            return yaml.load(text, Loader=loader)
        except yaml.YAMLError:
            pass
    try:
        return yaml.load(text, Loader=python)  # the same document if only libyaml refused it
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{source}: malformed YAML{where}: {problem}") from None
