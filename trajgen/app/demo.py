"""``trajgen demo``: the whole job on the shipped defaults, with a report a person wants to read.

Steps (each writes into ``--out``, default ``out/demo/`` under the current folder, built in a temporary folder
beside it that becomes ``--out`` only when the demo has run to the end; the shipped configs are found through the
package, :func:`trajgen.io.config_path`, so the demo runs from any folder):

1. **plan** the demo waypoints (the shipped ``demo.yaml`` unless ``--config``: untimed, timed from its limits and the shipped wrist's
   joint limits, with a dwell) at the file's rate → ``trajectory.csv``. A **timed variant** of the same
   waypoints (the planned waypoint times with the hold taken out, stretched uniformly until the limits hold, ``demo_timed.yaml``) is planned through the
   timed path of the same schema → ``trajectory_timed.csv``.
2. **verify** both in MuJoCo (:func:`sim.verify.verify`) → ``verification.json``, ``tracking.png``,
   ``verification_timed.json``.
3. **stream** to emulated Dynamixel servos on a pty through the real SDK path (the same bus / streamer
   classes as ``trajgen stream --emulate``) at the trajectory's own rate → ``stream_log.csv``, ``stream.json``.
4. **compare** hermite5, the paper's recursion, scipy RotationSpline and Slerp (:func:`sim.compare.compare`:
   the waypoints timed from the limits, dwell included, by hermite5 — the trajectory that is sent — and the
   others through the same waypoint times, the held waypoint twice) → ``comparison.json``, ``profiles.png``;
   and the **bounded** variant of the tour (``max_deviation`` 2°: geodesics with blend zones at the corners,
   timed from the same limits on its own path), simulated alike.
5. figures (``sphere.png``, the paper's examples), the **video** ``wrist.mp4`` (+ ``wrist_poster.png``), and
   ``report.html``.

Input is validated and the motion planned before anything is written (bad input: exit 2, no files); a run that
fails or is interrupted leaves no partial ``--out`` (nor any parent folder it created). Exit 0 when every check
that applies passes (one that does not apply, bounded on timed waypoints, is reported N/A), 1 when one fails,
130 on Ctrl-C (at any stage, the stream's included: the streamer
stops the servos safely, then the demo stops). MuJoCo and the Dynamixel SDK are imported only inside functions.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from trajgen.errors import InputError
from trajgen.extras import require_all

if TYPE_CHECKING:  # annotations only: the layers are imported inside the functions that use them
    from drivers.config import ServoConfig
    from trajgen import Trajectory
    from trajgen.robot import Wrist
    from trajgen.waypoints.waypoint_file import Waypoints

DEFAULT_RATE_HZ = 500.0
VIDEO_FPS = 25
LIMIT_SLACK = 1e-6


# ------------------------------------------------------------------------------------------------ planning
def planned_waypoints(wp, knots):
    """(points, times, labels) of the waypoints as planned: sign-aligned quaternions with their times.

    ``knots`` is the plan's ``info["waypoint_times"]``: one time per waypoint, and for a held waypoint a
    second one (the end of the dwell), as :func:`trajgen.plan` reports them."""
    from trajgen.geometry import quaternion as quat

    q = quat.align_signs(wp.quats)
    labels = list(wp.labels) if wp.labels else [str(i) for i in range(len(q))]
    knots = np.asarray(knots, float)
    holds = {i: float(d) for i, d in (wp.dwell or {}).items() if float(d) > 0}
    if len(knots) != len(q) + len(holds):
        raise InputError(f"the plan reports {len(knots)} waypoint times for {len(q)} waypoints and "
                         f"{len(holds)} dwell(s)")
    pts, lab = [], []
    for i, p in enumerate(q):
        pts.append(p), lab.append(labels[i])
        if i in holds:
            pts.append(p), lab.append(labels[i] + " (end of dwell)")
    times = list(knots)
    return np.asarray(pts), np.asarray(times), lab


def timed_document(quats, times, labels, rate, limits) -> dict:
    """The timed variant as a waypoint-file document (the schema of :mod:`trajgen.waypoints.waypoint_file`); with times,
    its ``limits`` are checked on the samples and reported, not used to time the motion."""
    return {
        "name": "demo_timed",
        "description": "the demo waypoints with their planned times, dwell removed (written by trajgen demo)",
        "rate": float(rate),
        "limits": dict(limits),
        "waypoints": [{"quat": [round(float(c), 12) for c in q], "time": round(float(t), 6), "label": str(lab)}
                      for q, t, lab in zip(quats, times, labels, strict=True)],
    }


def plan_checks(traj, wp, wrist) -> dict:
    """Limits, rest-to-rest and continuity of the planned samples."""
    w = np.linalg.norm(traj.omega, axis=1)
    a = np.linalg.norm(traj.alpha, axis=1)
    out = {
        "peak_angular_velocity": float(w.max()),
        "peak_angular_acceleration": float(a.max()),
        "start_end_angular_velocity": [float(w[0]), float(w[-1])],
        "peak_angular_acceleration_step": float(np.max(np.linalg.norm(np.diff(traj.alpha, axis=0), axis=1))),
        "peak_joint_velocity": np.abs(traj.joint_velocity).max(axis=0).tolist(),
        "peak_joint_acceleration": np.abs(traj.joint_acceleration).max(axis=0).tolist(),
        "least_singularity_distance_deg": traj.info.get("least_singularity_distance_deg"),
        "limits": {**wp.limits, "max_joint_velocity": np.asarray(wrist.max_joint_velocity, float).tolist(),
                   "max_joint_acceleration": np.asarray(wrist.max_joint_acceleration, float).tolist()},
    }
    reasons = []
    lw, la = wp.limits.get("max_angular_velocity"), wp.limits.get("max_angular_acceleration")
    if wp.times is None:  # timed from the limits: they must hold on the samples
        if lw is not None and w.max() > lw * (1 + LIMIT_SLACK):
            reasons.append(f"|ω| {w.max():.4g} rad/s exceeds the limit {lw:g}")
        if la is not None and a.max() > la * (1 + LIMIT_SLACK):
            reasons.append(f"|α| {a.max():.4g} rad/s² exceeds the limit {la:g}")
        jv = np.abs(traj.joint_velocity).max(axis=0) > np.asarray(wrist.max_joint_velocity) * (1 + LIMIT_SLACK)
        ja = np.abs(traj.joint_acceleration).max(axis=0) > np.asarray(wrist.max_joint_acceleration) * (1 + LIMIT_SLACK)
        for k in np.flatnonzero(jv):
            reasons.append(f"joint {wrist.joint_names[k]} velocity exceeds {wrist.max_joint_velocity[k]:g} rad/s")
        for k in np.flatnonzero(ja):
            reasons.append(f"joint {wrist.joint_names[k]} acceleration exceeds {wrist.max_joint_acceleration[k]:g} rad/s²")
    if max(w[0], w[-1]) > 1e-6:
        reasons.append(f"does not start and end at rest (|ω| {w[0]:.3g}, {w[-1]:.3g} rad/s)")
    out["passed"] = not reasons
    out["reasons"] = reasons
    return out


def method_metrics(result, wrist, limits) -> dict:
    """Per method: peaks of |ω|, |α|, the boundary speed, the largest α step between samples, joint peaks."""
    from trajgen.robot.kinematics import annotate

    out = {}
    for name, tr in result.trajectories.items():
        w = np.linalg.norm(tr.omega, axis=1)
        a = np.linalg.norm(tr.alpha, axis=1)
        m = {"peak_angular_velocity": float(w.max()), "peak_angular_acceleration": float(a.max()),
             "start_angular_velocity": float(w[0]), "end_angular_velocity": float(w[-1]),
             "peak_angular_acceleration_step": float(np.max(np.linalg.norm(np.diff(tr.alpha, axis=0), axis=1)))}
        try:
            ann = tr if tr.joint_velocity is not None else annotate(tr, wrist)
            m["peak_joint_velocity"] = float(np.abs(ann.joint_velocity).max())
            m["peak_joint_acceleration"] = float(np.abs(ann.joint_acceleration).max())
            m["joint_limits_respected"] = bool(
                np.all(np.abs(ann.joint_velocity) <= np.asarray(wrist.max_joint_velocity) * (1 + 1e-3))
                and np.all(np.abs(ann.joint_acceleration) <= np.asarray(wrist.max_joint_acceleration) * (1 + 1e-3)))
        except ValueError as exc:
            m["joint_limits_respected"] = False
            m["unreachable"] = str(exc)
        if limits:
            m["tool_limits_respected"] = bool(w.max() <= limits[0] * (1 + 1e-3) and a.max() <= limits[1] * (1 + 1e-3))
        out[name] = m
    return out


# ------------------------------------------------------------------------------------------------ stages
@dataclasses.dataclass(frozen=True)
class DemoInputs:
    """What the demo runs on, validated: the output folder, the waypoint file and its waypoints, the shipped
    wrist and servos, and the sample rate."""

    out: Path
    config: Path
    wp: Waypoints
    wrist: Wrist
    cfg: ServoConfig
    rate: float


@dataclasses.dataclass(frozen=True)
class DemoPlan:
    """The trajectory that is sent with its checks, and the timed variant: its waypoints, document and plan."""

    traj: Trajectory
    knots: np.ndarray
    timed_quats: np.ndarray
    timed_times: np.ndarray
    timed_labels: list[str]
    timed_doc: dict
    timed_traj: Trajectory
    checks: dict


def demo_inputs(args) -> DemoInputs:
    """The output folder, the waypoints (``--config``, else the shipped ``demo.yaml``), the shipped wrist and
    servos, checked against each other; nothing is written."""
    from drivers.config import check_joint_names, load_servos
    from trajgen.io import check_folder, config_path
    from trajgen.robot.wrist import load_wrist
    from trajgen.waypoints import waypoint_file as wpmod

    out = check_folder(args.out, "output folder")
    config = Path(args.config) if args.config is not None else config_path("demo.yaml")
    wp = wpmod.load_waypoints(config)
    wrist = load_wrist()
    cfg = load_servos(config_path("servos.yaml"))
    check_joint_names(cfg, wrist.joint_names)
    rate = wp.rate if wp.rate is not None else DEFAULT_RATE_HZ
    return DemoInputs(out, config, wp, wrist, cfg, rate)


def timed_variant_waypoints(wp, knots, rate, wrist):
    """(quats, times, labels) of the timed variant: the planned waypoint times without the hold, stretched
    uniformly until the limits hold."""
    from trajgen.planning.timed_waypoints import stretch_to_limits, without_holds

    points, ptimes, labels = planned_waypoints(wp, knots)
    tq, tt, tl = without_holds(points, ptimes, labels)
    tt, _ = stretch_to_limits(tq, tt, rate=rate, wrist=wrist, max_angular_velocity=wp.limits.get("max_angular_velocity"),
                              max_angular_acceleration=wp.limits.get("max_angular_acceleration"),
                              max_angular_jerk=wp.limits.get("max_angular_jerk"))
    return tq, tt, tl


def demo_plan(inputs: DemoInputs) -> DemoPlan:
    """The waypoints planned at the rate, the plan's checks, and the timed variant planned through the timed
    path of the same schema; nothing is written."""
    from trajgen.waypoints import waypoint_file as wpmod

    wp, wrist, rate = inputs.wp, inputs.wrist, inputs.rate
    traj = wp.plan(rate=rate, wrist=wrist)
    knots = np.asarray(traj.info["waypoint_times"], float)
    tq, tt, tl = timed_variant_waypoints(wp, knots, rate, wrist)
    # the file written from the timed variant (times to the microsecond, within the stretch's margin) is what
    # gets planned
    timed_doc = timed_document(tq, tt, tl, rate, wp.limits)
    timed_traj = wpmod.parse_waypoints(timed_doc, "demo_timed").plan(wrist=wrist)
    return DemoPlan(traj, knots, tq, tt, tl, timed_doc, timed_traj, plan_checks(traj, wp, wrist))


def write_plan_files(inputs: DemoInputs, plan: DemoPlan) -> None:
    """trajectory.csv, trajectory_timed.csv, demo_timed.yaml and plan.json."""
    import yaml

    from trajgen.io import write_atomic

    out, wp, traj = inputs.out, inputs.wp, plan.traj
    traj.save(out / "trajectory.csv")
    plan.timed_traj.save(out / "trajectory_timed.csv")
    write_atomic(out / "demo_timed.yaml", "# timed variant of the demo waypoints (trajgen demo)\n"
                 + yaml.safe_dump(plan.timed_doc, sort_keys=False, width=140))
    write_atomic(out / "plan.json", json.dumps({
        "config": str(inputs.config), "waypoints": len(wp.quats), "dwell": {str(k): v for k, v in wp.dwell.items()},
        "rate": inputs.rate, "samples": len(traj), "duration": traj.duration,
        "waypoint_times": plan.knots.tolist(), "timing": traj.info.get("timing"), "checks": plan.checks,
        "timed_variant": {"waypoint_times": plan.timed_times.tolist(), "duration": plan.timed_traj.duration},
    }, indent=2, default=float) + "\n")


def verification(inputs: DemoInputs, plan: DemoPlan):
    """Both trajectories simulated in MuJoCo → verification.json, tracking.png, verification_timed.json;
    returns (the sent trajectory's report, the timed variant's)."""
    from sim.render import plot_tracking
    from sim.verify import verify
    from trajgen.io import write_atomic

    out = inputs.out
    rep = verify(plan.traj, inputs.wrist)
    write_atomic(out / "verification.json", json.dumps(rep.to_json(), indent=2, default=float) + "\n")
    plot_tracking(rep, out / "tracking.png")
    rep_timed = verify(plan.timed_traj, inputs.wrist)
    write_atomic(out / "verification_timed.json", json.dumps(rep_timed.to_json(), indent=2, default=float) + "\n")
    return rep, rep_timed


def stream_emulated(traj, cfg, wrist, out: Path):
    """Stream the trajectory to emulated servos exactly as ``trajgen stream --emulate`` does (same checks,
    bus, streamer, SDK), at the trajectory's own rate; returns the report dict."""
    from drivers.bus import DynamixelBus
    from drivers.emulator import Emulator
    from drivers.prepare import prepare
    from drivers.streamer import Streamer

    ready = prepare(traj, cfg, wrist)
    attempts = []
    for _ in range(2):  # a host overrun (another process took the CPU) is retried once, and reported
        emu = Emulator(cfg.ids, model_number=cfg.joints[0].model_number,
                       initial_positions={j.id: j.zero_offset_ticks for j in cfg.joints})
        try:
            bus = DynamixelBus(emu.port_name, cfg.baud, cfg.joints, retries=cfg.comm_retries).open()
            try:
                bus.ping_check()
                report = Streamer(bus, cfg, ready.limits).run(ready.plan, log_path=out / "stream_log.csv",
                                                              limits_checked=ready.checked)
            finally:
                bus.close()
        finally:
            emu.close()
        attempts.append(report.stop_reason)
        if report.stop_kind == "interrupted":  # Ctrl-C: the servos are stopped; the demo stops too (exit 130)
            raise KeyboardInterrupt
        if report.stop_kind != "overrun":
            break
    from trajgen.io import write_atomic

    data = report.to_dict()
    # a first-order servo (time constant tau) lags a ramp of speed v by v·tau: twice that plus two ticks of
    # quantisation bounds the RMS read-back error of a servo that follows. The RMS, not the peak: a reply may
    # be up to the streamer's staleness limit old, and on a busy host the emulator itself runs late, so a few
    # cycles show more lag than the servo has; one that does not follow is off by far more, throughout
    speed = float(np.abs(traj.joint_velocity).max()) if traj.joint_velocity is not None else 0.0
    data["following_bound"] = 2 * emu.tau * speed + 2 * 2 * np.pi / 4096
    error = data["rms_tracking_error"]
    data["following_ok"] = error is not None and error <= data["following_bound"]
    data["attempts"] = len(attempts)
    data["earlier_attempts_stopped"] = attempts[:-1]
    data["emulated"] = True
    data["servo_config"] = str(cfg.source)
    write_atomic(out / "stream.json", json.dumps(data, indent=2, default=float) + "\n")
    return data


