"""Packaging: a light core, extras for the rest, one line when an extra is missing, configs as package data.

``pip install .`` without extras must bring numpy, scipy and pyyaml only, and ``trajgen.plan`` must work in
that environment. Building a fresh venv would take minutes, so the environment without extras is made here
by a meta-path hook that refuses every optional module, in a fresh interpreter.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = {"numpy", "scipy", "pyyaml"}
OPTIONAL = ["mujoco", "dynamixel_sdk", "matplotlib", "imageio", "imageio_ffmpeg", "ray", "toppra", "ruckig"]

#: a fresh interpreter in which the optional modules cannot be imported, as after `pip install .`
WITHOUT_EXTRAS = """
import sys
BLOCKED = {blocked!r}

class NotInstalled:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None

sys.meta_path.insert(0, NotInstalled())
"""


def project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def name_of(requirement: str) -> str:
    return re.match(r"[A-Za-z0-9_.\-]+", requirement).group(0).lower().replace("_", "-")


def test_the_core_requires_numpy_scipy_pyyaml_only():
    assert {name_of(r) for r in project()["dependencies"]} == CORE


def test_the_extras_carry_the_optional_dependencies():
    extras = {k: {name_of(r) for r in v} for k, v in project()["optional-dependencies"].items()}
    assert {"mujoco", "matplotlib", "imageio", "imageio-ffmpeg"} <= extras["sim"]
    assert extras["servo"] == {"dynamixel-sdk"} and extras["cluster"] == {"ray"}
    assert {"toppra", "ruckig"} <= extras["bench"] and {"sphinx", "numpydoc"} <= extras["docs"]
    assert {"pytest", "hypothesis", "ruff"} <= extras["dev"]
    (everything,) = project()["optional-dependencies"]["all"]
    named = set(re.search(r"\[(.*)\]", everything).group(1).split(","))
    assert named == set(extras) - {"all"}


def test_installed_metadata_matches_when_this_checkout_is_installed():
    """Under `make test` the venv holds this checkout (editable): its Requires-Dist is the core three."""
    try:
        dist = metadata.distribution("trajgen")
    except metadata.PackageNotFoundError:
        pytest.skip("trajgen is not installed in this environment (run from the source tree)")
    url = json.loads(dist.read_text("direct_url.json") or "{}").get("url", "")
    if Path(url.removeprefix("file://")).resolve() != ROOT:
        pytest.skip(f"the installed trajgen is another checkout ({url})")
    required = [r for r in dist.requires or [] if "extra ==" not in r]
    assert {name_of(r) for r in required} == CORE


PLAN = """
import numpy as np
import trajgen
from trajgen.io import config_path

q = np.array([[1, 0, 0, 0], [0.9238795325112867, 0, 0.3826834323650898, 0],
              [0.9238795325112867, 0, 0, 0.3826834323650898]])
wrist = trajgen.load_wrist()
timed = trajgen.plan(q, [0.0, 1.0, 2.0], rate=100, wrist=wrist)
untimed = trajgen.plan(q, rate=100, max_angular_velocity=1.0, max_angular_acceleration=4.0, wrist=wrist)
timed.save(sys.argv[1])
back = trajgen.Trajectory.load(sys.argv[1])
demo = trajgen.load_waypoints(config_path("demo.yaml"))
assert back.q.shape == timed.q.shape and untimed.joints.shape[1] == 3 and len(demo.quats) >= 12
loaded = sorted(m for m in sys.modules if m.split(".")[0] in BLOCKED)
print("loaded", loaded)
"""


def run_without_extras(code: str, *args: str) -> subprocess.CompletedProcess:
    script = WITHOUT_EXTRAS.format(blocked=OPTIONAL) + code
    return subprocess.run([sys.executable, "-c", script, *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)


def test_plan_works_without_any_extra(tmp_path):
    out = run_without_extras(PLAN, str(tmp_path / "traj.csv"))
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "loaded []"


def test_the_hook_really_blocks():
    out = run_without_extras("import mujoco\n")
    assert out.returncode == 1 and "ModuleNotFoundError: No module named 'mujoco'" in out.stderr


@pytest.mark.parametrize("package, extra", [("sim", "sim"), ("drivers", "servo")])
def test_importing_a_layer_without_its_extra_names_the_install_command(package, extra):
    out = run_without_extras(f"""
from trajgen.errors import MissingExtraError
try:
    import {package}
except MissingExtraError as exc:
    print(exc)
""")
    assert out.returncode == 0, out.stderr
    (line,) = out.stdout.strip().splitlines()
    assert line.endswith(f"is not installed: pip install 'trajgen[{extra}]'"), line


@pytest.mark.parametrize("argv, extra", [
    (["verify", "{csv}"], "sim"),
    (["verify", "{csv}", "--figure", "{tmp}/p.png"], "sim"),
    (["compare", "{wp}"], "sim"),
    (["stream", "{csv}", "--emulate"], "servo"),
    (["demo", "--out", "{tmp}/demo"], "servo,sim"),
])
def test_a_command_without_its_extra_exits_2_with_one_line(tmp_path, argv, extra):
    from trajgen.io import config_path

    csv = tmp_path / "traj.csv"
    csv.write_text("t,q.w,q.x,q.y,q.z\n0,1,0,0,0\n0.01,1,0,0,0\n")
    argv = [a.format(csv=csv, tmp=tmp_path, wp=config_path("demo.yaml")) for a in argv]
    out = run_without_extras("from trajgen.app.cli import main\nsys.exit(main(sys.argv[1:]))\n", *argv)
    assert out.returncode == 2, out.stderr
    (line,) = out.stderr.strip().splitlines()
    assert line.startswith(f"trajgen {argv[0]}: error: ") and line.endswith(f"pip install 'trajgen[{extra}]'")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["traj.csv"]  # nothing written


def test_shipped_configs_are_package_data():
    """Found through importlib.resources; in the checkout, trajgen/configs is the top-level configs/."""
    from importlib import resources

    import trajgen

    folder = resources.files("trajgen") / "configs"
    for name in ("wrist.yaml", "servos.yaml", "demo.yaml"):
        assert (folder / name).is_file(), name
        assert trajgen.config_path(name).read_bytes() == (ROOT / "configs" / name).read_bytes()
    with pytest.raises(trajgen.InputError, match="no shipped config named 'nope.yaml'.*wrist.yaml"):
        trajgen.config_path("nope.yaml")
    assert "trajgen = [\"configs/*.yaml\"]" in (ROOT / "pyproject.toml").read_text(encoding="utf-8")


def test_license_and_citation():
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("BSD 3-Clause License")
    import yaml

    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["cff-version"].startswith("1.2") and cff["title"] == "trajgen"
    assert cff["license"] == "BSD-3-Clause"
    refs = [r["title"] for r in cff["references"]]
    assert "Geometrically Continuous Interpolation in Spheres" in refs
