"""``--model XML --joints A,B,C --site S [--keyframe K]``: the wrist of a user's MuJoCo model, for every command
that plans, simulates or streams (plan, verify, compare, stream), with the same meaning on each.

MuJoCo is imported only here, and only when ``--model`` is given.
"""

from __future__ import annotations

from pathlib import Path

from trajgen.errors import InputError


def model_options(args) -> dict | None:
    """``None`` without ``--model``; else ``{model, joint_names, site, keyframe}`` checked for completeness.
    ``--joints``, ``--site`` or ``--keyframe`` without ``--model`` is an error (never silently ignored)."""
    model = getattr(args, "model", None)
    given = [f"--{k}" for k in ("joints", "site", "keyframe") if getattr(args, k, None) is not None]
    if model is None:
        if given:
            raise InputError(f"{given[0]} needs --model: name the MuJoCo model the wrist belongs to")
        return None
    missing = [f"--{k}" for k in ("joints", "site") if getattr(args, k, None) is None]
    if missing:
        raise InputError(f"--model needs {' and '.join(missing)}: e.g. --joints forearm_roll,wrist_angle,"
                         "wrist_rotate --site pinch")
    if Path(model).is_dir():
        raise InputError(f"MuJoCo model {model} is a folder, not a model file: give the path of an MJCF (.xml) file")
    if not Path(model).is_file():
        raise InputError(f"MuJoCo model {model} does not exist: give the path of an MJCF (.xml) file")
    joints = [j.strip() for j in args.joints.split(",")]
    if len(joints) != 3 or not all(joints):
        raise InputError(f"--joints must name 3 hinges separated by commas, got {args.joints!r}")
    return {"model": model, "joint_names": joints, "site": args.site, "keyframe": args.keyframe}


def load_model(path):
    """The compiled model, or one InputError line with MuJoCo's whole message (its lines joined)."""
    import mujoco

    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        text = " ".join(line.strip() for line in str(exc).splitlines() if line.strip()) or type(exc).__name__
        raise InputError(f"cannot load MuJoCo model {path}: {text}") from None


def model_wrist(options: dict, defaults):
    """(model, Wrist) of the options, planning limits and margin from ``defaults``."""
    from sim.mujoco_wrist import wrist_from_mujoco

    model = load_model(options["model"])
    return model, wrist_from_mujoco(model, options["joint_names"], options["site"], options["keyframe"],
                                    defaults=defaults)