def stream_report(inputs: DemoInputs, traj) -> dict:
    """The emulated stream (:func:`stream_emulated`) and its figure ``stream.png``; returns the stream report."""
    from trajgen.app.figures import stream_figure

    stream = stream_emulated(traj, inputs.cfg, inputs.wrist, inputs.out)
    try:
        stream_figure(inputs.out / "stream.png", inputs.out / "stream_log.csv")
    except (OSError, ValueError):  # the report says the figure is not available; the stream stands
        pass
    return stream


def method_comparison(inputs: DemoInputs):
    """The methods planned and simulated on the same waypoint times → comparison.json (each row with its
    :func:`method_metrics`) and profiles.png; returns (comparison, metrics, tool limits or None)."""
    from sim.compare import compare
    from trajgen.app.figures import profile_figure
    from trajgen.io import write_atomic

    wp, wrist, out = inputs.wp, inputs.wrist, inputs.out
    with contextlib.redirect_stdout(io.StringIO()):
        result = compare(wp.quats, wp.times, wrist=wrist, **wp.planner_options(inputs.rate))
    lim = (wp.limits.get("max_angular_velocity"), wp.limits.get("max_angular_acceleration"))
    lim = lim if None not in lim else None
    metrics = method_metrics(result, wrist, lim)
    comparison = result.to_json()
    for row in comparison["methods"]:
        row["metrics"] = metrics.get(row["method"])
    write_atomic(out / "comparison.json", json.dumps(comparison, indent=2, default=float) + "\n")
    profile_figure(out / "profiles.png", result.trajectories, limits=lim, knots=result.waypoint_times,
                   title="The demo waypoints planned five ways (four on the same times, bounded on its own): "
                         "commanded tool speed and acceleration")
    return comparison, metrics, lim


