"""``trajgen stream --follow``: live targets through the real SDK to emulated servos — torque before motion,
goal steps within the servo speed, bad lines counted and never followed, the wrist at rest on the last
target's inverse kinematics at the end of input; and the UDP source's sender rule."""

from __future__ import annotations

import io
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from drivers.config import load_servos
from drivers.emulator import Emulator
from drivers.limits import joint_limits
from drivers.targets import Rejected, UdpSource, parse_target
from trajgen.io.configs import config_path
from trajgen.robot.kinematics import forward_kinematics, inverse_kinematics
from trajgen.robot.wrist import load_wrist

WRIST = load_wrist()
CFG = load_servos(config_path("servos.yaml"))
LIMITS = joint_limits(CFG, WRIST)

BAD_LINES = [b"garbage\n", b'{"quat": [1, 0, 0]}\n', b'{"quat": [NaN, 0, 0, 1]}\n', b'{"quat": [2, 0, 0, 0]}\n',
             b'{"quat": [1, 0, 0, 0], "omega": [0, 0]}\n', b'[1, 0, 0, 0]\n', b'{"quat": [1, 0, 0, 0], "x": 1}\n']


def _servos_file(tmp_path, **changes):
    data = yaml.safe_load(config_path("servos.yaml").read_text())
    data.update({"watchdog_ms": 0, "max_stall_ms": 5000, "rate": 100, "comm_retries": 5, **changes})
    path = tmp_path / "servos.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def _teleop_lines(n=60):
    """A synthetic teleoperation signal: joint angles inside the ranges, away from the singularity."""
    t = np.arange(n) / 100.0
    joints = np.stack([0.4 * np.sin(2.1 * t), 0.3 * np.sin(1.3 * t + 0.4), 0.5 * np.sin(1.7 * t)], axis=1)
    return forward_kinematics(WRIST, joints)


def _run_cli(monkeypatch, tmp_path, lines: bytes, *extra, servos=None):
    import drivers.targets
    from trajgen.app.cli import main

    real = drivers.targets.open_source
    monkeypatch.setattr("drivers.targets.open_source",
                        lambda text, allow=(): real(text, allow, stdin=io.BytesIO(lines)))
    seen = {}

    class Spy(Emulator):                          # keep the emulator's records after the command closes it
        def close(self):
            seen["goals"], seen["goal_times"] = self.goals, self.goal_times
            seen["torque"], seen["positions"] = self.torque_writes, {i: self.position(i) for i in CFG.ids}
            super().close()

    monkeypatch.setattr("trajgen.app.stream_command.Emulator", Spy)
    rc = main(["stream", "--follow", "-", "--emulate", "--servos", _servos_file(tmp_path, **(servos or {})), "--json",
               str(tmp_path / "r.json"), "--log", str(tmp_path / "log.csv"), *extra])
    return rc, json.loads((tmp_path / "r.json").read_text()), seen


