"""``trajgen plan WAYPOINTS.yaml --rate HZ -o OUT.csv|OUT.npz``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from trajgen.errors import InputError


def run(args) -> int:
    from trajgen.io.waypoints import load_waypoints

    out = Path(args.output)
    if out.suffix.lower() not in (".csv", ".npz"):
        raise InputError(f"output {out} must end in .csv or .npz")
    if not out.parent.is_dir():
        raise InputError(f"cannot write {out}: folder {out.parent} does not exist")
    wps = load_waypoints(args.waypoints)
    wrist = None
    if args.wrist:
        from trajgen.robot.wrist import load_wrist

        wrist = load_wrist(args.wrist)
    traj = wps.plan(rate=args.rate, wrist=wrist, method=args.method)
    traj.save(out)
    timing = traj.info.get("timing")
    line = f"planned {len(wps.quats)} waypoints → {len(traj)} samples at {args.rate:g} Hz, {traj.duration:.3f} s"
    if timing:
        line += f" ({timing['ratio_to_lower_bound']:.2f}× the trapezoid bound {timing['lower_bound_s']:.3f} s)"
    print(f"{line} → {out}", file=sys.stderr)
    over = traj.info.get("limit_violations")
    if over:
        what = ", ".join(f"{k} {max(np.atleast_1d(v['peak'])):.4g} > {min(np.atleast_1d(v['limit'])):.4g}"
                         for k, v in over.items())
        print(f"warning: the waypoint times exceed the limits ({what}); leave out the times to plan from the "
              "limits", file=sys.stderr)
    return 0
