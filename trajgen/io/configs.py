"""Where the shipped YAML configs live: ``configs/`` in a source checkout (and an editable install),
``share/trajgen/configs`` under the environment's prefix when installed as a wheel, or under the user base
for ``pip install --user`` (all from the same files; see ``[tool.setuptools.data-files]``)."""

from __future__ import annotations

import site
import sys
from pathlib import Path

from trajgen.errors import InputError


def config_path(name: str) -> Path:
    """Path of a shipped config file, e.g. ``config_path("wrist.yaml")``."""
    candidates = [
        Path(__file__).resolve().parents[2] / "configs" / name,
        Path(sys.prefix) / "share" / "trajgen" / "configs" / name,
        Path(site.getuserbase()) / "share" / "trajgen" / "configs" / name,
    ]
    for path in candidates:
        if path.is_file():
            return path
    raise InputError(f"shipped config {name} not found (looked in {', '.join(map(str, candidates))})")


def read_yaml(path, what: str):
    """The parsed YAML document at ``path``; a missing file, bytes that are not UTF-8 and YAML syntax errors
    each raise one :class:`InputError` line naming ``what`` (e.g. "wrist config") and the file."""
    import yaml

    path = Path(path)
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
