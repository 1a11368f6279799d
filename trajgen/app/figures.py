"""Matplotlib figures for ``trajgen paper`` and ``trajgen demo`` (PNG, written atomically).

matplotlib is imported lazily with the Agg backend, so importing this module costs nothing and needs no
display. Every function returns the path it wrote.

* :func:`sphere_figure` — curves on the unit sphere S² with their spherical Bézier control polygons (legs
  drawn as geodesic arcs) and labelled interpolation points, as in the paper's Figures 1–5.
* :func:`profile_figure` — |ω| and |α| over time for several trajectories, with the limits.
* :func:`bezier_on_s2` — dense samples and control polygon of a :class:`~trajgen.curves.piecewise.BezierSpline` on S².
* :func:`tool_axis_path` — the image of a body axis under a quaternion path (the tool axis on S²).
* :func:`blended_corner_figure` — one corner of a bounded path (``max_deviation``): the geodesic legs, the
  blend zones for several bounds, and the speed along the path against stopping at the corner.

``python -m trajgen.app.figures blended-corner OUT.png`` writes that figure (the docs build runs it).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from trajgen.extras import require
from trajgen.io import write_atomic


def _plt():
    matplotlib = require("matplotlib", "the figures")

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path, dpi=110) -> Path:
    plt = _plt()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    write_atomic(path, buf.getvalue())
    return Path(path)


def geodesic_arc(p, q, count=24) -> np.ndarray:
    """(count, m+1) points on the great-circle arc from unit vector ``p`` to ``q`` (slerp)."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    c = float(np.clip(np.dot(p, q), -1.0, 1.0))
    th = np.arccos(c)
    s = np.linspace(0.0, 1.0, count)[:, None]
    if th < 1e-9:
        return np.repeat(p[None], count, axis=0)
    return (np.sin((1 - s) * th) * p + np.sin(s * th) * q) / np.sin(th)


def polygon_arcs(control_points) -> np.ndarray:
    """A control polygon (k, 3) as one polyline of geodesic arcs on S²."""
    cp = np.asarray(control_points, float)
    cp = cp / np.linalg.norm(cp, axis=1, keepdims=True)
    return np.vstack([geodesic_arc(a, b) for a, b in zip(cp[:-1], cp[1:], strict=True)])


def bezier_on_s2(spline, per_segment=80):
    """(samples (M, 3), [control polygon (n+1, 3) per segment]) of a BezierSpline on S²."""
    u = np.concatenate([np.linspace(spline.knots[i], spline.knots[i + 1], per_segment, endpoint=False)
                        for i in range(spline.segments)] + [spline.knots[-1:]])
    return np.asarray(spline.evaluate(u)), [np.asarray(c) for c in spline.control_points]


def rotate(q, v) -> np.ndarray:
    """Rotate vector ``v`` (3,) by unit quaternions ``q`` (N, 4), scalar-first: R(q) v, shape (N, 3)."""
    q = np.atleast_2d(np.asarray(q, float))
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, u = q[:, :1], q[:, 1:]
    v = np.broadcast_to(np.asarray(v, float), u.shape)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def tool_axis_path(q, axis=(1.0, 0.0, 0.0)) -> np.ndarray:
    """The tool axis on S²: R(q) · axis for each quaternion (the image of a body axis)."""
    return rotate(q, np.asarray(axis, float) / np.linalg.norm(axis))


def _sphere_axes(ax, title):
    u, v = np.mgrid[0:2 * np.pi:40j, 0:np.pi:20j]
    ax.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v), color="0.85", lw=0.4)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_zlim(-1, 1)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.set_title(title, fontsize=10)


