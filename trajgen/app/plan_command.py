"""``trajgen plan WAYPOINTS.yaml [--rate HZ] -o OUT.csv|OUT.npz [--wrist WRIST.yaml | --no-wrist]
[--model XML --joints A,B,C --site S [--keyframe K]]``.

Like ``verify`` and ``stream``, ``plan`` uses the shipped wrist (``configs/wrist.yaml``) unless ``--wrist``
names another: the trajectory gets joint columns and, timed from limits, respects the joint limits too.
``--no-wrist`` plans the tool orientation alone (no joint columns, no joint limits). With ``--model`` the joint
columns are the model's wrist joints (planning limits from ``--wrist``, default the shipped wrist); MuJoCo is
imported only then.

The output may not be one of the inputs (``trajgen plan wp.csv -o wp.csv`` would overwrite the waypoints
with their own samples): it is refused, as every bad input is, before anything is read or written.
"""

from __future__ import annotations

import sys

import numpy as np

from trajgen.app.model_wrist import model_options
from trajgen.app.output_paths import check_distinct
from trajgen.errors import InputError
from trajgen.io import check_writable
from trajgen.io.validation import shown


def path_options(args) -> dict:
    """``--max-deviation-deg`` and ``--smoothing-deg`` as planner keywords in rad (only those given: the
    waypoint file's own values stand otherwise)."""
    out = {}
    for flag, key in (("max_deviation_deg", "max_deviation"), ("smoothing_deg", "smoothing")):
        value = getattr(args, flag, None)
        if value is not None:
            if not np.isfinite(value) or value < 0:
                raise InputError(f"--{flag.replace('_', '-')} must be a non-negative angle in degrees, got {value}")
            out[key] = float(np.radians(value))
    return out


def run(args) -> int:
    """The command: the options and the waypoint file checked, the plan sampled and written piece by piece,
    then what the plan did, on stderr."""
    from trajgen.planning.planner import METHODS
    from trajgen.robot.wrist import load_wrist
    from trajgen.samples.trajectory import write_samples
    from trajgen.waypoints.waypoint_file import load_waypoints

    if args.method is not None and args.method not in METHODS:  # `--method ''` too: never the default unasked
        raise InputError(f"unknown method {shown(args.method)}: use one of {', '.join(METHODS)}")
    out = check_writable(args.output, "output", (".csv", ".npz"))
    check_distinct([("output", out)], [("the waypoint file given", args.waypoints),
                                       ("the wrist config (--wrist)", args.wrist),
                                       ("the MuJoCo model (--model)", getattr(args, "model", None))])
    model = model_options(args)
    if model and args.no_wrist:
        raise InputError("--no-wrist plans no joints, --model plans the model's wrist joints: give one of them")
    wps = load_waypoints(args.waypoints)
    if args.rate is None and wps.rate is None:
        raise InputError(f"{args.waypoints}: no control rate: pass --rate HZ (or set `rate:` in the waypoint file)")
    wrist = None if args.no_wrist else load_wrist(args.wrist)
    if model:
        from trajgen.app.model_wrist import model_wrist

        wrist = model_wrist(model, wrist)[1]
    # the plan is sampled and written piece by piece: memory stays bounded however long the motion
    spline = wps.plan_spline(rate=args.rate, wrist=wrist, method=args.method, **path_options(args))
    rate = spline.info["rate"]
    count = spline.sample_count(rate)
    write_samples(out, spline.iter_samples(rate, wrist=wrist), total=count, progress=True)
    for line in _plan_lines(spline, len(wps.quats), count, wrist, out):
        print(line, file=sys.stderr)
    return 0


def _plan_lines(spline, waypoints: int, count: int, wrist, out) -> list[str]:
    """What the plan did: its samples, span and timing against the bound; the waypoints it stops at; the
    deviation a bound used and the room made around the wrist's singularity; a smoothing's residuals; and a
    warning where the given times exceed the limits."""
    rate, timing = spline.info["rate"], spline.info.get("timing")
    line = (f"planned {waypoints} waypoints → {count} sample{'s' if count != 1 else ''} at {rate:g} Hz, "
            f"{spline.duration:.3f} s")
    if spline.start_time:
        line += f" from t = {spline.start_time:.6f} s"
    if timing:
        line += f" ({timing['ratio_to_lower_bound']:.2f}× the trapezoid bound {timing['lower_bound']:.3f} s)"
    line += ", tool only" if wrist is None else f", joints of {wrist.source}"
    lines = [f"{line} → {out}"]
    if timing and timing.get("stops"):
        lines.append(f"stops at waypoints {timing['stops']}: stopping there along the geodesics is faster than "
                     "the smooth path")
    bounded = spline.info.get("bounded")
    if bounded:
        used = np.degrees(max(bounded["deviation_used"]))
        line = f"max_deviation {np.degrees(bounded['limits']['max_deviation']):g} deg: {used:.3g} deg used at most"
        if bounded.get("singularity_room"):
            line += ", " + "; ".join(f"{np.degrees(r['deviation']):.3g} deg of room around the wrist "
                                     f"singularity on legs {r['legs']}" for r in bounded["singularity_room"])
        lines.append(line)
    smoothing = spline.info.get("smoothing")
    if smoothing:
        lines.append(f"smoothing {np.degrees(np.max(smoothing['smoothing'])):g} deg: residuals RMS "
                     f"{np.degrees(smoothing['rms_residual']):.3g} deg, peak "
                     f"{np.degrees(smoothing['peak_residual']):.3g} deg")
    over = spline.info.get("limit_violations")
    if over:
        what = ", ".join(f"{k} {max(np.atleast_1d(v['peak'])):.4g} > {min(np.atleast_1d(v['limit'])):.4g}"
                         for k, v in over.items())
        lines.append(f"warning: the waypoint times exceed the limits ({what}); leave out the times to plan from "
                     "the limits")
    return lines
