"""`LabelStore`: what the labeler needs of wherever frame annotations are kept.

The routes, the fill, the exports and imports, the masks and the pre-annotation work on
this protocol; `labeler.sqlite_store.SqliteLabelStore` is the store the app and the command
line open. Recordings are named by their path relative to the recordings folder. Every
frame's annotation carries a version that each change increments; a save based on a stale
version raises `VersionConflict` and changes nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Protocol

from labeler.annotation import BoxSource, FrameAnnotation, LabeledBox

FrameUpdate = Callable[[FrameAnnotation], FrameAnnotation | None]
"""Given a frame's current annotation, its new one, or None to leave it as it is."""


class VersionConflict(Exception):
    """A save based on a version that is no longer the stored one."""

    def __init__(self, current: FrameAnnotation) -> None:
        super().__init__(
            f"{current.recording} frame {current.frame_index} is at version {current.version}"
        )
        self.current = current


@dataclass(frozen=True)
class LabelingProgress:
    """How far one recording's labeling has come, in frames."""

    annotated: int  # frames with at least one box
    verified: int
    pre_annotated: int  # frames with at least one pre-annotated box


class LabelStore(Protocol):
    """Frame annotations by (recording, frame index), and the project's class list.

    An implementation provides the six storage operations; one that subclasses the protocol
    inherits `save` and `progress`, which are built on them.
    """

    def get(self, recording: str, frame_index: int) -> FrameAnnotation:
        """The frame's annotation; an empty one at version 0 when it was never saved."""
        ...

    def frames(self, recording: str) -> dict[int, FrameAnnotation]:
        """Every saved frame of one recording, by frame index."""
        ...

    def recordings(self) -> list[str]:
        """The names of the recordings with at least one saved frame, sorted."""
        ...

    def update_frames(
        self, recording: str, frame_indices: Iterable[int], update: FrameUpdate
    ) -> list[FrameAnnotation]:
        """Apply `update` to each frame as one change: every frame it returns a new annotation
        for is stored with the version after the current one and the time of the change (UTC,
        ISO 8601 to the millisecond). Returns those frames; an exception from `update` leaves
        every frame as it was."""
        ...

    def classes(self) -> list[str]:
        """The project's class list, the default class first; `bowl` until one is set."""
        ...

    def set_classes(self, names: Sequence[str]) -> None:
        """Replace the class list (the first one is the default class); ValueError for an
        empty list or one with repeats."""
        ...

    def save(
        self,
        recording: str,
        frame_index: int,
        boxes: Sequence[LabeledBox],
        *,
        verified: bool,
        base_version: int,
    ) -> FrameAnnotation:
        """Replace the frame's boxes and verified flag; `base_version` is the version the
        change was made on. Raises VersionConflict when that is not the stored version."""

        def update(current: FrameAnnotation) -> FrameAnnotation:
            if current.version != base_version:
                raise VersionConflict(current)
            return replace(current, boxes=tuple(boxes), verified=verified)

        return self.update_frames(recording, [frame_index], update)[0]

    def progress(self, recording: str) -> LabelingProgress:
        annotations = self.frames(recording).values()
        return LabelingProgress(
            annotated=sum(1 for a in annotations if a.boxes),
            verified=sum(1 for a in annotations if a.verified),
            pre_annotated=sum(
                1 for a in annotations if any(b.source is BoxSource.PRE for b in a.boxes)
            ),
        )
