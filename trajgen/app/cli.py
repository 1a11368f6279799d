"""The ``trajgen`` command line: plan, verify, stream, compare, paper, demo.

Each subcommand's implementation is imported only when that subcommand runs, so ``trajgen plan`` never
loads MuJoCo or the Dynamixel SDK. User errors (any ``ValueError`` subclass from trajgen, ``sim`` or
``drivers``) print one line on stderr and exit with code 2; nothing is written in that case.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from trajgen.errors import TrajgenError

SHIPPED_WRIST = "configs/wrist.yaml"
SHIPPED_SERVOS = "configs/servos.yaml"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="trajgen", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    pl = sub.add_parser("plan", help="waypoints YAML -> trajectory CSV/NPZ at a control rate")
    pl.add_argument("waypoints", help="waypoints YAML file")
    pl.add_argument("--rate", type=float, required=True, help="control rate in Hz")
    pl.add_argument("-o", "--output", required=True, help="output file, .csv or .npz")
    pl.add_argument("--wrist", default=None, help="wrist YAML: add joint columns and respect joint limits")
    pl.add_argument("--method", default=None, help="spline construction (default: hermite5)")
    pl.set_defaults(impl="trajgen.app.plan_command")

    ve = sub.add_parser("verify", help="run a trajectory through the MuJoCo wrist; exit 0 pass, 1 fail")
    ve.add_argument("trajectory", help="trajectory CSV or NPZ")
    ve.add_argument("--wrist", default=None, help=f"wrist YAML (default: shipped {SHIPPED_WRIST})")
    ve.add_argument("--json", default=None, help="write the report as JSON")
    ve.add_argument("--plot", default=None, help="write commanded vs simulated plot (PNG)")
    ve.add_argument("--video", default=None, help="write an MP4 of the wrist (offscreen rendering)")
    ve.add_argument("--viewer", action="store_true", help="open the interactive MuJoCo viewer")
    ve.set_defaults(impl="trajgen.app.verify_command")

    st = sub.add_parser("stream", help="stream a trajectory to Dynamixel servos (or the emulator)")
    st.add_argument("trajectory", help="trajectory CSV or NPZ (with or without joint columns)")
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
    st.set_defaults(impl="trajgen.app.stream_command")

    co = sub.add_parser("compare", help="plan waypoints four ways and compare them on the wrist")
    co.add_argument("waypoints", help="waypoints YAML file")
    co.add_argument("--rate", type=float, default=500.0, help="control rate in Hz (default 500)")
    co.add_argument("--wrist", default=None, help=f"wrist YAML (default: shipped {SHIPPED_WRIST})")
    co.add_argument("--figure", default=None, help="write the comparison figure (PNG)")
    co.add_argument("--json", default=None, help="write the comparison table as JSON")
    co.set_defaults(impl="trajgen.app.compare_command")

    pa = sub.add_parser("paper", help="recompute the paper's Examples 1 and 2 beside the published values")
    pa.add_argument("--figures", default=None, help="folder for the figures")
    pa.set_defaults(impl="trajgen.app.paper_examples")

    de = sub.add_parser("demo", help="the whole job on the shipped defaults, report in out/demo/")
    de.add_argument("--config", default="configs/demo.yaml", help="demo waypoints YAML")
    de.add_argument("--out", default="out/demo", help="output folder")
    de.add_argument("--no-video", action="store_true", help="skip the wrist video")
    de.set_defaults(impl="trajgen.app.demo")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        module = importlib.import_module(args.impl)
        return int(module.run(args) or 0)
    except TrajgenError as exc:
        print(f"trajgen {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"trajgen {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
