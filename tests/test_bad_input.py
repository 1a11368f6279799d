"""The bad-input catalogue (docs/bad-input.md): every CLI command, every case → exit 2, exactly one line on
stderr (no traceback), nothing written. Plus Hypothesis fuzzing of the waypoint loader and the geometry, and
the Python API's refusals (``BAD_CALLS``: wrongly typed options, numbers float64 cannot carry, coarse clocks).

Each case id below is a row of docs/bad-input.md. Inputs live in ``tmp_path/in``; outputs would go to
``tmp_path/out``; the whole ``tmp_path`` tree is compared before and after the run.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import trajgen
from trajgen.app.cli import main
from trajgen.errors import InputError
from trajgen.io import config_path

GOOD = """\
waypoints:
  - {quat: [1, 0, 0, 0]}
  - {euler: [30, 20, 0], seq: ZYX, degrees: true}
  - {euler: [60, 0, 10], seq: ZYX, degrees: true}
limits: {max_angular_velocity: 2.0, max_angular_acceleration: 8.0}
"""

#: waypoint files that every waypoint-reading command (plan, compare, demo) must reject
BAD_WAYPOINTS = {
    "quat-nan": "waypoints:\n  - {quat: [.nan, 0, 0, 0]}\n  - {quat: [1, 0, 0, 0]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "quat-inf": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [.inf, 0, 0, 0]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "quat-zero": "waypoints:\n  - {quat: [0, 0, 0, 0]}\n  - {quat: [1, 0, 0, 0]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "quat-3-numbers": "waypoints:\n  - {quat: [1, 0, 0]}\n  - {quat: [1, 0, 0, 0]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "quat-5-numbers": "waypoints:\n  - {quat: [1, 0, 0, 0, 0]}\n  - {quat: [1, 0, 0, 0]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "quat-not-unit": "waypoints:\n  - {quat: [2, 0, 0, 0]}\n  - {quat: [1, 0, 0, 0]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "quat-strings": "waypoints:\n  - {quat: [a, b, c, d]}\n  - {quat: [1, 0, 0, 0]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "duplicate-no-dwell": ("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {rotvec: [0, 0, 0.5]}\n  - {rotvec: [0, 0, 0.5]}\n"
                           "limits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n"),
    "times-unsorted": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {rotvec: [0, 0, 0.5], time: 2}\n  - {rotvec: [0, 0, 1], time: 1}\n",
    "times-equal": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {rotvec: [0, 0, 0.5], time: 1}\n  - {rotvec: [0, 0, 1], time: 1}\n",
    "time-nan": "waypoints:\n  - {quat: [1, 0, 0, 0], time: .nan}\n  - {rotvec: [0, 0, 0.5], time: 1}\n",
    "times-partial": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {rotvec: [0, 0, 0.5]}\n",
    "single-waypoint": "waypoints:\n  - {quat: [1, 0, 0, 0]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "no-waypoints": "limits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "empty-file": "",
    "malformed-yaml": "waypoints:\n  - {quat: [1, 0, 0, 0]\n  - {quat: [1, 0, 0, 0]}\n",
    "yaml-tabs": "waypoints:\n\t- {quat: [1, 0, 0, 0]}\n",
    "not-a-mapping": "- 1\n- 2\n",
    "unknown-top-key": GOOD + "speed: 3\n",
    "unknown-waypoint-key": "waypoints:\n  - {quat: [1, 0, 0, 0], tme: 0}\n  - {rotvec: [0, 0, 0.5]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "renamed-limit-key": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {rotvec: [0, 0, 0.5]}\nlimits: {angular_velocity: 1, max_angular_acceleration: 1}\n",
    "unknown-limit-key": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {rotvec: [0, 0, 0.5]}\nlimits: {max_angular_velocity: 1, angular_speed: 1}\n",
    "two-orientations": "waypoints:\n  - {quat: [1, 0, 0, 0], rotvec: [0, 0, 0]}\n  - {rotvec: [0, 0, 0.5]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "euler-no-seq": "waypoints:\n  - {euler: [0, 0, 0]}\n  - {rotvec: [0, 0, 0.5]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "matrix-not-rotation": ("waypoints:\n  - {matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}\n  - {rotvec: [0, 0, 0.5]}\n"
                            "limits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n"),
    "limit-zero": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {rotvec: [0, 0, 0.5]}\nlimits: {max_angular_velocity: 0, max_angular_acceleration: 1}\n",
    "limit-negative": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {rotvec: [0, 0, 0.5]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: -8}\n",
    "limit-string": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {rotvec: [0, 0, 0.5]}\nlimits: {max_angular_velocity: fast, max_angular_acceleration: 1}\n",
    "untimed-no-limits": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {rotvec: [0, 0, 0.5]}\n",
    "dwell-negative": "waypoints:\n  - {quat: [1, 0, 0, 0], dwell: -1}\n  - {rotvec: [0, 0, 0.5]}\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}\n",
    "dwell-with-times": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0, dwell: 1}\n  - {rotvec: [0, 0, 0.5], time: 1}\n",
    "rate-zero-in-file": GOOD + "rate: 0\n",
    "quat-order-bad": GOOD + "quat_order: zyxw\n",
    "max-deviation-negative": GOOD + "max_deviation_deg: -1\n",
    "max-deviation-with-times": ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {rotvec: [0, 0, 0.5], time: 1}\n"
                                 "  - {rotvec: [0, 0.5, 0.5], time: 2}\nmax_deviation_deg: 2\n"),
    "smoothing-untimed": GOOD + "smoothing_deg: 2\n",
    "smoothing-few-waypoints": ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {rotvec: [0, 0, 0.5], time: 1}\n"
                                "  - {rotvec: [0, 0.5, 0.5], time: 2}\nsmoothing_deg: 2\n"),
    # what YAML itself allows but a waypoint file must not hold
    "yaml-alias-bomb": ("description:\n  a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n"
                        + "".join(f"  a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 10)}]\n" for k in range(1, 9))
                        + "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0, label: *a8}\n  - {quat: [0, 0, 1, 0], time: 1}\n"),
    "yaml-alias-loop": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\nrate: &r [*r]\n",
    "yaml-too-deep": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\nname: " + "[" * 150 + "]" * 150 + "\n",
    "duplicate-top-key": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\nrate: 100\nrate: 5\n",
    "duplicate-waypoint-key": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [1, 0, 0, 0], quat: [0, 0, 1, 0], time: 1}\n",
    "nonstring-top-key": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\n1: x\nfoo: 3\n",
    "nonstring-waypoint-key": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0, 1: 2, foo: 3}\n  - {quat: [0, 0, 1, 0], time: 1}\n",
    "quat-booleans": "waypoints:\n  - {quat: [true, false, false, false], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\n",
    "quat-text-numbers": "waypoints:\n  - {quat: ['1', '0', '0', '0'], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\n",
    "euler-text-numbers": "waypoints:\n  - {euler: ['0', 0, 0], seq: ZYX, time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\n",
    "rotvec-boolean": "waypoints:\n  - {rotvec: [0, 0, true], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\n",
    "matrix-booleans": ("waypoints:\n  - {matrix: [[true, false, false], [false, true, false], [false, false, true]], time: 0}\n"
                        "  - {quat: [0, 0, 1, 0], time: 1}\n"),
    "time-text": "waypoints:\n  - {quat: [1, 0, 0, 0], time: '0'}\n  - {quat: [0, 0, 1, 0], time: 1}\n",
    "rate-huge-integer": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\nrate: " + "1" * 400 + "\n",
    "rate-integer-too-long": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\nrate: " + "1" * 5000 + "\n",
    "time-not-a-date": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 2024-13-45}\n  - {quat: [0, 0, 1, 0], time: 1}\n",
    "label-list": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0, label: [a, b]}\n  - {quat: [0, 0, 1, 0], time: 1}\n",
    "limits-zero-scalar": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\nlimits: 0\n",
    "limits-empty-list": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\nlimits: []\n",
    "limits-null": "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\nlimits:\n",
}

#: waypoint files that parse but that the shipped wrist cannot follow (with a wrist: plan --wrist, compare, demo)
UNREACHABLE = {
    # pitch exactly +90°: the wrist's singularity (closer than the 5° margin)
    "wrist-singular": "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {euler: [0, 90, 0], seq: ZYX, degrees: true}\n"
                      "limits: {max_angular_velocity: 1, max_angular_acceleration: 4}\n",
    # yaw keeps turning the same way to 330°: the yaw joint (±270°) must break its range
    "joint-range": ("waypoints:\n" + "".join(f"  - {{euler: [{a}, 0, 0], seq: ZYX, degrees: true}}\n" for a in (0, 110, 220, 330))
                    + "limits: {max_angular_velocity: 2, max_angular_acceleration: 8}\n"),
}


# ------------------------------------------------------------------------------------------------ helpers
def tree(root: Path) -> dict:
    """Every path under ``root`` with, for files, size and modification time. A folder's own time is left
    out: checking that an output can be written creates and removes a probe file in it, which touches it."""
    return {str(p.relative_to(root)): None if p.is_dir() else (p.stat().st_size, p.stat().st_mtime_ns)
            for p in root.rglob("*")}


@pytest.fixture
def env(tmp_path, monkeypatch):
    (tmp_path / "in").mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "in" / "good.yaml").write_text(GOOD)
    (tmp_path / "in" / "a_file").write_text("not a folder\n")
    monkeypatch.chdir(tmp_path)  # a default output (e.g. out/demo) would land inside tmp_path
    return tmp_path


@pytest.fixture(scope="module")
def good_csv(tmp_path_factory):
    """A valid trajectory CSV with joint columns (planned for the shipped wrist)."""
    import trajgen

    path = tmp_path_factory.mktemp("traj") / "good.csv"
    from trajgen.waypoints.waypoint_file import parse_waypoints

    wp = parse_waypoints(__import__("yaml").safe_load(GOOD))
    wp.plan(rate=200, wrist=trajgen.load_wrist()).save(path)
    return path


# ------------------------------------------------------------------------------------------------ the catalogue
DOC = Path(__file__).resolve().parents[1] / "docs" / "bad-input.md"
#: a row of the catalogue: | `command …` | case | message |
ROW = re.compile(r"^\| `(\w+)[^`]*` \| ([a-z0-9-]+) \| (.*) \|$", re.MULTILINE)
#: TRAJGEN_UPDATE_BAD_INPUT=1 rewrites the message of each row the code no longer prints as written
UPDATE = os.environ.get("TRAJGEN_UPDATE_BAD_INPUT") == "1"


def catalogue() -> dict[tuple[str, str], str]:
    return {(cmd, case): msg.replace("\\|", "|") for cmd, case, msg in ROW.findall(DOC.read_text(encoding="utf-8"))}


def as_documented(line: str, root: Path, command: str, case: str) -> str:
    """The message of a stderr line as the catalogue writes it: after ``trajgen COMMAND: error: `` and the
    waypoint file's own path, with the test's temporary folder written TMP."""
    message = line.split(f"trajgen {command}: error: ", 1)[1]
    message = message.removeprefix(f"{root / 'in' / case}.yaml: ")
    return message.replace(str(root), "TMP")


def check_catalogued(command: str, case: str, message: str) -> None:
    """The row (command, case) of docs/bad-input.md says exactly what the command printed. A waypoint-file
    case tested with compare or demo has the plan row's message unless it has its own row."""
    rows = catalogue()
    key = (command, case)
    if key not in rows and command in ("compare", "demo") and case in BAD_WAYPOINTS:
        key = ("plan", case)
    assert key in rows, f"docs/bad-input.md has no row for {command} {case}: add `| `{command}` | {case} | {message} |`"
    if rows[key] != message and UPDATE:
        text = DOC.read_text(encoding="utf-8")
        old = next(m for m in ROW.finditer(text) if (m.group(1), m.group(2)) == key)
        row = old.group(0)[: old.start(3) - old.start(0)] + message.replace("|", "\\|") + " |"
        DOC.write_text(text[: old.start()] + row + text[old.end():], encoding="utf-8")
        return
    assert rows[key] == message, f"docs/bad-input.md, row {key}: the command prints {message!r}"


