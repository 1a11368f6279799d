"""``trajgen paper``: the paper's Examples 1 and 2 recomputed beside the published values.

* Example 1: the G² construction (:func:`trajgen.splines.paper_spline.g2_spline`) on the points of [20] with Table 1's
  first-segment controls x₁¹, x₂¹ (normalised), printed entry by entry next to Table 1; the C² curve of [20]
  (:func:`~trajgen.splines.paper_spline.c2_spline`) on the same data exists.
* Example 2: the same points with the Example 2 start; the computed control points and shape parameters are
  printed on their own (the paper's Table 2 values are not reproduced here, so there is no column to compare
  with), and the C² construction fails: (9) is violated and
  ``c2_spline`` raises :class:`~trajgen.errors.InfeasibleSplineError` naming the joint and |σ|.

With ``--figures DIR``: fig1_example1_g2.png, fig2_example1_c2.png, fig4_example2_g2.png (3-D views of the
curves on S² with their control polygons, like the paper's Figures 1, 2 and 4). Exit 0 when Table 1 is
reproduced within 3e-4 and the C² failure on Example 2 is detected; 1 otherwise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trajgen.errors import InfeasibleSplineError, InputError
from trajgen.extras import require

#: Example 1's interpolation points z_0 … z_4 (from [20]), as printed in the paper.
Z = np.array([
    [1.0000000, 0.0000000, 0.0000000],
    [-0.995244, 0.0497622, 0.0837469],
    [0.9909890, 0.0990989, 0.0901104],
    [-0.988840, 0.1483260, 0.0139545],
    [0.9778890, 0.1955920, -0.0740123],
])
#: Table 1: control points x_0^i … x_3^i of segments i = 1 … 4 and the shape parameters (published, 4 digits).
TABLE1 = np.array([
    [[1, 0, 0], [0.4769, 0.0686, 0.8763], [-0.1823, 0.0837, 0.9797], [-0.9952, 0.0498, 0.0837]],
    [[-0.9952, 0.0498, 0.0837], [-0.4538, -0.0491, -0.8898], [0.6559, -0.0707, -0.7515], [0.9910, 0.0991, 0.0901]],
    [[0.9910, 0.0991, 0.0901], [0.3816, 0.1845, 0.9057], [-0.6407, 0.2417, 0.7287], [-0.9888, 0.1483, 0.0140]],
    [[-0.9888, 0.1483, 0.0140], [-0.6115, -0.0695, -0.7882], [0.2873, -0.1564, -0.9450], [0.9779, 0.1956, -0.0740]],
])
TABLE1_TAU1 = np.array([1.1867, 1.0723, 0.9480])
TABLE1_TAU2 = np.array([-1.0, -1.0, -1.0])
#: Example 1's first-segment inner controls (Table 1's x_1^1, x_2^1) and Example 2's.
START1 = TABLE1[0, 1:3]
START2 = np.array([[0.9567641, 0.1485841, 0.2500584], [0.7726255, 0.3243098, 0.5457945]])
TOLERANCE = 3e-4


def _v(x) -> str:
    return "(" + ", ".join(f"{c:+.4f}" for c in x) + ")"


def example1():
    from trajgen.splines.paper_spline import g2_spline

    return g2_spline(Z, start=START1, normalize=True)


def example1_c2():
    from trajgen.splines.paper_spline import c2_spline

    return c2_spline(Z, start=START1, normalize=True)


def example2():
    from trajgen.splines.paper_spline import g2_spline

    return g2_spline(Z, start=START2, normalize=True)


def example2_c2_failure() -> str | None:
    """The message of the C² construction's failure on Example 2, or None if (unexpectedly) it exists."""
    from trajgen.splines.paper_spline import c2_spline

    try:
        c2_spline(Z, start=START2, normalize=True)
    except InfeasibleSplineError as exc:
        return str(exc)
    return None


def table_lines(sp, published=None) -> tuple[list[str], float]:
    """Rows "x_k^i ours [published, diff]" and τ₁, τ₂; returns (lines, largest |ours − published|)."""
    lines, worst = [], 0.0
    x = sp.control_points
    for i in range(x.shape[0]):
        lines.append(f"  segment i = {i + 1}")
        for k in range(x.shape[1]):
            row = f"    x_{k}^{i + 1}  ours {_v(x[i, k])}"
            if published is not None:
                d = float(np.max(np.abs(x[i, k] - published[0][i, k])))
                worst = max(worst, d)
                row += f"   paper {_v(published[0][i, k])}   |diff| {d:.1e}"
            lines.append(row)
    for name, ours, pub in (("tau_1", sp.tau1, None if published is None else published[1]),
                            ("tau_2", sp.tau2, None if published is None else published[2])):
        for j, val in enumerate(ours):
            row = f"    {name}^{j + 1}  ours {val:+.4f}"
            if pub is not None:
                d = abs(val - pub[j])
                worst = max(worst, d)
                row += f"   paper {pub[j]:+.4f}   |diff| {d:.1e}"
            lines.append(row)
    return lines, worst


