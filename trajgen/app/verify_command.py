"""``trajgen verify TRAJECTORY``: simulate on the MuJoCo wrist; exit 0 pass, 1 fail, 2 bad input.

Every output path (``--json``, ``--figure``, ``--video``) is checked writable, and ``--video`` and ``--viewer``
checked for what they need (an OpenGL backend, a display), before the simulation runs, so bad input (exit 2)
writes nothing; every file is written atomically. A progress line is drawn on stderr only when it is a
terminal.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from trajgen import Trajectory
from trajgen.errors import InputError
from trajgen.extras import require
from trajgen.io import check_writable, write_atomic
from trajgen.robot.wrist import load_wrist


def check_output(path, suffix: str, what: str) -> Path | None:
    """``path`` checked writable with the right suffix before any work (None when the option is not given)."""
    return None if path is None else check_writable(path, what, (suffix,))


def check_display(viewer: bool) -> None:
    if viewer and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise InputError("--viewer needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set): "
                         "drop --viewer, or write a video with --video wrist.mp4")


def check_renderer(video_path) -> None:
    if video_path is None:
        return
    from sim.render import gl_available

    ok, why = gl_available()
    if not ok:
        reason = why.splitlines()[0] if why else "no OpenGL backend"
        raise InputError(f"--video {video_path}: {reason}; install an EGL or OSMesa library, or drop --video")


def summary(report) -> str:
    head = (f"verify: {'PASS' if report.passed else 'FAIL'} — max orientation error "
            f"{report.peak_orientation_error_deg:.3f} deg (RMS {report.rms_orientation_error_deg:.3f}), "
            f"peak torque {report.peak_torque_overall:.3f} N·m, peak joint speed "
            f"{report.peak_joint_velocity_overall:.3f} rad/s, saturated {report.saturated_time:.3g} s, "
            f"{report.real_time_factor:.0f}x real time")
    lines = [head]
    for a in getattr(report, "actuators", []):
        lines.append(f"  servo {a['name']} on {a['joint']}: inputs {'+'.join(a['inputs'])}, kp {a['kp']:g}, "
                     f"kv {a['kv']:g}" if a["kp"] is not None else f"  servo {a['name']} on {a['joint']}")
    if getattr(report, "held", []):
        where = f"keyframe {report.keyframe!r}" if report.keyframe is not None else "zero control"
        lines.append(f"  held at {where}: {', '.join(a['name'] for a in report.held)}")
    lines += [f"  reason: {r}" for r in report.reasons]
    return "\n".join(lines)


def replay_in_viewer(report, wrist, model=None) -> None:
    """Replay the simulated joints in the passive MuJoCo viewer at wall-clock speed (on ``model`` if given,
    its other joints at the report's keyframe)."""
    import time

    import mujoco
    import mujoco.viewer

    from sim.model import build_model
    from sim.mujoco_wrist import joint_ids, posed_data

    m = build_model(wrist) if model is None else model
    d = posed_data(m, report.keyframe)
    qadr = [m.jnt_qposadr[j] for j in joint_ids(m, report.joint_names)]
    with mujoco.viewer.launch_passive(m, d) as viewer:
        start = time.perf_counter()
        for k in range(len(report.t)):
            if not viewer.is_running():
                break
            d.qpos[qadr] = report.joints_sim[k]
            mujoco.mj_forward(m, d)
            viewer.sync()
            lag = report.t[k] - (time.perf_counter() - start)
            if lag > 0:
                time.sleep(lag)


def run(args) -> int:
    require("mujoco", "trajgen verify")
    json_path = check_output(args.json, ".json", "JSON report")
    plot_path = check_output(args.figure, ".png", "figure")
    video_path = check_output(args.video, ".mp4", "video")
    if plot_path is not None:
        require("matplotlib", "--figure")
    if video_path is not None:
        require("imageio", "--video")
    check_display(args.viewer)
    check_renderer(video_path)
    from trajgen.app.model_wrist import load_model, model_options

    options = model_options(args)
    traj = Trajectory.load(args.trajectory)
    wrist = load_wrist(args.wrist)

    from sim.verify import verify

    if options:
        options["model"] = load_model(options["model"])
    report = verify(traj, wrist, progress=True, **(options or {}))
    print(summary(report))
    if json_path is not None:
        write_atomic(json_path, json.dumps(report.to_json(), indent=2) + "\n")
    if plot_path is not None:
        from sim.render import plot_tracking

        plot_tracking(report, plot_path)
    if video_path is not None:
        from sim.render import render_video

        render_video(report, wrist, video_path, model=(options or {}).get("model"))
    if args.viewer:
        replay_in_viewer(report, wrist, (options or {}).get("model"))
    return 0 if report.passed else 1
