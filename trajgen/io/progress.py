"""A one-line progress bar on stderr, drawn only when stderr is a terminal (never in logs, pipes or tests)."""

from __future__ import annotations

import sys
import time


class Progress:
    """``update(done)`` redraws ``label [####----]  42 %`` at most ten times a second; ``close()`` ends the line.

    ``total`` is the amount of work (samples, rows, ...). With ``stream`` not a terminal nothing is drawn.
    """

    def __init__(self, total, label="", stream=None, width=30):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.width = width
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last = 0.0

    def update(self, done):
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last < 0.1 and done < self.total:
            return
        self._last = now
        frac = min(max(done / self.total, 0.0), 1.0)
        filled = int(round(frac * self.width))
        self.stream.write(f"\r{self.label} [{'#' * filled}{'-' * (self.width - filled)}] {100 * frac:3.0f} %")
        self.stream.flush()

    def close(self):
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
