"""Dynamixel Protocol 2.0 packets: CRC-16, byte stuffing, instruction and status packets, and the X-series
control-table addresses both the bus and the emulator speak.

Packet layout (e-manual, "Protocol 2.0")::

    FF FF FD 00 | ID | LEN_L LEN_H | INST | PARAM... | CRC_L CRC_H

``LEN`` counts INST + (stuffed) PARAM + CRC. Byte stuffing: inside INST..PARAM, every ``FF FF FD`` gets an
extra ``FD`` so the header never appears in the body. The CRC is CRC-16 (poly 0x8005, no reflection, init
0) over everything from the header to the last (stuffed) parameter byte. Status packets use INST 0x55 and
carry an error byte before the parameters; bit 0x80 of it is the hardware *alert*.
"""

from __future__ import annotations

import dataclasses

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE

# instructions
PING = 0x01
READ = 0x02
WRITE = 0x03
REG_WRITE = 0x04
ACTION = 0x05
FACTORY_RESET = 0x06
REBOOT = 0x08
CLEAR = 0x10
STATUS = 0x55
SYNC_READ = 0x82
SYNC_WRITE = 0x83
FAST_SYNC_READ = 0x8A
BULK_READ = 0x92
BULK_WRITE = 0x93
FAST_BULK_READ = 0x9A

INSTRUCTION_NAMES = {
    PING: "ping", READ: "read", WRITE: "write", REG_WRITE: "reg_write", ACTION: "action",
    FACTORY_RESET: "factory_reset", REBOOT: "reboot", CLEAR: "clear", STATUS: "status",
    SYNC_READ: "sync_read", SYNC_WRITE: "sync_write", FAST_SYNC_READ: "fast_sync_read",
    BULK_READ: "bulk_read", BULK_WRITE: "bulk_write", FAST_BULK_READ: "fast_bulk_read",
}

# status error byte
ERR_ALERT = 0x80            # hardware error: read Hardware Error Status (70)
ERR_RESULT_FAIL = 0x01
ERR_INSTRUCTION = 0x02
ERR_CRC = 0x03
ERR_DATA_RANGE = 0x04
ERR_DATA_LENGTH = 0x05
ERR_DATA_LIMIT = 0x06
ERR_ACCESS = 0x07

# Hardware Error Status (address 70) bits, X-series
HW_ERROR_BITS = {
    0x01: "input voltage",
    0x04: "overheating",
    0x08: "motor encoder",
    0x10: "electrical shock",
    0x20: "overload",
}


class XTable:
    """X-series (XM430-W350 etc.) control-table addresses and sizes, protocol 2.0 (e-manual)."""

    MODEL_NUMBER = (0, 2)
    MODEL_INFORMATION = (2, 4)
    FIRMWARE_VERSION = (6, 1)
    ID = (7, 1)
    BAUD_RATE = (8, 1)
    RETURN_DELAY_TIME = (9, 1)
    DRIVE_MODE = (10, 1)
    OPERATING_MODE = (11, 1)
    HOMING_OFFSET = (20, 4)
    VELOCITY_LIMIT = (44, 4)         # unit 0.229 rpm
    MAX_POSITION_LIMIT = (48, 4)     # ticks
    MIN_POSITION_LIMIT = (52, 4)     # ticks
    SHUTDOWN = (63, 1)
    TORQUE_ENABLE = (64, 1)
    LED = (65, 1)
    STATUS_RETURN_LEVEL = (68, 1)
    HARDWARE_ERROR_STATUS = (70, 1)
    BUS_WATCHDOG = (98, 1)           # unit 20 ms, 0 = off
    GOAL_VELOCITY = (104, 4)
    PROFILE_ACCELERATION = (108, 4)
    PROFILE_VELOCITY = (112, 4)      # unit 0.229 rpm, 0 = unlimited
    GOAL_POSITION = (116, 4)
    REALTIME_TICK = (120, 2)         # ms, 0..32767 (wraps)
    MOVING = (122, 1)
    PRESENT_VELOCITY = (128, 4)      # unit 0.229 rpm, signed
    PRESENT_POSITION = (132, 4)      # ticks, signed
    SIZE = 147                       # the emulated table covers addresses 0..146

    VELOCITY_UNIT_RAD_S = 0.229 * 2 * 3.141592653589793 / 60.0   # one velocity unit in rad/s
    WATCHDOG_UNIT_S = 0.020

    OPERATING_MODES = {1: "velocity", 3: "position", 4: "extended position", 16: "PWM"}
    # EEPROM area (addresses < 64) is writable only with torque off
    EEPROM_END = 64


# ------------------------------------------------------------------------------------------ CRC


def _make_table() -> list[int]:
    table = []
    for i in range(256):
        crc = i << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


CRC_TABLE = _make_table()


