"""`trajgen demo` end to end on a short motion: files, JSON keys, and a report whose links all resolve."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from trajgen.app.cli import main
from trajgen.app.report import local_links

SHORT = """\
name: short demo
rate: 250
limits: {max_angular_velocity: 2.0, max_angular_acceleration: 8.0}
waypoints:
  - {euler: [0, 0, 0], seq: ZYX, degrees: true, label: home}
  - {euler: [-80, 20, 0], seq: ZYX, degrees: true, dwell: 0.3, label: left}
  - {euler: [80, -10, 30], seq: ZYX, degrees: true, label: right}
  - {euler: [0, 0, 0], seq: ZYX, degrees: true, label: home}
"""


def _gl() -> bool:
    try:
        from sim.render import gl_available
    except Exception:
        return False
    return gl_available()[0]


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("demo")
    cfg = root / "short.yaml"
    cfg.write_text(SHORT)
    out = root / "out"
    video = _gl()
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["demo", "--config", str(cfg), "--out", str(out)] + ([] if video else ["--no-video"]))
    return rc, buf.getvalue(), out, video


def test_demo_exit_and_summary(demo_run):
    rc, text, out, _ = demo_run
    lines = text.strip().splitlines()
    assert 6 <= len(lines) <= 14, text
    assert rc == 0, text
    assert lines[-1].startswith("trajgen demo: PASS (6/6 checks)"), text
    for name in ("plan", "simulate", "timed", "stream", "compare", "bounded"):
        assert re.search(rf"^  {name}\s+PASS  \S", text, re.MULTILINE), (name, text)
    assert "FAIL" not in "\n".join(line for line in lines if not line.startswith("  methods")), text


def test_demo_files_and_json(demo_run):
    _, _, out, video = demo_run
    for name in ("trajectory.csv", "trajectory_timed.csv", "demo_timed.yaml", "plan.json", "verification.json",
                 "verification_timed.json", "stream_log.csv", "stream.json", "comparison.json", "report.html",
                 "sphere.png", "profiles.png", "tracking.png", "stream.png", "fig1_example1_g2.png",
                 "fig2_example1_c2.png", "fig4_example2_g2.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert (out / "wrist.mp4").is_file() == video
    ver = json.loads((out / "verification.json").read_text())
    assert {"passed", "peak_orientation_error_deg", "peak_torque_overall", "reasons"} <= ver.keys()
    stream = json.loads((out / "stream.json").read_text())
    assert {"samples_total", "samples_sent", "achieved_rate", "stop_reason", "emulated"} <= stream.keys()
    comp = json.loads((out / "comparison.json").read_text())
    assert [m["method"] for m in comp["methods"]] == ["hermite5", "paper", "rotation_spline", "slerp", "bounded"]
    # the bounded variant: timed on its own path, within its bound of the geodesic polygon
    bounded = comp["methods"][-1]
    assert bounded["status"] == "ok" and bounded["peak_deviation"] <= bounded["limits"]["max_deviation"]
    assert comp["methods"][0]["status"] == "ok" and "metrics" in comp["methods"][0]
    plan = json.loads((out / "plan.json").read_text())
    assert plan["checks"]["passed"] and plan["waypoints"] == 4
    # the methods are compared on the plan that is sent: its waypoint times, the dwell held
    assert comp["waypoint_times"] == pytest.approx(plan["waypoint_times"]) and len(plan["waypoint_times"]) == 5
    assert comp["methods"][0]["duration"] == pytest.approx(plan["duration"], abs=1 / 250)
    # the timed variant is a valid waypoint file of the same schema
    from trajgen.waypoints.waypoint_file import load_waypoints

    timed = load_waypoints(out / "demo_timed.yaml")
    assert timed.times is not None and len(timed.quats) == 4


def test_report_links_resolve(demo_run):
    _, _, out, video = demo_run
    page = (out / "report.html").read_text()
    links = local_links(page)
    srcs = re.findall(r'<(?:img|video)\b[^>]*\bsrc="([^"]+)"', page)
    assert len(srcs) >= 7
    for target in links:
        assert not Path(target).is_absolute() and "/" not in target, target
        assert (out / target).is_file(), f"report links to missing {target}"
    assert ("<video" in page) == video
    if not video:
        assert "not rendered" in page
    assert "Why this trajectory" in page and "hermite5" in page


def test_shipped_demo_config_plans():
    """configs/demo.yaml: ≥ 12 waypoints, a dwell, a near-180° turn, reachable ≥ 5° from the singularity."""
    import numpy as np

    import trajgen
    from trajgen.geometry.quaternion import rotation_angle

    path = Path(__file__).parents[1] / "configs" / "demo.yaml"
    wp = trajgen.load_waypoints(path)
    assert len(wp.quats) >= 12 and wp.dwell and wp.times is None
    turns = np.degrees(rotation_angle(wp.quats[:-1], wp.quats[1:]))
    assert np.any((turns >= 170) & (turns <= 178))
    traj = wp.plan(wrist=trajgen.load_wrist())
    assert traj.info["least_singularity_distance_deg"] >= 5.0


TIMED = """\
waypoints:
  - {euler: [0, 0, 0], seq: ZYX, degrees: true, time: 0}
  - {euler: [30, 20, 10], seq: ZYX, degrees: true, time: 1}
  - {euler: [-20, 10, 30], seq: ZYX, degrees: true, time: 2}
rate: 200
"""


def test_a_check_that_does_not_apply_is_not_a_failure(tmp_path, capsys):
    """A timed waypoint file: the bounded variant plans from limits, so it does not apply; the demo reports it
    N/A, counts it neither as passed nor as failed, and passes."""
    cfg = tmp_path / "timed.yaml"
    cfg.write_text(TIMED)
    out = tmp_path / "out"
    rc = main(["demo", "--config", str(cfg), "--out", str(out), "--no-video"])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert re.search(r"^  bounded\s+N/A   not applicable: max_deviation plans from limits", text, re.MULTILINE), text
    assert text.strip().splitlines()[-1].startswith("trajgen demo: PASS (5/5 checks, 1 not applicable)"), text
    page = (out / "report.html").read_text()
    assert "ALL CHECKS PASS" in page and 'class="verdict fail"' not in page
    assert page.count('class="verdict info">not applicable') == 2          # the checks table and the methods'
