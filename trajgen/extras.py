"""The optional dependencies: which extra of ``pip install 'trajgen[...]'`` brings each one.

The core (planning, splines, samples, files) needs numpy, scipy and pyyaml only. The outer layers need more:
``sim`` MuJoCo (and matplotlib for figures, imageio for videos), ``drivers`` the Dynamixel SDK, the cluster
runs Ray. :func:`require` imports one of them or raises :class:`~trajgen.errors.MissingExtraError` with the
install command, so a missing extra is one line, never a traceback from deep inside a run.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

from trajgen.errors import MissingExtraError

__all__ = ["EXTRA_OF", "install_hint", "require", "require_all"]

#: the extra that installs each optional top-level module
EXTRA_OF = {
    "mujoco": "sim",
    "matplotlib": "sim",
    "imageio": "sim",
    "dynamixel_sdk": "servo",
    "ray": "cluster",
    "toppra": "bench",
    "ruckig": "bench",
}


def install_hint(*modules: str) -> str:
    """The command that installs the extras of ``modules``, e.g. ``pip install 'trajgen[sim]'``."""
    extras = sorted({EXTRA_OF[m.split(".")[0]] for m in modules})
    return f"pip install 'trajgen[{','.join(extras)}]'"


def require(module: str, what: str) -> ModuleType:
    """Import ``module`` (an optional dependency), or raise one line saying what needs it and how to install it.

    Parameters
    ----------
    module : str
        The module to import, e.g. ``"mujoco"`` or ``"imageio.v2"``; its top-level name must be in
        :data:`EXTRA_OF`.
    what : str
        What needs it, for the message, e.g. ``"trajgen verify"``.

    Raises
    ------
    MissingExtraError
        When the module (not one of its own imports) is not installed.
    """
    top = module.split(".")[0]
    if top == "mujoco" and "DISPLAY" not in os.environ:
        # MuJoCo picks its OpenGL backend when first imported: without a display, headless EGL, or a later
        # renderer finds no context (a user's MUJOCO_GL wins)
        os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name is None or exc.name.split(".")[0] != top:
            raise  # the module is there but something it imports is broken: not a missing extra
        raise MissingExtraError(f"{what} needs {top}, which is not installed: {install_hint(top)}",
                                name=top) from None


def require_all(modules, what: str) -> None:
    """:func:`require` for several modules at once: one line naming every missing one and one command."""
    missing = []
    for module in modules:
        try:
            require(module, what)
        except MissingExtraError:
            missing.append(module.split(".")[0])
    if missing:
        raise MissingExtraError(f"{what} needs {', '.join(missing)}, not installed: {install_hint(*missing)}",
                                name=missing[0])
