"""`trajgen paper`: Table 1 recomputed within 3e-4 of the published values, Example 2, the C² failure."""

from __future__ import annotations

import re

import numpy as np

from trajgen.app.cli import main
from trajgen.app.paper_examples import TABLE1, TABLE1_TAU1, TABLE1_TAU2

VEC = r"\(([-+]\d\.\d{4}), ([-+]\d\.\d{4}), ([-+]\d\.\d{4})\)"


def test_paper_prints_table1_and_c2_failure(capsys, tmp_path):
    rc = main(["paper", "--figures", str(tmp_path / "figs")])
    out = capsys.readouterr().out
    assert rc == 0, out
    ex1, ex2 = out.split("Example 2:", 1)
    ours = {}
    for m in re.finditer(rf"x_(\d)\^(\d)  ours {VEC}   paper {VEC}", ex1):
        k, i = int(m.group(1)), int(m.group(2))
        ours[(i, k)] = np.array([float(m.group(j)) for j in (3, 4, 5)])
        np.testing.assert_allclose([float(m.group(j)) for j in (6, 7, 8)], TABLE1[i - 1, k], atol=1e-12)
    assert len(ours) == 16
    for (i, k), v in ours.items():
        np.testing.assert_allclose(v, TABLE1[i - 1, k], atol=3e-4)
    for name, pub in (("tau_1", TABLE1_TAU1), ("tau_2", TABLE1_TAU2)):
        vals = [float(x) for x in re.findall(rf"{name}\^\d  ours ([-+]\d\.\d{{4}})", ex1)]
        np.testing.assert_allclose(vals, pub, atol=3e-4)
    # Example 2: our table printed, and the C² baseline's failure naming the joint and |σ|
    assert len(re.findall(rf"x_\d\^\d  ours {VEC}", ex2)) == 16
    assert re.search(r"C² baseline on Example 2 fails.*InfeasibleSplineError: c2_spline: joint \d+ .*\|σ\| = [0-9.]+ >", ex2)
    assert out.strip().endswith("paper: PASS")
    for name in ("fig1_example1_g2.png", "fig2_example1_c2.png", "fig4_example2_g2.png"):
        assert (tmp_path / "figs" / name).stat().st_size > 10_000


def test_paper_without_figures_writes_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["paper"]) == 0
    assert "Table 1 reproduced" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []
