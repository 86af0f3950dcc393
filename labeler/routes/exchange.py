"""Labels in and out of the project: exports (Pascal VOC, YOLO, COCO, mask PNGs) into a new
folder under the exports folder, and imports of LabelImg's Pascal VOC documents."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse

from labeler.api_models import ExportBody, ImportVocBody
from labeler.export import export_labels
from labeler.routes.responses import uncached_json
from labeler.routes.state import LabelerDep
from labeler.voc_import import VocDocument, import_voc

router = APIRouter()


@router.post("/api/export")
def export(body: ExportBody, state: LabelerDep) -> JSONResponse:
    result = export_labels(
        state.recordings_folder,
        state.store,
        state.frame_source,
        body.format,
        state.config.exports,
        verified_only=body.verified_only,
    )
    return uncached_json(
        {
            "folder": str(result.folder),
            "frame_count": result.frame_count,
            "box_count": result.box_count,
        }
    )


@router.post("/api/import/voc")
def import_voc_files(body: ImportVocBody, state: LabelerDep) -> JSONResponse:
    """All or nothing: 422 with every problem when there is any, and nothing imported."""
    documents = [VocDocument(d.name, d.xml) for d in body.documents]
    report = import_voc(state.recordings_folder, state.store, state.frame_source, documents)
    return uncached_json(
        {"imported_frames": report.imported_frames, "problems": list(report.problems)},
        200 if not report.problems else 422,
    )
