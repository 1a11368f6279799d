"""Emulated Dynamixel X-series servos speaking Protocol 2.0 on a pseudo-terminal, for tests without hardware.

The real SDK opens :attr:`Emulator.port_name` (the pty slave) like a U2D2. A service thread reads the pty
master, answers ping / read / write / sync read / sync write / bulk read / bulk write / fast sync read
(multi-ID replies in the order the IDs were listed), and integrates simple motor dynamics on its own clock:
with torque on, each servo tracks its goal first-order (time constant ``tau``) with its speed capped at the
smaller of the Velocity Limit register and ``max_speed``.

Everything received is recorded (:attr:`records`, :attr:`goals`, :attr:`torque_writes`) so tests can assert
what the servos saw. Faults, injected now (:meth:`inject`) or scheduled (:meth:`schedule`, seconds after
the first Goal Position the emulator receives):

``silence``  no replies at all (packets are still received and recorded);
``crc``      replies carry a corrupted CRC;
``late``     replies are sent ``late_s`` (60 ms) after the request, past the SDK's ~34 ms timeout;
``hwerror``  a servo reports a hardware error: Hardware Error Status gets ``hw_error_bits`` (overload
             0x20), every status packet has the alert bit 0x80, and the servo turns its torque off
             (the X-series shutdown behaviour);
``vanish``   the pty master is closed, so the port disappears (reads and writes fail with EIO).

Baud on a pty: pyserial sets the requested rate with termios; Linux ptys accept any of the SDK's standard
rates, including 1 000 000, so no special case is needed (the rate has no effect on timing here).
"""

from __future__ import annotations

import dataclasses
import heapq
import os
import select
import termios
import threading
import time
import tty

from drivers import protocol2 as p2
from drivers.protocol2 import XTable as X

FAULT_KINDS = ("silence", "crc", "late", "hwerror", "vanish")

_READ_ONLY = [(0, 7), (70, 71), (120, 147)]   # model number/info, firmware, hw error, realtime tick.. present


@dataclasses.dataclass
class Record:
    """One instruction as a servo saw it (a sync/bulk instruction gives one record per addressed ID)."""

    t: float                 # emulator clock (time.perf_counter) when the packet was parsed
    instruction: str         # 'ping', 'read', 'write', 'sync_write', ...
    id: int                  # the servo ID (0xFE for broadcast ping)
    address: int | None
    data: bytes              # bytes written (empty for reads)
    length: int = 0          # bytes requested, for reads


class _Servo:
    def __init__(self, dxl_id: int, model_number: int, firmware: int, position: int):
        self.id = dxl_id
        t = bytearray(X.SIZE)
        t[0:2] = p2.u16(model_number)
        t[X.FIRMWARE_VERSION[0]] = firmware
        t[X.ID[0]] = dxl_id
        t[X.BAUD_RATE[0]] = 3
        t[X.RETURN_DELAY_TIME[0]] = 0
        t[X.OPERATING_MODE[0]] = 3
        t[44:48] = p2.u32(210)
        t[48:52] = p2.u32(4095)
        t[52:56] = p2.u32(0)
        t[X.SHUTDOWN[0]] = 0x34
        t[X.STATUS_RETURN_LEVEL[0]] = 2
        t[116:120] = p2.u32(position)
        self.table = t
        self.pos = float(position)
        self.vel = 0.0            # ticks/s
        self.hw_alert = False

    def get(self, reg) -> int:
        addr, size = reg
        return p2.signed(int.from_bytes(self.table[addr:addr + size], "little"), size) if size == 4 else \
            int.from_bytes(self.table[addr:addr + size], "little")

    @property
    def torque(self) -> bool:
        return bool(self.table[X.TORQUE_ENABLE[0]])

    def error_byte(self, base: int = 0) -> int:
        return base | (p2.ERR_ALERT if self.hw_alert else 0)


