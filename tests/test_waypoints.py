"""The waypoint YAML schema (``trajgen.waypoints.waypoint_file``): forms, times, dwells, limits, and every rejection."""

import textwrap

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trajgen.errors import InputError
from trajgen.geometry import quaternion as quat
from trajgen.geometry.quaternion import angular_jerk
from trajgen.waypoints.waypoint_file import load_waypoints, parse_waypoints


def write(tmp_path, text, name="wp.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_all_orientation_forms(tmp_path):
    r = Rotation.from_euler("ZYX", [30, 45, -10], degrees=True)
    m = r.as_matrix().tolist()
    p = write(tmp_path, f"""
        waypoints:
          - {{quat: [1, 0, 0, 0], time: 0}}
          - {{euler: [30, 45, -10], seq: ZYX, degrees: true, time: 1.0}}
          - {{matrix: {m}, time: 2.0}}
          - {{rotvec: [0, 0, 0.5], time: 3.0, label: last}}
        rate: 250
    """)
    wp = load_waypoints(p)
    assert wp.quats.shape == (4, 4)
    np.testing.assert_array_equal(wp.times, [0, 1, 2, 3])
    assert wp.rate == 250.0
    assert wp.labels == ["0", "1", "2", "last"]
    ref = r.as_quat(scalar_first=True)
    assert quat.rotation_angle(wp.quats[1], ref) <= 1e-12
    assert quat.rotation_angle(wp.quats[2], ref) <= 1e-12
    assert quat.rotation_angle(wp.quats[3], Rotation.from_rotvec([0, 0, 0.5]).as_quat(scalar_first=True)) <= 1e-12


def test_euler_radians_and_extrinsic(tmp_path):
    p = write(tmp_path, """
        waypoints:
          - {euler: [0.1, 0.2, 0.3], seq: xyz}
          - {euler: [0.3, 0.2, 0.1], seq: XYZ}
        limits: {max_angular_velocity: 1, max_angular_acceleration: 2}
    """)
    wp = load_waypoints(p)
    assert wp.times is None
    assert quat.rotation_angle(wp.quats[0], Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_quat(
        scalar_first=True)) <= 1e-12
    assert quat.rotation_angle(wp.quats[1], Rotation.from_euler("XYZ", [0.3, 0.2, 0.1]).as_quat(
        scalar_first=True)) <= 1e-12
    assert wp.limits == {"max_angular_velocity": 1.0, "max_angular_acceleration": 2.0}


def test_scalar_last_order_and_normalize(tmp_path):
    p = write(tmp_path, """
        quat_order: xyzw
        normalize: true
        waypoints:
          - {quat: [0, 0, 0, 2], time: 0}
          - {quat: [0, 0, 0.7071067811865476, 0.7071067811865476], time: 1}
    """)
    wp = load_waypoints(p)
    np.testing.assert_allclose(wp.quats[0], [1, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(wp.quats[1], [0.7071067811865476, 0, 0, 0.7071067811865476], atol=1e-15)


def test_dwell_and_plan(tmp_path):
    p = write(tmp_path, """
        waypoints:
          - {rotvec: [0, 0, 0]}
          - {rotvec: [0.5, 0, 0], dwell: 0.4}
          - {rotvec: [0.5, 0.5, 0]}
        limits: {max_angular_velocity: 2.0, max_angular_acceleration: 6.0}
        rate: 100
    """)
    wp = load_waypoints(p)
    assert wp.dwell == {1: 0.4}
    traj = wp.plan()
    at = quat.rotation_angle(traj.q, wp.quats[1]) <= 1e-12  # samples sitting at the dwell waypoint
    assert at.sum() >= 0.4 * 100 - 1
    assert np.abs(traj.omega[at]).max() <= 1e-12 and np.abs(traj.alpha[at]).max() <= 1e-12


def test_times_on_any_clock_and_one_attitude_untimed():
    """Negative times and a Unix timestamp are clocks like 0; untimed waypoints of one attitude are a hold."""
    for first in (-1.0, 1.7e9):
        wp = parse_waypoints({"waypoints": [{"quat": [1, 0, 0, 0], "time": first},
                                            {"rotvec": [0, 0, 0.5], "time": first + 1.5}]})
        traj = wp.plan(rate=100)
        assert traj.t[0] == first and len(traj) == 151
    held = parse_waypoints({"waypoints": [{"quat": [1, 0, 0, 0], "dwell": 0.5}, {"quat": [-1, 0, 0, 0]}],
                            "limits": {"max_angular_velocity": 1, "max_angular_acceleration": 1}})
    traj = held.plan(rate=100)
    assert len(traj) == 51 and not traj.omega.any()


def test_timed_repeat_is_a_dwell(tmp_path):
    p = write(tmp_path, """
        waypoints:
          - {rotvec: [0, 0, 0], time: 0}
          - {rotvec: [0.5, 0, 0], time: 1}
          - {rotvec: [0.5, 0, 0], time: 2}
          - {rotvec: [0.5, 0.5, 0], time: 3}
    """)
    traj = load_waypoints(p).plan(rate=50)
    hold = (traj.t >= 1) & (traj.t <= 2)
    assert np.abs(traj.omega[hold]).max() <= 1e-12


def test_plan_needs_a_rate(tmp_path):
    p = write(tmp_path, """
        waypoints:
          - {quat: [1, 0, 0, 0], time: 0}
          - {rotvec: [0, 0, 1], time: 1}
    """)
    with pytest.raises(InputError, match="rate") as api:
        load_waypoints(p).plan()
    assert "rate=HZ" in str(api.value) and "--" not in str(api.value)  # the API speaks of its own keyword


def test_plan_command_needs_a_rate(tmp_path, capsys):
    from trajgen.app.cli import main

    p = write(tmp_path, """
        waypoints:
          - {quat: [1, 0, 0, 0], time: 0}
          - {rotvec: [0, 0, 1], time: 1}
    """)
    assert main(["plan", str(p), "-o", str(tmp_path / "t.csv")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.endswith("no control rate: pass --rate HZ (or set `rate:` in the waypoint file)")
    assert not (tmp_path / "t.csv").exists()


BAD_DOCS = [
    # (yaml, expected message fragment)
    ("waypoints: [{quat: [1, 0, 0, 0]}]\nlimits: {max_angular_velocity: 1, max_angular_acceleration: 1}",
     "at least two"),
    (("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\n"
     "limits: {max_angular_velocity: 1, max_angular_acceleration: 1}"), "repeats waypoint 0 with no time"),
    (("waypoints:\n  - {quat: [0, 1, 0, 0]}\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [-1, 0, 0, 0]}\n"
     "limits: {max_angular_velocity: 1, max_angular_acceleration: 1}"), "repeats"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 1, 0, 0], time: 0}", "times must increase"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 1}\n  - {quat: [0, 1, 0, 0], time: 0.5}", "times must increase"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 1, 0, 0]}", "for all waypoints or for none"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 1, 0, .nan], time: 1}", "non-finite"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, .inf, 0, 0], time: 1}", "non-finite"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 0, 0], time: 1}", "zero"),
    ("waypoints:\n  - {quat: [1, 0, 0], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}", "4 numbers"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0, 0], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}", "4 numbers"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 1.1, 0, 0], time: 1}", "norm is 1.1"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1, speed: 2}",
     "unknown key 'speed'"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}\nfoo: 1", "unknown key 'foo'"),
    (("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\n"
     "limits: {max_angular_velocity: 1, max_angular_acceleration: 1, jerk: 3}"), "limits: unknown key 'jerk'"),
    (("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\n"
     "limits: {max_angular_velocity: 0, max_angular_acceleration: 1}"), "positive"),
    (("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\n"
     "limits: {max_angular_velocity: 1, max_angular_acceleration: -2}"), "positive"),
    (("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\n"
     "limits: {max_angular_velocity: 1, max_angular_acceleration: 2, max_angular_jerk: 0}"), "angular_jerk"),
    (("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\n"
     "limits: {max_angular_velocity: 1, max_angular_jerk: 3}"), "angular_acceleration"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\nlimits: {max_angular_velocity: 1}",
     "angular_acceleration"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}", "limits"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0]}\nlimits: {angular_velocity: 1, max_angular_acceleration: 1}",
     "limits: key 'angular_velocity' renamed: use max_angular_velocity$"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}\nrate: 0", "positive"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}\nrate: -100", "positive"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1, dwell: 1}", "dwell"),
    (("waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 1, 0, 0], dwell: -1}\n"
     "limits: {max_angular_velocity: 1, max_angular_acceleration: 1}"), "negative"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], rotvec: [0, 0, 1], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}",
     "exactly one"),
    ("waypoints:\n  - {time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}", "exactly one"),
    ("waypoints:\n  - {euler: [0, 0, 1], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}", "seq"),
    ("waypoints:\n  - {euler: [0, 0, 1], seq: QQQ, time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}", "euler"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], seq: xyz, time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}", "belong"),
    ("waypoints:\n  - {matrix: [[1, 0, 0], [0, 1, 0], [0, 0, -1]], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}",
     "not a rotation"),
    ("waypoints:\n  - {matrix: [[1, 0], [0, 1]], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}", "3×3"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: yes}\n  - {quat: [0, 1, 0, 0], time: 1}", "number"),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: .nan}\n  - {quat: [0, 1, 0, 0], time: 1}", "finite"),
    ("waypoints:\n  - [1, 0, 0, 0]\n  - {quat: [0, 1, 0, 0], time: 1}", "mapping"),
    ("waypoints: {a: 1}", "list"),
    ("- 1\n- 2", "mapping"),
    ("quat_order: zyxw\nwaypoints: []", "quat_order"),
    ("normalize: 1\nwaypoints: []", "normalize"),
    ("waypoints:\n  - {quat: [a, 0, 0, 0], time: 0}\n  - {quat: [0, 1, 0, 0], time: 1}", "quat"),
]


