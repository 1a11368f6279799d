"""Use your own MuJoCo model as the wrist: name its three hinge joints and the tool site, plan, simulate.

The model below is a roll–pitch–yaw (Tait–Bryan) wrist written from scratch (joint names of your choosing,
actuators of type ``pid`` taking position, velocity and feed-forward). ``sim.wrist_from_mujoco`` reads the
joint axes, ranges and tool orientation from the compiled model; the planning limits and the verifier's
pass/fail thresholds come from the shipped configs/wrist.yaml, the servos and inertias from the model itself.
For a roll–pitch–roll wrist on an arm posed by a keyframe see ``08_wrist_on_an_arm.py``. Needs the ``sim``
extra.
"""
import numpy as np
from scipy.spatial.transform import Rotation

import trajgen

MJCF = """
<mujoco model="my_wrist">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <body name="l1" pos="0 0 0.05">
      <joint name="roll_a" type="hinge" axis="1 0 0" range="-4 4" armature="0.002" damping="0.02"/>
      <geom type="box" size="0.02 0.02 0.02" mass="0.2"/>
      <body name="l2" pos="0 0 0.05">
        <joint name="pitch_b" type="hinge" axis="0 1 0" range="-1.7 1.7" armature="0.002" damping="0.02"/>
        <geom type="box" size="0.02 0.02 0.02" mass="0.15"/>
        <body name="l3" pos="0 0 0.05">
          <joint name="yaw_c" type="hinge" axis="0 0 1" range="-4 4" armature="0.002" damping="0.02"/>
          <geom type="box" size="0.015 0.015 0.015" mass="0.1"/>
          <site name="flange" pos="0 0 0.03"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <pid name="a1" joint="roll_a" input="pos vel ff" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
    <pid name="a2" joint="pitch_b" input="pos vel ff" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
    <pid name="a3" joint="yaw_c" input="pos vel ff" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
  </actuator>
</mujoco>
"""


def main():
    import mujoco

    from sim import verify, wrist_from_mujoco

    model = mujoco.MjModel.from_xml_string(MJCF)
    joints = ["roll_a", "pitch_b", "yaw_c"]
    wrist = wrist_from_mujoco(model, joints, site="flange")     # joint names → trajgen kinematics
    print(f"wrist from the model: axes {wrist.axes.tolist()}, tool quat {np.round(wrist.tool_quat, 4).tolist()}")
    quats = Rotation.from_euler("XYZ", [[0, 0, 0], [40, 20, 0], [-30, 35, 60], [0, 0, 0]], degrees=True)
    traj = trajgen.plan(quats.as_quat(scalar_first=True), rate=500, max_angular_velocity=2.0,
                        max_angular_acceleration=8.0, wrist=wrist)
    report = verify(traj, wrist, model=model, joint_names=joints, site="flange")
    print(f"{len(traj)} samples, {traj.duration:.2f} s: {'PASS' if report.passed else 'FAIL'}, max orientation "
          f"error {report.peak_orientation_error_deg:.3f} deg, peak torque {report.peak_torque_overall:.3f} N·m")
    return 0 if report.passed else 1


if __name__ == "__main__":
    raise SystemExit(main())