def demo_sphere(out: Path, traj, spline, wp_points, labels):
    """sphere.png: the sent trajectory's tool axes on S², the waypoints, and the quintic Bézier control
    polygons of its own ``spline`` (the planner's knots include points it added on the curve) mapped to S²
    through the x axis."""
    from trajgen.app.figures import sphere_figure, tool_axis_path
    from trajgen.geometry import quaternion as quat

    curve_x = tool_axis_path(traj.q, (1, 0, 0))
    curve_z = tool_axis_path(traj.q, (0, 0, 1))
    cps = spline.control_points
    cps = quat.align_signs(cps.reshape(-1, 4)).reshape(cps.shape) if cps.shape[-1] == 4 else cps
    polys = [(tool_axis_path(seg, (1, 0, 0)), "0.45") for seg in cps if np.ptp(seg, axis=0).max() > 1e-12]
    pts = tool_axis_path(wp_points, (1, 0, 0))
    return sphere_figure(out / "sphere.png", curves=[(curve_x, "tool axis x (pointing direction)", "C0"),
                                                     (curve_z, "tool axis z (shows the roll)", "C1")],
                         polygons=polys, points=pts, labels=[str(i) for i in range(len(pts))],
                         title="Demo: tool axes on S² and the quintic Bézier control polygons (via the x axis)",
                         view=(28, -50), size=(7.2, 6.8))


