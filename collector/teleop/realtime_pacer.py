"""`RealTimePacer`: hold a fixed-step simulation loop to the wall clock when it can keep up.

Each tick advances the simulation `sim_step_s`; the pacer spaces ticks `sim_step_s / speed`
of wall time apart, so `speed` below 1 runs the simulation in slow motion (the recording's
clock is the simulation's, so it stays exact). The simulation never skips a tick: when a
tick takes longer than its period the loop just runs slower than asked, and the real-time
factor (simulated seconds per wall second, over the last `window_s`) says by how much. The
pacer never tries to catch up a backlog, which would make the arm speed up after a stall.
"""

from __future__ import annotations

import collections
import time


class RealTimePacer:
    """Call `wait()` once per tick, after the tick's work."""

    def __init__(self, sim_step_s: float, speed: float = 1.0, window_s: float = 1.0) -> None:
        if not speed > 0:
            raise ValueError(f"the simulation speed must be above 0; got {speed:g}")
        self.sim_step_s = sim_step_s
        self.speed = speed
        self.period_s = sim_step_s / speed  # wall time between ticks
        self._window = collections.deque[float](maxlen=max(2, round(window_s / self.period_s) + 1))
        self._deadline_s = time.perf_counter() + self.period_s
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
        """Simulated time per wall time over the recent ticks; `speed` when keeping up."""
        if len(self._window) < 2:
            return self.speed
        wall_s = self._window[-1] - self._window[0]
        return (len(self._window) - 1) * self.sim_step_s / wall_s if wall_s > 0 else self.speed
