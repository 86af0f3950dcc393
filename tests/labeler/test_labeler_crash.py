"""Kill the labeler server mid-save: every acknowledged save is still in the database."""

from __future__ import annotations

import json
import os
import signal
import threading
import urllib.error
import urllib.request
from pathlib import Path

from collector.recording.types import BoxPx
from labeler.sqlite_store import SqliteLabelStore, default_db_path
from tests.labeler_helpers import box, labeler_server, save_body
from tests.recording_helpers import write_episode

FRAMES = 30
WRITERS = 2
ACKS_BEFORE_KILL = 80


def test_every_acknowledged_box_survives_a_kill(tmp_path: Path) -> None:
    write_episode(tmp_path, "ep", range(FRAMES))
    acknowledged: dict[int, tuple[int, dict]] = {}  # frame -> (version, box) last acknowledged
    lock = threading.Lock()
    enough = threading.Event()

    def writer(base_url: str, first_frame: int) -> None:
        versions = dict.fromkeys(range(first_frame, FRAMES, WRITERS), 0)
        step = 0
        while True:
            step += 1
            for frame in versions:
                labeled = box(step % 200, frame, step % 200 + 20, frame + 30)
                body = json.dumps(save_body([labeled], versions[frame])).encode()
                request = urllib.request.Request(
                    f"{base_url}/api/recordings/ep.mcap/frames/{frame}",
                    data=body,
                    method="PUT",
                    headers={"Content-Type": "application/json"},
                )
                try:
                    with urllib.request.urlopen(request, timeout=5) as response:
                        versions[frame] = json.load(response)["version"]
                except (urllib.error.URLError, ConnectionError, OSError):
                    return  # the server is gone
                with lock:
                    acknowledged[frame] = (versions[frame], labeled)
                    if sum(v for v, _ in acknowledged.values()) >= ACKS_BEFORE_KILL:
                        enough.set()

    with labeler_server(tmp_path) as (process, base_url):
        threads = [
            threading.Thread(target=writer, args=(base_url, first)) for first in range(WRITERS)
        ]
        for thread in threads:
            thread.start()
        assert enough.wait(timeout=60), "the server acknowledged too few saves"
        os.kill(process.pid, signal.SIGKILL)
        for thread in threads:
            thread.join(timeout=30)
        assert process.wait(timeout=10) == -signal.SIGKILL

    with SqliteLabelStore(default_db_path(tmp_path)) as store:
        stored = store.frames("ep.mcap")
    assert sum(version for version, _ in acknowledged.values()) >= ACKS_BEFORE_KILL
    for frame, (version, labeled) in acknowledged.items():
        # the save in flight at the kill may have committed without its answer arriving
        assert stored[frame].version in (version, version + 1)
        if stored[frame].version == version:
            expected = BoxPx(labeled["x_min"], labeled["y_min"], labeled["x_max"], labeled["y_max"])
            assert [b.box for b in stored[frame].boxes] == [expected]
