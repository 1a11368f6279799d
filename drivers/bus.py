"""The Dynamixel bus on the real SDK: PortHandler + PacketHandler(2.0), GroupSyncWrite for goals,
GroupSyncRead for present positions.

Rules kept here:

* every SDK transaction runs under one ``threading.Lock`` (the SDK is not thread-safe);
* ``port.is_using`` is reset after every transaction, also when it raised (otherwise the SDK answers
  COMM_PORT_BUSY forever after one exception, e.g. a Ctrl-C inside a read);
* both the communication result (``COMM_SUCCESS``) and the servo's status error byte are checked; on the
  alert bit 0x80 the Hardware Error Status (70) is read and reported;
* failed transactions are retried ``retries`` times, then :class:`BusFault` is raised;
* while streaming, telemetry is read without waiting: :meth:`request_telemetry` sends the sync read of
  Realtime Tick 120 .. Present Position 132 (16 bytes; or the tick alone, 2 bytes) and returns;
  :meth:`collect_telemetry`, in the next cycle, parses whatever replies the port has received
  (:class:`drivers.protocol2.PacketParser`). The servos answer within microseconds, but the host (USB,
  kernel) may take milliseconds to deliver the replies, and a goal must not wait for them. The SDK discards
  unread input before each packet it sends, so a reply set not complete by then is lost; each reply's
  Realtime Tick tells the streamer how old it is.

Connect-time problems (no port, servo missing, wrong model) are setup errors and raise
:class:`trajgen.errors.InputError`; faults while running raise :class:`BusFault` (the streamer stops safely).
"""

from __future__ import annotations

import select
import threading
import time

import dynamixel_sdk as sdk

from drivers import protocol2 as p2
from drivers.config import JointServo
from drivers.protocol2 import XTable as X
from trajgen.errors import InputError

TELEMETRY_START = X.REALTIME_TICK[0]
TELEMETRY_SIZE = X.PRESENT_POSITION[0] + 4 - TELEMETRY_START          # 16 bytes: tick .. present position
CLOCK_SIZE = X.REALTIME_TICK[1]                                        # the tick alone: a dated status
_POS_AT = X.PRESENT_POSITION[0] - TELEMETRY_START
QUARANTINE_S = 0.1          # before retrying the dating read: later replies to a failed attempt arrive first


class BusFault(RuntimeError):
    """A runtime bus fault. ``kind``: 'comm' (no/corrupt reply after retries), 'port' (the port failed),
    'servo_error' (status error byte), 'hardware' (alert bit + Hardware Error Status)."""

    def __init__(self, kind: str, message: str, dxl_id: int | None = None, code: int | None = None):
        super().__init__(message)
        self.kind = kind
        self.id = dxl_id
        self.code = code


def hw_error_text(bits: int) -> str:
    names = [name for bit, name in p2.HW_ERROR_BITS.items() if bits & bit]
    return "+".join(names) if names else "unknown"


