"""``trajgen verify A.csv [B.csv …]``: simulate on the MuJoCo wrist; exit 0 all pass, 1 any fails, 2 bad input.

One trajectory runs as :func:`sim.verify`; several (or ``--jobs``, ``--ray``) as :func:`sim.verify_many`, on
every core or on Ray, with one summary line per file and a progress bar. ``--json`` is a ``.json`` file for one
trajectory, or a folder that gets ``NAME.json`` for each trajectory ``NAME.csv``; ``--summary S.csv`` gets one
row per trajectory (:data:`SUMMARY_COLUMNS`). ``--figure``, ``--video`` and ``--viewer`` show one trajectory.

Every output path (``--json``, ``--summary``, ``--figure``, ``--video``) is checked writable, and ``--video``
and ``--viewer`` checked for what they need (an OpenGL backend, a display), and every input file loaded and
checked, before the simulation runs, so bad input (exit 2) writes nothing; every file is written atomically.
Progress is drawn on stderr only when it is a terminal.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
from pathlib import Path

from trajgen import Trajectory
from trajgen.app.output_paths import check_distinct
from trajgen.errors import InputError
from trajgen.extras import require
from trajgen.io import check_folder, check_writable, make_folder, write_atomic
from trajgen.robot.wrist import load_wrist

#: the columns of ``--summary``, one row per trajectory
SUMMARY_COLUMNS = ("path", "passed", "peak_orientation_error_deg", "peak_torque", "reasons")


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


def json_targets(arg, paths: list[Path]) -> list[Path] | None:
    """The JSON file of each trajectory: ``arg`` itself for one trajectory when it ends in ``.json``, else
    ``arg/NAME.json`` for a trajectory ``NAME.csv``, in the folder ``arg`` (checked now, created when the
    reports are written)."""
    if arg is None:
        return None
    target = Path(arg)
    if target.suffix.lower() == ".json":
        if len(paths) > 1:
            raise InputError(f"--json {arg} names one file for {len(paths)} trajectories: give a folder "
                             "(e.g. --json reports) that gets NAME.json for each trajectory NAME.csv")
        return [check_output(target, ".json", "JSON report")]
    if target.suffix and not target.is_dir():
        raise InputError(f"JSON report {arg} must end in .json (one trajectory) or be a folder")
    folder = check_folder(target, "JSON report folder")
    files = [folder / f"{p.stem}.json" for p in paths]
    seen: dict[Path, Path] = {}
    for p, f in zip(paths, files, strict=True):
        if f in seen:
            raise InputError(f"{seen[f]} and {p} would both write {f}: give the trajectories different file names")
        seen[f] = p
        if folder.is_dir():
            check_output(f, ".json", "JSON report")
    return files


def check_one_trajectory(args, count: int) -> None:
    """--figure, --video and --viewer show one trajectory: with several, they are refused (never ignored)."""
    if count > 1:
        for flag, value in (("--figure", args.figure), ("--video", args.video), ("--viewer", args.viewer)):
            if value:
                raise InputError(f"{flag} shows one trajectory, {count} are given: verify that file alone "
                                 f"with {flag}, or drop {flag}")


def summary_rows(paths: list[Path], reports) -> str:
    """The ``--summary`` CSV text: :data:`SUMMARY_COLUMNS`, one row per trajectory."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SUMMARY_COLUMNS)
    for path, r in zip(paths, reports, strict=True):
        w.writerow([str(path), "true" if r.passed else "false", repr(r.peak_orientation_error_deg),
                    repr(r.peak_torque_overall), "; ".join(r.reasons)])
    return buf.getvalue()


def one_line(path: Path, report) -> str:
    return (f"{'PASS' if report.passed else 'FAIL'} {path}: peak orientation error "
            f"{report.peak_orientation_error_deg:.3f} deg, peak torque {report.peak_torque_overall:.3f} N·m"
            + "".join(f"\n  reason: {r}" for r in report.reasons))


def run(args) -> int:
    """The command: every option and output checked, then the simulations, then the outputs written."""
    require("mujoco", "trajgen verify")
    paths = [Path(p) for p in args.trajectory]
    outputs = _checked_outputs(args, paths)
    from trajgen.app.model_wrist import load_model, model_options

    options = model_options(args) or {}
    trajectories = [Trajectory.load(p) for p in paths]
    wrist = load_wrist(args.wrist)
    if options:
        options["model"] = load_model(options["model"])
    reports = _reports(args, paths, trajectories, wrist, options)
    if len(reports) == 1:
        print(summary(reports[0]))
    else:
        for path, report in zip(paths, reports, strict=True):
            print(one_line(path, report))
        print(f"verify: {sum(r.passed for r in reports)} of {len(reports)} passed")
    _write_outputs(outputs, paths, reports)
    _show(args, outputs, reports[0], wrist, options.get("model"))
    return 0 if all(r.passed for r in reports) else 1


@dataclasses.dataclass(frozen=True)
class _Outputs:
    """The output paths the options name (None where not given), checked before any work."""

    json: list[Path] | None
    summary: Path | None
    figure: Path | None
    video: Path | None


def _checked_outputs(args, paths) -> _Outputs:
    """Every option checked (counts, extras it needs, a display, a renderer) and every output path checked
    writable, not one of the inputs: bad input writes nothing."""
    check_one_trajectory(args, len(paths))
    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"--jobs must be at least 1, got {args.jobs}")
    if args.ray is not None:
        require("ray", "--ray")
    out = _Outputs(json_targets(args.json, paths), check_output(args.summary, ".csv", "summary"),
                   check_output(args.figure, ".png", "figure"), check_output(args.video, ".mp4", "video"))
    if out.figure is not None:
        require("matplotlib", "--figure")
    if out.video is not None:
        require("imageio", "--video")
    check_distinct([("output", p) for p in (*(out.json or []), out.summary, out.figure, out.video)],
                   [("one of the trajectories given", p) for p in paths])
    check_display(args.viewer)
    check_renderer(out.video)
    return out


def _reports(args, paths, trajectories, wrist, options):
    """One trajectory through :func:`sim.verify`; several (or with ``--jobs`` or ``--ray``) through
    :func:`sim.verify_many`, with a progress bar."""
    if len(paths) == 1 and args.jobs is None and args.ray is None:
        from sim.verify import verify

        return [verify(trajectories[0], wrist, progress=True, **options)]
    from sim.verify_many import verify_many
    from trajgen.io.progress import Progress

    bar = Progress(len(paths), "verify")
    try:
        return verify_many(trajectories, wrist, threads=args.jobs, ray=args.ray, names=[str(p) for p in paths],
                           progress=bar.update, **options)
    finally:
        bar.close()


def _write_outputs(outputs: _Outputs, paths, reports) -> None:
    """The JSON reports and the summary, each written atomically."""
    if outputs.json is not None:
        make_folder(outputs.json[0].parent, "JSON report folder")     # a folder given may not exist yet
        for path, report in zip(outputs.json, reports, strict=True):
            write_atomic(path, json.dumps(report.to_json(), indent=2) + "\n")
    if outputs.summary is not None:
        write_atomic(outputs.summary, summary_rows(paths, reports))


def _show(args, outputs: _Outputs, report, wrist, model) -> None:
    """The figure, the video and the viewer of the (first) trajectory's report."""
    if outputs.figure is not None:
        from sim.render import plot_tracking

        plot_tracking(report, outputs.figure)
    if outputs.video is not None:
        from sim.render import render_video

        render_video(report, wrist, outputs.video, model=model)
    if args.viewer:
        replay_in_viewer(report, wrist, model)