def sphere_figure(path, *, curves=(), polygons=(), points=None, labels=None, title="", view=(20, -60),
                  size=(6.4, 6.0)) -> Path:
    """A 3-D view of the unit sphere with ``curves`` [(pts (M, 3), label, color)], control ``polygons``
    [(pts (k, 3), color)] drawn as geodesic arcs with markers, and labelled interpolation ``points`` (N, 3)."""
    plt = _plt()
    fig = plt.figure(figsize=size)
    ax = fig.add_subplot(projection="3d")
    _sphere_axes(ax, title)
    for pts, color in polygons:
        arc = polygon_arcs(pts)
        ax.plot(*arc.T, color=color, lw=0.8, ls="--", alpha=0.8)
        ax.scatter(*np.asarray(pts).T, color=color, s=10, alpha=0.8)
    for pts, label, color in curves:
        ax.plot(*np.asarray(pts).T, color=color, lw=2.0, label=label)
    if points is not None:
        pts = np.asarray(points, float)
        ax.scatter(*pts.T, color="k", s=28, depthshade=False, zorder=5)
        for i, p in enumerate(pts):
            ax.text(*(1.08 * p), str(labels[i] if labels is not None else i), fontsize=8)
    if curves or polygons:
        handles, names = ax.get_legend_handles_labels()
        if polygons:
            from matplotlib.lines import Line2D

            handles.append(Line2D([], [], color=polygons[0][1], ls="--", marker="o", ms=3))
            names.append("control polygon")
        ax.legend(handles, names, fontsize=8, loc="upper left")
    ax.view_init(*view)
    fig.tight_layout()
    return _save(fig, path)


