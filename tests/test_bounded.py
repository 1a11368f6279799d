"""``max_deviation``: the blended geodesic polygon, on random coarse walks, whole path and ends included.

Independent references: the distance to the geodesic polygon is :func:`walks.polygon_stray` (projection onto
each arc's plane, written for the tests); the distance to a waypoint is 2 arccos|⟨q, w⟩|; stop-and-go is the
closed-form trapezoid (or triangle) per leg, written here. Tolerances: the bound holds to 1e-6 relative (the
construction keeps 1e-9 below it); C² at the joints of the path is checked on its exact derivatives at
u ± 1e-9 (a C² curve differs there by ≤ 1e-9 · max|γ‴| ~ 1e-8); the α step between samples is ≤ 10 % of the
limit (the module docstring of :mod:`trajgen.planning.bounded` derives 8 % plus the path's own change).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.planning.planner import plan
from trajgen.splines.blended import stretches, zone_lengths

from walks import coarse_walk, polygon_stray, rotation_steps

RATE = 250.0


def stop_and_go(q, w, a):
    """Rest at every waypoint, bang-bang along each geodesic: Σ (θ/ω + ω/α or 2√(θ/α))."""
    th = rotation_steps(q)
    return float(np.where(th >= w * w / a, th / w + w / a, 2.0 * np.sqrt(th / a)).sum())


def waypoint_distance(x, w):
    """Rotation angle from each waypoint to the nearest of the points x."""
    return 2.0 * np.arccos(np.clip(np.abs(x @ w.T), 0.0, 1.0)).min(axis=0)


def walks(count, seed):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng, quat.align_signs(coarse_walk(rng, int(rng.integers(4, 17))))


@pytest.mark.parametrize("deg", [2.0, 5.0])
def test_blended_path_geometry_on_coarse_walks(deg):
    """Whole path within the bound of the polygon, within it of every waypoint, through the ends, C² in u."""
    bound = np.radians(deg)
    for _, q in walks(100, seed=int(deg)):
        zones = zone_lengths(q, bound)
        parts = [path for _, _, path in stretches(q, zones)]  # rest-to-rest, between the stops
        # dense samples and the knots the timing starts from (among them the middle of every blend)
        x = np.vstack([p.spline.evaluate(np.union1d(np.linspace(0.0, p.spline.knots[-1], 2001), p.grid_u))
                       for p in parts])
        assert polygon_stray(x, q) <= bound * (1 + 1e-6)
        near = waypoint_distance(x, q)
        assert near.max() <= bound * (1 + 1e-6)
        assert near[0] == pytest.approx(0.0, abs=1e-7) and near[-1] == pytest.approx(0.0, abs=1e-7)
        # the reported deviation is the distance from the waypoint to its zone's curve: the path comes at
        # least that close (elsewhere it may pass nearer)
        assert np.all(near <= zones.deviation * (1 + 1e-6) + 1e-7)
        # zones at most half of each neighbouring leg, on S³ and per side
        legs = 0.5 * rotation_steps(q)
        assert np.all(zones.length[1:-1] <= 0.5 * np.minimum(legs[:-1], legs[1:]) * (1 + 1e-12))
        # C² at every joint, from its exact derivatives on both sides
        for path in (p.spline for p in parts):
            k = path.knots[1:-1]
            for order in (0, 1, 2):
                left, right = path.derivatives(k - 1e-9, order)[order], path.derivatives(k + 1e-9, order)[order]
                assert np.abs(left - right).max() <= 1e-7


@settings(max_examples=100, deadline=None)
@given(turn=st.floats(1.0, 170.0), legs=st.tuples(st.floats(2.0, 170.0), st.floats(2.0, 170.0)),
       deg=st.floats(0.1, 10.0), seed=st.integers(0, 2**31))
def test_one_corner_uses_the_bound_or_the_cap(turn, legs, deg, seed):
    """A single corner uses the whole bound unless the zone reached half a leg; the curve's middle is nearest."""
    rot = Rotation.random(random_state=seed)
    first = Rotation.from_rotvec([np.radians(legs[0]), 0, 0])
    second = Rotation.from_rotvec(np.radians(legs[1]) * np.array([np.cos(np.radians(180 - turn)),
                                                                  np.sin(np.radians(180 - turn)), 0.0]))
    # corner at rot; previous waypoint along x, next along a direction turned by `turn` from going straight
    q = quat.align_signs((Rotation.concatenate([first * rot, rot, second * rot])).as_quat(scalar_first=True))
    bound = np.radians(deg)
    zones = zone_lengths(q, bound)
    cap = 0.25 * np.radians(min(legs))
    assert zones.deviation[1] <= bound
    assert zones.deviation[1] >= bound * (1 - 1e-5) or zones.length[1] == pytest.approx(cap, rel=1e-12)
    (_, _, blended), = stretches(q, zones)
    x = blended.spline.evaluate(np.linspace(0.0, blended.spline.knots[-1], 3001))
    assert polygon_stray(x, q) <= zones.deviation[1] * (1 + 1e-6) + 1e-12