def paper_figures(out: Path) -> dict:
    """The paper's Example 1/2 figures into ``out`` and the Table 1 check (fast, no MuJoCo)."""
    from trajgen.app import paper_examples as pe

    sp1 = pe.example1()
    _, worst = pe.table_lines(sp1, (pe.TABLE1, pe.TABLE1_TAU1, pe.TABLE1_TAU2))
    sp1c2 = pe.example1_c2()
    sp2 = pe.example2()
    failure = pe.example2_c2_failure()
    files = [p.name for p in pe.example_figures(out, sp1, sp1c2, sp2)]
    return {"table1_max_diff": worst, "tolerance": pe.TOLERANCE, "c2_example2_failure": failure, "files": files}


def render(report, wrist, out: Path) -> tuple[str | None, str | None, str | None]:
    """wrist.mp4 and a poster frame; returns (video name, poster name, why not) — never raises for GL."""
    from sim.render import gl_available, render_video

    ok, why = gl_available()
    if not ok:
        return None, None, why
    try:
        render_video(report, wrist, out / "wrist.mp4", fps=VIDEO_FPS, width=480, height=360)
    except (ValueError, OSError, RuntimeError) as exc:
        return None, None, f"rendering failed: {exc}"
    poster = None
    try:
        import imageio.v2 as imageio

        from trajgen.io import write_atomic

        reader = imageio.get_reader(out / "wrist.mp4")
        try:
            n = reader.count_frames()
            frame = reader.get_data(max(0, int(n * 0.45)))
        finally:
            reader.close()
        buf = io.BytesIO()
        imageio.imwrite(buf, frame, format="png")
        write_atomic(out / "wrist_poster.png", buf.getvalue())
        poster = "wrist_poster.png"
    except (OSError, ValueError, RuntimeError):  # the video stands without its poster frame
        poster = None
    return "wrist.mp4", poster, None


def wrist_video(rep, inputs: DemoInputs, skip: bool) -> tuple[str | None, str | None, str | None]:
    """(video name, poster name, why not) of :func:`render`, or none of them when ``skip`` (``--no-video``)."""
    if skip:
        return None, None, "skipped (--no-video)"
    return render(rep, inputs.wrist, inputs.out)


# ------------------------------------------------------------------------------------------------ prose
# Each sentence of the report that states an outcome is written from that outcome.
def joint_limits_phrase(checks_plan: dict, names) -> str:
    """Whether every joint stayed inside its speed and acceleration limits, naming the ones that did not."""
    over = []
    for kind in ("velocity", "acceleration"):
        peaks = np.asarray(checks_plan[f"peak_joint_{kind}"], float)
        limits = np.asarray(checks_plan["limits"][f"max_joint_{kind}"], float)
        over += [f"{names[k]} {'speed' if kind == 'velocity' else 'acceleration'} {peaks[k]:.3g} of {limits[k]:g}"
                 for k in np.flatnonzero(peaks > limits * (1 + LIMIT_SLACK))]
    return ("every joint inside its speed and acceleration limits" if not over
            else "over a joint limit: " + ", ".join(over))


def rest_phrase(checks_plan: dict) -> str:
    w0, w1 = checks_plan["start_end_angular_velocity"]
    return ("It starts and ends at rest" if max(w0, w1) <= 1e-6
            else f"It does not start and end at rest (|ω| {w0:.3g} and {w1:.3g} rad/s)")


def stream_phrase(stream: dict) -> str:
    """How the emulated stream ended: all goals without a stop, or where and why it stopped."""
    sent = f"{stream['samples_sent']}/{stream['samples_total']} goals at {stream['achieved_rate']:.1f} Hz"
    if stream.get("stop_reason") is None:
        return f"{sent} without a stop"
    return f"{sent}, then stopped: {stream['stop_reason']}"


def tracking_phrase(report) -> str:
    """The simulated tracking against its threshold, pass or fail."""
    threshold = report.limits["max_orientation_error_deg"]
    verb = "follows it within" if report.passed else "does not pass: it strays up to"
    text = (f"the simulated wrist {verb} {report.peak_orientation_error_deg:.3f}° "
            f"(RMS {report.rms_orientation_error_deg:.3f}°, threshold {threshold:g}°)")
    if not report.passed:
        text += " — " + "; ".join(report.reasons)
    return text


def largest_turn_phrase(quats) -> str:
    from trajgen.geometry.quaternion import rotation_angle

    turns = np.degrees(rotation_angle(quats[:-1], quats[1:]))
    k = int(np.argmax(turns))
    return f"Its largest turn between two waypoints is {turns[k]:.0f}° (waypoints {k} → {k + 1})"


def timed_variant_phrase(wp, timed_traj, rep_timed) -> str:
    stops = "it no longer stops at the held waypoint, so " if wp.dwell else ""
    outcome = ("it passes in simulation" if rep_timed.passed else
               "it fails in simulation (" + "; ".join(rep_timed.reasons) + ")")
    return (f"{stops}with the times fixed its peak |ω| is {np.linalg.norm(timed_traj.omega, axis=1).max():.3f} "
            f"rad/s; {outcome} (max error {rep_timed.peak_orientation_error_deg:.3f}°)")


