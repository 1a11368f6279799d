"""``trajgen stream``: send a trajectory to the Dynamixel servos (or to emulated ones on a pty).

Exit codes: 0 clean run, 1 stopped by a fault (stop policy applied, log and JSON kept), 130 stopped by
Ctrl-C (same safe stop), 2 bad input (an InputError; cli.py prints its one line, nothing moves).
"""

from __future__ import annotations

import sys
from pathlib import Path

from drivers.bus import DynamixelBus
from drivers.config import check_joint_names, load_servos
from drivers.emulator import FAULT_KINDS, Emulator
from drivers.streamer import Streamer
from trajgen import Trajectory
from trajgen.errors import InputError
from trajgen.io import write_atomic


def parse_fault(text: str) -> tuple[str, float]:
    """``'KIND@SECONDS'`` -> (kind, seconds after the first goal reaches the emulator)."""
    kind, sep, when = text.partition("@")
    try:
        at = float(when) if sep else float("nan")
    except ValueError:
        at = float("nan")
    if kind not in FAULT_KINDS or not at >= 0:
        raise InputError(f"--fault {text!r}: expected KIND@SECONDS with KIND one of {', '.join(FAULT_KINDS)} "
                         f"and SECONDS >= 0, e.g. silence@0.5")
    return kind, at


def _check_output(path, what: str) -> None:
    if path is not None and not Path(path).resolve().parent.is_dir():
        raise InputError(f"{what} {path}: folder {Path(path).parent} does not exist; create it first")


def _joint_angles(args, traj: Trajectory, cfg):
    """(N, k) joint angles: the trajectory's own, or from the wrist's inverse kinematics."""
    from trajgen.io.configs import config_path

    if traj.has_joints and args.wrist is None:
        return traj.joints
    from trajgen.robot.kinematics import annotate  # written by the wrist work; imported only when needed
    from trajgen.robot.wrist import load_wrist

    wrist = load_wrist(args.wrist or config_path("wrist.yaml"))
    names = getattr(wrist, "joint_names", None)
    if names is not None:
        check_joint_names(cfg, names)
    if traj.has_joints:
        return traj.joints
    out = annotate(traj, wrist)
    joints = out.joints if isinstance(out, Trajectory) else out
    if joints is None:
        raise InputError(f"{args.trajectory}: the wrist gave no joint angles for this trajectory")
    return joints


def _progress_printer():
    if not sys.stderr.isatty():
        return None

    def show(k, total, report):
        print(f"\rstream: cycle {k + 1}/{total}", end="", file=sys.stderr, flush=True)
    return show


def run(args) -> int:
    from trajgen.io.configs import config_path

    if args.fault and not args.emulate:
        raise InputError("--fault injects faults into the emulator only; add --emulate or drop --fault")
    faults = [parse_fault(f) for f in args.fault]
    if not 0 < args.speed_scale <= 1:
        raise InputError(f"--speed-scale must be in (0, 1] (found {args.speed_scale}); e.g. 0.25 for quarter speed")
    _check_output(args.log, "--log")
    _check_output(args.json, "--json")
    cfg = load_servos(args.servos or config_path("servos.yaml"))
    traj = Trajectory.load(args.trajectory)
    joints = _joint_angles(args, traj, cfg)
    if joints.shape[1] != len(cfg.joints):
        raise InputError(f"{args.trajectory}: {joints.shape[1]} joint columns but {len(cfg.joints)} servos in "
                         f"{cfg.source}; plan the trajectory for this wrist")

    emu = None
    try:
        if args.emulate:
            emu = Emulator(cfg.ids, model_number=cfg.joints[0].model_number,
                           initial_positions={j.id: j.zero_offset_ticks for j in cfg.joints})
            for kind, at in faults:
                emu.schedule(kind, at)
            port = emu.port_name
        else:
            port = args.port or cfg.port
        bus = DynamixelBus(port, cfg.baud, cfg.joints, retries=cfg.comm_retries).open()
        try:
            bus.ping_check()
            show = _progress_printer()
            streamer = Streamer(bus, cfg, progress=show)
            report = streamer.run(joints, traj.t, speed_scale=args.speed_scale, log_path=args.log,
                                  dry_run=args.dry_run)
            if show is not None:
                print(file=sys.stderr)
        finally:
            bus.close()
    finally:
        if emu is not None:
            emu.close()

    if args.json:
        write_atomic(args.json, report.to_json() + "\n")
    where = "emulator" if args.emulate else port
    if args.dry_run:
        print(f"trajgen stream: dry run on {where}: would send {report.approach_samples} approach goals "
              f"({report.approach_duration_s:.2f} s) and {report.samples_total} trajectory goals at "
              f"{cfg.rate_hz:g} Hz; {report.position_clamps} position / {report.velocity_clamps} velocity clamps; "
              f"goal ranges (ticks) {report.goal_range_ticks}")
        return 0
    line = (f"trajgen stream: {report.samples_sent}/{report.samples_total} samples to {where} at "
            f"{report.achieved_rate_hz:.1f} Hz, {report.late_cycles} late cycles, max lateness "
            f"{report.max_lateness_ms:.2f} ms")
    if report.stop_reason is None:
        print(line)
        return 0
    print(f"{line}; STOPPED: {report.stop_reason}; {report.stop_action}", file=sys.stderr)
    return 130 if report.stop_kind == "interrupted" else 1
