"""`FollowedInputs` on a real viser server: writes land, and no person's edit is lost to one.

A person's edit is what viser does on its event loop when a page changes a slider: it stores
the value, then awaits the callback (`record_edit`). The tests do both on the loop, in the
orders that raced when the simulation thread wrote the sliders itself.
"""

from __future__ import annotations

import asyncio
import threading
import time
from collections.abc import Callable, Iterator

import pytest
import viser

from collector.teleop.followed_inputs import FollowedInputs

TIMEOUT_S = 10.0


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


def on_loop(server: viser.ViserServer, fn: Callable[[], object]) -> None:
    """Run `fn` on the server's event loop and wait for it (and for what was queued before)."""

    async def run() -> None:
        fn()

    asyncio.run_coroutine_threadsafe(run(), server.get_event_loop()).result(TIMEOUT_S)


def person_edits(
    slider: viser.GuiSliderHandle[float], inputs: FollowedInputs, value: float
) -> Callable[[], None]:
    """What viser does with a page's edit: store the value, then run the callback."""

    def edit() -> None:
        slider.value = value
        inputs.record_edit()

    return edit


def test_a_write_shows_the_values_in_order(server: viser.ViserServer) -> None:
    sliders = [server.gui.add_slider(f"q{i}", -3.0, 3.0, 0.01, 0.0) for i in range(2)]
    inputs = FollowedInputs(server, sliders)
    inputs.show([0.25, -1.5])
    on_loop(server, lambda: None)
    assert [slider.value for slider in sliders] == [0.25, -1.5]
    assert inputs.take_edit() is None  # the server's own write is no edit


def test_an_edit_made_while_a_write_waits_survives_it_after_it_is_taken(
    server: viser.ViserServer,
) -> None:
    slider = server.gui.add_slider("wrist_3", -3.0, 3.0, 0.01, 0.0)
    inputs = FollowedInputs(server, [slider])
    write_asked, edit_taken = threading.Event(), threading.Event()

    def edit_while_the_write_waits() -> None:
        assert write_asked.wait(TIMEOUT_S)
        person_edits(slider, inputs, 0.4)()
        assert edit_taken.wait(TIMEOUT_S)  # the simulation thread acts before the write runs

    server.get_event_loop().call_soon_threadsafe(edit_while_the_write_waits)
    inputs.show([0.1])  # the arm's old joint value, asked for before the edit arrived
    write_asked.set()
    taken = None
    deadline_s = time.monotonic() + TIMEOUT_S
    while taken is None and time.monotonic() < deadline_s:
        taken = inputs.take_edit()
        time.sleep(0.001)
    edit_taken.set()
    on_loop(server, lambda: None)
    assert taken == (0.4,)
    assert slider.value == 0.4


def test_no_write_lands_while_an_edit_waits_to_be_taken(server: viser.ViserServer) -> None:
    slider = server.gui.add_slider("tilt", -40, 40, 1, 0)
    inputs = FollowedInputs(server, [slider])
    on_loop(server, person_edits(slider, inputs, 12))
    inputs.show([3])
    on_loop(server, lambda: None)
    assert slider.value == 12
    assert inputs.take_edit() == (12.0,)
    inputs.show([12])  # the simulation thread, having acted, shows the new goal
    inputs.show([5])
    on_loop(server, lambda: None)
    assert slider.value == 5
    assert inputs.take_edit() is None