def paper_phrase(p: dict) -> str:
    table = (f"Table 1 reproduced to {p['table1_max_diff']:.1e} (tolerance {p['tolerance']:g})"
             if p["table1_max_diff"] <= p["tolerance"] else
             f"Table 1 NOT reproduced: largest difference {p['table1_max_diff']:.1e} (tolerance {p['tolerance']:g})")
    failure = p["c2_example2_failure"]
    example2 = ("Example 2: the G² spline exists; the C² spline of [20] does not — <code>" + failure + "</code>"
                if failure else "Example 2: the C² spline of [20] was constructed, unlike in the paper")
    return f"{table}. {example2}."


# ------------------------------------------------------------------------------------------------ checks
def bounded_summary(row, traj) -> str:
    """One line on the bounded variant: its bound, the deviation it used, its duration against the sent plan's."""
    if row.get("status") != "ok":
        return row.get("status", "not run")
    verdict = "passes" if row["passed"] else "fails: " + "; ".join(row.get("reasons") or [])[:120]
    return (f"max_deviation {np.degrees(row['limits']['max_deviation']):g}°: within it of the geodesic polygon, "
            f"{np.degrees(row['peak_deviation']):.3g}° used at most, {row['duration']:.2f} s against hermite5's "
            f"{traj.duration:.2f} s; {verdict} on the simulated wrist")


def stream_check_detail(stream: dict) -> str:
    """The stream check's detail: why the stream stopped, that the servos did not follow, or what was sent."""
    if stream["stop_reason"]:
        return stream["stop_reason"]
    if not stream["following_ok"]:
        return (f"the emulated servos did not follow: RMS read-back error "
                f"{np.degrees(stream['rms_tracking_error'] or np.nan):.2f}° > "
                f"{np.degrees(stream['following_bound']):.2f}°")
    retried = f" (attempt {stream['attempts']}: the first stopped on a host overrun)" if stream["attempts"] > 1 else ""
    return (f"{stream['samples_sent']}/{stream['samples_total']} goals at {stream['achieved_rate']:.1f} Hz, "
            f"{stream['late_cycles']} late, {stream['skipped_cycles']} skipped" + retried)


#: a comparison row's status for a method that does not apply to the waypoints (bounded on timed waypoints)
NOT_APPLICABLE = "not applicable"


def applicable(row: dict) -> bool:
    """False when the comparison row says its method does not apply to these waypoints."""
    return not str(row.get("status", "")).startswith(NOT_APPLICABLE)


def check_label(ok: bool | None) -> str:
    """PASS, FAIL, or N/A for a check that does not apply (``ok`` None)."""
    return "N/A" if ok is None else "PASS" if ok else "FAIL"


def checks_passed(checks) -> bool:
    """Every check that applies passes (one that does not apply, ``ok`` None, is no failure)."""
    return all(ok is not False for _, ok, _ in checks)


def checks_count(checks) -> str:
    """``5/6 checks``, or ``5/5 checks, 1 not applicable``: those that pass of those that apply."""
    applied = [ok for _, ok, _ in checks if ok is not None]
    text = f"{sum(applied)}/{len(applied)} checks"
    skipped = len(checks) - len(applied)
    return text + (f", {skipped} not applicable" if skipped else "")


def demo_checks(inputs: DemoInputs, plan: DemoPlan, rep, rep_timed, stream: dict, comparison: dict) -> list:
    """The demo's checks, in order, as (name, passed, detail): plan, simulate, timed, stream, compare, bounded;
    passed is None for a check that does not apply (bounded, on waypoints with times: max_deviation plans from
    limits)."""
    checks_plan, timed_traj = plan.checks, plan.timed_traj
    rows = {r["method"]: r for r in comparison["methods"]}
    bounded = rows.get("bounded", {})
    return [
        ("plan", checks_plan["passed"], "; ".join(checks_plan["reasons"]) or
         f"peak |ω| {checks_plan['peak_angular_velocity']:.3f} rad/s, |α| "
         f"{checks_plan['peak_angular_acceleration']:.3f} rad/s², "
         f"{joint_limits_phrase(checks_plan, inputs.wrist.joint_names)}, rest to rest"),
        ("simulate", bool(rep.passed), "; ".join(rep.reasons) or
         f"max error {rep.peak_orientation_error_deg:.3f}° (RMS {rep.rms_orientation_error_deg:.3f}°), "
         f"peak torque {rep.peak_torque_overall:.3f} N·m"),
        ("timed", bool(rep_timed.passed), "; ".join(rep_timed.reasons) or
         f"timed variant ({len(plan.timed_times)} waypoints, {timed_traj.duration:.2f} s): simulated max error "
         f"{rep_timed.peak_orientation_error_deg:.3f}°, peak |ω| {np.linalg.norm(timed_traj.omega, axis=1).max():.3f} rad/s"),
        ("stream", stream["stop_reason"] is None and stream["following_ok"], stream_check_detail(stream)),
        ("compare", bool(rows.get("hermite5", {}).get("passed")), "hermite5 " +
         ("passes" if rows.get("hermite5", {}).get("passed") else "fails") + " on the simulated wrist"),
        ("bounded", bool(bounded.get("passed")) if applicable(bounded) else None, bounded_summary(bounded, plan.traj)),
    ]


