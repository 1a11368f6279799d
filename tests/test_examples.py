"""Every example runs, from a fresh folder, as a user would run it; its exit code is 0."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
#: examples that need an extra, by the module they import
NEEDS = {"07_own_mujoco_model.py": "mujoco", "08_wrist_on_an_arm.py": "mujoco",
         "09_stream_to_emulated_servos.py": "dynamixel_sdk", "10_follow_teleop.py": "dynamixel_sdk"}


def test_examples_are_numbered_one_feature_each():
    names = [p.name for p in EXAMPLES]
    assert names[0] == "01_plan.py"
    assert [n[:2] for n in names] == [f"{k:02d}" for k in range(1, len(names) + 1)]
    for path in EXAMPLES:
        text = path.read_text(encoding="utf-8")
        assert text.startswith('"""') and len(text.splitlines()) <= 120, path.name


@pytest.mark.parametrize("path", [pytest.param(p, marks=[pytest.mark.slow] if p.name in NEEDS else [])
                                  for p in EXAMPLES], ids=[p.name for p in EXAMPLES])
def test_example_runs(path, tmp_path):
    needs = NEEDS.get(path.name)
    if needs and importlib.util.find_spec(needs) is None:
        pytest.skip(f"{path.name} needs {needs} (its extra is not installed)")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, cwd=tmp_path, env=env,
                         timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.strip(), "an example says what it did"
