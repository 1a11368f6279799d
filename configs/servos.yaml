# The Dynamixel servos that `trajgen stream` drives: one X-series servo per wrist joint, on one
# Protocol 2.0 bus behind a U2D2 adapter. Loaded and validated by drivers/config.py; unknown keys are errors.
#
# Units: SI (rad, rad/s, s, Hz) except where the key says `_ticks` or `_ms`.
# Limits on what is sent: each joint's position range is the intersection of `position_limits` below and the
# wrist's joint range (configs/wrist.yaml); its velocity limit the smaller of `max_joint_velocity` below and the
# wrist's `limits: max_joint_velocity`; acceleration and jerk limits are the wrist's (`max_joint_acceleration`,
# `max_joint_jerk`). A trajectory that breaks any of them is refused before anything moves.
# Joints map to the wrist's joints BY ORDER (first entry = first wrist joint); names must equal the wrist's
# joint names (configs/wrist.yaml) or be the generic j1, j2, j3. A trajectory names its joints (CSV header
# `joints.NAME`, ...): they must be these joints too, or the stream is refused before anything moves.

port: /dev/ttyUSB0          # serial device of the U2D2 (overridden by `trajgen stream --port`)
baud: 1000000               # bus baud rate, must match the servos' Baud Rate (8) setting; 1 Mbps = value 3
protocol: 2.0               # Dynamixel protocol version; only 2.0 is supported
# rate: 500                 # optional control rate, Hz. Left out: one goal per trajectory sample at the
                            # trajectory's own rate (nothing resampled). Given (or `trajgen stream --rate`): the
                            # joint path is resampled exactly (quintic Hermite through angles, velocities and
                            # accelerations). Refused if the bus cannot carry it (baud, servos, read_back).
operating_mode: 4           # default Operating Mode (11): 3 = position (one turn), 4 = extended position (multi-turn)
stop_policy: hold           # on a fault or Ctrl-C: hold = keep the last goal with torque on, torque_off = release
comm_retries: 2             # extra attempts of a failed transaction before the stream stops (each waits the SDK timeout)
max_approach_velocity: 0.5  # rad/s, peak joint velocity of the smooth move from the present pose to the first sample
read_back: true             # read present positions every cycle (collected the next cycle) and log them;
                            # false: only a dated status read at 50 Hz (less bus time per cycle)
watchdog_ms: 100            # Bus Watchdog (98) while streaming: servos stop if the host is silent this long; 0 = off.
                            # Two control periods must fit in it: at 100 ms the rate is at least 20 Hz
max_stall_ms: 100           # stop if the bus transactions of 10 consecutive cycles take longer than this in total
# max_following_error: 0.3  # rad: stop if a servo reads back further than this from the goal of its cycle (read
                            # right after that goal, so it includes the servo's lag); needs read_back. Left out: 0, off
realtime:                   # real-time service for the streaming loop; `realtime: false` turns all of it off.
  priority: 50              # SCHED_FIFO priority 1..99 (false: normal scheduler); needs root or CAP_SYS_NICE
  lock_memory: true         # mlockall: no page faults in the loop; needs CAP_IPC_LOCK or a high RLIMIT_MEMLOCK
  # cpu: 1                  # optional: pin the streaming thread to this core
                            # where the OS refuses one of these, the stream prints one warning and goes on
                            # (the garbage collector is kept out of the loop unless all of these are off)

joints:
  - name: yaw               # wrist joint this servo drives (first wrist joint)
    id: 1                   # Dynamixel ID on the bus (set with Dynamixel Wizard), 0..252, unique
    model: XM430-W350       # servo model name, for messages
    model_number: 1020      # Model Number (0) the servo must report on ping; XM430-W350 = 1020
    zero_offset_ticks: 2048 # encoder ticks at joint angle 0
    direction: 1            # +1: joint angle grows with ticks; -1: mounted reversed
    ticks_per_rev: 4096     # encoder ticks per revolution (X-series: 4096, 0.088 deg/tick)
    position_limits: [-4.5, 4.5]  # rad, goals are clamped inside; inside the wrist's ±270 deg yaw range
    max_joint_velocity: 4.0 # rad/s, the servo's own speed limit; also written to its Velocity Limit (44)
  - name: pitch             # second wrist joint
    id: 2
    model: XM430-W350
    model_number: 1020
    zero_offset_ticks: 2048
    direction: 1
    ticks_per_rev: 4096
    position_limits: [-1.7, 1.7]  # rad, inside the wrist's ±100 deg pitch range
    max_joint_velocity: 4.0
    operating_mode: 3       # optional per-joint Operating Mode; one turn suffices here, so the servo's own
                            # Min/Max Position Limit (52/48) registers also guard the range
  - name: roll              # third wrist joint
    id: 3
    model: XM430-W350
    model_number: 1020
    zero_offset_ticks: 2048
    direction: 1
    ticks_per_rev: 4096
    position_limits: [-4.5, 4.5]  # rad, inside the wrist's ±270 deg roll range
    max_joint_velocity: 4.0
