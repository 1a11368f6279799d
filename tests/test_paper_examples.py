"""`trajgen paper`: Table 1 recomputed within 3e-4 of the published values, Example 2, the C² failure."""

from __future__ import annotations

import re

import numpy as np

from trajgen.app.cli import main

VEC = r"\(([-+]\d\.\d{4}), ([-+]\d\.\d{4}), ([-+]\d\.\d{4})\)"

#: Luo & Wang, Table 1, row by row as printed (columns: segments i = 1 … 4), transcribed independently of
#: trajgen.app.paper_examples so that a typo there cannot agree with itself.
PAPER_TABLE1 = """
x_0^i (1,0,0) (-0.9952, 0.0498, 0.0837) (0.9910, 0.0991, 0.0901) (-0.9888, 0.1483, 0.0140)
x_1^i (0.4769, 0.0686, 0.8763) (-0.4538, -0.0491, -0.8898) (0.3816, 0.1845, 0.9057) (-0.6115, -0.0695, -0.7882)
x_2^i (-0.1823, 0.0837, 0.9797) (0.6559, -0.0707, -0.7515) (-0.6407, 0.2417, 0.7287) (0.2873, -0.1564, -0.9450)
x_3^i (-0.9952, 0.0498, 0.0837) (0.9910, 0.0991, 0.0901) (-0.9888, 0.1483, 0.0140) (0.9779, 0.1956, -0.0740)
tau_1^i 1.1867 1.0723 0.9480
tau_2^i -1.0000 -1.0000 -1.0000
"""


def published_table1():
    """({(i, k): control point x_k^i}, τ₁ list, τ₂ list) parsed from :data:`PAPER_TABLE1`."""
    points, taus = {}, {}
    for line in PAPER_TABLE1.strip().splitlines():
        name, rest = line.split(" ", 1)
        if name.startswith("x_"):
            k = int(name[2])
            for i, triple in enumerate(re.findall(r"\(([^)]*)\)", rest), start=1):
                points[(i, k)] = np.array([float(c) for c in triple.split(",")])
        else:
            taus[name[:5]] = [float(v) for v in rest.split()]
    return points, taus["tau_1"], taus["tau_2"]


def test_transcription_is_complete():
    points, tau1, tau2 = published_table1()
    assert sorted(points) == [(i, k) for i in range(1, 5) for k in range(4)]
    assert len(tau1) == len(tau2) == 3
    # the table's own consistency: segment i ends where segment i + 1 starts (interpolation points z_i)
    for i in range(1, 4):
        np.testing.assert_array_equal(points[(i, 3)], points[(i + 1, 0)])


def test_paper_prints_table1_and_c2_failure(capsys, tmp_path):
    rc = main(["paper", "--figures", str(tmp_path / "figs")])
    out = capsys.readouterr().out
    assert rc == 0, out
    ex1, ex2 = out.split("Example 2:", 1)
    table, tau1, tau2 = published_table1()
    ours = {}
    for m in re.finditer(rf"x_(\d)\^(\d)  ours {VEC}   paper {VEC}", ex1):
        k, i = int(m.group(1)), int(m.group(2))
        ours[(i, k)] = np.array([float(m.group(j)) for j in (3, 4, 5)])
        # the printed "paper" column is the published table, to its 4 digits
        np.testing.assert_allclose([float(m.group(j)) for j in (6, 7, 8)], table[(i, k)], atol=1e-12)
    assert sorted(ours) == sorted(table)
    for key, v in ours.items():
        # 4 printed digits of the recomputation against 4 published ones: 3e-4 is one unit in the last
        # digit of each side's rounding plus the rounded inputs (z_i to 7 digits, x_1^1 and x_2^1 to 4)
        np.testing.assert_allclose(v, table[key], atol=3e-4)
    for name, pub in (("tau_1", tau1), ("tau_2", tau2)):
        printed = re.findall(rf"{name}\^\d  ours ([-+]\d\.\d{{4}})   paper ([-+]\d\.\d{{4}})", ex1)
        assert len(printed) == len(pub)
        np.testing.assert_allclose([float(p) for _, p in printed], pub, atol=1e-12)
        np.testing.assert_allclose([float(o) for o, _ in printed], pub, atol=3e-4)
    # Example 2: our table printed, and the C² baseline's failure naming the joint and |σ|
    assert len(re.findall(rf"x_\d\^\d  ours {VEC}", ex2)) == 16 and "paper (" not in ex2
    assert "our copy" not in out and "withheld" not in out
    assert re.search(r"C² baseline on Example 2 fails.*InfeasibleSplineError: c2_spline: joint \d+ .*\|σ\| = [0-9.]+ >", ex2)
    assert out.strip().endswith("paper: PASS")
    for name in ("fig1_example1_g2.png", "fig2_example1_c2.png", "fig4_example2_g2.png"):
        assert (tmp_path / "figs" / name).stat().st_size > 10_000


def test_paper_without_figures_writes_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["paper"]) == 0
    assert "Table 1 reproduced" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []
