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

import errno
import json
import math
import os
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
    """Lines of a binary stream (standard input), read by a thread; :meth:`poll` never blocks.

    A stream with a file descriptor (standard input) is read with ``os.read`` on it, never through the
    buffered stream: the thread blocks in a read for as long as the input stays open, and a buffered read
    would hold the stream's lock all that time, which a forked child (it closes its standard input first)
    and the interpreter's own shutdown (it flushes standard input) then wait on for ever, or abort on.
    """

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
        try:
            lines = _fd_lines(self.stream.fileno())
        except (AttributeError, OSError, ValueError):      # no descriptor (io.UnsupportedOperation is an OSError)
            lines = (line[:MAX_MESSAGE] for line in self.stream)
        for line in lines:
            if line.strip():
                self._queue.put((time.perf_counter(), line))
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


def _fd_lines(fd: int):
    """The lines read from descriptor ``fd`` with ``os.read`` until end of file (or a read error), each at most
    ``MAX_MESSAGE`` bytes: the rest of a longer line is dropped, so memory stays bounded whatever arrives."""
    pending, dropping = b"", False
    while True:
        try:
            chunk = os.read(fd, 65536)
        except OSError:
            break
        if not chunk:
            break
        if dropping:                                    # the rest of a line that was too long
            cut = chunk.find(b"\n")
            if cut < 0:
                continue
            chunk, dropping = chunk[cut:], False
        *lines, pending = (pending + chunk).split(b"\n")
        yield from (line[:MAX_MESSAGE] for line in lines)
        if len(pending) > MAX_MESSAGE:
            pending, dropping = pending[:MAX_MESSAGE], True
    if pending:
        yield pending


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
        """Bind the address (InputError saying why it cannot be: a port in use or privileged, a host that is
        not an IPv4 address of this machine)."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind((self.host, self.port))
        except OSError as exc:
            sock.close()
            raise InputError(self._bind_error(exc)) from None
        sock.setblocking(False)
        self.sock = sock
        return self

    def _bind_error(self, exc: OSError) -> str:
        where = f"--follow {f'udp://{self.host}:{self.port}'!r}"
        why = exc.strerror or str(exc)
        if exc.errno == errno.EADDRINUSE:
            return f"{where}: port {self.port} is in use on {self.host} ({why}); choose a free port"
        if exc.errno == errno.EACCES:
            return f"{where}: port {self.port} needs privileges to listen on ({why}); choose a port from 1024 to 65535"
        if isinstance(exc, socket.gaierror) or exc.errno == errno.EADDRNOTAVAIL:
            return (f"{where}: {self.host} is not an IPv4 address of this machine ({why}), so nothing can be "
                    f"received there; listen on 127.0.0.1 (this machine) or 0.0.0.0 (every interface, with "
                    f"--allow naming the senders)")
        return f"{where}: cannot listen there ({why}); check the host and port"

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
    if parts.scheme != "udp" or not parts.hostname:
        raise InputError(f"--follow {text!r}: expected '-' (JSON lines on standard input) or udp://127.0.0.1:PORT")
    if parts.path not in ("", "/") or parts.query or parts.fragment or "@" in parts.netloc:
        raise InputError(f"--follow {text!r}: a UDP source is udp://HOST:PORT and nothing else (no user, path, "
                         f"query or fragment), e.g. udp://127.0.0.1:5005")
    return UdpSource(parts.hostname, _port(text, parts), allow)


def _port(text: str, parts) -> int:
    """The port of a ``udp://`` address: 1 to 65535, else one InputError line."""
    raw = parts.netloc.rpartition("]")[2] if parts.netloc.startswith("[") else parts.netloc
    raw = raw.partition(":")[2]
    try:
        port = parts.port
    except ValueError:
        port = None
    if not raw:
        raise InputError(f"--follow {text!r}: no port; give udp://HOST:PORT with PORT from 1 to 65535, "
                         f"e.g. udp://127.0.0.1:5005")
    if port is None or not 1 <= port <= 65535:
        raise InputError(f"--follow {text!r}: port {raw} is not a number from 1 to 65535; "
                         f"e.g. udp://127.0.0.1:5005")
    return port


__all__ = ["Rejected", "StdinSource", "UdpSource", "open_source", "parse_target"]
