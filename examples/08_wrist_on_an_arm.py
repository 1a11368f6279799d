"""A roll–pitch–roll wrist on an arm, end to end: model → wrist → plan → MuJoCo verification.

The model is written here, after the Trossen ViperX 300 s of MuJoCo Menagerie: a waist and a two-link arm
(shoulder, elbow) carry a proper-Euler wrist — ``forearm_roll`` about x, ``wrist_angle`` about y,
``wrist_rotate`` about x — and a ``home`` keyframe poses the arm. The arm's servos are ``position``
actuators; the wrist's take a position and a velocity setpoint (``pid input="pos vel"``), so the verifier feeds
the planned joint rate as velocity feed-forward.

The same steps on the command line, with the files this script writes::

    trajgen plan OUT/waypoints.yaml --rate 500 --model OUT/arm.xml \\
        --joints forearm_roll,wrist_angle,wrist_rotate --site pinch --keyframe home -o OUT/plan.csv
    trajgen verify OUT/plan.csv --model OUT/arm.xml \\
        --joints forearm_roll,wrist_angle,wrist_rotate --site pinch --keyframe home

Run: ``python examples/08_wrist_on_an_arm.py [OUT]`` (default ``out/08_wrist_on_an_arm``); needs the ``sim`` extra.
"""

import sys
from pathlib import Path

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

ARM = """
<mujoco model="rpr_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <light pos="0 -1 1.5" dir="0 1 -1"/>
    <geom name="floor" type="plane" size="1 1 0.01" rgba=".3 .35 .4 1"/>
    <body name="base_link" pos="0 0 0.05">
      <geom type="cylinder" size="0.06 0.05" mass="1.5"/>
      <body name="shoulder_link" pos="0 0 0.08">
        <joint name="waist" axis="0 0 1" range="-3.1 3.1" armature="0.02" damping="1"/>
        <geom type="cylinder" size="0.04 0.03" mass="0.5"/>
        <body name="upper_arm_link" pos="0 0 0.04">
          <joint name="shoulder" axis="0 1 0" range="-1.85 1.26" armature="0.02" damping="1"/>
          <geom type="capsule" fromto="0 0 0 0.06 0 0.3" size="0.025" mass="0.8"/>
          <body name="upper_forearm_link" pos="0.06 0 0.3">
            <joint name="elbow" axis="0 1 0" range="-1.76 1.6" armature="0.02" damping="1"/>
            <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5"/>
            <body name="lower_forearm_link" pos="0.2 0 0">
              <joint name="forearm_roll" axis="1 0 0" range="-3.14 3.14" armature="0.002" damping="0.02"/>
              <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.018" mass="0.2"/>
              <body name="wrist_link" pos="0.1 0 0">
                <joint name="wrist_angle" axis="0 1 0" range="-1.75 2.15" armature="0.002" damping="0.02"/>
                <geom type="box" size="0.025 0.02 0.02" mass="0.12"/>
                <body name="gripper_link" pos="0.065 0 0">
                  <joint name="wrist_rotate" axis="1 0 0" range="-3.14 3.14" armature="0.002" damping="0.02"/>
                  <geom type="box" size="0.02 0.04 0.012" mass="0.1"/>
                  <site name="pinch" pos="0.08 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="waist" joint="waist" kp="400" kv="20" forcerange="-15 15"/>
    <position name="shoulder" joint="shoulder" kp="1500" kv="40" forcerange="-40 40"/>
    <position name="elbow" joint="elbow" kp="1000" kv="30" forcerange="-30 30"/>
    <pid name="forearm_roll" joint="forearm_roll" input="pos vel" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
    <pid name="wrist_angle" joint="wrist_angle" input="pos vel" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
    <pid name="wrist_rotate" joint="wrist_rotate" input="pos vel" kp="60" kv="0.9" forcerange="-4.1 4.1"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 -0.96 1.16 0 -0.3 0" ctrl="0 -0.96 1.16 0 0 -0.3 0 0 0"/>
  </keyframe>
</mujoco>
"""
JOINTS = ["forearm_roll", "wrist_angle", "wrist_rotate"]


def main(out: Path) -> int:
    import mujoco

    import sim
    import trajgen
    from trajgen.app.cli import main as cli

    out.mkdir(parents=True, exist_ok=True)
    (out / "arm.xml").write_text(ARM)
    model = mujoco.MjModel.from_xml_path(str(out / "arm.xml"))
    wrist = sim.wrist_from_mujoco(model, JOINTS, "pinch", keyframe="home")
    print(f"wrist: {wrist.family} wrist, axes {np.round(wrist.axes, 6).tolist()} in its base (the forearm), "
          f"which the home keyframe tilts to {np.round(wrist.base_quat, 4).tolist()}")

    # the gripper at home, then turned about its own axes (intrinsic), always with wrist_angle well off 0
    home = Rotation.from_quat(trajgen.kinematics.forward_kinematics(wrist, [0, -0.3, 0])[0], scalar_first=True)
    turns = Rotation.from_euler("XYZ", [[0, 0, 0], [40, -25, 0], [-30, -35, 20], [60, -10, -15], [0, 0, 0]],
                                degrees=True)
    quats = (home * turns).as_quat(scalar_first=True)
    (out / "waypoints.yaml").write_text(yaml.safe_dump({
        "waypoints": [{"quat": [round(float(x), 12) for x in q]} for q in quats],
        "limits": {"max_angular_velocity": 1.5, "max_angular_acceleration": 6.0}}))
    flags = ["--model", str(out / "arm.xml"), "--joints", ",".join(JOINTS), "--site", "pinch", "--keyframe", "home"]
    code = cli(["plan", str(out / "waypoints.yaml"), "--rate", "500", "-o", str(out / "plan.csv"), *flags])
    if code:
        return code
    traj = trajgen.Trajectory.load(out / "plan.csv")
    print(f"plan: {len(traj)} samples, {traj.duration:.2f} s; wrist_angle stays within "
          f"[{np.degrees(traj.joints[:, 1].min()):.1f}, {np.degrees(traj.joints[:, 1].max()):.1f}] deg "
          "(its singularity is 0)")
    return cli(["verify", str(out / "plan.csv"), "--json", str(out / "verify.json"), *flags])


if __name__ == "__main__":
    raise SystemExit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/08_wrist_on_an_arm")))
