"""The wrist as a MuJoCo model, built from a :class:`trajgen.robot.wrist.Wrist` and its :class:`sim.params.SimParams`.

A body ``mount`` carries the base orientation; bodies ``<name>_link`` nest inside it base to tool, each with
identity orientation in its parent, so a joint axis in its body frame equals its base-frame axis at zero (the
:mod:`trajgen.robot.wrist` convention) and the product of exponentials
:math:`R(q) = R_\\text{base} R_1 R_2 R_3 R_\\text{tool}` is exactly what MuJoCo computes. The tool frame is the site
``tool``. Links carry explicit inertials (mass, COM, principal moments); the gearbox appears as joint
``armature`` (reflected rotor inertia), ``damping`` and ``frictionloss``. Geoms are visual only (no contacts).

Servo model: one MuJoCo 4 ``pid`` actuator per joint with ``input="pos vel ff"`` (three controls each, so
``nu = 9``), force

.. math:: \\tau = \\operatorname{clamp}\\bigl(k_p (q_\\text{cmd} - q) + k_v (\\dot q_\\text{cmd} - \\dot q)
          + \\tau_\\text{ff},\\; \\pm\\tau_\\text{stall}\\bigr).

Why this one: a plain ``position`` actuator with ``kv`` damps the *actual* velocity, so on a moving target it lags
by :math:`k_v \\dot q / k_p` (4–6° here); the velocity setpoint removes that lag, and the ``ff`` input carries the
acceleration feed-forward a Dynamixel's "feedforward 2nd gain" provides. ``forcerange`` clamps at the stall torque,
so saturation is real and measurable from ``actuator_force``. ``dcmotor`` (back-EMF, speed-torque curve) was
considered; its drive compensates back-EMF until the voltage limit, which adds parameters we cannot check against
the servo's datasheet, so the verified limit is the stall torque plus the speed threshold of the report.
Integrator ``implicitfast`` keeps the velocity gain stable at the 1 ms step.
"""

from __future__ import annotations

import numpy as np

from sim.params import SimParams, sim_params_for
from trajgen.errors import InputError
from trajgen.robot import Wrist

GEOM_RGBA = ("0.25 0.45 0.8 1", "0.85 0.5 0.2 1", "0.3 0.7 0.35 1")


def _v(x) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(x))


def build_mjcf(wrist: Wrist, params: SimParams | None = None) -> str:
    """MJCF text of the wrist (MuJoCo ≥ 4.0.1): bodies, hinges, inertials, site ``tool``, ``pid`` servos.
    ``params`` default: :func:`sim.params.sim_params_for` the wrist."""
    p = params if params is not None else sim_params_for(wrist)
    check_inertia(wrist, p)
    g = "0 0 -9.81" if p.gravity else "0 0 0"
    lines = [
        '<mujoco model="trajgen_wrist">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{p.timestep:.17g}" integrator="implicitfast" gravity="{g}"/>',
        '  <visual><global offwidth="640" offheight="480"/><quality shadowsize="2048"/></visual>',
        '  <asset>',
        ('    <texture name="grid" type="2d" builtin="checker" rgb1=".2 .3 .4" rgb2=".1 .15 .2" '
         'width="256" height="256"/>'),
        '    <material name="grid" texture="grid" texrepeat="8 8" reflectance=".1"/>',
        '  </asset>',
        '  <worldbody>',
        '    <light pos="0.4 -0.4 0.8" dir="-0.4 0.4 -0.8" directional="true"/>',
        '    <geom name="floor" type="plane" size="0.4 0.4 0.01" material="grid" contype="0" conaffinity="0"/>',
        '    <camera name="side" pos="0.3 -0.3 0.36" xyaxes="1 1 0 -0.35 0.35 0.87" fovy="50"/>',
        ('    <geom name="base" type="cylinder" size="0.03 0.02" pos="0 0 0.02" rgba=".3 .3 .3 1" '
         'contype="0" conaffinity="0"/>'),
    ]
    lines.append(f'    <body name="mount" quat="{_v(wrist.base_quat)}">')
    indent = "      "
    for k, name in enumerate(wrist.joint_names):
        lo, hi = wrist.ranges[k]
        limited = np.isfinite(lo) and np.isfinite(hi)
        rng = f' range="{lo:.17g} {hi:.17g}"' if limited else ' limited="false"'
        nxt = p.joint_pos[k + 1] if k < 2 else p.tool_pos
        lines += [
            f'{indent}<body name="{name}_link" pos="{_v(p.joint_pos[k])}">',
            (f'{indent}  <joint name="{name}" type="hinge" axis="{_v(wrist.axes[k])}"{rng} '
             f'armature="{p.armature[k]:.17g}" damping="{p.damping[k]:.17g}" '
             f'frictionloss="{p.frictionloss[k]:.17g}"/>'),
            (f'{indent}  <inertial pos="{_v(p.link_com[k])}" mass="{p.link_mass[k]:.17g}" '
             f'diaginertia="{_v(p.link_inertia[k])}"/>'),
            (f'{indent}  <geom type="box" size="0.014 0.017 0.014" rgba="{GEOM_RGBA[k]}" contype="0" '
             'conaffinity="0"/>'),
        ]
        if np.linalg.norm(nxt) > 1e-6:
            lines.append(f'{indent}  <geom type="capsule" size="0.006" fromto="0 0 0 {_v(nxt)}" '
                         f'rgba="{GEOM_RGBA[k]}" contype="0" conaffinity="0"/>')
        indent += "  "
    lines += [
        f'{indent}<site name="tool" pos="{_v(p.tool_pos)}" quat="{_v(wrist.tool_quat)}" size="0.008"/>',
        (f'{indent}<geom type="box" size="0.03 0.003 0.003" pos="{_v(p.tool_pos)}" '
         f'quat="{_v(wrist.tool_quat)}" rgba=".9 .1 .1 1" contype="0" conaffinity="0"/>'),
    ]
    for _ in range(4):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines += ["  </worldbody>", "  <actuator>"]
    for k, name in enumerate(wrist.joint_names):
        s = p.stall_torque[k]
        lines.append(f'    <pid name="{name}_servo" joint="{name}" input="pos vel ff" kp="{p.kp[k]:.17g}" '
                     f'kv="{p.kv[k]:.17g}" forcelimited="true" forcerange="{-s:.17g} {s:.17g}"/>')
    lines += ["  </actuator>", "</mujoco>"]
    return "\n".join(lines) + "\n"


def check_inertia(wrist: Wrist, params: SimParams) -> None:
    """Each link's principal moments satisfy the triangle inequality (A + B ≥ C in every order), as MuJoCo requires
    of a rigid body (it compares exactly, as here); else one InputError line naming the link."""
    for k, moments in enumerate(np.asarray(params.link_inertia, float)):
        c = int(np.argmax(moments))
        a, b = (float(moments[i]) for i in range(3) if i != c)
        if a + b < moments[c]:
            shown = ", ".join(f"{float(v):g}" for v in moments)
            name = wrist.joint_names[k]
            raise InputError(f"{params.source}: link {name}_link (joint {name!r}, simulation.links[{k}]) has inertia "
                             f"[{shown}] kg·m², which breaks the triangle inequality: {moments[c]:g} is more than the "
                             f"other two moments together ({a + b:g}), which no rigid body has and MuJoCo refuses; "
                             "correct the principal moments so that each is at most the sum of the other two")


def build_model(wrist: Wrist, params: SimParams | None = None):
    """Compiled ``mujoco.MjModel`` of ``build_mjcf``."""
    import mujoco

    return mujoco.MjModel.from_xml_string(build_mjcf(wrist, params))
