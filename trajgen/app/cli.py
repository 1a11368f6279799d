"""The ``trajgen`` command line: plan, verify, stream, compare, paper, demo.

Each subcommand's implementation is imported only when that subcommand runs, so ``trajgen plan`` never
loads MuJoCo or the Dynamixel SDK. The exit codes are the same for every command:

* 2 — bad input: a :class:`~trajgen.errors.TrajgenError` (raised by trajgen, ``sim`` or ``drivers``) is
  printed as one line on stderr; every output path is checked before any work, so nothing is written;
* 130 — Ctrl-C (the shell's 128 + SIGINT); SIGTERM and SIGHUP stop a command the same way (the same
  cleanup: no partial output, the servos stopped safely) with the shell's 128 + their number, 143 and 129;
* 141 — stdout was closed by the reader (``trajgen paper | head -3``; the shell's 128 + SIGPIPE): the rest
  of the output is dropped quietly, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading

from trajgen.errors import MissingExtraError, TrajgenError

SHIPPED_WRIST = "configs/wrist.yaml"
SHIPPED_SERVOS = "configs/servos.yaml"
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
#: SIGTERM ends a command with the shell's 128 + its number, as SIGHUP does with 129 (see :class:`Stopped`)
EXIT_TERMINATED = 128 + int(signal.SIGTERM)
EXIT_CLOSED_PIPE = 141


def build_parser() -> argparse.ArgumentParser:
    """The ``trajgen`` parser: a subcommand each, whose ``impl`` names the module that runs it."""
    p = argparse.ArgumentParser(prog="trajgen", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"trajgen {_version()}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in (_plan_parser, _verify_parser, _stream_parser, _compare_parser, _paper_parser, _demo_parser):
        add(sub)
    return p


def _plan_parser(sub) -> None:
    """``trajgen plan``: waypoints to samples at a control rate."""
    pl = sub.add_parser("plan", help="waypoints YAML -> trajectory CSV/NPZ at a control rate")
    pl.add_argument("waypoints", help="waypoints YAML file")
    pl.add_argument("--rate", type=float, default=None,
                    help="control rate in Hz (default: the waypoint file's `rate:`)")
    pl.add_argument("-o", "--output", required=True, help="output file, .csv or .npz")
    arm = pl.add_mutually_exclusive_group()
    arm.add_argument("--wrist", default=None,
                     help=f"wrist YAML: joint columns, joint limits respected (default: shipped {SHIPPED_WRIST})")
    arm.add_argument("--no-wrist", action="store_true", help="plan the tool orientation only, no joint columns")
    pl.add_argument("--method", default=None, metavar="{hermite5,paper}",
                    help="spline construction: hermite5 (the default) or paper")
    pl.add_argument("--max-deviation-deg", type=float, default=None, metavar="DEG",
                    help="untimed waypoints: blend the corners, the path within DEG of the geodesic polygon "
                         "(default: the file's max_deviation_deg, else interpolate)")
    pl.add_argument("--smoothing-deg", type=float, default=None, metavar="DEG",
                    help="timed recordings: a least-jerk fit within DEG of every waypoint "
                         "(default: the file's smoothing_deg, else interpolate)")
    _model_arguments(pl, "plan for the wrist of this MuJoCo model (limits from --wrist)")
    pl.set_defaults(impl="trajgen.app.plan_command")


def _verify_parser(sub) -> None:
    """``trajgen verify``: trajectories through the MuJoCo wrist."""
    ve = sub.add_parser("verify", help="run trajectories through the MuJoCo wrist; exit 0 all pass, 1 any fails")
    ve.add_argument("trajectory", nargs="+", help="trajectory CSV or NPZ files")
    ve.add_argument("--wrist", default=None, help=f"wrist YAML (default: shipped {SHIPPED_WRIST})")
    ve.add_argument("--json", default=None, metavar="PATH",
                    help="write the reports as JSON: FILE.json for one trajectory, or a folder that gets "
                         "NAME.json for each trajectory NAME.csv or NAME.npz")
    ve.add_argument("--summary", default=None, metavar="CSV",
                    help="write one row per trajectory: path, passed, peak error, peak torque, reasons")
    ve.add_argument("--jobs", type=int, default=None, metavar="N",
                    help="MuJoCo threads (default: every core); with --ray, threads of each Ray task (default 1)")
    ve.add_argument("--ray", default=None, metavar="ADDRESS",
                    help="run on Ray: 'local' starts Ray on this machine, else the address of a cluster to join")
    ve.add_argument("--figure", default=None, help="write the commanded vs simulated figure (PNG)")
    ve.add_argument("--plot", action=_Renamed, new="--figure", help=argparse.SUPPRESS)
    ve.add_argument("--video", default=None, help="write an MP4 of the wrist (offscreen rendering)")
    ve.add_argument("--viewer", action="store_true", help="open the interactive MuJoCo viewer")
    _model_arguments(ve, "simulate on this MuJoCo model with its own actuators (limits, thresholds from --wrist)")
    ve.set_defaults(impl="trajgen.app.verify_command")


def _stream_parser(sub) -> None:
    """``trajgen stream``: a trajectory, or live targets, to the servos."""
    st = sub.add_parser("stream", help="stream a trajectory to Dynamixel servos (or the emulator)")
    st.add_argument("trajectory", nargs="?", default=None,
                    help="trajectory CSV or NPZ (with or without joint columns); omit it with --follow")
    st.add_argument("--wrist", default=None, help=f"wrist YAML (default: shipped {SHIPPED_WRIST})")
    st.add_argument("--servos", default=None, help=f"servo YAML (default: shipped {SHIPPED_SERVOS})")
    where = st.add_mutually_exclusive_group(required=True)
    where.add_argument("--port", default=None, help="serial port of the U2D2 adapter, e.g. /dev/ttyUSB0")
    where.add_argument("--emulate", action="store_true", help="stream to emulated servos on a pty")
    st.add_argument("--fault", action="append", default=[], metavar="KIND@SECONDS",
                    help="inject an emulator fault: silence, crc, late, hwerror, vanish (with --emulate)")
    st.add_argument("--log", default=None, help="write the commanded/measured log CSV")
    st.add_argument("--json", default=None, help="write the stream report as JSON")
    st.add_argument("--dry-run", action="store_true", help="connect and check, approach nothing, send no goals")
    st.add_argument("--rate", type=float, default=None,
                    help="control rate in Hz; resamples the joint path exactly (default: servos.yaml's rate, "
                         "else the trajectory's own rate, one goal per sample)")
    st.add_argument("--speed-scale", type=float, default=1.0,
                    help="slow the trajectory down (0 < s <= 1), resampled exactly at the control rate")
    _model_arguments(st, "stream to the wrist joints of this MuJoCo model (limits from --wrist; the servos and "
                         "the trajectory's joints must be the model's --joints)")
    st.add_argument("--follow", default=None, metavar="SOURCE",
                    help="follow live targets instead of a trajectory: '-' (JSON lines {\"quat\": [w, x, y, z]} "
                         "on standard input, optional \"omega\") or udp://127.0.0.1:PORT")
    st.add_argument("--allow", action="append", default=[], metavar="HOST",
                    help="with a UDP --follow source: accept datagrams from HOST (default: the first sender)")
    st.add_argument("--idle", type=float, default=0.5, metavar="SECONDS",
                    help="with --follow: bring a moving target to rest after this long without targets")
    for name, unit in (("velocity", "rad/s"), ("acceleration", "rad/s²"), ("jerk", "rad/s³")):
        st.add_argument(f"--max-angular-{name}", type=float, default=None,
                        help=f"with --follow: the limit on |{name}| of the tool ({unit}; default: from the joint "
                             f"limits)")
    st.set_defaults(impl="trajgen.app.stream_command")


def _compare_parser(sub) -> None:
    """``trajgen compare``: five plans of the same waypoints on the wrist."""
    co = sub.add_parser("compare", help="plan waypoints five ways and compare them on the wrist")
    co.add_argument("waypoints", help="waypoints YAML file")
    co.add_argument("--rate", type=float, default=None,
                    help="control rate in Hz (default: the waypoint file's `rate:`, else 500)")
    co.add_argument("--wrist", default=None, help=f"wrist YAML (default: shipped {SHIPPED_WRIST})")
    co.add_argument("--figure", default=None, help="write the comparison figure (PNG)")
    co.add_argument("--json", default=None, help="write the comparison table as JSON")
    _model_arguments(co, "plan for and simulate on the wrist of this MuJoCo model with its own actuators "
                         "(limits, thresholds from --wrist)")
    co.add_argument("--max-deviation-deg", type=float, default=None, metavar="DEG",
                    help="the bounded row's max_deviation (default: the file's max_deviation_deg, else 2)")
    co.set_defaults(impl="trajgen.app.compare_command")


def _paper_parser(sub) -> None:
    """``trajgen paper``: the paper's examples beside its published values."""
    pa = sub.add_parser("paper", help="recompute the paper's Examples 1 and 2 beside the published values")
    pa.add_argument("--figures", default=None, help="folder for the figures")
    pa.set_defaults(impl="trajgen.app.paper_examples")


