"""The shape of the code a newcomer reads: no function is longer than a screen unless it says why.

A function's length is its body without its docstring. The few longer ones are listed here with their
reason, and each must say it in its own docstring too (the reason's key phrase), so the list cannot grow
silently and a function that shrinks below the screen is dropped from it.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: lines of body a function may have (a screen, with its docstring above it)
SCREEN = 60
#: the functions allowed beyond a screen: (file, name) → a phrase their docstring holds
LONGER = {
    ("drivers/streamer.py", "_stream"): "the order is the safety argument",
    ("drivers/follow.py", "_loop"): "the streamer's cycle",
    ("trajgen/curves/casteljau.py", "_weight_pair"): "this is the hot loop",
}


def _lengths():
    for package in ("trajgen", "sim", "drivers"):
        for path in sorted((ROOT / package).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            for node in ast.walk(tree):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    body = node.body
                    docstring = ast.get_docstring(node, clean=False) is not None
                    first = body[1] if docstring and len(body) > 1 else body[0]
                    yield path.relative_to(ROOT).as_posix(), node, node.end_lineno - first.lineno + 1


def test_no_function_is_longer_than_a_screen_without_its_reason():
    found = {}
    for path, node, length in _lengths():
        if length > SCREEN:
            found[(path, node.name)] = (length, ast.get_docstring(node) or "")
    unlisted = sorted(f"{path}:{name} ({length} lines)" for (path, name), (length, _) in found.items()
                      if (path, name) not in LONGER)
    assert not unlisted, f"functions longer than {SCREEN} lines: split them, or list them with a reason: {unlisted}"
    for key, phrase in LONGER.items():
        assert key in found, f"{key} is a screen or less now: drop it from LONGER"
        assert phrase in " ".join(found[key][1].split()).lower(), f"{key}'s docstring does not give its reason"
