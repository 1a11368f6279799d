"""A user's own MuJoCo model as a wrist: its joints, tool site and servos.

:func:`wrist_from_mujoco` reads the kinematics the planner needs straight from the compiled model. With every
other joint at its ``qpos0`` and the three wrist joints at ``qpos = 0``, MuJoCo's world axes ``xaxis`` of the
joints are :math:`w_k` and the site orientation is :math:`R_\\text{tool}`; by the product of exponentials the
tool orientation is then :math:`R(q) = \\operatorname{Rot}(w_1, q_1)\\operatorname{Rot}(w_2, q_2)
\\operatorname{Rot}(w_3, q_3) R_\\text{tool}` for joint values ``q = qpos`` (a joint's ``ref`` shifts its zero
pose; MuJoCo rotates by ``qpos − qpos0`` and the axes are read at ``qpos = 0``, so the formula holds as is).
The wrist's base is assumed to stay still (world-fixed or at its initial pose).

:func:`servo_inputs` finds, per wrist joint, the actuator controls it can drive: each actuator on the joint
declares its inputs in ``actuator_ctrlspec`` (bits pos, vel, ff, packed in that order from
``actuator_ctrladr``), which covers ``position``, ``velocity``, ``motor``, ``pid`` and ``dcmotor`` servos alike.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trajgen.errors import InputError
from trajgen.robot.wrist import Wrist, load_wrist

POS, VEL, FF = 1, 2, 4


def joint_ids(model, joint_names) -> list[int]:
    """Ids of the named hinge joints, raising InputError naming a missing or non-hinge one."""
    import mujoco

    ids = []
    for name in joint_names:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(model.njnt)]
            raise InputError(f"MuJoCo model has no joint {name!r}; its joints are {names}: pass joint_names")
        if model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
            raise InputError(f"joint {name!r} is not a hinge: the wrist needs three hinge joints")
        ids.append(jid)
    return ids


def site_id(model, site: str) -> int:
    import mujoco

    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if sid < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(model.nsite)]
        raise InputError(f"MuJoCo model has no site {site!r}; its sites are {names}: pass site=")
    return sid


def wrist_from_mujoco(model, joint_names, site: str, base: Wrist | None = None) -> Wrist:
    """A :class:`Wrist` with the model's axes, ranges and tool orientation; limits, gains and thresholds
    (and, for joints without a force range, the stall torque) come from ``base`` (default: shipped config)."""
    import mujoco

    if len(joint_names) != 3:
        raise InputError(f"joint_names must name 3 wrist joints, got {list(joint_names)}")
    base = base if base is not None else load_wrist()
    jids = joint_ids(model, joint_names)
    sid = site_id(model, site)
    d = mujoco.MjData(model)
    d.qpos[:] = model.qpos0
    for jid in jids:
        d.qpos[model.jnt_qposadr[jid]] = 0.0
    mujoco.mj_kinematics(model, d)
    axes = np.array([d.xaxis[j] for j in jids])
    ranges = np.array([model.jnt_range[j] if model.jnt_limited[j] else (-np.inf, np.inf) for j in jids])
    stall = base.stall_torque.copy()
    for k, jid in enumerate(jids):
        for a in range(_nact(model)):
            if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[a, 0] == jid \
                    and model.actuator_forcelimited[a]:
                stall[k] = float(np.max(np.abs(model.actuator_forcerange[a])))
    return dataclasses.replace(
        base, joint_names=tuple(joint_names), axes=axes, ranges=ranges, tool_quat=d.site_xquat[sid].copy(),
        tool_pos=np.zeros(3), stall_torque=stall, source=f"MuJoCo model (site {site!r})")


def _nact(model) -> int:
    return int(model.nactuator)  # nu counts controls, nactuator actuators


def servo_inputs(model, jids) -> list[list[tuple[int, int]]]:
    """Per wrist joint, the ``(ctrl index, input bit)`` pairs of the actuators acting on it.

    Raises InputError when a joint has no actuator taking a position setpoint.
    """
    import mujoco

    out = []
    for jid in jids:
        pairs = []
        for a in range(_nact(model)):
            if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT or model.actuator_trnid[a, 0] != jid:
                continue
            spec, adr = int(model.actuator_ctrlspec[a]), int(model.actuator_ctrladr[a])
            i = 0
            for bit in (POS, VEL, FF):
                if spec & bit:
                    pairs.append((adr + i, bit))
                    i += 1
        if not any(bit == POS for _, bit in pairs):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, jid)
            raise InputError(f"joint {name!r} has no actuator taking a position setpoint: add "
                             f'<pid joint="{name}" input="pos vel ff" kp=.. kv=../> (or a <position> actuator)')
        out.append(pairs)
    return out
