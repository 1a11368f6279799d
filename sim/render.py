"""Pictures of a verification: an offscreen MP4 of the wrist and a commanded-vs-simulated tracking plot.

Headless rendering needs an OpenGL backend chosen *before* ``mujoco`` is first imported: without a display,
``MUJOCO_GL`` is ``egl`` unless the user set it (:func:`trajgen.extras.require`, which imports MuJoCo). On Debian the libraries are
``apt-get install -y libegl1 libgl1-mesa-dri libopengl0 libosmesa6``. Both outputs are written atomically.
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np

from trajgen import Trajectory
from trajgen.errors import InputError
from trajgen.extras import require
from trajgen.io import write_atomic
from trajgen.robot import Wrist


def gl_available() -> tuple[bool, str]:
    """Whether an offscreen MuJoCo renderer can be created here, and why not."""
    try:
        import mujoco

        m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='.1'/></worldbody></mujoco>")
        with mujoco.Renderer(m, 16, 16) as r:
            r.render()
        return True, ""
    except Exception as exc:
        return False, f"no OpenGL backend for MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} ({exc})"


def render_video(report_or_trajectory, wrist: Wrist, path, fps: int = 30, *, model=None,
                 width: int = 640, height: int = 480, camera: str | None = "side") -> Path:
    """Write an MP4 of the wrist moving: the simulated joints of a :class:`~sim.verify.VerifyReport`, or the
    commanded joints of a :class:`Trajectory` (annotated for ``wrist`` when it has none), at ``fps``."""
    import mujoco

    imageio = require("imageio.v2", "the wrist video")

    from sim.model import build_model
    from sim.mujoco_wrist import joint_ids, posed_data
    from trajgen.robot import annotate

    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise InputError(f"video {path} must be an .mp4 file")
    src = report_or_trajectory
    if isinstance(src, Trajectory):
        traj = src if src.has_joints else annotate(src, wrist)
        t, joints, names, keyframe = traj.t - traj.t[0], traj.joints, wrist.joint_names, None
    else:
        t, joints, names, keyframe = src.t, src.joints_sim, src.joint_names, src.keyframe
    m = build_model(wrist) if model is None else model
    if camera is not None and mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
        camera = None
    qadr = [m.jnt_qposadr[j] for j in joint_ids(m, names)]
    d = posed_data(m, keyframe)                 # the rest of a user's model as it was simulated
    frame_t = np.arange(0.0, t[-1] + 1e-9, 1.0 / fps)
    idx = np.clip(np.searchsorted(t, frame_t), 0, len(t) - 1)
    ok, why = gl_available()
    if not ok:
        raise InputError(f"cannot render {path}: {why}; install libegl1 libgl1-mesa-dri or set MUJOCO_GL")
    width = min(width, m.vis.global_.offwidth)
    height = min(height, m.vis.global_.offheight)
    frames = []
    with mujoco.Renderer(m, height, width) as renderer:
        for k in idx:
            d.qpos[qadr] = joints[k]
            mujoco.mj_forward(m, d)
            renderer.update_scene(d, camera=camera if camera is not None else -1)
            frames.append(renderer.render().copy())
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"cannot write {path}: folder {folder} does not exist")
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp) / "video.mp4"
        imageio.mimwrite(tmp_path, frames, fps=fps, macro_block_size=8)
        write_atomic(path, tmp_path.read_bytes())
    return path


def plot_tracking(report, path) -> Path:
    """PNG: commanded vs simulated joint angles, orientation error with its threshold, and joint torques."""
    matplotlib = require("matplotlib", "the tracking plot")

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise InputError(f"plot {path} must be a .png file")
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    colors = ("C0", "C1", "C2")
    for k, name in enumerate(report.joint_names):
        axes[0].plot(report.t, np.degrees(report.joints_cmd[:, k]), color=colors[k], lw=1.5, label=f"{name} cmd")
        axes[0].plot(report.t, np.degrees(report.joints_sim[:, k]), color=colors[k], lw=1, ls="--",
                     label=f"{name} sim")
        axes[2].plot(report.t, report.torque[:, k], color=colors[k], lw=1, label=name)
    axes[0].set_ylabel("joint angle (deg)")
    axes[0].legend(ncol=3, fontsize=8)
    axes[1].plot(report.t, report.error_deg, color="k", lw=1)
    axes[1].axhline(report.limits["max_orientation_error_deg"], color="r", ls=":", label="threshold")
    axes[1].set_ylabel("orientation error (deg)")
    axes[1].legend(fontsize=8)
    for s in (1, -1):
        axes[2].axhline(s * report.limits["max_torque"], color="r", ls=":")
    axes[2].set_ylabel("torque (N·m)")
    axes[2].set_xlabel("time (s)")
    axes[2].legend(ncol=3, fontsize=8)
    import textwrap

    verdict = "PASS" if report.passed else "FAIL: " + "; ".join(report.reasons)
    title = (f"max error {report.peak_orientation_error_deg:.3f} deg, RMS {report.rms_orientation_error_deg:.3f} "
             f"deg — {verdict}")
    fig.suptitle("\n".join(textwrap.wrap(title, 130)), fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    write_atomic(path, buf.getvalue())
    return path
