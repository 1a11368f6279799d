"""The layers: the library core (``trajgen`` without ``trajgen.app``) loads and plans without the simulator,
the servo drivers, MuJoCo, the Dynamixel SDK or matplotlib; ``sim`` and ``drivers`` never import each other
nor the application; ``sim`` and ``drivers`` import from the core only the names it publishes (see
:func:`published`), so the core's internal layout can change without breaking them.

Two checks: a fresh interpreter that plans and then lists ``sys.modules`` (what really gets loaded), and the
import statements of every source file, parsed with ``ast`` (what could get loaded on another code path).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: what the core must never load
OUTSIDE_CORE = ("sim", "drivers", "mujoco", "dynamixel_sdk", "matplotlib", "trajgen.app")

PLAN = """
import json, sys
import numpy as np
import trajgen

q = np.array([[1, 0, 0, 0], [0.9238795325112867, 0, 0.3826834323650898, 0],
              [0.9238795325112867, 0, 0, 0.3826834323650898]])
wrist = trajgen.load_wrist()
timed = trajgen.plan(q, [0.0, 1.0, 2.0], rate=100, wrist=wrist)
untimed = trajgen.plan(q, rate=100, max_angular_velocity=1.0, max_angular_acceleration=4.0, wrist=wrist)
spline = trajgen.plan_spline(q, [0.0, 1.0, 2.0])
spline(0.5, 2)
paper = trajgen.g2_spline(np.eye(3))
paper(0.5, 2)
loaded = sorted(m for m in sys.modules
                if any(m == p or m.startswith(p + ".") for p in json.loads(sys.argv[1])))
print(json.dumps({"loaded": loaded, "joints": [timed.joints.shape[1], untimed.joints.shape[1]]}))
"""


def test_planning_loads_no_outer_layer():
    out = subprocess.run([sys.executable, "-c", PLAN, json.dumps(OUTSIDE_CORE)], capture_output=True,
                         text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["joints"] == [3, 3]  # the wrist was really used, on both paths
    assert result["loaded"] == []


def imported_modules(path: Path, root: Path = ROOT) -> set[str]:
    """Absolute names of every module ``path`` imports, anywhere in the file (functions included)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = ".".join(path.relative_to(root).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the file's package
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join([*base, node.module] if node.module else base)
            else:
                module = node.module
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", None)) in (
                "import_module", "__import__") and node.args and isinstance(node.args[0], ast.Constant):
            names.add(str(node.args[0].value))
    return names


def offending(folder: str, forbidden: tuple[str, ...], skip: str | None = None) -> dict[str, list[str]]:
    found = {}
    for path in sorted((ROOT / folder).rglob("*.py")):
        if skip and (ROOT / skip) in path.parents:
            continue
        bad = sorted(m for m in imported_modules(path)
                     if any(m == f or m.startswith(f + ".") for f in forbidden))
        if bad:
            found[str(path.relative_to(ROOT))] = bad
    return found


def test_parser_sees_imports_inside_functions(tmp_path):
    """The static check finds the lazy imports the application uses (so an empty result means something)."""
    names = imported_modules(ROOT / "trajgen" / "app" / "demo.py")
    assert {"sim.verify", "drivers.streamer", "trajgen.app.report"} <= names


@pytest.mark.parametrize("folder, forbidden, skip", [
    ("trajgen", OUTSIDE_CORE, "trajgen/app"),
    ("sim", ("drivers", "dynamixel_sdk", "trajgen.app"), None),
    ("drivers", ("sim", "mujoco", "matplotlib", "trajgen.app"), None),
])
def test_no_import_crosses_a_layer(folder, forbidden, skip):
    assert offending(folder, forbidden, skip) == {}


def stage_graph(root: Path) -> dict[str, set[str]]:
    """The core's stages (the subpackages of ``trajgen`` but the application) and, for each, the stages its
    files import anywhere (functions included)."""
    graph: dict[str, set[str]] = {}
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root.parent).with_suffix("").parts
        if len(parts) < 3 or parts[1] == "app":  # trajgen/x.py modules (errors, cores, extras) are not stages
            continue
        stage = parts[1]
        graph.setdefault(stage, set())
        for module in imported_modules(path, root.parent):
            bits = module.split(".")
            if bits[0] == "trajgen" and len(bits) > 1 and (root / bits[1]).is_dir() and bits[1] not in (stage, "app"):
                graph[stage].add(bits[1])
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles among the stages: the strongly connected components with more than one stage."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_stages_import_one_way():
    """No import cycle among the core's stages (geometry, curves, splines, planning, robot, samples, io,
    waypoints): each stage builds on those below it only."""
    graph = stage_graph(ROOT / "trajgen")
    assert {"geometry", "curves", "splines", "planning", "robot", "io"} <= set(graph)
    assert cycles(graph) == []