def test_the_catalogue_check_catches_a_changed_message():
    assert catalogue()[("plan", "single-waypoint")] == "need at least two waypoints, found 1"
    if not UPDATE:
        with pytest.raises(AssertionError, match="the command prints"):
            check_catalogued("plan", "single-waypoint", "need at least two waypoints, found one")
    with pytest.raises(AssertionError, match="no row for plan no-such-case"):
        check_catalogued("plan", "no-such-case", "x")


def test_every_catalogue_row_is_a_case_here():
    source = Path(__file__).read_text(encoding="utf-8")
    rows = catalogue()
    assert len(rows) >= 90
    assert [key for key in rows if f'"{key[1]}"' not in source] == []


def expect_bad(capsys, root: Path, argv: list[str], case: str) -> str:
    """Run the CLI; assert exit 2, one stderr line without a traceback, no file written under root, and the
    message the catalogue documents for ``case``."""
    import warnings

    before = tree(root)
    capsys.readouterr()
    with warnings.catch_warnings(record=True) as caught:  # outside pytest a warning is more lines on stderr
        warnings.simplefilter("always")
        rc = main(argv)
    out, err = capsys.readouterr()
    err += "".join(f"{w.filename}:{w.lineno}: {w.category.__name__}: {w.message}\n" for w in caught)
    lines = err.strip("\n").splitlines()
    assert rc == 2, f"{argv}: exit {rc}, stderr {err!r}"
    assert len(lines) == 1, f"{argv}: expected one stderr line, got {lines!r}"
    assert "Traceback" not in err and lines[0].startswith(f"trajgen {argv[0]}: error: "), lines[0]
    assert len(lines[0]) > len(f"trajgen {argv[0]}: error: ") + 10, lines[0]
    assert tree(root) == before, f"{argv}: files changed: {set(tree(root)) ^ set(before)}"
    check_catalogued(argv[0], case, as_documented(lines[0], root, argv[0], case))
    return lines[0]


