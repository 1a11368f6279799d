"""``trajgen compare WAYPOINTS.yaml``: the five planners side by side on the MuJoCo wrist (exit 0; 2 on bad
input, writing nothing). The waypoints are planned as ``trajgen plan`` plans them — their times, or their
limits and dwells — at ``--rate`` (default: the file's ``rate:``, else 500 Hz)."""

from __future__ import annotations

import json

from trajgen.app.plan_command import path_options
from trajgen.app.verify_command import check_output
from trajgen.errors import InputError
from trajgen.io import write_atomic
from trajgen.robot.wrist import load_wrist

DEFAULT_RATE_HZ = 500.0


def run(args) -> int:
    import trajgen

    fig_path = check_output(args.figure, ".png", "figure")
    json_path = check_output(args.json, ".json", "JSON table")
    wp = trajgen.load_waypoints(args.waypoints)
    wrist = load_wrist(args.wrist)
    rate = next(r for r in (args.rate, wp.rate, DEFAULT_RATE_HZ) if r is not None)
    if "smoothing" in wp.path_options:
        raise InputError(f"{args.waypoints}: compare plans the waypoints themselves; smoothing_deg fits a "
                         "recording: plan it with trajgen plan, or leave smoothing_deg out to compare")

    from sim.compare import compare, format_table, plot_comparison

    result = compare(wp.quats, wp.times, rate=rate, wrist=wrist, dwell=wp.dwell or None,
                     max_angular_velocity=wp.limits.get("angular_velocity"),
                     max_angular_acceleration=wp.limits.get("angular_acceleration"),
                     max_deviation=path_options(args).get("max_deviation", wp.path_options.get("max_deviation")))
    print(format_table(result))
    if json_path is not None:
        write_atomic(json_path, json.dumps(result.to_json(), indent=2) + "\n")
    if fig_path is not None:
        plot_comparison(result, fig_path)
    return 0