@pytest.mark.parametrize("text, match", BAD_DOCS)
def test_bad_documents(tmp_path, text, match):
    p = write(tmp_path, text + "\n")
    with pytest.raises(InputError, match=match) as exc:
        load_waypoints(p)
    msg = str(exc.value)
    assert "\n" not in msg  # one line
    assert str(p) in msg


def test_malformed_yaml_and_missing_file(tmp_path):
    p = write(tmp_path, "waypoints:\n  - {quat: [1, 0, 0, 0]\n  - oops: [\n")
    with pytest.raises(InputError, match="malformed YAML at line"):
        load_waypoints(p)
    with pytest.raises(InputError, match="does not exist"):
        load_waypoints(tmp_path / "none.yaml")
    b = tmp_path / "bin.yaml"
    b.write_bytes(b"\xff\xfe\x00\x00")
    with pytest.raises(InputError):
        load_waypoints(b)


def test_the_file_reads_the_same_through_libyaml_and_pyyaml(tmp_path):
    """A file of 300 waypoints in every form, numbers written every way YAML allows (ints, exponents with and
    without a dot or a sign, 17 digits): libyaml's parser gives bit for bit what PyYAML's own gives, and
    every number is Python's float() of its text."""
    import yaml

    from trajgen.io.configs import _loaders

    rng = np.random.default_rng(4)

    def rot():
        return Rotation.random(random_state=rng.integers(1 << 31))

    forms = [lambda: f"quat: [{', '.join(repr(float(x)) for x in rot().as_quat())}]",
             lambda: f"euler: [{rng.uniform(-180, 180):.17g}, {int(rng.integers(-90, 90))}, {rng.uniform(-1, 1):e}], "
                     "seq: ZYX, degrees: true",
             lambda: f"rotvec: [{rng.normal():+.17g}, {rng.normal():.3E}, {rng.normal() * 1e-3:.6e}]",
             lambda: f"matrix: {rot().as_matrix().tolist()}"]
    times = [f"{0.01 * k + 1.7e9:.17g}" if k % 3 else f"{1.7 + 1e-11 * k:.12f}e9" for k in range(300)]
    lines = ["quat_order: xyzw", "limits: {max_angular_velocity: 2, max_angular_acceleration: 8e0}", "waypoints:"]
    lines += [f"  - {{{forms[k % 4]()}, time: {times[k]}, label: 'p{k}'}}" for k in range(300)]
    text = "\n".join(lines) + "\n"
    fast = load_waypoints(write(tmp_path, text))
    slow = parse_waypoints(yaml.load(text, Loader=_loaders()[-1]), "same")
    assert np.array_equal(fast.quats, slow.quats) and np.array_equal(fast.times, slow.times)
    assert np.array_equal(fast.times, [float(x) for x in times]) and fast.limits["max_angular_acceleration"] == 8.0


