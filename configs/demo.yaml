# The `trajgen demo` motion: a pick-and-place style tour of the shipped yaw–pitch–roll wrist
# (configs/wrist.yaml), untimed — the planner times it from the limits below and the wrist's joint limits.
#
# Angles: intrinsic ZYX Euler (yaw about z, then pitch about y, then roll about x), degrees.
# Features: a dwell (hold 1 s at waypoint 5, "grasp"), a near-180° turn (yaw −88° → +88°, a 176° rotation
# about z, waypoints 5 → 6), pitch kept ≤ 60° (≥ 30° from the ±90° singularity), roll out to ±80°.
# `trajgen plan configs/demo.yaml --rate 500 --wrist configs/wrist.yaml -o out.csv` plans the same motion.
name: demo
description: 13-waypoint wrist tour with a dwell and a 176-degree turn, timed from limits
rate: 500                                   # Hz, the servo bus rate (configs/servos.yaml)
limits:
  max_angular_velocity: 2.5                     # rad/s, |ω| of the tool
  max_angular_acceleration: 10.0                # rad/s², |α| of the tool
waypoints:
  - {euler: [0, 0, 0], seq: ZYX, degrees: true, label: home}
  - {euler: [0, 35, 0], seq: ZYX, degrees: true, label: look-down}
  - {euler: [40, 35, 25], seq: ZYX, degrees: true, label: approach-A}
  - {euler: [70, -20, 40], seq: ZYX, degrees: true, label: over-A}
  - {euler: [20, -45, 0], seq: ZYX, degrees: true, label: tilt-back}
  - {euler: [-88, 0, 0], seq: ZYX, degrees: true, dwell: 1.0, label: grasp}
  - {euler: [88, 0, 0], seq: ZYX, degrees: true, label: turn-176}
  - {euler: [60, 50, -30], seq: ZYX, degrees: true, label: place-B}
  - {euler: [0, 60, 0], seq: ZYX, degrees: true, label: steep-pitch}
  - {euler: [-40, 20, 80], seq: ZYX, degrees: true, label: roll-out}
  - {euler: [-30, -30, -60], seq: ZYX, degrees: true, label: roll-back}
  - {euler: [10, -10, 30], seq: ZYX, degrees: true, label: settle}
  - {euler: [0, 0, 0], seq: ZYX, degrees: true, label: home-again}
