"""``trajgen plan WAYPOINTS.yaml [--rate HZ] -o OUT.csv|OUT.npz [--wrist WRIST.yaml | --no-wrist]
[--model XML --joints A,B,C --site S [--keyframe K]]``.

Like ``verify`` and ``stream``, ``plan`` uses the shipped wrist (``configs/wrist.yaml``) unless ``--wrist``
names another: the trajectory gets joint columns and, timed from limits, respects the joint limits too.
``--no-wrist`` plans the tool orientation alone (no joint columns, no joint limits). With ``--model`` the joint
columns are the model's wrist joints (planning limits from ``--wrist``, default the shipped wrist); MuJoCo is
imported only then.
"""

from __future__ import annotations

import sys

from trajgen.app.model_wrist import model_options
from trajgen.errors import InputError
from trajgen.io import check_writable


def run(args) -> int:
    from trajgen.io.waypoints import load_waypoints
    from trajgen.robot.wrist import load_wrist

    out = check_writable(args.output, "output", (".csv", ".npz"))
    model = model_options(args)
    if model and args.no_wrist:
        raise InputError("--no-wrist plans no joints, --model plans the model's wrist joints: give one of them")
    wps = load_waypoints(args.waypoints)
    wrist = None if args.no_wrist else load_wrist(args.wrist)
    if model:
        from trajgen.app.model_wrist import model_wrist

        wrist = model_wrist(model, wrist)[1]
    traj = wps.plan(rate=args.rate, wrist=wrist, method=args.method)
    traj.save(out)
    timing = traj.info.get("timing")
    rate = args.rate if args.rate is not None else wps.rate
    line = f"planned {len(wps.quats)} waypoints → {len(traj)} samples at {rate:g} Hz, {traj.duration:.3f} s"
    if timing:
        line += f" ({timing['ratio_to_lower_bound']:.2f}× the trapezoid bound {timing['lower_bound_s']:.3f} s)"
    line += ", tool only" if wrist is None else f", joints of {wrist.source}"
    print(f"{line} → {out}", file=sys.stderr)
    return 0