def test_a_cycle_between_stages_is_found(tmp_path):
    for stage, imports in (("alpha", "from trajgen.beta import x"), ("beta", "import trajgen.gamma.y"),
                           ("gamma", "def f():\n    from trajgen.alpha import z"), ("delta", "import trajgen.alpha")):
        (tmp_path / "trajgen" / stage).mkdir(parents=True)
        (tmp_path / "trajgen" / stage / "m.py").write_text(imports + "\n")
    graph = stage_graph(tmp_path / "trajgen")
    assert graph["delta"] == {"alpha"} and cycles(graph) == [["alpha", "beta", "gamma"]]


def private_uses(path: Path) -> list[str]:
    """``module._name`` and ``from module import _name`` for modules of trajgen, sim or drivers."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    ours = ("trajgen", "sim", "drivers")
    modules, bad = set(), []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            modules.update((a.asname or a.name).split(".")[0] for a in node.names if a.name.startswith(ours))
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith(ours):
            for a in node.names:
                if a.name.startswith("_"):
                    bad.append(f"{node.module}.{a.name}")
                modules.add(a.asname or a.name)
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in modules
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            bad.append(f"{node.value.id}.{node.attr}")
    return sorted(set(bad))


def test_private_use_is_detected(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text("from trajgen.app import paper_examples as pe\nfrom sim.verify import _x\npe._figures()\n")
    assert private_uses(sample) == ["pe._figures", "sim.verify._x"]


@pytest.mark.parametrize("folder", ["sim", "drivers", "trajgen/app"])
def test_outer_layers_use_public_names_only(folder):
    found = {str(p.relative_to(ROOT)): private_uses(p) for p in sorted((ROOT / folder).rglob("*.py"))}
    assert {k: v for k, v in found.items() if v} == {}


def published(module: str) -> set[str] | None:
    """The names trajgen ``module`` publishes to the outer layers, or ``None`` for an internal module.

    The rule: a module with ``__all__`` (``trajgen``, ``trajgen.io``, ``trajgen.robot``) publishes exactly
    ``__all__``; a module that ``trajgen.__all__`` exports whole (``trajgen.quaternion`` is
    ``trajgen.geometry.quaternion``; also ``kinematics``, ``sphere``, ``bezier``) and ``trajgen.errors`` (where
    the README says every error comes from) publish the public names defined in them, not those they import.
    Every other module, e.g. ``trajgen.planning.planner`` or ``trajgen.robot.wrist``, is internal layout.
    """
    import importlib
    import types

    import trajgen

    mod = importlib.import_module(module)
    if hasattr(mod, "__all__"):
        return set(mod.__all__)
    exported = {getattr(trajgen, n) for n in trajgen.__all__ if isinstance(getattr(trajgen, n), types.ModuleType)}
    if mod not in exported and module != "trajgen.errors":
        return None
    return {name for name, obj in vars(mod).items() if not name.startswith("_")
            and not isinstance(obj, types.ModuleType) and getattr(obj, "__module__", module) == module}


def unpublished_uses(path: Path) -> list[str]:
    """Every ``from trajgen… import name`` of a name its module does not publish, and every ``import
    trajgen…`` of an internal module (see :func:`published`)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            bad += [a.name for a in node.names if a.name.split(".")[0] == "trajgen" and published(a.name) is None]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "trajgen":
            names = published(node.module) or set()
            bad += [f"{node.module}.{a.name}" for a in node.names if a.name not in names]
    return sorted(set(bad))


def test_unpublished_use_is_detected(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text("from trajgen.robot.wrist import Wrist\nfrom trajgen.planning.planner import sample_times\n"
                      "from trajgen.geometry.quaternion import multiply, np\nfrom trajgen.io import check_keys\n"
                      "from trajgen.errors import InputError\nfrom trajgen import Trajectory, sample_times\n"
                      "import trajgen.robot.families\nimport trajgen.robot.kinematics\n")
    assert unpublished_uses(sample) == ["trajgen.geometry.quaternion.np", "trajgen.planning.planner.sample_times",
                                        "trajgen.robot.families", "trajgen.robot.wrist.Wrist"]


@pytest.mark.parametrize("folder", ["sim", "drivers"])
def test_sim_and_drivers_use_published_names_only(folder):
    found = {str(p.relative_to(ROOT)): unpublished_uses(p) for p in sorted((ROOT / folder).rglob("*.py"))}
    assert {k: v for k, v in found.items() if v} == {}


def test_public_names():
    """The names users' scripts import, at the top of each package, with the meaning they have always had."""
    import sim
    import trajgen
    from trajgen.errors import TrajgenError

    for name in ("plan", "plan_spline", "spherical_spline", "g2_spline", "g1_spline", "c2_spline", "load_wrist",
                 "load_waypoints", "config_path"):
        assert callable(getattr(trajgen, name)) and name in trajgen.__all__, name
    assert issubclass(trajgen.InfeasibleSplineError, TrajgenError) and issubclass(TrajgenError, ValueError)
    assert trajgen.Trajectory.__module__ == "trajgen.samples.trajectory"
    assert {"verify", "wrist_from_mujoco", "SimParams", "load_sim_params", "sim_params_for"} <= set(sim.__all__)
    assert sim.wrist_from_mujoco.__module__ == "sim.mujoco_wrist" and sim.verify.__module__ == "sim.verify"