def write_in(root: Path, name: str, text: str) -> str:
    path = root / "in" / name
    path.write_text(text)
    return str(path)


# ------------------------------------------------------------------------------------------------ plan
@pytest.mark.parametrize("case", sorted(BAD_WAYPOINTS))
def test_plan_bad_waypoints(env, capsys, case):
    src = write_in(env, f"{case}.yaml", BAD_WAYPOINTS[case])
    expect_bad(capsys, env, ["plan", src, "--rate", "100", "-o", str(env / "out" / "x.csv")], case)


@pytest.mark.parametrize("case", sorted(UNREACHABLE))
def test_plan_unreachable_for_wrist(env, capsys, case):
    src = write_in(env, f"{case}.yaml", UNREACHABLE[case])
    expect_bad(capsys, env, ["plan", src, "--rate", "100", "--wrist", str(config_path("wrist.yaml")),
                             "-o", str(env / "out" / "x.csv")], case)


@pytest.mark.parametrize("argv_tail, case", [
    (["--rate", "0"], "rate-zero"),
    (["--rate", "-100"], "rate-negative"),
    (["--rate", "nan"], "rate-nan"),
    (["--rate", "inf"], "rate-inf"),
    (["--rate", "100", "--method", "cubic"], "unknown-method"),
    (["--rate", "100", "--method", ""], "method-empty"),
    (["--rate", "100", "--max-deviation-deg", "-2"], "max-deviation-option-negative"),
    (["--rate", "100", "--max-deviation-deg", "2", "--method", "paper"], "max-deviation-with-method"),
    (["--rate", "100", "--smoothing-deg", "nan"], "smoothing-option-nan"),
])
def test_plan_bad_options(env, capsys, argv_tail, case):
    expect_bad(capsys, env, ["plan", str(env / "in" / "good.yaml"), *argv_tail, "-o", str(env / "out" / "x.csv")],
               case)


@pytest.mark.parametrize("case", ["missing-input", "output-missing-folder", "output-under-file",
                                  "output-bad-suffix", "input-is-folder", "missing-wrist", "output-is-input",
                                  "input-not-a-regular-file"])
def test_plan_files(env, capsys, case):
    good, out = str(env / "in" / "good.yaml"), str(env / "out" / "x.csv")
    argv = {
        # a waypoint file named .csv, planned onto itself: refused before it is read, so it is not overwritten
        "output-is-input": ["plan", write_in(env, "wp.csv", GOOD), "--rate", "100", "-o", str(env / "in" / "wp.csv")],
        "input-not-a-regular-file": ["plan", os.devnull, "--rate", "100", "-o", out],
        "missing-input": ["plan", str(env / "in" / "nope.yaml"), "--rate", "100", "-o", out],
        "output-missing-folder": ["plan", good, "--rate", "100", "-o", "/nonexistent/dir/x.csv"],
        "output-under-file": ["plan", good, "--rate", "100", "-o", str(env / "in" / "a_file" / "x.csv")],
        "output-bad-suffix": ["plan", good, "--rate", "100", "-o", str(env / "out" / "x.txt")],
        "input-is-folder": ["plan", str(env / "in"), "--rate", "100", "-o", out],
        "missing-wrist": ["plan", good, "--rate", "100", "--wrist", str(env / "in" / "nope.yaml"), "-o", out],
    }[case]
    expect_bad(capsys, env, argv, case)


# ------------------------------------------------------------------------------------------------ verify
BAD_CSV = {
    "garbage": "hello world\n1,2,3\n",
    "header-only": "t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z\n",
    "nan-sample": "t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z\n0,1,0,0,0,0,0,0,0,0,0\n0.01,nan,0,0,0,0,0,0,0,0,0\n",
    "zero-quat": "t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z\n0,1,0,0,0,0,0,0,0,0,0\n0.01,0,0,0,0,0,0,0,0,0,0\n",
    "short-row": "t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z\n0,1,0,0,0,0,0,0,0,0,0\n0.01,1,0,0\n",
    "times-unsorted": "t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z\n0.02,1,0,0,0,0,0,0,0,0,0\n0.01,1,0,0,0,0,0,0,0,0,0\n",
    "single-sample": "t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z\n0,1,0,0,0,0,0,0,0,0,0\n",
}