def test_plans_on_coarse_walks_hold_the_acceptance():
    """Plans from limits: bound, ends at rest, limits on the samples, α steps, and against stop-and-go."""
    ratios = []
    for rng, q in walks(40, seed=19):
        bound = np.radians(rng.choice([2.0, 5.0]))
        w, a = rng.uniform(0.5, 3.0), rng.uniform(1.0, 10.0)
        traj = plan(q, rate=RATE, max_angular_velocity=w, max_angular_acceleration=a, max_deviation=bound)
        assert polygon_stray(traj.q, q) <= bound * (1 + 1e-6)
        # the continuous motion at its reported waypoint times (the samples may straddle the nearest point)
        at = traj.spline.quaternions(np.asarray(traj.info["waypoint_times"]))
        near = 2.0 * np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", at, q)), 0.0, 1.0))
        assert near.max() <= bound * (1 + 1e-6)
        for k in (0, -1):
            assert 2 * np.arccos(min(1.0, abs(traj.q[k] @ q[k]))) <= 1e-7
            assert np.linalg.norm(traj.omega[k]) <= 1e-9 and np.linalg.norm(traj.alpha[k]) <= 1e-6 * a
        omega, alpha = np.linalg.norm(traj.omega, axis=1), np.linalg.norm(traj.alpha, axis=1)
        assert omega.max() <= w * (1 + 1e-9) and alpha.max() <= a * (1 + 1e-9)
        assert np.linalg.norm(np.diff(traj.alpha, axis=0), axis=1).max() <= 0.1 * a
        used = traj.info["bounded"]["deviation_used"]
        assert len(used) == len(q) and used[0] == used[-1] == 0.0 and max(used) <= bound
        ratios.append(traj.info["duration"] / stop_and_go(q, w, a))
    assert np.median(ratios) <= 0.9
    assert max(ratios) <= 1.05


def test_plans_with_jerk_and_wrist_limits_hold_them():
    """Tool jerk and the shipped wrist's joint limits on the samples, the bound kept."""
    from trajgen.robot.wrist import load_wrist

    wrist = load_wrist()
    home = Rotation.from_quat(wrist.home_quat, scalar_first=True)
    rng = np.random.default_rng(7)
    for _ in range(6):
        rv = rng.uniform(-0.5, 0.5, (int(rng.integers(4, 8)), 3))  # within the shipped wrist's reach of home
        q = quat.align_signs((Rotation.from_rotvec(rv) * home).as_quat(scalar_first=True))
        j, bound = rng.uniform(20.0, 100.0), np.radians(5.0)
        traj = plan(q, rate=RATE, max_angular_velocity=2.0, max_angular_acceleration=5.0, max_angular_jerk=j,
                    max_deviation=bound, wrist=wrist)
        assert np.linalg.norm(traj.jerk, axis=1).max() <= j * (1 + 1e-9)
        for name in ("velocity", "acceleration"):
            peak = np.abs(getattr(traj, f"joint_{name}")).max(axis=0)
            assert np.all(peak <= np.asarray(getattr(wrist, f"max_joint_{name}")) * (1 + 1e-9))
        assert polygon_stray(traj.q, q) <= bound * (1 + 1e-6)


def test_stops_at_dwells_and_reversals():
    rng = np.random.default_rng(3)
    q = quat.align_signs(coarse_walk(rng, 6))
    q[3] = q[1]  # waypoint 2 turns straight back
    traj = plan(q, rate=RATE, max_angular_velocity=1.0, max_angular_acceleration=4.0,
                max_deviation=np.radians(3.0), dwell={4: 0.5})
    info = traj.info["bounded"]
    assert 2 in info["stops"] and 4 in info["stops"]
    assert info["deviation_used"][2] == 0.0 and info["deviation_used"][4] == 0.0
    assert waypoint_distance(traj.q, q)[[2, 4]].max() <= 1e-7
    # one time per waypoint, the held one twice (arrival and departure, 0.5 s apart)
    times = np.asarray(traj.info["waypoint_times"])
    assert len(times) == len(q) + 1 and times[5] - times[4] == pytest.approx(0.5)
    at = traj.spline.quaternions(times)
    assert np.abs(np.abs(np.einsum("ij,ij->i", at[[2, 4, 5]], q[[2, 4, 4]])) - 1).max() <= 1e-12
    assert polygon_stray(traj.q, q) <= np.radians(3.0) * (1 + 1e-6)


