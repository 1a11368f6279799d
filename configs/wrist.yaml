# The 3-DOF serial wrist that trajgen plans for and that `trajgen verify` simulates in MuJoCo.
#
# Kinematics (orientation only): with w1, w2, w3 the joint axes in the base frame at the zero configuration,
# R_base the base's orientation in the world and R_tool the tool orientation at zero, the tool orientation is
# the product of exponentials
#     R(q) = R_base · Rot(w1, q1) · Rot(w2, q2) · Rot(w3, q3) · R_tool.
# The axes form one of two wrist families:
#   tait_bryan    three mutually orthogonal axes (yaw–pitch–roll z, y, x; this file). Singular with the middle
#                 joint at ±90°, where the first and third axes line up (det J = ±cos q2). Home (all joints 0)
#                 is farthest from it.
#   proper_euler  first and third axes parallel at zero, the middle orthogonal (roll–pitch–roll x, y, x, as on
#                 PUMA, KUKA/ABB A4–A6, Stäubli, Dynamixel arms). Singular with the middle joint at 0 or ±180°
#                 (det J = ±sin q2), which is its zero pose: start paths with the middle joint bent.
#     e.g. joints x, y, x: axis [1, 0, 0], [0, 1, 0], [1, 0, 0]
# Any other arrangement is refused. Near the singularity joint speeds grow like |ω| / |det J|: the planner
# slows the path down so every joint keeps `limits`, and refuses a path that comes closer than
# `singularity_margin_deg` (one line naming the sample and its time).
#
# Everything trajgen plans with sits at the top level; `simulation:` belongs to the MuJoCo verifier (sim) and
# trajgen's planner does not read it. Units: SI; angles in degrees only where the key says `_deg`.

family: tait_bryan                 # optional: tait_bryan or proper_euler, checked against the axes

# Joints from base to tool: exactly three. Default yaw (z) – pitch (y) – roll (x).
joints:
  - name: yaw                      # joint name, also the MuJoCo joint name and the servos.yaml joint name
    axis: [0, 0, 1]                # unit axis in the base frame at the zero configuration
    range_deg: [-270, 270]         # joint range; wider than ±180° so a path may cross yaw = ±180° (multi-turn mode)
    home_deg: 0                    # optional (default 0): the pose a path starts nearest (which IK branch and
                                   # turn); give a proper-Euler wrist's middle joint a bent home, e.g. -20
  - name: pitch
    axis: [0, 1, 0]
    range_deg: [-100, 100]         # covers ±90°; |q2| = 90° is the singularity (see above)
  - name: roll
    axis: [1, 0, 0]
    range_deg: [-270, 270]

base:
  quat_wxyz: [1, 0, 0, 0]          # base (mount) orientation in the world, unit quaternion, scalar first

tool:
  quat_wxyz: [1, 0, 0, 0]          # tool frame relative to the last joint's frame at zero; normalised on load

# Planning limits per joint (a number for all three, or a list of 3), enforced on the control-rate samples.
limits:
  max_joint_velocity: 4.0          # rad/s, below the servo's no-load speed
  max_joint_acceleration: 40.0     # rad/s²
  max_joint_jerk: 2000.0           # rad/s³

# Kinematic margin: trajgen refuses samples whose middle joint is closer than this to its singular value.
singularity_margin_deg: 5.0

# ---- MuJoCo verification (read by sim.load_sim_params; trajgen's planner ignores this section) ----------
simulation:
  timestep: 0.001                  # MuJoCo step; commands are held (zero-order hold) between control samples
  gravity: true                    # gravity along −z of the world

  # Links, one per joint in the order of `joints`: the body each joint moves (servo horn + bracket + next servo).
  links:
    - pos: [0, 0, 0.04]            # joint/body origin in the parent body frame (geometry only, not orientation)
      mass: 0.25                   # kg
      com: [0, 0, 0.03]            # centre of mass in the body frame, m
      inertia: [1.6e-4, 1.6e-4, 1.0e-4]  # principal moments about the COM along the body axes, kg·m²
    - pos: [0, 0, 0.06]
      mass: 0.20
      com: [0, 0, 0.03]
      inertia: [1.2e-4, 1.2e-4, 0.8e-4]
    - pos: [0, 0, 0.06]
      mass: 0.10                   # roll flange + tool
      com: [0.02, 0, 0]
      inertia: [3.0e-5, 5.0e-5, 5.0e-5]
  tool_pos: [0.05, 0, 0]           # tool site in the last body frame, m (the site "tool" in MuJoCo)

  # Servo: Dynamixel XM430-W350 class, one per joint (scalars apply to all three joints, or give a list of 3).
  servo:
    stall_torque: 4.1              # N·m at 12 V; the actuator force is clamped here, so saturation is real
    no_load_speed: 4.8             # rad/s (46 rev/min at 12 V)
    armature: 2.0e-3               # rotor inertia reflected through the 353.5:1 gearbox, kg·m²
    damping: 0.02                  # viscous gearbox friction, N·m·s/rad
    frictionloss: 0.01             # dry (Coulomb) gearbox friction, N·m
    kp: 60.0                       # position gain of the servo's PD loop, N·m/rad
    kv: 0.9                        # velocity-error gain, N·m·s/rad; joint inertia at home 2.0–2.8e-3 kg·m² gives
                                   # ζ ≈ 1.1–1.3 and a ≈ 25 Hz closed loop with kp (max error 0.2° at 500 Hz)
    acceleration_feedforward: true # add (constant joint inertia at home) × commanded joint acceleration as torque,
                                   # on this wrist and on any model actuator taking a feed-forward input

  # Pass/fail thresholds of `trajgen verify` (also applied to a user's MuJoCo model).
  thresholds:
    max_orientation_error_deg: 1.0 # geodesic angle between commanded q and the simulated tool orientation
    max_torque: 3.5                # peak actuator torque allowed on any wrist joint, N·m (≤ stall torque)
    max_joint_velocity: 4.8        # peak joint velocity allowed, rad/s (the servo's no-load speed)
    max_saturated_fraction: 0.0    # fraction of the run any wrist actuator may sit at its force limit, 0..1