def singular_csv(root: Path) -> str:
    """A trajectory (no joint columns) that passes through pitch = 90°, the shipped wrist's singularity."""
    from scipy.spatial.transform import Rotation

    t = np.arange(0, 1.001, 0.01)
    q = Rotation.from_euler("y", np.linspace(0, np.pi / 2, len(t))[:, None]).as_quat(scalar_first=True)
    rows = ["t,q.w,q.x,q.y,q.z,omega.x,omega.y,omega.z,alpha.x,alpha.y,alpha.z"]
    rows += [",".join(f"{v:.17g}" for v in (tk, *qk, 0, np.pi / 2, 0, 0, 0, 0)) for tk, qk in zip(t, q, strict=True)]
    return write_in(root, "singular.csv", "\n".join(rows) + "\n")


@pytest.mark.parametrize("case", sorted(BAD_CSV))
def test_verify_bad_trajectory(env, capsys, case):
    src = write_in(env, f"{case}.csv", BAD_CSV[case])
    expect_bad(capsys, env, ["verify", src, "--json", str(env / "out" / "r.json")], case)


def test_verify_unreachable(env, capsys):
    expect_bad(capsys, env, ["verify", singular_csv(env), "--json", str(env / "out" / "r.json")], "singular-trajectory")


@pytest.mark.parametrize("case", ["missing-input", "json-missing-folder", "figure-missing-folder", "video-bad-suffix",
                                  "json-under-file", "bad-extension", "missing-wrist"])
def test_verify_files(env, capsys, good_csv, case):
    g = str(good_csv)
    argv = {
        "missing-input": ["verify", str(env / "in" / "nope.csv")],
        "json-missing-folder": ["verify", g, "--json", "/nonexistent/dir/r.json"],
        "figure-missing-folder": ["verify", g, "--figure", "/nonexistent/dir/p.png"],
        "video-bad-suffix": ["verify", g, "--video", str(env / "out" / "v.avi")],
        "json-under-file": ["verify", g, "--json", str(env / "in" / "a_file" / "r.json")],
        "bad-extension": ["verify", write_in(env, "t.txt", "1,2,3\n")],
        "missing-wrist": ["verify", g, "--wrist", str(env / "in" / "nope.yaml")],
    }[case]
    expect_bad(capsys, env, argv, case)


# ------------------------------------------------------------------------------------------------ stream
@pytest.mark.parametrize("case", sorted(BAD_CSV))
def test_stream_bad_trajectory(env, capsys, case):
    src = write_in(env, f"{case}.csv", BAD_CSV[case])
    expect_bad(capsys, env, ["stream", src, "--emulate", "--log", str(env / "out" / "l.csv"),
                             "--json", str(env / "out" / "s.json")], case)


def test_stream_unreachable(env, capsys):
    expect_bad(capsys, env, ["stream", singular_csv(env), "--emulate", "--json", str(env / "out" / "s.json")],
               "singular-trajectory")


def rest_to_rest_csv(root: Path) -> str:
    """A 1 s trajectory at 100 Hz of the shipped wrist's joints, at rest at both ends and starting where the
    emulated servos start (every joint at 0): the same file whatever the planner does."""
    from trajgen.robot.kinematics import trajectory_from_joints

    t = np.arange(101) / 100.0
    w, amp = 2 * np.pi, np.array([0.3, -0.2, 0.25])
    u = t[:, None]
    q, qd, qdd = amp * (u - np.sin(w * u) / w), amp * (1 - np.cos(w * u)), amp * w * np.sin(w * u)
    path = root / "in" / "r2r.csv"
    trajectory_from_joints(trajgen.load_wrist(), t, q, qd, qdd).save(path)
    return str(path)


def link_in(root: Path, name: str, target: str) -> str:
    """A symbolic link ``root/name`` to ``target``."""
    (root / name).symlink_to(target)
    return str(root / name)


@pytest.mark.parametrize("case", ["missing-input", "log-missing-folder", "json-missing-folder", "speed-scale-zero",
                                  "speed-scale-negative", "speed-scale-above-one", "fault-unknown",
                                  "fault-negative-time", "fault-without-emulate", "missing-servos", "servos-malformed",
                                  "servos-rate-zero", "missing-wrist", "rate-below-the-watchdog", "log-bad-suffix",
                                  "json-bad-suffix", "log-is-the-trajectory", "json-links-to-the-trajectory",
                                  "log-is-the-servo-config", "log-and-json-one-file", "speed-scale-out-of-memory",
                                  "fault-after-the-motion", "fault-infinite", "follow-port-out-of-range",
                                  "follow-host-not-local"])
def test_stream_options(env, capsys, good_csv, case):
    g = str(good_csv)
    servos = Path(__file__).parents[1] / "configs" / "servos.yaml"
    t = write_in(env, "t.csv", good_csv.read_text())
    r2r = rest_to_rest_csv(env)
    (env / "out" / "old.csv").write_text("a log from an earlier run\n")
    argv = {
        "missing-input": ["stream", str(env / "in" / "nope.csv"), "--emulate"],
        "log-missing-folder": ["stream", g, "--emulate", "--log", "/nonexistent/dir/l.csv"],
        "json-missing-folder": ["stream", g, "--emulate", "--json", "/nonexistent/dir/s.json"],
        "speed-scale-zero": ["stream", g, "--emulate", "--speed-scale", "0"],
        "speed-scale-negative": ["stream", g, "--emulate", "--speed-scale", "-1"],
        "speed-scale-above-one": ["stream", g, "--emulate", "--speed-scale", "2"],
        "fault-unknown": ["stream", g, "--emulate", "--fault", "explode@1"],
        "fault-negative-time": ["stream", g, "--emulate", "--fault", "silence@-1"],
        "fault-without-emulate": ["stream", g, "--port", "/dev/null", "--fault", "silence@1"],
        "missing-servos": ["stream", g, "--emulate", "--servos", str(env / "in" / "nope.yaml")],
        "servos-malformed": ["stream", g, "--emulate", "--servos", write_in(env, "servos.yaml", "port: [\n")],
        "servos-rate-zero": ["stream", g, "--emulate", "--servos", write_in(
            env, "servos0.yaml", servos.read_text() + "rate: 0\n")],
        "missing-wrist": ["stream", g, "--emulate", "--wrist", str(env / "in" / "nope.yaml")],
        "rate-below-the-watchdog": ["stream", g, "--emulate", "--rate", "5", "--servos", write_in(
            env, "servos_wd.yaml", servos.read_text())],
        "log-bad-suffix": ["stream", g, "--emulate", "--log", str(env / "out" / "l.txt")],
        "json-bad-suffix": ["stream", g, "--emulate", "--json", str(env / "out" / "s.csv")],
        "log-is-the-trajectory": ["stream", t, "--emulate", "--log", t],
        "json-links-to-the-trajectory": ["stream", t, "--emulate", "--json", link_in(env, "in/t.json", t)],
        "log-is-the-servo-config": ["stream", g, "--emulate", "--servos", write_in(env, "servos.csv",
                                                                                   servos.read_text()),
                                    "--log", str(env / "in" / "servos.csv")],
        "log-and-json-one-file": ["stream", g, "--emulate", "--log", str(env / "out" / "old.csv"), "--json",
                                  link_in(env, "out/old.json", str(env / "out" / "old.csv"))],
        "speed-scale-out-of-memory": ["stream", r2r, "--emulate", "--speed-scale", "1e-9"],
        "fault-after-the-motion": ["stream", r2r, "--emulate", "--fault", "silence@100"],
        "fault-infinite": ["stream", r2r, "--emulate", "--fault", "silence@inf"],
        "follow-port-out-of-range": ["stream", "--emulate", "--follow", "udp://127.0.0.1:99999", "--rate", "200"],
        "follow-host-not-local": ["stream", "--emulate", "--follow", "udp://192.0.2.1:5005", "--rate", "200"],
    }[case]
    expect_bad(capsys, env, argv, case)


