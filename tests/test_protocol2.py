"""Protocol 2.0 packets: CRC against the e-manual, byte stuffing, agreement with the SDK's own encoder."""

import random

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from drivers import protocol2 as p2


def test_crc_of_emanual_ping_packet():
    # e-manual, Protocol 2.0, Ping example: ID 1 -> FF FF FD 00 01 03 00 01 19 4E
    pkt = bytes.fromhex("FF FF FD 00 01 03 00 01 19 4E")
    assert p2.crc16(pkt[:-2]) == 0x4E19
    assert p2.instruction_packet(1, p2.PING) == pkt


def test_crc_table_matches_sdk():
    from dynamixel_sdk import Protocol2PacketHandler

    ph = Protocol2PacketHandler()
    rng = random.Random(1)
    for _ in range(200):
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
        assert p2.crc16(data) == ph.updateCRC(0, list(data), len(data))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from([0x00, 0xFF, 0xFD, 0x55, 0x01]), max_size=40).map(bytes))
def test_stuffing_round_trip_and_no_header_in_body(body):
    stuffed = p2.stuff(body)
    assert p2.unstuff(stuffed) == body
    # every FF FF FD inside a stuffed body is followed by the stuffing FD, so no header 'FF FF FD 00' appears
    assert b"\xff\xff\xfd\x00" not in stuffed


class _CapturePort:
    """Just enough of a PortHandler for Protocol2PacketHandler.txPacket."""

    is_using = False

    def clearPort(self):
        pass

    def writePort(self, packet):
        self.sent = bytes(packet)
        return len(packet)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 252), st.lists(st.sampled_from([0x00, 0xFF, 0xFD, 0x10]), max_size=30).map(bytes))
def test_packets_match_sdk_encoder_and_parse_back(dxl_id, params):
    from dynamixel_sdk import Protocol2PacketHandler

    # dynamixel-sdk 4.1.0's addStuffing builds the stuffed packet in a new list that txPacket discards, so
    # the SDK never stuffs what it sends; compare only packets that need no stuffing
    assume(b"\xff\xff\xfd" not in bytes([p2.WRITE]) + params)
    port = _CapturePort()
    tx = [0] * (10 + len(params)) + [0] * 64
    tx[4], tx[5], tx[6], tx[7] = dxl_id, (len(params) + 3) & 0xFF, (len(params) + 3) >> 8, p2.WRITE
    tx[8:8 + len(params)] = list(params)
    Protocol2PacketHandler().txPacket(port, tx)
    ours = p2.instruction_packet(dxl_id, p2.WRITE, params)
    assert port.sent[: len(ours)] == ours
    (pkt,) = p2.parse(b"\x00\xff" + ours + b"\xff")      # garbage around it is skipped
    assert (pkt.id, pkt.instruction, pkt.params) == (dxl_id, p2.WRITE, params)


def test_status_packet_parses_error_and_bad_crc_is_dropped():
    good = p2.status_packet(3, p2.ERR_ALERT, b"\x01\x02")
    (pkt,) = p2.parse(good)
    assert pkt.error == p2.ERR_ALERT and pkt.params == b"\x01\x02" and pkt.id == 3
    parser = p2.PacketParser()
    assert parser.feed(good[:-1] + bytes([good[-1] ^ 1])) == []
    assert parser.crc_errors == 1


def _exchange(emu, data, wait=0.05):
    """Write raw bytes to the emulated servos' port and read what comes back within ``wait`` seconds."""
    import os
    import select
    import time

    fd = os.open(emu.port_name, os.O_RDWR | os.O_NOCTTY)
    try:
        os.write(fd, data)
        out, end = b"", time.monotonic() + wait
        while (left := end - time.monotonic()) > 0:
            if select.select([fd], [], [], left)[0]:
                out += os.read(fd, 4096)
        return p2.parse(out)
    finally:
        os.close(fd)


def test_the_emulated_servos_answer_what_they_cannot_do_with_the_instruction_error():
    """A servo answers an instruction it does not implement, or one too short for its parameters, with a
    status packet carrying the instruction error (e-manual, Protocol 2.0 status error 0x02); a broadcast
    gets no answer; a well-formed read of the same servo still gets its data."""
    from drivers.emulator import Emulator

    with Emulator(ids=(1, 2)) as emu:
        for inst, params in ((p2.REG_WRITE, b"\x74\x00\x00\x08"), (p2.READ, b"\x84\x00"), (p2.WRITE, b"\x40"),
                             (p2.SYNC_READ, b"\x84\x00"), (p2.SYNC_WRITE, b"\x74")):
            replies = _exchange(emu, p2.instruction_packet(2, inst, params))
            assert [(r.id, r.instruction, r.error) for r in replies] == [(2, p2.STATUS, p2.ERR_INSTRUCTION)], inst
            assert _exchange(emu, p2.instruction_packet(p2.BROADCAST_ID, inst, params)) == []
        model = _exchange(emu, p2.instruction_packet(2, p2.READ, p2.u16(0) + p2.u16(2)))
        assert [(r.id, r.error, len(r.params)) for r in model] == [(2, 0, 2)]
