"""`RealTimePacer`: hold a fixed-period loop to the wall clock when it can keep up.

The simulation never skips a tick: when a tick takes longer than its period the loop just
runs slower than real time, and the real-time factor (simulated seconds per wall second,
over the last `window_s`) says by how much. The pacer never tries to catch up a backlog,
which would make the arm speed up after a stall.
"""

from __future__ import annotations

import collections
import time


class RealTimePacer:
    """Call `wait()` once per tick, after the tick's work."""

    def __init__(self, period_s: float, window_s: float = 1.0) -> None:
        self.period_s = period_s
        self._window = collections.deque[float](maxlen=max(2, round(window_s / period_s) + 1))
        self._deadline_s = time.perf_counter() + period_s
        self._window.append(time.perf_counter())

    def wait(self) -> None:
        """Sleep until this tick's deadline; a late tick moves the next deadline on."""
        now_s = time.perf_counter()
        if now_s < self._deadline_s:
            time.sleep(self._deadline_s - now_s)
            self._deadline_s += self.period_s
        else:
            self._deadline_s = now_s + self.period_s
        self._window.append(time.perf_counter())

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall time over the recent ticks; 1.0 when keeping up."""
        if len(self._window) < 2:
            return 1.0
        wall_s = self._window[-1] - self._window[0]
        return (len(self._window) - 1) * self.period_s / wall_s if wall_s > 0 else 1.0
