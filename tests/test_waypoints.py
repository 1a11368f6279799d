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


# ------------------------------------------------------------------------------------------------ what YAML allows
def _python_loader_only(monkeypatch):
    """Read with PyYAML's own loader alone, as where PyYAML has no libyaml (the fallback after a libyaml error)."""
    from trajgen.io import configs

    python = configs._loaders()[-1]
    monkeypatch.setattr(configs, "_loaders", lambda: [python])


@pytest.mark.parametrize("reader", ["libyaml", "pyyaml"])
def test_anchors_aliases_and_merge_keys_still_read(tmp_path, monkeypatch, reader):
    """A small file sharing entries by anchors, aliases and merge keys (an own key overriding a merged one) reads
    as YAML defines it, through either loader; the checks below (keys given twice, alias bombs) leave it alone."""
    if reader == "pyyaml":
        _python_loader_only(monkeypatch)
    p = write(tmp_path, """
        description: {shared: &deg {seq: ZYX, degrees: true}}
        limits: &lim {max_angular_velocity: 2.0, max_angular_acceleration: 8.0}
        waypoints:
          - {<<: *deg, euler: [0, 0, 0]}
          - &second {<<: *deg, euler: [30, 20, 0]}
          - {<<: [*second, {label: merged}], euler: [0.5, 0.2, 0], degrees: false}
          - {rotvec: &axis [0, 0, 0.5], dwell: 0.2}
          - {<<: *deg, euler: [-30, 0, 10], label: again}
          - {rotvec: *axis}
    """)
    wp = load_waypoints(p)
    expected = [Rotation.from_euler("ZYX", [0, 0, 0], degrees=True), Rotation.from_euler("ZYX", [30, 20, 0], degrees=True),
                Rotation.from_euler("ZYX", [0.5, 0.2, 0]), Rotation.from_rotvec([0, 0, 0.5]),
                Rotation.from_euler("ZYX", [-30, 0, 10], degrees=True), Rotation.from_rotvec([0, 0, 0.5])]
    for got, rot in zip(wp.quats, expected, strict=True):
        assert quat.rotation_angle(got, rot.as_quat(scalar_first=True)) <= 1e-12
    assert wp.limits == {"max_angular_velocity": 2.0, "max_angular_acceleration": 8.0} and wp.dwell == {3: 0.2}
    assert wp.labels == ["0", "1", "merged", "3", "again", "5"]


ALIAS_BOMB = ("description:\n  a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n"
              + "".join(f"  a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 10)}]\n" for k in range(1, 9))
              + "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\nrate: 100\n")


@pytest.mark.parametrize("reader", ["libyaml", "pyyaml"])
@pytest.mark.parametrize("where", ["rate", "label", "quat", "merge"])
def test_an_alias_bomb_is_refused_at_once(tmp_path, monkeypatch, reader, where):
    """643 bytes whose aliases expand to 2·10⁹ values: refused with one line in well under a second, before a
    check, a message or a label walks it (it hung, or ran out of memory, in repr / str / np.asarray)."""
    import time

    if reader == "pyyaml":
        _python_loader_only(monkeypatch)
    text = {"rate": ALIAS_BOMB.replace("rate: 100", "rate: *a8"),
            "label": ALIAS_BOMB.replace("time: 0}", "time: 0, label: *a8}"),
            "quat": ALIAS_BOMB.replace("[1, 0, 0, 0], time: 0", "*a8, time: 0"),
            # merge keys nest too: each level merges the one below ten times
            "merge": ("description:\n  m0: &m0 {a: 1, b: 2, c: 3}\n"
                      + "".join(f"  m{k}: &m{k} {{<<: [{', '.join([f'*m{k - 1}'] * 10)}]}}\n" for k in range(1, 9))
                      + "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\n")}[where]
    start = time.perf_counter()
    with pytest.raises(InputError, match=r"the YAML expands to [\d,]+ values, more than the 1,000,000 a trajgen file "
                                         r"may hold") as exc:
        load_waypoints(write(tmp_path, text))
    assert time.perf_counter() - start < 5 and "\n" not in str(exc.value) and len(str(exc.value)) < 400


