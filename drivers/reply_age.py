"""How old a servo's reply is, from its Realtime Tick (address 120: the servo's millisecond clock, mod 32768).

For a reply received at host time ``t`` (ms) carrying tick ``c``, the offset ``o = (t − c) mod 32768`` is the
clock offset plus the reply's delivery delay. The smallest offset seen is the offset of the fastest reply;
a reply's age is how much later than that it was delivered: ``age = o − o_min``. The minimum may creep up
by :data:`CREEP` (1 ms per s, far above a crystal's 50 ppm drift) so the two clocks drifting apart never
look like an ageing bus; a reply faster than the minimum simply becomes the new minimum. The first reply
must be one known to be fresh (the streamer's blocking read before motion, which the SDK waited for at most
its timeout); otherwise a bus late from the start would look punctual.
"""

from __future__ import annotations

WRAP_MS = 32768
CREEP = 1e-3


class ReplyAge:
    """Tracks one servo's clock offset; :meth:`age` (s) of each reply."""

    def __init__(self):
        self.best_ms: float | None = None
        self.best_at: float = 0.0

    def age(self, now_s: float, tick_ms: int) -> float:
        offset = (now_s * 1e3 - tick_ms) % WRAP_MS
        if self.best_ms is None:
            self.best_ms, self.best_at = offset, now_s
            return 0.0
        allowed = self.best_ms + CREEP * 1e3 * (now_s - self.best_at)
        late = (offset - allowed) % WRAP_MS
        if late > WRAP_MS / 2:                       # faster than the fastest so far: the new minimum
            self.best_ms, self.best_at = offset, now_s
            return 0.0
        return late / 1e3
