"""Live orientation targets for ``trajgen stream --follow``: JSON lines on standard input or UDP datagrams.

Each message is one JSON object ``{"quat": [w, x, y, z]}``, optionally with ``"omega": [x, y, z]`` (rad/s,
world frame: the target moves on at that rate until the next one), or ``{"end": true}`` (no more targets). A
message is rejected — counted, never followed — unless it is valid UTF-8 JSON of that form with finite
numbers, a quaternion of norm 1 ± 1e-6 (:func:`trajgen.online.generator.unit_quaternion`) and a rate of 3
numbers; the generator then refuses targets outside the wrist's reach. A UDP source listens on the address
it names (``udp://127.0.0.1:PORT`` unless the user writes another) and accepts datagrams from the first sender
only, or from the hosts ``--allow`` names; other senders are rejected and counted. Only the sender's address
(host and port) is kept.
"""

from __future__ import annotations

import json
import math
import queue
import socket
import sys
import threading
import time
from urllib.parse import urlsplit

from trajgen.errors import InputError
from trajgen.online.generator import unit_quaternion

MAX_MESSAGE = 4096          # bytes: a target is a few dozen


class Rejected(ValueError):
    """A message that is not a valid target (its text says why)."""


def parse_target(raw: bytes | str):
    """``("target", quat, omega)`` or ``("end", None, None)`` from one message; :class:`Rejected` otherwise."""
    try:
        doc = json.loads(raw)
    except (ValueError, UnicodeDecodeError) as exc:
        raise Rejected(f"not JSON ({exc.__class__.__name__})") from None
    if not isinstance(doc, dict):
        raise Rejected("not a JSON object")
    if doc.get("end") is True and len(doc) == 1:
        return "end", None, None
    extra = set(doc) - {"quat", "omega"}
    if extra or "quat" not in doc:
        raise Rejected("expected {\"quat\": [w, x, y, z]} with an optional \"omega\": [x, y, z]")
    quat, omega = doc["quat"], doc.get("omega")
    if not isinstance(quat, list) or len(quat) != 4 or not all(_number(c) for c in quat):
        raise Rejected("quat must be a list of 4 finite numbers")
    try:
        q = unit_quaternion(quat)
    except InputError as exc:
        raise Rejected(str(exc)) from None
    if omega is not None and (not isinstance(omega, list) or len(omega) != 3 or not all(_number(c) for c in omega)):
        raise Rejected("omega must be a list of 3 finite numbers")
    return "target", q, None if omega is None else tuple(float(c) for c in omega)


def _number(c) -> bool:
    return isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c)


class StdinSource:
    """Lines of a binary stream (standard input), read by a thread; :meth:`poll` never blocks."""

    def __init__(self, stream=None):
        self.stream = stream if stream is not None else sys.stdin.buffer
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self.ended = False
        self.sender = "stdin"
        self.senders_rejected = 0
        self._thread = threading.Thread(target=self._read, name="trajgen-follow-stdin", daemon=True)

    def open(self):
        self._thread.start()
        return self

    def _read(self) -> None:
        for line in self.stream:
            if line.strip():
                self._queue.put((time.perf_counter(), line[:MAX_MESSAGE]))
        self._queue.put(None)

    def poll(self):
        """The messages received since the last call, as ``(receive time, bytes)``."""
        out = []
        while True:
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                return out
            if item is None:
                self.ended = True
                return out
            out.append(item)

    def close(self) -> None:
        pass


class UdpSource:
    """Datagrams on a UDP address; the first sender (or the ``allow`` hosts) only."""

    def __init__(self, host: str, port: int, allow=()):
        self.host, self.port = host, port
        self.allow = set(allow)
        self.sender: str | None = None
        self.senders_rejected = 0
        self.ended = False
        self.sock: socket.socket | None = None

    def open(self):
        try:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind((self.host, self.port))
        except OSError as exc:
            raise InputError(f"--follow udp://{self.host}:{self.port}: cannot listen there ({exc.strerror}); "
                             f"choose a free port") from None
        sock.setblocking(False)
        self.sock = sock
        return self

    def poll(self):
        out = []
        while True:
            try:
                data, (host, port) = self.sock.recvfrom(MAX_MESSAGE)
            except (BlockingIOError, InterruptedError):
                return out
            if self.allow:
                ok = host in self.allow
            else:
                if self.sender is None:
                    self.sender = f"{host}:{port}"
                ok = self.sender == f"{host}:{port}"
            if not ok:
                self.senders_rejected += 1
                continue
            if self.sender is None:
                self.sender = f"{host}:{port}"
            out.append((time.perf_counter(), data))

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()


def open_source(text: str, allow=(), stdin=None):
    """The source ``--follow`` names: ``-`` (standard input) or ``udp://HOST:PORT``; InputError otherwise."""
    if text == "-":
        return StdinSource(stdin)
    parts = urlsplit(text)
    if parts.scheme == "udp" and parts.hostname and parts.port:
        return UdpSource(parts.hostname, parts.port, allow)
    raise InputError(f"--follow {text!r}: expected '-' (JSON lines on standard input) or udp://127.0.0.1:PORT")


__all__ = ["Rejected", "StdinSource", "UdpSource", "open_source", "parse_target"]