@pytest.mark.parametrize("reader", ["libyaml", "pyyaml"])
def test_a_document_holding_itself_or_nested_too_deep_is_one_line(tmp_path, monkeypatch, reader):
    if reader == "pyyaml":
        _python_loader_only(monkeypatch)
    base = "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\n"
    with pytest.raises(InputError, match=r"the value anchored at line 4 holds an alias of itself"):
        load_waypoints(write(tmp_path, base + "rate: &r [*r]\n"))
    for depth in (150, 5000):  # beyond the bound; beyond what either YAML reader can compose
        with pytest.raises(InputError, match=r"nest|nesting") as exc:
            load_waypoints(write(tmp_path, base + "name: " + "[" * depth + "]" * depth + "\n"))
        assert "\n" not in str(exc.value)


def test_the_largest_waypoint_file_is_within_the_bound():
    """10⁴ waypoints (the most trajgen plans) as 3×3 matrices with a time and a label each, the heaviest form:
    about 2·10⁵ values, read whole, well within the bound."""
    from trajgen.io.configs import MAX_YAML_VALUES, yaml_document

    rows = Rotation.from_rotvec(np.outer(np.arange(10_000) * 1e-3, [0, 0, 1])).as_matrix().round(12).tolist()
    text = "waypoints:\n" + "".join(f"  - {{matrix: {m}, time: {k * 0.01:.2f}, label: w{k}}}\n" for k, m in enumerate(rows))
    assert 5 * 19 * 10_000 < MAX_YAML_VALUES
    doc = yaml_document(text, "big")
    assert len(doc["waypoints"]) == 10_000 and doc["waypoints"][-1]["label"] == "w9999"


@pytest.mark.parametrize("reader", ["libyaml", "pyyaml"])
@pytest.mark.parametrize("text, key, line", [
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\nrate: 100\nrate: 5\n", "'rate'", 5),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [1, 0, 0, 0], quat: [0, 0, 1, 0], time: 1}\n", "'quat'", 3),
    ("limits: {max_angular_velocity: 1, max_angular_velocity: 2, max_angular_acceleration: 1}\n"
     "waypoints:\n  - {quat: [1, 0, 0, 0]}\n  - {quat: [0, 0, 1, 0]}\n", "'max_angular_velocity'", 1),
    ("description: {d: &d {seq: ZYX, seq: xyz}}\nwaypoints:\n  - {<<: *d, euler: [0, 0, 0], time: 0}\n"
     "  - {quat: [0, 0, 1, 0], time: 1}\n", "'seq'", 1),                 # inside a mapping merged elsewhere
    ("description: {a: &a {x: 1}, b: &b {y: 1}}\nname: {<<: *a, <<: *b}\n"
     "waypoints:\n  - {quat: [1, 0, 0, 0], time: 0}\n  - {quat: [0, 0, 1, 0], time: 1}\n", "'<<'", 2),
    ("waypoints:\n  - {quat: [1, 0, 0, 0], time: 0, 1: a, 1.0: b}\n  - {quat: [0, 0, 1, 0], time: 1}\n", "1.0", 2),
])
def test_a_key_given_twice_is_refused_naming_it_and_its_line(tmp_path, monkeypatch, reader, text, key, line):
    """YAML resolves a repeated key silently to its last value (`rate: 100` then `rate: 5` planned at 5 Hz)."""
    if reader == "pyyaml":
        _python_loader_only(monkeypatch)
    with pytest.raises(InputError, match=rf"duplicate key {key} at line {line}, column \d+ \(first at line \d+, "
                                         r"column \d+\): give each key once") as exc:
        load_waypoints(write(tmp_path, text))
    assert "\n" not in str(exc.value)


def test_a_key_given_twice_is_refused_in_every_config(tmp_path):
    """The one YAML reader of the project: the wrist and servo configs refuse a repeated key as well."""
    import trajgen
    from drivers.config import load_servos
    from trajgen.io import config_path

    wrist = config_path("wrist.yaml").read_text() + "family: tait_bryan\n"
    with pytest.raises(InputError, match=r"^wrist config .*w\.yaml: duplicate key 'family' at line \d+"):
        trajgen.load_wrist(write(tmp_path, wrist, "w.yaml"))
    servos = config_path("servos.yaml").read_text() + "baud: 57600\n"
    with pytest.raises(InputError, match=r"^servo config .*s\.yaml: duplicate key 'baud' at line \d+"):
        load_servos(write(tmp_path, servos, "s.yaml"))