def example_figures(folder: Path, sp1, sp1c2, sp2) -> list[Path]:
    """fig1_example1_g2.png, fig2_example1_c2.png, fig4_example2_g2.png in ``folder`` (an existing folder): each
    curve on S² with its control polygons and the points z_i; a curve that is None is left out."""
    from trajgen.app.figures import bezier_on_s2, sphere_figure

    zn = Z / np.linalg.norm(Z, axis=1, keepdims=True)
    out = []
    for name, sp, title, color in (
            ("fig1_example1_g2.png", sp1, "Example 1: G² spherical Bézier cubic spline (cf. Figure 1)", "C0"),
            ("fig2_example1_c2.png", sp1c2, "Example 1: C² spline of [20] (cf. Figure 2)", "C2"),
            ("fig4_example2_g2.png", sp2, "Example 2: G² spline, C² impossible (cf. Figure 4)", "C3")):
        if sp is None:
            continue
        pts, polys = bezier_on_s2(sp)
        out.append(sphere_figure(folder / name, curves=[(pts, "curve", color)],
                                 polygons=[(p, "0.35") for p in polys], points=zn, title=title, view=(12, -100)))
    return out


def run(args) -> int:
    from trajgen.io import check_folder, make_folder

    if args.figures is not None and not args.figures.strip():  # '' would be the current folder, unasked
        raise InputError("--figures is empty: give the folder for the figures (e.g. --figures figs, or "
                         "--figures . for the current folder)")
    folder = None if args.figures is None else check_folder(args.figures, "figures folder")
    if folder is not None:
        require("matplotlib", "--figures")
    sp1 = example1()
    lines, worst1 = table_lines(sp1, (TABLE1, TABLE1_TAU1, TABLE1_TAU2))
    ok1 = worst1 <= TOLERANCE
    print("Example 1 (Table 1): G² spherical Bézier cubic, points of [20], start x_1^1, x_2^1 from Table 1")
    print("\n".join(lines))
    act = bool(np.any(sp1.info["active_14"]) or np.any(sp1.info["active_15"]))
    print(f"  Table 1 reproduced: largest |ours − paper| = {worst1:.1e} "
          f"({'within' if ok1 else 'OUTSIDE'} {TOLERANCE:g}); constraints (14)/(15) active: {act}")
    try:
        sp1c2 = example1_c2()
        print("  C² spline of [20] on Example 1: exists (τ_1 = "
              + ", ".join(f"{t:.4f}" for t in sp1c2.tau1) + ")")
    except InfeasibleSplineError as exc:
        sp1c2 = None
        print(f"  C² spline of [20] on Example 1: FAILED unexpectedly: {exc}")
    print()
    print("Example 2: same points, start x_1^1 = " + _v(START2[0]) + ", x_2^1 = " + _v(START2[1]))
    sp2 = example2()
    lines, _ = table_lines(sp2)
    print("  G² control points and shape parameters, computed (Table 2's published values are not reproduced here):")
    print("\n".join(lines))
    sig = ", ".join(f"{j['sigma_norm']:.4f}" for j in sp2.info["joints"])
    print(f"  |σ| at the joints: {sig} (condition (9): < sqrt(π² − ε)); "
          f"(14) active: {list(map(bool, sp2.info['active_14']))}, (15) active: {list(map(bool, sp2.info['active_15']))}")
    failure = example2_c2_failure()
    if failure is None:
        print("  C² baseline on Example 2: constructed — expected it to fail (the paper says it cannot be built)")
    else:
        print(f"  C² baseline on Example 2 fails, as the paper says: InfeasibleSplineError: {failure}")
    if folder is not None:
        make_folder(folder, "figures folder")
        written = example_figures(folder, sp1, sp1c2, sp2)
        print()
        print("figures: " + ", ".join(str(p) for p in written))
    passed = ok1 and failure is not None and sp1c2 is not None
    print(f"paper: {'PASS' if passed else 'FAIL'}")
    return 0 if passed else 1
