"""Where the shipped YAML configs live: ``configs/`` in a source checkout, ``share/trajgen/configs`` when
installed as a wheel (both come from the same files; see ``[tool.setuptools.data-files]``)."""

from __future__ import annotations

import sys
from pathlib import Path

from trajgen.errors import InputError


def config_path(name: str) -> Path:
    """Path of a shipped config file, e.g. ``config_path("wrist.yaml")``."""
    candidates = [
        Path(__file__).resolve().parents[2] / "configs" / name,
        Path(sys.prefix) / "share" / "trajgen" / "configs" / name,
    ]
    for path in candidates:
        if path.is_file():
            return path
    raise InputError(f"shipped config {name} not found (looked in {', '.join(map(str, candidates))})")