@pytest.mark.parametrize("entry, what", [
    ("{quat: [true, false, false, false]}", "quat"), ("{quat: ['1', '0', '0', '0']}", "quat"),
    ("{euler: [0, '45', 0], seq: ZYX}", "euler"), ("{rotvec: [0, 0, false]}", "rotvec"),
    ("{matrix: [[1, 0, 0], [0, 1, 0], [0, 0, true]]}", "matrix"), ("{matrix: [[1, 0, 0], [0, 1, 0], '001']}", "matrix"),
    ("{quat: [1, 0, 0, 0], time: '0'}", "time"), ("{quat: [1, 0, 0, 0], time: true}", "time"),
])
def test_booleans_and_text_are_not_numbers(tmp_path, entry, what):
    """`rate: "500"` was refused while `quat: ["1", "0", "0", "0"]` and `quat: [true, false, false, false]` were
    planned: every numeric entry refuses them, naming the waypoint and the entry."""
    text = f"waypoints:\n  - {entry[:-1]}, time: 0}}\n  - {{quat: [0, 0, 1, 0], time: 1}}\n" if "time" not in entry \
        else f"waypoints:\n  - {entry}\n  - {{quat: [0, 0, 1, 0], time: 1}}\n"
    with pytest.raises(InputError, match=rf": waypoint 0: {what} must be ") as exc:
        load_waypoints(write(tmp_path, text))
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("limits", ["0", "[]", "", "false", "fast", "[1, 2]"])
def test_limits_that_are_not_a_mapping_are_refused(tmp_path, limits):
    """`limits: 0` and `limits: []` were taken as no limits; an empty `limits:` (null) is refused too (the docs
    never made it mean none): leave the key out."""
    text = f"waypoints:\n  - {{quat: [1, 0, 0, 0], time: 0}}\n  - {{quat: [0, 0, 1, 0], time: 1}}\nlimits: {limits}\n"
    with pytest.raises(InputError, match=r": limits must be a mapping such as .*; leave the key out for none$"):
        load_waypoints(write(tmp_path, text))
    assert parse_waypoints({"waypoints": [{"quat": [1, 0, 0, 0], "time": 0}, {"quat": [0, 0, 1, 0], "time": 1}],
                            "limits": {}}).limits == {}


def test_keys_that_are_not_text_are_unknown_keys():
    """`1: x` beside text keys made sorting the unknown keys a TypeError traceback."""
    good = [{"quat": [1, 0, 0, 0], "time": 0}, {"quat": [0, 0, 1, 0], "time": 1}]
    with pytest.raises(InputError, match=r"^f: unknown key 1 \(allowed: description, "):
        parse_waypoints({"waypoints": good, 1: "x", "foo": 3}, "f")
    with pytest.raises(InputError, match=r"^f: waypoint 0: unknown key None \(allowed: degrees, "):
        parse_waypoints({"waypoints": [{**good[0], None: 2, "foo": 3}, good[1]]}, "f")
    with pytest.raises(InputError, match=r"^f: limits: unknown key 2 "):
        parse_waypoints({"waypoints": good, "limits": {2: 1, "x": 1}}, "f")


def test_messages_show_long_values_cut_short():
    """A message shows the value it refuses, but never all of a large one (an alias bomb within the bound, a long
    list or text, a huge integer): one short line whatever the file holds."""
    good = [{"quat": [1, 0, 0, 0], "time": 0}, {"quat": [0, 0, 1, 0], "time": 1}]
    nested = [list(range(100))] * 100
    for doc in ({"waypoints": good, "rate": list(range(10**5))}, {"waypoints": good, "rate": [nested] * 50},
                {"waypoints": good, "quat_order": "x" * 10**6}, {"waypoints": good, "x" * 10**6: 1},
                {"waypoints": good, "rate": 10**4000}, {"waypoints": [{**good[0], "quat": nested}, good[1]]},
                {"waypoints": [{**good[0], "label": nested}, good[1]]},
                {"waypoints": good, "limits": {"max_angular_velocity": "v" * 10**6}}):
        with pytest.raises(InputError) as exc:
            parse_waypoints(doc, "f")
        assert len(str(exc.value)) < 300 and "\n" not in str(exc.value), str(exc.value)[:300]


def test_a_path_that_is_not_a_regular_file_says_what_it_is(tmp_path):
    """`plan /dev/null` said the file "does not exist"; it says what the path is."""
    import os

    with pytest.raises(InputError, match=r"^waypoint file /dev/null is a character device, not a regular file: give "
                                         r"the path of a YAML file$"):
        load_waypoints(os.devnull)
    if not hasattr(os, "mkfifo"):
        return
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match=r"pipe\.yaml is a named pipe, not a regular file"):
        load_waypoints(fifo)
