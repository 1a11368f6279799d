"""Dynamixel servos: the bus, the streamer, the Protocol 2.0 emulator (imports trajgen, never sim).

Everything here talks through the real ``dynamixel_sdk`` (the ``servo`` extra), the emulator included.
"""

from trajgen.extras import require

require("dynamixel_sdk", "drivers (Dynamixel streaming)")
