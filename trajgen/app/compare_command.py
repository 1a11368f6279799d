"""``trajgen compare WAYPOINTS.yaml [--max-deviation-deg DEG] [--model XML --joints A,B,C --site S [--keyframe K]]``:
the five planners side by side on the MuJoCo wrist, or on the wrist of a user's model (exit 0; 2 on bad input,
writing nothing). The waypoints are planned as ``trajgen plan`` plans them, with the same keywords
(:meth:`trajgen.waypoints.waypoint_file.Waypoints.planner_options`: their times, or every limit of the file and the
dwells), at ``--rate`` (default: the file's ``rate:``, else 500 Hz); the bounded row with the file's
``max_deviation_deg`` unless ``--max-deviation-deg`` gives it."""

from __future__ import annotations

import json

from trajgen.app.model_wrist import model_options, model_wrist
from trajgen.app.output_paths import check_distinct
from trajgen.app.plan_command import path_options
from trajgen.app.verify_command import check_output
from trajgen.errors import InputError
from trajgen.extras import require
from trajgen.io import write_atomic
from trajgen.robot.wrist import load_wrist

DEFAULT_RATE_HZ = 500.0


def run(args) -> int:
    import trajgen

    require("mujoco", "trajgen compare")
    fig_path = check_output(args.figure, ".png", "figure")
    if fig_path is not None:
        require("matplotlib", "--figure")
    json_path = check_output(args.json, ".json", "JSON table")
    check_distinct([("--figure", fig_path), ("--json", json_path)],
                   [("the waypoint file given", args.waypoints), ("the wrist config (--wrist)", args.wrist),
                    ("the MuJoCo model (--model)", getattr(args, "model", None))])
    model = model_options(args)
    wp = trajgen.load_waypoints(args.waypoints)
    wrist = load_wrist(args.wrist)
    on_model = {}
    if model:
        m, wrist = model_wrist(model, wrist)
        on_model = dict(model, model=m)
    options = wp.planner_options(next(r for r in (args.rate, wp.rate, DEFAULT_RATE_HZ) if r is not None),
                                 **path_options(args))
    if "smoothing" in options:
        raise InputError(f"{args.waypoints}: compare plans the waypoints themselves; smoothing_deg fits a "
                         "recording: plan it with trajgen plan, or leave smoothing_deg out to compare")

    from sim.compare import compare, format_table, plot_comparison

    result = compare(wp.quats, wp.times, wrist=wrist, **on_model, **options)
    print(format_table(result))
    if json_path is not None:
        write_atomic(json_path, json.dumps(result.to_json(), indent=2) + "\n")
    if fig_path is not None:
        plot_comparison(result, fig_path)
    return 0