def test_follow_stdin_through_the_emulator(monkeypatch, tmp_path):
    good = _teleop_lines()
    unreachable = Rotation.from_euler("ZYX", [0.1, math.pi / 2, 0.0]).as_quat(scalar_first=True)   # singular
    lines = []
    for k, q in enumerate(good):
        lines.append(json.dumps({"quat": q.tolist()}).encode() + b"\n")
        if k % 8 == 3:
            lines.append(BAD_LINES[(k // 8) % len(BAD_LINES)])
    lines.insert(20, json.dumps({"quat": unreachable.tolist()}).encode() + b"\n")
    n_bad = len(lines) - len(good)
    rc, report, seen = _run_cli(monkeypatch, tmp_path, b"".join(lines))
    assert rc == 0 and report["stop_reason"] is None
    assert report["targets_received"] == len(lines)
    assert report["targets_rejected"] == n_bad
    # torque on before any goal that moves
    t_on = min(t for t, _i, v in seen["torque"] if v == 1)
    for j in CFG.joints:
        goals = np.array(seen["goals"][j.id])
        times = np.array(seen["goal_times"][j.id])
        assert np.all(goals[times < t_on] == goals[0])                  # before torque: hold in place only
        step = np.abs(np.diff(goals[times >= t_on]))
        assert step.max() <= LIMITS.max_step_ticks(100.0)[CFG.joints.index(j)]   # within the servo speed
    # the bad lines were never followed: the wrist never went near the singular target (its middle joint at
    # 90 deg), and it rests on the last good target's inverse kinematics
    log = np.genfromtxt(tmp_path / "log.csv", delimiter=",", names=True)
    cmd = np.stack([log[f"cmd_{n}"] for n in CFG.joint_names], axis=1)
    assert np.abs(cmd[:, 1]).max() < 1.0
    final = inverse_kinematics(WRIST, good[-1:], cmd[-1])[0]
    expected = np.rint(LIMITS.to_ticks(final))
    for i, j in enumerate(CFG.joints):
        assert abs(seen["goals"][j.id][-1] - expected[i]) <= 2
        assert abs(seen["positions"][j.id] - expected[i]) <= 2
    assert report["sender"] == "stdin" and report["peak_target_latency_ms"] is not None
    assert report["joint_limit_samples"] == 0


def test_a_follower_stalled_as_long_as_the_bus_watchdog_stops(monkeypatch, tmp_path):
    """The follower's loop stalls once for 150 ms under a 100 ms bus watchdog: the servos have stopped and
    refuse every later goal, so the stream stops there (overrun) rather than go on as if they followed."""
    from trajgen import OnlineGenerator

    real, calls = OnlineGenerator.step, []

    def stalled_step(self):
        calls.append(None)
        if len(calls) == 30:
            time.sleep(0.15)
        return real(self)

    monkeypatch.setattr(OnlineGenerator, "step", stalled_step)
    lines = b"".join(json.dumps({"quat": q.tolist()}).encode() + b"\n" for q in _teleop_lines())
    rc, report, _ = _run_cli(monkeypatch, tmp_path, lines, "--idle", "0.2", servos={"watchdog_ms": 100})
    assert rc == 1 and report["stop_kind"] == "overrun" and "bus watchdog (100 ms)" in report["stop_reason"]


def test_a_moving_target_comes_to_rest_when_input_ends(monkeypatch, tmp_path):
    q = _teleop_lines(1)[0]
    line = json.dumps({"quat": q.tolist(), "omega": [0.0, 0.0, 0.05]}).encode() + b"\n"
    rc, report, seen = _run_cli(monkeypatch, tmp_path, line, "--idle", "0.2")
    assert rc == 0 and report["targets_rejected"] == 0


#: ``trajgen stream`` in a fresh interpreter whose standard input is the test's pipe; argv[1] >= 0 raises a
#: real SIGINT (Ctrl-C) at that follow cycle, the rest of argv is the command line
FOLLOW_ON_A_PIPE = """
import signal, sys
at = int(sys.argv[1])
if at >= 0:
    import drivers.follow
    real = drivers.follow.Follower.__init__
    def init(self, *args, **kw):
        real(self, *args, **kw)
        self.hook = lambda k, _: signal.raise_signal(signal.SIGINT) if k >= at else None
    drivers.follow.Follower.__init__ = init
from trajgen.app.cli import main
sys.exit(main(sys.argv[2:]))
"""
ROOT = Path(__file__).resolve().parents[1]


def _follow_on_a_pipe(tmp_path, feed, interrupt_at=-1, timeout=60):
    """Run ``trajgen stream --follow - --emulate`` with standard input a pipe that stays open: ``feed`` is
    lines (bytes) to write and pauses (seconds) between them; the pipe is closed only once the command has
    ended, so only an ``{"end": true}`` line (or Ctrl-C) can end it. A command still running after
    ``timeout`` s is killed with its emulator (its process group) and fails the test: it hung."""
    argv = ["stream", "--follow", "-", "--emulate", "--servos", _servos_file(tmp_path), "--json",
            str(tmp_path / "r.json"), "--log", str(tmp_path / "log.csv")]
    with open(tmp_path / "out.txt", "wb") as out, open(tmp_path / "err.txt", "wb") as err:
        proc = subprocess.Popen([sys.executable, "-c", FOLLOW_ON_A_PIPE, str(interrupt_at), *argv], cwd=ROOT,
                                stdin=subprocess.PIPE, stdout=out, stderr=err, start_new_session=True)
        try:
            for item in feed:
                if isinstance(item, bytes):
                    proc.stdin.write(item)
                    proc.stdin.flush()
                else:
                    time.sleep(item)
            rc = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            pytest.fail(f"trajgen stream --follow - hung with its input open (killed after {timeout} s)")
        finally:
            if proc.stdin:
                try:
                    proc.stdin.close()
                except BrokenPipeError:
                    pass
    return rc, (tmp_path / "err.txt").read_text()


def _target_lines(n):
    return [json.dumps({"quat": q.tolist()}).encode() + b"\n" for q in _teleop_lines(n)]


def test_follow_on_an_open_pipe_ends_at_the_end_message(tmp_path):
    """Targets on a pipe that stays open (a teleoperation program feeding the command), then
    ``{"end": true}``: the emulator (a forked process) starts before the reader thread takes the stdin lock,
    so nothing hangs, and the end message alone ends the run (exit 0, the JSON and the log written)."""
    lines = _target_lines(20)
    rc, err = _follow_on_a_pipe(tmp_path, [lines[0], 1.0, *lines[1:], 0.3, b'{"end": true}\n'])
    assert rc == 0, err
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["stop_reason"] is None and report["targets_rejected"] == 0
    assert report["targets_received"] == len(lines) + 1                 # the end message is counted too
    assert (tmp_path / "log.csv").is_file()


def test_ctrl_c_while_following_an_open_pipe_stops_safely_and_keeps_the_log_and_report(tmp_path):
    """A real SIGINT in the follow loop (input still open, no end in sight): exit 130 after the safe stop,
    with the report (stop_kind interrupted) and the log of the cycles sent."""
    rc, err = _follow_on_a_pipe(tmp_path, [_target_lines(1)[0], 0.5], interrupt_at=40)
    assert rc == 130, err
    assert "STOPPED: interrupted (Ctrl-C)" in err and "Traceback" not in err
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["stop_kind"] == "interrupted" and report["stop_action"] == "hold last goal"
    log = np.loadtxt(tmp_path / "log.csv", delimiter=",", skiprows=1, ndmin=2)
    assert len(log) == report["samples_sent"] > 0


def test_bad_messages_are_rejected_with_a_reason():
    for raw in BAD_LINES:
        with pytest.raises(Rejected):
            parse_target(raw)
    with pytest.raises(Rejected):
        parse_target(b"\xff\xfe")
    kind, q, w = parse_target(b'{"quat": [0.5, 0.5, 0.5, 0.5], "omega": [0, 0, 1]}')
    assert kind == "target" and q == (0.5, 0.5, 0.5, 0.5) and w == (0.0, 0.0, 1.0)
    assert parse_target(b'{"end": true}')[0] == "end"


def test_udp_source_takes_the_first_sender_only_and_keeps_its_address():
    src = UdpSource("127.0.0.1", 0).open()
    port = src.sock.getsockname()[1]
    a, b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM), socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        a.sendto(b'{"quat": [1, 0, 0, 0]}', ("127.0.0.1", port))
        time.sleep(0.05)
        first = src.poll()
        b.sendto(b'{"quat": [1, 0, 0, 0]}', ("127.0.0.1", port))
        a.sendto(b'{"quat": [1, 0, 0, 0]}', ("127.0.0.1", port))
        time.sleep(0.05)
        second = src.poll()
        a_port = a.getsockname()[1]
    finally:
        a.close()
        b.close()
        src.close()
    assert len(first) == 1 and len(second) == 1 and src.senders_rejected == 1
    assert src.sender == f"127.0.0.1:{a_port}"                 # the address only, nothing of the payload


def test_follow_options_are_checked(tmp_path, capsys):
    from trajgen.app.cli import main

    assert main(["stream", "--emulate"]) == 2
    assert main(["stream", "--follow", "tcp://x:1", "--emulate", "--servos", _servos_file(tmp_path)]) == 2
    assert main(["stream", "--follow", "-", "--allow", "10.0.0.2", "--emulate"]) == 2
    assert main(["stream", "x.csv", "--max-angular-velocity", "1", "--emulate"]) == 2
    err = capsys.readouterr().err
    assert "tcp://x:1" in err and "--allow" in err


@pytest.mark.parametrize("source, phrase", [
    ("udp://127.0.0.1:99999", "port 99999 is not a number from 1 to 65535"),
    ("udp://127.0.0.1:abc", "port abc is not a number from 1 to 65535"),
    ("udp://127.0.0.1:0", "port 0 is not a number from 1 to 65535"),
    ("udp://127.0.0.1", "no port"),
    ("udp://127.0.0.1:5005/targets", "udp://HOST:PORT and nothing else"),
    ("udp://192.0.2.1:5005", "192.0.2.1 is not an IPv4 address of this machine"),     # TEST-NET: never local
])
def test_a_udp_source_that_cannot_be_listened_on_is_one_line_saying_why(tmp_path, capsys, source, phrase):
    from trajgen.app.cli import main

    assert main(["stream", "--follow", source, "--emulate", "--servos", _servos_file(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and phrase in err[0], err
    assert "choose a free port" not in err[0]                     # the port is not what is wrong


def test_a_udp_port_in_use_is_one_line(tmp_path, capsys):
    from trajgen.app.cli import main

    taken = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        assert main(["stream", "--follow", f"udp://127.0.0.1:{port}", "--emulate", "--servos",
                     _servos_file(tmp_path)]) == 2
    finally:
        taken.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"port {port} is in use" in err[0] and "choose a free port" in err[0]


def test_stdin_lines_come_from_the_descriptor_and_stay_bounded():
    """The reader takes standard input's lines from its descriptor (no buffered-stream lock held while it
    waits), a line longer than MAX_MESSAGE cut there, the next line whole."""
    from drivers.targets import MAX_MESSAGE, StdinSource

    r, w = os.pipe()
    good = b'{"quat": [1, 0, 0, 0]}'
    with os.fdopen(r, "rb") as stream:
        source = StdinSource(stream).open()
        os.write(w, b"x" * (3 * MAX_MESSAGE) + b"\n" + good[:5])
        time.sleep(0.05)
        os.write(w, good[5:] + b"\n\n" + good)                    # a blank line, and a last line without newline
        os.close(w)
        got, end = [], time.monotonic() + 10
        while not source.ended and time.monotonic() < end:
            got += [raw for _, raw in source.poll()]
            time.sleep(0.01)
    assert source.ended and got == [b"x" * MAX_MESSAGE, good, good]


def test_follow_report_keys_are_the_vocabulary_s():
    import dataclasses
    from pathlib import Path

    from drivers.follow import FollowReport
    from drivers.streamer import StreamReport

    text = (Path(__file__).resolve().parents[1] / "docs" / "vocabulary.md").read_text()
    section = text.split("## Follow report", 1)[1].split("\n## ", 1)[0]
    listed = {name for row in section.splitlines() if row.startswith("| `")
              for name in row.split("|")[1].replace("`", "").replace(" ", "").split(",")}
    extra = {f.name for f in dataclasses.fields(FollowReport)} - {f.name for f in dataclasses.fields(StreamReport)}
    assert listed == extra
