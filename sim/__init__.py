"""MuJoCo verification of trajgen trajectories on a simulated wrist (imports trajgen, never drivers).

``MUJOCO_GL`` defaults to ``egl`` (headless) when no display is available; it must be set before ``mujoco``
is first imported, so :func:`trajgen.extras.require` sets it as it imports MuJoCo, below.
"""

from trajgen.extras import require

require("mujoco", "sim (MuJoCo verification)")

from sim.mujoco_wrist import wrist_from_mujoco  # noqa: E402
from sim.params import SimParams, load_sim_params, sim_params_for  # noqa: E402
from sim.verify import VerifyReport, verify  # noqa: E402
from sim.verify_many import verify_many  # noqa: E402

__all__ = ["SimParams", "VerifyReport", "load_sim_params", "sim_params_for", "verify", "verify_many",
           "wrist_from_mujoco"]