def test_times_and_methods_are_refused_with_max_deviation():
    q = quat.align_signs(coarse_walk(np.random.default_rng(0), 4))
    with pytest.raises(InputError, match="leave out the times"):
        plan(q, [0.0, 1.0, 2.0, 3.0], rate=RATE, max_deviation=0.05)
    with pytest.raises(InputError, match="method"):
        plan(q, rate=RATE, max_angular_velocity=1.0, max_angular_acceleration=1.0, max_deviation=0.05,
             method="hermite5")
    for bad in (-0.1, float("nan"), "x"):
        with pytest.raises(InputError, match="max_deviation"):
            plan(q, rate=RATE, max_angular_velocity=1.0, max_angular_acceleration=1.0, max_deviation=bad)


# ------------------------------------------------------------------------------------------ wrist singularity
def rpr_wrist():
    from trajgen.robot.wrist import Wrist

    return Wrist(joint_names=("roll", "pitch", "roll2"), axes=[[1, 0, 0], [0, 1, 0], [1, 0, 0]],
                 ranges=[[-np.inf, np.inf], [-np.pi, np.pi], [-np.inf, np.inf]], max_joint_velocity=4.0,
                 max_joint_acceleration=40.0, base_quat=[0.8, 0.1, 0.3, -0.2], tool_quat=[0.9, 0.2, 0.0, 0.1])


def pitch_room(wrist, q):
    """The middle joint's distance from 0 and 180° (rad) of orientations q, from scipy: for axes x, y, x the
    wrist's own rotation R_w = R_base⁻¹ R R_tool⁻¹ = R_x(a) R_y(b) R_x(c) has R_w[0, 0] = cos b."""
    base = Rotation.from_quat(wrist.base_quat, scalar_first=True)
    tool = Rotation.from_quat(wrist.tool_quat, scalar_first=True)
    m = (base.inv() * Rotation.from_quat(q, scalar_first=True) * tool.inv()).as_matrix()
    return np.arccos(np.clip(np.abs(m[:, 0, 0]), 0.0, 1.0))


def taught_sets_near_the_singularity(wrist, count, seed):
    """Waypoints taught with the middle joint 12–45° from singular (0° for proper Euler, ±90° for
    Tait–Bryan) whose geodesic polygon passes 1–4.5° from it: inside the 5° margin, reachable with 5° of
    deviation."""
    from trajgen.robot.families import PROPER_EULER
    from trajgen.robot.kinematics import forward_kinematics

    rng = np.random.default_rng(seed)
    while count:
        n = int(rng.integers(3, 7))
        offset = np.radians(rng.uniform(12, 45, n))
        middle = rng.choice([-1, 1], n) * (offset if wrist.family == PROPER_EULER else np.pi / 2 - offset)
        j = np.column_stack([rng.uniform(-2, 2, n), middle, rng.uniform(-2, 2, n)])
        q = quat.align_signs(forward_kinematics(wrist, j))
        s = np.linspace(0.0, 1.0, 400)[:, None]
        # the polygon, densely (slerp by scipy's formula-free route: the geodesic of each pair)
        legs = [Rotation.from_quat(q[i], scalar_first=True) * Rotation.from_rotvec(
            s * (Rotation.from_quat(q[i], scalar_first=True).inv() *
                 Rotation.from_quat(q[i + 1], scalar_first=True)).as_rotvec()) for i in range(n - 1)]
        closest = middle_joint_room(wrist, Rotation.concatenate(legs).as_quat(scalar_first=True)).min()
        if np.radians(1.0) < closest < np.radians(4.5):
            count -= 1
            yield q, closest


def yaw_pitch_roll_wrist():
    """The shipped Tait–Bryan wrist, joint ranges and jerk limits lifted (the bend is what is tested)."""
    import dataclasses

    from trajgen.robot.wrist import load_wrist

    return dataclasses.replace(load_wrist(), max_joint_jerk=None,
                               ranges=[[-np.inf, np.inf]] * 3)


