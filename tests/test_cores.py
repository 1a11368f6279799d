"""Thread counts follow the cores this process may use (its affinity), not a fixed number."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_usable_cores_is_the_affinity_mask():
    from trajgen.cores import usable_cores

    expected = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert usable_cores() == expected >= 1


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="needs a CPU affinity mask (Linux)")
def test_a_process_pinned_to_one_core_uses_one_thread(tmp_path):
    """Pinned to one core, the evaluator and the CSV writer use one thread, and their output is the same."""
    code = """
import os, sys
os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
import numpy as np
import trajgen
from trajgen.curves import casteljau
from trajgen.io import csv_text
q = np.array([[1, 0, 0, 0], [0.9238795325112867, 0, 0.3826834323650898, 0]])
traj = trajgen.plan(q, [0.0, 30.0], rate=1000)
traj.save(sys.argv[1])
print(casteljau._WORKERS, csv_text._WORKERS, len(traj))
"""
    one = subprocess.run([sys.executable, "-c", code, str(tmp_path / "one.csv")], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    assert one.returncode == 0, one.stderr
    assert one.stdout.split()[:2] == ["1", "1"] and int(one.stdout.split()[2]) == 30_001
    import trajgen

    q = [[1, 0, 0, 0], [0.9238795325112867, 0, 0.3826834323650898, 0]]
    trajgen.plan(q, [0.0, 30.0], rate=1000).save(tmp_path / "all.csv")
    assert (tmp_path / "one.csv").read_bytes() == (tmp_path / "all.csv").read_bytes()