def profile_figure(path, trajectories: dict, *, limits=None, knots=None, title="") -> Path:
    """|ω| (top) and |α| (bottom) over time, one line per trajectory in ``trajectories`` (name → Trajectory);
    ``limits`` = (max |ω|, max |α|) draws the limits, ``knots`` the waypoint times. Both axes are clipped to
    a readable range set by the smooth methods (a Slerp velocity jump is an impulse, the paper's recursion may
    blow up); the true peaks are in the legend."""
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    amax_plot = wmax_plot = 0.0
    for name, tr in trajectories.items():
        w = np.linalg.norm(tr.omega, axis=1)
        a = np.linalg.norm(tr.alpha, axis=1)
        axes[0].plot(tr.t, w, lw=1.2, label=f"{name} (peak {w.max():.3g})")
        axes[1].plot(tr.t, a, lw=1.2, label=f"{name} (peak {a.max():.3g})")
        if name not in ("slerp", "paper"):   # impulses / the unstable recursion would flatten the others
            amax_plot = max(amax_plot, float(a.max()))
            wmax_plot = max(wmax_plot, float(w.max()))
    if limits is not None:
        axes[0].axhline(limits[0], color="r", ls=":", lw=1, label="limit")
        axes[1].axhline(limits[1], color="r", ls=":", lw=1, label="limit")
        amax_plot = max(amax_plot, limits[1])
        wmax_plot = max(wmax_plot, limits[0])
    if amax_plot > 0:
        axes[1].set_ylim(0, 1.6 * amax_plot)
    if wmax_plot > 0:
        axes[0].set_ylim(0, 1.6 * wmax_plot)
    for t in (knots if knots is not None else ()):
        for ax in axes:
            ax.axvline(t, color="0.88", lw=0.6, zorder=0)
    axes[0].set_ylabel("|ω| (rad/s)")
    axes[1].set_ylabel("|α| (rad/s²)")
    axes[1].set_xlabel("time (s)")
    for ax in axes:
        ax.legend(fontsize=8, ncol=2, loc="upper right")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def stream_figure(path, log_csv) -> Path | None:
    """Commanded vs emulated-servo joint angles from a stream log CSV (``cmd_*``/``meas_*`` columns)."""
    import csv

    with open(log_csv, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if len(rows) < 3:
        return None
    head, data = rows[0], np.array([[float(x) if x not in ("", "nan") else np.nan for x in r] for r in rows[1:]])
    col = {h: i for i, h in enumerate(head)}
    names = [h[4:] for h in head if h.startswith("cmd_")]
    tkey = "t_start" if "t_start" in col else head[0]
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 3.6))
    for k, n in enumerate(names):
        ax.plot(data[:, col[tkey]], np.degrees(data[:, col[f"cmd_{n}"]]), color=f"C{k}", lw=1.4, label=f"{n} cmd")
        if f"meas_{n}" in col:
            ax.plot(data[:, col[tkey]], np.degrees(data[:, col[f"meas_{n}"]]), color=f"C{k}", lw=0.9, ls="--",
                    label=f"{n} measured")
    ax.set_xlabel("wall time since the first goal (s)")
    ax.set_ylabel("joint angle (deg)")
    ax.legend(fontsize=8, ncol=3)
    ax.set_title("Streamed to the emulated Dynamixel servos: goals vs read-back positions", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def blended_corner_figure(path, bounds_deg=(2.0, 5.0, 10.0), turn_deg=90.0, leg_deg=80.0) -> Path:
    """Left: one corner in the rotation-vector chart at the corner waypoint (geodesics through it are straight
    lines there): legs along z and y, the blended paths for ``bounds_deg``, a circle of each bound around
    the corner. Right: |ω| along the 5° path against stopping at the corner (max_deviation 0), same limits."""
    from scipy.spatial.transform import Rotation

    from trajgen.planning.planner import plan
    from trajgen.splines.blended import stretches, zone_lengths

    plt = _plt()
    lead = np.radians(leg_deg)
    turn = np.radians(turn_deg)
    axis_out = np.array([0.0, np.sin(turn), np.cos(turn)])  # turned by `turn` from going straight on along z
    rv = np.array([[0.0, 0.0, -lead], [0.0, 0.0, 0.0], lead * axis_out])
    q = Rotation.from_rotvec(rv).as_quat(scalar_first=True)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4.4))
    ax.plot(np.degrees(rv[:, 1]), np.degrees(rv[:, 2]), "k-", lw=1, label="geodesic polygon")
    ax.plot(np.degrees(rv[:, 1]), np.degrees(rv[:, 2]), "ko", ms=4)
    for deg in bounds_deg:
        zones = zone_lengths(q, np.radians(deg))
        (_, _, blended), = stretches(q, zones)
        u = np.linspace(0.0, blended.spline.knots[-1], 800)
        chart = Rotation.from_quat(blended.spline.evaluate(u), scalar_first=True).as_rotvec()
        line, = ax.plot(np.degrees(chart[:, 1]), np.degrees(chart[:, 2]), lw=1.5,
                        label=f"max_deviation {deg:g}° (zone {np.degrees(2 * zones.length[1]):.1f}° of each leg)")
        circle = np.linspace(0, 2 * np.pi, 100)
        ax.plot(deg * np.cos(circle), deg * np.sin(circle), ":", color=line.get_color(), lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlim(-0.15 * leg_deg, 0.6 * leg_deg)
    ax.set_ylim(-0.6 * leg_deg, 0.15 * leg_deg)
    ax.set_xlabel("rotation vector y (deg), chart at the corner")
    ax.set_ylabel("rotation vector z (deg)")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(f"A {turn_deg:g}° corner between {leg_deg:g}° legs", fontsize=9)
    limits = dict(max_angular_velocity=1.5, max_angular_acceleration=6.0)
    for deg, style in ((5.0, "-"), (0.0, "--")):
        traj = plan(q, rate=500.0, max_deviation=np.radians(deg), **limits)
        label = f"max_deviation {deg:g}°: {traj.duration:.2f} s" if deg else f"stop at the corner: {traj.duration:.2f} s"
        ax2.plot(traj.t, np.linalg.norm(traj.omega, axis=1), style, lw=1.2, label=label)
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("|ω| (rad/s)")
    ax2.legend(fontsize=8)
    ax2.set_title("|ω| along the path (|ω| ≤ 1.5 rad/s, |α| ≤ 6 rad/s²)", fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


if __name__ == "__main__":
    import sys

    if len(sys.argv) != 3 or sys.argv[1] != "blended-corner":
        sys.exit("usage: python -m trajgen.app.figures blended-corner OUT.png")
    print(blended_corner_figure(sys.argv[2]))
