"""Page inputs that show what the server follows and that a person also sets."""

from __future__ import annotations

import threading
from collections.abc import Sequence

import viser


class FollowedInputs:
    """A group of inputs (the joint sliders, the tilt slider) that the server keeps showing
    the arm's state in, and that a person edits to move the arm; no edit is lost to a write.

    viser stores a person's edit on its event loop, then runs the update callbacks. A write
    from the simulation thread landing between the two would replace the edit before it is
    read. Here every write runs on the event loop too, and the callback is a coroutine, which
    viser awaits in the same step that stores the edit, so the edit is read as typed. A write
    asked for before an edit arrived is dropped, and so is any write while an edit waits to be
    taken: neither puts the old value back while the simulation thread has yet to act.
    """

    def __init__(
        self, server: viser.ViserServer, inputs: Sequence[viser.GuiInputHandle[float]]
    ) -> None:
        self._loop = server.get_event_loop()
        self._inputs = tuple(inputs)
        self._lock = threading.Lock()
        self._edit: tuple[float, ...] | None = None
        self._edit_count = 0
        for handle in self._inputs:
            handle.on_update(self._on_update)

    async def _on_update(self, event: viser.GuiEvent) -> None:
        if event.client is not None:  # a person's edit, not the server's own write
            self.record_edit()

    def record_edit(self) -> None:
        """Keep the inputs' values as a person's edit, to be taken; runs on the event loop."""
        values = tuple(float(handle.value) for handle in self._inputs)
        with self._lock:
            self._edit = values
            self._edit_count += 1

    def take_edit(self) -> tuple[float, ...] | None:
        """The values of the newest edit not yet taken (every input's, in order), or None."""
        with self._lock:
            edit, self._edit = self._edit, None
        return edit

    def show(self, values: Sequence[float]) -> None:
        """Put `values` in the inputs (from any thread) unless a person edits them first."""
        with self._lock:
            edit_count = self._edit_count
        self._loop.call_soon_threadsafe(self._write, tuple(values), edit_count)

    def _write(self, values: tuple[float, ...], edit_count: int) -> None:
        with self._lock:
            if self._edit is not None or self._edit_count != edit_count:
                return
        for handle, value in zip(self._inputs, values, strict=True):
            handle.value = value  # viser sends only a value that changed