class DynamixelBus:
    """The servos of one U2D2 port. Use ``with DynamixelBus(...) as bus:`` or call open()/close()."""

    def __init__(self, port_name: str, baud: int, joints: list[JointServo] | tuple, retries: int = 2):
        self.port_name = port_name
        self.baud = baud
        self.joints = list(joints)
        self.ids = [j.id for j in self.joints]
        self.retries = retries
        self.lock = threading.Lock()
        self.port = sdk.PortHandler(port_name)
        self.ph = sdk.PacketHandler(2.0)
        self.transactions = 0
        self.retried = 0
        self.sent_at = time.perf_counter()    # end of the last transaction that reached the servos
        self.requested_at = self.sent_at      # when the last telemetry request was sent
        self._goal_writer = sdk.GroupSyncWrite(self.port, self.ph, X.GOAL_POSITION[0], 4)
        self._pos_reader = sdk.GroupSyncRead(self.port, self.ph, X.PRESENT_POSITION[0], 4)
        self._hw_reader = sdk.GroupSyncRead(self.port, self.ph, X.HARDWARE_ERROR_STATUS[0], 1)
        self._telemetry = sdk.GroupSyncRead(self.port, self.ph, TELEMETRY_START, TELEMETRY_SIZE)
        self._clock = sdk.GroupSyncRead(self.port, self.ph, TELEMETRY_START, CLOCK_SIZE)
        self._expect = TELEMETRY_SIZE
        self._replies = p2.PacketParser()
        self._pending: dict[int, tuple[bytes, int]] = {}
        for i in self.ids:
            self._goal_writer.addParam(i, [0, 0, 0, 0])
            self._pos_reader.addParam(i)
            self._hw_reader.addParam(i)
            self._telemetry.addParam(i)
            self._clock.addParam(i)

    # ------------------------------------------------------------------ port
    def open(self) -> DynamixelBus:
        try:
            ok = self.port.openPort() and self.port.setBaudRate(self.baud)
        except Exception as exc:
            raise InputError(f"cannot open serial port {self.port_name} ({exc}); check --port, the cable and "
                             f"that you are in the dialout group") from None
        if not ok:
            raise InputError(f"cannot set {self.baud} baud on {self.port_name}; use a baud rate the SDK supports")
        return self

    def close(self) -> None:
        with self.lock:
            try:
                if self.port.is_open:
                    self.port.closePort()
            except Exception:
                self.port.is_open = False
            finally:
                self.port.is_using = False

    def __enter__(self) -> DynamixelBus:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ transactions
    def _attempt(self, fn):
        """Run one SDK transaction under the lock; returns (result, value); exceptions -> COMM port fault."""
        with self.lock:
            self.transactions += 1
            try:
                return fn()
            except (KeyboardInterrupt, SystemExit):
                raise
            except Exception as exc:
                raise BusFault("port", f"serial port {self.port_name} failed: {exc}") from None
            finally:
                self.port.is_using = False

    def _transact(self, what: str, fn, retries: int | None = None):
        """Retry ``fn`` (returning ``(comm_result, value)``) until COMM_SUCCESS, at most ``retries`` extra times."""
        last = None
        retries = self.retries if retries is None else retries
        for attempt in range(retries + 1):
            if attempt:
                self.retried += 1
            try:
                result, value = self._attempt(fn)
            except BusFault as exc:
                last = exc
                continue
            if result == sdk.COMM_SUCCESS:
                self.sent_at = time.perf_counter()   # the servos heard the host: their bus watchdog restarts
                return value
            last = BusFault("comm", f"{what}: {self.ph.getTxRxResult(result)} "
                                    f"after {attempt + 1} attempt(s)", code=result)
        if last.kind == "port":
            raise BusFault("port", f"{what}: {last} (after {self.retries + 1} attempt(s))")
        raise last

    def _check_error(self, dxl_id: int, error: int, what: str) -> None:
        """Raise on a non-zero status error byte; on the alert bit read Hardware Error Status first."""
        if not error:
            return
        name = self._name(dxl_id)
        if error & p2.ERR_ALERT:
            try:
                bits = self.read_register(dxl_id, X.HARDWARE_ERROR_STATUS, check=False)
                detail = f"Hardware Error Status 0x{bits:02X} ({hw_error_text(bits)})"
            except BusFault as exc:
                bits, detail = None, f"Hardware Error Status unreadable: {exc}"
            raise BusFault("hardware", f"hardware alert from {name} (ID {dxl_id}) during {what}: {detail}",
                           dxl_id, bits)
        raise BusFault("servo_error", f"{name} (ID {dxl_id}) rejected {what}: "
                                      f"{self.ph.getRxPacketError(error)}", dxl_id, error)

    def _name(self, dxl_id: int) -> str:
        for j in self.joints:
            if j.id == dxl_id:
                return j.name
        return f"servo {dxl_id}"

    # ------------------------------------------------------------------ single registers
    def read_register(self, dxl_id: int, reg, *, check: bool = True) -> int:
        addr, size = reg
        fn = {1: self.ph.read1ByteTxRx, 2: self.ph.read2ByteTxRx, 4: self.ph.read4ByteTxRx}[size]

        def once():
            value, result, error = fn(self.port, dxl_id, addr)
            return result, (value, error)

        value, error = self._transact(f"read of address {addr} from ID {dxl_id}", once)
        if check:
            self._check_error(dxl_id, error, f"read of address {addr}")
        return p2.signed(value, 4) if size == 4 else value

    def write_register(self, dxl_id: int, reg, value: int, *, check: bool = True) -> None:
        addr, size = reg
        fn = {1: self.ph.write1ByteTxRx, 2: self.ph.write2ByteTxRx, 4: self.ph.write4ByteTxRx}[size]
        value = int(value) & ((1 << (8 * size)) - 1)

        def once():
            result, error = fn(self.port, dxl_id, addr, value)
            return result, error

        error = self._transact(f"write of address {addr} to ID {dxl_id}", once)
        if check:
            self._check_error(dxl_id, error, f"write of {value} to address {addr}")

    # ------------------------------------------------------------------ setup
    def ping_check(self) -> dict[int, int]:
        """Ping every configured servo and check its model number; InputError names the first problem."""
        models = {}
        for j in self.joints:
            def once(j=j):
                model, result, error = self.ph.ping(self.port, j.id)
                return result, (model, error)

            try:
                model, _error = self._transact(f"ping of ID {j.id}", once)
            except BusFault as exc:
                raise InputError(f"servo {j.name} (ID {j.id}) does not answer on {self.port_name} at {self.baud} "
                                 f"baud ({exc}); check power, wiring, ID and baud") from None
            if model != j.model_number:
                raise InputError(f"servo {j.name} (ID {j.id}) reports model number {model}, servos.yaml expects "
                                 f"{j.model_number} ({j.model}); fix model/model_number or the ID")
            models[j.id] = model
        return models

    def configure(self, tick_limits=None) -> None:
        """Torque off, clear the bus watchdog, then write Return Delay Time 0 (replies at once), operating mode,
        limits and profile (EEPROM needs torque off). Min/Max Position Limit (``tick_limits``: (lo, hi) arrays
        in config order, default each servo's ``position_limits``) are written only in position mode (3):
        extended mode ignores them."""
        self.set_torque(False)
        for i, j in enumerate(self.joints):
            self.write_register(j.id, X.BUS_WATCHDOG, 0)
            self.write_register(j.id, X.RETURN_DELAY_TIME, 0)
            self.write_register(j.id, X.OPERATING_MODE, j.operating_mode)
            if j.operating_mode == 3:
                lo, hi = j.tick_limits if tick_limits is None else (int(tick_limits[0][i]), int(tick_limits[1][i]))
                self.write_register(j.id, X.MIN_POSITION_LIMIT, lo)
                self.write_register(j.id, X.MAX_POSITION_LIMIT, hi)
            units = max(1, int(j.max_joint_velocity / X.VELOCITY_UNIT_RAD_S))
            self.write_register(j.id, X.VELOCITY_LIMIT, units)
            self.write_register(j.id, X.PROFILE_ACCELERATION, 0)
            self.write_register(j.id, X.PROFILE_VELOCITY, 0)    # 0 = no profile: the stream is the profile

    def set_torque(self, on: bool) -> None:
        for i in self.ids:
            self.write_register(i, X.TORQUE_ENABLE, 1 if on else 0)

    def set_watchdog(self, ms: int) -> None:
        units = 0 if not ms else max(1, min(127, round(ms / (X.WATCHDOG_UNIT_S * 1000))))  # exact: ms is a multiple
        for i in self.ids:
            self.write_register(i, X.BUS_WATCHDOG, units)

    def torque_off_broadcast(self) -> None:
        """Torque off for all configured IDs with one sync write: needs no reply, so it works while replies are
        lost or corrupted. Raises BusFault only if the port itself failed."""
        writer = sdk.GroupSyncWrite(self.port, self.ph, X.TORQUE_ENABLE[0], 1)
        for i in self.ids:
            writer.addParam(i, [0])
        self._attempt(lambda: (writer.txPacket(), None))

    # ------------------------------------------------------------------ streaming
    def write_goals(self, ticks) -> None:
        """One sync write of Goal Position (116) for all servos, in config order (no reply)."""
        w = self._goal_writer
        for i, t in zip(self.ids, ticks, strict=True):
            t = int(t) & 0xFFFFFFFF
            w.changeParam(i, [t & 0xFF, (t >> 8) & 0xFF, (t >> 16) & 0xFF, (t >> 24) & 0xFF])

        def once():
            return w.txPacket(), None

        self._transact("sync write of goal positions", once)

    def _sync_read(self, reader, size: int, what: str, retries: int | None = None) -> list[int]:
        """Sync read through GroupSyncRead's instruction, with each status packet received by
        ``readRx`` so the servo error byte is checked too (GroupSyncRead.rxPacket drops it)."""
        def once():
            result = reader.txPacket()
            if result != sdk.COMM_SUCCESS:
                return result, None
            self._wait_readable()
            values, errors = [], []
            for i in self.ids:
                data, result, error = self.ph.readRx(self.port, i, size)
                if result != sdk.COMM_SUCCESS:
                    return result, None
                values.append(int.from_bytes(bytes(data[:size]), "little"))
                errors.append(error)
            return sdk.COMM_SUCCESS, (values, errors)

        values, errors = self._transact(what, once, retries)
        for i, e in zip(self.ids, errors, strict=True):
            self._check_error(i, e, what)
        return values

    def _wait_readable(self) -> None:
        """Block (without spinning) until the reply starts to arrive or the SDK's packet timeout passes.
        The SDK's receive loop polls the port non-blocking; waiting here first leaves the CPU to the kernel's
        tty work and to the servos' emulator, which keeps reply latency low on small machines."""
        timeout_s = max(0.0, (self.port.packet_timeout - self.port.getTimeSinceStart()) / 1000.0)
        try:
            select.select([self.port.ser.fd], [], [], timeout_s)
        except (OSError, ValueError, TypeError, AttributeError):
            pass              # the SDK call that follows reports the port's state

    def read_positions(self) -> list[int]:
        """Present Position (132) of every servo, ticks (signed), config order."""
        return [p2.signed(v, 4) for v in self._sync_read(self._pos_reader, 4, "sync read of present positions")]

    def read_telemetry(self) -> tuple[list[int], list[int]]:
        """``(present positions in ticks, Realtime Ticks in ms)`` by a blocking sync read of the telemetry
        block: a reply no older than the SDK's timeout, which dates the pipelined replies that follow. A failed
        attempt is retried only after :data:`QUARANTINE_S`, so that a late reply to it arrives before the next
        request (which discards it) instead of passing for that request's reply."""
        for attempt in range(self.retries + 1):
            try:
                raw = self._sync_read(self._telemetry, TELEMETRY_SIZE, "sync read of present positions", 0)
                break
            except BusFault as exc:
                if exc.kind != "comm" or attempt == self.retries:
                    raise
                self.retried += 1
                time.sleep(QUARANTINE_S)
        pos = [p2.signed((v >> (8 * _POS_AT)) & 0xFFFFFFFF, 4) for v in raw]
        return pos, [v & 0xFFFF for v in raw]

    def request_telemetry(self, positions: bool = True) -> None:
        """Send the sync read of the telemetry block (Realtime Tick .. Present Position, or with
        ``positions=False`` the Realtime Tick alone) and return at once; see :meth:`collect_telemetry`.
        ``requested_at`` (``time.perf_counter``) is when it was sent."""
        reader, self._expect = (self._telemetry, TELEMETRY_SIZE) if positions else (self._clock, CLOCK_SIZE)
        self._replies = p2.PacketParser()           # sending flushes older replies
        self._pending = {}
        self.requested_at = time.perf_counter()     # what the replies' age is measured against
        self._transact("sync read request of telemetry", lambda: (reader.txPacket(), None))

    def collect_telemetry(self) -> tuple[list[int] | None, list[int]] | None:
        """``(present positions in ticks or None, Realtime Ticks in ms)`` in config order from the replies to
        the last :meth:`request_telemetry`, if every servo's has arrived, else None; never waits. Checks each
        servo's error byte (a hardware alert raises BusFault)."""
        chunk = self._attempt(lambda: self.port.readPort(4096))
        for pkt in self._replies.feed(bytes(chunk or b"")):
            if pkt.instruction == p2.STATUS and pkt.id in self.ids and len(pkt.params) == self._expect:
                self._pending[pkt.id] = (pkt.params, pkt.error or 0)
        if len(self._pending) < len(self.ids):
            return None
        replies, self._pending = self._pending, {}
        for i in self.ids:
            self._check_error(i, replies[i][1], "sync read of telemetry")
        ticks = [int.from_bytes(replies[i][0][:2], "little") for i in self.ids]
        if self._expect < TELEMETRY_SIZE:
            return None, ticks
        pos = [p2.signed(int.from_bytes(replies[i][0][_POS_AT:_POS_AT + 4], "little"), 4) for i in self.ids]
        return pos, ticks

    def read_hw_status(self) -> list[int]:
        """Hardware Error Status (70) of every servo (also raises on the alert bit)."""
        return self._sync_read(self._hw_reader, 1, "sync read of hardware error status")