# ------------------------------------------------------------------------------------------------ compare
COMPARE_CASES = ["quat-nan", "quat-zero", "quat-3-numbers", "duplicate-no-dwell", "times-unsorted",
                 "single-waypoint", "malformed-yaml", "unknown-top-key", "limit-zero", "limit-negative",
                 "duplicate-top-key", "yaml-alias-bomb"]


@pytest.mark.parametrize("case", COMPARE_CASES)
def test_compare_bad_waypoints(env, capsys, case):
    src = write_in(env, f"{case}.yaml", BAD_WAYPOINTS[case])
    expect_bad(capsys, env, ["compare", src, "--json", str(env / "out" / "c.json")], case)


@pytest.mark.parametrize("case", sorted(UNREACHABLE))
def test_compare_unreachable(env, capsys, case):
    src = write_in(env, f"{case}.yaml", UNREACHABLE[case])
    expect_bad(capsys, env, ["compare", src, "--json", str(env / "out" / "c.json")], case)


@pytest.mark.parametrize("case", ["missing-input", "rate-zero", "rate-negative", "json-missing-folder",
                                  "figure-missing-folder", "figure-bad-suffix", "smoothing-in-file", "json-is-input"])
def test_compare_options(env, capsys, case):
    good = str(env / "in" / "good.yaml")
    argv = {
        "missing-input": ["compare", str(env / "in" / "nope.yaml")],
        "rate-zero": ["compare", good, "--rate", "0"],
        "rate-negative": ["compare", good, "--rate", "-500"],
        "json-missing-folder": ["compare", good, "--json", "/nonexistent/dir/c.json"],
        "figure-missing-folder": ["compare", good, "--figure", "/nonexistent/dir/c.png"],
        "figure-bad-suffix": ["compare", good, "--figure", str(env / "out" / "c.jpg")],
        "smoothing-in-file": ["compare", write_in(env, "s.yaml", BAD_WAYPOINTS["smoothing-untimed"])],
        # a waypoint file named .json (JSON is YAML) compared onto itself: refused, so it is not overwritten
        "json-is-input": ["compare", write_in(env, "wp.json", GOOD), "--json", str(env / "in" / "wp.json")],
    }[case]
    expect_bad(capsys, env, argv, case)


# ------------------------------------------------------------------------------------------------ demo
DEMO_CASES = ["quat-nan", "quat-zero", "quat-5-numbers", "duplicate-no-dwell", "times-unsorted",
              "single-waypoint", "malformed-yaml", "unknown-top-key", "unknown-waypoint-key", "limit-zero",
              "limit-negative", "rate-zero-in-file", "duplicate-top-key", "yaml-alias-bomb"]


@pytest.mark.parametrize("case", DEMO_CASES)
def test_demo_bad_config(env, capsys, case):
    src = write_in(env, f"{case}.yaml", BAD_WAYPOINTS[case])
    expect_bad(capsys, env, ["demo", "--config", src, "--out", str(env / "out" / "demo"), "--no-video"], case)


@pytest.mark.parametrize("case", sorted(UNREACHABLE))
def test_demo_unreachable(env, capsys, case):
    src = write_in(env, f"{case}.yaml", UNREACHABLE[case])
    expect_bad(capsys, env, ["demo", "--config", src, "--out", str(env / "out" / "demo"), "--no-video"], case)


@pytest.mark.parametrize("case", ["missing-config", "out-under-file", "out-is-file"])
def test_demo_files(env, capsys, case):
    good = str(env / "in" / "good.yaml")
    argv = {
        "missing-config": ["demo", "--config", str(env / "in" / "nope.yaml"), "--out", str(env / "out" / "d")],
        "out-under-file": ["demo", "--config", good, "--out", str(env / "in" / "a_file" / "demo")],
        "out-is-file": ["demo", "--config", good, "--out", str(env / "in" / "a_file")],
    }[case]
    expect_bad(capsys, env, [*argv, "--no-video"], case)


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc")
def test_demo_out_not_writable(env, capsys):
    """/proc refuses a new folder even to root (a chmod-ed folder would not stop root)."""
    expect_bad(capsys, env, ["demo", "--config", str(env / "in" / "good.yaml"), "--out", "/proc/trajgen-demo",
                             "--no-video"], "out-not-writable")


# ------------------------------------------------------------------------------------------------ paper
@pytest.mark.parametrize("case", ["figures-under-file", "figures-is-file", "figures-empty"])
def test_paper_figures_folder(env, capsys, case):
    target = {"figures-under-file": str(env / "in" / "a_file" / "figs"), "figures-is-file": str(env / "in" / "a_file"),
              "figures-empty": ""}[case]  # '' must not mean the current folder (env, whose tree is compared)
    expect_bad(capsys, env, ["paper", "--figures", target], case)


# ------------------------------------------------------------------------------------------------ fuzzing
scalars = st.one_of(st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True, allow_infinity=True),
                    st.text(max_size=4))