def summary(c) -> str:
    wp, traj, s = c["wp"], c["traj"], c["stream"]
    timing = traj.info.get("timing") or {}
    lines = [f"trajgen demo: {c['config']} — {len(wp.quats)} waypoints, {len(wp.dwell)} dwell(s), "
             + (f"timed from limits: {traj.duration:.2f} s ({timing.get('ratio_to_lower_bound', float('nan')):.2f}× "
                f"the trapezoid bound)" if wp.times is None else f"timed: {traj.duration:.2f} s")
             + f", {len(traj)} samples at {c['rate']:g} Hz"]
    for name, ok, detail in c["checks"]:
        lines.append(f"  {name:<9} {check_label(ok):<4}  {detail}")
    others = []
    for r in c["comparison"]["methods"]:
        if r["method"] == "hermite5":
            continue
        st = ("pass" if r["passed"] else "FAIL") if r["status"] == "ok" else r["status"].split(":")[0]
        others.append(f"{r['method']} {st}")
    lines.append(f"  methods   {', '.join(others)} (details in comparison.json)")
    lines.append(f"  stream    read-back error RMS {np.degrees(s['rms_tracking_error'] or 0):.2f}°, max "
                 f"{np.degrees(s['peak_tracking_error'] or 0):.2f}° (emulated servo lag), "
                 f"{s['velocity_clamps']} velocity clamps")
    lines.append("  video     " + (c["video"] if c["video"] else f"none — {c['why']}"))
    lines.append(f"  report    {c['out'] / 'report.html'}")
    lines.append(f"trajgen demo: {'PASS' if c['passed'] else 'FAIL'} "
                 f"({checks_count(c['checks'])}) in {c['total_time']:.0f} s")
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------------ report
def method_rows(c) -> dict:
    """The comparison's rows by method name."""
    return {r["method"]: r for r in c["comparison"]["methods"]}


def report_header(c) -> str:
    """The verdict line above the sections: the checks' outcome, the inputs, the motion, the demo's run time."""
    from trajgen.app.report import esc, verdict

    traj = c["traj"]
    return (f"<p>{verdict(c['passed'], 'ALL CHECKS PASS' if c['passed'] else 'A CHECK FAILED')} &nbsp; "
            f"waypoints <code>{esc(c['config'])}</code> · shipped wrist <code>{esc(c['wrist'].source)}</code> · "
            f"{len(traj)} samples at {c['rate']:g} Hz · {traj.duration:.2f} s of motion · demo ran in "
            f"{c['total_time']:.0f} s</p>")


def sent_trajectory_paragraph(c) -> str:
    """The sent trajectory's continuity, rest to rest, peaks against the limits and duration against the bound."""
    wp, traj = c["wp"], c["traj"]
    timing = traj.info.get("timing") or {}
    return (
        f"<p>The trajectory sent (trajgen's <b>hermite5</b> plan) is a C² quintic spherical spline: ω and α are "
        f"continuous, so the servos never see an acceleration step (largest change of α between two {c['rate']:g} Hz "
        f"samples {c['checks_plan']['peak_angular_acceleration_step']:.3g} rad/s²). {rest_phrase(c['checks_plan'])}, "
        + ("its timing comes from the limits" if wp.times is None else "its times are the file's")
        + f" — peak |ω| {c['checks_plan']['peak_angular_velocity']:.3f} of "
        f"{wp.limits.get('max_angular_velocity', float('nan')):g} rad/s, peak |α| "
        f"{c['checks_plan']['peak_angular_acceleration']:.3f} of {wp.limits.get('max_angular_acceleration', float('nan')):g} "
        f"rad/s², {joint_limits_phrase(c['checks_plan'], c['wrist'].joint_names)} — and the whole "
        f"{traj.duration:.2f} s motion takes {timing.get('ratio_to_lower_bound', float('nan')):.2f}× the trapezoid "
        "lower bound.</p>")


def simulation_paragraph(c) -> str:
    """How the sent trajectory did in MuJoCo and on the emulated servo bus."""
    rep = c["rep"]
    return (f"<p>In MuJoCo {tracking_phrase(rep)}, with peak "
            f"torque {rep.peak_torque_overall:.3f} N·m of {rep.limits['max_torque']:g} N·m, staying "
            f"{rep.least_singularity_distance_deg:.1f}° from the pitch singularity. On the emulated servo bus it ran "
            f"{stream_phrase(c['stream'])}.</p>")


def slerp_phrase(metrics: dict, row: dict) -> str:
    """Slerp's velocity jumps at the waypoints, and its outcome in simulation."""
    return (f"Slerp is only C⁰ in velocity: each waypoint is a velocity jump (peak sampled |α| "
            f"{metrics['peak_angular_acceleration']:.3g} rad/s²), and in simulation it "
            + ("passes" if row.get('passed') else "fails: " + "; ".join(row.get('reasons') or [])[:160]))


def rotation_spline_phrase(metrics: dict, row: dict, lim) -> str:
    """RotationSpline's tracking, its speed at the ends, and which limits its peaks break."""
    broken = []
    if lim and metrics["peak_angular_velocity"] > lim[0] * (1 + 1e-3):
        broken.append(f"|ω| {metrics['peak_angular_velocity']:.3f} of {lim[0]:g} rad/s")
    if lim and metrics["peak_angular_acceleration"] > lim[1] * (1 + 1e-3):
        broken.append(f"|α| {metrics['peak_angular_acceleration']:.3g} of {lim[1]:g} rad/s²")
    if not metrics.get("joint_limits_respected"):
        broken.append("a joint's speed or acceleration limit")
    lim_txt = ("its peaks happen to stay inside the limits here, but nothing enforces them" if not broken
               else "its peaks break the limits (" + ", ".join(broken) + ")")
    return (f"scipy's RotationSpline is C² and tracks about as well (max error "
            f"{row.get('peak_orientation_error_deg', float('nan')):.3f}°), but it neither starts nor ends "
            f"at rest (|ω| = {metrics['start_angular_velocity']:.3f} rad/s at t = 0 and "
            f"{metrics['end_angular_velocity']:.3f} rad/s at the end: velocity steps when the wrist starts from and returns to rest), and {lim_txt}")


def paper_recursion_phrase(row: dict, metrics: dict | None, n: int) -> str | None:
    """What the paper's G² recursion gives on the ``n`` waypoints: unreachable, unusable, or finite but only G²;
    ``None`` when it ran but has no metrics."""
    from trajgen.app.report import esc

    status = row.get("status", "")
    if status.startswith("unreachable"):
        return (f"the paper's G² recursion gives a curve on these {n} waypoints that the wrist cannot "
                "follow (" + esc(status[:200]) + ")")
    if status != "ok":
        return (f"the paper's G² recursion does not give a usable trajectory on these {n} waypoints ("
                + esc(status[:200]) + ") — the recursion grows its control legs segment by segment")
    if metrics is not None:
        return (f"the paper's G² recursion is finite here (peak |α| {metrics['peak_angular_acceleration']:.3g} rad/s²) "
                "but only G², not C² in time")
    return None