@pytest.mark.parametrize("text, value", [("1e9", 1e9), ("1.7e9", 1.7e9), ("5e-1", 0.5), ("-2E+4", -2e4), (".5e1", 5.0),
                                         ("1.5e+3", 1500.0), ("7", 7), ("'1e3'", "1e3"), ("1e", "1e"), ("e1", "e1")])
def test_numbers_with_an_exponent_alone_are_numbers(text, value):
    """YAML 1.2 (and Python's float) read 1e9 as a number; PyYAML's YAML 1.1 needs a dot and a signed
    exponent, and gave a Unix timestamp written 1.7e9 as a string. Quoted, it stays a string."""
    from trajgen.io.configs import yaml_document

    got = yaml_document(f"x: {text}", "test")["x"]
    assert got == value and type(got) is type(value)


def test_parse_waypoints_directly():
    wp = parse_waypoints({"waypoints": [{"quat": [1, 0, 0, 0], "time": 0}, {"rotvec": [0, 0, 1], "time": 2}]})
    np.testing.assert_array_equal(wp.times, [0, 2])
    with pytest.raises(InputError, match="mapping"):
        parse_waypoints(None)


def test_angular_jerk_limit_is_applied(tmp_path):
    """`limits: {max_angular_jerk}` limits the tool jerk of the plan (rad/s³), and plan info reports the peak."""
    path = write(tmp_path, """
waypoints:
  - {rotvec: [0, 0, 0]}
  - {rotvec: [0, 0, 1.2]}
  - {rotvec: [0.6, 0, 1.2]}
limits: {max_angular_velocity: 2.0, max_angular_acceleration: 6.0, max_angular_jerk: 30.0}
rate: 400
""")
    wp = load_waypoints(path)
    assert wp.limits["max_angular_jerk"] == 30.0
    traj = wp.plan()
    assert traj.info["limits"]["max_angular_jerk"] == 30.0
    jerk = traj.spline.spline.derivatives(traj.t, 3)
    peak = np.linalg.norm(angular_jerk(*jerk), axis=1).max()
    assert 0.9 * 30.0 <= peak <= 30.0 * (1 + 1e-9)  # limited, and the limit is what shapes the timing
    assert traj.info["peak_angular_jerk"] == pytest.approx(peak, rel=1e-9)
    unlimited = load_waypoints(write(tmp_path, path.read_text().replace(", max_angular_jerk: 30.0", ""), "b.yaml")).plan()
    assert unlimited.info["peak_angular_jerk"] > 2 * 30.0
    assert unlimited.duration < traj.duration


def test_timed_file_with_limits_warns_on_the_command_line(tmp_path, capsys):
    """Limits with times are checked: the plan is written as timed, and one warning line names the excess."""
    from trajgen.app.cli import main

    path = write(tmp_path, """
waypoints:
  - {rotvec: [0, 0, 0], time: 0}
  - {rotvec: [0, 0, 1.5], time: 2}
limits: {max_angular_velocity: 0.01, max_angular_acceleration: 100}
""")
    out = tmp_path / "p.csv"
    assert main(["plan", str(path), "--rate", "100", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    warnings = [line for line in err.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1 and "max_angular_velocity" in warnings[0] and "angular_acceleration" not in warnings[0]
    assert out.is_file()
