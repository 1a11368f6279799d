# The 3-DOF serial wrist that trajgen plans for and that `trajgen verify` simulates in MuJoCo.
#
# Kinematics (orientation only): with w1, w2, w3 the joint axes in the base (world) frame at the zero
# configuration and R_tool the tool orientation at zero, the tool orientation is the product of exponentials
#     R(q) = Rot(w1, q1) · Rot(w2, q2) · Rot(w3, q3) · R_tool.
# The three axes must be mutually orthogonal (a Tait–Bryan wrist). Its only singularity is the middle joint at
# ±90°, where the first and third axes line up (det J = ±cos q2 = 0). Home (all joints 0) is the
# configuration farthest from it: every orientation within 90° of home has |q2| ≤ 90° (the angle between
# R·w3 and w1 changes by at most the rotation angle), so the default wrist reaches all of them, and the only
# singular ones lie exactly on the 90° boundary (pure ±90° pitch). Paths closer than `singularity_margin_deg`
# to it are refused by trajgen.robot.kinematics.annotate.
#
# Units: SI; angles in this file are in degrees only where the key says `_deg`.

# Joints from base to tool: exactly three. Default yaw (z) – pitch (y) – roll (x).
joints:
  - name: yaw                      # joint name, also used as the MuJoCo joint name
    axis: [0, 0, 1]                # unit axis in the base frame at the zero configuration
    range_deg: [-270, 270]         # joint range; wider than ±180° so a path may cross yaw = ±180° (multi-turn mode)
    pos_m: [0, 0, 0.04]            # joint/body origin in the parent body frame (geometry only, not orientation)
    link:                          # the body this joint moves (servo horn + bracket + the next servo)
      mass_kg: 0.25                # kg
      com_m: [0, 0, 0.03]          # centre of mass in the body frame, m
      inertia_kg_m2: [1.6e-4, 1.6e-4, 1.0e-4]  # principal moments about the COM along the body axes, kg·m²
  - name: pitch
    axis: [0, 1, 0]
    range_deg: [-100, 100]         # covers ±90°; |q2| = 90° is the singularity (see above)
    pos_m: [0, 0, 0.06]
    link:
      mass_kg: 0.20
      com_m: [0, 0, 0.03]
      inertia_kg_m2: [1.2e-4, 1.2e-4, 0.8e-4]
  - name: roll
    axis: [1, 0, 0]
    range_deg: [-270, 270]
    pos_m: [0, 0, 0.06]
    link:
      mass_kg: 0.10                # roll flange + tool
      com_m: [0.02, 0, 0]
      inertia_kg_m2: [3.0e-5, 5.0e-5, 5.0e-5]

# Tool (end-effector) frame relative to the last body: the site "tool" in MuJoCo.
tool:
  pos_m: [0.05, 0, 0]              # m
  quat_wxyz: [1, 0, 0, 0]          # unit quaternion, scalar first; normalised on load

# Planning limits per joint (a number for all three, or a list of 3), enforced on the control-rate samples.
limits:
  joint_velocity: 4.0              # rad/s, below the servo's no-load speed
  joint_acceleration: 40.0         # rad/s²
  joint_jerk: 2000.0               # rad/s³

# Servo: Dynamixel XM430-W350 class, one per joint (scalars apply to all three joints, or give a list of 3).
servo:
  stall_torque_nm: 4.1             # N·m at 12 V; the actuator force is clamped here, so saturation is real
  no_load_speed_rad_s: 4.8         # rad/s (46 rev/min at 12 V)
  armature_kg_m2: 2.0e-3           # rotor inertia reflected through the 353.5:1 gearbox, kg·m²
  damping_nm_s_rad: 0.02           # viscous gearbox friction, N·m·s/rad
  frictionloss_nm: 0.01            # dry (Coulomb) gearbox friction, N·m
  kp_nm_rad: 60.0                  # position gain of the servo's PD loop, N·m/rad
  kv_nm_s_rad: 0.9                 # velocity-error gain, N·m·s/rad; joint inertia at home 2.0–2.8e-3 kg·m² gives
                                   # ζ ≈ 1.1–1.3 and a ≈ 25 Hz closed loop with kp (max error 0.2° at 500 Hz)
  acceleration_feedforward: true   # add (constant joint inertia at home) × commanded joint acceleration as torque

# Kinematic margin: annotate() refuses samples whose middle joint is closer than this to its singular value.
singularity_margin_deg: 5.0

# Pass/fail thresholds of `trajgen verify`.
thresholds:
  max_orientation_error_deg: 1.0   # geodesic angle between commanded q and the simulated tool orientation
  torque_limit_nm: 3.5             # peak actuator torque allowed on any joint, N·m (≤ stall torque)
  speed_limit_rad_s: 4.8           # peak joint speed allowed, rad/s (the servo's no-load speed)
  max_saturated_fraction: 0.0      # fraction of the run any actuator may sit at the stall torque, 0..1

# Physics.
simulation:
  timestep_s: 0.001                # MuJoCo step; commands are held (zero-order hold) between control samples
  gravity: true                    # gravity along −z of the base frame