def alternatives_paragraph(c) -> str:
    """Slerp, RotationSpline and the paper's recursion on the same waypoint times; empty when none has a word."""
    m, rows = c["metrics"], method_rows(c)
    alt = []
    if m.get("slerp"):
        alt.append(slerp_phrase(m["slerp"], rows["slerp"]))
    if m.get("rotation_spline"):
        alt.append(rotation_spline_phrase(m["rotation_spline"], rows["rotation_spline"], c["lim"]))
    paper = paper_recursion_phrase(rows.get("paper", {}), m.get("paper"), len(c["wp"].quats))
    if paper is not None:
        alt.append(paper)
    return "<p>The alternatives, on the same waypoint times: " + "; ".join(alt) + ".</p>" if alt else ""


def why_section(c) -> tuple[str, str]:
    """Why this trajectory is the one to send: its own properties, its simulation and stream, the alternatives."""
    paragraphs = [sent_trajectory_paragraph(c), simulation_paragraph(c), alternatives_paragraph(c)]
    return ("Why this trajectory is the one to send",
            '<div class="why">' + "\n".join(p for p in paragraphs if p) + "</div>")


def checks_section(c) -> tuple[str, str]:
    """The checks' table: name, verdict, detail."""
    from trajgen.app.report import table, verdict

    return ("Checks", table(["check", "result", "detail"],
                            [[n, verdict(ok, None if ok is not None else NOT_APPLICABLE), d] for n, ok, d in c["checks"]]))


def motion_section(c) -> tuple[str, str]:
    """The waypoints, how they were timed, the timed variant, the waypoint table and the sphere figure."""
    from trajgen.app.report import figure, table

    wp = c["wp"]
    wrows = [[i, lab, f"{wp.dwell[i]:g} s" if i in wp.dwell else ""]
             for i, lab in enumerate(wp.labels or range(len(wp.quats)))]
    return ("The motion", (
        f"<p>{len(wp.quats)} waypoints of the shipped yaw–pitch–roll wrist, untimed: trajgen chose the waypoint times "
        f"from the tool limits (|ω| ≤ {wp.limits.get('max_angular_velocity', float('nan')):g} rad/s, |α| ≤ "
        f"{wp.limits.get('max_angular_acceleration', float('nan')):g} rad/s²) and the servo limits, with the dwell held in "
        f"place. {largest_turn_phrase(wp.quats)}. The timed variant (<a href=\"demo_timed.yaml\">demo_timed.yaml</a>, "
        "the same times with the hold removed, stretched uniformly until the limits hold) goes through the timed "
        f"path of the planner: {timed_variant_phrase(wp, c['timed_traj'], c['rep_timed'])}.</p>"
        + table(["#", "label", "dwell"], wrows)
        + figure(c["out"], "sphere.png", "(a) The tool's pointing axis (body x, blue) and its z axis (orange, the roll) "
                 "on the unit sphere, with the waypoints (numbered) and the control polygon of each quintic "
                 "spherical Bézier segment of the sent trajectory (dashed; the planner adds knots on the curve where "
                 "a step is long, so there are more segments than waypoints; S³ control points mapped to S² "
                 "through the x axis).")))


def method_row(name: str, rows: dict, metrics: dict) -> list:
    """One row of the methods table: the method's peaks and verdicts, or dashes and why it did not run."""
    from trajgen.app.report import verdict

    r = rows.get(name, {})
    mm = metrics.get(name, {})
    if r.get("status") != "ok":
        return [name, "—", "—", "—", "—", "—", "—", "—", "—",
                verdict(False if applicable(r) else None, (r.get("status") or "not run").split(":")[0]),
                r.get("status", "")[:220]]
    return [name, f"{mm['peak_angular_velocity']:.3f}", f"{mm['peak_angular_acceleration']:.3g}",
            f"{mm['start_angular_velocity']:.3f}", f"{mm['peak_angular_acceleration_step']:.3g}",
            f"{mm.get('peak_joint_velocity', float('nan')):.3f}",
            "yes" if mm.get("joint_limits_respected") and mm.get("tool_limits_respected", True) else "no",
            f"{r['peak_orientation_error_deg']:.3f}", f"{r['peak_torque']:.3f}", verdict(bool(r["passed"])),
            "; ".join(r.get("reasons") or [])[:220]]


def methods_section(c) -> tuple[str, str]:
    """The five methods side by side, the bounded variant explained, and their speed and acceleration profiles."""
    from trajgen.app.report import esc, figure, table

    rows = method_rows(c)
    methods = ("hermite5", "paper", "rotation_spline", "slerp", "bounded")
    comp = table(["method", "peak |ω| rad/s", "peak |α| rad/s²", "|ω(0)| rad/s", "max α step rad/s²",
                  "peak joint speed rad/s", "limits respected", "sim max err °", "sim peak τ N·m", "sim", "notes"],
                 [method_row(n, rows, c["metrics"]) for n in methods], numeric=range(1, 9))
    bounded = next((ok_detail for name, _, ok_detail in c["checks"] if name == "bounded"), "")
    comp += (f"<p><b>bounded</b> is the same tour with <code>max_deviation</code>: the path follows the geodesics "
             f"between the waypoints and blends each corner inside a zone, never farther than the bound from the "
             f"geodesic polygon ({esc(bounded)}). See docs/bounded.md.</p>")
    return ("Five ways to plan the same waypoints", comp + figure(
        c["out"], "profiles.png", "(b) |ω| and |α| of each method's command: the waypoints timed from the limits, dwell included, by "
        "trajgen and the same waypoint times for the others (dotted red: the limits; grey: waypoint times). "
        "Slerp's |α| is an impulse at every waypoint (clipped; peak in the legend)."))


def tracking_section(c) -> tuple[str, str]:
    """Commanded against simulated joints (tracking.png) and the emulated bus's goals and read-back (stream.png)."""
    from trajgen.app.report import figure

    out, s = c["out"], c["stream"]
    return ("Commanded vs simulated", figure(
        out, "tracking.png", "(c) MuJoCo: commanded (solid) and simulated (dashed) joint angles, orientation error "
        "with its threshold, joint torques.") + figure(
        out, "stream.png", "Emulated Dynamixel bus: goals sent and positions read back each cycle "
        f"({s['achieved_rate']:.1f} Hz, {s['late_cycles']} late cycles, max lateness {s['peak_lateness_ms']:.2f} ms; "
        "the read-back lags by the emulated servo's time constant)."))


