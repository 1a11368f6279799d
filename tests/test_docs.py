"""The documentation: a short README whose code runs, a Sphinx site that builds with warnings as errors and
holds the API reference, guides that match the command line, and no text about how the product was made."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def code_blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", text, re.MULTILINE | re.DOTALL)


# ------------------------------------------------------------------------------------------------ README
def test_readme_is_short_with_the_sections_in_order():
    lines = README.splitlines()
    assert len(lines) <= 200
    assert lines[2] == "```sh" and lines[3].startswith("make demo") and lines[4].startswith("make test")
    headings = [line for line in lines if line.startswith("## ")]
    assert headings == ["## Install", "## Quickstart", "## The pipeline", "## Conventions", "## Documentation",
                        "## Links"]
    first_python = next(i for i, line in enumerate(lines) if line == "```python")
    assert first_python < 60


def test_readme_python_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (block,) = code_blocks(README, "python")
    exec(compile(block, "README.md", "exec"), {})
    assert (tmp_path / "traj.csv").is_file()


def test_readme_waypoint_file_plans(tmp_path):
    import trajgen

    (block,) = code_blocks(README, "yaml")
    path = tmp_path / "wp.yaml"
    path.write_text(block, encoding="utf-8")
    wp = trajgen.load_waypoints(path)
    traj = wp.plan(wrist=None)
    assert wp.rate == 500 and list(wp.times) == [0.0, 1.0, 1.5, 2.5]
    assert traj.t[1] == pytest.approx(1 / 500) and traj.t[-1] == pytest.approx(2.5)
    held = (traj.t >= 1.0) & (traj.t <= 1.5)
    assert np.abs(traj.omega[held]).max() < 1e-9  # the repeat is a hold


def test_readme_commands_parse():
    from trajgen.app.cli import build_parser

    commands = [line.split("#")[0].split() for block in code_blocks(README, "sh") for line in block.splitlines()
                if line.startswith("trajgen ")]
    assert {c[1] for c in commands} == {"plan", "verify", "stream", "compare", "paper"}
    parser = build_parser()
    for command in commands:
        parser.parse_args(command[1:])


def test_command_line_guide_table_matches_the_parser(capsys):
    from trajgen.app.cli import main

    guide = (ROOT / "docs" / "guides" / "command-line.md").read_text(encoding="utf-8")
    section = guide.split("| command | does | options |", 1)[1].split("**The wrist.**", 1)[0]
    rows = re.findall(r"^\| `(\w+)` \| [^|]*(?:\\\|[^|]*)* \| (.*) \|$", section, re.MULTILINE)
    assert {cmd for cmd, _ in rows} == {"plan", "verify", "stream", "compare", "paper", "demo"}
    for cmd, options in rows:
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
        help_text = capsys.readouterr().out
        for option in re.findall(r"(?<![\w-])(--?[a-z][a-z-]*)", options):
            assert re.search(rf"(?<![\w-]){re.escape(option)}\b", help_text), f"{cmd} {option}"


def test_readme_links_exist():
    for target in re.findall(r"\]\(((?:docs|examples)/[^)#]+)\)", README):
        assert (ROOT / target).is_file(), target


def test_every_file_the_docs_name_exists():
    """A repository path in backticks in the README or a docs page (`examples/07_own_mujoco_model.py`,
    `tests/walks.py`, `configs/wrist.yaml` …) names a file or folder that is there, so a renamed file cannot
    leave a page pointing at nothing. Build outputs (docs/_build) are made, not shipped."""
    named = re.compile(r"`((?:examples|tests|bench|configs|sim|drivers|trajgen|docs)/[A-Za-z0-9_./-]+)")
    pages = [ROOT / "README.md", *(p for p in (ROOT / "docs").rglob("*.md") if "_build" not in p.parts)]
    missing = [(page.name, path) for page in pages for path in named.findall(page.read_text(encoding="utf-8"))
               if not path.startswith("docs/_build") and not (ROOT / path.rstrip("./")).exists()]
    assert len(pages) > 10 and missing == []


# ------------------------------------------------------------------------------------------------ the site
@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """`make docs`: the site built with warnings as errors and every reference checked (-W -n)."""
    pytest.importorskip("sphinx", reason="the docs extra is not installed: pip install 'trajgen[docs]'")
    out = tmp_path_factory.mktemp("html")
    build = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-n", "-q", "-b", "html",
                            str(ROOT / "docs"), str(out)], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert build.returncode == 0, build.stderr
    return out


@pytest.mark.slow
def test_the_api_reference_holds_plan_with_its_parameters(site):
    html = (site / "reference" / "api.html").read_text(encoding="utf-8")
    assert 'id="trajgen.plan"' in html and 'id="trajgen.Trajectory"' in html
    entry = html.split('id="trajgen.plan"', 1)[1].split('<dl class="py', 1)[0]
    for name in ("quats", "times", "rate", "max_angular_velocity", "max_angular_acceleration", "wrist", "dwell"):
        assert f"<strong>{name}</strong>" in entry or f">{name}<" in entry, name


@pytest.mark.slow
def test_the_site_has_the_guides_and_the_bench_tables(site):
    for page in ("guides/method", "guides/timing", "guides/wrists", "guides/streaming", "guides/command-line",
                 "bad-input", "reference/guarantees", "reference/bench"):
        assert (site / f"{page}.html").is_file(), page
    bench = (site / "reference" / "bench.html").read_text(encoding="utf-8")
    tables = (ROOT / "docs" / "bench" / "tables.md").read_text(encoding="utf-8")
    first_heading = re.search(r"^## (.+)$", tables, re.MULTILINE).group(1).split(" (")[0]
    assert first_heading in bench


def test_the_bench_writes_the_tables_the_site_includes():
    source = (ROOT / "bench" / "run.py").read_text(encoding="utf-8")
    assert '"docs" / "bench" / "tables.md"' in source
    page = (ROOT / "docs" / "reference" / "bench.md").read_text(encoding="utf-8")
    assert "```{include} ../bench/tables.md" in page


def test_every_page_is_in_a_toctree():
    """Pages added under docs/ and docs/guides/ are found by the glob toctrees of the index."""
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    assert ":glob:\n\nguides/*\n" in index and ":glob:\n\n*\n" in index


# ------------------------------------------------------------------------------------------------ doctests
DOCTESTED = ["trajgen.planning.planner", "trajgen.splines.hermite_spline", "trajgen.splines.orientation_spline",
             "trajgen.splines.paper_spline", "trajgen.io.configs", "trajgen.geometry.sphere"]


@pytest.mark.parametrize("module", DOCTESTED)
def test_docstring_examples_run(module):
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


# ------------------------------------------------------------------------------------------------ product text
HOW_IT_WAS_MADE = re.compile(r"\b(unedited|old remedy|sessions?|helpers? engineer|issue \d+|LLM|the lead)\b",
                             re.IGNORECASE)


def test_no_text_about_how_the_product_was_made():
    files = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")), *sorted((ROOT / "docs").rglob("*.rst"))]
    for folder in ("trajgen", "sim", "drivers", "bench", "examples", "tests"):
        files += sorted(p for p in (ROOT / folder).rglob("*.py"))
    found = {}
    for path in files:
        if "_build" in path.parts or path.name == "test_docs.py":
            continue
        hits = HOW_IT_WAS_MADE.findall(path.read_text(encoding="utf-8"))
        if hits:
            found[str(path.relative_to(ROOT))] = hits
    assert found == {}
