"""Sphinx configuration of the trajgen site (``make docs``: warnings are errors, references checked)."""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MUJOCO_GL", "egl")

project = "trajgen"
copyright = "2026, the trajgen developers"
author = "the trajgen developers"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3

autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc Parameters sections carry the types
autodoc_mock_imports = []
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# References are checked (make docs passes -n): every name of trajgen, sim and drivers must resolve. Names of
# other projects are not linked (no inventories are downloaded), so they are exempt here, by project.
nitpick_ignore_regex = [
    ("py:.*", r"(numpy|np|scipy|mujoco|dynamixel_sdk|yaml|pathlib|os|io|typing|collections|importlib)(\..*)?"),
    ("py:.*", r"(int|float|str|bool|bytes|dict|list|tuple|None|object|callable|ValueError|ImportError)"),
    ("py:.*", r"(ArrayLike|NDArray|Path|Rotation|RotationSpline|Slerp|Callable|Iterator|Iterable|Sequence)"),
]

html_theme = "pydata_sphinx_theme"
html_title = "trajgen"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
html_static_path = []


def escape_bars(app, what, name, obj, options, lines):
    """The docstrings write norms as |v| (plain text first); outside ``literals`` a bar is not RST markup."""
    for i, line in enumerate(lines):
        parts = line.split("``")
        lines[i] = "``".join(p.replace("|", r"\|") if k % 2 == 0 else p for k, p in enumerate(parts))


def make_figures(app):
    """The figures the pages show, drawn by the code (no committed binaries): docs/_static/*.png."""
    from trajgen.app.figures import blended_corner_figure

    target = Path(app.srcdir) / "_static" / "blended_corner.png"
    if not target.is_file():
        target.parent.mkdir(exist_ok=True)
        blended_corner_figure(target)


def setup(app):
    app.connect("builder-inited", make_figures)
    app.connect("autodoc-process-docstring", escape_bars)