class _Core:
    """State, dynamics and instruction handling of the emulated servos; driven by :meth:`serve`."""

    def __init__(self, master: int, ids, model_number, firmware, initial_positions, tau, max_speed,
                 ticks_per_rev, late_s, hw_error_bits):
        self.ids = list(ids)
        init = dict(initial_positions or {})
        self.servos = {i: _Servo(i, model_number, firmware, int(init.get(i, ticks_per_rev // 2))) for i in ids}
        self.tau = tau
        self.max_speed_ticks = max_speed * ticks_per_rev / (2 * 3.141592653589793)
        self.late_s = late_s
        self.hw_error_bits = hw_error_bits
        self.clock = time.perf_counter        # CLOCK_MONOTONIC: comparable across processes
        self.records: list[Record] = []
        self.goals: dict[int, list[int]] = {i: [] for i in ids}
        self.goal_times: dict[int, list[float]] = {i: [] for i in ids}
        self.torque_writes: list[tuple[float, int, int]] = []   # (t, id, value)
        self.faults: dict[str, float] = {}                     # active fault kind -> emulator time it began
        self.fault_ids: dict[str, list[int]] = {}
        self.first_goal_time: float | None = None
        self.limit_violations = 0          # goals outside Min/Max Position Limit that the servo refused
        self.packets_received = 0
        self._scheduled: list[tuple[float, str, tuple]] = []   # (seconds after first goal, kind, ids)
        self._delayed: list[tuple[float, int, bytes]] = []     # heap of (due time, seq, bytes)
        self._seq = 0
        self._lock = threading.RLock()
        self._parser = p2.PacketParser()
        self._last_rx = self.clock()
        self._t_dyn = self.clock()
        self._master = master
        self._master_open = True
        self._running = True

    # ------------------------------------------------------------------ commands (any runner)
    def inject(self, kind: str, ids=None) -> None:
        with self._lock:
            self._start_fault(kind, tuple(ids) if ids else (self.ids[0],))

    def schedule(self, kind: str, at: float, ids=None) -> None:
        with self._lock:
            self._scheduled.append((float(at), kind, tuple(ids) if ids else (self.ids[0],)))

    def clear_faults(self) -> None:
        with self._lock:
            for s in self.servos.values():
                s.hw_alert = False
                s.table[X.HARDWARE_ERROR_STATUS[0]] = 0
            self.faults = {k: v for k, v in self.faults.items() if k == "vanish"}

    def position(self, dxl_id: int) -> float:
        with self._lock:
            self._advance(self.clock())
            return self.servos[dxl_id].pos

    def register(self, dxl_id: int, reg) -> int:
        with self._lock:
            return self.servos[dxl_id].get(tuple(reg))

    def torque(self, dxl_id: int) -> bool:
        with self._lock:
            return self.servos[dxl_id].torque

    def snapshot(self, name: str):
        """A copy of a recorded attribute (records, goals, goal_times, torque_writes, faults, ...)."""
        with self._lock:
            value = getattr(self, name)
            if isinstance(value, dict):
                return {k: (list(v) if isinstance(v, list) else v) for k, v in value.items()}
            return list(value) if isinstance(value, list) else value

    def stop(self) -> None:
        self._running = False

    # ------------------------------------------------------------------ service loop
    def serve(self, conn=None) -> None:
        """Service loop: answer packets, run dynamics and faults; with ``conn`` (a Pipe end) also execute
        ``(method, args)`` commands from the parent process and send back the results."""
        while self._running:
            with self._lock:
                timeout = 0.005
                if self._delayed:
                    timeout = max(0.0, min(timeout, self._delayed[0][0] - self.clock()))
                fds = [self._master] if self._master_open else []
            if conn is not None:
                fds.append(conn)
            elif not fds:
                break
            try:
                ready, _, _ = select.select(fds, [], [], timeout)
            except (OSError, ValueError):
                break
            if conn is not None and conn in ready:
                try:
                    method, args = conn.recv()
                except EOFError:
                    break
                try:
                    conn.send((True, getattr(self, method)(*args)))
                except Exception as exc:
                    conn.send((False, exc))
                ready = [r for r in ready if r is not conn]
            with self._lock:
                if not self._master_open:
                    continue
                now = self.clock()
                self._run_schedule(now)
                self._advance(now)
                self._watchdog(now)
                self._flush_delayed(now)
                if ready:
                    self._receive()

    def _receive(self) -> bool:
        """Read and handle what the master has received; False if there was nothing."""
        try:
            data = os.read(self._master, 65536)
        except BlockingIOError:
            return False
        except OSError:
            return False            # slave side closed and reopened by the SDK: nothing to read now
        for pkt in self._parser.feed(data):
            self._handle(pkt, self.clock())
        return bool(data)

    def settle(self, idle_s: float = 0.05, timeout_s: float = 2.0) -> None:
        """Handle incoming packets until none has arrived for ``idle_s`` (at most ``timeout_s``): the kernel
        delivers pty bytes asynchronously, so a query right after the host's last write could miss it."""
        end = self.clock() + timeout_s
        while self._master_open and self.clock() < end:
            try:
                ready, _, _ = select.select([self._master], [], [], idle_s)
            except (OSError, ValueError):
                return
            if not ready:
                return
            with self._lock:
                self._advance(self.clock())
                self._receive()

    def _close_master(self) -> None:
        if self._master_open:
            self._master_open = False
            try:
                os.close(self._master)
            except OSError:
                pass

    def _start_fault(self, kind: str, ids: tuple) -> None:
        now = self.clock()
        self.faults.setdefault(kind, now)
        if kind == "hwerror":
            self.fault_ids["hwerror"] = list(ids)
            for i in ids:
                s = self.servos[i]
                s.hw_alert = True
                s.table[X.HARDWARE_ERROR_STATUS[0]] |= self.hw_error_bits
                if s.torque:
                    s.table[X.TORQUE_ENABLE[0]] = 0
                    s.vel = 0.0
        elif kind == "vanish":
            self._close_master()

    def _run_schedule(self, now: float) -> None:
        if not self._scheduled or self.first_goal_time is None:
            return
        due = [s for s in self._scheduled if now - self.first_goal_time >= s[0]]
        for s in due:
            self._scheduled.remove(s)
            self._start_fault(s[1], s[2])

    def _advance(self, now: float) -> None:
        """Integrate the speed-limited first-order motor model up to ``now`` in steps of at most 1 ms."""
        dt_total = now - self._t_dyn
        if dt_total <= 0:
            return
        self._t_dyn = now
        steps = max(1, min(1000, int(dt_total / 0.001) + 1))
        dt = dt_total / steps
        for s in self.servos.values():
            if s.torque:
                goal = s.get(X.GOAL_POSITION)
                vmax = self.max_speed_ticks
                vlim = s.get(X.VELOCITY_LIMIT) * X.VELOCITY_UNIT_RAD_S * 4096 / (2 * 3.141592653589793)
                if vlim > 0:
                    vmax = min(vmax, vlim)
                alpha = min(1.0, dt / self.tau)
                moved = 0.0
                for _ in range(steps):
                    step = (goal - s.pos) * alpha
                    step = max(-vmax * dt, min(vmax * dt, step))
                    s.pos += step
                    moved += step
                s.vel = moved / dt_total
            else:
                s.vel = 0.0
            s.table[132:136] = p2.u32(int(round(s.pos)))
            s.table[120:122] = p2.u16(int(now * 1000) % 32768)      # Realtime Tick, ms
            s.table[128:132] = p2.u32(int(round(s.vel / (X.VELOCITY_UNIT_RAD_S * 4096 / (2 * 3.141592653589793)))))
            s.table[X.MOVING[0]] = 1 if abs(s.vel) > 20 else 0

    def _watchdog(self, now: float) -> None:
        for s in self.servos.values():
            wd = s.table[X.BUS_WATCHDOG[0]]
            if 0 < wd < 0x80 and s.torque and now - self._last_rx > wd * X.WATCHDOG_UNIT_S:
                s.table[X.BUS_WATCHDOG[0]] = 0xFF          # -1: bus watchdog error, goals read-only
                s.table[116:120] = p2.u32(int(round(s.pos)))  # stop where it is

    # ------------------------------------------------------------------ replies
    def _send(self, data: bytes, now: float) -> None:
        if "silence" in self.faults or not data:
            return
        if "crc" in self.faults:
            data = data[:-1] + bytes([data[-1] ^ 0x5A])
        if "late" in self.faults:
            self._seq += 1
            heapq.heappush(self._delayed, (now + self.late_s, self._seq, data))
            return
        self._write(data)

    def _flush_delayed(self, now: float) -> None:
        while self._delayed and self._delayed[0][0] <= now:
            self._write(heapq.heappop(self._delayed)[2])

    def _write(self, data: bytes) -> None:
        if not self._master_open:
            return
        view = memoryview(data)
        deadline = self.clock() + 0.5
        while view and self.clock() < deadline:
            try:
                n = os.write(self._master, view)
                view = view[n:]
            except BlockingIOError:
                time.sleep(0.0001)
            except OSError:
                return

    def _status(self, s: _Servo, error: int = 0, params: bytes = b"") -> bytes:
        return p2.status_packet(s.id, s.error_byte(error), params)

    def _replies(self, s: _Servo, is_read: bool) -> bool:
        level = s.table[X.STATUS_RETURN_LEVEL[0]]
        return level >= 2 or (level == 1 and is_read)

    # ------------------------------------------------------------------ instructions
    def _record(self, now, name, dxl_id, address, data=b"", length=0) -> None:
        self.records.append(Record(now, name, dxl_id, address, bytes(data), length))

    def _handle(self, pkt: p2.Packet, now: float) -> None:
        """One instruction packet from the host: record it, act on the control tables and reply as the
        servos would; an unknown instruction (or one too short for its parameters) gets the instruction
        error."""
        self.packets_received += 1
        self._last_rx = now
        handler = _HANDLERS.get(pkt.instruction)
        if handler is None or not handler(self, pkt, now):
            self._record(now, pkt.name, pkt.id, None, pkt.params)
            s = self.servos.get(pkt.id)
            if s is not None and pkt.id != p2.BROADCAST_ID:
                self._send(self._status(s, p2.ERR_INSTRUCTION), now)

    def _addressed(self, pkt: p2.Packet) -> list[int]:
        """The servos a PING or WRITE reaches: all on the broadcast id, else the one with its id (if any)."""
        return self.ids if pkt.id == p2.BROADCAST_ID else ([pkt.id] if pkt.id in self.servos else [])

    def _on_ping(self, pkt: p2.Packet, now: float) -> bool:
        self._record(now, pkt.name, pkt.id, None)
        self._send(b"".join(self._status(self.servos[i], 0, bytes(self.servos[i].table[0:2])
                                         + bytes([self.servos[i].table[6]])) for i in self._addressed(pkt)), now)
        return True

    def _on_read(self, pkt: p2.Packet, now: float) -> bool:
        head = _address_and_length(pkt.params)
        if head is None:
            return False
        addr, length = head
        self._record(now, pkt.name, pkt.id, addr, length=length)
        s = self.servos.get(pkt.id)
        if s is not None:
            self._send(self._read_reply(s, addr, length), now)
        return True

    def _on_write(self, pkt: p2.Packet, now: float) -> bool:
        par = pkt.params
        if len(par) < 2:
            return False
        addr, data = _u16(par, 0), par[2:]
        for i in self._addressed(pkt):
            self._record(now, pkt.name, i, addr, data)
            err = self._write_table(self.servos[i], addr, data, now)
            if pkt.id != p2.BROADCAST_ID and self._replies(self.servos[i], False):
                self._send(self._status(self.servos[i], err), now)
        return True

    def _on_sync_read(self, pkt: p2.Packet, now: float) -> bool:
        """SYNC READ (a status per servo) and FAST SYNC READ (one packet for all)."""
        par, head = pkt.params, _address_and_length(pkt.params)
        if head is None:
            return False
        addr, length = head
        listed = [i for i in par[4:] if i in self.servos]
        for i in par[4:]:
            self._record(now, pkt.name, i, addr, length=length)
        if pkt.instruction == p2.SYNC_READ:
            self._send(b"".join(self._read_reply(self.servos[i], addr, length) for i in listed), now)
        elif listed:
            self._send(self._fast_reply(listed, addr, length), now)
        return True

    def _on_sync_write(self, pkt: p2.Packet, now: float) -> bool:
        par, head = pkt.params, _address_and_length(pkt.params)
        if head is None:
            return False
        addr, length = head
        body = par[4:]
        for k in range(0, len(body) - length, length + 1):
            i, data = body[k], body[k + 1:k + 1 + length]
            self._record(now, pkt.name, i, addr, data)
            if i in self.servos:
                self._write_table(self.servos[i], addr, data, now)
        return True

    def _on_bulk_read(self, pkt: p2.Packet, now: float) -> bool:
        par, out = pkt.params, []
        for k in range(0, len(par) - 4, 5):
            i, addr, length = par[k], _u16(par, k + 1), _u16(par, k + 3)
            self._record(now, pkt.name, i, addr, length=length)
            if i in self.servos:
                out.append(self._read_reply(self.servos[i], addr, length))
        self._send(b"".join(out), now)
        return True

    def _on_bulk_write(self, pkt: p2.Packet, now: float) -> bool:
        par, k = pkt.params, 0
        while k + 5 <= len(par):
            i, addr, length = par[k], _u16(par, k + 1), _u16(par, k + 3)
            data = par[k + 5:k + 5 + length]
            self._record(now, pkt.name, i, addr, data)
            if i in self.servos:
                self._write_table(self.servos[i], addr, data, now)
            k += 5 + length
        return True

    def _read_reply(self, s: _Servo, addr: int, length: int) -> bytes:
        if addr + length > X.SIZE:
            return self._status(s, p2.ERR_ACCESS)
        return self._status(s, 0, bytes(s.table[addr:addr + length]))

    def _fast_reply(self, ids, addr: int, length: int) -> bytes:
        """Fast Sync Read: one status packet from ID 0xFE holding ERR, ID, DATA, CRC per servo; the last
        servo's CRC is the packet CRC. Not byte-stuffed (the SDK does not unstuff fast replies)."""
        n = len(ids)
        total_len = 1 + n * (length + 4)
        frame = bytearray(p2.HEADER + bytes([p2.BROADCAST_ID, total_len & 0xFF, total_len >> 8, p2.STATUS]))
        for i in ids:
            s = self.servos[i]
            frame += bytes([s.error_byte(), i]) + bytes(s.table[addr:addr + length])
            crc = p2.crc16(frame)
            frame += bytes([crc & 0xFF, crc >> 8])
        return bytes(frame)

    def _write_table(self, s: _Servo, addr: int, data: bytes, now: float) -> int:
        """Apply a write like the firmware does; returns the status error code (0 = accepted)."""
        end = addr + len(data)
        if not data or end > X.SIZE:
            return p2.ERR_DATA_LENGTH
        for lo, hi in _READ_ONLY:
            if addr < hi and end > lo:
                return p2.ERR_ACCESS
        if addr < X.EEPROM_END and s.torque and not (addr <= X.TORQUE_ENABLE[0] < end):
            return p2.ERR_ACCESS                 # EEPROM is locked while torque is on
        new = bytearray(s.table)
        new[addr:end] = data
        ga = X.GOAL_POSITION[0]
        writes_goal = addr < ga + 4 and end > ga
        if writes_goal:
            if s.table[X.BUS_WATCHDOG[0]] == 0xFF:
                return p2.ERR_DATA_RANGE          # bus watchdog error: goals are read-only
            goal = p2.signed(int.from_bytes(new[ga:ga + 4], "little"), 4)
            if new[X.OPERATING_MODE[0]] == 3:
                lo_lim = int.from_bytes(new[52:56], "little")
                hi_lim = int.from_bytes(new[48:52], "little")
                if not lo_lim <= goal <= hi_lim:
                    self.limit_violations += 1
                    return p2.ERR_DATA_LIMIT
        te = X.TORQUE_ENABLE[0]
        if addr <= te < end:
            if new[te] not in (0, 1):
                return p2.ERR_DATA_RANGE
            if new[te] == 1 and s.hw_alert:
                return p2.ERR_RESULT_FAIL       # shutdown: only a reboot re-enables torque
            self.torque_writes.append((now, s.id, new[te]))
            if new[te] == 1 and not s.torque and not writes_goal:
                new[ga:ga + 4] = p2.u32(int(round(s.pos)))   # torque on: goal := present position
        wd = X.BUS_WATCHDOG[0]
        if addr <= wd < end and new[wd] not in range(128):
            return p2.ERR_DATA_RANGE
        s.table[:] = new
        if writes_goal:
            goal = s.get(X.GOAL_POSITION)
            self.goals[s.id].append(goal)
            self.goal_times[s.id].append(now)
            if self.first_goal_time is None:
                self.first_goal_time = now
        return 0


def _address_and_length(par: bytes) -> tuple[int, int] | None:
    """The address and the length a READ or SYNC instruction's parameters begin with, or None when they are
    too short to hold them."""
    return (_u16(par, 0), _u16(par, 2)) if len(par) >= 4 else None


def _u16(data: bytes, at: int) -> int:
    """The little-endian 16-bit number at ``at`` (Protocol 2.0's addresses and lengths)."""
    return data[at] | data[at + 1] << 8


#: the handler of each instruction (:meth:`_Core._handle`); it returns False when the packet is too short
_HANDLERS = {p2.PING: _Core._on_ping, p2.READ: _Core._on_read, p2.WRITE: _Core._on_write,
             p2.SYNC_READ: _Core._on_sync_read, p2.FAST_SYNC_READ: _Core._on_sync_read,
             p2.SYNC_WRITE: _Core._on_sync_write, p2.BULK_READ: _Core._on_bulk_read,
             p2.BULK_WRITE: _Core._on_bulk_write}


class Emulator:
    """Emulated X-series servos on a pty; use as a context manager or call :meth:`close`.

    ``process=True`` (default) runs the servos in a forked child process so they do not compete with the
    streaming loop for the GIL (in one process, a busy SDK read loop can starve the emulator thread for a
    GIL switch interval, 5 ms); ``process=False`` runs them in a daemon thread. The API is the same: the
    recorded attributes (:attr:`records`, :attr:`goals`, ...) are snapshots taken when read. ``cpu`` pins the
    emulator to one core (tests and the bench keep it off the streaming loop's core); ``priority`` asks for
    SCHED_FIFO, so that it answers like hardware, without waiting for a time slice.
    """

    def __init__(self, ids=(1, 2, 3), *, model_number: int = 1020, firmware: int = 48,
                 initial_positions=None, tau: float = 0.01, max_speed: float = 6.0, ticks_per_rev: int = 4096,
                 late_s: float = 0.060, hw_error_bits: int = 0x20, process: bool = True, cpu: int | None = None,
                 priority: int | None = None):
        self.ids = list(ids)
        self.tau = tau                                  # s, the servos' first-order time constant
        master, self._slave = os.openpty()
        for fd in (master, self._slave):
            tty.setraw(fd, termios.TCSANOW)
        os.set_blocking(master, False)
        self.port_name = os.ttyname(self._slave)     # the SDK opens this path; we keep the slave fd open
        self._core = _Core(master, self.ids, model_number, firmware, initial_positions, tau, max_speed,
                           ticks_per_rev, late_s, hw_error_bits)
        self._conn = None
        self._proc = None
        self._thread = None
        self._call_lock = threading.Lock()
        if process:
            import multiprocessing

            ctx = multiprocessing.get_context("fork")
            parent, child = ctx.Pipe()
            self._proc = ctx.Process(target=_child_main, args=(self._core, child, cpu, priority),
                                     name="dxl-emulator",
                                     daemon=True)
            self._proc.start()
            child.close()
            os.close(master)          # only the child holds the master: 'vanish' really closes the port
            self._conn = parent
            self._call("snapshot", "packets_received")   # the servos are up before the host's first packet
        else:
            self._thread = threading.Thread(target=_thread_main, args=(self._core, cpu, priority), name="dxl-emulator",
                                            daemon=True)
            self._thread.start()

    def _call(self, method: str, *args):
        if self._conn is None:
            return getattr(self._core, method)(*args)
        with self._call_lock:
            self._conn.send((method, args))
            ok, value = self._conn.recv()
        if not ok:
            raise value
        return value

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> Emulator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self._proc is not None:
            if self._proc.is_alive():
                try:
                    self._call("stop")
                except (OSError, EOFError):
                    pass
                self._proc.join(timeout=2.0)
                if self._proc.is_alive():
                    self._proc.kill()
                    self._proc.join(timeout=2.0)
            self._conn.close()
            self._proc = None
        elif self._thread is not None:
            self._core.stop()
            self._thread.join(timeout=2.0)
            with self._core._lock:
                self._core._close_master()
            self._thread = None
        if self._slave is not None:
            os.close(self._slave)
            self._slave = None

    # ------------------------------------------------------------------ faults
    def inject(self, kind: str, ids=None) -> None:
        """Start fault ``kind`` now (``ids``: the servos it hits, for hwerror; default the first servo)."""
        _check_kind(kind)
        self._call("inject", kind, ids)

    def schedule(self, kind: str, at: float, ids=None) -> None:
        """Start fault ``kind`` ``at`` seconds after the first Goal Position write the emulator receives."""
        _check_kind(kind)
        self._call("schedule", kind, at, ids)

    def settle(self, idle_s: float = 0.05) -> None:
        """Return once the servos have handled everything sent so far (no byte for ``idle_s``); call it after
        the host's last write and before asserting on what the servos saw."""
        self._call("settle", idle_s)

    def clear_faults(self) -> None:
        """End silence/crc/late and clear hardware errors (like a reboot); a vanished port stays gone."""
        self._call("clear_faults")

    # ------------------------------------------------------------------ what the servos saw
    def position(self, dxl_id: int) -> float:
        """Present position in ticks (float) of servo ``dxl_id``."""
        return self._call("position", dxl_id)

    def register(self, dxl_id: int, reg) -> int:
        """Value of control-table entry ``reg`` (an ``XTable`` tuple) of servo ``dxl_id``."""
        return self._call("register", dxl_id, reg)

    def torque(self, dxl_id: int) -> bool:
        return self._call("torque", dxl_id)

    def fault_time(self, kind: str) -> float | None:
        """Emulator time (``time.perf_counter``) at which fault ``kind`` began, or None."""
        return self._call("snapshot", "faults").get(kind)

    def records_of(self, instruction: str, address: int | None = None) -> list[Record]:
        return [r for r in self.records if r.instruction == instruction and (address is None or r.address == address)]

    records = property(lambda self: self._call("snapshot", "records"), doc="every instruction received")
    goals = property(lambda self: self._call("snapshot", "goals"), doc="goal positions received, per ID")
    goal_times = property(lambda self: self._call("snapshot", "goal_times"), doc="their receive times")
    torque_writes = property(lambda self: self._call("snapshot", "torque_writes"), doc="(t, id, value)")
    faults = property(lambda self: self._call("snapshot", "faults"), doc="active fault -> start time")
    first_goal_time = property(lambda self: self._call("snapshot", "first_goal_time"))
    limit_violations = property(lambda self: self._call("snapshot", "limit_violations"))
    packets_received = property(lambda self: self._call("snapshot", "packets_received"))


def _check_kind(kind: str) -> None:
    if kind not in FAULT_KINDS:
        raise ValueError(f"unknown emulator fault {kind!r}; use one of {', '.join(FAULT_KINDS)}")


def _pin(cpu: int | None, priority: int | None = None) -> None:
    """Keep the emulator on core ``cpu`` (where the streaming loop is not) and give it SCHED_FIFO
    ``priority`` — real servos answer within microseconds, a time-shared process does not — where the OS
    allows it."""
    if cpu is not None:
        try:
            os.sched_setaffinity(0, {cpu})
        except (OSError, ValueError):
            pass                        # a machine without that core: run unpinned
    if priority is not None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except OSError:
            pass                        # not permitted: answer at normal priority


def _thread_main(core: _Core, cpu: int | None, priority: int | None) -> None:
    _pin(cpu, priority)
    core.serve()


def _child_main(core: _Core, conn, cpu: int | None = None, priority: int | None = None) -> None:
    """Entry of the forked emulator process."""
    import gc
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C is for the streaming process
    # the objects inherited from the parent (a large program's: models, plots, arrays) out of the collector:
    # otherwise a full collection, started by the emulator's own records, walks them all and the servos
    # stop answering for tens of milliseconds, which no hardware does
    gc.freeze()
    _pin(cpu, priority)
    try:
        core.serve(conn)
    finally:
        os._exit(0)