vectors = st.lists(st.one_of(st.floats(-2, 2), st.floats(allow_nan=True, allow_infinity=True), st.integers(-2, 2),
                             st.text(max_size=2)), min_size=0, max_size=5)
values = st.one_of(scalars, vectors, st.lists(vectors, max_size=4), st.dictionaries(st.text(max_size=5), scalars, max_size=3))
waypoint_keys = st.sampled_from(["quat", "euler", "matrix", "rotvec", "time", "dwell", "seq", "degrees", "label", "bogus"])
waypoint = st.one_of(
    st.dictionaries(waypoint_keys, values, max_size=4),
    st.builds(lambda q, t: {"quat": q, "time": t}, st.lists(st.floats(-1, 1), min_size=4, max_size=4), st.floats(0, 10)),
    st.builds(lambda r: {"rotvec": r}, st.lists(st.floats(-4, 4), min_size=3, max_size=3)),
    st.builds(lambda e, s: {"euler": e, "seq": s, "degrees": True}, st.lists(st.floats(-200, 200), min_size=3, max_size=3),
              st.sampled_from(["ZYX", "xyz", "XX", "abc", "zyx"])),
    scalars,
)
documents = st.one_of(
    values,
    st.fixed_dictionaries(
        {"waypoints": st.one_of(st.lists(waypoint, max_size=5), values)},
        optional={"limits": st.one_of(values, st.fixed_dictionaries({"max_angular_velocity": scalars, "max_angular_acceleration": scalars})),
                  "quat_order": st.one_of(st.sampled_from(["wxyz", "xyzw"]), scalars),
                  "normalize": st.one_of(st.booleans(), scalars), "rate": scalars, "name": scalars, "extra": scalars}),
)


def unit(v):
    """A random 4-vector of norm ≥ 0.1 (so its direction is well defined) as a unit quaternion, rounded as a
    file would hold it (12 digits: its norm stays within NORM_TOL of 1)."""
    v = np.asarray(v, float)
    return [round(float(x), 12) for x in v / np.linalg.norm(v)]


vector4 = st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) >= 0.1)
valid_orientation = st.one_of(
    vector4.map(lambda v: {"quat": unit(v)}),
    st.lists(st.floats(-3, 3), min_size=3, max_size=3).map(lambda r: {"rotvec": r}),
    st.builds(lambda e, s: {"euler": e, "seq": s, "degrees": True},
              st.lists(st.floats(-180, 180), min_size=3, max_size=3), st.sampled_from(["ZYX", "xyz", "ZYZ", "xzx"])),
)


def rotation_of(entry):
    from scipy.spatial.transform import Rotation

    if "quat" in entry:
        return Rotation.from_quat(entry["quat"], scalar_first=True)
    if "rotvec" in entry:
        return Rotation.from_rotvec(entry["rotvec"])
    return Rotation.from_euler(entry["seq"], entry["euler"], degrees=True)


def distinct_neighbours(entries) -> bool:
    """No waypoint repeats the one before it (a repeat without times is refused: it would be a dwell)."""
    return all((rotation_of(a).inv() * rotation_of(b)).magnitude() > 1e-6 for a, b in zip(entries[:-1], entries[1:], strict=True))


@st.composite
def valid_documents(draw):
    """Waypoint files the loader must accept: 2–6 orientations, each unlike the one before, times for all or
    none (then limits), sometimes a dwell, a rate, the other quaternion order."""
    entries = draw(st.lists(valid_orientation, min_size=2, max_size=6).filter(distinct_neighbours))
    doc = {"waypoints": entries}
    if draw(st.booleans()):
        steps = draw(st.lists(st.floats(0.05, 3.0), min_size=len(entries), max_size=len(entries)))
        for entry, t in zip(entries, np.cumsum(steps) - steps[0], strict=True):
            entry["time"] = round(float(t), 9)
    else:
        doc["limits"] = {"max_angular_velocity": draw(st.floats(0.1, 10)), "max_angular_acceleration": draw(st.floats(0.1, 50))}
        if draw(st.booleans()):
            entries[draw(st.integers(0, len(entries) - 1))]["dwell"] = draw(st.floats(0, 2))
    if draw(st.booleans()):
        doc["rate"] = draw(st.floats(1, 2000))
    if draw(st.booleans()):
        doc["quat_order"] = "xyzw"
        for entry in entries:
            if "quat" in entry:
                entry["quat"] = entry["quat"][1:] + entry["quat"][:1]
    return doc


def parse_outcome(doc) -> str:
    """"accepted" (with the properties checked), or "refused" with a one-line InputError; anything else fails."""
    from trajgen.waypoints.waypoint_file import Waypoints, parse_waypoints

    try:
        wp = parse_waypoints(doc)
    except InputError as exc:
        assert str(exc) and "\n" not in str(exc)
        return "refused"
    assert isinstance(wp, Waypoints)
    assert wp.quats.ndim == 2 and wp.quats.shape[1] == 4 and len(wp.quats) >= 2
    assert np.all(np.isfinite(wp.quats))
    np.testing.assert_allclose(np.linalg.norm(wp.quats, axis=1), 1.0, atol=1e-9)
    if wp.times is not None:
        assert np.all(np.diff(wp.times) > 0) and wp.times[0] >= 0
    return "accepted"


def test_fuzz_parse_waypoints_only_input_errors():
    """Arbitrary documents, valid ones, and valid ones with one entry corrupted: each is accepted with finite
    unit quaternions and increasing times, or refused with one line. Both outcomes must occur often."""
    outcomes = []

    @settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None,
              derandomize=True)
    @given(st.one_of(valid_documents(), valid_documents(), st.builds(lambda d, w, k: {**d, "waypoints": [
        *d["waypoints"][:k], w, *d["waypoints"][k + 1:]]}, valid_documents(), waypoint, st.integers(0, 1)),
        documents))
    def check(doc):
        outcomes.append(parse_outcome(doc))

    check()
    accepted = outcomes.count("accepted")
    # a guard that the generator makes both outcomes, not a measure of their mix: hypothesis's draws (and so
    # the mix) move with the tests run before this one in the same process, 16-25 % accepted measured
    assert accepted >= 0.1 * len(outcomes) and len(outcomes) - accepted >= 0.1 * len(outcomes), (
        f"{accepted} of {len(outcomes)} accepted")