def wrist_section(c) -> tuple[str, str]:
    """The wrist video with its poster frame, or why there is none."""
    from trajgen.app.report import video

    return ("The wrist", video(c["out"], c["video"], c["poster"],
                               "(d) The simulated wrist running the trajectory (MuJoCo, offscreen)", c["why"]))


def paper_section(c) -> tuple[str, str]:
    """The paper's examples recomputed: the Table 1 and Example 2 outcomes and three of its figures."""
    from trajgen.app.report import esc, figure

    out, p = c["out"], c["paper"]
    return ("The paper's examples", (
        f"<p>Luo &amp; Wang's examples recomputed: {paper_phrase({**p, 'c2_example2_failure': esc(p['c2_example2_failure'] or '')})} "
        "Run <code>trajgen paper</code> for the full tables.</p><div class=\"grid\">"
        + figure(out, "fig1_example1_g2.png", "Example 1, G² (cf. Figure 1)")
        + figure(out, "fig2_example1_c2.png", "Example 1, C² of [20] (cf. Figure 2)")
        + figure(out, "fig4_example2_g2.png", "Example 2, G² (cf. Figure 4)") + "</div>"))


def files_section(c) -> tuple[str, str]:
    """Links to the files written, the commands that reproduce them, and the stage times."""
    from trajgen.app.report import esc

    out, s = c["out"], c["stream"]
    files = [f for f in ("trajectory.csv", "trajectory_timed.csv", "demo_timed.yaml", "plan.json",
                         "verification.json", "stream_log.csv", "stream.json", "comparison.json", "wrist.mp4")
             if (out / f).is_file()]
    st = ", ".join(f"{k} {v:.1f} s" for k, v in c["stage_times"].items())
    return ("Files and reproduction", (
        "<p>" + " · ".join(f'<a href="{esc(f)}">{esc(f)}</a>' for f in files) + "</p>"
        f"<pre>trajgen plan {esc(c['config'])} --rate {c['rate']:g} -o trajectory.csv\n"
        "trajgen verify trajectory.csv --json verification.json --figure tracking.png\n"
        "trajgen stream trajectory.csv --emulate --log stream_log.csv --json stream.json\n"
        f"trajgen compare {esc(c['config'])} --rate {c['rate']:g} --json comparison.json</pre>"
        f"<p>Stage times: {esc(st)}. Stream rate {s['rate']:g} Hz (the trajectory's own).</p>"))


def write_demo_report(c) -> None:
    """report.html in ``c["out"]``: the verdict, then why this trajectory, the checks, the motion, the methods,
    tracking and stream, the video, the paper's examples, and the files."""
    from trajgen.app.report import write_report

    sections = [why_section(c), checks_section(c), motion_section(c), methods_section(c), tracking_section(c),
                wrist_section(c), paper_section(c), files_section(c)]
    write_report(c["out"] / "report.html", "trajgen demo report", sections, header_html=report_header(c))


# ------------------------------------------------------------------------------------------------ run
@contextlib.contextmanager
def timed_stage(stage_times: dict, name: str):
    """Record the wall time of the ``with`` block, in seconds, as ``stage_times[name]`` (not when it raises)."""
    t0 = time.perf_counter()
    yield
    stage_times[name] = time.perf_counter() - t0


def run(args) -> int:
    """The demo on ``args`` (``--config``, ``--out``, ``--no-video``): every stage, the report and the summary
    printed; 0 when every check passes, else 1. The files are written into a temporary folder beside ``--out``
    that becomes ``--out`` at the end (:func:`trajgen.io.files.building_folder`): a run that fails or is
    interrupted leaves no partial output folder."""
    require_all(("mujoco", "dynamixel_sdk", "matplotlib"), "trajgen demo")
    from trajgen.io.files import building_folder

    wall0 = time.perf_counter()
    stage_times = {}
    # validate everything and plan before writing anything
    inputs = demo_inputs(args)
    with timed_stage(stage_times, "plan"):
        plan = demo_plan(inputs)
    with building_folder(inputs.out) as staging:
        ctx = run_stages(dataclasses.replace(inputs, out=staging), plan, args.no_video, stage_times, wall0)
    ctx["out"] = inputs.out
    print(summary(ctx))
    return 0 if ctx["passed"] else 1


def run_stages(inputs: DemoInputs, plan: DemoPlan, no_video: bool, stage_times: dict, wall0: float) -> dict:
    """Every stage after planning, writing into ``inputs.out``, then report.html; returns the report's context."""
    write_plan_files(inputs, plan)
    with timed_stage(stage_times, "verify"):
        rep, rep_timed = verification(inputs, plan)
    with timed_stage(stage_times, "stream"):
        stream = stream_report(inputs, plan.traj)
    with timed_stage(stage_times, "compare"):
        comparison, metrics, lim = method_comparison(inputs)
    with timed_stage(stage_times, "figures"):
        demo_sphere(inputs.out, plan.traj, plan.traj.spline.spline, plan.timed_quats, plan.timed_labels)
        paper = paper_figures(inputs.out)
    with timed_stage(stage_times, "video"):
        video, poster, why = wrist_video(rep, inputs, no_video)

    checks = demo_checks(inputs, plan, rep, rep_timed, stream, comparison)
    passed = checks_passed(checks)
    total = time.perf_counter() - wall0
    ctx = dict(wp=inputs.wp, traj=plan.traj, rep=rep, stream=stream, comparison=comparison, metrics=metrics,
               checks=checks, checks_plan=plan.checks, passed=passed, video=video, poster=poster, why=why,
               paper=paper, rep_timed=rep_timed, timed_traj=plan.timed_traj, stage_times=stage_times,
               total_time=total, lim=lim, rate=inputs.rate, out=inputs.out, wrist=inputs.wrist, config=inputs.config)
    write_demo_report(ctx)
    return ctx