def crc16(data: bytes, crc: int = 0) -> int:
    """Dynamixel CRC-16 (CRC-16/BUYPASS: poly 0x8005, init 0, no reflection) of ``data``."""
    for byte in data:
        crc = ((crc << 8) ^ CRC_TABLE[((crc >> 8) ^ byte) & 0xFF]) & 0xFFFF
    return crc


# ------------------------------------------------------------------------------------------ stuffing


def stuff(body: bytes) -> bytes:
    """Insert an extra 0xFD after every ``FF FF FD`` in ``body`` (instruction + parameters)."""
    out = bytearray()
    for byte in body:
        out.append(byte)
        if byte == 0xFD and len(out) >= 3 and out[-2] == 0xFF and out[-3] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    """Inverse of :func:`stuff`: drop the 0xFD that follows every ``FF FF FD``."""
    out = bytearray()
    i = 0
    n = len(body)
    while i < n:
        byte = body[i]
        out.append(byte)
        if byte == 0xFD and len(out) >= 3 and out[-2] == 0xFF and out[-3] == 0xFF and i + 1 < n \
                and body[i + 1] == 0xFD:
            i += 1  # skip the stuffing byte
        i += 1
    return bytes(out)


# ------------------------------------------------------------------------------------------ packets


def packet(dxl_id: int, instruction: int, params: bytes = b"", *, stuffing: bool = True) -> bytes:
    """A complete packet (header, ID, length, instruction, parameters, CRC)."""
    body = bytes([instruction]) + bytes(params)
    if stuffing:
        body = stuff(body)
    length = len(body) + 2
    head = HEADER + bytes([dxl_id & 0xFF, length & 0xFF, length >> 8])
    frame = head + body
    crc = crc16(frame)
    return frame + bytes([crc & 0xFF, crc >> 8])


def instruction_packet(dxl_id: int, instruction: int, params: bytes = b"") -> bytes:
    return packet(dxl_id, instruction, params)


def status_packet(dxl_id: int, error: int = 0, params: bytes = b"") -> bytes:
    return packet(dxl_id, STATUS, bytes([error & 0xFF]) + bytes(params))


@dataclasses.dataclass
class Packet:
    """A parsed packet: ``params`` are unstuffed; for status packets ``error`` is split off."""

    id: int
    instruction: int
    params: bytes
    error: int | None = None

    @property
    def name(self) -> str:
        return INSTRUCTION_NAMES.get(self.instruction, f"0x{self.instruction:02X}")


class PacketParser:
    """Incremental parser: :meth:`feed` bytes, get complete packets; garbage and bad-CRC frames are dropped
    (and counted) the way a servo ignores them."""

    def __init__(self):
        self.buf = bytearray()
        self.crc_errors = 0
        self.dropped_bytes = 0

    def feed(self, data: bytes) -> list[Packet]:
        self.buf += data
        out: list[Packet] = []
        while True:
            start = self.buf.find(HEADER[:3])
            if start < 0:
                keep = 2 if self.buf.endswith(b"\xff\xff") else (1 if self.buf.endswith(b"\xff") else 0)
                self.dropped_bytes += len(self.buf) - keep
                del self.buf[: len(self.buf) - keep]
                return out
            if start:
                self.dropped_bytes += start
                del self.buf[:start]
            if len(self.buf) < 7:
                return out
            if self.buf[3] != 0x00:          # FF FF FD FD is a stuffed body, not a header
                self.dropped_bytes += 1
                del self.buf[:1]
                continue
            length = self.buf[5] | (self.buf[6] << 8)
            if length < 3 or length > 1024:
                self.dropped_bytes += 1
                del self.buf[:1]
                continue
            total = 7 + length
            if len(self.buf) < total:
                return out
            frame = bytes(self.buf[:total])
            crc = frame[-2] | (frame[-1] << 8)
            if crc16(frame[:-2]) != crc:
                self.crc_errors += 1
                del self.buf[:3]
                continue
            del self.buf[:total]
            body = unstuff(frame[7:-2])
            inst = body[0]
            if inst == STATUS and len(body) >= 2:
                out.append(Packet(frame[4], inst, body[2:], error=body[1]))
            else:
                out.append(Packet(frame[4], inst, body[1:]))


def parse(data: bytes) -> list[Packet]:
    """All complete, CRC-valid packets in ``data``."""
    return PacketParser().feed(data)


def u16(v: int) -> bytes:
    return int(v & 0xFFFF).to_bytes(2, "little")


def u32(v: int) -> bytes:
    return int(v & 0xFFFFFFFF).to_bytes(4, "little")


def signed(value: int, size: int) -> int:
    """Interpret an unsigned ``size``-byte value as two's complement."""
    bits = 8 * size
    value &= (1 << bits) - 1
    return value - (1 << bits) if value >= 1 << (bits - 1) else value