def test_the_valid_documents_are_valid():
    """The generator of valid files, checked on its own: every document it makes is accepted."""
    outcomes = []

    @settings(max_examples=100, deadline=None, database=None, derandomize=True)
    @given(valid_documents())
    def check(doc):
        outcomes.append(parse_outcome(doc))

    check()
    assert set(outcomes) == {"accepted"}


def test_fuzz_plan_geometry():
    """Random (possibly degenerate) quaternions through the planner: a unit-quaternion trajectory within the
    limits, or an InputError — never another exception, never NaN. Most random inputs are plannable."""
    from trajgen.planning.planner import plan

    outcomes = []

    @settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None,
              derandomize=True)
    @given(st.lists(st.lists(st.floats(-1, 1), min_size=4, max_size=4), min_size=2, max_size=5),
           st.floats(0.5, 5), st.floats(1, 30))
    def check(quats, vmax, amax):
        try:
            traj = plan(np.asarray(quats), rate=50, max_angular_velocity=vmax, max_angular_acceleration=amax,
                        normalize=True)
        except InputError as exc:
            assert str(exc) and "\n" not in str(exc)
            outcomes.append("refused")
            return
        arr = traj.as_array()
        assert np.all(np.isfinite(arr))
        np.testing.assert_allclose(np.linalg.norm(traj.q, axis=1), 1.0, atol=1e-9)
        assert np.linalg.norm(traj.omega, axis=1).max() <= vmax * (1 + 1e-6)
        assert np.linalg.norm(traj.alpha, axis=1).max() <= amax * (1 + 1e-6)
        outcomes.append("planned")

    check()
    assert outcomes.count("planned") >= 0.5 * len(outcomes), f"{outcomes.count('planned')} of {len(outcomes)}"


@st.composite
def point_arrays(draw):
    """(r+1, m+1) arrays: unit rows (valid), arbitrary numbers (NaN, inf, any norm), unit rows with one value
    replaced, or too few points or coordinates."""
    kind = draw(st.sampled_from(["unit", "unit", "unit", "arbitrary", "one-bad", "too-small"]))
    if kind == "too-small":
        rows, dim = draw(st.sampled_from([(0, 3), (1, 4), (3, 1), (2, 1)]))
    else:
        rows, dim = draw(st.integers(2, 6)), draw(st.integers(2, 5))
    if kind == "arbitrary":
        flat = draw(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), min_size=rows * dim,
                             max_size=rows * dim))
        return np.asarray(flat, float).reshape(rows, dim)
    vecs = [draw(st.lists(st.floats(-1, 1), min_size=dim, max_size=dim).filter(lambda v: np.linalg.norm(v) >= 0.1))
            for _ in range(rows)]
    arr = np.asarray(vecs, float).reshape(rows, dim)
    arr = arr / np.linalg.norm(arr, axis=1, keepdims=True) if rows else arr
    if kind == "one-bad" and arr.size:
        arr.flat[draw(st.integers(0, arr.size - 1))] = draw(st.sampled_from([np.nan, np.inf, 0.0, 3.0]))
    return arr


def test_fuzz_geometry_points():
    """trajgen.geometry.points.as_points on arbitrary arrays: validated unit points or an InputError; both
    outcomes must occur often."""
    from trajgen.geometry.points import as_points

    outcomes = []

    @settings(max_examples=300, deadline=None, database=None, derandomize=True)
    @given(point_arrays())
    def check(arr):
        try:
            z = as_points(arr)
        except InputError as exc:  # refused: with a one-line message, not a numpy error or a NaN result
            assert str(exc) and "\n" not in str(exc)
            outcomes.append("refused")
        else:
            assert np.all(np.isfinite(z)) and z.shape == arr.shape
            assert math.isclose(float(np.max(np.abs(np.linalg.norm(z, axis=-1) - 1))), 0.0, abs_tol=1e-6)
            outcomes.append("accepted")

    check()
    accepted = outcomes.count("accepted")
    assert 0.2 * len(outcomes) <= accepted <= 0.8 * len(outcomes), f"{accepted} of {len(outcomes)} accepted"


# ------------------------------------------------------------------------------------------------ the Python API
def _waypoints():
    return Rotation.from_euler("ZYX", [[0, 0, 0], [60, 20, 0], [120, -10, 30], [170, 0, 0]],
                               degrees=True).as_quat(scalar_first=True)


def _plan(times=None, **options):
    limits = {} if times is not None else {"max_angular_velocity": 2.0, "max_angular_acceleration": 8.0}
    return trajgen.plan(_waypoints(), times, **{"rate": 100, **limits, **options})


def _online(rate=100, **limits):
    return trajgen.OnlineGenerator(rate, **{"max_angular_velocity": 2.0, "max_angular_acceleration": 8.0,
                                            "max_angular_jerk": 50.0, **limits})


