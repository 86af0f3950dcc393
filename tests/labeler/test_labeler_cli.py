"""`avil-label --export` and `--import-voc` without the page."""

from __future__ import annotations

from pathlib import Path

import pytest

from collector.recording.types import BoxPx
from labeler.annotation import BoxSource, LabeledBox
from labeler.cli import main
from labeler.masks import frame_boxes
from labeler.sqlite_store import SqliteLabelStore, default_db_path
from tests.recording_helpers import write_episode


def test_export_then_import_round_trips_through_the_cli(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    recording = write_episode(tmp_path, "ep", range(4))
    with SqliteLabelStore(default_db_path(tmp_path)) as store:
        labeled = LabeledBox(BoxPx(3, 4, 50, 60), "bowl", BoxSource.HAND)
        store.save("ep.mcap", 1, [labeled], verified=True, base_version=0)
        store.save("ep.mcap", 2, [labeled], verified=False, base_version=0)
    main([str(tmp_path), "--export", "voc", "--verified-only"])
    exported = Path(capsys.readouterr().out.strip().split(" -> ")[1])
    assert sorted(p.name for p in exported.iterdir()) == ["ep_000001.jpg", "ep_000001.xml"]

    default_db_path(tmp_path).unlink()
    main([str(tmp_path), "--import-voc", str(exported)])
    assert "imported 1 frames" in capsys.readouterr().out
    assert frame_boxes(tmp_path, recording, verified_only=True) == {1: [BoxPx(3, 4, 50, 60)]}


def test_an_import_with_problems_prints_each_and_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_episode(tmp_path, "ep", range(2))
    voc = tmp_path / "voc"
    voc.mkdir()
    (voc / "a.xml").write_text("<annotation>")
    (voc / "b.xml").write_text("<nothing/>")
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path), "--import-voc", str(voc)])
    assert exit_info.value.code == 2
    error = capsys.readouterr().err.splitlines()
    assert error[0].startswith("a.xml: not well-formed XML")
    assert error[1] == "b.xml: root element is <nothing>, not <annotation>"
    assert error[2].endswith("nothing imported (2 problems)")
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--import-voc", str(tmp_path / "missing")])
    assert "missing: not a folder" in capsys.readouterr().err
