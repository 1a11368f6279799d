"""``smoothing``: noisy recordings of smooth paths, fitted within a tolerance with least jerk.

The true path rests at both ends (as a timed plan does) and is a sum of slow sinusoids in rotation vector
space under a (s(1 − s))³ envelope; it is sampled at 50–500 Hz with σ = 0.5° of noise per axis (rotation
vectors composed on the left). Independent references: the true path's jerk comes from central finite
differences of its quaternion (h = 1 ms, order-h² error ~1e-4 of the jerk), its orientation from scipy.
RMS error (rotation angle, on a grid of 4000 times) ≤ 0.5 σ; RMS jerk ≤ 2× the true path's.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.planning.planner import plan

SIGMA = np.radians(0.5)


class SmoothPath:
    def __init__(self, rng, duration):
        self.a = rng.uniform(0.1, 0.4, (3, 2))
        self.f = rng.uniform(0.1, 0.5, (3, 2))
        self.phase = rng.uniform(0, 2 * np.pi, (3, 2))
        self.duration = duration

    def rotvec(self, t):
        s = np.clip(t / self.duration, 0.0, 1.0)
        envelope = 64.0 * (s * (1 - s)) ** 3
        waves = (self.a * np.sin(2 * np.pi * self.f * t[:, None, None] + self.phase)).sum(axis=2)
        return envelope[:, None] * waves

    def quats(self, t):
        return Rotation.from_rotvec(self.rotvec(t)).as_quat(scalar_first=True)

    def jerk(self, t, h=1e-3):
        q = [self.quats(t + k * h) for k in (-2, -1, 0, 1, 2)]
        q = [x * np.sign(np.sum(x * q[2], axis=1))[:, None] for x in q]
        qd = (q[3] - q[1]) / (2 * h)
        qdd = (q[3] - 2 * q[2] + q[1]) / h**2
        qddd = (q[4] - 2 * q[3] + 2 * q[1] - q[0]) / (2 * h**3)
        return quat.angular_jerk(q[2], qd, qdd, qddd)


def rms(v):
    """RMS of angles (N,) or of vector norms (N, 3)."""
    v = np.asarray(v, float)
    return float(np.sqrt(np.mean(v**2 if v.ndim == 1 else np.sum(v**2, axis=1))))


@pytest.mark.parametrize("seed", range(8))
def test_noisy_recordings_are_closer_to_the_truth_and_no_rougher(seed):
    rng = np.random.default_rng(seed)
    rate = [50.0, 100.0, 200.0, 500.0][seed % 4]
    truth = SmoothPath(rng, rng.uniform(3.0, 6.0))
    t = np.arange(0.0, truth.duration + 1e-9, 1.0 / rate)
    noise = Rotation.from_rotvec(rng.normal(0.0, SIGMA, (len(t), 3)))
    q = (noise * Rotation.from_quat(truth.quats(t), scalar_first=True)).as_quat(scalar_first=True)
    q *= rng.choice([-1.0, 1.0], size=(len(t), 1))
    tolerance = np.radians(2.5)
    spline = plan(q, t, rate=rate, smoothing=tolerance).spline
    grid = np.linspace(t[0], t[-1], 4000)
    fitted = Rotation.from_quat(spline.quaternions(grid), scalar_first=True)
    err = (fitted * Rotation.from_quat(truth.quats(grid), scalar_first=True).inv()).magnitude()
    assert rms(err) <= 0.5 * SIGMA
    assert rms(spline.angular_jerk(grid)) <= 2.0 * rms(truth.jerk(grid))
    info = spline.info["smoothing"]
    # residuals: the rotation angle from each waypoint to the path at its time, all within the tolerance
    at = Rotation.from_quat(spline.quaternions(t), scalar_first=True)
    res = (at * Rotation.from_quat(q, scalar_first=True).inv()).magnitude()
    assert np.allclose(res, info["residuals"], atol=1e-9)
    assert res.max() <= tolerance * (1 + 1e-9) and info["peak_residual"] == pytest.approx(res.max(), abs=1e-9)


def test_a_tight_tolerance_holds_at_every_waypoint():
    rng = np.random.default_rng(11)
    truth = SmoothPath(rng, 3.0)
    t = np.arange(0.0, 3.0 + 1e-9, 0.01)
    q = (Rotation.from_rotvec(rng.normal(0.0, SIGMA, (len(t), 3))) *
         Rotation.from_quat(truth.quats(t), scalar_first=True)).as_quat(scalar_first=True)
    spline = plan(q, t, rate=100.0, smoothing=np.radians(0.8)).spline
    at = Rotation.from_quat(spline.quaternions(t), scalar_first=True)
    assert (at * Rotation.from_quat(q, scalar_first=True).inv()).magnitude().max() <= np.radians(0.8) * (1 + 1e-9)


def test_smoothing_refuses_what_it_cannot_honour():
    t = np.linspace(0.0, 1.0, 20)
    q = Rotation.from_rotvec(np.column_stack([t, 0 * t, 0 * t])).as_quat(scalar_first=True)
    with pytest.raises(InputError, match="timed recordings"):
        plan(q, rate=100, max_angular_velocity=1.0, max_angular_acceleration=1.0, smoothing=0.01)
    with pytest.raises(InputError, match="rests at both ends"):
        plan(q, t, rate=100, smoothing=0.01, start_velocity=[0.1, 0, 0])
    with pytest.raises(InputError, match="method"):
        plan(q, t, rate=100, smoothing=0.01, method="hermite5")
    with pytest.raises(InputError, match="smoothing"):
        plan(q, t, rate=100, smoothing=-1.0)
    with pytest.raises(InputError, match="at least"):
        plan(q[:4], t[:4], rate=100, smoothing=0.01)