TIMES = [0.0, 1.0, 2.2, 3.5]
#: API calls with wrongly typed or out-of-range values: each is one InputError line matching the pattern
BAD_CALLS = {
    "api-dwell-list": (lambda: _plan(dwell=[1.0, 0, 0, 0]), r"^dwell must be a mapping \{waypoint index: seconds\}"),
    "api-dwell-string": (lambda: _plan(dwell="1"), r"^dwell must be a mapping .* got str$"),
    "api-dwell-seconds-string": (lambda: _plan(dwell={1: "1"}), r"^waypoint 1: dwell must be a finite number"),
    "api-start-velocity-string": (lambda: _plan(TIMES, start_velocity="abc"),
                                  r"^start_velocity \(the boundary angular velocity, .* got text$"),
    "api-wrist-path": (lambda: _plan(TIMES, wrist="wrist.yaml"), r"^wrist must be a trajgen\.Wrist .* got str$"),
    "api-scalar-first-string": (lambda: _plan(TIMES, scalar_first="no"), r"^scalar_first must be true or false"),
    "api-normalize-string": (lambda: _plan(TIMES, normalize="yes"), r"^normalize must be true or false"),
    "api-method-empty": (lambda: _plan(TIMES, method=""), r"^unknown method '': use one of hermite5, paper$"),
    "api-sample-rate-bool": (lambda: trajgen.plan_spline(_waypoints(), TIMES).sample(True),
                             r"^rate must be a positive number of Hz, got True$"),
    "api-spline-times-1e-300-apart": (lambda: trajgen.spherical_spline(np.eye(4)[:3], [0.0, 1e-300, 2e-300]),
                                      r"^waypoint 1 is 1e-300 s after waypoint 0: steps between waypoint times"),
    "api-paper-end-rates": (lambda: _plan(TIMES, method="paper", start_velocity=[0.1, 0, 0]),
                            r"^the paper's recursion starts and ends at rest: end velocities"),
    "api-limits-string": (lambda: trajgen.Limits("1", 2), r"^max_angular_velocity must be a positive"),
    "api-limits-array": (lambda: trajgen.Limits(np.array([1.0, 2.0]), 2), r"^max_angular_velocity"),
    "api-limits-bool": (lambda: trajgen.Limits(True, 2), r"^max_angular_velocity must be .* got True$"),
    "api-spline-string": (lambda: trajgen.spherical_spline("abc"), r"^points must be a numeric"),
    "api-spline-velocity-shape": (lambda: trajgen.spherical_spline(np.eye(3), [0, 1, 2], velocity=([1, 2], None)),
                                  r"^velocity\[0\] \(at the start\) must be 3 finite numbers, got shape \(2,\)$"),
    "api-wrist-not-a-path": (lambda: trajgen.load_wrist(5), r"^wrist config must be the path of a YAML"),
    # numbers whose arithmetic float64 cannot carry out
    "api-huge-velocity": (lambda: _plan(max_angular_velocity=1e300), r"^max_angular_velocity = 1e\+300 .* from "),
    "api-tiny-velocity": (lambda: _plan(max_angular_velocity=1e-300), r"^max_angular_velocity = 1e-300 "),
    "api-huge-acceleration": (lambda: _plan(max_angular_acceleration=1e300), r"^max_angular_acceleration = "),
    "api-tiny-acceleration": (lambda: _plan(max_angular_acceleration=1e-300), r"^max_angular_acceleration = "),
    "api-huge-jerk": (lambda: _plan(max_angular_jerk=1e300), r"^max_angular_jerk = 1e\+300 "),
    "api-tiny-jerk": (lambda: _plan(max_angular_jerk=1e-300), r"^max_angular_jerk = 1e-300 "),
    "api-huge-rate": (lambda: _plan(TIMES, rate=1e300), r"^rate = 1e\+300 Hz cannot be sampled in float64"),
    "api-times-1e-300-apart": (lambda: _plan(np.arange(4) * 1e-300), r"^waypoint 1 is 1e-300 s after waypoint 0"),
    "api-times-near-1e308": (lambda: _plan([1e308, 1.1e308, 1.2e308, 1.3e308]), r"^waypoint 1 is 1e\+307 s after"),
    "api-tiny-velocity-limit-memory": (lambda: _plan(max_angular_velocity=2e-12), r" samples \(.* at once, more than"),
    # clocks coarser than the sample period
    "api-start-time-1e17": (lambda: _plan(start_time=1e17), r"^samples at 100 Hz cannot be told apart at t = 1e\+17 s"),
    "api-times-at-1e17": (lambda: _plan(1e17 + np.array([0.0, 16.0, 32.0, 48.0])), r"cannot be told apart"),
    # the online generator
    "api-online-rate-string": (lambda: _online("100"), r"^rate must be a positive finite number, got '100'$"),
    "api-online-tiny-rate": (lambda: _online(1e-300), r"^rate = 1e-300 is beyond what a cycle can compute"),
    "api-online-huge-jerk": (lambda: _online(max_angular_jerk=1e300), r"^max_angular_jerk = 1e\+300 is beyond"),
    "api-online-stacked-rotation": (lambda: _online().set_target(Rotation.random(3, random_state=1)),
                                    r"^target must be one rotation, got a stack of 3 scipy Rotations"),
    "api-online-array-target": (lambda: _online().set_target(np.eye(4)), r"got a value of type ndarray$"),
}


@pytest.mark.parametrize("case", sorted(BAD_CALLS))
def test_api_bad_values_are_one_input_error_line(case):
    call, pattern = BAD_CALLS[case]
    with pytest.raises(InputError, match=pattern) as err:
        call()
    assert "\n" not in str(err.value)


def test_api_scipy_rotations_are_online_targets():
    gen = _online()
    gen.reset(Rotation.identity())
    gen.set_target(Rotation.from_rotvec([0, 0, 1]))
    assert gen.target == pytest.approx(tuple(Rotation.from_rotvec([0, 0, 1]).as_quat(scalar_first=True)), abs=1e-15)


def test_api_a_tiny_motion_is_sampled_through_its_last_waypoint():
    """A motion shorter than a period still ends on a sample at or after its last waypoint time."""
    from trajgen.geometry import quaternion as quat

    times = np.arange(4) * 1e-12
    traj = _plan(times)
    assert len(traj) == 2 and traj.t[-1] >= times[-1]
    assert quat.rotation_angle(traj.q[-1], _waypoints()[-1]) <= 1e-12


@pytest.mark.parametrize("wrist", [False, True])
def test_api_samples_that_will_not_fit_are_refused_before_the_limits_are_enforced(monkeypatch, wrist):
    """A plan of ~200 samples on a machine too small for them: their times alone (8 bytes each) fit, the
    samples that plan returns (SAMPLE_BYTES, 112 bytes each, and with a wrist 96 more for the joint columns)
    do not: refused before any sample is evaluated. The machine with a wrist holds the samples without
    their joints, so the joint columns must be counted."""
    from trajgen.planning import planner
    from trajgen.splines import orientation_spline

    options = {"wrist": trajgen.load_wrist()} if wrist else {}
    count = orientation_spline.sample_count(_plan(**options).duration, 100.0)
    memory = count * (orientation_spline.SAMPLE_BYTES + 48) if wrist else 8_000
    monkeypatch.setattr(orientation_spline, "_physical_memory", lambda: memory)

    def evaluated(*args, **kwargs):
        raise AssertionError("the samples were evaluated before the memory check")

    monkeypatch.setattr(planner, "peak_rates", evaluated)
    with pytest.raises(InputError, match=r"samples \(.* need .* GB at once, more than this machine's"):
        _plan(**options)
