"""Random rest-to-rest single moves against the jerk-limited optimum, computed independently of trajgen's
double_s formula (:mod:`jerk_optimum`, checked here by integrating its profile).

ruckig's practice is the model: random inputs over orders of magnitude, the final state checked to 1e-8 and
the limits to 1e-12 relative on every sample, ends included.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trajgen.geometry import quaternion as quat
from trajgen.planning.planner import plan

from jerk_optimum import optimal_duration, optimal_peak_speed, ramp_time

#: relative slack of the limits on the samples (ruckig checks its own to 1e-12)
LIMIT_SLACK = 1e-12


def random_move(rng):
    """A random move: angle log-uniform from 1e-4 rad to 179°, limits over orders of magnitude, a random
    start frame and axis; and a rate giving 50 to 400 samples."""
    phi = float(np.exp(rng.uniform(np.log(1e-4), np.log(np.radians(179.0)))))
    v, a, j = 10 ** rng.uniform(-1.5, 1.0), 10 ** rng.uniform(-1.5, 2.0), 10 ** rng.uniform(-1.0, 4.0)
    axis = rng.normal(size=3)
    start = Rotation.random(random_state=rng)
    q = Rotation.concatenate([start, Rotation.from_rotvec(phi * axis / np.linalg.norm(axis)) * start])
    rate = rng.uniform(50, 400) / optimal_duration(phi, v, a, j)
    return q.as_quat(scalar_first=True) * rng.choice([-1.0, 1.0], size=(2, 1)), phi, v, a, j, rate


@pytest.mark.parametrize("phi, v, a, j", [(1.0, 2.0, 5.0, 50.0), (0.05, 2.0, 5.0, 50.0), (3.0, 0.5, 5.0, 2.0),
                                          (0.3, 2.0, 0.5, 1e3), (2.0, 3.0, 2.0, 0.4), (1e-4, 1.0, 1.0, 1.0)])
def test_the_independent_optimum_is_a_feasible_seven_segment_profile(phi, v, a, j):
    """Its profile integrated exactly (constant jerk per segment: cubic angle) reaches Φ at rest in the
    duration, within the limits, with a limit binding (speed, acceleration, or jerk all the way)."""
    w = optimal_peak_speed(phi, v, a, j)
    tj = a / j if w >= a * a / j else np.sqrt(w / j)
    flat = w / a - a / j if w >= a * a / j else 0.0
    cruise = optimal_duration(phi, v, a, j) - 2 * ramp_time(w, a, j)
    assert cruise >= -1e-12
    p = s = acc = 0.0
    peak_s = peak_a = 0.0
    for d, jerk in zip([tj, flat, tj, max(cruise, 0.0), tj, flat, tj], [j, 0, -j, 0, -j, 0, j], strict=True):
        p, s, acc = p + s * d + acc * d * d / 2 + jerk * d**3 / 6, s + acc * d + jerk * d * d / 2, acc + jerk * d
        peak_s, peak_a = max(peak_s, abs(s)), max(peak_a, abs(acc))
    assert p == pytest.approx(phi, rel=1e-9)
    assert abs(s) <= 1e-9 * v and abs(acc) <= 1e-9 * a
    assert peak_s <= v * (1 + 1e-12) and peak_a <= a * (1 + 1e-12)
    assert peak_s >= v * (1 - 1e-12) or peak_a >= a * (1 - 1e-12) or flat == 0.0


@pytest.mark.parametrize("seed", range(4))
def test_random_single_moves_are_optimal_and_within_every_limit(seed):
    rng = np.random.default_rng(1000 + seed)
    bad = []
    for case in range(250):
        q, phi, v, a, j, rate = random_move(rng)
        traj = plan(q, None, rate=rate, max_angular_velocity=v, max_angular_acceleration=a, max_angular_jerk=j)
        best = optimal_duration(phi, v, a, j)
        duration = traj.info["duration"]
        jerk = np.linalg.norm(traj.spline.angular_jerk(traj.t), axis=1)
        end = quat.rotation_angle(traj.q[-1], q[1])
        peaks = (np.linalg.norm(traj.omega, axis=1).max() / v, np.linalg.norm(traj.alpha, axis=1).max() / a,
                 jerk.max() / j)
        rest = max(np.abs(traj.omega[[0, -1]]).max() / v, np.abs(traj.alpha[[0, -1]]).max() / a)
        if not (best * (1 - 1e-9) <= duration <= best * (1 + 1e-6) and max(peaks) <= 1 + LIMIT_SLACK
                and end <= 1e-8 and rest <= 1e-12 and quat.rotation_angle(traj.q[0], q[0]) <= 1e-12):
            bad.append((case, phi, v, a, j, duration / best, peaks, end, rest))
    assert not bad, bad[:5]
