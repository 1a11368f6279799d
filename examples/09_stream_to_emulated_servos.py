"""Stream a plan to three emulated Dynamixel servos, through the real SDK on a pseudo-terminal.

The same command drives real servos with ``--port /dev/ttyUSB0`` instead of ``--emulate`` (wiring and the
safe first run: the streaming guide). Every check runs before anything moves; the report says how the
cycles kept time. Needs the ``servo`` extra.
"""

import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

import trajgen
from trajgen.app.cli import main as cli

Path("out").mkdir(exist_ok=True)
waypoints = Rotation.from_euler("ZYX", [[0, 0, 0], [30, 10, 0], [0, 0, 0]], degrees=True)
traj = trajgen.plan(waypoints, [0.0, 0.5, 1.0], rate=200, wrist=trajgen.load_wrist())
traj.save("out/09_stream.csv")

code = cli(["stream", "out/09_stream.csv", "--emulate", "--json", "out/09_stream.json"])
report = json.loads(Path("out/09_stream.json").read_text())
print(f"exit {code}: {report['samples_sent']} of {report['samples_total']} samples sent, "
      f"{report['late_cycles']} late, stop: {report['stop_reason']}")
assert np.isfinite(report["achieved_rate"])
raise SystemExit(code)
