"""`LatencyLog`: how long the teleop loop takes, and how long a drag takes to reach the arm.

For every gizmo update the loop consumes it records two spans from the moment the update
was received: until the joint targets it produced were applied to the physics, and until
the arm's new pose was sent to the page. The loop's own tick time is logged beside them.
"""

from __future__ import annotations

import collections
import threading

import numpy as np


class LatencyLog:
    """The most recent `capacity` spans of each kind, in seconds; safe across threads."""

    def __init__(self, capacity: int = 10_000) -> None:
        self._lock = threading.Lock()
        self._applied_s = collections.deque[float](maxlen=capacity)
        self._sent_s = collections.deque[float](maxlen=capacity)
        self._tick_s = collections.deque[float](maxlen=capacity)

    def add(self, received_to_applied_s: float, received_to_sent_s: float) -> None:
        with self._lock:
            self._applied_s.append(received_to_applied_s)
            self._sent_s.append(received_to_sent_s)

    def add_tick(self, tick_s: float) -> None:
        with self._lock:
            self._tick_s.append(tick_s)

    @property
    def drag_count(self) -> int:
        with self._lock:
            return len(self._sent_s)

    def percentiles_ms(self, kind: str, percents: tuple[float, ...] = (50, 95)) -> list[float]:
        """Percentiles in ms of `kind`: "applied", "sent" or "tick"."""
        with self._lock:
            values = {"applied": self._applied_s, "sent": self._sent_s, "tick": self._tick_s}[kind]
            samples = np.array(values, dtype=float)
        if samples.size == 0:
            return [float("nan")] * len(percents)
        return [float(value) * 1e3 for value in np.percentile(samples, percents)]
