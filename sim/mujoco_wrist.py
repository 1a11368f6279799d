"""A user's own MuJoCo model as a wrist: its three hinges, its tool site, its keyframe and its servos.

:func:`wrist_from_mujoco` reads the kinematics the planner needs straight from the compiled model. The rest of
the model is posed by a keyframe (or ``qpos0``) and the three wrist joints are set to ``qpos = 0``; then the
base orientation :math:`R_\\text{base}` is the world orientation of the first wrist joint's parent body, MuJoCo's
world joint axes ``xaxis`` are :math:`R_\\text{base} w_k` and the site orientation is :math:`R_\\text{base}
R_\\text{tool}`. By the product of exponentials the tool orientation is :math:`R(q) = R_\\text{base}
\\operatorname{Rot}(w_1, q_1)\\operatorname{Rot}(w_2, q_2)\\operatorname{Rot}(w_3, q_3) R_\\text{tool}` for joint values
``q = qpos`` (a joint's ``ref`` shifts its zero pose; MuJoCo rotates by ``qpos − qpos0`` and the axes are read at
``qpos = 0``, so the formula holds as is). It holds while the rest of the model stays in that pose, which is what
:func:`sim.verify` commands.

:func:`servo_inputs` finds, per wrist joint, the actuator controls it can drive: each actuator on the joint
declares its inputs in ``actuator_ctrlspec`` (bits pos, vel, ff, packed in that order from
``actuator_ctrladr``), which covers ``position``, ``velocity``, ``motor``, ``pid`` and ``dcmotor`` servos alike.
A ``general`` actuator that declares no input is a position servo when its parameters make it one (fixed gain
g, affine bias b = (0, −k_p, −k_v) with k_p > 0, no integrating dynamics: the force g·u − k_p·l − k_v·l̇ rests
at l = g·u / k_p), as MuJoCo Menagerie's arms write their servos; its control is the setpoint (k_p / g)·l.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.errors import InputError
from trajgen.geometry.quaternion import conjugate, multiply
from trajgen.robot import Wrist, load_wrist

POS, VEL, FF = 1, 2, 4
INPUT_NAMES = {POS: "pos", VEL: "vel", FF: "ff"}


def _name(model, obj, i: int) -> str:
    import mujoco

    return mujoco.mj_id2name(model, obj, i) or f"#{i}"


def joint_ids(model, joint_names) -> list[int]:
    """Ids of the named hinge joints, raising InputError naming a missing or non-hinge one."""
    import mujoco

    ids = []
    for name in joint_names:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            names = [_name(model, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(model.njnt)]
            raise InputError(f"MuJoCo model has no joint {name!r}; its joints are {names}: pass joint_names")
        if model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
            raise InputError(f"joint {name!r} is not a hinge: the wrist needs three hinge joints")
        ids.append(jid)
    return ids


def site_id(model, site: str) -> int:
    import mujoco

    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if sid < 0:
        names = [_name(model, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(model.nsite)]
        raise InputError(f"MuJoCo model has no site {site!r}; its sites are {names}: pass site=")
    return sid


def keyframe_id(model, keyframe) -> int | None:
    """Index of ``keyframe`` (a name, an index, or a string of digits); ``None`` stays ``None`` (qpos0)."""
    import mujoco

    if keyframe is None:
        return None
    names = [_name(model, mujoco.mjtObj.mjOBJ_KEY, i) for i in range(model.nkey)]
    if isinstance(keyframe, str) and not keyframe.strip().isdigit():
        kid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
        if kid < 0:
            raise InputError(f"MuJoCo model has no keyframe {keyframe!r}; its keyframes are {names}")
        return kid
    kid = int(keyframe)
    if not 0 <= kid < model.nkey:
        raise InputError(f"keyframe index {kid} is out of range: the model has {model.nkey} keyframes {names}")
    return kid


def posed_data(model, keyframe=None):
    """``MjData`` reset to ``keyframe`` (name or index: its qpos, qvel, act and ctrl) or to the model's
    defaults (qpos0, zero controls), with kinematics computed."""
    import mujoco

    d = mujoco.MjData(model)
    kid = keyframe_id(model, keyframe)
    if kid is None:
        mujoco.mj_resetData(model, d)
    else:
        mujoco.mj_resetDataKeyframe(model, d, kid)
    mujoco.mj_kinematics(model, d)
    return d


def _check_chain(model, jids, sid) -> None:
    """The joints must act in series, base to tool, on the path from the world to the site (joints of one
    body act in the order they are declared)."""
    def carries(body, other) -> bool:                      # body is other or one of its ancestors
        while other != body and other != 0:
            other = int(model.body_parentid[other])
        return other == body

    bodies = [int(model.jnt_bodyid[j]) for j in jids]
    for k in range(2):
        same_body_out_of_order = bodies[k] == bodies[k + 1] and jids[k] > jids[k + 1]
        if not carries(bodies[k], bodies[k + 1]) or same_body_out_of_order:
            raise InputError(f"the wrist joints must act in series from base to tool, in the order given: joint "
                             f"#{k + 1} does not carry joint #{k + 2}; list them base to tool")
    if not carries(bodies[2], int(model.site_bodyid[sid])):
        raise InputError("the tool site must be on the last wrist joint's body or a body it carries")


def wrist_from_mujoco(model, joint_names, site: str, keyframe=None, *, defaults: Wrist | None = None) -> Wrist:
    """A :class:`~trajgen.Wrist` with the model's axes, ranges, base and tool orientation, the rest of the model posed by
    ``keyframe`` (name or index; default ``qpos0``), and as ``home_joints`` the wrist joints of that pose (paths
    start on the branch nearest it). Planning limits and the singularity margin come from
    ``defaults`` (default: the shipped ``configs/wrist.yaml``): MuJoCo models carry no joint speed limits."""
    import mujoco

    if len(joint_names) != 3:
        raise InputError(f"joint_names must name 3 wrist joints, got {list(joint_names)}")
    defaults = defaults if defaults is not None else load_wrist()
    jids = joint_ids(model, joint_names)
    sid = site_id(model, site)
    _check_chain(model, jids, sid)
    d = posed_data(model, keyframe)
    qadr = [int(model.jnt_qposadr[j]) for j in jids]
    home = d.qpos[qadr].copy()                             # where the wrist stands in that pose
    d.qpos[qadr] = 0.0
    mujoco.mj_kinematics(model, d)
    base = d.xquat[int(model.body_parentid[model.jnt_bodyid[jids[0]]])].copy()
    R_base = _mat(base)
    axes = np.array([R_base.T @ d.xaxis[j] for j in jids])
    ranges = np.array([model.jnt_range[j] if model.jnt_limited[j] else (-np.inf, np.inf) for j in jids])
    tool = multiply(conjugate(base), d.site_xquat[sid])
    pose = "qpos0" if keyframe is None else f"keyframe {keyframe!r}"
    try:
        return dataclasses.replace(
            defaults, joint_names=tuple(joint_names), axes=axes, ranges=ranges, tool_quat=tool, base_quat=base,
            home_joints=home, source=f"MuJoCo model (site {site!r}, {pose})")
    except InputError as exc:
        refs = [name for name, a in zip(joint_names, qadr, strict=True) if model.qpos0[a] != 0]
        if not refs:
            raise
        raise InputError(f"{exc} (axes are read at qpos = 0, where the ref of {', '.join(refs)} turns the joints "
                         "out of their zero pose: set that ref to 0)") from None


def _mat(q: np.ndarray) -> np.ndarray:
    import mujoco

    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


def actuators_on(model, jid: int) -> list[int]:
    """Ids of the actuators whose transmission is joint ``jid``."""
    import mujoco

    return [a for a in range(int(model.nactuator))            # nu counts controls, nactuator actuators
            if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and int(model.actuator_trnid[a, 0]) == jid]


def servo_inputs(model, jids) -> list[list[tuple[int, int, float]]]:
    """Per wrist joint, the ``(ctrl index, input bit, gear)`` of the actuators acting on it. An actuator's
    length is ``gear · q``, so it takes ``gear · q`` and ``gear · q̇`` as setpoints and ``τ / gear`` as
    feed-forward force for a joint torque ``τ``.

    Raises InputError when a joint has no actuator taking a position setpoint.
    """
    out = []
    for jid in jids:
        pairs = []
        for a in actuators_on(model, jid):
            (spec, pos_scale), adr = actuator_inputs(model, a), int(model.actuator_ctrladr[a])
            gear = float(model.actuator_gear[a, 0])
            i = 0
            for bit in (POS, VEL, FF):
                if spec & bit:
                    pairs.append((adr + i, bit, gear * pos_scale if bit == POS else gear))
                    i += 1
        if not any(bit == POS for _, bit, _ in pairs):
            import mujoco

            name = _name(model, mujoco.mjtObj.mjOBJ_JOINT, jid)
            raise InputError(f"joint {name!r} has no actuator taking a position setpoint: add "
                             f'<pid joint="{name}" input="pos vel ff" kp=.. kv=../> (or a <position> actuator)')
        out.append(pairs)
    return out


def actuator_inputs(model, a: int) -> tuple[int, float]:
    """The input bits of actuator ``a`` (its ``actuator_ctrlspec``, or POS for a ``general`` actuator that is a
    position servo by its parameters, see the module docstring) and the factor from its length to its position
    setpoint (k_p / g there, else 1)."""
    import mujoco

    spec = int(model.actuator_ctrlspec[a])
    gain, (b0, b1, _) = float(model.actuator_gainprm[a, 0]), model.actuator_biasprm[a, :3]
    if (spec == 0 and model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
            and model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
            and int(model.actuator_dyntype[a]) in (int(mujoco.mjtDyn.mjDYN_NONE), int(mujoco.mjtDyn.mjDYN_FILTER),
                                                   int(mujoco.mjtDyn.mjDYN_FILTEREXACT))
            and b0 == 0.0 and b1 < 0.0 and gain > 0.0):
        return POS, -float(b1) / gain
    return spec, 1.0


def describe_actuator(model, a: int) -> dict:
    """Name, joint, inputs and gains of actuator ``a``, JSON-ready. For affine-bias servos (``position``,
    ``pid``, ``velocity``) the force is :math:`\\text{gain}\\cdot u + b_1 l + b_2 \\dot l`, so ``kp = −b_1`` and
    ``kv = −b_2``; ``forcerange`` is ``None`` when the force is not clamped."""
    import mujoco

    spec, _ = actuator_inputs(model, a)
    affine = model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
    return {
        "name": _name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a),
        "joint": _name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.actuator_trnid[a, 0])),
        "inputs": [n for bit, n in INPUT_NAMES.items() if spec & bit],
        "gear": float(model.actuator_gear[a, 0]),
        "kp": 0.0 - float(model.actuator_biasprm[a, 1]) if affine else None,     # 0.0 − x: no −0.0
        "kv": 0.0 - float(model.actuator_biasprm[a, 2]) if affine else None,
        "forcerange": model.actuator_forcerange[a].tolist() if model.actuator_forcelimited[a] else None,
    }
