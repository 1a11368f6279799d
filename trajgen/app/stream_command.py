"""``trajgen stream``: send a trajectory to the Dynamixel servos (or to emulated ones on a pty).

Nothing moves before every check has passed: the output paths first (``--log`` a ``.csv``, ``--json`` a
``.json``, each writable and neither an input — the trajectory, ``--servos``, ``--wrist``, ``--model``,
``--port`` — nor the other output, :func:`trajgen.app.output_paths.check_distinct`), configs valid, the
trajectory's joints (named in its CSV header) those the servos drive, its stream plan within the bus budget,
the joint limits and this machine's memory (:func:`drivers.prepare.prepare`), every ``--fault`` within the
motion, then, on the bus, the servos answering with the expected model numbers and their present positions
inside the limits (:class:`drivers.streamer.Streamer`).
With ``--model XML --joints A,B,C --site S [--keyframe K]`` the wrist is that of a user's MuJoCo model, as for
``plan`` and ``verify`` (planning limits from ``--wrist``): the servos drive the model's joints.

With ``--follow SOURCE`` live targets replace the trajectory (:mod:`drivers.follow`): the same checks before
motion (output paths, configs, the bus budget at the control rate, the emulator started, the source opened —
a UDP port bound, the standard-input reader started — then the servos), the same safety net, stop policy,
log and report, plus the targets' counts and latency. The emulator is a forked process, so it starts before
the reader thread, which reads standard input's descriptor and never takes the buffered stream's lock
(:class:`drivers.targets.StdinSource`): a fork while a thread blocks in a buffered read copies that lock
held, and the child, which closes its standard input first, would wait on it for ever; the interpreter's
exit after an ``{"end": true}`` with the pipe still open, which closes standard input too, would abort.

Exit codes: 0 clean run, 1 stopped by a fault (stop policy applied, log and JSON kept; also a fault while
checking the servos, with nothing sent), 130 stopped by Ctrl-C once the servos are being configured (the
same safe stop, log and JSON kept; a Ctrl-C before that, during the checks, sends nothing and writes
nothing: ``trajgen stream: interrupted``), 2 bad input (an InputError; cli.py prints its one line, nothing
moves, nothing is written).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from drivers.bus import DynamixelBus
from drivers.config import MAX_RATE_HZ, load_servos
from drivers.emulator import FAULT_KINDS, Emulator
from drivers.prepare import prepare
from drivers.streamer import Streamer, approach_goals
from trajgen import Trajectory
from trajgen.app.model_wrist import model_options
from trajgen.app.output_paths import check_distinct
from trajgen.errors import InputError
from trajgen.io import check_writable, config_path, write_atomic
from trajgen.splines.orientation_spline import check_memory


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
    if not math.isfinite(at):
        raise InputError(f"--fault {text!r}: SECONDS must be a finite time after the first goal, e.g. {kind}@0.5")
    return kind, at


def check_fault_times(faults, ready, cfg) -> None:
    """Every fault starts within the motion: at most the approach (from where the emulator's servos start)
    plus the trajectory after the first goal; a later one would never fire, and is refused."""
    if not faults:
        return
    plan = ready.plan
    n_app = len(approach_goals(plan, _emulator_start(cfg), cfg, ready.limits))
    approach, end = n_app / plan.rate, (n_app + len(plan) - 1) / plan.rate
    lasts = f"{end:.4g} s" + (f": a {approach:.4g} s approach, then the trajectory" if n_app else "")
    for kind, at in faults:
        if at > end:
            fault = f"{kind}@{at:g}"
            raise InputError(f"--fault {fault!r} would start {at:g} s after the first goal, after the motion has "
                             f"ended (it lasts {lasts}), so it would never fire; give a time from 0 to "
                             f"{math.floor(end * 1000) / 1000:g} s")


def _check_options(args) -> list[tuple[str, float]]:
    follow = getattr(args, "follow", None)
    if (args.trajectory is None) == (follow is None):
        raise InputError("trajgen stream needs a trajectory file or --follow SOURCE (one of them)")
    if follow is None:
        given = [o for o, v in (("--allow", args.allow), ("--max-angular-velocity", args.max_angular_velocity),
                                ("--max-angular-acceleration", args.max_angular_acceleration),
                                ("--max-angular-jerk", args.max_angular_jerk)) if v]
        if given or args.idle != 0.5:
            raise InputError(f"{(given or ['--idle'])[0]} applies to --follow only; drop it or add --follow SOURCE")
    else:
        if args.speed_scale != 1 or args.dry_run:
            raise InputError("--follow takes no --speed-scale or --dry-run: the targets set the motion")
        if args.allow and not follow.startswith("udp://"):
            raise InputError("--allow applies to a UDP --follow source only")
        if not args.idle > 0:
            raise InputError(f"--idle must be > 0 s (found {args.idle:g})")
        for name in ("max_angular_velocity", "max_angular_acceleration", "max_angular_jerk"):
            v = getattr(args, name)
            if v is not None and not (v > 0 and v < float("inf")):
                raise InputError(f"--{name.replace('_', '-')} must be a positive number (found {v:g})")
    if args.fault and not args.emulate:
        raise InputError("--fault injects faults into the emulator only; add --emulate or drop --fault")
    faults = [parse_fault(f) for f in args.fault]
    if args.dry_run and (args.fault or args.log):
        raise InputError(f"--dry-run sends no goals, so {'--fault' if args.fault else '--log'} would do nothing; "
                         f"drop one of them")
    if not 0 < args.speed_scale <= 1:
        raise InputError(f"--speed-scale must be in (0, 1] (found {args.speed_scale:g}); e.g. 0.25 for quarter speed")
    if args.rate is not None and not 0 < args.rate <= MAX_RATE_HZ:
        raise InputError(f"--rate must be in (0, {MAX_RATE_HZ:g}] Hz (found {args.rate:g})")
    return faults


def _check_outputs(args) -> None:
    """The output paths, before any work: ``--log`` a ``.csv`` and ``--json`` a ``.json`` file that can be
    written, neither of them one of the inputs nor the other's file."""
    if args.log is not None:
        check_writable(args.log, "--log", (".csv",))
    if args.json is not None:
        check_writable(args.json, "--json", (".json",))
    inputs = [("the trajectory to stream", args.trajectory),
              ("the servo config (--servos)", args.servos or config_path("servos.yaml")),
              ("the wrist config (--wrist)", args.wrist or config_path("wrist.yaml")),
              ("the MuJoCo model (--model)", getattr(args, "model", None)),
              ("the servo port (--port)", None if args.emulate else args.port)]
    check_distinct([("--log", args.log), ("--json", args.json)], inputs)


def _progress_printer():
    if not sys.stderr.isatty():
        return None

    def show(k, total, report):
        print(f"\rstream: cycle {k + 1}/{total}", end="", file=sys.stderr, flush=True)
    return show


def _summary(report, where: str) -> str:
    how = (f"resampled from {report.source_rate:g} Hz" if report.resampled else "the trajectory's own samples")
    if report.speed_scale != 1:
        how += f", speed scale {report.speed_scale:g}"
    if report.dry_run:
        return (f"trajgen stream: dry run on {where}: would send {report.approach_samples} approach goals "
                f"({report.approach_duration:.2f} s) and {report.samples_total} trajectory goals at "
                f"{report.rate:g} Hz ({how}); within the limits ({', '.join(report.limits_checked)}); "
                f"goal ranges (ticks) {report.goal_range_ticks}")
    return (f"trajgen stream: {report.samples_sent}/{report.samples_total} samples to {where} at {report.rate:g} Hz "
            f"({how}; achieved {report.achieved_rate:.1f} Hz), {report.skipped_cycles} skipped, "
            f"{report.late_cycles} late cycles, max lateness {report.peak_lateness_ms:.2f} ms, "
            f"{report.position_clamps + report.velocity_clamps} clamps")


def _follow_summary(report, where: str) -> str:
    lat = ("" if report.peak_target_latency_ms is None else
           f", target-to-goal latency mean {report.mean_target_latency_ms:.2f} ms, peak "
           f"{report.peak_target_latency_ms:.2f} ms")
    return (f"trajgen stream --follow: {report.targets_received} targets ({report.targets_rejected} rejected, "
            f"{report.senders_rejected} from other senders) to {where}, {report.samples_sent} cycles"
            f"{lat}, {report.late_cycles} late cycles, {report.position_clamps + report.velocity_clamps} clamps")


def _run_follow(args, faults) -> int:
    from drivers.bus_budget import check_rate
    from drivers.config import check_joint_names
    from drivers.follow import Follower, default_limits
    from drivers.limits import joint_limits
    from drivers.targets import open_source
    from trajgen.online import OnlineGenerator
    from trajgen.robot.wrist import load_wrist

    _check_outputs(args)
    cfg = load_servos(args.servos or config_path("servos.yaml"))
    wrist = load_wrist(args.wrist or config_path("wrist.yaml"))
    model = model_options(args)
    if model:
        from trajgen.app.model_wrist import model_wrist

        wrist = model_wrist(model, wrist)[1]
    check_joint_names(cfg, wrist.joint_names)
    rate = args.rate if args.rate is not None else cfg.rate
    if rate is None:
        raise InputError("--follow needs a control rate: give --rate HZ or set rate in the servo config")
    check_rate(cfg, rate)
    limits = joint_limits(cfg, wrist)
    v, a, j = default_limits(limits, cfg)
    gen = OnlineGenerator(rate, max_angular_velocity=args.max_angular_velocity or v,
                          max_angular_acceleration=args.max_angular_acceleration or a,
                          max_angular_jerk=args.max_angular_jerk or j, wrist=wrist)
    source = open_source(args.follow, args.allow)
    emu = None
    try:
        emu, port = _port(args, cfg, faults)        # forks: before the stdin reader thread starts (module doc)
        source.open()
        bus = DynamixelBus(port, cfg.baud, cfg.joints, retries=cfg.comm_retries).open()
        try:
            bus.ping_check()
            report = Follower(bus, cfg, limits).run_follow(gen, source, rate=rate, log_path=args.log,
                                                           idle_s=args.idle)
        finally:
            bus.close()
    finally:
        source.close()
        if emu is not None:
            emu.close()
    return _outcome(args, report, _follow_summary(report, "emulator" if args.emulate else port))


def run(args) -> int:
    faults = _check_options(args)
    if args.follow is not None:
        return _run_follow(args, faults)
    _check_outputs(args)
    cfg = load_servos(args.servos or config_path("servos.yaml"))
    from trajgen.robot.wrist import load_wrist

    wrist = load_wrist(args.wrist or config_path("wrist.yaml"))
    model = model_options(args)
    if model:
        from trajgen.app.model_wrist import model_wrist

        wrist = model_wrist(model, wrist)[1]
    traj = Trajectory.load(args.trajectory)
    ready = prepare(traj, cfg, wrist, rate=args.rate, speed_scale=args.speed_scale, check_memory=check_memory)
    check_fault_times(faults, ready, cfg)

    emu = None
    try:
        emu, port = _port(args, cfg, faults)
        bus = DynamixelBus(port, cfg.baud, cfg.joints, retries=cfg.comm_retries).open()
        try:
            bus.ping_check()
            show = _progress_printer()
            streamer = Streamer(bus, cfg, ready.limits, progress=show)
            report = streamer.run(ready.plan, log_path=args.log, dry_run=args.dry_run, limits_checked=ready.checked)
            if show is not None:
                print(file=sys.stderr)
        finally:
            bus.close()
    finally:
        if emu is not None:
            emu.close()

    return _outcome(args, report, _summary(report, "emulator" if args.emulate else port))


def _port(args, cfg, faults):
    """The bus's port: under ``--emulate`` a new emulator's (its faults scheduled), else ``--port`` or the
    config's; and the emulator (None for real servos), for the caller to close."""
    if not args.emulate:
        return None, args.port or cfg.port
    emu = Emulator(cfg.ids, model_number=cfg.joints[0].model_number,
                   initial_positions=dict(zip(cfg.ids, _emulator_start(cfg).tolist(), strict=True)))
    for kind, at in faults:
        emu.schedule(kind, at)
    return emu, emu.port_name


def _emulator_start(cfg) -> np.ndarray:
    """Where the emulated servos start (ticks, config order): each joint's zero."""
    return np.array([j.zero_offset_ticks for j in cfg.joints], dtype=np.int64)


def _outcome(args, report, line) -> int:
    """The report written where ``--json`` says, the summary line (on stderr with the stop when the stream
    stopped early) and the exit code: 0, 130 after Ctrl-C, 1 after any other stop."""
    if args.json:
        write_atomic(args.json, report.to_json() + "\n")
    if report.stop_reason is None:
        print(line)
        return 0
    print(f"{line}; STOPPED: {report.stop_reason}; {report.stop_action}", file=sys.stderr)
    return 130 if report.stop_kind == "interrupted" else 1