def _demo_parser(sub) -> None:
    """``trajgen demo``: the whole job on the shipped defaults."""
    de = sub.add_parser("demo", help="the whole job on the shipped defaults, report in ./out/demo/")
    de.add_argument("--config", default=None, help="demo waypoints YAML (default: the shipped demo.yaml)")
    de.add_argument("--out", default="out/demo", help="output folder (default: out/demo in the current folder)")
    de.add_argument("--no-video", action="store_true", help="skip the wrist video")
    de.set_defaults(impl="trajgen.app.demo")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("trajgen")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "(not installed)"


def _model_arguments(parser: argparse.ArgumentParser, model_help: str) -> None:
    """``--model robot.xml --joints a,b,c --site S [--keyframe K]``: the wrist of a user's MuJoCo model."""
    g = parser.add_argument_group("a wrist in a MuJoCo model")
    g.add_argument("--model", default=None, metavar="XML", help=model_help)
    g.add_argument("--joints", default=None, metavar="A,B,C", help="the model's three wrist hinges, base to tool")
    g.add_argument("--site", default=None, help="the model's tool site")
    g.add_argument("--keyframe", default=None, metavar="K",
                   help="pose the rest of the model by this keyframe (name or index; default qpos0)")


class _Renamed(argparse.Action):
    """An option renamed since an earlier version: refused with one line naming the new spelling."""

    def __init__(self, option_strings, dest, new, **kwargs):
        super().__init__(option_strings, dest, nargs="?", **kwargs)
        self.new = new

    def __call__(self, parser, namespace, values, option_string=None):
        parser.error(f"{option_string} renamed: use {self.new}")


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    with _StopSignals() as stops:
        try:
            return _run(args, stops)
        except BrokenPipeError:
            _drop_stdout()
            return EXIT_CLOSED_PIPE


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised wherever the command is, as SIGINT raises :class:`KeyboardInterrupt`: a
    subclass, so that every cleanup that Ctrl-C runs (temporary outputs removed, a stream's safe stop) runs for
    these signals too."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class _StopSignals:
    """While a command runs: SIGTERM and SIGHUP (where the system has them) raise :class:`Stopped` in the main
    thread, the first one only (a repeat while the command cleans up is ignored; SIGKILL still ends it at once).
    ``signum`` is the signal that arrived, else None. The previous handlers are restored at the end. In a process
    forked meanwhile (the servo emulator) the signal keeps its default action. From a thread other than the
    main one (where Python cannot set handlers) nothing is installed."""

    SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))

    def __init__(self):
        self.signum = None
        self._previous = {}
        self._pid = os.getpid()

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        for sig, handler in self._previous.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)  # None: one set outside Python
        return False

    def _handle(self, signum, frame):
        if os.getpid() != self._pid:  # a forked child: die of the signal, as it would have without us
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        if self.signum is not None:
            return
        self.signum = signum
        raise Stopped(signum)

    def exit_code(self, code: int) -> int:
        """128 + the signal's number for a command stopped by SIGTERM or SIGHUP (a command that caught the
        interruption itself, as ``stream`` does, returns Ctrl-C's 130), else ``code``."""
        return 128 + self.signum if self.signum is not None and code == EXIT_INTERRUPTED else code

    def what(self) -> str:
        return "interrupted" if self.signum is None else f"interrupted by {signal.Signals(self.signum).name}"


def _run(args, stops: _StopSignals) -> int:
    try:
        module = importlib.import_module(args.impl)
        code = int(module.run(args) or 0)
    except (TrajgenError, MissingExtraError) as exc:  # bad input, or an extra the command needs is missing
        print(f"trajgen {args.command}: error: {exc}", file=sys.stderr)
        code = EXIT_BAD_INPUT
    except KeyboardInterrupt:  # Ctrl-C, or SIGTERM / SIGHUP (Stopped)
        print(f"trajgen {args.command}: {stops.what()}", file=sys.stderr)
        code = EXIT_INTERRUPTED
    # flushed here, so that a reader who closed the pipe is met inside main and not at interpreter exit
    sys.stdout.flush()
    return stops.exit_code(code)


def _drop_stdout() -> None:
    """Point stdout's file descriptor at /dev/null: the interpreter flushes stdout once more at exit, and
    that flush must not meet the closed pipe again (it would print "Exception ignored ... BrokenPipeError")."""
    try:
        fd = sys.stdout.fileno()
    except (OSError, ValueError):  # stdout replaced in-process (captured): no descriptor to redirect
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


if __name__ == "__main__":
    sys.exit(main())
