"""Follow a synthetic teleoperation signal on emulated servos, live: a hand-held leader sends its orientation
at 60 Hz (with a tremor and two sudden jumps); the online generator turns it into a jerk-limited wrist motion
at 200 Hz, streamed to three emulated Dynamixel servos through the real SDK.

``python examples/10_follow_teleop.py [--figure out/follow_teleop.png]`` prints the stream report and, with
``--figure`` (matplotlib), plots the target against the output and |ω| against its limit. From the command
line the same follows a live source: ``producer | trajgen stream --follow - --emulate``.
"""
import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

import trajgen
from drivers.bus import DynamixelBus
from drivers.config import load_servos
from drivers.emulator import Emulator
from drivers.follow import Follower, default_limits
from drivers.limits import joint_limits
from trajgen.robot.kinematics import forward_kinematics

LEADER_RATE, DURATION, RATE = 60.0, 4.0, 200.0        # Hz, s, Hz


def leader(t):
    """The leader's pose as joint angles: slow sweeps, a 9 Hz tremor, jumps at 1.5 s and 2.8 s."""
    j = np.array([0.5 * np.sin(1.4 * t), 0.35 * np.sin(0.9 * t + 0.3), 0.6 * np.sin(1.1 * t)])
    j += 0.01 * np.sin(2 * np.pi * 9.0 * t)
    return j + (t > 1.5) * np.array([0.25, -0.1, 0.0]) + (t > 2.8) * np.array([-0.3, 0.0, 0.4])


class LeaderSource:
    """The leader's messages, each released at its wall time (the follower polls once a cycle)."""

    sender, senders_rejected, ended = "leader", 0, False

    def __init__(self, wrist):
        self.times = np.arange(0.0, DURATION, 1.0 / LEADER_RATE)
        self.quats = forward_kinematics(wrist, np.array([leader(t) for t in self.times]))
        self.t0, self.next, self.sent = None, 0, []

    def poll(self):
        now = time.perf_counter()
        self.t0 = now if self.t0 is None else self.t0
        out = []
        while self.next < len(self.times) and self.times[self.next] <= now - self.t0:
            q = self.quats[self.next]
            out.append((now, json.dumps({"quat": q.tolist()}).encode()))
            self.sent.append((now - self.t0, q))
            self.next += 1
        self.ended = self.next == len(self.times)
        return out


class Recording(trajgen.OnlineGenerator):
    """The generator, keeping every sample it returns (for the figure)."""

    def step(self):
        self.samples.append(super().step())
        return self.samples[-1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", default=None, help="write target against output (PNG, needs matplotlib)")
    args = ap.parse_args()
    wrist = trajgen.load_wrist()
    cfg = load_servos(trajgen.config_path("servos.yaml")).replace(watchdog_ms=0, max_stall_ms=5000.0, comm_retries=5)
    limits = joint_limits(cfg, wrist)
    v, a, j = default_limits(limits, cfg)
    v *= 4                                      # the default is half the approach velocity; a teleoperator wants more
    gen = Recording(RATE, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j, wrist=wrist)
    gen.samples = []
    source = LeaderSource(wrist)
    with Emulator(cfg.ids, initial_positions={jt.id: jt.zero_offset_ticks for jt in cfg.joints}) as emu:
        with DynamixelBus(emu.port_name, cfg.baud, cfg.joints, retries=cfg.comm_retries) as bus:
            bus.ping_check()
            report = Follower(bus, cfg, limits).run_follow(gen, source, rate=RATE)
    keys = ("targets_received", "targets_rejected", "samples_sent", "mean_target_latency_ms",
            "peak_target_latency_ms", "joint_limit_samples", "position_clamps", "velocity_clamps", "stop_reason")
    print(json.dumps({k: getattr(report, k) for k in keys}, indent=2))
    print(f"limits: |ω| ≤ {v:.3g} rad/s, |α| ≤ {a:.3g} rad/s², |jerk| ≤ {j:.3g} rad/s³")
    if args.figure:
        figure(args.figure, gen.samples, source, v)
    return 0 if report.stop_reason is None else 1


def figure(path, samples, source, v):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_out = np.array([s.t for s in samples])
    rv_out = Rotation.from_quat(np.array([s.q for s in samples]), scalar_first=True).as_rotvec()
    t_in = np.array([t for t, _ in source.sent])
    rv_in = Rotation.from_quat(np.array([q for _, q in source.sent]), scalar_first=True).as_rotvec()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i, c in enumerate("xyz"):
        ax1.plot(t_in, rv_in[:, i], ".", ms=3, color=f"C{i}", label=f"target {c} (60 Hz)")
        ax1.plot(t_out, rv_out[:, i], "-", lw=1.2, color=f"C{i}", label=f"output {c} (200 Hz)")
    ax1.set_ylabel("rotation vector (rad)")
    ax1.legend(ncol=3, fontsize=7)
    ax2.plot(t_out, np.linalg.norm([s.omega for s in samples], axis=1), lw=1, label="|ω| of the output")
    ax2.axhline(v, color="k", ls="--", lw=0.8, label="max_angular_velocity")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("rad/s")
    ax2.legend(fontsize=7)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"figure written to {path}")


if __name__ == "__main__":
    sys.exit(main())
