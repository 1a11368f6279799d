"""The robot wrist: its description (joints, axes, ranges, limits) and its exact orientation kinematics."""
