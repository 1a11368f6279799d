"""``trajgen plan WAYPOINTS.yaml --rate HZ -o OUT.csv|OUT.npz [--wrist W.yaml | --model XML --joints A,B,C --site S
[--keyframe K]]``. With ``--model`` the joint columns are the model's wrist joints (planning limits from
``--wrist``, default the shipped wrist); MuJoCo is imported only then."""

from __future__ import annotations

import sys
from pathlib import Path

from trajgen.errors import InputError


def run(args) -> int:
    from trajgen.io.waypoints import load_waypoints

    out = Path(args.output)
    if out.suffix.lower() not in (".csv", ".npz"):
        raise InputError(f"output {out} must end in .csv or .npz")
    if not out.parent.is_dir():
        raise InputError(f"cannot write {out}: folder {out.parent} does not exist")
    from trajgen.app.model_wrist import model_options

    model = model_options(args)
    wps = load_waypoints(args.waypoints)
    wrist = None
    if args.wrist or model:
        from trajgen.robot.wrist import load_wrist

        wrist = load_wrist(args.wrist)
    if model:
        from trajgen.app.model_wrist import model_wrist

        wrist = model_wrist(model, wrist)[1]
    traj = wps.plan(rate=args.rate, wrist=wrist, method=args.method)
    traj.save(out)
    timing = traj.info.get("timing")
    line = f"planned {len(wps.quats)} waypoints → {len(traj)} samples at {args.rate:g} Hz, {traj.duration:.3f} s"
    if timing:
        line += f" ({timing['ratio_to_lower_bound']:.2f}× the trapezoid bound {timing['lower_bound_s']:.3f} s)"
    print(f"{line} → {out}", file=sys.stderr)
    return 0