def middle_joint_room(wrist, q):
    """The middle joint's distance from its singular values along q: scipy for the x–y–x wrist (see
    :func:`pitch_room`), the planner's inverse kinematics otherwise (checked against MuJoCo elsewhere)."""
    from trajgen.robot.families import PROPER_EULER
    from trajgen.robot.kinematics import inverse_kinematics, singularity_distance

    if wrist.family == PROPER_EULER:
        return pitch_room(wrist, q)
    return singularity_distance(wrist, inverse_kinematics(wrist, q))


@pytest.mark.parametrize("make_wrist", [rpr_wrist, yaw_pitch_roll_wrist])
def test_a_wrist_bends_around_its_singularity_within_the_bound(make_wrist):
    from trajgen.errors import UnreachableError

    wrist = make_wrist()
    bound = np.radians(5.0)
    refusals = []
    for q, closest in taught_sets_near_the_singularity(wrist, 4, seed=0):
        # the interpolating default takes its own path: where that enters the margin, the refusal names the option
        try:
            plan(q, rate=RATE, max_angular_velocity=2.0, max_angular_acceleration=8.0, wrist=wrist)
        except UnreachableError as exc:
            refusals.append(str(exc))
        traj = plan(q, rate=RATE, max_angular_velocity=2.0, max_angular_acceleration=8.0, wrist=wrist,
                    max_deviation=bound)
        assert middle_joint_room(wrist, traj.q).min() >= wrist.singularity_margin
        assert np.linalg.norm(np.diff(traj.alpha, axis=0), axis=1).max() <= 0.1 * 8.0
        assert polygon_stray(traj.q, q) <= bound * (1 + 1e-6)
        at = traj.spline.quaternions(np.asarray(traj.info["waypoint_times"]))
        assert (2.0 * np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", at, q)), 0, 1))).max() <= bound * (1 + 1e-6)
        room = traj.info["bounded"]["singularity_room"]
        assert room and all(r["deviation"] <= bound for r in room)
        # the bend is at least what the polygon lacked
        assert max(r["deviation"] for r in room) >= wrist.singularity_margin - closest - 1e-9
        for k in (0, -1):
            assert 2 * np.arccos(min(1.0, abs(traj.q[k] @ q[k]))) <= 1e-7
    assert refusals and all("max_deviation" in r and "\n" not in r for r in refusals)


# ------------------------------------------------------------------------------------------ command line
def _write_waypoints(path, q, **top):
    import yaml

    doc = {"waypoints": [{"quat": [float(x) for x in w]} for w in q], **top}
    path.write_text(yaml.safe_dump(doc))
    return path


def test_plan_command_and_waypoint_file_take_the_bound(tmp_path, capsys):
    from trajgen.app import cli
    from trajgen.samples.trajectory import Trajectory

    q = quat.align_signs(coarse_walk(np.random.default_rng(4), 6))
    limits = {"max_angular_velocity": 1.5, "max_angular_acceleration": 6.0}
    wp = _write_waypoints(tmp_path / "wp.yaml", q, limits=limits, rate=200)
    out = tmp_path / "t.csv"
    assert cli.main(["plan", str(wp), "--no-wrist", "--max-deviation-deg", "3", "-o", str(out)]) == 0
    assert "max_deviation 3 deg" in capsys.readouterr().err
    assert polygon_stray(Trajectory.load(out).q, q) <= np.radians(3.0) * (1 + 1e-6)
    # the file's own max_deviation_deg, when the command line gives none
    wp2 = _write_waypoints(tmp_path / "wp2.yaml", q, limits=limits, rate=200, max_deviation_deg=1.0)
    assert cli.main(["plan", str(wp2), "--no-wrist", "-o", str(out)]) == 0
    assert polygon_stray(Trajectory.load(out).q, q) <= np.radians(1.0) * (1 + 1e-6)
    assert "max_deviation 1 deg" in capsys.readouterr().err
    # bad values and options that do not apply: one line, exit 2, nothing written
    out.unlink()
    for extra in (["--max-deviation-deg", "-1"], ["--smoothing-deg", "2"]):
        assert cli.main(["plan", str(wp), "--no-wrist", *extra, "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "error:" in err and not out.exists()
    import yaml

    timed = tmp_path / "timed.yaml"
    timed.write_text(yaml.safe_dump({"waypoints": [{"quat": [float(x) for x in w], "time": float(i)}
                                                   for i, w in enumerate(q)], "max_deviation_deg": 2.0}))
    assert cli.main(["plan", str(timed), "--rate", "100", "--no-wrist", "-o", str(out)]) == 2
    assert "leave out the times" in capsys.readouterr().err and not out.exists()
