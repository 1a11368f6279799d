"""``trajgen plan WAYPOINTS.yaml --rate HZ -o OUT.csv|OUT.npz``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from trajgen.errors import InputError


def run(args) -> int:
    from trajgen.io.trajectory import write_samples
    from trajgen.io.waypoints import load_waypoints
    from trajgen.planning.planner import plan_spline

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
    rate = args.rate if args.rate is not None else wps.rate
    if rate is None:
        raise InputError("no control rate: pass --rate HZ (or set `rate:` in the waypoint file)")
    # the plan is sampled and written piece by piece: memory stays bounded however long the motion
    spline = plan_spline(wps.quats, wps.times, rate=rate, wrist=wrist, method=args.method, dwell=wps.dwell or None,
                         max_angular_velocity=wps.limits.get("angular_velocity"),
                         max_angular_acceleration=wps.limits.get("angular_acceleration"),
                         max_angular_jerk=wps.limits.get("angular_jerk"))
    count = spline.sample_count(rate)
    write_samples(out, spline.iter_samples(rate, wrist=wrist), total=count, progress=True)
    timing = spline.info.get("timing")
    line = f"planned {len(wps.quats)} waypoints → {count} samples at {rate:g} Hz, {spline.duration:.3f} s"
    if timing:
        line += f" ({timing['ratio_to_lower_bound']:.2f}× the trapezoid bound {timing['lower_bound_s']:.3f} s)"
    print(f"{line} → {out}", file=sys.stderr)
    over = spline.info.get("limit_violations")
    if over:
        what = ", ".join(f"{k} {max(np.atleast_1d(v['peak'])):.4g} > {min(np.atleast_1d(v['limit'])):.4g}"
                         for k, v in over.items())
        print(f"warning: the waypoint times exceed the limits ({what}); leave out the times to plan from the "
              "limits", file=sys.stderr)
    return 0
