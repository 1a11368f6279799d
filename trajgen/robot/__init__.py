"""The robot wrist: its description (joints, axes, ranges, limits, base and tool frames), its family
(Tait–Bryan or proper Euler) and its exact orientation kinematics."""

from trajgen.robot.families import PROPER_EULER, TAIT_BRYAN
from trajgen.robot.kinematics import (
    annotate,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
    jacobian_ddot,
    jacobian_dot,
    joint_rates,
    singularity_distance,
    trajectory_from_joints,
)
from trajgen.robot.wrist import Wrist, load_wrist

__all__ = ["PROPER_EULER", "TAIT_BRYAN", "Wrist", "annotate", "forward_kinematics", "inverse_kinematics",
           "jacobian", "jacobian_ddot", "jacobian_dot", "joint_rates", "load_wrist", "singularity_distance",
           "trajectory_from_joints"]
