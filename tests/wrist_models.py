"""MuJoCo models written for the wrist tests: both wrist families, on the ground and on an arm."""

from __future__ import annotations

#: a roll–pitch–roll (x–y–x) wrist on a two-link arm posed by its ``home`` keyframe, after the Trossen
#: ViperX 300 s (forearm_roll about x, wrist_angle about y, wrist_rotate about x). The wrist's servos take
#: what real ones take: position only, position + velocity, position + velocity + feed-forward.
XYX_ARM = """
<mujoco model="xyx_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <body name="base_link" pos="0 0 0.1">
      <geom type="cylinder" size="0.04 0.03" mass="1.0"/>
      <body name="upper_arm_link" pos="0 0 0.08" quat="0.9659258 0 0 0.2588190">
        <joint name="shoulder" axis="0 1 0" range="-1.9 1.9" armature="0.01" damping="0.5"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.6"/>
        <body name="forearm_link" pos="0.2 0 0">
          <joint name="elbow" axis="0 1 0" range="-2.1 1.6" armature="0.01" damping="0.5"/>
          <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.018" mass="0.4"/>
          <body name="lower_forearm_link" pos="0.2 0 0">
            <joint name="forearm_roll" axis="1 0 0" range="-3.14 3.14" armature="0.002" damping="0.02"/>
            <geom type="capsule" fromto="0 0 0 0.06 0 0" size="0.016" mass="0.15"/>
            <body name="wrist_link" pos="0.06 0 0">
              <joint name="wrist_angle" axis="0 1 0" range="-1.75 2.15" armature="0.002" damping="0.02"/>
              <geom type="box" size="0.02 0.015 0.015" mass="0.1"/>
              <body name="gripper_link" pos="0.05 0 0">
                <joint name="wrist_rotate" axis="1 0 0" range="-3.14 3.14" armature="0.002" damping="0.02"/>
                <geom type="box" size="0.02 0.03 0.01" mass="0.08"/>
                <site name="pinch" pos="0.06 0 0" quat="0.9238795 0 0.3826834 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="shoulder" joint="shoulder" kp="800" kv="20" forcerange="-20 20"/>
    <position name="elbow" joint="elbow" kp="600" kv="15" forcerange="-15 15"/>
    <position name="forearm_roll" joint="forearm_roll" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
    <pid name="wrist_angle" joint="wrist_angle" input="pos vel" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
    <pid name="wrist_rotate" joint="wrist_rotate" input="pos vel ff" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0.4 -0.9 0 -0.5 0" ctrl="0.4 -0.9 0 -0.5 0 0 0 0"/>
    <key name="folded" qpos="1.2 -2.0 0.3 -0.8 0.2" ctrl="1.2 -2.0 0.3 -0.8 0 0.2 0 0"/>
  </keyframe>
</mujoco>
"""
XYX_JOINTS = ["forearm_roll", "wrist_angle", "wrist_rotate"]


def wrist_xml(axes, *, refs=(0.0, 0.0, 0.0), mount_quat="1 0 0 0", body_quats=("1 0 0 0",) * 3,
              site_quat="1 0 0 0") -> str:
    """A bare wrist of three hinges with the given axes (in their bodies' frames), rotated bodies, joint
    ``ref`` offsets and a rotated tool site ``tool``; servo-like armature and pid servos on all three."""
    joints = ""
    close = ""
    for k, (axis, ref, quat) in enumerate(zip(axes, refs, body_quats, strict=True)):
        joints += (f'<body name="b{k}" pos="0 0 0.05" quat="{quat}">'
                   f'<joint name="j{k}" axis="{" ".join(map(str, axis))}" ref="{ref}" armature="0.002" damping="0.02"/>'
                   f'<geom type="box" size="0.02 0.02 0.02" mass="0.1"/>')
        close += "</body>"
    return f"""
<mujoco model="wrist">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <body name="mount" pos="0.1 0 0.3" quat="{mount_quat}">
      <geom type="box" size=".02 .02 .02" mass="0.3"/>
      {joints}<site name="tool" pos="0 0 0.02" quat="{site_quat}"/>{close}
    </body>
  </worldbody>
  <actuator>
    <pid joint="j0" input="pos vel ff" kp="60" kv="0.9"/>
    <pid joint="j1" input="pos vel ff" kp="60" kv="0.9"/>
    <pid joint="j2" input="pos vel ff" kp="60" kv="0.9"/>
  </actuator>
</mujoco>
"""
